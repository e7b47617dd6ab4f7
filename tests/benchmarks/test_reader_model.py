"""benchmarks/reader_model.py: the paper-label mapping of the held-out prompts (fast), and a
3-prompt, 2-sample run with the shipped cinecam-60 that writes well-formed results (slow)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # `benchmarks` lives beside `src`, not in the package
    sys.path.insert(0, str(ROOT))

from benchmarks import reader_model  # noqa: E402


def test_paper_labels_map_the_readers_names():
    labels, dropped = reader_model.paper_labels(
        {"text": "t", "movement": "pan_left", "speed": "slow", "view": "back", "seconds": 3}
    )
    assert labels == {"movement": "pan", "direction": "left", "velocity": "slow",
                      "view_start": "back"}  # fmt: skip
    assert dropped == ["seconds"]
    labels, dropped = reader_model.paper_labels(
        {"text": "t", "movement": "pedestal_down", "angle": "top_shot"}
    )
    assert labels == {"movement": "boom_down"} and dropped == ["angle"]
    assert reader_model.paper_labels({"text": "t", "movement": "truck_left"}) is None
    assert reader_model.paper_labels({"text": "t", "movement": ["orbit", "pull_out"]}) is None
    assert reader_model.paper_labels({"text": "t", "scale_start": "close_up"}) is None
    assert reader_model.paper_labels(
        {"text": "t", "scale_start": "close_up", "report": ["x"]}, require_movement=False
    ) == ({"scale_start": "close_up"}, [])


def test_bootstrap_interval_brackets_the_mean():
    lo, hi = reader_model.bootstrap_ci(np.array([0.0, 50.0, 100.0, 100.0]))
    assert lo < 62.5 < hi
    assert reader_model.bootstrap_ci(np.full(5, 100.0)) == [100.0, 100.0]


@pytest.mark.slow
def test_reader_model_smoke(tmp_path):
    out = tmp_path / "reader_model.json"
    argv = ["--samples", "2", "--limit", "3", "--out", str(out)]
    assert reader_model.main(argv) == 0
    result = json.loads(out.read_text())
    assert result["benchmark"] == "reader_model" and result["samples"] == 2
    for part in ("prompts", "out_of_scope"):
        summary, rows = result[part]["summary"], result[part]["rows"]
        assert summary["prompts"] == len(rows) == 3
        for row in rows:
            assert row["clauses"]["raw_prompt"] and row["clauses"]["reader"]
        for route in reader_model.ROUTES:
            assert 0 <= summary[route]["movement_pct"]["pct"] <= 100
            lo, hi = summary[route]["every_named_pct"]["ci95"]
            assert lo <= summary[route]["every_named_pct"]["pct"] <= hi
    assert reader_model.main(["--samples", "0", "--out", str(out)]) == 2

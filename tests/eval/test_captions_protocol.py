"""The ``captions`` protocol on an imported set: the checks a free-text caption allows.

The set is written in the E.T. layout by the importer tests' own fixture writers
(tests/data/test_importers.py) from shots whose geometry is a known move (a static shot, a
push-in, a quarter orbit clockwise) and one caption that names no move, then imported.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cinecam.cli import main
from cinecam.data.dataset import load_dataset
from cinecam.data.importers import import_dataset
from cinecam.errors import InputError
from cinecam.eval.captions import caption_check
from cinecam.eval.classifier import FILM_CLASSIFIER_PATH, load_classifier
from cinecam.eval.protocols import QUICK_SIZES, run_protocol
from cinecam.text.reader import read_prompt

ROOT = Path(__file__).resolve().parents[2]
N = 60  # source frames (30 fps): 2 s shots
CAPTIONS = {
    "static": "A static shot of him.",
    "push_in": "The camera pushes in on him.",
    "orbit": "The camera orbits a quarter turn clockwise around him.",
    "none": "A beautiful sunset over the hills.",
}


def _importer_helpers():
    """tests/data/test_importers.py's fixture writers (E.T. clips from known shots)."""
    spec = importlib.util.spec_from_file_location(
        "importer_fixtures", ROOT / "tests" / "data" / "test_importers.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _shot(kind: str) -> np.ndarray:
    """(N, 5) local frames of a level camera at the character's head height, centred on it."""
    s = np.linspace(0.0, 1.0, N)
    d, theta = np.full(N, 1.5), np.full(N, 0.3)
    if kind == "push_in":
        d = 2.0 - 1.0 * s
    elif kind == "orbit":  # azimuth increasing: clockwise seen from above
        theta = 0.2 + 0.5 * math.pi * s
    zero = np.zeros(N)
    return np.stack([d * np.sin(theta), zero, d * np.cos(theta), zero, zero], -1)


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """Four imported E.T. clips at 60 frames, ``source: "et"``, one per caption."""
    h = _importer_helpers()
    root = tmp_path_factory.mktemp("captions")
    lens = np.tile([45.0, 0.0], (N, 1))
    head = np.tile([1.0, 0.9 * h.H, -2.0], (N, 1))
    for kind, caption in CAPTIONS.items():
        h.write_et_clip(
            root / "raw", kind, _shot(kind), lens, head, np.full(N, 0.7), caption=caption
        )
    out = root / "set"
    assert import_dataset("et", root / "raw", out, frames=60, source_fps=30.0).converted == 4
    return out


@pytest.fixture(scope="module")
def film_classifier():
    return load_classifier(FILM_CLASSIFIER_PATH)


def test_caption_checks_read_the_move_and_properties():
    push = caption_check("The camera slowly pushes in to a close-up of her face.")
    assert (push.movement, push.move_class) == ("push_in", "push_in")
    assert push.labels["scale_end"] == "close_up" and push.labels["velocity"] == "slow"
    orbit = caption_check(CAPTIONS["orbit"])
    assert (orbit.movement, orbit.direction, orbit.amount) == ("orbit", "clockwise", "quarter")
    assert caption_check(CAPTIONS["static"]).movement == "static"
    # no move named (the reader's still camera is its default, not the caption's word)
    assert caption_check(CAPTIONS["none"]).movement is None
    assert caption_check("...").movement is None
    # two moves: the checks know no such compound
    assert caption_check("The camera pans left, then tilts up.").movement is None


def test_the_clips_pass_their_own_captions_and_the_model_is_scored(
    imported, tiny_run, film_classifier
):
    from cinecam.eval.generator import pipeline_generate_fn

    fn = pipeline_generate_fn(str(tiny_run))
    seen = []

    def recording(prompts, *args):
        seen.extend(prompts)
        return fn(prompts, *args)

    recording.grammar = fn.grammar
    real = load_dataset(imported)
    result = run_protocol(
        "captions",
        recording,
        real,
        film_classifier,
        np.random.default_rng(0),
        replications=2,
        sizes=QUICK_SIZES,
    )
    rows = result["rows"]
    # the generator got what `cinecam generate CAPTION` conditions on: the reader's clauses
    by_caption = {m["sentences"][0] for m in real.meta}
    want = [list(read_prompt(c, grammar=fn.grammar).clauses) for c in sorted(by_caption)]
    assert sorted(seen[:4]) == sorted(want)
    r = rows["real"]
    assert r["metrics"]["moves_pct"]["mean"] == pytest.approx(100.0)
    assert r["metrics"]["unreadable_pct"]["mean"] == pytest.approx(25.0)
    for klass in ("static", "push_in", "orbit"):
        a = r["attributes"][klass]
        assert a["count"] == 2 and a["correct"] == 2 and a["interval"] == "wilson"
    assert r["attributes"]["all moves"]["count"] == 6  # 3 readable clips x 2 replications
    g = rows["generated"]
    assert g["attributes"]["all moves"]["count"] == 6
    assert 0.0 <= g["metrics"]["moves_pct"]["mean"] <= 100.0
    for row in (r, g):
        for m in ("fid", "diversity", "jerk"):
            assert np.isfinite(row["metrics"][m]["mean"])
    # a clip that fails its caption: the orbit's caption on the static shot
    meta = [dict(m) for m in real.meta]
    orbit = next(i for i, m in enumerate(meta) if m["source_clip"] == "orbit")
    static = next(i for i, m in enumerate(meta) if m["source_clip"] == "static")
    meta[static]["sentences"] = meta[orbit]["sentences"]

    class Swapped:
        local, lens, track, fps, grammar = real.local, real.lens, real.track, real.fps, "film"
        sentences = [m["sentences"] for m in meta]

    Swapped.meta = meta
    swapped = run_protocol(
        "captions",
        fn,
        Swapped,
        film_classifier,
        np.random.default_rng(0),
        sizes=QUICK_SIZES,
        replications=1,
    )
    assert swapped["rows"]["real"]["attributes"]["orbit"]["correct"] == 1
    assert swapped["rows"]["real"]["attributes"]["orbit"]["count"] == 2


def test_class_protocols_are_refused_on_an_imported_set(imported, film_classifier):
    real = load_dataset(imported)
    with pytest.raises(InputError, match="the moves protocol .*use the captions protocol"):
        run_protocol("moves", None, real, film_classifier, np.random.default_rng(0))
    with pytest.raises(InputError, match="the guidance_sweep protocol .*use the captions"):
        run_protocol("guidance_sweep", None, real, film_classifier, np.random.default_rng(0))


def test_evaluate_captions_end_to_end_and_a_bad_protocol_is_one_line(
    imported, tiny_run, tmp_path, capsys
):
    out = tmp_path / "r.json"
    code = main(
        ["evaluate", "captions", "--model", str(tiny_run), "--data", str(imported), "--quick",
         "--replications", "1", "--out", str(out), "--out", str(tmp_path / "r.md")]
    )  # fmt: skip
    assert code == 0
    report = json.loads(out.read_text())
    result = report[0] if isinstance(report, list) else report["results"][0]
    assert result["protocol"] == "captions"
    assert result["rows"]["real"]["metrics"]["moves_pct"]["mean"] == pytest.approx(100.0)
    assert "captions" in (tmp_path / "r.md").read_text()
    capsys.readouterr()
    bad = tmp_path / "bad.md"
    code = main(
        ["evaluate", "script_to_camera", "--model", str(tiny_run), "--data", str(imported),
         "--quick", "--out", str(bad)]
    )  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "script_to_camera" in err and "use the captions protocol" in err
    assert not bad.exists()

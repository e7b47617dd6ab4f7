"""``--sample K`` on plot, preview and view: samples numbered from 1, one-line errors, nothing
written for a sample the file does not hold."""

from __future__ import annotations

import json
import re

import pytest

from cinecam.cli import main
from cinecam.data.trajectory import save_trajectories


@pytest.fixture
def batch(tmp_path, make_orbit):
    """A file of three shots whose prompts say which sample (from 1) they are."""
    trajs = []
    for k in (1, 2, 3):
        t = make_orbit(n=6, px=0.1 * k)
        t.prompt = f"sample number {k}"
        trajs.append(t)
    path = tmp_path / "batch.json"
    save_trajectories(trajs, path)
    return path


def embedded(path) -> dict:
    text = path.read_text()
    m = re.search(r'<script type="application/json" id="cinecam-data">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


def test_view_sample_counts_from_one(tmp_path, batch):
    out = tmp_path / "all.html"
    assert main(["view", str(batch), "--html", str(out)]) == 0
    assert [s["prompt"] for s in embedded(out)["shots"]] == [
        f"sample number {k}" for k in (1, 2, 3)
    ]
    for k in (1, 3):
        out = tmp_path / f"s{k}.html"
        assert main(["view", str(batch), "--html", str(out), "--sample", str(k)]) == 0
        assert [s["prompt"] for s in embedded(out)["shots"]] == [f"sample number {k}"]


@pytest.mark.parametrize("command", ["plot", "preview", "view"])
def test_sample_out_of_range_is_one_line_and_writes_nothing(tmp_path, batch, capsys, command):
    suffix = {"plot": ".png", "preview": ".gif", "view": ".html"}[command]
    out = tmp_path / f"out{suffix}"
    flag = "--html" if command == "view" else "-o"
    for k in ("0", "4", "-1"):
        capsys.readouterr()
        assert main([command, str(batch), flag, str(out), "--sample", k]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1, err
        assert f"--sample {k}" in err
        assert ("samples 1 to 3" if k == "4" else "samples are numbered from 1") in err
        assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["batch.json"]


def test_plot_and_preview_take_the_last_sample_by_its_number(tmp_path, batch, capsys):
    assert main(["plot", str(batch), "-o", str(tmp_path / "p.png"), "--sample", "3"]) == 0
    size = ["--size", "128x64", "--fps", "5"]
    assert main(["preview", str(batch), "-o", str(tmp_path / "p.gif"), "--sample", "3", *size]) == 0
    assert (tmp_path / "p.png").stat().st_size > 0 and (tmp_path / "p.gif").stat().st_size > 0

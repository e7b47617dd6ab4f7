"""``cinecam convert``: formats by extension, options, one-line errors, no partial output."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cinecam.cli import main
from cinecam.data.trajectory import Trajectory, load_trajectories, save_trajectories
from cinecam.export import read_paper_text, write_paper_text

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture
def shot(tmp_path):
    path = tmp_path / "shot.txt"
    path.write_text("# x y z px py\n1.0 0.1 1.0 0.33 -0.1\n\n0.8, 0.1, 0.8, 0.33, -0.1\n")
    return path


def test_txt_to_json_with_options(shot, tmp_path, capsys):
    out = tmp_path / "shot.json"
    rc = main(
        [
            "convert", str(shot), "-o", str(out), "--fov", "50", "--aspect", "4:3", "--fps", "24",
            "--character-height", "1.5", "--character-position", "1,1.4,-2",
            "--character-heading", "90",
        ]
    )  # fmt: skip
    assert rc == 0 and "wrote" in capsys.readouterr().out
    t = Trajectory.load(out)
    assert t.fov_deg == 50.0 and math.isclose(t.aspect, 4 / 3) and t.fps == 24.0
    assert t.character_height == 1.5 and np.allclose(t.track.head, [[1, 1.4, -2]])
    assert np.allclose(t.track.heading, [np.pi / 2])
    assert np.allclose(t.local, [[1.0, 0.1, 1.0, 0.33, -0.1], [0.8, 0.1, 0.8, 0.33, -0.1]])
    # Heading 90 degrees faces +X (local z), so the character's right (local x) is +Z:
    # local (1, 0.1, 1) * 1.5 m = 1.5 m along +Z, 0.15 m up, 1.5 m along +X.
    assert np.allclose(t.world().position[0], [1 + 1.5, 1.4 + 0.15, -2 + 1.5])


def test_formats_round_trip(shot, tmp_path):
    json_path, npz_path, txt_path = (tmp_path / f"s.{e}" for e in ("json", "npz", "txt"))
    assert main(["convert", str(shot), "-o", str(json_path)]) == 0
    assert main(["convert", str(json_path), "-o", str(npz_path)]) == 0
    assert main(["convert", str(npz_path), "-o", str(txt_path)]) == 0
    assert np.array_equal(read_paper_text(txt_path), read_paper_text(shot))
    assert Trajectory.load(npz_path).aspect == 16 / 9


def test_batch_npz_to_json(tmp_path):
    trajs = [Trajectory(np.tile([0.0, 0.0, d, 0.0, 0.0], (4, 1))) for d in (1.0, 2.0)]
    save_trajectories(trajs, tmp_path / "b.npz")
    assert main(["convert", str(tmp_path / "b.npz"), "-o", str(tmp_path / "b.json")]) == 0
    assert len(load_trajectories(tmp_path / "b.json")) == 2
    assert main(["convert", str(tmp_path / "b.npz"), "-o", str(tmp_path / "b.txt")]) == 2
    assert not (tmp_path / "b.txt").exists()


def test_example_files_convert(tmp_path):
    local = read_paper_text(EXAMPLES / "push_in.txt")
    assert local.shape == (60, 5)
    assert np.all(np.diff(np.linalg.norm(local[:, :3], axis=1)) <= 0)  # a push-in
    t = Trajectory.load(EXAMPLES / "push_in.json")
    assert np.array_equal(t.local, local)
    assert main(["convert", str(EXAMPLES / "push_in.txt"), "-o", str(tmp_path / "p.json")]) == 0


BAD_FILES = [
    ("1 2 3 0.1 0.2\n1 2 3 0.1\n", "line 2: expected 5 numbers, got 4"),
    ("1 2 3 0.1 0.2 7\n", "line 1: expected 5 numbers, got 6"),
    ("1 2 3 0.1 0.2\n1 2 x 0.1 0.2\n", "line 2: 'x' is not a number"),
    ("1 2 3 nan 0.2\n", "line 1: px is not finite"),
    ("1 inf 3 0.1 0.2\n", "line 1: y is not finite"),
    ("1 2 3 0.1 0.2\n\n1 2 3 0.1 4.5\n", r"line 3: py 4.5 is outside \[-4, 4\]"),
    ("0 0 0 0 0\n", "line 1: camera distance 0"),
    ("", "no frames"),
    ("# only a comment\n\n", "no frames"),
]


@pytest.mark.parametrize("text,match", BAD_FILES)
@pytest.mark.parametrize("out_ext", ["json", "npz", "txt"])
def test_bad_text_input(tmp_path, capsys, text, match, out_ext):
    bad = tmp_path / "shot.txt"
    bad.write_text(text)
    out = tmp_path / f"out.{out_ext}"
    assert main(["convert", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err
    assert re.search(match, err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.txt"]  # nothing written


@pytest.mark.parametrize(
    "extra,match",
    [
        (["--aspect", "16x9"], "--aspect: '16x9' is not a ratio"),
        (["--fov", "0"], "--fov: 0.0 must be a positive number"),
        (["--fov", "180"], "--fov: 180.0 degrees must be below 180"),
        (["--fps", "-1"], "--fps: -1.0 must be a positive number"),
        (["--character-height", "inf"], "--character-height: inf must be a positive number"),
        (["--character-position", "1,2"], "--character-position: '1,2' is not three numbers"),
        (["--character-heading", "nan"], "--character-heading"),
    ],
)
def test_bad_options(shot, tmp_path, capsys, extra, match):
    out = tmp_path / "o.json"
    assert main(["convert", str(shot), "-o", str(out), *extra]) == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


def test_output_checks(shot, tmp_path, capsys):
    assert main(["convert", str(shot), "-o", str(tmp_path / "o.abc")]) == 2
    assert "unknown output format '.abc'" in capsys.readouterr().err
    out = tmp_path / "o.json"
    out.write_text("keep")
    assert main(["convert", str(shot), "-o", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err and out.read_text() == "keep"
    assert main(["convert", str(shot), "-o", str(out), "--overwrite"]) == 0
    assert json.loads(out.read_text())["n_frames"] == 2
    assert main(["convert", str(tmp_path / "none.txt"), "-o", str(tmp_path / "n.json")]) == 2
    assert "none.txt: no such file" in capsys.readouterr().err
    assert main(["convert", str(shot), "-o", str(tmp_path / "missing" / "o.json")]) == 2


def test_write_paper_text_is_exact(tmp_path):
    rng = np.random.default_rng(0)
    local = np.concatenate([rng.uniform(0.2, 2, (7, 3)), rng.uniform(-1, 1, (7, 2))], 1)
    write_paper_text(local, tmp_path / "x.txt")
    assert np.array_equal(read_paper_text(tmp_path / "x.txt"), local)


@pytest.mark.slow  # starts a process
def test_process_exit_code(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3\n")
    proc = subprocess.run(
        [sys.executable, "-m", "cinecam.cli", "convert", str(bad), "-o", str(tmp_path / "o.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"cinecam convert: error: {bad} line 1: expected 5 numbers, got 3"


def test_sample_picks_one_of_a_batch_from_1(tmp_path, capsys):
    trajs = [Trajectory(np.tile([0.0, 0.0, d, 0.0, 0.0], (4, 1))) for d in (1.0, 2.0, 3.0)]
    save_trajectories(trajs, tmp_path / "b.json")
    out = tmp_path / "two.txt"
    assert main(["convert", str(tmp_path / "b.json"), "-o", str(out), "--sample", "2"]) == 0
    assert np.array_equal(read_paper_text(out), trajs[1].local)  # 2 = the second sample
    assert main(["convert", str(tmp_path / "b.json"), "-o", str(tmp_path / "1.json"),
                 "--sample", "1"]) == 0  # fmt: skip
    assert np.array_equal(Trajectory.load(tmp_path / "1.json").local, trajs[0].local)
    capsys.readouterr()
    for k, match in (("4", "--sample 4: .*b.json holds samples 1 to 3"),
                     ("0", "--sample 0: samples are numbered from 1"),
                     ("-1", "--sample -1: samples are numbered from 1")):  # fmt: skip
        assert main(["convert", str(tmp_path / "b.json"), "-o", str(tmp_path / "x.json"),
                     f"--sample={k}"]) == 2  # fmt: skip
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and re.search(match, err), err
    assert not (tmp_path / "x.json").exists()
    save_trajectories(trajs[:1], tmp_path / "one.json")
    assert main(["convert", str(tmp_path / "one.json"), "-o", str(tmp_path / "x.json"),
                 "--sample", "2"]) == 2  # fmt: skip
    assert "holds only sample 1" in capsys.readouterr().err


def test_fbx_without_blender_says_how_to_get_it(shot, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("CINECAM_BLENDER", raising=False)
    monkeypatch.delenv("CINECAM_BPY_PYTHON", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    out = tmp_path / "o.fbx"
    assert main(["convert", str(shot), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs Blender" in err and "CINECAM_BLENDER" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.txt"]
    # a configured Blender that does not exist is not silently replaced by another one
    monkeypatch.setenv("CINECAM_BPY_PYTHON", str(tmp_path / "no-python"))
    assert main(["convert", str(shot), "-o", str(out)]) == 2
    assert "needs Blender" in capsys.readouterr().err and not out.exists()


def test_kitti_writes_its_intrinsics_file_all_or_nothing(shot, tmp_path, capsys):
    out = tmp_path / "s.kitti"
    (tmp_path / "s.intrinsics.txt").write_text("keep")
    assert main(["convert", str(shot), "-o", str(out)]) == 2  # the companion exists
    assert "s.intrinsics.txt: already exists" in capsys.readouterr().err and not out.exists()
    assert main(["convert", str(shot), "-o", str(out), "--overwrite"]) == 0
    assert "s.intrinsics.txt" in capsys.readouterr().out
    assert np.loadtxt(tmp_path / "s.intrinsics.txt").shape == (2, 9)

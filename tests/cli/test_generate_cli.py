"""``cinecam generate`` / ``blend`` end to end on the tiny model: keyframes starting with a minus,
samples numbered from 1, track files of the shot's length, the motion summary of a tracking
shot and the progress bars."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest

from cinecam.cli import main as cli_main
from cinecam.commands.generate import motion_summary
from cinecam.data.trajectory import Trajectory, load_trajectories
from cinecam.geometry.character import CharacterTrack

STEPS = ["--steps", "3"]


@pytest.fixture
def folder(tmp_path, monkeypatch, embedding_cache):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    monkeypatch.delenv("CINECAM_PROGRESS", raising=False)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run_cli(argv, capsys):
    try:
        code = cli_main(argv)
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, [line for line in captured.err.splitlines() if line.strip()]


def walking_bvh(frames: int, frame_time: str = "0.0333333") -> str:
    """A BVH whose root walks +X at 1 m/s, its head 1.5 m up (file units: cm)."""
    rows = [f"{100 * float(frame_time) * i:.6f} 100 0 0 0 0 0 0 0" for i in range(frames)]
    return (
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
        "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        "  JOINT Head\n  {\n    OFFSET 0 50 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "    End Site\n    {\n      OFFSET 0 10 0\n    }\n  }\n}\n"
        f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n" + "\n".join(rows) + "\n"
    )


def test_a_negative_start_keyframe_is_generated(folder, tiny_run, capsys):
    kf = [-0.4, 0.1, 1.2, 0.1, 0.0]
    argv = ["generate", "The camera pushes in.", "-o", "a.json", "--model", str(tiny_run)]
    code, _, err = run_cli([*argv, *STEPS, "--start-keyframe", ",".join(map(str, kf))], capsys)
    assert code == 0, err
    np.testing.assert_allclose(load_trajectories(folder / "a.json")[0].local[0], kf, atol=1e-6)


def test_keyframes_with_the_lens_and_framings_in_words(folder, tiny_run, capsys):
    from cinecam.pipeline.inputs import framing_keyframe

    argv = ["generate", "The camera pushes in.", "--model", str(tiny_run), *STEPS]
    start = "-0.3,0.1,1.2,0.1,0,30,10"
    code, _, err = run_cli([*argv, "-o", "a.json", "--start-keyframe", start], capsys)
    assert code == 0 and all(e.startswith("cinecam generate: warning: ") for e in err), err
    traj = load_trajectories(folder / "a.json")[0]
    np.testing.assert_allclose(traj.local[0], [-0.3, 0.1, 1.2, 0.1, 0.0], atol=1e-6)
    np.testing.assert_allclose(traj.lens_frames[0], [30.0, 10.0])
    words = "close_up,low,front,left,fov=35"
    code, _, err = run_cli([*argv, "-o", "b.json", "--end-framing", words], capsys)
    assert code == 0, err
    traj = load_trajectories(folder / "b.json")[0]
    kf = framing_keyframe(words)
    np.testing.assert_allclose(traj.local[-1], kf[:5], atol=1e-6)
    np.testing.assert_allclose(traj.lens_frames[-1], [35.0, 0.0])


def test_samples_are_numbered_from_one(folder, tiny_run, capsys):
    argv = ["generate", "The camera orbits.", "-o", "shot.csv", "--num-samples", "2"]
    code, out, err = run_cli([*argv, "--model", str(tiny_run), *STEPS], capsys)
    assert code == 0, err
    assert sorted(p.name for p in folder.iterdir()) == ["shot-001.csv", "shot-002.csv"]
    lines = [line for line in out.splitlines() if line.startswith("sample ")]
    assert [line.split(":")[0] for line in lines] == ["sample 1", "sample 2"], out
    assert "shot-001.csv, shot-002.csv" in out


def test_a_bvh_of_the_shots_length_is_taken_and_a_shorter_one_refused(folder, tiny_run, capsys):
    """2 s at 30 fps are 60 frames, the last at 1.96667 s; a BVH of 60 frames at 'Frame Time:
    0.0333333' ends at 1.96666 s (issue 46: refused over that rounding)."""
    (folder / "walk.bvh").write_text(walking_bvh(60))
    (folder / "short.bvh").write_text(walking_bvh(59))
    argv = ["generate", "The camera follows the character.", "--seconds", "2"]
    argv += ["--model", str(tiny_run), *STEPS]
    code, out, err = run_cli([*argv, "-o", "walk.json", "--character-track", "walk.bvh"], capsys)
    assert code == 0, err
    traj = load_trajectories(folder / "walk.json")[0]
    assert traj.n_frames == 60 and traj.track.head[-1, 0] == pytest.approx(59 * 0.0333333)
    # the summary line says the camera travels with the walking character, in world metres
    metres = np.linalg.norm(np.diff(traj.world().position, axis=0), axis=-1).sum()
    line = next(line for line in out.splitlines() if line.startswith("sample 1: 60 frames"))
    assert f"{metres:.2f} m in the world" in line, line
    before = sorted(p.name for p in folder.iterdir())
    code, _, err = run_cli([*argv, "-o", "short.json", "--character-track", "short.bvh"], capsys)
    assert code == 2 and len(err) == 1, err
    assert re.search(r"short.bvh: track lasts 1.93\d* s but the shot needs 1.96667 s", err[0]), err
    assert sorted(p.name for p in folder.iterdir()) == before


def test_motion_summary_of_a_camera_locked_to_a_walking_character():
    """A camera at a fixed local frame of a walking character moves 0 frames relative to it:
    the summary says it moves with the character, and how far in the world."""
    n = 31
    head = np.stack([np.linspace(0.0, 3.0, n), np.full(n, 1.62), np.zeros(n)], -1)  # 3 m along +X
    local = np.tile([0.3, 0.1, 1.4, 0.2, 0.0], (n, 1))
    walk = Trajectory(
        local=local, fps=30.0, character_height=1.8, track=CharacterTrack(head, np.zeros(n)),
        motion_length=0,
    )  # fmt: skip
    assert motion_summary(walk) == (
        "camera moves with the character for the whole shot (3.00 m in the world)"
    )
    moving = Trajectory(
        local=local, fps=30.0, character_height=1.8, track=CharacterTrack(head, np.zeros(n)),
        motion_length=20,
    )  # fmt: skip
    assert (
        motion_summary(moving) == "motion 20 frames relative to the character, 3.00 m in the world"
    )
    still = Trajectory(local=local, fps=30.0, character_height=1.8, motion_length=0)
    assert motion_summary(still) == "motion 0 frames"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_generate_and_blend_draw_a_bar_on_a_terminal_only(folder, tiny_run, capsys, monkeypatch):
    model = ["--model", str(tiny_run), *STEPS]
    code, _, err = run_cli(["generate", "The camera pans.", "-o", "a.json", *model], capsys)
    assert code == 0 and err == [], err  # stderr is no terminal: no bar
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert cli_main(["generate", "The camera pans.", "-o", "b.json", *model]) == 0
    assert re.search(r"sampling: +\d+%.*\| *\d/3 ", terminal.getvalue()), terminal.getvalue()
    terminal.truncate(0)
    blend = ["blend", "The camera pans.", "The camera orbits.", "--weights", "0,1", "-o", "c.json"]
    assert cli_main([*blend, *model]) == 0
    assert re.search(r"blending: +\d+%.*\| *\d/6 ", terminal.getvalue()), terminal.getvalue()
    terminal.truncate(0)
    (folder / "shots.yaml").write_text(
        "shots:\n  - prompt: Orbit.\n    frames: 20\n  - prompt: Pan.\n    frames: 20\n"
    )
    assert cli_main(["sequence", "shots.yaml", "-o", "s.json", *model]) == 0
    assert re.search(r"sequence: +\d+%.*\| *\d/6 ", terminal.getvalue()), terminal.getvalue()


def test_evaluate_draws_a_bar_per_protocol(folder, tiny_run, monkeypatch):
    (folder / "eval.yaml").write_text("reference_size: 16\nsampling: {steps: 2}\n")
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    argv = ["evaluate", "keyframe_jerk", "--model", str(tiny_run), "--quick"]
    assert cli_main([*argv, "--replications", "1", "--settings", "eval.yaml", "--out", "r.md"]) == 0
    assert re.search(r"evaluate keyframe_jerk: .*\d+seq", terminal.getvalue()), terminal.getvalue()


def test_the_pipeline_hands_its_sampling_loop_to_progress(tiny_run):
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(str(tiny_run))
    seen = []

    def progress(timesteps):
        for t in timesteps:
            seen.append(t)
            yield t

    a = pipe("The camera pans.", steps=4, seed=1, progress=progress)[0]
    b = pipe("The camera pans.", steps=4, seed=1)[0]
    assert len(seen) == 4 and seen == sorted(seen, reverse=True)
    np.testing.assert_array_equal(a.local, b.local)  # watching changes nothing


def test_progress_counts_steps_and_honours_the_environment(monkeypatch):
    from cinecam.commands.progress import Progress, bars_enabled

    monkeypatch.delenv("CINECAM_PROGRESS", raising=False)
    assert bars_enabled(_Terminal()) and not bars_enabled(io.StringIO())
    monkeypatch.setenv("CINECAM_PROGRESS", "0")
    assert not bars_enabled(_Terminal())
    monkeypatch.setenv("CINECAM_PROGRESS", "1")
    assert bars_enabled(io.StringIO())
    with Progress("job", total=5, stream=io.StringIO()) as bar:
        assert list(bar.steps(range(3))) == [0, 1, 2] and list(bar.steps([7, 8])) == [7, 8]
        assert bar.bar.n == 5
    monkeypatch.setenv("CINECAM_PROGRESS", "0")
    with Progress("job", total=5) as bar:
        assert bar.bar is None and list(bar.steps(range(2))) == [0, 1]


def test_a_kitti_companion_file_is_checked_and_written_with_the_poses(folder, tiny_run, capsys):
    """KITTI writes NAME.intrinsics.txt beside the poses: an existing one is refused before
    anything is generated (nothing written), and a run writes both."""
    (folder / "shot.intrinsics.txt").write_text("mine\n")
    argv = [
        "generate",
        "The camera pushes in.",
        "-o",
        "shot.kitti",
        "--model",
        str(tiny_run),
        *STEPS,
    ]
    code, _, err = run_cli(argv, capsys)
    assert code == 2 and len(err) == 1 and "shot.intrinsics.txt: already exists" in err[0]
    assert sorted(p.name for p in folder.iterdir()) == ["shot.intrinsics.txt"]
    assert (folder / "shot.intrinsics.txt").read_text() == "mine\n"
    code, _, _ = run_cli([*argv, "--overwrite"], capsys)
    assert code == 0 and (folder / "shot.kitti").is_file()
    assert (folder / "shot.intrinsics.txt").read_text() != "mine\n"

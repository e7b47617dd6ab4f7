"""Character track files (JSON, CSV, BVH), resampling, CLI flags and their one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cinecam.cli import main
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.geometry.tracks import (
    heading_quaternion,
    load_track,
    read_character_track,
    read_track_bvh,
)

# Root at (0, 100, 0) cm + channels; Head 50 cm above the root and 10 cm forward.
BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 30 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 20 10
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 10 0
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 100 0 0 0 0 0 0 0 0 0 0
100 100 0 0 0 90 0 0 0 0 0 0
200 100 0 0 0 90 0 0 0 0 0 0
"""


@pytest.fixture
def bvh(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(BVH)
    return path


def test_bvh_known_values(bvh):
    samples = read_track_bvh(bvh)
    assert np.allclose(samples.times_s, [0.0, 0.5, 1.0])
    # Frame 0: no rotation: head = (0, 100 + 30 + 20, 10) cm.
    assert np.allclose(samples.head[0], [0.0, 1.5, 0.1])
    # Frame 1: root moved 100 cm along +X and turned 90 degrees about +Y (faces +X):
    # R_y(90) maps the head's forward offset (0, 0, 10) to (10, 0, 0).
    assert np.allclose(samples.head[1], [1.1, 1.5, 0.0])
    assert np.allclose(samples.heading, [0.0, math.pi / 2, math.pi / 2])


def test_bvh_resampled_to_trajectory_fps(bvh):
    track = read_character_track(bvh, n_frames=5, fps=4.0)  # frames at 0, 0.25, ..., 1.0 s
    assert np.allclose(track.head[:, 0], [0.0, 0.55, 1.1, 1.6, 2.1])
    assert np.allclose(track.heading, [0, math.pi / 4, math.pi / 2, math.pi / 2, math.pi / 2])


def test_bvh_head_joint_and_scale(bvh):
    spine = read_track_bvh(bvh, scale=1.0, head_joint="Spine")
    assert np.allclose(spine.head[0], [0.0, 130.0, 0.0])
    with pytest.raises(InputError, match="no joint named 'Neck'"):
        read_track_bvh(bvh, head_joint="Neck")


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda s: s.replace("HIERARCHY", "HIERARCH"), "line 1: a BVH file starts with"),
        (lambda s: s.replace("OFFSET 0 30 0", "OFFSET 0 thirty 0"), "line 8: 'thirty' is not a number"),
        (lambda s: s.replace("Zrotation Xrotation Yrotation\n  JOINT", "Zrot Xrotation Yrotation\n  JOINT"), "line 5: unknown channel 'Zrot'"),
        (lambda s: s.replace("Frames: 3", "Frames: 4"), "'Frames: 4' but the file has 3 frame lines"),
        (lambda s: s.replace("200 100 0 0 0 90 0 0 0 0 0 0", "200 100 0 0 0 90 0 0 0 0 0"), "line 26: expected 12 numbers, got 11"),
        (lambda s: s.replace("MOTION", "MOTON"), "no MOTION section|unexpected"),
        (lambda s: s.replace("JOINT Head", "JOINT Neck"), "no head joint"),
        (lambda s: s.replace("Frame Time: 0.5", "Frame Time: 0"), "'Frame Time' must be positive"),
    ],
)  # fmt: skip
def test_malformed_bvh_one_line_errors(tmp_path, edit, message):
    path = tmp_path / "bad.bvh"
    path.write_text(edit(BVH))
    with pytest.raises(InputError, match=message) as info:
        load_track(path)
    assert "\n" not in str(info.value) and "bad.bvh" in str(info.value)


def test_json_track_per_frame_and_with_fps(tmp_path):
    path = tmp_path / "t.json"
    frames = [{"head": [i, 1.6, 0], "heading_deg": 10 * i} for i in range(4)]
    path.write_text(json.dumps({"frames": frames}))
    track = read_character_track(path, 3, fps=30)  # per frame: the first 3
    assert np.allclose(track.head[:, 0], [0, 1, 2])
    assert np.allclose(track.heading, np.radians([0, 10, 20]))
    path.write_text(json.dumps({"fps": 10, "frames": frames}))  # 0.3 s long
    track = read_character_track(path, 7, fps=20)  # needs 0.3 s
    assert np.allclose(track.head[:, 0], np.arange(7) / 2)
    with pytest.raises(InputError, match=r"t.json: track lasts 0.3 s but the shot needs 0.35 s"):
        read_character_track(path, 8, fps=20)


def walking_bvh(frames: int, frame_time: str) -> str:
    """A BVH of ``frames`` frames whose root walks +X at 1 m/s (file units: cm), the frame time
    written as ``frame_time`` (e.g. "0.0333333", as exporters round 1/30 s)."""
    step = 100.0 * float(frame_time)
    rows = [f"{step * i:.6f} 100 0 0 0 0 0 0 0 0 0 0" for i in range(frames)]
    head, _ = BVH.split("MOTION")
    return head + f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n" + "\n".join(rows) + "\n"


def test_bvh_of_the_shots_length_with_rounded_frame_time_covers_it(tmp_path):
    """300 frames at 'Frame Time: 0.0333333' last 9.9666567 s; the 300-frame shot at 30 fps
    needs 9.9666667 s: within half a frame, the last sample is held (issue 46)."""
    path = tmp_path / "walk.bvh"
    path.write_text(walking_bvh(300, "0.0333333"))
    track = read_character_track(path, 300, fps=30)
    samples = read_track_bvh(path)
    np.testing.assert_allclose(track.head[-1], samples.head[-1])
    np.testing.assert_allclose(track.head[:, 0], np.arange(300) / 30, atol=1e-5)  # 1 m/s
    # one frame more than the file holds is more than half a frame short: one line
    with pytest.raises(InputError, match=r"walk.bvh: track lasts 9.96666 s but the shot needs 10 s"):
        read_character_track(path, 301, fps=30)


@pytest.mark.parametrize("short_by, covers", [(0.0, True), (0.49, True), (0.51, False), (1.0, False)])
def test_timed_track_covers_within_half_a_frame(tmp_path, short_by, covers):
    path = tmp_path / "t.csv"
    end = (10 - short_by) / 20  # the shot: 11 frames at 20 fps, last at 0.5 s
    path.write_text(f"time_s,head_x,head_y,head_z,heading_deg\n0,0,1.6,0,0\n{end!r},{end!r},1.6,0,0\n")
    if covers:
        track = read_character_track(path, 11, fps=20)
        assert track.head[-1, 0] == pytest.approx(end) and track.head[-2, 0] == pytest.approx(0.45)
    else:
        with pytest.raises(InputError, match="track lasts .* but the shot needs 0.5 s"):
            read_character_track(path, 11, fps=20)


def test_heading_unwrapped_before_interpolation(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("time_s,head_x,head_y,head_z,heading_deg\n0,0,1.6,0,170\n1,0,1.6,0,-170\n")
    track = read_character_track(path, 3, fps=2)
    assert np.allclose(np.degrees(track.heading[1]) % 360, 180)  # through 180, not through 0


def test_csv_track_columns_in_any_order(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("note,heading_deg,head_z,head_y,head_x\na,90,3,2,1\nb,0,0,2,1\n")
    track = read_character_track(path, 2, fps=30)
    assert np.allclose(track.head, [[1, 2, 3], [1, 2, 0]])
    assert np.allclose(track.heading, [math.pi / 2, 0])


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("t.csv", "head_x,head_y,heading_deg\n1,2,3\n", "header lacks column 'head_z'"),
        ("t.csv", "head_x,head_y,head_z,heading_deg\n1,2,x,0\n", "line 2: 'x' is not a number"),
        ("t.csv", "head_x,head_y,head_z,heading_deg\n1,2,3\n", "line 2: expected 4 values, got 3"),
        ("t.csv", "time_s,head_x,head_y,head_z,heading_deg\n0,1,2,3,0\n0,1,2,3,0\n", "times must increase"),
        ("t.json", '{"frames": [{"head": [1, 2], "heading_deg": 0}]}', "frame 0: 'head' must be a list of 3"),
        ("t.json", '{"frames": [{"head": [1, 2, 3]}]}', "'heading_deg' must be a number"),
        ("t.json", '{"frames": [', "not valid JSON"),
        ("t.txt", "1 2 3", "unknown track file type '.txt'"),
    ],
)  # fmt: skip
def test_malformed_tracks_one_line_errors(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError, match=message) as info:
        read_character_track(path, 1, fps=30)
    assert "\n" not in str(info.value)


def test_per_frame_track_shorter_than_shot(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("head_x,head_y,head_z,heading_deg\n0,1.6,0,0\n0,1.6,0,0\n")
    with pytest.raises(InputError, match="t.csv: track has 2 frames but the shot has 3"):
        read_character_track(path, 3, fps=30)


def test_heading_quaternion_turns_front_to_forward():
    from cinecam.geometry.rotations import quaternion_to_matrix

    psi = np.array([0.0, 0.7, -2.0])
    front = quaternion_to_matrix(heading_quaternion(psi)) @ np.array([0.0, 0.0, 1.0])
    assert np.allclose(front, np.stack([np.sin(psi), 0 * psi, np.cos(psi)], -1))


# ----- CLI ----------------------------------------------------------------------------------


@pytest.fixture
def shot(tmp_path):
    path = tmp_path / "shot.txt"
    path.write_text("0.5 0.1 1.5 0.3 -0.1\n" * 4)
    return path


def test_convert_with_bvh_track(shot, bvh, tmp_path):
    out = tmp_path / "shot.json"
    assert (
        main(["convert", str(shot), "-o", str(out), "--fps", "3", "--character-track", str(bvh)])
        == 0
    )
    t = Trajectory.load(out)
    assert np.allclose(t.track.head[:, 0], [0.0, 2 / 3 * 1.1, 1.1 + 1 / 3, 2.1])
    # The camera follows the character: the head stays where the shot asked for it.
    assert np.allclose(t.world().screen(), t.local[:, 3:5], atol=1e-9)


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--fps", "2"], "track lasts 1 s but the shot needs 1.5 s"),
        (["--character-heading", "30"], "either a track file or"),
    ],
)
def test_convert_track_errors_write_nothing(shot, bvh, tmp_path, capsys, flags, message):
    out = tmp_path / "shot.glb"
    rc = main(["convert", str(shot), "-o", str(out), "--character-track", str(bvh), *flags])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and err.count("\n") == 1
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == [
        "shot.txt",
        "walk.bvh",
    ]


def test_convert_unknown_extension_writes_nothing(shot, tmp_path, capsys):
    assert main(["convert", str(shot), "-o", str(tmp_path / "shot.abc")]) == 2
    assert "unknown output format '.abc'" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.txt"]


def test_convert_smooth_reports_jerk(shot, tmp_path, capsys):
    track = tmp_path / "t.csv"
    rng = np.random.default_rng(0)
    rows = [f"{0.05 * i},{1.6 + 0.02 * rng.standard_normal()},0,90" for i in range(40)]
    track.write_text("head_x,head_y,head_z,heading_deg\n" + "\n".join(rows) + "\n")
    shot.write_text("0.5 0.1 1.5 0.3 -0.1\n" * 40)
    out = tmp_path / "s.json"
    rc = main(
        ["convert", str(shot), "-o", str(out), "--character-track", str(track), "--smooth", "0.3"]
    )
    assert rc == 0 and "smoothing 0: jerk" in capsys.readouterr().out
    t = Trajectory.load(out)
    assert np.abs(t.world().screen() - [0.3, -0.1]).max() <= 0.01 + 1e-9

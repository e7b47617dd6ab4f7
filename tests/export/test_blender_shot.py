"""The Blender add-on's plain-Python half (``cinecam_blender/shot.py``, no bpy): reading samples
from 1 with per-frame lenses, and a camera's pinned framing, checked against cinecam's own poses.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cinecam.data.trajectory import save_trajectories

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "cinecam_blender_shot", ROOT / "integrations" / "blender" / "cinecam_blender" / "shot.py"
)
shot = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(shot)
#: cinecam world (+Y up) -> Blender world (+Z up): (x, y, z) -> (x, -z, y).
C = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])


def _quat_wxyz(R: np.ndarray) -> tuple:
    """A rotation matrix as a (w, x, y, z) quaternion (R's trace is > -1 for these cameras)."""
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    if w > 1e-6:
        return (w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                (R[1, 0] - R[0, 1]) / (4 * w))  # fmt: skip
    pytest.skip("a 180-degree rotation")


def test_read_shot_samples_from_1_with_per_frame_lens(tmp_path, make_shot):
    trajs = [make_shot(seed=s, n=9, lens=True) for s in (1, 2)]
    path = tmp_path / "b.json"
    save_trajectories(trajs, path)
    assert shot.count_samples(path) == 2
    data = shot.read_shot(path, 2)
    assert data["sample"] == 2 and data["n_frames"] == 9 and data["n_samples"] == 2
    assert np.abs(np.array(data["fov"]) - trajs[1].fovs).max() < 1e-9
    fov_back = np.degrees(2 * np.arctan(12.0 / np.array(data["lens_mm"])))
    assert np.abs(fov_back - trajs[1].fovs).max() < 1e-9
    assert np.abs(np.array(data["location"]) - trajs[1].world().position @ C.T).max() < 1e-9
    for bad in (0, 3):
        with pytest.raises(shot.ShotError, match=f"sample {bad}: .* holds samples 1 to 2"):
            shot.read_shot(path, bad)
    doc = json.loads(path.read_text())["trajectories"][0]
    (tmp_path / "one.json").write_text(json.dumps(doc))
    with pytest.raises(shot.ShotError, match="holds only sample 1"):
        shot.read_shot(tmp_path / "one.json", 2)


def test_keyframe_from_camera_inverts_cinecam(make_shot):
    """A zoomed, rolled camera around a walking character gives back its local frame and lens."""
    traj = make_shot(seed=5, n=12, lens=True)
    poses, track = traj.world(), traj.character()
    for i in range(traj.n_frames):
        key = shot.keyframe_from_camera(
            tuple(C @ poses.position[i]), _quat_wxyz(C @ poses.rotation[i]), traj.fovs[i],
            traj.aspect, tuple(C @ track.head[i]), float(track.heading[i]),
            traj.character_height,
        )  # fmt: skip
        assert np.abs(np.array(key[:5]) - traj.local[i]).max() < 1e-9
        assert abs(key[5] - traj.fovs[i]) < 1e-9 and abs(key[6] - traj.rolls[i]) < 1e-9
    assert shot.keyframe_argument([1, 0, 2, 0.1, -0.2, 45.0, 0.0]) == "1.0,0.0,2.0,0.1,-0.2"
    assert shot.keyframe_argument([1, 0, 2, 0.1, -0.2, 30.0, 5.0]).endswith(",30.0,5.0")
    with pytest.raises(shot.ShotError, match="behind the camera"):
        shot.keyframe_from_camera((0, 0, 0), (1, 0, 0, 0), 45, 1.5, (0, 0, 1), 0.0, 1.8)

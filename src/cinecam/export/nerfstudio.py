"""nerfstudio ``transforms.json``: per-frame camera-to-world matrices plus pinhole intrinsics.

Selected when the output name ends with ``transforms.json`` (``transforms.json``,
``shot.transforms.json``); any other ``.json`` is cinecam's own format.

Axes and units: nerfstudio's ``transform_matrix`` is the 4x4 camera-to-world matrix in the
OpenGL / Blender camera convention (+X right, +Y up, looking down -Z), which is cinecam's (glTF)
camera convention, so ``transform_matrix = [[R_world_from_camera, position], [0, 0, 0, 1]]``
with no axis flip; the world is cinecam's (right-handed, +Y up, metres). nerfstudio re-centres
and re-orients worlds itself when it loads data, so the world frame is kept as is.

Intrinsics are in pixels for an image of :data:`IMAGE_HEIGHT_PX` rows and
``w = round(h * aspect)`` columns: ``fl_y = (h / 2) / tan(fov_v / 2)`` (so the vertical FOV is
exact), ``fl_x = (w / 2) / (aspect tan(fov_v / 2))`` (equal to fl_y whenever ``w / h`` is the
aspect exactly, e.g. 1920 x 1080 for 16:9), ``cx = w / 2``, ``cy = h / 2``, no distortion
(``camera_model`` "OPENCV" with k1 = k2 = p1 = p2 = 0). ``file_path`` names the frame image a
renderer would write (``images/frame_00000.png``, ...); the images are not part of the export.
Each frame carries its own ``fl_x``, ``fl_y`` (from the frame's vertical FOV) and its ``time``
in seconds. nerfstudio reads a frame's value only when the key is absent at the top level
(``fx_fixed = "fl_x" in meta``), so the top-level ``fl_x`` / ``fl_y`` are written only when
the field of view is the same on every frame; ``cx``, ``cy``, ``w``, ``h`` are always top-level.
Roll is in ``transform_matrix``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text
from cinecam.data.trajectory import Trajectory
from cinecam.geometry.conventions import CONVENTION_ID

#: Image height in pixels used for the intrinsics.
IMAGE_HEIGHT_PX = 1080
#: Output names ending like this select this exporter.
NAME_SUFFIX = "transforms.json"


def camera_to_world(position, rotation) -> np.ndarray:
    """4x4 matrices from positions (N, 3) and rotations world_from_camera (N, 3, 3): (N, 4, 4)."""
    n = len(position)
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = rotation
    m[:, :3, 3] = position
    m[:, 3, 3] = 1.0
    return m


def intrinsics(fov_deg: float, aspect: float, height_px: int = IMAGE_HEIGHT_PX) -> dict:
    """nerfstudio's ``fl_x, fl_y, cx, cy, w, h`` for a vertical FOV (degrees) and an aspect."""
    tv = math.tan(math.radians(fov_deg) / 2.0)
    w = int(round(height_px * aspect))
    return {
        "fl_x": (w / 2.0) / (aspect * tv),
        "fl_y": (height_px / 2.0) / tv,
        "cx": w / 2.0,
        "cy": height_px / 2.0,
        "w": w,
        "h": int(height_px),
    }


def _focal(k: dict) -> dict:
    return {"fl_x": k["fl_x"], "fl_y": k["fl_y"]}


def write_transforms(traj: Trajectory, path: Path) -> None:
    """Write a nerfstudio ``transforms.json``, atomically, after validation."""
    traj.validate()
    poses = traj.world()
    matrices = camera_to_world(poses.position, poses.rotation)
    shared = intrinsics(float(poses.fov_deg[0]), float(traj.aspect))
    if np.ptp(poses.fov_deg) > 0:  # a zoom: per-frame focal lengths only (see the docstring)
        shared = {k: v for k, v in shared.items() if k not in ("fl_x", "fl_y")}
    doc = {
        "camera_model": "OPENCV",
        **shared,
        "k1": 0.0,
        "k2": 0.0,
        "p1": 0.0,
        "p2": 0.0,
        "cinecam": {
            "conventions": CONVENTION_ID,
            "fps": float(traj.fps),
            "fov_deg": float(traj.fov_deg),
            "aspect": float(traj.aspect),
        },
        "frames": [
            {
                "file_path": f"images/frame_{i:05d}.png",
                "time": i / float(traj.fps),
                **_focal(intrinsics(float(poses.fov_deg[i]), float(traj.aspect))),
                "transform_matrix": matrices[i].tolist(),
            }
            for i in range(traj.n_frames)
        ],
    }
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")

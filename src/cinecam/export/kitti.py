"""KITTI-style pose list (the format of KITTI odometry and of the E.T. camera dataset), with
a per-frame intrinsics file beside it.

Selected by the ``.kitti`` extension or a name ending ``.kitti.txt`` (a plain ``.txt`` is the
paper's 5-column format). One line per frame, 12 numbers: the first three rows of the 4x4
camera-to-world matrix, row-major ``r00 r01 r02 tx r10 r11 r12 ty r20 r21 r22 tz``.

Intrinsics: KITTI poses carry no lens, so a second file is written beside the poses, named by
:func:`intrinsics_path` (``shot.kitti`` and ``shot.kitti.txt`` -> ``shot.intrinsics.txt``):
one line per frame, the 9 numbers of the 3x3 pinhole matrix K, row-major
``fx 0 cx 0 fy cy 0 0 1``, in pixels for an image :data:`IMAGE_HEIGHT_PX` rows tall and
``round(h * aspect)`` wide (nerfstudio's intrinsics, :func:`cinecam.export.nerfstudio.intrinsics`);
``fy = (h / 2) / tan(fov_v / 2)`` with the frame's own vertical FOV. Roll is in the rotation.

Axes and units: KITTI and E.T. use OpenCV-style camera axes, +X right, +Y DOWN, +Z FORWARD
(the viewing direction). cinecam's camera is glTF's (+X right, +Y up, looking down -Z), so
``R_world_from_camera_cv = R_world_from_camera_gl @ diag(1, -1, -1)``: the first column is
kept, the second and third flip sign. The translation is the camera position in cinecam's world
(right-handed, +Y up, metres), unchanged. Numbers are written with ``repr``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text
from cinecam.data.trajectory import Trajectory
from cinecam.export.nerfstudio import IMAGE_HEIGHT_PX, intrinsics

#: Camera axes change glTF (+Y up, -Z forward) -> OpenCV (+Y down, +Z forward); its own inverse.
GL_TO_CV = np.diag([1.0, -1.0, -1.0])
#: Output names ending like this (or the ``.kitti`` extension) select this exporter.
NAME_SUFFIX = ".kitti.txt"
#: The intrinsics file's ending, replacing ``.kitti`` / ``.kitti.txt``.
INTRINSICS_SUFFIX = ".intrinsics.txt"


def intrinsics_path(path) -> Path:
    """The per-frame intrinsics file written beside the poses at ``path``."""
    path = Path(path)
    name = path.name
    for ending in (NAME_SUFFIX, ".kitti"):
        if name.lower().endswith(ending):
            return path.with_name(name[: -len(ending)] + INTRINSICS_SUFFIX)
    return path.with_name(name + INTRINSICS_SUFFIX)


def camera_matrices(fov_deg, aspect: float, height_px: int = IMAGE_HEIGHT_PX) -> np.ndarray:
    """Pinhole matrices K (N, 3, 3), pixels, for vertical FOVs ``fov_deg`` (N,) in degrees."""
    out = []
    for fov in np.asarray(fov_deg, np.float64).reshape(-1):
        k = intrinsics(float(fov), float(aspect), height_px)
        out.append([[k["fl_x"], 0.0, k["cx"]], [0.0, k["fl_y"], k["cy"]], [0.0, 0.0, 1.0]])
    return np.array(out)


def kitti_matrices(position, rotation_gl) -> np.ndarray:
    """3x4 OpenCV-axes camera-to-world matrices: (N, 3), (N, 3, 3) -> (N, 3, 4)."""
    rotation_cv = np.asarray(rotation_gl, np.float64) @ GL_TO_CV  # (N, 3, 3)
    return np.concatenate([rotation_cv, np.asarray(position, np.float64)[:, :, None]], -1)


def _lines(rows: np.ndarray) -> str:
    return "".join(" ".join(repr(float(v)) for v in r) + "\n" for r in rows)


def write_kitti(traj: Trajectory, path: Path) -> None:
    """Write one trajectory as a KITTI pose list and its intrinsics file (see the module
    docstring), each atomically, after validation."""
    traj.validate()
    poses = traj.world()
    rows = kitti_matrices(poses.position, poses.rotation).reshape(traj.n_frames, 12)  # (N, 12)
    k = camera_matrices(poses.fov_deg, traj.aspect)  # (N, 3, 3)
    atomic_write_text(intrinsics_path(path), _lines(k.reshape(traj.n_frames, 9)))
    atomic_write_text(path, _lines(rows))

"""``.chan``: the Nuke / Houdini / Maya camera channel text format.

One line per frame, eight whitespace-separated numbers::

    frame  tx ty tz  rx ry rz  vfov

- ``frame``: cinecam frame index + :data:`FIRST_FRAME` (1, as Nuke and Blender count).
- ``tx ty tz``: camera position in metres, in cinecam's world axes (right-handed, +Y up). Nuke,
  Houdini and Maya are +Y up with cameras looking down -Z, as cinecam is, so nothing is
  converted; a Maya scene in centimetres should scale the camera's parent by 100.
- ``rx ry rz``: Euler angles in DEGREES, rotation order **ZXY** (Nuke's Camera default): rotate
  about Z first, then X, then Y, i.e. ``R_world_from_camera = R_y(ry) @ R_x(rx) @ R_z(rz)``
  about the fixed world axes. That is cinecam's own camera rotation
  ``R = R_y(yaw) @ R_x(pitch) @ R_z(roll)`` (:mod:`cinecam.geometry.conventions`), so
  ``rx = pitch``, ``ry = yaw`` and ``rz = roll``. Importers must use the same order: Nuke's Camera
  uses ZXY by default; choose ZXY in Blender's chan add-on, Houdini or Maya. ``ry`` is
  unwrapped over the shot so an orbit does not spin back through 360 degrees between frames.
- ``vfov``: the frame's vertical field of view in degrees (the "angle_y" column of Blender's
  chan add-on, from which importers set the lens for a given vertical aperture).

Numbers are written with ``repr`` (full float64 precision).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text
from cinecam.data.trajectory import Trajectory
from cinecam.geometry.rotations import matrix_to_yaw_pitch_roll, yaw_pitch_roll_to_matrix

#: Frame number written for cinecam frame 0.
FIRST_FRAME = 1


def euler_zxy_to_matrix(rx, ry, rz) -> np.ndarray:
    """``R_y(ry) @ R_x(rx) @ R_z(rz)`` from radians; (...,) each -> (..., 3, 3): cinecam's own
    yaw, pitch, roll (:func:`cinecam.geometry.rotations.yaw_pitch_roll_to_matrix`)."""
    return yaw_pitch_roll_to_matrix(ry, rx, rz)


def matrix_to_euler_zxy(R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`euler_zxy_to_matrix`: (rx, ry, rz) in radians, each (...,); rx is in
    [-pi/2, pi/2], and at the gimbal lock (the camera looking straight up or down) rz is 0
    (:func:`cinecam.geometry.rotations.matrix_to_yaw_pitch_roll`)."""
    ry, rx, rz = matrix_to_yaw_pitch_roll(R)
    return rx, ry, rz


def write_chan(traj: Trajectory, path: Path) -> None:
    """Write one trajectory as a ``.chan`` file, atomically, after validation."""
    traj.validate()
    poses = traj.world()
    rx, ry, rz = matrix_to_euler_zxy(poses.rotation)
    ry = np.unwrap(ry)  # continuous yaw: keyframe interpolation never spins through 360
    lines = []
    for i in range(traj.n_frames):
        values = [*poses.position[i], *np.degrees([rx[i], ry[i], rz[i]]), poses.fov_deg[i]]
        lines.append(f"{i + FIRST_FRAME} " + " ".join(repr(float(v)) for v in values))
    atomic_write_text(path, "\n".join(lines) + "\n")

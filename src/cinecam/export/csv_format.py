"""CSV export: one row per frame, every quantity a spreadsheet or a game engine script needs.

Columns (a header row names them)::

    frame, time_s,                       frame index from 0; time = frame / fps, seconds
    x, y, z, px, py,                     the local 5-DoF frame (character heights, screen [-1, 1])
    cam_x, cam_y, cam_z,                 world camera position, metres
    qx, qy, qz, qw,                      rotation world_from_camera, x y z w (glTF camera axes)
    fov_deg, roll_deg,                   the frame's vertical field of view and roll, degrees
    head_x, head_y, head_z,              world head centre (the look-at target), metres
    heading_deg                          character heading, degrees (faces (sin psi, 0, cos psi))

Axes and units are cinecam's own (:mod:`cinecam.geometry.conventions`): world right-handed, +Y
up, metres; camera +X right, +Y up, looking down -Z; the quaternion includes the roll (positive:
the camera's top turns left). Nothing is converted. Numbers are written
with ``repr`` (full float64 precision), so a re-read gives back the exact values.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from cinecam.atomic import atomic_write_text
from cinecam.data.trajectory import Trajectory

COLUMNS = (
    "frame",
    "time_s",
    "x",
    "y",
    "z",
    "px",
    "py",
    "cam_x",
    "cam_y",
    "cam_z",
    "qx",
    "qy",
    "qz",
    "qw",
    "fov_deg",
    "roll_deg",
    "head_x",
    "head_y",
    "head_z",
    "heading_deg",
)


def write_csv(traj: Trajectory, path: Path) -> None:
    """Write one trajectory as CSV (header + one row per frame), atomically, after validation."""
    traj.validate()
    poses, track = traj.world(), traj.character()
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for i in range(traj.n_frames):
        row = [
            i,
            i / float(traj.fps),
            *traj.local[i],
            *poses.position[i],
            *poses.quaternion[i],
            traj.fovs[i],
            traj.rolls[i],
            *track.head[i],
            math.degrees(track.heading[i]),
        ]
        writer.writerow([row[0], *(repr(float(v)) for v in row[1:])])
    atomic_write_text(path, buf.getvalue())

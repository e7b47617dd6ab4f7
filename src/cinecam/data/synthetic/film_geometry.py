"""Camera orientation with a per-frame lens and a moving character, vectorised (film grammar).

The film grammar and the move checks (:mod:`cinecam.eval.moves`) need, for every frame, the
camera's rotation given the five local numbers, the lens (fov_deg, roll_deg) and the character's
track; and the inverse: the head's screen position for a camera turned by a given yaw, pitch and
roll. This module batches :mod:`cinecam.geometry.camera`'s solve and projection (per-frame fov
and roll) over (sequences, frames) and maps between the shot frame and the local frames.

Frame used here ("shot frame", right-handed, units of character height h): the WORLD axes of a
character whose first-frame head is at the origin with heading 0 (CONTRACT42): X = -x_local (the
character's right is world -X), Y = up, Z = forward. A local point p of a frame whose character
head is at t (first-frame local coordinates) with heading change dpsi maps to
``head + p.x right + p.y up + p.z forward`` with right = (-cos dpsi, 0, sin dpsi) and forward =
(sin dpsi, 0, cos dpsi) in shot coordinates.

Camera rotation: ``R = R_y(yaw) @ R_x(pitch) @ R_z(roll)`` (camera axes +X right, +Y up, looking
down -Z); yaw > 0 turns the view to the camera's left, pitch > 0 looks up, roll > 0 turns the
camera counter-clockwise seen from behind it. Arrays are float64; shapes (..., F) / (..., F, 3).
"""

from __future__ import annotations

import numpy as np

from cinecam.geometry.camera import project_with_depth, solve_orientation
from cinecam.geometry.conventions import DEFAULT_ASPECT, SCREEN_LIMIT  # noqa: F401 (re-export)
from cinecam.geometry.rotations import yaw_pitch_roll_to_matrix


def tan_halves(fov_deg, aspect: float = DEFAULT_ASPECT) -> tuple[np.ndarray, np.ndarray]:
    """(tan_half_h, tan_half_v) of vertical fovs in degrees (any shape)."""
    tv = np.tan(np.radians(np.asarray(fov_deg, np.float64)) / 2.0)
    return aspect * tv, tv


def head_in_shot(track: np.ndarray) -> np.ndarray:
    """(..., 3) head positions in shot coordinates from a (..., 4) track (x, y, z, dpsi)."""
    t = np.asarray(track, np.float64)
    return np.stack([-t[..., 0], t[..., 1], t[..., 2]], axis=-1)


def character_axes_shot(dpsi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(right, forward), each (..., 3), of a character turned by ``dpsi`` (radians)."""
    c, s = np.cos(dpsi), np.sin(dpsi)
    z = np.zeros_like(c)
    return np.stack([-c, z, s], axis=-1), np.stack([s, z, c], axis=-1)


def camera_in_shot(local: np.ndarray, track: np.ndarray) -> np.ndarray:
    """(..., 3) camera positions in shot coordinates from local (..., 5) and track (..., 4)."""
    local = np.asarray(local, np.float64)
    right, fwd = character_axes_shot(np.asarray(track, np.float64)[..., 3])
    up = np.array([0.0, 1.0, 0.0])
    return (
        head_in_shot(track) + local[..., 0:1] * right + local[..., 1:2] * up + local[..., 2:3] * fwd
    )


def local_from_shot(cam: np.ndarray, track: np.ndarray) -> np.ndarray:
    """(..., 3) local (x, y, z) of shot-frame camera positions, relative to the current head."""
    rel = np.asarray(cam, np.float64) - head_in_shot(track)
    right, fwd = character_axes_shot(np.asarray(track, np.float64)[..., 3])
    return np.stack([(rel * right).sum(-1), rel[..., 1], (rel * fwd).sum(-1)], axis=-1)


def rotation(yaw, pitch, roll) -> np.ndarray:
    """(..., 3, 3) ``R_y(yaw) @ R_x(pitch) @ R_z(roll)`` from angles in radians (any shape):
    :func:`cinecam.geometry.rotations.yaw_pitch_roll_to_matrix`."""
    return yaw_pitch_roll_to_matrix(yaw, pitch, roll)


def project(point, cam, R, fov_deg, aspect: float = DEFAULT_ASPECT):
    """Screen (px, py) and depth of shot-frame points seen by cameras (cam, R), batched over any
    leading shape (:func:`cinecam.geometry.camera.project_with_depth` per frame).

    Args:
        point, cam: (..., 3); R: (..., 3, 3); fov_deg: scalar or (...) vertical fov in degrees.

    Returns:
        (px, py, depth), each (...); depth > 0 in front of the camera.
    """
    cam = np.asarray(cam, np.float64)
    shape = cam.shape[:-1]
    point = np.broadcast_to(np.asarray(point, np.float64), cam.shape).reshape(-1, 3)
    R = np.broadcast_to(np.asarray(R, np.float64), shape + (3, 3)).reshape(-1, 3, 3)
    fov = np.broadcast_to(np.asarray(fov_deg, np.float64), shape).reshape(-1)
    screen, depth = project_with_depth(point, cam.reshape(-1, 3), R, fov, aspect)
    return screen[:, 0].reshape(shape), screen[:, 1].reshape(shape), depth.reshape(shape)


def solve_yaw_pitch(cam, head, px, py, fov_deg, roll_deg, fallback_yaw=0.0, aspect=DEFAULT_ASPECT):
    """Yaw and pitch (radians) that put ``head`` at (px, py) of a camera at ``cam`` with the
    given fov and roll: :func:`cinecam.geometry.camera.solve_orientation`, batched over any
    leading shape.

    Args:
        cam, head: (..., 3) shot-frame positions; px, py, fov_deg, roll_deg, fallback_yaw:
            scalars or (...).

    Returns:
        (yaw, pitch), each (...); pitch in [-pi/2, pi/2]; where the view is vertical, yaw is
        ``fallback_yaw``.
    """
    cam = np.asarray(cam, np.float64)
    shape = cam.shape[:-1]

    def flat(v):
        return np.broadcast_to(np.asarray(v, np.float64), shape).reshape(-1)

    head = np.broadcast_to(np.asarray(head, np.float64), cam.shape).reshape(-1, 3)
    screen = np.stack([flat(px), flat(py)], axis=-1)
    yaw, pitch = solve_orientation(
        cam.reshape(-1, 3),
        head,
        screen,
        flat(fov_deg),
        aspect,
        fallback_yaw=flat(fallback_yaw),
        roll=np.radians(flat(roll_deg)),
    )
    return yaw.reshape(shape), pitch.reshape(shape)

"""Camera orientation with a per-frame lens and a moving character, vectorised (film grammar).

The film grammar and the move checks (:mod:`cinecam.eval.moves`) need, for every frame, the
camera's rotation given the five local numbers, the lens (fov_deg, roll_deg) and the character's
track; and the inverse: the head's screen position for a camera turned by a given yaw, pitch and
roll. The lead's :mod:`cinecam.geometry.camera` solve is roll-free with one scalar fov, so this
module holds a batched version with per-frame fov and roll (same maths; written here because the
geometry layer is not this module's to edit).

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

import math

import numpy as np

from cinecam.geometry.conventions import DEFAULT_ASPECT, wrap_angle

#: The head's screen position is kept inside |px|, |py| <= this (CONTRACT42 SCREEN_LIMIT).
SCREEN_LIMIT = 4.0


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
    """(..., 3, 3) ``R_y(yaw) @ R_x(pitch) @ R_z(roll)`` from angles in radians (any shape)."""
    yaw, pitch, roll = np.broadcast_arrays(
        np.asarray(yaw, np.float64), np.asarray(pitch, np.float64), np.asarray(roll, np.float64)
    )
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    out = np.empty(yaw.shape + (3, 3))
    out[..., 0, 0] = cy * cr + sy * sp * sr
    out[..., 0, 1] = -cy * sr + sy * sp * cr
    out[..., 0, 2] = sy * cp
    out[..., 1, 0] = cp * sr
    out[..., 1, 1] = cp * cr
    out[..., 1, 2] = -sp
    out[..., 2, 0] = -sy * cr + cy * sp * sr
    out[..., 2, 1] = sy * sr + cy * sp * cr
    out[..., 2, 2] = cy * cp
    return out


def project(point, cam, R, fov_deg, aspect: float = DEFAULT_ASPECT):
    """Screen (px, py) and depth of shot-frame points seen by cameras (cam, R).

    Args:
        point, cam: (..., 3); R: (..., 3, 3); fov_deg: (...) vertical fov in degrees.

    Returns:
        (px, py, depth), each (...); depth > 0 in front of the camera.
    """
    pc = np.einsum("...ji,...j->...i", R, np.asarray(point) - np.asarray(cam))  # R^T (p - c)
    depth = -pc[..., 2]
    th, tv = tan_halves(fov_deg, aspect)
    safe = np.where(np.abs(depth) > 1e-12, depth, 1e-12)
    return pc[..., 0] / safe / th, -pc[..., 1] / safe / tv, depth


def solve_yaw_pitch(cam, head, px, py, fov_deg, roll_deg, fallback_yaw=0.0, aspect=DEFAULT_ASPECT):
    """Yaw and pitch (radians) that put ``head`` at (px, py) of a camera at ``cam`` with the
    given fov and roll: the roll-free closed form of :mod:`cinecam.geometry.camera` applied to
    the pixel ray turned by the roll (``R_y R_x (R_z r) = v``).

    Args:
        cam, head: (..., 3) shot-frame positions; px, py, fov_deg, roll_deg, fallback_yaw: (...).

    Returns:
        (yaw, pitch), each (...); pitch in [-pi/2, pi/2]; where the view is vertical, yaw is
        ``fallback_yaw``.
    """
    th, tv = tan_halves(fov_deg, aspect)
    r = np.stack([px * th, -py * tv, -np.ones_like(th * px)], axis=-1)
    r = r / np.linalg.norm(r, axis=-1, keepdims=True)
    c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
    rx = c * r[..., 0] - s * r[..., 1]
    ry = s * r[..., 0] + c * r[..., 1]
    rz = r[..., 2]
    v = np.asarray(head, np.float64) - np.asarray(cam, np.float64)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)
    amp = np.hypot(ry, rz)
    a = np.arctan2(rz, ry)
    u = np.clip(v[..., 1] / amp, -1.0, 1.0)
    half = np.arctan2(np.sqrt(np.maximum(1.0 - u * u, 0.0)), u)
    p1, p2 = wrap_angle(-a - half), wrap_angle(-a + half)
    pitch = np.clip(np.where(np.abs(p1) <= np.abs(p2), p1, p2), -math.pi / 2, math.pi / 2)
    ray_z = np.sin(pitch) * ry + np.cos(pitch) * rz
    yaw = np.arctan2(v[..., 0], v[..., 2]) - np.arctan2(rx, ray_z)
    horizontal = np.hypot(v[..., 0], v[..., 2]) > 1e-9
    yaw = np.where(horizontal, yaw, np.broadcast_to(fallback_yaw, yaw.shape))
    return wrap_angle(yaw), pitch

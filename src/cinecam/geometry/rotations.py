"""Camera rotations: yaw / pitch <-> rotation matrix <-> quaternion, batched numpy.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
- Every matrix here is ``R_world_from_camera``: it maps camera axes (glTF: +X right, +Y up,
  looking down -Z) to world axes (right-handed, +Y up). Its columns are the camera's right, up
  and backward (+Z) directions in world coordinates.
- A roll-free camera is ``R_world_from_camera = R_y(yaw) @ R_x(pitch)``: first pitch about the
  camera's +X (pitch > 0 looks up), then yaw about world +Y. yaw = 0, pitch = 0 looks down world
  -Z; yaw > 0 turns the view towards -X (counter-clockwise seen from above).
- Quaternions are ``[x, y, z, w]`` (glTF / scipy order), unit length, sign chosen with w >= 0.
- Angles are radians; shapes are batch-first, any leading shape ``...`` is allowed.
"""

from __future__ import annotations

import numpy as np

from cinecam.errors import InputError


def _as_matrices(R) -> np.ndarray:
    R = np.asarray(R, np.float64)
    if R.shape[-2:] != (3, 3):
        raise InputError(f"rotation matrices must have shape (..., 3, 3), got {R.shape}")
    return R


def rot_x(angle) -> np.ndarray:
    """Rotation about +X by ``angle`` radians; shape (...,) -> (..., 3, 3)."""
    a = np.asarray(angle, np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([one, zero, zero], -1),
            np.stack([zero, c, -s], -1),
            np.stack([zero, s, c], -1),
        ],
        -2,
    )


def rot_y(angle) -> np.ndarray:
    """Rotation about +Y by ``angle`` radians; shape (...,) -> (..., 3, 3)."""
    a = np.asarray(angle, np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([c, zero, s], -1),
            np.stack([zero, one, zero], -1),
            np.stack([-s, zero, c], -1),
        ],
        -2,
    )


def rot_z(angle) -> np.ndarray:
    """Rotation about +Z by ``angle`` radians; shape (...,) -> (..., 3, 3)."""
    a = np.asarray(angle, np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([c, -s, zero], -1),
            np.stack([s, c, zero], -1),
            np.stack([zero, zero, one], -1),
        ],
        -2,
    )


def yaw_pitch_roll_to_matrix(yaw, pitch, roll) -> np.ndarray:
    """``R_world_from_camera = R_y(yaw) @ R_x(pitch) @ R_z(roll)``; all radians, broadcast
    together, (...,) -> (..., 3, 3). roll > 0 turns the camera counter-clockwise about its view
    axis as seen from behind it (see :mod:`cinecam.geometry.conventions`)."""
    yaw, pitch, roll = np.broadcast_arrays(
        np.asarray(yaw, np.float64), np.asarray(pitch, np.float64), np.asarray(roll, np.float64)
    )
    return rot_y(yaw) @ rot_x(pitch) @ rot_z(roll)


def matrix_to_yaw_pitch_roll(R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`yaw_pitch_roll_to_matrix`: (yaw, pitch, roll), each (...,) radians.

    pitch is in [-pi/2, pi/2], yaw and roll in [-pi, pi]. Looking straight up or down (pitch
    +-pi/2) yaw and roll turn about the same axis; there roll is reported as 0 and yaw carries
    the whole turn (read from the camera's right vector).
    """
    R = _as_matrices(R)
    # R[1] = (cos p sin r, cos p cos r, -sin p); R[0, 2] = sin y cos p; R[2, 2] = cos y cos p.
    cos_p = np.hypot(R[..., 1, 0], R[..., 1, 1])
    pitch = np.arctan2(-R[..., 1, 2], cos_p)
    locked = cos_p < 1e-12
    roll = np.where(locked, 0.0, np.arctan2(R[..., 1, 0], R[..., 1, 1]))
    yaw = np.where(
        locked, np.arctan2(-R[..., 2, 0], R[..., 0, 0]), np.arctan2(R[..., 0, 2], R[..., 2, 2])
    )
    return yaw, pitch, roll


def yaw_pitch_to_matrix(yaw, pitch) -> np.ndarray:
    """``R_world_from_camera = R_y(yaw) @ R_x(pitch)`` (roll 0).

    Args:
        yaw: (...,) radians about world +Y.
        pitch: (...,) radians about the camera's +X, > 0 looks up; broadcast with ``yaw``.

    Returns:
        (..., 3, 3) float64 rotation matrices.
    """
    yaw, pitch = np.broadcast_arrays(np.asarray(yaw, np.float64), np.asarray(pitch, np.float64))
    return rot_y(yaw) @ rot_x(pitch)


def matrix_to_yaw_pitch(R) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`yaw_pitch_to_matrix` for roll-free rotations.

    Yaw is read from the camera's right vector (first column), which stays horizontal for any
    pitch, so a camera looking straight up or down still has a defined yaw. Any roll in ``R`` is
    ignored (use :func:`matrix_roll` to measure it).

    Args:
        R: (..., 3, 3) rotation matrices world_from_camera.

    Returns:
        (yaw, pitch), each (...,) radians in [-pi, pi].
    """
    R = _as_matrices(R)
    yaw = np.arctan2(-R[..., 2, 0], R[..., 0, 0])
    # Row 1 of R_y(yaw) @ R_x(pitch) is (0, cos pitch, -sin pitch).
    pitch = np.arctan2(-R[..., 1, 2], R[..., 1, 1])
    return yaw, pitch


def matrix_roll(R) -> np.ndarray:
    """Tilt of the camera's right vector out of the horizontal (radians, (...,)); equals the
    roll of :func:`matrix_to_yaw_pitch_roll` only at pitch 0."""
    R = _as_matrices(R)
    right = R[..., :, 0]  # (..., 3)
    horizontal = np.hypot(right[..., 0], right[..., 2])
    return np.arctan2(right[..., 1], horizontal)


def matrix_to_quaternion(R) -> np.ndarray:
    """Rotation matrices to unit quaternions ``[x, y, z, w]`` with w >= 0 (Shepperd's method).

    Args:
        R: (..., 3, 3) rotation matrices.

    Returns:
        (..., 4) float64 quaternions, x y z w.
    """
    R = _as_matrices(R)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # Four candidate forms; each is well conditioned when its pivot (4 q_i^2) is the largest.
    pivots = np.stack(
        [
            1.0 + m00 - m11 - m22,
            1.0 - m00 + m11 - m22,
            1.0 - m00 - m11 + m22,
            1.0 + m00 + m11 + m22,
        ],
        -1,
    )  # (..., 4): 4 x^2, 4 y^2, 4 z^2, 4 w^2
    d21, d02, d10 = (
        R[..., 2, 1] - R[..., 1, 2],
        R[..., 0, 2] - R[..., 2, 0],
        R[..., 1, 0] - R[..., 0, 1],
    )
    s01, s02, s12 = (
        R[..., 0, 1] + R[..., 1, 0],
        R[..., 0, 2] + R[..., 2, 0],
        R[..., 1, 2] + R[..., 2, 1],
    )
    candidates = np.stack(
        [
            np.stack([pivots[..., 0], s01, s02, d21], -1),
            np.stack([s01, pivots[..., 1], s12, d02], -1),
            np.stack([s02, s12, pivots[..., 2], d10], -1),
            np.stack([d21, d02, d10, pivots[..., 3]], -1),
        ],
        -2,
    )  # (..., 4 candidates, 4 components), each = 4 q_i * q
    best = np.argmax(pivots, axis=-1)  # (...,)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]  # (..., 4)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def quaternion_to_matrix(q) -> np.ndarray:
    """Quaternions ``[x, y, z, w]`` (normalised here) to rotation matrices.

    Args:
        q: (..., 4) quaternions, x y z w; must not be zero.

    Returns:
        (..., 3, 3) float64 rotation matrices.
    """
    q = np.asarray(q, np.float64)
    if q.shape[-1:] != (4,):
        raise InputError(f"quaternions must have shape (..., 4), got {q.shape}")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm < 1e-12):
        raise InputError("quaternions must be finite and non-zero")
    x, y, z, w = np.moveaxis(q / norm, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def yaw_pitch_to_quaternion(yaw, pitch) -> np.ndarray:
    """Quaternions ``[x, y, z, w]`` of ``R_y(yaw) @ R_x(pitch)``; (...,) -> (..., 4)."""
    yaw, pitch = np.broadcast_arrays(np.asarray(yaw, np.float64), np.asarray(pitch, np.float64))
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    # Hamilton product q_y(yaw) * q_x(pitch), q_y = (0, sy, 0, cy), q_x = (sp, 0, 0, cp).
    q = np.stack([cy * sp, sy * cp, -sy * sp, cy * cp], -1)
    return np.where(q[..., 3:4] < 0.0, -q, q)

"""The camera: closed-form screen-position solve and forward projection.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
- Camera axes are glTF's: +X right, +Y up, looking down -Z. ``R_world_from_camera`` maps camera
  axes to world axes: ``R_y(yaw) @ R_x(pitch) @ R_z(roll)``, pitch > 0 looks up, roll > 0 turns
  the camera counter-clockwise about its view axis as seen from behind it.
- A camera-space point (xc, yc, zc) with depth ``-zc > 0`` projects to
  ``px = (xc / -zc) / tan_half_h`` and ``py = -(yc / -zc) / tan_half_v``: px grows to the right,
  py grows DOWNWARDS, and [-1, 1] spans the image. The FOV is vertical, ``tan_half_h =
  aspect * tan_half_v``.

The FOV and the roll may differ per frame (arrays of shape (N,)).

The solve
---------
To see the target (head) at screen (px, py) the camera-space ray through that pixel,
``r = normalize(px tan_half_h, -py tan_half_v, -1)``, must map to the unit world direction
``v = normalize(head - camera)``. The roll is given, so the ray of the unrolled camera is
``r' = R_z(roll) r`` and ``R_y(yaw) R_x(pitch) r' = v``; pitch alone sets its world height:
``cos(p) r_y - sin(p) r_z = v_y``. Writing the left side as ``A cos(p + a)`` with
``A = sqrt(r_y^2 + r_z^2) = sqrt(1 - r_x^2)`` and ``a = atan2(r_z, r_y)`` gives
``p = -a +- acos(v_y / A)``; of the two we keep the one with the smaller |pitch|. Yaw then turns the ray's horizontal part onto v's horizontal part.

(below, r stands for r').

Degenerate cases (all give finite values, never NaN):
- camera at the head (distance below :data:`MIN_DISTANCE_M`): :class:`InputError`.
- camera straight above or below the head (v has no horizontal part): yaw cannot be read from
  v and is set to ``fallback_yaw`` (the caller's choice, e.g. the character's heading, which is
  the limit of a front view).
- unreachable framing, ``|v_y| > A``: with roll 0 no pitch can place the head at that height of
  the image for that px (e.g. px near +-1 with a near-vertical view). ``v_y / A`` is clipped to
  [-1, 1], which gives the pitch that brings the head closest; the framing is then approximate.
- a pitch past +-pi/2 (the head high in the image while looking almost straight down, or low
  while looking up) would turn the camera upside down; pitch is clipped to [-pi/2, pi/2] and
  the framing is approximate. Neither case occurs in the SPEC's ranges
  (phi in [0.25 pi, 0.75 pi]). :func:`framing_reachable` says which frames are exact. A top shot
  (camera straight above the head, head at the image centre) is exact at pitch -pi/2.
"""

from __future__ import annotations

import numpy as np

from cinecam.errors import InputError
from cinecam.geometry.conventions import (
    DEFAULT_ASPECT,
    DEFAULT_FOV_DEG,
    tan_half_fov_array,
    wrap_angle,
)
from cinecam.geometry.rotations import rot_z

#: Camera-to-target distances (metres, or the caller's length unit) below this are an error.
MIN_DISTANCE_M = 1e-9
#: A view direction whose horizontal part is shorter than this (unit vector) counts as vertical.
VERTICAL_EPS = 1e-12


def _points(a, name: str) -> np.ndarray:
    a = np.asarray(a, np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has a non-finite value (NaN or inf)")
    return a


def _per_frame(value, n: int, name: str) -> np.ndarray:
    """A scalar or (n,) array as float64 (n,)."""
    if isinstance(value, bool | str | bytes):
        raise InputError(f"{name} must be a number or one number per frame, got {value!r:.40}")
    try:
        arr = np.asarray(value, np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or one number per frame") from None
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise InputError(f"{name} must be one number or {n} (one per frame), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} has a non-finite value (NaN or inf)")
    return arr


def pixel_rays(screen, fov_deg=DEFAULT_FOV_DEG, aspect: float = DEFAULT_ASPECT):
    """Unit camera-space rays through normalised screen positions.

    Args:
        screen: (N, 2) (px, py), px right-positive, py down-positive.
        fov_deg: vertical field of view in degrees, a scalar or (N,) per frame.
        aspect: width / height.

    Returns:
        (N, 3) unit vectors in camera axes (+X right, +Y up, -Z forward), all with z < 0.
    """
    screen = np.asarray(screen, np.float64)
    if screen.ndim != 2 or screen.shape[1] != 2:
        raise InputError(f"screen must have shape (N, 2), got {screen.shape}")
    if not np.all(np.isfinite(screen)):
        raise InputError("screen has a non-finite value (NaN or inf)")
    th, tv = tan_half_fov_array(_per_frame(fov_deg, len(screen), "fov"), aspect)
    rays = np.stack(
        [screen[:, 0] * th, -screen[:, 1] * tv, -np.ones(len(screen))], axis=-1
    )  # (N, 3)
    return rays / np.linalg.norm(rays, axis=-1, keepdims=True)


def _view_directions(cam_world, head_world) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions camera -> head (N, 3) and their horizontal lengths (N,)."""
    v = head_world - cam_world  # (N, 3)
    dist = np.linalg.norm(v, axis=-1)
    bad = np.flatnonzero(~(dist >= MIN_DISTANCE_M))
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"frame {i}: camera is {dist[i]:.3g} from the target (must be at least {MIN_DISTANCE_M})"
        )
    v = v / dist[:, None]
    return v, np.hypot(v[:, 0], v[:, 2])


def _solve(cam_world, head_world, screen, fov_deg, aspect, fallback_yaw, roll=0.0):
    """(yaw, pitch, exact): the solve of the module docstring; exact (N,) bool; roll radians."""
    cam_world = _points(cam_world, "camera positions")
    head_world = _points(head_world, "target positions")
    r = pixel_rays(screen, fov_deg, aspect)  # (N, 3)
    r = np.einsum("nij,nj->ni", rot_z(_per_frame(roll, len(r), "roll")), r)  # unrolled rays
    if not (len(cam_world) == len(head_world) == len(r)):
        raise InputError(
            f"camera, target and screen counts differ: {len(cam_world)}, {len(head_world)}, {len(r)}"
        )
    v, v_horizontal = _view_directions(cam_world, head_world)

    # 1. pitch: cos(p) r_y - sin(p) r_z = v_y, i.e. A cos(p + a) = v_y.
    amp = np.hypot(r[:, 1], r[:, 2])  # A = sqrt(1 - r_x^2) > 0 since r_z != 0
    a = np.arctan2(r[:, 2], r[:, 1])
    ratio = v[:, 1] / amp
    u = np.clip(ratio, -1.0, 1.0)  # clipped where no pitch reaches v_y
    half = np.arctan2(np.sqrt(np.maximum(1.0 - u * u, 0.0)), u)  # acos(u), better conditioned
    p1 = wrap_angle(-a - half)
    p2 = wrap_angle(-a + half)
    pitch = np.where(np.abs(p1) <= np.abs(p2), p1, p2)
    # 2. an upright camera (world up_y = cos(pitch) >= 0) cannot tilt past the vertical.
    upright = np.abs(pitch) <= np.pi / 2
    pitch = np.clip(pitch, -np.pi / 2, np.pi / 2)
    exact = (np.abs(ratio) <= 1.0 + 1e-12) & upright

    # 3. yaw: R_y(yaw) adds yaw to atan2(x, z); turn the pitched ray's horizontal part onto v's.
    ray_z = np.sin(pitch) * r[:, 1] + np.cos(pitch) * r[:, 2]  # z of R_x(pitch) @ r
    yaw = np.arctan2(v[:, 0], v[:, 2]) - np.arctan2(r[:, 0], ray_z)
    fallback = np.broadcast_to(np.asarray(fallback_yaw, np.float64), yaw.shape)
    yaw = np.where(v_horizontal > VERTICAL_EPS, yaw, fallback)
    return wrap_angle(yaw), pitch, exact


def solve_orientation(
    cam_world,
    head_world,
    screen,
    fov_deg=DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
    fallback_yaw=0.0,
    roll=0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form orientation with a given roll that puts ``head_world`` at ``screen``.

    Args:
        cam_world: (N, 3) camera positions (world axes, any length unit).
        head_world: (N, 3) look-at target positions, same unit.
        screen: (N, 2) desired normalised screen position (px, py) of the target.
        fov_deg: vertical field of view in degrees, scalar or (N,).
        aspect: width / height.
        fallback_yaw: scalar or (N,) yaw in radians used where the camera is straight above or
            below the target and yaw is free.
        roll: scalar or (N,) roll in radians (0: an upright camera).

    Returns:
        (yaw, pitch): each (N,) float64 radians,
        ``R_world_from_camera = R_y(yaw) @ R_x(pitch) @ R_z(roll)``,
        yaw in [-pi, pi), pitch in [-pi/2, pi/2] (the camera stays upright). Where the framing
        is unreachable (see :func:`framing_reachable`) the result is the closest upright camera.

    Raises:
        InputError: bad shapes, non-finite values, or a camera at the target.
    """
    yaw, pitch, _ = _solve(cam_world, head_world, screen, fov_deg, aspect, fallback_yaw, roll)
    return yaw, pitch


def framing_reachable(
    cam_world,
    head_world,
    screen,
    fov_deg=DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
    roll=0.0,
) -> np.ndarray:
    """(N,) bool: True where :func:`solve_orientation` frames the target exactly.

    False where no upright camera (pitch within +-pi/2) with that roll at that position can show
    the target at that screen position (``|v_y| > A``, or a pitch past +-pi/2 would be needed).
    """
    return _solve(cam_world, head_world, screen, fov_deg, aspect, 0.0, roll)[2]


def camera_from_world_points(points_world, cam_world, R_world_from_camera) -> np.ndarray:
    """Points in camera axes: ``R^T (p - c)``; (N, 3), (N, 3), (N, 3, 3) -> (N, 3)."""
    points_world = _points(points_world, "points")
    cam_world = _points(cam_world, "camera positions")
    R = np.asarray(R_world_from_camera, np.float64)
    if R.shape != (len(cam_world), 3, 3):
        raise InputError(f"rotations must have shape ({len(cam_world)}, 3, 3), got {R.shape}")
    if len(points_world) != len(cam_world):
        raise InputError(
            f"{len(points_world)} points for {len(cam_world)} cameras: give one point per camera"
        )
    return np.einsum("nji,nj->ni", R, points_world - cam_world)  # R^T @ (p - c), (N, 3)


def project_with_depth(
    points_world,
    cam_world,
    R_world_from_camera,
    fov_deg=DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
) -> tuple[np.ndarray, np.ndarray]:
    """Normalised screen positions and depths of world points, one point per camera.

    Args:
        points_world: (N, 3) points.
        cam_world: (N, 3) camera positions, same unit.
        R_world_from_camera: (N, 3, 3) camera rotations (roll included).
        fov_deg: vertical field of view in degrees, scalar or (N,).
        aspect: width / height.

    Returns:
        (screen (N, 2), depth (N,)). ``depth = -z_camera``: the point is in front of the camera
        where depth > 0. Points at depth ~0 get large finite screen values (never NaN or inf); for
        points behind the camera (depth < 0) the screen values are not meaningful.
    """
    pc = camera_from_world_points(points_world, cam_world, R_world_from_camera)  # (N, 3)
    th, tv = tan_half_fov_array(_per_frame(fov_deg, len(pc), "fov"), aspect)
    depth = -pc[:, 2]
    tiny = 1e-12
    safe = np.where(np.abs(depth) > tiny, depth, tiny)
    screen = np.stack([pc[:, 0] / safe / th, -pc[:, 1] / safe / tv], axis=-1)  # (N, 2)
    return screen, depth


def project(
    points_world,
    cam_world,
    R_world_from_camera,
    fov_deg=DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
) -> np.ndarray:
    """Normalised screen positions (N, 2) of world points; see :func:`project_with_depth`."""
    return project_with_depth(points_world, cam_world, R_world_from_camera, fov_deg, aspect)[0]

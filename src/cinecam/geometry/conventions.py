"""Camera conventions of cinecam: every other module follows this block.

CONVENTIONS
-----------
Local (character-centric) frame, attached to the head centre; units of character height h (h = 1):
    +x  the character's RIGHT-hand side
    +y  up
    +z  the character's forward (where the face looks)
    This (right, up, forward) frame is left-handed, like the paper's appendix A frame. The paper's
    figure labels X "left", but its orbit formula (x = sin(theta) d) together with its view names
    (theta = 0.5 pi is "right") puts the "right" view at +x; we call that side the character's right,
    so the paper's 5-column files read unchanged.
Spherical helpers (paper appendix A):
    d      distance camera -> head centre (h units)
    phi    polar angle from the up axis (+y): 0 = straight above, pi/2 = eye level, > pi/2 = low angle
    theta  azimuth around +y, measured from +z (front) towards +x (the character's right):
           0 front, pi/2 right, pi back, 3pi/2 left; kept in [0, 2 pi)
    x = d sin(phi) sin(theta),  y = d cos(phi),  z = d sin(phi) cos(theta)
Local frame tuple per frame n: (x, y, z, px, py)
    (px, py) is the normalised image position of the look-at target (the head centre):
    px in [-1, 1], -1 = left image edge, +1 = right edge;
    py in [-1, 1], -1 = TOP image edge, +1 = bottom edge (y grows downwards, py < 0 is "top").
    The head may lie outside the image (a tilt that starts on the feet): |px|, |py| <= SCREEN_LIMIT
    (4 half-images from the centre), always in front of the camera.
Lens per frame: (fov_deg, roll_deg), kept beside the five local numbers (``lens`` arrays (N, 2)).
    fov_deg  VERTICAL field of view in degrees, 45 by default, inside FOV_LIMITS_DEG (5, 120);
             focal length f = sensor_height / 2 / tan(fov / 2) for a stated sensor height
             (SENSOR_HEIGHT_MM = 24 mm, the vertical aperture the USD and Blender exports use).
    roll_deg roll in degrees, 0 by default, inside ROLL_LIMITS_DEG (-90, 90): the camera's
             rotation about its view axis. roll > 0 turns the camera COUNTER-CLOCKWISE as seen
             from behind it (its top goes to the left), so the world's horizon in the image turns
             clockwise (it falls to the right). (px, py) is measured in the rolled image.
Camera intrinsics: aspect = width / height, 16:9 by default.
    tan_half_v = tan(fov_v / 2), tan_half_h = aspect * tan_half_v.
Camera axes (glTF / OpenGL / USD / three.js): +X right, +Y up, looking down -Z. A point at camera
    coordinates (xc, yc, zc), zc < 0, projects to
    px = (xc / -zc) / tan_half_h,   py = -(yc / -zc) / tan_half_v.
World frame: right-handed, +Y up, metres. A character pose is a head position (metres) and a
    heading psi (radians): the character faces forward_w = (sin psi, 0, cos psi) (psi = 0 faces
    +Z, as a glTF asset does); its right is right_w = forward_w x up = (-cos psi, 0, sin psi).
    A local point p (h units) maps to world  head + h * (p.x right_w + p.y up + p.z forward_w).
Camera orientation: yaw about world +Y, then pitch about the camera's +X, then roll about the
    camera's +Z (its backward axis):
    R_world_from_camera = R_y(yaw) @ R_x(pitch) @ R_z(roll); pitch > 0 looks up, pitch in
    [-90, 90] degrees (straight down for a top shot, straight up for a worm's eye view). Straight
    above or below the head, yaw takes the character's heading (the limit of a front view).
Quaternions are [x, y, z, w] (glTF / scipy order); USD and Blender take w first, and their
    exporters convert.
"""

from __future__ import annotations

import math

import numpy as np

from cinecam.errors import InputError

#: Vertical field of view in degrees (paper: 45).
DEFAULT_FOV_DEG = 45.0
#: Image aspect ratio width / height.
DEFAULT_ASPECT = 16.0 / 9.0
#: Frames per second of the paper's data.
DEFAULT_FPS = 30.0
#: Character height in metres used to scale local units (h = 1) into the world.
DEFAULT_CHARACTER_HEIGHT_M = 1.8
#: Open interval of vertical fields of view (degrees) a frame may have.
FOV_LIMITS_DEG = (5.0, 120.0)
#: Open interval of rolls (degrees) a frame may have.
ROLL_LIMITS_DEG = (-90.0, 90.0)
#: Sensor height (vertical aperture) in millimetres behind focal lengths in mm.
SENSOR_HEIGHT_MM = 24.0
#: Largest |px|, |py| of the head in a local frame (the head may be outside the image).
SCREEN_LIMIT = 4.0
#: Name of this convention set, stored in every trajectory file.
CONVENTION_ID = "cinecam-v1"
#: A short, machine-readable summary stored in trajectory files.
CONVENTION_SUMMARY = {
    "id": CONVENTION_ID,
    "local_frame": "x=character right, y=up, z=character forward; units of character height",
    "spherical": "x=d sin(phi) sin(theta), y=d cos(phi), z=d sin(phi) cos(theta)",
    "screen": "px right-positive, py down-positive, both in [-1, 1] over the image",
    "fov": "vertical, degrees, per frame in lens[:, 0]",
    "roll": "degrees about the view axis, > 0 turns the camera counter-clockwise seen from behind",
    "camera_axes": "+X right, +Y up, looks down -Z (glTF/OpenGL)",
    "world": "right-handed, +Y up, metres; heading psi faces (sin psi, 0, cos psi)",
    "quaternion": "[x, y, z, w], rotation world_from_camera = R_y(yaw) R_x(pitch) R_z(roll)",
}

#: Columns of a local frame.
LOCAL_COLUMNS = ("x", "y", "z", "px", "py")
#: Columns of a lens array.
LENS_COLUMNS = ("fov_deg", "roll_deg")

TWO_PI = 2.0 * math.pi


def spherical_to_cartesian(d, phi, theta) -> np.ndarray:
    """Local camera position from (distance, polar angle, azimuth).

    Args:
        d: distance in character heights, any shape (broadcast with phi and theta).
        phi: polar angle from +y in radians (pi/2 = eye level).
        theta: azimuth from +z towards +x in radians (pi/2 = the character's right).

    Returns:
        float64 array of shape (..., 3): (x, y, z) in character heights.
    """
    d, phi, theta = np.broadcast_arrays(
        np.asarray(d, np.float64), np.asarray(phi, np.float64), np.asarray(theta, np.float64)
    )
    s = np.sin(phi)
    return np.stack([d * s * np.sin(theta), d * np.cos(phi), d * s * np.cos(theta)], axis=-1)


def cartesian_to_spherical(xyz) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`spherical_to_cartesian`.

    Args:
        xyz: (..., 3) local camera positions in character heights.

    Returns:
        (d, phi, theta), each of shape (...): distance, polar angle in [0, pi], azimuth in
        [0, 2 pi). At d = 0 the angles are defined as phi = pi/2, theta = 0; straight above or
        below the head theta is 0.
    """
    xyz = np.asarray(xyz, np.float64)
    if xyz.shape[-1:] != (3,):
        raise InputError(f"positions must have shape (..., 3), got {xyz.shape}")
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    d = np.sqrt(x * x + y * y + z * z)
    safe = np.where(d > 0, d, 1.0)
    phi = np.where(d > 0, np.arccos(np.clip(y / safe, -1.0, 1.0)), math.pi / 2)
    theta = np.mod(np.arctan2(x, z), TWO_PI)
    return d, phi, theta


def wrap_angle(a) -> np.ndarray:
    """Wrap angles (radians) to [-pi, pi)."""
    return np.mod(np.asarray(a, np.float64) + math.pi, TWO_PI) - math.pi


def tan_half_fovs(fov_deg: float = DEFAULT_FOV_DEG, aspect: float = DEFAULT_ASPECT):
    """(tan_half_h, tan_half_v) for a vertical FOV in degrees and an aspect width / height."""
    for name, value in (("fov", fov_deg), ("aspect", aspect)):
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
            raise InputError(f"{name} must be a number, got {value!r}")
    if not (0.0 < fov_deg < 180.0) or not math.isfinite(fov_deg):
        raise InputError(f"fov {fov_deg} degrees is outside (0, 180)")
    if not (aspect > 0.0) or not math.isfinite(aspect):
        raise InputError(f"aspect {aspect} must be a positive number")
    tv = math.tan(math.radians(fov_deg) / 2.0)
    return aspect * tv, tv


def _numbers(value, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers, got {value!r:.40}") from None
    if arr.dtype == object:
        raise InputError(f"{name} must be numbers")
    return arr


def tan_half_fov_array(fov_deg, aspect: float = DEFAULT_ASPECT) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`tan_half_fovs`: (tan_half_h, tan_half_v), each of ``fov_deg``'s shape.

    ``fov_deg`` is a scalar or an array of vertical fields of view in degrees, each in (0, 180).
    """
    fov = _numbers(fov_deg, "fov")
    if not np.all(np.isfinite(fov)) or np.any((fov <= 0.0) | (fov >= 180.0)):
        bad = fov.reshape(-1)[~((fov.reshape(-1) > 0) & (fov.reshape(-1) < 180))][0]
        raise InputError(f"fov {bad} degrees is outside (0, 180)")
    tan_half_fovs(45.0, aspect)  # validates the aspect
    tv = np.tan(np.radians(fov) / 2.0)
    return aspect * tv, tv


def focal_length_mm(fov_deg, sensor_height_mm: float = SENSOR_HEIGHT_MM):
    """Focal length (mm) giving a vertical FOV of ``fov_deg`` (degrees, scalar or array) on a
    sensor ``sensor_height_mm`` high: ``sensor / 2 / tan(fov / 2)``."""
    return sensor_height_mm / 2.0 / np.tan(np.radians(np.asarray(fov_deg, np.float64)) / 2.0)


def fov_from_focal_length(focal_mm, sensor_height_mm: float = SENSOR_HEIGHT_MM):
    """Vertical FOV (degrees) of a ``focal_mm`` lens on a sensor ``sensor_height_mm`` high."""
    return np.degrees(2.0 * np.arctan(sensor_height_mm / 2.0 / np.asarray(focal_mm, np.float64)))


def check_lens(lens, n: int | None = None, label=None) -> np.ndarray:
    """Validate per-frame lens values and return them as float64 (N, 2) (fov_deg, roll_deg).

    Args:
        lens: (N, 2) array-like.
        n: the number of frames it must have, if known.
        label: maps a 0-based frame index to the name used in messages (default "frame i").

    Raises:
        InputError: one line naming the first bad frame: wrong shape, NaN / inf, a field of view
            outside FOV_LIMITS_DEG or a roll outside ROLL_LIMITS_DEG (open intervals).
    """
    label = label or (lambda i: f"frame {i}")
    arr = _numbers(lens, "lens")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"lens must have shape (N, 2) (fov_deg, roll_deg), got {arr.shape}")
    if n is not None and len(arr) != n:
        raise InputError(f"lens has {len(arr)} frames but the shot has {n}")
    finite = np.isfinite(arr)
    if not finite.all():
        i, j = np.argwhere(~finite)[0]
        raise InputError(f"{label(int(i))}: {LENS_COLUMNS[j]} is not finite ({arr[i, j]})")
    for j, (lo, hi), what in ((0, FOV_LIMITS_DEG, "fov"), (1, ROLL_LIMITS_DEG, "roll")):
        bad = np.flatnonzero(~((arr[:, j] > lo) & (arr[:, j] < hi)))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{label(i)}: {what} {arr[i, j]:g} degrees is outside ({lo:g}, {hi:g})"
            )
    return arr


def constant_lens(n: int, fov_deg: float = DEFAULT_FOV_DEG, roll_deg: float = 0.0) -> np.ndarray:
    """(n, 2) float64 lens holding one field of view and roll on every frame."""
    return np.tile(np.array([[float(fov_deg), float(roll_deg)]]), (n, 1))

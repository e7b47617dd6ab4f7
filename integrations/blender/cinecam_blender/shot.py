"""Read cinecam trajectory JSON and convert between cinecam's and Blender's axes: plain Python.

No bpy here, so the arithmetic can be tested anywhere.

cinecam's world is +Y up (glTF); Blender's is +Z up. As Blender's own glTF importer does, a
world point (x, y, z) becomes (x, -z, y): the rotation C = +90 degrees about X. Cameras in
both look down their local -Z with +Y up, so a camera's Blender rotation is C @ R, where R is
cinecam's world_from_camera (its roll included); as a quaternion, q_blender = q_C * q (Hamilton
product). Blender quaternions are w-first, cinecam's are [x, y, z, w]. A character's heading psi
about cinecam's +Y is the same angle about Blender's +Z (it faces -Y at psi = 0, as Blender
characters do).

Lens: sensor fit VERTICAL with a sensor height of SENSOR_HEIGHT_MM, focal length
``sensor_height / 2 / tan(fov_v / 2)`` per frame, so Blender's vertical FOV is cinecam's exactly.
Frames of a version-2 file carry their own ``fov_deg`` (and ``roll_deg``, already inside the
quaternion); version-1 files have one ``fov_deg`` for the shot.

Samples of a batch file (``"format": "cinecam.trajectories"``) are numbered FROM 1, as in every
cinecam tool.
"""

from __future__ import annotations

import json
import math

SENSOR_HEIGHT_MM = 24.0
#: Image height in pixels for the render settings (width = round(height * aspect)).
IMAGE_HEIGHT_PX = 1080
#: Head centre height over the feet, as a fraction of the character height (cinecam's).
HEAD_HEIGHT_RATIO = 0.9
DEFAULT_FOV_DEG = 45.0
#: A keyframe's fov and roll closer than this (degrees) to 45 and 0 are written as the default.
LENS_TOLERANCE_DEG = 1e-3
_HALF = math.sqrt(0.5)
#: +90 degrees about X, (w, x, y, z): cinecam (+Y up) -> Blender (+Z up).
Q_Y_UP_TO_Z_UP = (_HALF, _HALF, 0.0, 0.0)


class ShotError(ValueError):
    """A file that is not a readable cinecam trajectory, or a sample it does not hold (one line)."""


def quat_multiply(a, b):
    """Hamilton product of two (w, x, y, z) quaternions."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def y_up_to_z_up(p):
    """A cinecam world point (x, y, z) in Blender's world: (x, -z, y)."""
    x, y, z = p
    return (x, -z, y)


def z_up_to_y_up(p):
    """A Blender world point (x, y, z) in cinecam's world: (x, z, -y)."""
    x, y, z = p
    return (x, z, -y)


def camera_quaternion(q_xyzw):
    """cinecam [x, y, z, w] world_from_camera -> Blender (w, x, y, z) rotation_quaternion."""
    x, y, z, w = q_xyzw
    return quat_multiply(Q_Y_UP_TO_Z_UP, (w, x, y, z))


def focal_length_mm(fov_deg: float, sensor_height_mm: float = SENSOR_HEIGHT_MM) -> float:
    """Focal length giving the vertical FOV ``fov_deg`` on a sensor ``sensor_height_mm`` tall."""
    return sensor_height_mm / 2.0 / math.tan(math.radians(fov_deg) / 2.0)


def fov_from_focal_length(lens_mm: float, sensor_height_mm: float = SENSOR_HEIGHT_MM) -> float:
    """Vertical FOV in degrees of a ``lens_mm`` lens on a sensor ``sensor_height_mm`` tall."""
    return math.degrees(2.0 * math.atan(sensor_height_mm / 2.0 / lens_mm))


def _load(path) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ShotError(f"{path}: not a readable JSON file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") not in (
        "cinecam.trajectory",
        "cinecam.trajectories",
    ):
        raise ShotError(f"{path}: not a cinecam trajectory (write one with `cinecam convert`)")
    return doc


def _samples(doc: dict, path) -> list:
    if doc["format"] == "cinecam.trajectory":
        return [doc]
    items = doc.get("trajectories")
    if not isinstance(items, list) or not items:
        raise ShotError(f"{path}: field 'trajectories' must be a non-empty list")
    return items


def count_samples(path) -> int:
    """How many samples (trajectories) the cinecam JSON at ``path`` holds."""
    return len(_samples(_load(path), path))


def read_shot(path, sample: int = 1) -> dict:
    """Sample ``sample`` (from 1) of a cinecam trajectory JSON, in Blender's axes.

    Returns:
        dict with ``fps``, ``fov_deg`` (first frame), ``aspect``, ``character_height`` (m),
        ``n_frames``, ``n_samples``, ``sample``, and per frame lists ``location`` (metres,
        Blender axes), ``rotation`` ((w, x, y, z)), ``fov`` (degrees), ``lens_mm``, ``head``
        (metres, Blender axes; empty when the file has no head positions) and ``heading``
        (radians about Blender +Z; empty likewise).
    """
    doc = _load(path)
    samples = _samples(doc, path)
    n_samples = len(samples)
    if isinstance(sample, bool) or not isinstance(sample, int) or not 1 <= sample <= n_samples:
        span = "only sample 1" if n_samples == 1 else f"samples 1 to {n_samples}"
        raise ShotError(f"sample {sample}: {path} holds {span}")
    one = samples[sample - 1]
    where = f"{path}" + (f": sample {sample}" if n_samples > 1 else "")
    frames = one.get("frames") if isinstance(one, dict) else None
    if not isinstance(frames, list) or not frames:
        raise ShotError(f"{where}: field 'frames' must be a non-empty list")
    try:
        shot_fov = float(one.get("fov_deg", DEFAULT_FOV_DEG))
        fps = float(one.get("fps", 30.0))
        aspect = float(one.get("aspect", 16.0 / 9.0))
        height = float(one.get("character_height", 1.8))
    except (TypeError, ValueError):
        raise ShotError(
            f"{where}: fps, fov_deg, aspect and character_height must be numbers"
        ) from None
    location, rotation, fov, head, heading = [], [], [], [], []
    for i, frame in enumerate(frames):
        try:
            location.append(y_up_to_z_up([float(v) for v in frame["position"]]))
            rotation.append(camera_quaternion([float(v) for v in frame["quaternion"]]))
            fov.append(float(frame.get("fov_deg", shot_fov)))
            if "head" in frame:
                head.append(y_up_to_z_up([float(v) for v in frame["head"]]))
                heading.append(float(frame.get("heading", 0.0)))
        except (KeyError, TypeError, ValueError):
            raise ShotError(
                f"{where}: frame {i}: needs 'position' (3 numbers) and 'quaternion' (4 numbers)"
            ) from None
        if not 0.0 < fov[-1] < 180.0:
            raise ShotError(f"{where}: frame {i}: fov_deg {fov[-1]} is not in (0, 180)")
    complete = len(head) == len(frames)
    return {
        "fps": fps,
        "fov_deg": fov[0],
        "aspect": aspect,
        "character_height": height,
        "n_frames": len(frames),
        "n_samples": n_samples,
        "sample": sample,
        "location": location,
        "rotation": rotation,
        "fov": fov,
        "lens_mm": [focal_length_mm(f) for f in fov],
        "head": head if complete else [],
        "heading": heading if complete else [],
    }


def read_gltf_extras(path) -> dict:
    """The top-level ``extras`` of a .glb or .gltf file (``{}`` when it has none)."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as exc:
        raise ShotError(f"{path}: cannot read it ({exc.strerror})") from None
    if raw[:4] == b"glTF":  # binary: 12-byte header, then the JSON chunk (length, type, data)
        length = int.from_bytes(raw[12:16], "little")
        if raw[16:20] != b"JSON":
            raise ShotError(f"{path}: not a glTF binary file (no JSON chunk)")
        raw = raw[20 : 20 + length]
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise ShotError(f"{path}: not a glTF file") from None
    extras = doc.get("extras") if isinstance(doc, dict) else None
    return extras if isinstance(extras, dict) else {}


def timing_from_extras(extras) -> dict | None:
    """The shot timing cinecam writes into a glTF's scene ``extras``, or None.

    ``extras`` is the glTF's ``extras["cinecam"]`` (a dict, or a JSON string):
    ``{"fps": 30.0, "frame_start": 0, "frame_end": 59, ...}`` (frame n at time n / fps).
    """
    if isinstance(extras, str):
        try:
            extras = json.loads(extras)
        except json.JSONDecodeError:
            return None
    try:
        fps = float(extras["fps"])
        start, end = int(extras["frame_start"]), int(extras["frame_end"])
    except (KeyError, TypeError, ValueError):
        return None
    if not (fps > 0 and end >= start):
        return None
    return {"fps": fps, "frame_start": start, "frame_end": end}


# ----- pinned framings: a Blender camera around a character -> a cinecam keyframe ------------


def _mat_from_quat(q):
    w, x, y, z = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def keyframe_from_camera(
    cam_location, cam_quaternion, fov_deg, aspect, head, heading, character_height
) -> list[float]:
    """The cinecam keyframe ``[x, y, z, px, py, fov_deg, roll_deg]`` of a Blender camera.

    Args:
        cam_location: camera position, Blender world metres.
        cam_quaternion: camera world rotation (w, x, y, z), Blender axes (looks down -Z).
        fov_deg: the camera's vertical field of view, degrees.
        aspect: image width / height.
        head: the character's head centre, Blender world metres.
        heading: the character's heading, radians about Blender +Z (0 faces -Y).
        character_height: metres per local unit.

    Returns:
        x, y, z: the camera in the character's frame (right, up, forward) in character heights;
        px, py: the head on screen in [-1, 1] (py down), in the camera's own (rolled) image;
        fov_deg; roll_deg: the camera's roll (cinecam's convention:
        R = R_y(yaw) R_x(pitch) R_z(roll), positive turns the camera's top to the left).

    Raises:
        ShotError: when the head is behind the camera or outside its image.
    """
    c = z_up_to_y_up(cam_location)
    h = z_up_to_y_up(head)
    # Rotation in cinecam's world: C^T @ R_blender, i.e. rows (R0, R2, -R1) of R_blender.
    rb = _mat_from_quat(cam_quaternion)
    r = [rb[0], rb[2], [-v for v in rb[1]]]
    forward = (math.sin(heading), 0.0, math.cos(heading))
    right = (-math.cos(heading), 0.0, math.sin(heading))  # forward x up
    d = [c[k] - h[k] for k in range(3)]
    local = [
        sum(d[k] * axis[k] for k in range(3)) / character_height
        for axis in (right, (0.0, 1.0, 0.0), forward)
    ]
    v = [sum(r[k][j] * -d[k] for k in range(3)) for j in range(3)]  # head in camera axes
    if v[2] >= -1e-9:
        raise ShotError("the character's head is behind the camera: aim the camera at it")
    tan_v = math.tan(math.radians(fov_deg) / 2.0)
    px = (v[0] / -v[2]) / (aspect * tan_v)
    py = -(v[1] / -v[2]) / tan_v
    if not (abs(px) <= 1.0 and abs(py) <= 1.0):
        raise ShotError(f"the character's head is outside the camera's image (px {px:.2f}, "
                        f"py {py:.2f}): aim the camera at it")  # fmt: skip
    roll = math.degrees(math.atan2(r[1][0], r[1][1]))
    return [*local, px, py, float(fov_deg), roll]


def keyframe_argument(keyframe) -> str:
    """A keyframe as cinecam's CLI takes it: 5 numbers, or 7 when the lens is not the default.

    The 7-number form adds ``fov_deg, roll_deg``; a 45-degree, roll-free camera (within
    LENS_TOLERANCE_DEG, Blender's float32 rotations) gives the 5-number form every cinecam
    version reads.
    """
    values = list(keyframe)
    tol = LENS_TOLERANCE_DEG
    if len(values) == 7 and abs(values[5] - DEFAULT_FOV_DEG) < tol and abs(values[6]) < tol:
        values = values[:5]
    return ",".join(repr(round(float(v), 6)) for v in values)

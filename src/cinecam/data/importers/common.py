"""Shared conversion of real camera clips into cinecam's character-relative representation.

A dataset reader (:mod:`cinecam.data.importers.et`, :mod:`cinecam.data.importers.datadop`)
turns one clip of its layout into a :class:`SourceClip`: camera poses in cinecam's world (right
handed, +Y up) with glTF camera axes (+X right, +Y up, looking down -Z), the vertical field of
view per frame, the character's head centre per frame (and its heading where the data gives
one), the captions and the source frame rate. :func:`convert_clip` does the rest, the same for
every dataset:

1. Heading (when the reader gives none): the direction of the head's smoothed horizontal
   velocity (a local least-squares slope over :data:`HEADING_WINDOW_S` seconds, exact for a
   straight walk at constant speed). Frames where the head moves slower than
   :data:`STILL_SPEED_H` character heights per second take the heading of the nearest moving
   frame; a character that never moves faces the camera's first position (a standing character
   in a shot is usually turned to the camera; this is an assumption, stated in the meta as
   ``heading_source``).
2. ``local`` (N, 5) with :func:`cinecam.geometry.local_from_world` (relative to the CURRENT
   head and heading of each frame) and ``lens`` (N, 2) with
   :func:`cinecam.geometry.lens_from_world` (fov as given, roll read from the rotation:
   R = R_y(yaw) R_x(pitch) R_z(roll), conventions.py).
3. ``track`` (N, 4): the head in the FIRST-frame character frame (x right, y up, z forward,
   relative to the first head, in character heights) and the heading change psi - psi_0
   (radians, unwrapped), as CONTRACT42 states.
4. Time: the clip is resampled linearly in time from its source frame rate to the dataset's
   (``fps``; with the default 300 frames at 30 fps, the synthetic set's time base, so speeds and
   the velocity words mean the same in a mix). ``length`` = the resampled clip's frames; a clip
   longer than ``frames`` is cropped to its first ``frames`` (``meta["cropped"]``: its caption
   may describe a little more than the kept part); a shorter one holds its last frame to the
   end, like the synthetic set's static padding, so training and the metrics (which read
   ``length``) treat both alike.

Clips that cannot be converted raise :class:`SkipClip` with a reason from :data:`SKIP_REASONS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cinecam.geometry import (
    DEFAULT_CHARACTER_HEIGHT_M,
    FOV_LIMITS_DEG,
    ROLL_LIMITS_DEG,
    SCREEN_LIMIT,
    CharacterTrack,
    WorldPoses,
    character_axes,
    lens_from_world,
    local_from_world,
    matrix_to_quaternion,
)
from cinecam.geometry.camera import project_with_depth

#: Why a clip is skipped (the keys of the counts in the summary line and dataset.json).
SKIP_REASONS = {
    "unreadable": "a file is missing or cannot be parsed",
    "not_finite": "NaN or infinite values in the poses, intrinsics or character positions",
    "not_rigid": "a pose rotation is not a rotation matrix (R^T R != I or det != 1)",
    "too_short": "fewer than MIN_FRAMES frames after resampling",
    "no_character": "the clip has no character (or no subject) positions",
    "no_caption": "the clip has no caption",
    "behind_camera": "the character's head is behind the camera in some frame",
    "out_of_frame": "the head lies outside the image on most frames or beyond SCREEN_LIMIT",
    "lens_out_of_range": "a field of view outside FOV_LIMITS_DEG or a roll outside ROLL_LIMITS_DEG",
    "too_close": "the camera is at the character's head",
}
#: Rigidity tolerance: max |R^T R - I| and |det R - 1| (the files store 6 to 7 digits).
RIGID_TOL = 1e-3
#: Fewest frames a converted clip may have (after resampling).
MIN_FRAMES = 8
#: Window of the velocity fit for the heading, seconds.
HEADING_WINDOW_S = 0.5
#: Below this horizontal speed (character heights per second) the character is standing.
STILL_SPEED_H = 0.1
#: Fraction of frames on which the head must be inside the image (|px|, |py| <= 1).
MIN_IN_FRAME = 0.5
#: Closest camera-to-head distance kept, character heights.
MIN_DISTANCE_H = 0.05


class SkipClip(Exception):
    """A clip that cannot be converted: ``reason`` (a key of :data:`SKIP_REASONS`) and a
    one-line ``detail``."""

    def __init__(self, reason: str, detail: str):
        assert reason in SKIP_REASONS, reason
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail

    def __reduce__(self):  # picklable across worker processes
        return (SkipClip, (self.reason, self.detail))


@dataclass(frozen=True)
class SourceClip:
    """One clip read from a dataset, in cinecam's world and camera axes.

    Attributes:
        clip_id: the dataset's clip id (kept in the meta).
        rotation: (N, 3, 3) R_world_from_camera, glTF camera axes, world +Y up.
        position: (N, 3) camera positions, metres (or the dataset's unit, see ``unit_m``).
        fov_deg: (N,) vertical field of view, degrees.
        aspect: image width / height.
        head: (N, 3) the character's head centre per frame, same unit as ``position``.
        fps: source frame rate, frames per second.
        captions: named caption texts (kept in the meta).
        sentences: the training sentences (each stands alone), at least one.
        character_height: the character's height in the clip's unit (local units are
            character heights).
        heading: (N,) radians or None (then it is estimated from the head's motion).
        extra: other meta fields (the dataset's own ids, the assumptions made).
    """

    clip_id: str
    rotation: np.ndarray
    position: np.ndarray
    fov_deg: np.ndarray
    aspect: float
    head: np.ndarray
    fps: float
    captions: dict
    sentences: list
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M
    heading: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ConvertedClip:
    """A clip in the dataset's arrays: ``local`` (F, 5), ``lens`` (F, 2), ``track`` (F, 4)
    float64, ``length`` (frames of the clip before the padding) and its ``meta`` dict."""

    local: np.ndarray
    lens: np.ndarray
    track: np.ndarray
    length: int
    meta: dict


def check_finite(name: str, *arrays) -> None:
    """SkipClip("not_finite") if any array holds NaN or inf."""
    for a in arrays:
        if not np.all(np.isfinite(np.asarray(a, np.float64))):
            raise SkipClip("not_finite", f"NaN or infinite values in {name}")


def check_rigid(R: np.ndarray, name: str = "pose") -> None:
    """SkipClip("not_rigid") unless every (3, 3) of ``R`` (N, 3, 3) is a rotation matrix
    within :data:`RIGID_TOL` (orthonormal, determinant +1: no scale, shear or mirror)."""
    R = np.asarray(R, np.float64)
    err = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    bad = np.flatnonzero((err > RIGID_TOL) | (np.abs(det - 1.0) > RIGID_TOL))
    if bad.size:
        i = int(bad[0])
        raise SkipClip(
            "not_rigid",
            f"{name} {i} is not a rotation (|R^T R - I| {err[i]:.2g}, det {det[i]:.4g})",
        )


def _slopes(t: np.ndarray, x: np.ndarray, half: int) -> np.ndarray:
    """(N, D) least-squares slopes dx/dt over windows [i - half, i + half] cut at the ends
    (at least two frames), from running sums; exact for motion at constant velocity."""
    n = len(t)
    i = np.arange(n)
    a = np.clip(i - half, 0, max(n - 2, 0))
    b = np.maximum(np.minimum(i + half + 1, n), a + 2)
    tc = t - t.mean()  # centred for precision

    def window(v):  # sums of v over the frames [a, b)
        c = np.concatenate([np.zeros((1,) + v.shape[1:]), np.cumsum(v, 0)])
        return c[b] - c[a]

    m = (b - a).astype(np.float64)
    st, stt = window(tc), window(tc * tc)
    sx, stx = window(x), window(tc[:, None] * x)
    return (stx - st[:, None] * sx / m[:, None]) / (stt - st * st / m)[:, None]


def heading_from_motion(
    head: np.ndarray, fps: float, character_height: float, first_camera: np.ndarray
) -> tuple[np.ndarray, str]:
    """Headings (N,) radians of a character from its head positions (N, 3) and how they were
    found: ``"motion"`` (velocity direction, held through standing frames) or ``"camera"`` (it
    never moves: it faces ``first_camera`` (3,) horizontally; straight above it, heading 0)."""
    n = len(head)
    t = np.arange(n) / fps
    half = max(1, int(round(HEADING_WINDOW_S * fps / 2)))
    vel = _slopes(t, head[:, [0, 2]], half) if n >= 2 else np.zeros((n, 2))  # (N, 2) x, z
    speed = np.hypot(vel[:, 0], vel[:, 1]) / character_height
    moving = np.flatnonzero(speed >= STILL_SPEED_H)
    if moving.size == 0:
        dx, dz = first_camera[0] - head[0, 0], first_camera[2] - head[0, 2]
        psi = math.atan2(dx, dz) if math.hypot(dx, dz) > 1e-9 else 0.0
        return np.full(n, psi), "camera"
    psi_moving = np.arctan2(vel[moving, 0], vel[moving, 1])  # faces (sin psi, 0, cos psi)
    nearest = moving[np.abs(np.arange(n)[:, None] - moving[None, :]).argmin(1)]
    psi = np.arctan2(vel[nearest, 0], vel[nearest, 1])
    psi[moving] = psi_moving
    return psi, "motion"


def track_from_character(head: np.ndarray, heading: np.ndarray, character_height: float):
    """(N, 4) track: head (N, 3) in the first-frame character frame in character heights,
    relative to the first head, and the unwrapped heading change (radians)."""
    right, up, forward = (a[0] for a in character_axes(heading[:1]))
    rel = (head - head[0]) / character_height
    xyz = np.stack([rel @ right, rel @ up, rel @ forward], -1)
    dpsi = np.unwrap(heading) - np.unwrap(heading)[0]
    return np.concatenate([xyz, dpsi[:, None]], -1)


def _resample(values: np.ndarray, src_fps: float, fps: float, count: int) -> np.ndarray:
    """(count, D) linear interpolation of (N, D) frames at ``src_fps`` at times k / fps."""
    src_t = np.arange(len(values)) / src_fps
    t = np.minimum(np.arange(count) / fps, src_t[-1])
    return np.stack([np.interp(t, src_t, values[:, j]) for j in range(values.shape[1])], -1)


def resampled_count(n_src: int, src_fps: float, fps: float) -> int:
    """Frames of a clip of ``n_src`` frames at ``src_fps`` resampled to ``fps``: every time
    k / fps inside the clip's span (n_src - 1) / src_fps (a tiny tolerance for float error)."""
    span = (n_src - 1) / src_fps
    return int(math.floor(span * fps + 1e-6)) + 1


def convert_clip(clip: SourceClip, frames: int, fps: float) -> ConvertedClip:
    """Convert one clip to ``frames`` frames at ``fps`` (module docstring); SkipClip if it
    cannot be."""
    n = len(clip.position)
    h = float(clip.character_height)
    check_finite("the camera poses", clip.rotation, clip.position)
    check_finite("the intrinsics", clip.fov_deg, [clip.aspect])
    check_finite("the character positions", clip.head)
    check_rigid(clip.rotation)
    if n < 2 or resampled_count(n, clip.fps, fps) < MIN_FRAMES:
        raise SkipClip(
            "too_short", f"{n} frames at {clip.fps:g} fps (need {MIN_FRAMES} at {fps:g})"
        )
    fov = np.asarray(clip.fov_deg, np.float64)
    if not ((fov > FOV_LIMITS_DEG[0]) & (fov < FOV_LIMITS_DEG[1])).all():
        raise SkipClip("lens_out_of_range", f"field of view {fov.min():.3g}..{fov.max():.3g} deg")

    if clip.heading is None:
        heading, how = heading_from_motion(clip.head, clip.fps, h, clip.position[0])
    else:
        heading, how = np.asarray(clip.heading, np.float64), "data"
    screen, depth = project_with_depth(clip.head, clip.position, clip.rotation, fov, clip.aspect)
    if (depth <= 0).any():
        i = int(np.flatnonzero(depth <= 0)[0])
        raise SkipClip("behind_camera", f"the head is behind the camera on frame {i}")
    dist = np.linalg.norm(clip.position - clip.head, axis=-1) / h
    if (dist < MIN_DISTANCE_H).any():
        raise SkipClip("too_close", f"camera {dist.min():.3g} character heights from the head")
    if (np.abs(screen) > SCREEN_LIMIT).any():
        raise SkipClip("out_of_frame", f"the head is beyond {SCREEN_LIMIT:g} half-images")
    inside = (np.abs(screen) <= 1.0).all(-1).mean()
    if inside < MIN_IN_FRAME:
        raise SkipClip("out_of_frame", f"the head is in the image on {inside:.0%} of the frames")

    poses = WorldPoses(
        clip.position, matrix_to_quaternion(clip.rotation), clip.head, fov, clip.aspect
    )
    local = local_from_world(poses, CharacterTrack(clip.head, heading), h)  # (N, 5)
    lens = lens_from_world(poses)  # (N, 2)
    roll = lens[:, 1]
    if not ((roll > ROLL_LIMITS_DEG[0]) & (roll < ROLL_LIMITS_DEG[1])).all():
        raise SkipClip("lens_out_of_range", f"roll {roll.min():.3g}..{roll.max():.3g} deg")
    trk = track_from_character(clip.head, heading, h)  # (N, 4)

    count = resampled_count(n, clip.fps, fps)
    length = min(count, frames)
    values = np.concatenate([local, lens, trk], -1)  # (N, 11)
    out = _resample(values, clip.fps, fps, length)
    if length < frames:
        out = np.concatenate([out, np.repeat(out[-1:], frames - length, 0)])
    meta = {
        "movement": None,
        "movement_class": None,
        "sentences": list(clip.sentences),
        "source_clip": clip.clip_id,
        "captions": dict(clip.captions),
        "source_fps": float(clip.fps),
        "source_frames": int(n),
        "seconds": round((n - 1) / clip.fps, 6),
        "cropped": bool(count > frames),
        "heading_source": how,
        "character_height_source_units": h,
        **clip.extra,
    }
    return ConvertedClip(out[:, 0:5], out[:, 5:7], out[:, 7:11], int(length), meta)

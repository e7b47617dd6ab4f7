"""The character frame: a character track, and local 5-DoF frames + lens <-> world camera poses.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
- A local frame is ``(x, y, z, px, py)``: camera position relative to the head centre in units of
  character height h (x = the character's right, y = up, z = the character's forward) and the
  normalised screen position of the head (px right-positive, py down-positive; [-1, 1] is the
  image, and the head may lie outside it up to SCREEN_LIMIT).
- The lens, per frame, is (fov_deg, roll_deg): the vertical field of view and the roll, both in
  degrees (see :mod:`cinecam.geometry.conventions`); the head lands at (px, py) of the rolled
  image of that frame's field of view.
- World: right-handed, +Y up, metres. A character pose is a head centre (metres) and a heading
  psi (radians) facing ``forward_w = (sin psi, 0, cos psi)``; its right hand is on
  ``right_w = (-cos psi, 0, sin psi)``. The camera sits at
  ``head + h (x right_w + y up + z forward_w)`` and is oriented by the closed-form solve of
  :mod:`cinecam.geometry.camera` so that the head lands at (px, py).
- World camera poses are position (metres) and quaternion ``[x, y, z, w]`` world_from_camera,
  camera axes glTF (+X right, +Y up, looking down -Z), ``R_y(yaw) @ R_x(pitch) @ R_z(roll)``.
- A camera straight above or below the head takes the character's heading as its yaw (the limit
  of a front view: the top of the image points to the character's back when looking down).
- Frames are numbered from 0 in error messages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cinecam.errors import InputError
from cinecam.geometry.camera import project, solve_orientation
from cinecam.geometry.conventions import (
    DEFAULT_ASPECT,
    DEFAULT_CHARACTER_HEIGHT_M,
    DEFAULT_FOV_DEG,
    LOCAL_COLUMNS,
    SCREEN_LIMIT,
    check_lens,
    tan_half_fovs,
)
from cinecam.geometry.rotations import (
    matrix_to_quaternion,
    matrix_to_yaw_pitch_roll,
    quaternion_to_matrix,
    yaw_pitch_roll_to_matrix,
)

#: Height of the head centre above the feet, as a fraction of the character height.
HEAD_HEIGHT_RATIO = 0.9
#: Local camera distances (character heights) below this are an error: the camera is in the head.
MIN_LOCAL_DISTANCE = 1e-6


def _frame_label(i: int) -> str:
    return f"frame {i}"


def check_local(local, label: Callable[[int], str] | None = None) -> np.ndarray:
    """Validate local 5-DoF frames and return them as a float64 (N, 5) array.

    Args:
        local: (N, 5) frames (x, y, z, px, py), N >= 1.
        label: maps a 0-based frame index to the name used in messages (default ``"frame i"``;
            a file reader passes e.g. ``"shot.txt line 7"``).

    Raises:
        InputError: one line naming the first bad frame and field: wrong shape, NaN / inf,
            |px| or |py| above SCREEN_LIMIT, or the camera at the head.
    """
    label = label or _frame_label
    try:
        arr = np.asarray(local, np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"local frames are not numeric: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != len(LOCAL_COLUMNS):
        raise InputError(f"local frames must have shape (N, 5) (x y z px py), got {arr.shape}")
    if len(arr) == 0:
        raise InputError("no frames (need at least one)")
    finite = np.isfinite(arr)
    if not finite.all():
        i, j = np.argwhere(~finite)[0]
        raise InputError(f"{label(int(i))}: {LOCAL_COLUMNS[j]} is not finite ({arr[i, j]})")
    outside = np.abs(arr[:, 3:5]) > SCREEN_LIMIT
    if outside.any():
        i, j = np.argwhere(outside)[0]
        raise InputError(
            f"{label(int(i))}: {LOCAL_COLUMNS[3 + j]} {arr[i, 3 + j]:g} is outside "
            f"[-{SCREEN_LIMIT:g}, {SCREEN_LIMIT:g}]"
        )
    dist = np.linalg.norm(arr[:, :3], axis=-1)
    close = np.flatnonzero(dist < MIN_LOCAL_DISTANCE)
    if close.size:
        i = int(close[0])
        raise InputError(
            f"{label(i)}: camera distance {dist[i]:.3g} to the head is below {MIN_LOCAL_DISTANCE:g}"
        )
    return arr


def positive_number(value, name: str) -> float:
    """``value`` as a positive finite float, else :class:`InputError` naming ``name``."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not (np.isfinite(value) and value > 0.0):
        raise InputError(f"{name} must be a positive number, got {value}")
    return value


def character_axes(heading) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World directions of the character's right, up and forward for headings (N,) radians.

    Returns:
        (right_w, up_w, forward_w), each (N, 3) unit vectors.
    """
    psi = np.asarray(heading, np.float64)
    zero, one = np.zeros_like(psi), np.ones_like(psi)
    forward = np.stack([np.sin(psi), zero, np.cos(psi)], -1)
    right = np.stack([-np.cos(psi), zero, np.sin(psi)], -1)  # forward x up
    up = np.stack([zero, one, zero], -1)
    return right, up, forward


@dataclass(frozen=True)
class CharacterTrack:
    """Head centre and heading of the character per frame; one pose = a static character.

    Attributes:
        head: (M, 3) head centre positions in world metres.
        heading: (M,) radians; the character faces (sin heading, 0, cos heading).
    """

    head: np.ndarray
    heading: np.ndarray

    def __post_init__(self):
        head = np.asarray(self.head, np.float64)
        heading = np.asarray(self.heading, np.float64)
        if head.shape == (3,):
            head = head[None]  # (1, 3)
        heading = heading.reshape(-1) if heading.ndim == 0 else heading
        if head.ndim != 2 or head.shape[1] != 3 or len(head) == 0:
            raise InputError(f"character head must have shape (M, 3), got {head.shape}")
        if heading.shape != (len(head),):
            raise InputError(
                f"character heading must have shape ({len(head)},) to match the head, got {heading.shape}"
            )
        if not (np.all(np.isfinite(head)) and np.all(np.isfinite(heading))):
            raise InputError("character track has a non-finite value (NaN or inf)")
        object.__setattr__(self, "head", head)
        object.__setattr__(self, "heading", heading)

    @classmethod
    def static(
        cls,
        position=None,
        heading: float = 0.0,
        character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
    ) -> CharacterTrack:
        """A character standing still.

        Args:
            position: head centre (x, y, z) in metres; default: a character standing at the
                world origin, head at ``(0, HEAD_HEIGHT_RATIO * character_height, 0)``
                (1.62 m for the default 1.8 m).
            heading: radians, 0 faces +Z.
            character_height: metres, used only for the default head height.
        """
        if position is None:
            h = positive_number(character_height, "character height")
            position = (0.0, HEAD_HEIGHT_RATIO * h, 0.0)
        return cls(np.asarray(position, np.float64).reshape(1, 3), np.array([float(heading)]))

    @property
    def n_poses(self) -> int:
        return len(self.head)

    @property
    def is_static(self) -> bool:
        return self.n_poses == 1

    def frames(self, n: int) -> CharacterTrack:
        """The track over ``n`` frames: one pose broadcasts, a longer track keeps its first ``n``.

        Raises:
            InputError: a moving track with fewer than ``n`` poses.
        """
        if self.n_poses == 1:
            return CharacterTrack(np.repeat(self.head, n, 0), np.repeat(self.heading, n))
        if self.n_poses < n:
            raise InputError(
                f"character track has {self.n_poses} poses but the trajectory has {n} frames"
            )
        return CharacterTrack(self.head[:n], self.heading[:n])

    def resampled(self, n_frames: int) -> CharacterTrack:
        """Same as :meth:`frames` (poses are per frame; no time interpolation)."""
        return self.frames(n_frames)


@dataclass(frozen=True)
class WorldPoses:
    """World camera poses, one per frame.

    Attributes:
        position: (N, 3) camera positions, metres.
        quaternion: (N, 4) ``[x, y, z, w]`` rotations world_from_camera (glTF camera axes),
            roll included.
        head: (N, 3) head centre (look-at target) per frame, metres.
        fov_deg: (N,) vertical field of view per frame, degrees (a scalar given to the
            constructor is broadcast to every frame).
        aspect: width / height.
        roll_deg: (N,) roll per frame, degrees, as used to build ``quaternion`` (a scalar is
            broadcast).
    """

    position: np.ndarray
    quaternion: np.ndarray
    head: np.ndarray
    fov_deg: np.ndarray | float = DEFAULT_FOV_DEG
    aspect: float = DEFAULT_ASPECT
    roll_deg: np.ndarray | float = 0.0

    def __post_init__(self):
        n = len(self.position)
        for name in ("fov_deg", "roll_deg"):
            value = np.asarray(getattr(self, name), np.float64)
            if value.ndim == 0:
                value = np.full(n, float(value))
            if value.shape != (n,):
                raise InputError(
                    f"{name} must be one number or {n} (one per frame), got {value.shape}"
                )
            object.__setattr__(self, name, value)

    @property
    def n_frames(self) -> int:
        return len(self.position)


    @property
    def rotation(self) -> np.ndarray:
        """(N, 3, 3) matrices R_world_from_camera."""
        return quaternion_to_matrix(self.quaternion)

    def screen(self) -> np.ndarray:
        """(N, 2) screen position of the head seen by each camera."""
        return project(self.head, self.position, self.rotation, self.fov_deg, self.aspect)


def world_from_local(
    local,
    track: CharacterTrack | None = None,
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
    fov_deg=DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
    roll_deg=0.0,
) -> WorldPoses:
    """World camera poses from local 5-DoF frames and a lens around a character.

    Args:
        local: (N, 5) frames (x, y, z, px, py); positions in character heights.
        track: the character's head and heading (one pose or >= N poses); default
            :meth:`CharacterTrack.static` for ``character_height``.
        character_height: metres per local unit.
        fov_deg: vertical field of view in degrees, one number or (N,) per frame.
        aspect: width / height.
        roll_deg: roll in degrees, one number or (N,) per frame.

    Returns:
        :class:`WorldPoses` with N frames.

    Raises:
        InputError: invalid frames (see :func:`check_local`), track or parameters.
    """
    local = check_local(local)
    h = positive_number(character_height, "character height")
    tan_half_fovs(DEFAULT_FOV_DEG, aspect)  # validates the aspect
    try:
        roll_arr = np.broadcast_to(np.asarray(roll_deg, np.float64), (len(local),))
        fov_arr = np.broadcast_to(np.asarray(fov_deg, np.float64), (len(local),))
    except ValueError:
        raise InputError(
            f"fov_deg and roll_deg must be one number or {len(local)} (one per frame)"
        ) from None
    lens = check_lens(np.stack([fov_arr, roll_arr], -1))
    if track is None:
        track = CharacterTrack.static(character_height=h)
    track = track.frames(len(local))
    right, up, forward = character_axes(track.heading)  # (N, 3) each
    offset = local[:, 0:1] * right + local[:, 1:2] * up + local[:, 2:3] * forward  # (N, 3)
    position = track.head + h * offset
    roll = np.radians(lens[:, 1])
    yaw, pitch = solve_orientation(
        position,
        track.head,
        local[:, 3:5],
        lens[:, 0],
        aspect,
        fallback_yaw=track.heading,
        roll=roll,
    )
    quaternion = matrix_to_quaternion(yaw_pitch_roll_to_matrix(yaw, pitch, roll))
    return WorldPoses(
        position, quaternion, track.head.copy(), lens[:, 0].copy(), float(aspect), lens[:, 1].copy()
    )


def local_from_world(
    poses: WorldPoses,
    track: CharacterTrack | None = None,
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
) -> np.ndarray:
    """Local 5-DoF frames (N, 5) from world camera poses; inverse of :func:`world_from_local`.

    The position is expressed in the character frame of ``track`` (default: static, as in
    :func:`world_from_local`) and (px, py) is where the track's head projects in each camera.
    """
    h = positive_number(character_height, "character height")
    if track is None:
        track = CharacterTrack.static(character_height=h)
    track = track.frames(poses.n_frames)
    right, up, forward = character_axes(track.heading)
    rel = (np.asarray(poses.position, np.float64) - track.head) / h  # (N, 3)
    xyz = np.stack(
        [np.sum(rel * right, -1), np.sum(rel * up, -1), np.sum(rel * forward, -1)], -1
    )  # (N, 3)
    screen = project(track.head, poses.position, poses.rotation, poses.fov_deg, poses.aspect)
    return np.concatenate([xyz, screen], axis=-1)


def lens_from_world(poses: WorldPoses) -> np.ndarray:
    """(N, 2) float64 (fov_deg, roll_deg) of world poses: the field of view as stored, the roll
    read back from the quaternions (R_y(yaw) R_x(pitch) R_z(roll); 0 looking straight up or
    down, where it cannot be told from yaw)."""
    _, _, roll = matrix_to_yaw_pitch_roll(poses.rotation)
    return np.stack([np.asarray(poses.fov_deg, np.float64), np.degrees(roll)], -1)

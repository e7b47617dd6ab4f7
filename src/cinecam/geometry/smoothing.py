"""Optional world-space smoothing of a camera that shakes because its character moves a lot.

The paper's model places the camera in the character's frame, so every wobble of a moving
character (a walk cycle's bob, mocap noise, a sudden turn) is copied onto the camera. This module
smooths in the WORLD instead, while keeping what the shot asked for:

1. The camera positions ``p`` (N, 3) and the aim points ``a`` (the head, N, 3) are each replaced
   by the minimiser of ``|x - x0|^2 + lam |D3 x|^2``, where ``D3`` is the third difference
   (frame units) and ``lam = (strength_s * fps)^6``: a low-pass filter on jerk with a time scale
   of about ``strength_s`` seconds. The first and last frames, and any ``keyframes``, are held
   fixed (equality constraints), so keyframes stay exact.
2. Each camera is re-aimed with the closed-form solve of :mod:`cinecam.geometry.camera` so that
   the smoothed aim point lands at the requested screen position. The real head then lands
   within a small distance of it: the framing error ``max |screen(head) - requested|`` (normalised
   screen units, [-1, 1] spans the image) is measured on every frame.
3. Camera positions do not change the framing (the camera is re-aimed), so they always get the
   full strength. If the framing error exceeds ``framing_tolerance``, the AIM strength is halved
   and steps 1-2 repeated for the aim; at aim strength 0 the camera aims at the real head and the
   framing is exact, so the result always meets the tolerance (frames whose framing is
   unreachable for a roll-free camera, see :func:`cinecam.geometry.camera.framing_reachable`,
   excepted).

Jerk is reported before and after, as the RMS of the third time derivative of the camera
position (m/s^3) and of its unit viewing direction (1/s^3, about rad/s^3 for small turns).

CONVENTIONS: world right-handed, +Y up, metres; camera axes glTF (+X right, +Y up, looking down
-Z); see :mod:`cinecam.geometry.conventions`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cinecam.errors import InputError
from cinecam.geometry.camera import project, solve_orientation
from cinecam.geometry.character import CharacterTrack, WorldPoses, local_from_world
from cinecam.geometry.rotations import matrix_to_quaternion, yaw_pitch_roll_to_matrix

#: Halvings of the strength tried before falling back to no smoothing.
MAX_HALVINGS = 12


@dataclass(frozen=True)
class SmoothingConfig:
    """World-space smoothing settings.

    Attributes:
        strength_s: time scale of the low-pass filter, seconds (0 = off).
        framing_tolerance: largest allowed screen error of the head, normalised screen units
            (the image spans [-1, 1]; 0.01 is half a percent of the image width).
        keyframes: frame indices kept exact besides the first and the last.
    """

    strength_s: float = 0.5
    framing_tolerance: float = 0.01
    keyframes: tuple[int, ...] = ()


@dataclass(frozen=True)
class Jerk:
    """RMS jerk of a camera: position (m/s^3) and viewing direction (1/s^3)."""

    position_m_s3: float
    direction_s3: float


@dataclass(frozen=True)
class SmoothingResult:
    """What :func:`smooth_poses` did.

    Attributes:
        poses: the smoothed world poses (N frames).
        strength_s: the strength used on the camera positions (the requested one).
        aim_strength_s: the strength used on the aim points: the requested one, or smaller
            (halved until the framing meets the tolerance; 0 = aimed at the real head).
        max_framing_error: max over frames of ``|screen(head) - requested|`` (normalised units).
        jerk_before, jerk_after: :class:`Jerk` of the input and of the result.
    """

    poses: WorldPoses
    strength_s: float
    aim_strength_s: float
    max_framing_error: float
    jerk_before: Jerk
    jerk_after: Jerk


def jerk(poses: WorldPoses, fps: float) -> Jerk:
    """RMS third derivatives of camera position and viewing direction (0 under 4 frames)."""
    if poses.n_frames < 4:
        return Jerk(0.0, 0.0)
    view = -poses.rotation[:, :, 2]  # (N, 3) unit viewing directions (camera -Z)
    scale = float(fps) ** 3
    d3p = np.diff(poses.position, n=3, axis=0) * scale  # (N - 3, 3)
    d3v = np.diff(view, n=3, axis=0) * scale
    rms = lambda d: float(np.sqrt(np.mean(np.sum(d * d, -1))))  # noqa: E731
    return Jerk(rms(d3p), rms(d3v))


def _low_pass(x: np.ndarray, lam: float, fixed: np.ndarray) -> np.ndarray:
    """argmin |y - x|^2 + lam |D3 y|^2 with y[fixed] = x[fixed]; x (N, 3) -> (N, 3).

    Solved for the correction ``r = y - x`` (zero on the fixed frames) as the least-squares
    problem ``[I; sqrt(lam) D3_free] r = [0; -sqrt(lam) D3 x]`` (QR-based, so its condition
    number is the square root of the normal equations'): a path without jerk, such as a
    constant-velocity dolly, comes back unchanged to round-off even for a large ``lam``.
    """
    n = len(x)
    if lam <= 0.0 or n < 4:
        return x.copy()
    d3 = np.diff(np.eye(n), n=3, axis=0)  # (N - 3, N) third-difference operator
    free = np.setdiff1d(np.arange(n), fixed)
    root = np.sqrt(lam)
    a = np.concatenate([np.eye(len(free)), root * d3[:, free]])  # (F + N - 3, F)
    b = np.concatenate([np.zeros((len(free), 3)), -root * (d3 @ x)])  # (F + N - 3, 3)
    y = x.copy()
    y[free] += np.linalg.lstsq(a, b, rcond=None)[0]
    return y


def _fixed_frames(n: int, keyframes) -> np.ndarray:
    frames = np.unique(np.array([0, n - 1, *keyframes], np.int64))
    bad = frames[(frames < 0) | (frames >= n)]
    if bad.size:
        raise InputError(
            f"smoothing keyframe {int(bad[0])} is outside the shot's frames 0..{n - 1}"
        )
    return frames


def _aim(poses: WorldPoses, position, aim, screen, fallback_yaw):
    """Rotations (N, 3, 3) putting ``aim`` at ``screen``, and the real head's max screen error."""
    roll = np.radians(poses.roll_deg)
    yaw, pitch = solve_orientation(
        position, aim, screen, poses.fov_deg, poses.aspect, fallback_yaw=fallback_yaw, roll=roll
    )
    rotation = yaw_pitch_roll_to_matrix(yaw, pitch, roll)
    seen = project(poses.head, position, rotation, poses.fov_deg, poses.aspect)
    return rotation, float(np.max(np.abs(seen - screen)))


def smooth_poses(
    poses: WorldPoses,
    screen,
    fps: float,
    config: SmoothingConfig = SmoothingConfig(),
    fallback_yaw=0.0,
) -> SmoothingResult:
    """Smooth world camera poses while keeping keyframes and framing (module docstring).

    Args:
        poses: the cameras, with ``poses.head`` the real head centre per frame (metres).
        screen: (N, 2) requested screen position (px, py) of the head per frame.
        fps: frames per second.
        config: strength, framing tolerance and extra keyframes.
        fallback_yaw: scalar or (N,) radians, the yaw of a camera straight above the head
            (as in :func:`cinecam.geometry.character.world_from_local`: the heading).

    Returns:
        :class:`SmoothingResult`; its poses meet ``config.framing_tolerance`` on every frame.
    """
    if not (config.strength_s >= 0.0 and np.isfinite(config.strength_s)):
        raise InputError(f"smoothing strength {config.strength_s} must be >= 0 seconds")
    if not (config.framing_tolerance > 0.0):
        raise InputError(f"framing tolerance {config.framing_tolerance} must be positive")
    screen = np.asarray(screen, np.float64)
    n = poses.n_frames
    fixed = _fixed_frames(n, config.keyframes)
    before = jerk(poses, fps)
    lam = (float(config.strength_s) * float(fps)) ** 6
    position = _low_pass(poses.position, lam, fixed)  # framing does not depend on it
    aim_strength = float(config.strength_s)
    for _ in range(MAX_HALVINGS + 1):
        aim = _low_pass(poses.head, (aim_strength * float(fps)) ** 6, fixed)
        rotation, error = _aim(poses, position, aim, screen, fallback_yaw)
        if error <= config.framing_tolerance:
            break
        aim_strength /= 2.0
    else:  # even a light aim smoothing misses the tolerance: aim at the real head
        aim_strength = 0.0
        rotation, error = _aim(poses, position, poses.head, screen, fallback_yaw)
    out = replace(poses, position=position, quaternion=matrix_to_quaternion(rotation))
    return SmoothingResult(
        out, float(config.strength_s), aim_strength, error, before, jerk(out, fps)
    )


def smooth_trajectory(traj, config: SmoothingConfig = SmoothingConfig()):
    """Smooth a trajectory (any dataclass with ``local``, ``fps``, ``world()`` and ``character()``,
    such as :class:`cinecam.data.trajectory.Trajectory`) in world space.

    Returns:
        (trajectory, result): a copy whose local frames are the smoothed cameras expressed in
        the same character track (so ``copy.world()`` gives the smoothed poses back), and the
        :class:`SmoothingResult`. The copy's (px, py) are where the head really lands, within
        ``config.framing_tolerance`` of the requested ones; keyframes are unchanged.
    """
    from dataclasses import replace

    traj.validate()
    track: CharacterTrack = traj.character()
    result = smooth_poses(
        traj.world(), traj.local[:, 3:5], traj.fps, config, fallback_yaw=track.heading
    )
    local = local_from_world(result.poses, track, traj.character_height)
    # a frame requested inside the image stays inside it
    inside = np.abs(traj.local[:, 3:5]) <= 1.0
    local[:, 3:5] = np.where(inside, np.clip(local[:, 3:5], -1.0, 1.0), local[:, 3:5])
    fixed = _fixed_frames(traj.n_frames, config.keyframes)
    local[fixed] = traj.local[fixed]  # exact, not merely within float round-off
    return replace(traj, local=local), result


__all__ = [
    "Jerk",
    "SmoothingConfig",
    "SmoothingResult",
    "jerk",
    "smooth_poses",
    "smooth_trajectory",
]

"""Handheld: a style layer of operator shake applicable to any move (film grammar).

The shake is a STATED CHOICE, not a fit to a published measurement (none of the camera-shake
studies we know of gives per-axis spectra of a shoulder-held camera that we could cite with
numbers). Chosen so that it reads as a steady handheld operator, not as an earthquake:

- frequency content: each axis is a sum of :data:`N_COMPONENTS` sinusoids with frequencies drawn
  uniformly in :data:`FREQ_HZ` = [0.3, 3.0] Hz (breathing, body sway and the gait of a walking
  operator, whose step rate is about 1.8-2 Hz), random phases, and amplitudes falling as 1 / f
  (slow drift dominates, as in a held camera);
- amplitudes (root mean square per axis over the shot): camera position
  :data:`POSITION_RMS_H` = 0.003 h (about 5 mm for a 1.8 m character) from 1 h away, scaled by
  the distance to the head below 1 h (an operator holding a close-up keeps its distance: 0.1 h
  away the shake is 0.0003 h), yaw and pitch
  :data:`ANGLE_RMS_DEG` = 0.35 degrees, roll :data:`ROLL_RMS_DEG` = 0.25 degrees;
- frequencies above half the frame rate are folded to it (a 6 fps set keeps the drift only).

Rotation shake moves the head in the image by the small-angle image motion of a yaw / pitch
jitter (``dpx = dyaw / tan_half_h``, ``dpy = dpitch / tan_half_v``, radians) and adds to the
lens roll. Everything is drawn from the caller's generator, so it is deterministic from the seed.
"""

from __future__ import annotations

import math

import numpy as np

N_COMPONENTS = 4
FREQ_HZ = (0.3, 3.0)
POSITION_RMS_H = 0.003
ANGLE_RMS_DEG = 0.35
ROLL_RMS_DEG = 0.25


def shake(rng: np.random.Generator, n: int, frames: int, fps: float) -> np.ndarray:
    """(n, frames, 6) shake signals (dx, dy, dz in h; dyaw, dpitch, droll in degrees).

    Always draws the same amount from ``rng`` for given (n, frames).
    """
    freq = rng.uniform(*FREQ_HZ, (n, 6, N_COMPONENTS))
    freq = np.minimum(freq, fps / 2.0)
    phase = rng.uniform(0.0, 2.0 * math.pi, (n, 6, N_COMPONENTS))
    weight = 1.0 / freq
    weight = weight / np.sqrt((weight**2).sum(-1, keepdims=True) / 2.0)  # unit RMS per axis
    t = np.arange(frames, dtype=np.float64) / fps  # (F,)
    wave = np.sin(2.0 * math.pi * freq[..., None] * t + phase[..., None])  # (n, 6, K, F)
    signal = (weight[..., None] * wave).sum(2)  # (n, 6, F), RMS ~ 1
    scale = np.array([POSITION_RMS_H] * 3 + [ANGLE_RMS_DEG, ANGLE_RMS_DEG, ROLL_RMS_DEG])
    return np.transpose(signal, (0, 2, 1)) * scale  # (n, F, 6)


def apply_shake(
    local: np.ndarray, lens: np.ndarray, signal: np.ndarray, aspect: float, distance: np.ndarray
):
    """Add a shake (n, F, 6) to local (n, F, 5) and lens (n, F, 2) in place.

    Position shake (scaled by ``min(1, distance)``, distance (n, F) camera-head in h) is added
    to the camera position; yaw / pitch shake moves the head in the image by the small-angle
    image motion for the frame's fov; roll shake adds to the roll.
    """
    tv = np.tan(np.radians(lens[..., 0]) / 2.0)
    th = aspect * tv
    local[..., :3] += signal[..., :3] * np.minimum(distance, 1.0)[..., None]
    local[..., 3] += np.radians(signal[..., 3]) / th  # yaw > 0 turns left: the head moves right
    local[..., 4] += np.radians(signal[..., 4]) / tv  # pitch up: the head moves down the image
    lens[..., 1] += signal[..., 5]

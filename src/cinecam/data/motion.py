"""How long a camera moves: the frames of motion before a shot's static padding.

Shared by the data (a generated sequence's motion length), the pipeline (trimming a sample's
padding) and the evaluator (the velocity attribute).
"""

from __future__ import annotations

import numpy as np

from cinecam.errors import InputError


def check_batch(local) -> np.ndarray:
    """``local`` as a float64 (N, F >= 2, 5) array of finite frames; InputError otherwise."""
    x = np.asarray(local, dtype=np.float64)
    if x.ndim != 3 or x.shape[-1] != 5 or x.shape[1] < 2:
        raise InputError(f"trajectories must have shape (N, F >= 2, 5), got {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = int(np.argwhere(~np.isfinite(x))[0, 0])
        raise InputError(f"trajectory {bad}: contains NaN or infinite frames")
    return x


def rest_deviation(local, rest_frames: int = 5) -> np.ndarray:
    """(N, F) each frame's deviation from the rest pose (the median of the last ``rest_frames``
    frames): the larger of the position change relative to the rest distance and the screen
    change. :func:`motion_length` reads the end of the motion from it."""
    x = check_batch(local)
    rest = np.median(x[:, -min(rest_frames, x.shape[1]) :], axis=1, keepdims=True)  # (N, 1, 5)
    d_rest = np.maximum(np.linalg.norm(rest[..., :3], axis=-1), 1e-6)  # (N, 1)
    dev_pos = np.linalg.norm(x[..., :3] - rest[..., :3], axis=-1) / d_rest  # (N, F)
    dev_scr = np.abs(x[..., 3:5] - rest[..., 3:5]).max(axis=-1)  # (N, F)
    return np.maximum(dev_pos, dev_scr)


def motion_length(local, tol: float = 0.01, rest_frames: int = 5) -> np.ndarray:
    """Frames of motion before the static padding, robust to small noise in the padding.

    Each frame's deviation from the rest pose (the median of the last ``rest_frames`` frames,
    which averages out noise in a generated padding) is the larger of the position change
    relative to the rest distance and the screen change. The last frame whose deviation exceeds
    ``tol`` and the last one exceeding ``2 tol`` give the deviation's slope, from which its zero
    crossing is extrapolated, so a constant-speed motion gets its exact length whatever ``tol``
    and however slow. The length counts the frames from the first to the one where the camera
    arrives (the synthetic data's convention: motion over frames 0 .. L - 1, padding after).

    Args:
        local: (N, F, 5) trajectories.
        tol: deviation taken as "still moving"; keep it about 3x above the padding's noise.
        rest_frames: frames at the end whose median is the rest pose.

    Returns:
        (N,) int64 lengths in [0, F]; 0 for a sequence that never moves by more than ``tol``.
    """
    x = check_batch(local)
    n, f, _ = x.shape
    dev = rest_deviation(x, rest_frames)  # (N, F)

    def last_above(level: float) -> tuple[np.ndarray, np.ndarray]:
        above = dev > level
        return above.any(axis=1), f - 1 - np.argmax(above[:, ::-1], axis=1)

    moving, last = last_above(tol)  # (N,), (N,) last frame still moving
    moving2, last2 = last_above(2.0 * tol)
    rows = np.arange(n)
    first = np.where(moving2 & (last2 < last), last2, np.maximum(last - 1, 0))
    span = np.maximum(last - first, 1)
    slope = (dev[rows, first] - dev[rows, last]) / span  # deviation lost per frame
    extra = np.where(slope > 0, dev[rows, last] / np.where(slope > 0, slope, 1.0), 1.0)
    extra = np.clip(extra, 0.0, 2.0 * span + 1.0)  # a noisy slope cannot run away
    length = np.clip(np.rint(last + extra) + 1, 0, f).astype(np.int64)
    return np.where(moving, length, 0)

"""The patch read-out's seams, and the filter the pipeline applies to remove them.

The denoiser reads out each patch of ``patch`` frames with its own linear map
(:mod:`cinecam.model.denoiser`), so its clean estimate is smooth inside a patch but can step
slightly from one patch to the next: unfiltered, most of a sample's jerk (1/s^3) sits on the
third differences that straddle a seam (frames 9|10, 19|20, ... at patch 10), a visible hitch
every patch (docs/MODEL.md, "Seam filter", has the figures; the ``seams`` protocol of
``cinecam evaluate`` measures it).

The fix applied to the sampled sequence is a minimum-jerk correction: per feature channel
(log distance, direction, screen position: the scale-aware features, so a close-up and a long
shot are corrected alike), the sequence ``y`` minimising ``|y - x|^2 + s^6 |D3 y|^2`` with the
first and last frames held, where ``D3`` is the third difference and ``s`` a time scale in
frames. It is a linear map of the sequence, computed once per (frames, s) as a (T, T) matrix.
A path without jerk (a constant-velocity move) comes back unchanged, and the ends are exact,
so keyframes are untouched. With a hold channel, only the move is corrected: the segment up to
the frame where the hold starts, with that frame held too, so the pose the camera arrives at
and the still padding after it are the network's own. (The world-space smoother of
:mod:`cinecam.geometry.smoothing` solves the same problem per shot, for a moving character.)
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import torch

from cinecam.errors import InputError


def default_seam_filter(patch: int) -> float:
    """The default time scale (frames) for a model reading out ``patch`` frames per token:
    ``patch / 5`` (2 frames at patch 10). Patch 1 has no seams: 0."""
    return 0.0 if patch <= 1 else patch / 5.0


@lru_cache(maxsize=1024)
def _operator(frames: int, scale: float) -> np.ndarray:
    """(T, T) matrix A with y = A x the minimum-jerk correction of x, ends held."""
    n = frames
    a_mat = np.eye(n)
    if scale <= 0 or n < 4:
        return a_mat
    d3 = np.diff(np.eye(n), n=3, axis=0)  # (N - 3, N)
    free = np.arange(1, n - 1)
    root = scale**3  # sqrt(lam) with lam = scale^6
    lhs = np.concatenate([np.eye(len(free)), root * d3[:, free]])  # (F + N - 3, F)
    rhs = np.concatenate([np.zeros((len(free), n)), -root * d3])  # (F + N - 3, N)
    a_mat[free] += np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    a_mat.setflags(write=False)
    return a_mat


def check_seam_filter(scale, frames: int) -> float:
    """``scale`` as a float in [0, frames], or a one-line error."""
    try:
        s = float(scale)
    except (TypeError, ValueError):
        s = float("nan")
    if isinstance(scale, bool) or not math.isfinite(s) or not 0.0 <= s <= frames:
        raise InputError(
            f"seam filter must be a number of frames in [0, {frames}] (0 = off), got {scale!r}"
        )
    return s


def filter_seams(
    x: torch.Tensor, scale: float, channels: int, last: np.ndarray | None = None
) -> torch.Tensor:
    """Minimum-jerk correction of (B, T, C) sequences along T, on the first ``channels``.

    ``last`` (B,) is the last frame of each row's move (held, like frame 0; the frames after it
    are left as they are); None = T - 1. The remaining channels (the hold flag) are returned
    as they are; ``scale`` 0 returns ``x``.
    """
    b, t = int(x.shape[0]), int(x.shape[1])
    if scale <= 0 or t < 4:
        return x
    ends = np.full(b, t - 1) if last is None else np.clip(np.asarray(last, np.int64), 0, t - 1)
    out = x.clone()
    for end in np.unique(ends):
        n = int(end) + 1
        if n < 4:
            continue
        rows = torch.as_tensor(np.flatnonzero(ends == end))
        a_mat = torch.tensor(_operator(n, float(scale)), dtype=x.dtype, device=x.device)
        seg = x[rows, :n, :channels]
        out[rows, :n, :channels] = torch.einsum("st,btc->bsc", a_mat, seg)
    return out

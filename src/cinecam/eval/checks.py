"""Motion checks of generated cameras: where the jerk sits, patch seams, and velocity words.

Pure functions of (N, F, 5) local trajectories; the protocols ``keyframe_jerk``, ``seams`` and
``velocity`` of :mod:`cinecam.eval.protocols` run them on generated and real sets.

- :func:`jerk_profile`: the jerk of a set overall, per sample (median, share of the worst 5%)
  and by region of the shot: the first and last F/20 frames (``ends``: the keyframe snap's
  fade), the rest of the first and last F/5 (``window``: the keyframe projection's window)
  and the ``middle``.
- :func:`seam_jerk`: the jerk of the third differences that straddle a boundary between the
  denoiser's patches against the others; a model whose patches do not join scores a
  ``seam_ratio`` well above 1 (real shots: about 1).
- :func:`velocity_check`: per velocity word, whether the move lasts as long as the word says
  (the evaluator's velocity check), when the camera arrives relative to the true motion
  length, and whether it then holds still.

Jerk is measured as :func:`cinecam.eval.metrics.jerk` does: positions divided by each
sequence's first-frame distance, third differences times ``fps**3`` (1/s^3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cinecam.data.motion import check_batch, motion_length, rest_deviation
from cinecam.errors import InputError

#: Share of samples whose part of the total jerk :func:`jerk_profile` reports.
WORST_SHARE = 0.05
#: Deviation from the rest pose (relative to the rest distance, or screen units) below which
#: a shot counts as still: the tolerance of :func:`cinecam.data.motion.motion_length`.
STILL_TOL = 0.01
VELOCITY_WORDS = ("fast", "normal", "slow")


def jerk_by_frame(local, fps: float) -> np.ndarray:
    """(N, F - 3) jerk magnitudes (1/s^3); entry n is the third difference of frames n..n+3."""
    x = check_batch(local)
    if x.shape[1] < 4:
        raise InputError(f"jerk needs at least 4 frames, got {x.shape[1]}")
    if not fps > 0:
        raise InputError(f"fps must be positive, got {fps}")
    d0 = np.maximum(np.linalg.norm(x[:, :1, :3], axis=-1, keepdims=True), 1e-9)  # (N, 1, 1)
    return np.linalg.norm(np.diff(x[..., :3] / d0, n=3, axis=1), axis=-1) * fps**3


def shot_regions(frames: int) -> dict[str, np.ndarray]:
    """(F - 3,) bool masks over the third differences of an F-frame shot, by the region of
    each difference's centre frame (n + 1 for frames n..n+3): ``ends`` (the first and last
    F/20 frames), ``window`` (the rest of the first and last F/5), ``middle``."""
    fade, window = max(1, frames // 20), max(1, frames // 5)
    centre = np.arange(frames - 3) + 1
    from_end = frames - 1 - centre  # frames after the centre
    edge = np.minimum(centre, from_end)
    return {
        "ends": edge < fade,
        "window": (edge >= fade) & (edge < window),
        "middle": edge >= window,
    }


def jerk_profile(local, fps: float, worst: float = WORST_SHARE) -> dict[str, float]:
    """Where a set's jerk sits (see the module doc).

    Returns:
        ``jerk`` (mean over frames and samples, as :func:`cinecam.eval.metrics.jerk`),
        ``jerk_median`` (median of the samples' own mean jerks), ``jerk_worst`` (percent of
        the total carried by the worst ``worst`` share of samples) and ``jerk_ends``,
        ``jerk_window``, ``jerk_middle`` (mean jerk of each region; NaN for an empty one).
    """
    j = jerk_by_frame(local, fps)  # (N, F - 3)
    per = j.mean(axis=1)
    k = max(1, int(round(worst * len(per))))
    total = float(per.sum())
    out = {
        "jerk": float(j.mean()),
        "jerk_median": float(np.median(per)),
        "jerk_worst": 100.0 * float(np.sort(per)[-k:].sum() / total) if total > 0 else 0.0,
    }
    for name, mask in shot_regions(j.shape[1] + 3).items():
        out[f"jerk_{name}"] = float(j[:, mask].mean()) if mask.any() else float("nan")
    return out


def seam_mask(frames: int, patch: int) -> np.ndarray:
    """(F - 3,) bool: the third differences whose frames n..n+3 cross a boundary between
    ``patch``-frame patches (``n mod patch >= patch - 3``)."""
    if patch < 1:
        raise InputError(f"patch must be >= 1 frame, got {patch}")
    phase = np.arange(frames - 3) % patch
    return phase >= patch - 3


def seam_jerk(local, fps: float, patch: int) -> dict[str, float]:
    """Jerk at the patch seams against inside the patches.

    Returns:
        ``seam_jerk`` and ``inside_jerk`` (mean jerk, 1/s^3, of the third differences that
        cross a patch boundary / that do not), ``seam_ratio`` (their ratio; NaN when no
        difference lies inside a patch, i.e. ``patch <= 3``, or the inside is still) and
        ``jerk``.
    """
    j = jerk_by_frame(local, fps)
    seam = seam_mask(j.shape[1] + 3, patch)
    inside = float(j[:, ~seam].mean()) if (~seam).any() else float("nan")
    at = float(j[:, seam].mean()) if seam.any() else float("nan")
    ratio = at / inside if np.isfinite(inside) and inside > 0 else float("nan")
    return {"jerk": float(j.mean()), "seam_jerk": at, "inside_jerk": inside, "seam_ratio": ratio}


def arrival_frame(local, share: float = 0.05) -> np.ndarray:
    """(N,) the first frame from which each camera stays within ``share`` of its largest
    deviation from the rest pose (0 for a camera that never moves)."""
    dev = rest_deviation(local)
    above = dev > share * dev.max(axis=1, keepdims=True)
    last = dev.shape[1] - 1 - np.argmax(above[:, ::-1], axis=1)
    return np.where(above.any(axis=1) & (dev.max(axis=1) > 0), last + 1, 0)


def settle_deviation(local, length) -> np.ndarray:
    """(N,) the largest deviation from the rest pose from frame ``length + 2`` to the last
    five (the rest pose's own) frames: 0 for a camera that holds still once its move is
    done; NaN where no such frame is left."""
    dev = rest_deviation(local)
    length = np.asarray(length, dtype=np.int64)
    out = np.full(dev.shape[0], np.nan)
    for i, n in enumerate(length):
        if n + 2 < dev.shape[1] - 5:
            out[i] = float(dev[i, n + 2 : -5].max())
    return out


def velocity_check(local, words: Sequence[str | None], length) -> dict[str, dict[str, float]]:
    """Per velocity word: does the move take as long as asked, and does it then hold still?

    Args:
        local: (N, F, 5) trajectories.
        words: N requested velocity words (``fast``, ``normal``, ``slow``; None: not asked).
        length: (N,) true motion lengths in frames (the real shots' own), against which
            arrival and settling are measured.

    Returns:
        ``{word: {"count", "velocity_pct" (share whose detected motion length names the
        word), "arrival_ratio" (median arrival frame / true length; real shots about 0.95),
        "settle" (median :func:`settle_deviation`), "settled_pct" (share settled within
        :data:`STILL_TOL`)}}`` for each word that occurs.
    """
    from cinecam.data.synthetic.properties import classify_velocity

    x = check_batch(local)
    words = list(words)
    length = np.asarray(length, dtype=np.int64)
    if len(words) != x.shape[0] or length.shape != (x.shape[0],):
        raise InputError(f"{len(words)} words and {length.shape} lengths for {x.shape[0]} shots")
    got = np.asarray(classify_velocity(motion_length(x, STILL_TOL), frames=x.shape[1]), object)
    ratio = arrival_frame(x) / np.maximum(length, 1)
    settle = settle_deviation(x, length)
    out = {}
    for word in VELOCITY_WORDS:
        m = np.array([w == word for w in words])
        if not m.any():
            continue
        s = settle[m][np.isfinite(settle[m])]
        out[word] = {
            "count": int(m.sum()),
            "velocity_pct": 100.0 * float(np.mean(got[m] == word)),
            "arrival_ratio": float(np.median(ratio[m])),
            "settle": float(np.median(s)) if len(s) else float("nan"),
            "settled_pct": 100.0 * float(np.mean(s <= STILL_TOL)) if len(s) else float("nan"),
        }
    return out

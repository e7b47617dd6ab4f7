"""Evaluation metrics of the paper (§5, after text-to-motion): pure functions on arrays.

Every function here takes arrays (and, where it samples, an explicit ``numpy.random.Generator``)
and returns numbers; the feature extractor (the movement classifier) lives in
:mod:`cinecam.eval.classifier`, so the metrics can score features of any origin.

- :func:`frechet_distance`  FID between two feature sets (paper: 12,000 samples).
- :func:`diversity`         mean feature distance of random pairs (Div).
- :func:`multimodality`     mean diversity among samples of the same prompt (MM).
- :func:`r_precision`       movement-class accuracy (the paper's "R Prec").
- :func:`kf_dist`           distance of the frames at each end to the requested keyframes.
- :func:`jerk`              smoothness: mean third-derivative magnitude of scale-free positions.
- :func:`confidence_interval`  mean and Student-t interval over replications.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from cinecam.errors import InputError


def _features(feats, name: str) -> np.ndarray:
    arr = np.asarray(feats, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 1:
        raise InputError(f"{name}: expected a (N, D) feature array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: features contain NaN or infinite values")
    return arr


def _local(local, name: str = "trajectories") -> np.ndarray:
    arr = np.asarray(local, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[-1] != 5:
        raise InputError(f"{name}: expected shape (N, F, 5), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or infinite values")
    return arr


def frechet_distance(feats_a, feats_b) -> float:
    """Fréchet distance between Gaussians fitted to two feature sets (FID).

    ``|mu_a - mu_b|^2 + tr(S_a) + tr(S_b) - 2 tr((S_a S_b)^(1/2))``. The matrix square root's
    trace is computed from the eigenvalues of the symmetric ``S_a^(1/2) S_b S_a^(1/2)``, which
    equal those of ``S_a S_b`` and stay real for positive semi-definite inputs (no scipy needed).

    Args:
        feats_a: (N_a, D) features, N_a >= 2.
        feats_b: (N_b, D) features, N_b >= 2.

    Returns:
        The distance (>= 0, in squared feature units).
    """
    a = _features(feats_a, "feats_a")
    b = _features(feats_b, "feats_b")
    if a.shape[1] != b.shape[1]:
        raise InputError(f"feature widths differ: {a.shape[1]} vs {b.shape[1]}")
    if a.shape[0] < 2 or b.shape[0] < 2:
        raise InputError("FID needs at least 2 samples in each set")
    mu_a, mu_b = a.mean(0), b.mean(0)
    cov_a = np.cov(a, rowvar=False).reshape(a.shape[1], a.shape[1])  # (D, D)
    cov_b = np.cov(b, rowvar=False).reshape(b.shape[1], b.shape[1])  # (D, D)
    w_a, v_a = np.linalg.eigh(cov_a)
    sqrt_a = (v_a * np.sqrt(np.clip(w_a, 0.0, None))) @ v_a.T
    middle = sqrt_a @ cov_b @ sqrt_a
    middle = 0.5 * (middle + middle.T)
    tr_sqrt = float(np.sqrt(np.clip(np.linalg.eigvalsh(middle), 0.0, None)).sum())
    diff = mu_a - mu_b
    value = float(diff @ diff + np.trace(cov_a) + np.trace(cov_b) - 2.0 * tr_sqrt)
    return max(value, 0.0)


def _random_pairs(n: int, n_pairs: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n_pairs`` index pairs (i, j) with i != j, drawn uniformly from range(n)."""
    i = rng.integers(0, n, size=n_pairs)
    j = rng.integers(0, n - 1, size=n_pairs)
    j = j + (j >= i)  # skip i itself: j is uniform over the other n - 1 indices
    return i, j


def diversity(feats, rng: np.random.Generator, n_pairs: int = 300) -> float:
    """Mean Euclidean distance between the features of random pairs of distinct samples (Div).

    Args:
        feats: (N, D) features, N >= 2.
        rng: source of the random pairs.
        n_pairs: number of pairs (text-to-motion and the paper: 300).

    Returns:
        Mean pair distance in feature units.
    """
    f = _features(feats, "feats")
    if f.shape[0] < 2:
        raise InputError("diversity needs at least 2 samples")
    if n_pairs < 1:
        raise InputError(f"n_pairs must be >= 1, got {n_pairs}")
    i, j = _random_pairs(f.shape[0], n_pairs, rng)
    return float(np.linalg.norm(f[i] - f[j], axis=1).mean())


def multimodality(feats_by_prompt: Sequence, rng: np.random.Generator, n_pairs: int = 10) -> float:
    """Mean, over prompts, of the diversity among samples generated from the same prompt (MM).

    Args:
        feats_by_prompt: one (S_k, D) feature array per prompt, S_k >= 2 (paper: ~100 samples
            for each of tens of prompts).
        rng: source of the random pairs.
        n_pairs: pairs drawn per prompt (text-to-motion: 10).

    Returns:
        Mean within-prompt pair distance in feature units.
    """
    if len(feats_by_prompt) == 0:
        raise InputError("multimodality needs at least one prompt")
    per_prompt = [diversity(f, rng, n_pairs) for f in feats_by_prompt]
    return float(np.mean(per_prompt))


def r_precision(pred_classes, true_classes) -> float:
    """Share of sequences whose predicted movement class equals the prompt's (paper: R Prec).

    Args:
        pred_classes: (N,) predicted class ids.
        true_classes: (N,) requested class ids.

    Returns:
        Accuracy in [0, 1] (the paper reports it in %).
    """
    pred = np.asarray(pred_classes).reshape(-1)
    true = np.asarray(true_classes).reshape(-1)
    if pred.shape != true.shape or pred.size == 0:
        raise InputError(
            f"class arrays must be non-empty and equal in length: {pred.shape} vs {true.shape}"
        )
    return float(np.mean(pred == true))


def kf_dist(local, start_kf=None, end_kf=None, k: int = 3, reduce: str = "mean") -> float:
    """Keyframe distance: how closely the frames at each end meet the requested keyframes.

    For a start keyframe the first ``k`` frames are compared, for an end keyframe the last ``k``;
    each comparison is the L2 distance over the 5 numbers (x, y, z, px, py). ``reduce="mean"``
    averages the ``k`` distances, the paper's "average L2 distance on the nearest 3 frames",
    which also penalises a jump just after the keyframe; ``reduce="min"`` takes the closest of
    them. The result is averaged over all requested keyframes of all sequences.

    Args:
        local: (N, F, 5) generated trajectories, F >= k.
        start_kf: (N, 5) requested first frames, or None.
        end_kf: (N, 5) requested last frames, or None.
        k: frames compared at each end.
        reduce: "mean" or "min" over the k frames.

    Returns:
        Mean distance (character heights and screen units mixed, as in the paper).
    """
    x = _local(local)
    n, f, _ = x.shape
    if start_kf is None and end_kf is None:
        raise InputError("kf_dist needs a start or an end keyframe")
    if not 1 <= k <= f:
        raise InputError(f"k must be in [1, {f}], got {k}")
    if reduce not in ("mean", "min"):
        raise InputError(f"reduce must be 'mean' or 'min', got {reduce!r}")
    dists = []
    for name, kf, frames in (("start_kf", start_kf, x[:, :k]), ("end_kf", end_kf, x[:, f - k :])):
        if kf is None:
            continue
        kf = np.asarray(kf, dtype=np.float64)
        if kf.shape != (n, 5):
            raise InputError(f"{name}: expected shape ({n}, 5), got {kf.shape}")
        d = np.linalg.norm(frames - kf[:, None, :], axis=-1)  # (N, k)
        dists.append(d.mean(1) if reduce == "mean" else d.min(1))
    return float(np.mean(np.concatenate(dists)))


def jerk(local, fps: float) -> float:
    """Mean magnitude of the third time derivative of the camera position (smoothness).

    Positions are divided by each sequence's first-frame distance, so a close-up and a long
    shot of the same motion score the same; the unit is (first-frame distances) / s^3.
    Third differences ``x[n+3] - 3 x[n+2] + 3 x[n+1] - x[n]`` times ``fps^3``.

    Args:
        local: (N, F, 5) trajectories, F >= 4.
        fps: frames per second.

    Returns:
        Mean jerk magnitude over all frames and sequences.
    """
    x = _local(local)
    if x.shape[1] < 4:
        raise InputError(f"jerk needs at least 4 frames, got {x.shape[1]}")
    if not fps > 0:
        raise InputError(f"fps must be positive, got {fps}")
    pos = x[..., :3]  # (N, F, 3)
    d0 = np.linalg.norm(pos[:, 0], axis=-1)  # (N,)
    pos = pos / np.maximum(d0, 1e-9)[:, None, None]
    third = np.diff(pos, n=3, axis=1) * fps**3  # (N, F - 3, 3)
    return float(np.linalg.norm(third, axis=-1).mean())


@dataclass(frozen=True)
class Interval:
    """A mean with a two-sided confidence interval ``[low, high]`` over ``n`` replications."""

    mean: float
    low: float
    high: float
    half_width: float
    n: int
    level: float

    def to_dict(self) -> dict:
        return {
            "mean": self.mean,
            "low": self.low,
            "high": self.high,
            "half_width": self.half_width,
            "n": self.n,
            "level": self.level,
        }


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta I_x(a, b) for x in [0, 1]."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _betacf(a, b, x) / a
    return 1.0 - math.exp(log_front) * _betacf(b, a, 1.0 - x) / b


def student_t_quantile(p: float, df: float) -> float:
    """Quantile of Student's t distribution (p in (0, 1), df > 0), by bisection on its CDF."""
    if not 0.0 < p < 1.0 or not df > 0:
        raise InputError(f"student_t_quantile needs 0 < p < 1 and df > 0, got p={p}, df={df}")
    if p < 0.5:
        return -student_t_quantile(1.0 - p, df)

    def cdf(t: float) -> float:  # for t >= 0
        return 1.0 - 0.5 * _betainc(df / 2.0, 0.5, df / (df + t * t))

    lo, hi = 0.0, 1.0
    while cdf(hi) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if cdf(mid) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


def confidence_interval(values, level: float = 0.95) -> Interval:
    """Mean and Student-t confidence interval of a metric measured over replications.

    Args:
        values: (R,) one value per replication; NaN values are rejected.
        level: coverage of the two-sided interval, in (0, 1).

    Returns:
        :class:`Interval`; with a single value the half width is NaN (no spread is known).
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise InputError("confidence_interval needs one or more finite values")
    if not 0.0 < level < 1.0:
        raise InputError(f"level must be in (0, 1), got {level}")
    mean = float(v.mean())
    if v.size < 2:
        half = float("nan")
    else:
        sem = float(v.std(ddof=1)) / math.sqrt(v.size)
        half = student_t_quantile(0.5 + level / 2.0, v.size - 1) * sem
    return Interval(mean, mean - half, mean + half, half, int(v.size), level)


def pass_rate_interval(correct: int, count: int, level: float = 0.95) -> Interval:
    """A pass rate in percent with its Wilson score interval (counts, not replications).

    Args:
        correct: sequences that passed, 0 <= correct <= count.
        count: sequences checked, >= 1.
        level: coverage of the two-sided interval, in (0, 1).

    Returns:
        :class:`Interval` in percent: ``mean`` = 100 correct / count, ``low`` / ``high`` the
        Wilson bounds (inside [0, 100], asymmetric near the ends), ``half_width`` half their
        distance, ``n`` = count.
    """
    if count < 1 or not 0 <= correct <= count:
        raise InputError(
            f"pass_rate_interval needs 0 <= correct <= count, count >= 1, got {correct}, {count}"
        )
    if not 0.0 < level < 1.0:
        raise InputError(f"level must be in (0, 1), got {level}")
    z = NormalDist().inv_cdf(0.5 + level / 2.0)
    p = correct / count
    denom = 1.0 + z * z / count
    centre = (p + z * z / (2 * count)) / denom
    half = z * math.sqrt(p * (1 - p) / count + z * z / (4 * count * count)) / denom
    # the bounds at p = 0 and 1 are exactly 0 and 1 (not rounding's 1e-15 off)
    low = 0.0 if correct == 0 else max(0.0, centre - half)
    high = 1.0 if correct == count else min(1.0, centre + half)
    return Interval(100.0 * p, 100.0 * low, 100.0 * high, 50.0 * (high - low), int(count), level)

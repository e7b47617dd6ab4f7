"""Classifier-free guidance (Ho & Salimans 2022; the paper's eq. for f_c), as a tiny function.

    f_c(x_t, t, c) = f(x_t, t, null) + w (f(x_t, t, c) - f(x_t, t, null))

applied to whatever the network predicts (eps, x0 or v: all are affine in the output, so the
combination means the same for each). w = 1 (the paper's sweet spot) is the conditional
prediction alone, and the unconditional pass is skipped; otherwise both passes run as one doubled
batch. The conditioning is opaque here: the caller says how to stack two of them.

Guidance interval (Kynkaanniemi et al., "Applying guidance in a limited interval improves sample
and distribution quality in diffusion models", NeurIPS 2024): w > 1 is applied only at the noise
levels t / T inside ``interval``; elsewhere the conditional prediction is used alone (one network
pass, as at w = 1). ``interval`` = (lo, hi) with 0 <= lo < hi <= 1; :data:`FULL_INTERVAL`
(0, 1) is plain guidance. The first step matters most: at t = T-1 the x0 estimate is the
condition's mean, and extrapolating it past the data sets framings (distance, angle, screen
position) that the later steps never pull back (docs/MODEL.md, "Guidance scale and interval").

Guidance at the start (``start`` = (fraction, w0)): the scale also varies over the frames. The
first ``round(fraction * T)`` frames ramp linearly from ``w0`` at frame 0 to ``w``; the rest get
``w``. Guidance extrapolates away from the unconditional prediction, whose framing is the data's
average, and at the first frames that can carry the start framing past the one the words name
(a push-in that starts too far away; docs/MODEL.md, "Guidance start ramp"). ``w0 = 1`` there
keeps the conditional start and the guided move. A fraction of 0 (the default, :data:`NO_START`
= (0, 1)) is off. The ramp applies only at the noise levels inside ``interval``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import torch

from cinecam.errors import InputError

#: denoise_fn(x (N, T, D), t (N,) long, cond) -> model output (N, T, D).
DenoiseFn = Callable[[torch.Tensor, torch.Tensor, Any], torch.Tensor]
#: concat_fn(cond_a, cond_b) -> one conditioning whose batch is cond_a's rows then cond_b's.
ConcatFn = Callable[[Any, Any], Any]


def classifier_free_guidance(
    cond_out: torch.Tensor, uncond_out: torch.Tensor, w: float | torch.Tensor
) -> torch.Tensor:
    """uncond + w (cond - uncond); w = 0 is unconditional, w = 1 conditional, w > 1 extrapolates.

    Args:
        cond_out: conditional network output (B, T, D).
        uncond_out: unconditional (null-condition) output, same shape.
        w: guidance scale, a number or one per frame (T,) (:func:`frame_guidance_scale`).
    """
    if isinstance(w, torch.Tensor):
        w = w.to(cond_out)[None, :, None]  # (1, T, 1)
    return uncond_out + w * (cond_out - uncond_out)


def concat_conditions(a: Any, b: Any) -> Any:
    """Default ``concat_fn``: tensors are concatenated along dim 0.

    Other conditioning types must pass their own ``concat_fn`` (e.g. a ``Conditioning.cat``).
    """
    if isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor):
        return torch.cat([a, b], dim=0)
    raise TypeError(
        f"cannot stack conditionings of type {type(a).__name__}; pass concat_fn to guidance"
    )


#: Guidance at every noise level (plain classifier-free guidance).
FULL_INTERVAL = (0.0, 1.0)


def check_guidance_interval(interval, what: str = "guidance interval") -> tuple[float, float]:
    """``interval`` as a (lo, hi) pair of floats with 0 <= lo < hi <= 1; else InputError."""
    try:
        lo, hi = (float(v) for v in interval)
    except (TypeError, ValueError):
        raise InputError(f"{what} {interval!r}: expected two numbers LO,HI in [0, 1]") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi <= 1.0):
        raise InputError(f"{what} {interval!r}: expected 0 <= LO < HI <= 1 (fractions of t / T)")
    return lo, hi


#: No ramp at the start: every frame gets the guidance scale.
NO_START = (0.0, 1.0)


def check_guidance_start(start, what: str = "guidance start") -> tuple[float, float]:
    """``start`` as a (fraction, w0) pair with 0 <= fraction < 1 and w0 a finite number >= 0;
    else InputError. Fraction 0 is no ramp."""
    try:
        frac, w0 = (float(v) for v in start)
    except (TypeError, ValueError):
        raise InputError(f"{what} {start!r}: expected two numbers FRACTION,W0") from None
    if not (math.isfinite(frac) and 0.0 <= frac < 1.0):
        raise InputError(f"{what} {start!r}: FRACTION must be in [0, 1) (of the shot's frames)")
    if not (math.isfinite(w0) and w0 >= 0.0):
        raise InputError(f"{what} {start!r}: W0 must be a finite number >= 0")
    return frac, w0


def frame_guidance_scale(
    frames: int, w: float, start: tuple[float, float] = NO_START
) -> torch.Tensor | None:
    """(frames,) float64 guidance scale per frame: ``w0`` at frame 0 rising linearly to ``w`` at
    frame K = round(fraction * frames), ``w`` from there on; None when every frame gets ``w``
    (K = 0 or w0 = w)."""
    frac, w0 = start
    k = int(round(frac * frames))
    if k == 0 or w0 == w:
        return None
    f = torch.arange(frames, dtype=torch.float64)
    return w0 + (w - w0) * (f / k).clamp(max=1.0)


def in_interval(t: torch.Tensor, interval: tuple[float, float], num_train_steps: int):
    """(B,) bool: whether each timestep's noise level t / T lies in ``interval`` (ends included)."""
    lo, hi = interval
    frac = t.double() / float(num_train_steps)
    return (frac >= lo) & (frac <= hi)


def guided_model_output(
    denoise_fn: DenoiseFn,
    x_t: torch.Tensor,
    t: torch.Tensor,
    cond: Any,
    null_cond: Any,
    w: float,
    concat_fn: ConcatFn = concat_conditions,
    cond_both: Any = None,
    interval: tuple[float, float] = FULL_INTERVAL,
    num_train_steps: int = 1000,
    start: tuple[float, float] = NO_START,
) -> torch.Tensor:
    """Guided network output at one step, with one network call.

    Args:
        denoise_fn: the network, ``denoise_fn(x, t, cond) -> output`` shaped like ``x``.
        x_t: noisy sample (B, T, D).
        t: timesteps (B,) long.
        cond: the conditioning of batch B.
        null_cond: the null (dropped) conditioning of batch B.
        w: guidance scale. w = 1 calls ``denoise_fn(x_t, t, cond)`` alone and w = 0
            ``denoise_fn(x_t, t, null_cond)`` alone, each with batch B; any other w calls it once
            with batch 2B: ``x`` = [x_t; x_t], ``t`` = [t; t], cond = concat_fn(cond, null_cond).
        concat_fn: stacks two conditionings along the batch.
        cond_both: ``concat_fn(cond, null_cond)`` computed in advance (skips the concat).
        interval: noise levels t / ``num_train_steps`` (lo, hi) at which ``w`` applies; a row
            outside it gets the conditional output (w = 1). When no row is inside, the network
            is called once with batch B.
        num_train_steps: T of the training schedule.
        start: (fraction, w0): the first frames' scale ramps from ``w0`` up to ``w``
            (:func:`frame_guidance_scale`); inside the interval only, like ``w``.

    Returns:
        Guided output (B, T, D).
    """
    w_frames = frame_guidance_scale(x_t.shape[1], w, start)
    if w_frames is not None:  # a scale per frame: both passes, whatever w is
        w = w_frames
    elif w == 1.0:
        return denoise_fn(x_t, t, cond)
    inside = None  # (B,) bool where the interval holds some rows but not all
    if tuple(interval) != FULL_INTERVAL:
        inside = in_interval(t, interval, num_train_steps)
        if not bool(inside.any()):
            return denoise_fn(x_t, t, cond)
        if bool(inside.all()):
            inside = None
    if w_frames is None and w == 0.0 and inside is None:
        return denoise_fn(x_t, t, null_cond)
    if cond_both is None:
        cond_both = concat_fn(cond, null_cond)
    x_both = torch.cat([x_t, x_t], dim=0)  # (2B, T, D): conditional rows, then unconditional
    t_both = torch.cat([t, t], dim=0)  # (2B,)
    out = denoise_fn(x_both, t_both, cond_both)  # (2B, T, D)
    cond_out, uncond_out = out.chunk(2, dim=0)  # (B, T, D) each
    guided = classifier_free_guidance(cond_out, uncond_out, w)
    if inside is not None:  # rows at a noise level outside the interval: conditional alone
        guided = torch.where(inside.to(guided.device)[:, None, None], guided, cond_out)
    return guided


def make_guided_denoiser(
    denoise_fn: DenoiseFn,
    cond: Any,
    null_cond: Any,
    w: float,
    concat_fn: ConcatFn = concat_conditions,
    interval: tuple[float, float] = FULL_INTERVAL,
    num_train_steps: int = 1000,
    start: tuple[float, float] = NO_START,
) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    """Bind conditioning, scale, interval and start ramp: returns ``f(x_t, t) -> guided output``
    for the sampling loop (``interval``, ``num_train_steps`` and ``start`` as in
    :func:`guided_model_output`).

    The doubled conditioning is built once here, not at every step.
    """
    interval = check_guidance_interval(interval)
    start = check_guidance_start(start)
    ramped = start[0] > 0.0 and start[1] != w
    cond_both = None if w in (0.0, 1.0) and not ramped else concat_fn(cond, null_cond)

    def guided(x_t: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        return guided_model_output(
            denoise_fn,
            x_t,
            t,
            cond,
            null_cond,
            w,
            concat_fn,
            cond_both=cond_both,
            interval=interval,
            num_train_steps=num_train_steps,
            start=start,
        )

    return guided

"""Clean-data projection: pass the network's x0 estimate through a constraint at every step.

Inpainting (RePaint) replaces known frames of the *noisy* sample; this instead corrects the
network's clean-data estimate x0 before the sampler uses it, so every later step denoises a
sample whose estimate already meets the constraint and the network re-plans around it. With
keyframes that conflict with the prompt, a correction faded over many frames early in sampling
becomes part of the motion the network generates, instead of a short kink added at the end.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from cinecam.diffusion.prediction import check_prediction_type, model_predictions
from cinecam.diffusion.schedules import NoiseSchedule
from cinecam.errors import InputError


def output_from_x0(
    x0: torch.Tensor, x_t: torch.Tensor, t, schedule: NoiseSchedule, prediction_type: str
) -> torch.Tensor:
    """The network output of kind ``prediction_type`` whose clean-data estimate is ``x0``."""
    check_prediction_type(prediction_type)
    if prediction_type == "x0":
        return x0
    ab = schedule.alpha_bar_like(t, x_t)
    sqrt_ab, sqrt_1m_ab = ab.sqrt(), (1.0 - ab).sqrt()
    eps = (x_t - sqrt_ab * x0) / sqrt_1m_ab
    return eps if prediction_type == "eps" else sqrt_ab * eps - sqrt_1m_ab * x0


def project_denoiser(
    denoise_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    project: Callable[[torch.Tensor], torch.Tensor],
    schedule: NoiseSchedule,
    prediction_type: str,
) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    """Wrap ``denoise_fn(x_t, t)`` so that its x0 estimate is ``project(x0)`` at every step.

    Args:
        denoise_fn: the (guided) network, returning outputs of kind ``prediction_type``.
        project: maps an x0 estimate (B, T, D) to a corrected one of the same shape.
        schedule: the forward process (to convert between parameterisations).
        prediction_type: "eps", "x0" or "v".
    """
    check_prediction_type(prediction_type)

    def projected(x_t: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        out = denoise_fn(x_t, t)
        x0 = model_predictions(out, x_t, t, schedule, prediction_type).pred_x0
        return output_from_x0(project(x0), x_t, t, schedule, prediction_type)

    return projected


RAMP_SHAPES = ("cosine", "linear")


def default_window(frames: int) -> int:
    """The keyframe projection window of a ``frames``-frame model: a fifth of it (12 at 60)."""
    return max(1, frames // 5)


def end_ramp(frames: int, window: int, device=None, shape: str = "cosine") -> torch.Tensor:
    """(T,) weights 1 at frame 0 falling to 0 at frame ``window``: a smooth cosine step, or
    ``shape="linear"`` a straight one."""
    if window < 1:
        raise InputError(f"the projection window must be >= 1 frame, got {window}")
    if shape not in RAMP_SHAPES:
        raise InputError(f"unknown ramp shape {shape!r}; use {' or '.join(RAMP_SHAPES)}")
    s = torch.clamp(torch.arange(frames, dtype=torch.float64, device=device) / window, 0.0, 1.0)
    return 0.5 * (1.0 + torch.cos(torch.pi * s)) if shape == "cosine" else 1.0 - s


def end_projection(
    ends: torch.Tensor, mask: torch.Tensor, window: int, channels: int, shape: str = "cosine"
) -> Callable[[torch.Tensor], torch.Tensor]:
    """A ``project`` for :func:`project_denoiser`: move the first / last frame onto ``ends``.

    Args:
        ends: (B, 2, D) wanted first and last frames (only ``[..., :channels]`` is used).
        mask: (B, 2) bool, which ends are constrained.
        window: frames over which each end's correction fades out.
        channels: leading channels that are corrected (the others, e.g. a hold flag, are kept).
        shape: the fade, "cosine" or "linear" (:func:`end_ramp`).

    Returns:
        ``project(x0 (B, T, D)) -> x0'``: each constrained end equals its target exactly and
        the offset fades to zero ``window`` frames in; frames outside both windows are kept.
    """
    if ends.ndim != 3 or ends.shape[1] != 2 or mask.shape != ends.shape[:2]:
        raise InputError(f"ends must be (B, 2, D) with a (B, 2) mask, got {tuple(ends.shape)}")

    def project(x0: torch.Tensor) -> torch.Tensor:
        t = x0.shape[1]
        ramp = end_ramp(t, window, x0.device, shape).to(x0.dtype)  # (T,)
        out = x0.clone()
        m = mask.to(x0.device, x0.dtype)  # (B, 2)
        target = ends.to(x0.device, x0.dtype)[..., :channels]
        for j, (w, frame) in enumerate(((ramp, 0), (ramp.flip(0), t - 1))):
            offset = (target[:, j] - x0[:, frame, :channels]) * m[:, j, None]  # (B, C)
            out[..., :channels] = out[..., :channels] + w[None, :, None] * offset[:, None, :]
        return out

    return project


def project_ends(frames, ends, mask, window: int, shape: str = "cosine") -> np.ndarray:
    """NumPy front of :func:`end_projection`: (B, T, D) frames moved onto (B, 2, D) first / last
    frames where ``mask`` (B, 2) says so, every channel, in float64."""
    x = torch.as_tensor(np.asarray(frames, dtype=np.float64))
    e = torch.as_tensor(np.asarray(ends, dtype=np.float64))
    m = torch.as_tensor(np.asarray(mask, dtype=bool))
    return end_projection(e, m, window, x.shape[-1], shape)(x).numpy()

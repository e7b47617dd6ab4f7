"""Latent interpolation between two prompts (the paper's blend, §4.3)."""

from __future__ import annotations

import math

import torch

from cinecam.errors import InputError


def blend_tokens(a: torch.Tensor, b: torch.Tensor, w: float) -> torch.Tensor:
    """Linear blend of two prompts' clause embeddings (the paper's latent interpolation).

    ``a`` (n, E) and ``b`` (m, E) are paired slot by slot; the shorter prompt is cycled to the
    longer one's length, so prompts of one clause each blend exactly as the paper's single
    embeddings do. Returns (max(n, m), E).
    """
    k = max(len(a), len(b))
    a = a[torch.arange(k) % len(a)]
    b = b[torch.arange(k) % len(b)]
    return torch.lerp(a, b, float(w))


def blend(pipe, prompt_a: str, prompt_b: str, weights, seed: int = 0, **kwargs):
    """One trajectory per blend weight, all from the noise of ``seed``; returns
    [(w, Trajectory)]. ``kwargs`` as :meth:`CameraPipeline.__call__`'s (``sampling``, keyframes,
    ``progress``, ...); a ``progress`` wrapper is handed to every weight's sampling loop, so one
    bar of ``len(weights) x steps`` steps follows the whole blend."""
    weights = [float(w) for w in weights]
    for w in weights:
        if not (math.isfinite(w) and 0.0 <= w <= 1.0):
            raise InputError(f"blend weight {w} is outside [0, 1]")
    slots = pipe.clause_slots  # the clauses the model reads (the rest: a raw pack error)
    ea = pipe.embedder.embed(pipe.prompt_clauses(prompt_a)[:slots])
    eb = pipe.embedder.embed(pipe.prompt_clauses(prompt_b)[:slots])
    out = []
    for w in weights:
        traj = pipe(
            f"{prompt_a} -> {prompt_b} @ {w:g}",
            text_embeddings=blend_tokens(ea, eb, w),
            seed=seed,
            **kwargs,
        )[0]
        traj.extra["blend"] = {"a": prompt_a, "b": prompt_b, "weight": w}
        out.append((w, traj))
    return out

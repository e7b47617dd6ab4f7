"""A pipeline as the evaluator's ``GenerateFn`` (:mod:`cinecam.eval.protocols`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cinecam.geometry.conventions import DEFAULT_FOV_DEG
from cinecam.pipeline.sampling import SamplingConfig


@dataclass(frozen=True)
class GeneratedCameras:
    """What a ``GenerateFn`` may return instead of a bare (N, T, 5) array.

    Attributes:
        local: (N, T, 5) local frames (x, y, z, px, py).
        lens: (N, T, 2) (fov_deg, roll_deg) per frame, or None (45 degrees, no roll).
        track: (N, T, 4) the character's track the cameras were made for, or None (the
            evaluator then uses the reference shot's own track: the scene asked for).
    """

    local: np.ndarray
    lens: np.ndarray | None = None
    track: np.ndarray | None = None


def as_generate_fn(
    pipe, sampling: SamplingConfig | None = None, batch_size: int = 512, with_lens: bool = False
):
    """Wrap a pipeline in the evaluator's ``GenerateFn`` signature.

    ``fn(prompts (N lists of sentences), start_kf (N, 5) | None, end_kf (N, 5) | None, seed,
    guidance) -> (N, T, 5)`` local trajectories at the model's length, float32; with
    ``with_lens`` a :class:`GeneratedCameras` with them and their lens (N, T, 2): the lens the
    pipeline gives a shot without pinned lens keyframes, (45 degrees, 0) on every frame (the
    shipped models do not generate the lens). Sampling follows
    ``sampling`` (default: the model card's, read when ``fn`` is called) with the ``guidance``
    the evaluator passes (None: the config's). One ``torch.Generator().manual_seed(seed)`` draws
    the noise of every batch of ``batch_size`` prompts, in order.
    """
    if sampling is not None:  # a bad config or one out of the model's range fails here
        pipe.resolve_sampling(sampling)

    def generate(prompts, start_kf, end_kf, seed, guidance):
        g = torch.Generator().manual_seed(int(seed))
        cfg = pipe.resolve_sampling(
            sampling, guidance=None if guidance is None else float(guidance)
        )
        out = []
        for i in range(0, len(prompts), batch_size):
            sl = slice(i, i + batch_size)
            cond = pipe.conditioning(
                [list(p) for p in prompts[sl]],
                None if start_kf is None else np.asarray(start_kf)[sl],
                None if end_kf is None else np.asarray(end_kf)[sl],
            )
            out.append(pipe.sample_local(cond, cfg, g).local)
        local = np.concatenate(out, axis=0).astype(np.float32)
        if not with_lens:
            return local
        lens = np.empty((*local.shape[:2], 2), np.float32)
        lens[...] = (DEFAULT_FOV_DEG, 0.0)
        return GeneratedCameras(local, lens)

    return generate

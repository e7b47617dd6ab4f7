"""A pipeline as the evaluator's ``GenerateFn`` (:mod:`cinecam.eval.protocols`)."""

from __future__ import annotations

import numpy as np
import torch

from cinecam.pipeline.sampling import SamplingConfig


def as_generate_fn(pipe, sampling: SamplingConfig | None = None, batch_size: int = 512):
    """Wrap a pipeline in the evaluator's ``GenerateFn`` signature.

    ``fn(prompts (N lists of sentences), start_kf (N, 5) | None, end_kf (N, 5) | None, seed,
    guidance) -> (N, T, 5)`` local trajectories at the model's length, float32. Sampling follows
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
        return np.concatenate(out, axis=0).astype(np.float32)

    return generate

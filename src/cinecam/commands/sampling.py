"""Sampling settings on the command line: ``--sampling-config FILE`` over the model card's.

A sampling config file is a YAML or JSON mapping of :class:`cinecam.pipeline.SamplingConfig`
fields, e.g.::

    sampler: ddim
    guidance_interval: [0.1, 0.9]
    keyframe_projection: 0

Fields it leaves out keep the model card's values; ``--steps`` and ``--guidance`` override both.
"""

from __future__ import annotations

import argparse


def add_sampling_args(p: argparse.ArgumentParser) -> None:
    """``--steps``, ``--guidance`` and ``--sampling-config FILE``."""
    p.add_argument(
        "--steps", type=int, default=None, help="sampling steps (default: the model's, 20)"
    )
    p.add_argument(
        "--guidance",
        type=float,
        default=None,
        help="classifier-free guidance scale (default: the model's)",
    )
    p.add_argument(
        "--sampling-config",
        metavar="FILE",
        default=None,
        help="YAML/JSON mapping of sampling settings (sampler, guidance_interval, "
        "guidance_start, keyframe_mode, keyframe_projection, seam_filter, snap_keyframes, ...) "
        "over the model's",
    )


def check_sampling_file(args: argparse.Namespace) -> None:
    """Refuse a bad ``--sampling-config`` file before a model is loaded (without a file,
    nothing is imported)."""
    if getattr(args, "sampling_config", None):
        from cinecam.pipeline import SamplingConfig

        SamplingConfig.from_file(args.sampling_config)


def sampling_from_args(args: argparse.Namespace, pipe):
    """The model card's sampling settings (``pipe.sampling``) with ``--sampling-config``,
    ``--steps`` and ``--guidance``, resolved for the model (:meth:`CameraPipeline.
    resolve_sampling`)."""
    from cinecam.pipeline import SamplingConfig

    sampling = pipe.sampling
    if getattr(args, "sampling_config", None):
        sampling = SamplingConfig.from_file(args.sampling_config, base=sampling)
    return pipe.resolve_sampling(sampling, args.steps, args.guidance)

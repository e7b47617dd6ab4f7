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

from cinecam.errors import InputError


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
    """Refuse a bad ``--sampling-config`` file before a model is loaded."""
    from cinecam.pipeline import SamplingConfig

    if getattr(args, "sampling_config", None):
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


def _two_numbers(text: str, what: str, expected: str) -> list[float]:
    """A command line's "A,B" as two floats; else InputError "{what} {text!r}: {expected}"."""
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise InputError(f"{what} {text!r}: {expected}") from None
    if len(values) != 2:
        raise InputError(f"{what} {text!r}: {expected}")
    return values


def parse_guidance_interval(text: str, what: str = "--guidance-interval") -> tuple[float, float]:
    """A command line's "LO,HI" as a checked interval
    (:func:`cinecam.diffusion.guidance.check_guidance_interval`)."""
    from cinecam.diffusion.guidance import check_guidance_interval

    values = _two_numbers(text, what, "expected two numbers LO,HI in [0, 1]")
    return check_guidance_interval(values, what)


def parse_guidance_start(text: str, what: str = "--guidance-start") -> tuple[float, float]:
    """A command line's "FRACTION,W0" as a checked pair
    (:func:`cinecam.diffusion.guidance.check_guidance_start`)."""
    from cinecam.diffusion.guidance import check_guidance_start

    return check_guidance_start(_two_numbers(text, what, "expected two numbers FRACTION,W0"), what)


def add_guidance_schedule_args(p: argparse.ArgumentParser) -> None:
    """``--guidance-interval LO,HI`` and ``--guidance-start FRACTION,W0`` (``cinecam evaluate``),
    read by :func:`parse_guidance_interval` / :func:`parse_guidance_start`."""
    p.add_argument(
        "--guidance-interval",
        default=None,
        metavar="LO,HI",
        help="noise levels t/T at which guidance applies, e.g. 0,1 for every step "
        "(default: the model's)",
    )
    p.add_argument(
        "--guidance-start",
        default=None,
        metavar="FRACTION,W0",
        help="over the first FRACTION of the frames the guidance scale rises from W0 to "
        "--guidance, e.g. 0.05,1; 0,1 is off (default: the model's)",
    )

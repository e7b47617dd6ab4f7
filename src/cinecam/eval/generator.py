"""The evaluator's generator for a trained cinecam model: the one place evaluation calls the
pipeline.

:func:`pipeline_generate_fn` loads a model and wraps it in the protocols'
:class:`cinecam.eval.protocols.GenerateFn`, sampling with the model card's
:class:`cinecam.pipeline.SamplingConfig` and the fields an evaluation changes (the ``sampling``
section of an evaluation settings file, :mod:`cinecam.eval.settings`).
"""

from __future__ import annotations

from collections.abc import Mapping

from cinecam.errors import InputError


def method_name(overrides: Mapping, keyframe_mode: str) -> str:
    """The report's name of the method: ``cinecam (KEYFRAME_MODE)`` and what ``overrides`` (a
    partial mapping of SamplingConfig fields) change in the keyframes and seams."""
    parts = []
    if overrides.get("snap_keyframes") is False:
        parts.append("raw keyframes")
    projection = overrides.get("keyframe_projection")
    if projection is not None:
        parts.append(f"projected over {projection} frames" if projection else "no projection")
    seam_filter = overrides.get("seam_filter")
    if seam_filter is not None:
        parts.append(f"seam filter {seam_filter:g}" if seam_filter else "no seam filter")
    return f"cinecam ({keyframe_mode})" + "".join(f", {p}" for p in parts)


def pipeline_generate_fn(
    model: str,
    sampling_overrides: Mapping | None = None,
    device: str = "cpu",
    batch: int = 256,
    where: str = "sampling",
):
    """A :class:`cinecam.eval.protocols.GenerateFn` sampling a trained cinecam model.

    Sampling follows the model card's :class:`cinecam.pipeline.SamplingConfig` with the fields
    of ``sampling_overrides``; ``snap_keyframes: false`` without a ``keyframe_projection`` also
    turns the keyframe projection off (0), so the report scores the network's own keyframes.
    Each call seeds its own ``torch.Generator`` from its ``seed``; prompts are sampled ``batch``
    at a time; it returns a :class:`cinecam.pipeline.generate_fn.GeneratedCameras` (the local
    frames and the lens the pipeline gives them: 45 degrees, no roll for the shipped models). The function carries ``frames`` (the model's length), ``patch`` (frames per
    denoiser patch), ``name`` (the method, for the report), ``grammar`` (the model's camera grammar, which
    ``cinecam generate`` reads a typed prompt in) and ``sampling`` (the
    SamplingConfig in effect, resolved for the model: its projection window and seam filter in
    model frames; the report records its ``to_dict()``).

    Args:
        model: a shipped model name, a run folder or a checkpoint file.
        sampling_overrides: SamplingConfig fields that differ from the model card's (None:
            none); a bad name or value, or one out of the model's range, is a one-line
            InputError starting with ``where``, raised before anything is sampled.
        device: torch device of the sampling.
        batch: prompts per pipeline call.
        where: what the overrides came from, for errors (e.g. ``FILE: sampling``).
    """
    from cinecam.pipeline import CameraPipeline, SamplingConfig, as_generate_fn
    from cinecam.text.cache import EmbeddingCache

    overrides = dict(sampling_overrides or {})
    pipe = CameraPipeline.from_pretrained(model, device=device, cache=EmbeddingCache())
    sampling = SamplingConfig.from_dict(overrides, where, base=pipe.sampling)
    if not sampling.snap_keyframes and "keyframe_projection" not in overrides:
        sampling = sampling.replace(keyframe_projection=0)  # the network's own keyframes
    try:  # the model's limits, before the classifier and data load
        sampling = pipe.resolve_sampling(sampling)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    generate = as_generate_fn(pipe, sampling=sampling, batch_size=batch, with_lens=True)
    generate.frames = pipe.frames
    generate.patch = int(pipe.config.denoiser.patch)
    generate.sampling = sampling
    generate.name = method_name(overrides, sampling.keyframe_mode)
    generate.grammar = pipe.grammar  # how `cinecam generate` reads a typed prompt
    return generate

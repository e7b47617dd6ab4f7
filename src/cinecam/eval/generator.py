"""The evaluator's generator for a trained cinecam model: the one place evaluation calls the
pipeline.

:func:`pipeline_generate_fn` loads a model and wraps it in the protocols'
:class:`cinecam.eval.protocols.GenerateFn`; :class:`SamplingSettings` are the sampling
settings an evaluation may change from the model card's (the ``sampling`` section of an
evaluation settings file, :mod:`cinecam.eval.settings`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from cinecam.errors import InputError

SAMPLERS = ("dpmpp", "ddim", "ddpm")
KEYFRAME_MODES = ("condition", "inpaint")


@dataclass(frozen=True)
class SamplingSettings:
    """Sampling settings of an evaluation; None: the pipeline's / model card's default.

    Attributes:
        steps: sampler steps (None: the pipeline's default, 20).
        guidance: classifier-free guidance scale.
        sampler: ``dpmpp``, ``ddim`` or ``ddpm``.
        keyframe_mode: ``condition`` (keyframes as a condition) or ``inpaint`` (the paper's
            inpainting baseline).
        snap_keyframes: snap the output exactly onto the keyframes; False scores the
            network's own keyframe residual (and turns the keyframe projection off unless
            ``keyframe_projection`` is given).
        keyframe_projection: frames over which the clean estimate is moved onto the
            keyframes at every step (0 = off).
        seam_filter: time scale of the patch-seam correction, model frames (0 = off).
        guidance_interval: (low, high) noise levels t/T where guidance applies.
        guidance_start: (fraction, w0): guidance ramps from w0 over the first fraction of
            the frames.
    """

    steps: int | None = None
    guidance: float | None = None
    sampler: str = "dpmpp"
    keyframe_mode: str = "condition"
    snap_keyframes: bool = True
    keyframe_projection: int | None = None
    seam_filter: float | None = None
    guidance_interval: tuple[float, float] | None = None
    guidance_start: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.sampler not in SAMPLERS:
            raise InputError(f"sampling.sampler {self.sampler!r}: one of {', '.join(SAMPLERS)}")
        if self.keyframe_mode not in KEYFRAME_MODES:
            raise InputError(
                f"sampling.keyframe_mode {self.keyframe_mode!r}: one of {', '.join(KEYFRAME_MODES)}"
            )
        if self.seam_filter is not None and not self.seam_filter >= 0:
            raise InputError(f"sampling.seam_filter must be >= 0 frames, got {self.seam_filter}")

    def label(self) -> str:
        """What departs from the model's defaults, for the report's method name ("" if none)."""
        parts = []
        if not self.snap_keyframes:
            parts.append("raw keyframes")
        if self.keyframe_projection is not None:
            parts.append(
                f"projected over {self.keyframe_projection} frames"
                if self.keyframe_projection
                else "no projection"
            )
        if self.seam_filter is not None:
            parts.append(
                f"seam filter {self.seam_filter:g}" if self.seam_filter else "no seam filter"
            )
        return ", ".join(parts)


def pipeline_generate_fn(
    model: str,
    sampling: SamplingSettings | None = None,
    device: str = "cpu",
    batch: int = 256,
):
    """A :class:`cinecam.eval.protocols.GenerateFn` sampling a trained cinecam model.

    Each call seeds its own ``torch.Generator`` from its ``seed``; prompts are sampled
    ``batch`` at a time. The function carries ``frames`` (the model's length), ``patch``
    (frames per denoiser patch), ``name`` (for the report) and ``settings`` (the sampling
    settings in effect, recorded in the report).

    Args:
        model: a shipped model name, a run folder or a checkpoint file.
        sampling: settings that differ from the model card's (None: all defaults).
        device: torch device of the sampling.
        batch: prompts per pipeline call.
    """
    from cinecam.pipeline import DEFAULT_STEPS, CameraPipeline, as_generate_fn
    from cinecam.text.cache import EmbeddingCache

    s = sampling or SamplingSettings()
    pipe = CameraPipeline.from_pretrained(model, device=device, cache=EmbeddingCache())
    if s.guidance is not None:
        pipe.info["default_guidance"] = float(s.guidance)
    if s.guidance_interval is not None:
        pipe.info["default_guidance_interval"] = list(s.guidance_interval)
    if s.guidance_start is not None:
        pipe.info["default_guidance_start"] = list(s.guidance_start)
    steps = DEFAULT_STEPS if s.steps is None else s.steps
    if not 1 <= steps <= pipe.schedule.num_train_steps:  # before the classifier and data load
        raise InputError(
            f"sampling.steps must be in [1, {pipe.schedule.num_train_steps}], got {steps}"
        )
    projection = s.keyframe_projection
    if projection is None and not s.snap_keyframes:
        projection = 0  # the network's own keyframes
    seam_filter = pipe.seam_filter_frames(s.seam_filter)
    generate = as_generate_fn(
        pipe,
        steps=steps,
        sampler=s.sampler,
        keyframe_mode=s.keyframe_mode,
        batch_size=batch,
        snap_keyframes=s.snap_keyframes,
        keyframe_projection=projection,
        seam_filter=seam_filter,
    )
    generate.frames = pipe.frames
    generate.patch = int(pipe.config.denoiser.patch)
    generate.settings = {  # recorded in the report: what produced its figures
        **asdict(s),
        "steps": steps,
        "guidance": pipe.default_guidance,
        "guidance_interval": list(pipe.default_guidance_interval),
        "guidance_start": list(pipe.default_guidance_start),
        "keyframe_projection": projection,
        "seam_filter": seam_filter,
    }
    generate.name = f"cinecam ({s.keyframe_mode})" + (f", {s.label()}" if s.label() else "")
    return generate

"""The one object users call, :class:`CameraPipeline`, and what it is made of.

- :mod:`~cinecam.pipeline.camera_pipeline`: the pipeline (load, check, condition, sample,
  finish, trajectories);
- :mod:`~cinecam.pipeline.sampling`: :class:`SamplingConfig`, the sampling settings, whose
  defaults come from the model card;
- :mod:`~cinecam.pipeline.inputs`: the checks of a request (prompt, keyframes, length, seed);
- :mod:`~cinecam.pipeline.postprocess`: what is done to the sampled frames (seams, exact
  keyframes, hold, still shots, retiming, length, trim);
- :mod:`~cinecam.pipeline.loading`: shipped models, run folders, model cards;
- :mod:`~cinecam.pipeline.blend` and :mod:`~cinecam.pipeline.generate_fn`: prompt blends and
  the evaluator's view of a pipeline.
"""

from cinecam.data.motion import motion_length
from cinecam.pipeline.blend import blend, blend_tokens
from cinecam.pipeline.camera_pipeline import CameraPipeline, GenerationResult
from cinecam.pipeline.generate_fn import as_generate_fn
from cinecam.pipeline.inputs import (
    MAX_PROMPT_CHARS,
    check_keyframe,
    framing_keyframe,
    lens_over_shot,
)
from cinecam.pipeline.loading import (
    ASSETS,
    DEFAULT_MODEL,
    SHIPPED_MODELS,
    LazyEncoder,
    resolve_model_path,
)
from cinecam.pipeline.postprocess import (
    fit_length,
    held_from,
    hold_padding,
    hold_start,
    retime,
    snap_to_keyframes,
    still_onto_keyframes,
    trim_padding,
)
from cinecam.pipeline.sampling import DEFAULT_STEPS, KEYFRAME_MODES, SamplingConfig

__all__ = [
    "ASSETS",
    "DEFAULT_MODEL",
    "DEFAULT_STEPS",
    "KEYFRAME_MODES",
    "MAX_PROMPT_CHARS",
    "SHIPPED_MODELS",
    "CameraPipeline",
    "GenerationResult",
    "LazyEncoder",
    "SamplingConfig",
    "as_generate_fn",
    "blend",
    "blend_tokens",
    "check_keyframe",
    "framing_keyframe",
    "lens_over_shot",
    "fit_length",
    "held_from",
    "hold_padding",
    "hold_start",
    "motion_length",
    "resolve_model_path",
    "retime",
    "snap_to_keyframes",
    "still_onto_keyframes",
    "trim_padding",
]

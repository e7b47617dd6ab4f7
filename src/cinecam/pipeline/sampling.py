"""The sampling settings of one generation, as one frozen config: :class:`SamplingConfig`.

The API (``CameraPipeline(..., sampling=...)``), the CLI (``--sampling-config FILE``), the studio
and the evaluator share it. Its defaults are the model card's: a card's ``sampling`` object
holds any of the fields below, e.g.::

    "sampling": {"guidance": 2.0, "guidance_interval": [0.0, 0.95], "guidance_start": [0.05, 1.0]}

and the fields it leaves out take the package defaults. The ``default_guidance``,
``default_guidance_interval`` and ``default_guidance_start`` entries of older cards (and of run
folders' checkpoints) are still read, each over the field it names.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinecam.diffusion.guidance import (
    FULL_INTERVAL,
    NO_START,
    check_guidance_interval,
    check_guidance_start,
)
from cinecam.diffusion.projection import default_window
from cinecam.diffusion.samplers import sampler_key
from cinecam.errors import InputError
from cinecam.model.seams import check_seam_filter, default_seam_filter

#: How keyframes enter sampling: as a condition of the network (the paper's method) or imposed
#: on the noisy sample (inpainting, its ablation).
KEYFRAME_MODES = ("condition", "inpaint")
#: DPM-Solver++(2M) steps unless told otherwise: 20, at about twice the time of 10; on the
#: shipped models 10, 20 and 50 steps score alike (docs/MODEL.md, "Diffusion: schedule,
#: prediction, sampler and steps", has the figures and why 20).
DEFAULT_STEPS = 20
#: The guidance scale of a model whose card records none.
DEFAULT_GUIDANCE = 2.0
#: The card keys read when a card has no ``sampling`` object -> the field each one sets.
LEGACY_CARD_KEYS = {
    "default_guidance": "guidance",
    "default_guidance_interval": "guidance_interval",
    "default_guidance_start": "guidance_start",
}


def _is_int(value) -> bool:
    """A Python or numpy integer, not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def _number(value, name: str, unit: str = "") -> float:
    """``value`` as a finite float >= 0; else a one-line InputError naming ``name``."""
    try:
        v = float("nan") if isinstance(value, bool | str) else float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if not (math.isfinite(v) and v >= 0):
        raise InputError(f"{name} must be a finite number >= 0{unit}, got {value!r}")
    return v


@dataclass(frozen=True)
class SamplingConfig:
    """How to sample: steps, sampler, guidance and what is done to keyframes and seams.

    Attributes:
        steps: sampler steps, in [1, the training schedule's steps].
        sampler: "dpmpp" (DPM-Solver++(2M)), "ddim" or "ddpm" (:func:`cinecam.diffusion.samplers.
            make_sampler`; its aliases are accepted).
        guidance: classifier-free guidance scale w >= 0 (1 = the conditional prediction alone).
        guidance_interval: (lo, hi), the noise levels t / T at which ``guidance`` applies;
            elsewhere the conditional prediction alone. (0, 1) is plain guidance.
        guidance_start: (fraction, w0): over the first ``fraction`` of the frames the scale rises
            from ``w0`` at frame 0 to ``guidance``. (0, 1) is off.
        keyframe_mode: one of :data:`KEYFRAME_MODES`.
        keyframe_projection: with keyframes as a condition, the window in model frames over which
            the network's x0 estimate is moved onto them at every step
            (:mod:`cinecam.diffusion.projection`); 0 = off, None = a fifth of the model's frames.
        seam_filter: time scale, in model frames, of the minimum-jerk correction of the steps
            between the denoiser's patches (:mod:`cinecam.model.seams`); 0 = off, None =
            ``patch / 5``.
        snap_keyframes: make the first / last frames equal their keyframes exactly after sampling
            (:func:`cinecam.pipeline.postprocess.snap_to_keyframes`); False with
            ``keyframe_projection=0`` leaves the network's own output (what the paper's KF dist
            measures).
    """

    steps: int = DEFAULT_STEPS
    sampler: str = "dpmpp"
    guidance: float = DEFAULT_GUIDANCE
    guidance_interval: tuple[float, float] = FULL_INTERVAL
    guidance_start: tuple[float, float] = NO_START
    keyframe_mode: str = "condition"
    keyframe_projection: int | None = None
    seam_filter: float | None = None
    snap_keyframes: bool = True

    def __post_init__(self):
        set_ = object.__setattr__
        if not (_is_int(self.steps) and self.steps >= 1):
            raise InputError(f"steps must be an integer >= 1, got {self.steps!r}")
        set_(self, "steps", int(self.steps))  # a numpy integer is recorded as a JSON number
        sampler_key(self.sampler)
        set_(self, "guidance", _number(self.guidance, "guidance"))
        set_(self, "guidance_interval", check_guidance_interval(self.guidance_interval))
        set_(self, "guidance_start", check_guidance_start(self.guidance_start))
        if self.keyframe_mode not in KEYFRAME_MODES:
            raise InputError(
                f"unknown keyframe mode {self.keyframe_mode!r}; use {' or '.join(KEYFRAME_MODES)}"
            )
        kp = self.keyframe_projection
        if kp is not None and not (_is_int(kp) and kp >= 0):
            raise InputError(
                f"keyframe projection must be a whole number of frames >= 0 (0 = off), got {kp!r}"
            )
        if kp is not None:
            set_(self, "keyframe_projection", int(kp))
        if self.seam_filter is not None:
            set_(self, "seam_filter", _number(self.seam_filter, "seam filter", " frames (0 = off)"))
        if not isinstance(self.snap_keyframes, bool):
            raise InputError(f"snap_keyframes must be true or false, got {self.snap_keyframes!r}")

    def replace(self, **changes) -> SamplingConfig:
        """A copy with ``changes`` (field names checked, values checked)."""
        check_field_names(changes, "sampling config")
        return dataclasses.replace(self, **changes)

    def for_model(self, frames: int, patch: int, num_train_steps: int) -> SamplingConfig:
        """This config for a model of ``frames`` frames, ``patch`` frames per token and a
        ``num_train_steps``-step schedule: the None windows set to the model's defaults, and the
        limits that depend on the model checked."""
        if self.steps > num_train_steps:
            raise InputError(
                f"steps must be an integer in [1, {num_train_steps}], got {self.steps}"
            )
        kp = (
            default_window(frames) if self.keyframe_projection is None else self.keyframe_projection
        )
        if kp >= frames:
            raise InputError(
                f"keyframe projection must be a whole number of frames in [0, {frames - 1}] "
                f"(0 = off), got {kp}"
            )
        seam = default_seam_filter(patch) if self.seam_filter is None else self.seam_filter
        return dataclasses.replace(
            self, keyframe_projection=kp, seam_filter=check_seam_filter(seam, frames)
        )

    def to_dict(self) -> dict:
        """The fields as JSON values (pairs as lists): what output files record."""
        out = dataclasses.asdict(self)
        out["guidance_interval"] = list(self.guidance_interval)
        out["guidance_start"] = list(self.guidance_start)
        return out

    @classmethod
    def from_dict(cls, data, where: str = "sampling config", base: SamplingConfig | None = None):
        """``base`` (default: the package defaults) with the fields of mapping ``data``; an
        unknown key, a wrong type or value is a one-line InputError starting with ``where``."""
        if not isinstance(data, dict):
            raise InputError(f"{where}: expected a mapping of sampling settings")
        check_field_names(data, where)
        try:
            return dataclasses.replace(base or cls(), **_pairs_as_tuples(data))
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None

    @classmethod
    def from_file(cls, path: str | Path, base: SamplingConfig | None = None) -> SamplingConfig:
        """A YAML or JSON mapping of fields over ``base`` (e.g. a model's ``pipe.sampling``)."""
        from cinecam.structured_files import read_json_or_yaml

        data = read_json_or_yaml(path, "sampling config")
        return cls.from_dict(data, str(path), base)

    @classmethod
    def from_card(cls, card: dict, where: str = "model card") -> SamplingConfig:
        """The sampling defaults a model card records (see the module docstring); a card's
        ``default_guidance*`` entries, where it has them, override its ``sampling`` fields."""
        base = cls.from_dict(card.get("sampling", {}), f"{where}: sampling")
        legacy = {f: card[k] for k, f in LEGACY_CARD_KEYS.items() if k in card}
        return cls.from_dict(legacy, where, base)


def check_field_names(data: dict, where: str) -> None:
    """A one-line InputError for the first key of ``data`` that is no SamplingConfig field."""
    names = [f.name for f in dataclasses.fields(SamplingConfig)]
    for key in data:
        if key not in names:
            hint = difflib.get_close_matches(str(key), names, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise InputError(
                f"{where}: unknown sampling setting {key!r}{extra}; known: {', '.join(names)}"
            )


def _pairs_as_tuples(data: dict) -> dict:
    """``data`` with the pair fields given as lists turned into tuples (YAML/JSON have no
    tuples); anything else is left for the field checks."""
    out = dict(data)
    for key in ("guidance_interval", "guidance_start"):
        if isinstance(out.get(key), list):
            out[key] = tuple(out[key])
    return out

"""Named run configurations: one frozen dataclass per component, grouped in a RunConfig.

The same RunConfig is stored in every checkpoint, so generation never re-states training
hyperparameters (no duplication between train and generate).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from cinecam.diffusion.schedules import ScheduleConfig
from cinecam.errors import InputError
from cinecam.model.denoiser import DenoiserConfig


@dataclass(frozen=True)
class DiffusionSettings:
    """Noise schedule and what the network predicts."""

    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)
    prediction: str = "x0"


def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v > 0


def _finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _count(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


#: Every TrainConfig field (a recipe's stage sets them by name, :mod:`cinecam.train.recipe`):
#: field -> (test, what a value must be). Checked when a config is made, so a Python caller gets
#: the same checks.
TRAIN_RULES: dict[str, tuple[Callable[[object], bool], str]] = {
    "steps": (_whole, "a positive whole number"),
    "batch_size": (_whole, "a positive whole number"),
    "lr": (lambda v: _finite(v) and v > 0, "a finite number > 0"),
    "weight_decay": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "warmup": (_count, "a whole number >= 0"),
    "ema_decay": (lambda v: _finite(v) and 0 <= v < 1, "a number in [0, 1)"),
    "grad_clip": (lambda v: _finite(v) and v > 0, "a finite number > 0"),
    "cond_drop": (lambda v: _finite(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "keyframe_prob": (lambda v: _finite(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "oversample": (
        lambda v: isinstance(v, tuple)
        and all(
            isinstance(r, tuple) and len(r) == 3 and _finite(r[2]) and r[2] > 0 for r in v
        ),
        "(key, value, factor > 0) rules",
    ),
    "augmentation": (lambda v: v in ("1-to-N", "1-to-1"), "1-to-N or 1-to-1"),
    "smooth_weight": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "smooth_strides": (
        lambda v: isinstance(v, tuple) and len(v) > 0 and all(_whole(k) for k in v),
        "positive whole numbers like 1,4,16",
    ),
    "high_noise_share": (lambda v: _finite(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "high_noise_from": (lambda v: _finite(v) and 0 <= v < 1, "a number in [0, 1)"),
    "start_weight": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "end_weight": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "path_weight": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "path_only": (
        lambda v: isinstance(v, tuple) and (v == () or len(v) == 2),
        "() or (keys, values) of KEY=VALUE conditions",
    ),
    "checkpoint_every_s": (lambda v: _finite(v) and v >= 0, "a finite number >= 0"),
    "sample_every": (_count, "a whole number >= 0"),
    "log_every": (_whole, "a positive whole number"),
    "seed": (_count, "a whole number >= 0"),
}

#: TrainConfig fields no shipped model used, since removed: a stored config may still hold
#: them at this value (read and ignored); any other value is refused.
REMOVED_TRAIN_FIELDS: dict[str, object] = {"keyframe_noise": 0.0, "input_perturbation": 0.0}


def train_value_problem(name: str, value) -> str | None:
    """What ``value`` of TrainConfig field ``name`` must be, if it breaks :data:`TRAIN_RULES`;
    None if it is fine (or the field has no rule)."""
    rule = TRAIN_RULES.get(name)
    return None if rule is None or rule[0](value) else rule[1]


@dataclass(frozen=True)
class TrainConfig:
    """Optimisation settings.

    Attributes:
        steps: optimiser steps in total (the learning rate decays linearly to 0 over them).
        batch_size: sequences per step (summed over processes under torchrun).
        lr, weight_decay, warmup: AdamW settings; warmup steps of linear ramp.
        ema_decay: decay of the exponential moving average of the weights.
        grad_clip: max global gradient norm.
        cond_drop: probability of dropping the whole condition (classifier-free guidance).
        keyframe_prob: probability that a sequence is given keyframes (then start only, end
            only or both, each with equal probability).
        oversample: ``(metadata key, value, factor)`` rules: a training sequence whose
            metadata has ``key == value`` is drawn ``factor`` times as often (factors of
            several matching rules multiply); the key ``sentence`` matches a whole phrase in
            one of its caption sentences, and a key and value that join several conditions
            with ``&`` match the sequences meeting all of them
            (:func:`cinecam.train.batching.sequence_weights`). Captions name the movement, so the conditional
            distribution a prompt asks for is unchanged; the rarer or harder sequences just get
            more of the gradient. ``()`` = uniform draws.
        augmentation: "1-to-N" (random non-empty subset of sentences) or "1-to-1" (all).
        smooth_weight: weight of the temporal-difference loss on the predicted clean sequence.
        smooth_strides: frame strides k of that loss's differences x[n + k] - x[n]; stride k > 1
            is weighted ``smooth_weight / k``. Strides beyond 1 penalise slow drift (a static
            padding that creeps), which first differences barely see.
        high_noise_share, high_noise_from: the share of training timesteps drawn uniformly
            from the top of the schedule, t / T in [high_noise_from, 1), instead of from all of
            it (:func:`cinecam.train.loop.sample_timesteps`); 0 = uniform.
        start_weight: extra loss weight on the first frames, where a prompt's start framing is
            named (:func:`cinecam.train.loop.start_frame_weights`); 0 = every frame alike.
        end_weight: extra loss weight on the held end of each shot, the same in total whatever
            its length, where a prompt's end framing is named
            (:func:`cinecam.train.loop.end_frame_weights`; needs the hold channel); 0 = off.
        path_weight: weight of the path-shape loss: the error of the camera's displacement
            over each smoothness stride in the character's frame, relative to the shot distance
            (:func:`cinecam.train.loop.path_loss`); 0 = off.
        path_only: ``(keys, values)`` of the conditions (joined by ``&``, as
            :func:`cinecam.train.batching.parse_conditions` makes them) that restrict the
            path-shape loss to the sequences meeting them; ``()`` = every sequence.
        checkpoint_every_s: seconds between checkpoints.
        sample_every: steps between sample dumps (0 = never).
        log_every: steps between loss-log lines.
        seed: seed of the parameter initialisation and of the run's single torch.Generator.
    """

    steps: int = 20_000
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 0.0
    warmup: int = 300
    ema_decay: float = 0.999
    grad_clip: float = 1.0
    cond_drop: float = 0.1
    keyframe_prob: float = 0.5
    oversample: tuple[tuple[str, str, float], ...] = ()
    augmentation: str = "1-to-N"
    smooth_weight: float = 2.0
    smooth_strides: tuple[int, ...] = (1,)
    high_noise_share: float = 0.0
    high_noise_from: float = 0.9
    start_weight: float = 0.0
    end_weight: float = 0.0
    path_weight: float = 0.0
    path_only: tuple[str, ...] = ()
    checkpoint_every_s: float = 180.0
    sample_every: int = 2000
    log_every: int = 50
    seed: int = 0

    def __post_init__(self):
        for name in TRAIN_RULES:
            value = getattr(self, name)
            must = train_value_problem(name, value)
            if must:
                raise InputError(f"train config: {name} must be {must}, got {value!r}")


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines a training run and the model it produces.

    ``text_clauses`` is how a description becomes condition tokens
    (:data:`cinecam.text.clauses.CLAUSE_MODES`): "sentences" (one token per sentence; the
    checkpoints that predate the field) or "transitions" (a change "from A to B" is also cut
    into its two ends, for training and for every prompt the model is given).
    """

    name: str
    denoiser: DenoiserConfig
    diffusion: DiffusionSettings = field(default_factory=DiffusionSettings)
    train: TrainConfig = field(default_factory=TrainConfig)
    text_encoder: str = "minilm"
    text_clauses: str = "sentences"

    def __post_init__(self):
        from cinecam.text.clauses import check_clause_mode

        check_clause_mode(self.text_clauses, "text_clauses")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RunConfig:
        try:
            diff = d.get("diffusion", {})
            return cls(
                name=d["name"],
                denoiser=DenoiserConfig(**d["denoiser"]),
                diffusion=DiffusionSettings(
                    schedule=ScheduleConfig(**diff.get("schedule", {})),
                    prediction=diff.get("prediction", "x0"),
                ),
                train=_train_config(d.get("train", {})),
                text_encoder=d.get("text_encoder", "minilm"),
                text_clauses=d.get("text_clauses", "sentences"),
            )
        except (KeyError, TypeError) as exc:
            raise InputError(f"run config is malformed: {exc}") from None

    def replace_train(self, **changes) -> RunConfig:
        return dataclasses.replace(self, train=dataclasses.replace(self.train, **changes))


def _train_config(d: dict) -> TrainConfig:
    d = dict(d)
    for name, default in REMOVED_TRAIN_FIELDS.items():
        if name in d and d.pop(name) != default:
            raise InputError(
                f"train config: {name} is no longer a training setting (only {default!r} can be read)"
            )
    if "smooth_strides" in d:  # JSON stores the tuple as a list
        d["smooth_strides"] = tuple(int(k) for k in d["smooth_strides"])
    if "oversample" in d:  # JSON stores the rules as lists
        d["oversample"] = tuple((str(k), str(v), float(f)) for k, v, f in d["oversample"])
    if "path_only" in d:
        d["path_only"] = tuple(str(x) for x in d["path_only"])
    return TrainConfig(**d)


# The cosine schedule keeps more signal at few sampling steps (measured on an exact Gaussian
# denoiser: DPM-Solver++ at 10 steps reaches std 0.479 of 0.504 vs 0.408 with the linear one).
COSINE_X0 = DiffusionSettings(schedule=ScheduleConfig(kind="cosine"), prediction="x0")


def _configs() -> dict[str, RunConfig]:
    return {
        # tests: seconds on a CPU
        "tiny": RunConfig(
            name="tiny",
            denoiser=DenoiserConfig(
                frames=60, patch=6, width=32, layers=2, heads=2, ff_mult=2, keyframes_in_null=True
            ),
            train=TrainConfig(
                steps=60,
                batch_size=16,
                lr=2e-3,
                warmup=5,
                checkpoint_every_s=1e9,
                sample_every=0,
                log_every=10,
            ),
        ),
        # the shipped 300-frame generation model, sized by measurement for a 2-core CPU
        "cpu": RunConfig(
            name="cpu",
            denoiser=DenoiserConfig(
                frames=300, patch=10, width=160, layers=4, heads=4, keyframes_in_null=True
            ),
            diffusion=COSINE_X0,
            train=TrainConfig(batch_size=128),
        ),
        # the 60-frame model the paper evaluates
        "cpu60": RunConfig(
            name="cpu60",
            denoiser=DenoiserConfig(
                frames=60, patch=4, width=160, layers=4, heads=4, keyframes_in_null=True
            ),
            diffusion=COSINE_X0,
            train=TrainConfig(batch_size=128),
        ),
        # the authors' released size: 4 layers, width 256, 4 heads, one token per frame
        "paper": RunConfig(
            name="paper",
            denoiser=DenoiserConfig(
                frames=300, patch=1, width=256, layers=4, heads=4, keyframes_in_null=True
            ),
            diffusion=DiffusionSettings(prediction="eps"),
            train=TrainConfig(lr=1e-4, warmup=0),
        ),
    }


CONFIG_NAMES = tuple(_configs())


def get_config(name: str) -> RunConfig:
    """A named RunConfig; unknown names give a one-line error listing the known ones."""
    configs = _configs()
    if name not in configs:
        raise InputError(f"unknown config {name!r}; known: {', '.join(configs)}")
    return configs[name]

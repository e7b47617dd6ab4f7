"""Evaluation settings files: sample sizes, sampling changes, reference and classifier training.

A settings file (``cinecam evaluate --settings FILE``, YAML or JSON) holds the research knobs
of an evaluation; every section and key is optional::

    sizes:             # fields of cinecam.eval.protocols.ProtocolSizes, on top of the paper's
      n_fid: 2000      # sizes (or of the --quick sizes)
      n_pairs_same_kf: 400
    sampling:          # fields of cinecam.pipeline.SamplingConfig, over the model card's
      steps: 20
      sampler: dpmpp                 # or ddim, ddpm
      guidance: 2.0
      keyframe_mode: condition       # or inpaint
      snap_keyframes: true           # false: the network's own keyframes (and no projection
      keyframe_projection: 12        #   unless one is given); frames, 0 = off
      seam_filter: 0                 # model frames; 0 = off
      guidance_interval: [0.1, 0.9]
      guidance_start: [0.05, 1.0]
    reference_size: 2000   # synthetic real sequences when --data is not given (0: no FID)
    classifier:            # ClassifierTraining, for --train-classifier
      synthetic: 12000
      frames: 60
      epochs: 4
      batch_size: 128
      lr: 3.0e-4
      grammar: paper       # or film: the film classifier (22 classes, lens and track input)

Unknown sections or keys, and values of the wrong type, are one-line errors naming the file;
the ``sampling`` section is read by :meth:`cinecam.pipeline.SamplingConfig.from_dict`, with the
keys and checks of ``cinecam generate --sampling-config`` (the limits that depend on the model,
such as the steps of its schedule, are checked when the model is loaded).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from cinecam.errors import InputError
from cinecam.eval.protocols import QUICK_SIZES, ProtocolSizes
from cinecam.pipeline.sampling import SamplingConfig


@dataclass(frozen=True)
class ClassifierTraining:
    """How ``--train-classifier`` trains the movement classifier (paper appendix B).

    Attributes:
        synthetic: synthetic sequences generated to train on when no ``--data`` is given.
        frames: frames of those sequences.
        epochs: passes over the training split (9:1, seeded).
        batch_size: sequences per step.
        lr: peak learning rate.
        grammar: "paper" (the paper classifier: 6 classes, the 5 local numbers) or "film"
            (the film classifier: :data:`cinecam.eval.classifier.FILM_CLASSES`, local + lens +
            track, trained on the film grammar or on a ``--data`` set of that grammar).
    """

    synthetic: int = 12000
    frames: int = 60
    epochs: int = 4
    batch_size: int = 128
    lr: float = 3e-4
    grammar: str = "paper"

    def __post_init__(self) -> None:
        if self.grammar not in ("paper", "film"):
            raise InputError(f"classifier.grammar must be 'paper' or 'film', got {self.grammar!r}")
        for name in ("synthetic", "frames", "epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise InputError(f"classifier.{name} must be >= 1, got {getattr(self, name)}")
        if self.synthetic < 10:
            raise InputError(f"classifier.synthetic must be at least 10, got {self.synthetic}")
        if not self.lr > 0:
            raise InputError(f"classifier.lr must be positive, got {self.lr}")


@dataclass(frozen=True)
class EvalSettings:
    """The research knobs of one evaluation (see the module doc for the file format).

    ``sampling`` holds the SamplingConfig fields the file sets (checked values; pairs as
    tuples), laid over the model card's config by
    :func:`cinecam.eval.generator.pipeline_generate_fn`.
    """

    sizes: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))
    sampling: Mapping[str, object] = field(default_factory=lambda: MappingProxyType({}))
    reference_size: int = 2000
    classifier: ClassifierTraining = field(default_factory=ClassifierTraining)

    def __post_init__(self) -> None:
        if self.reference_size != 0 and self.reference_size < 4:
            raise InputError(f"reference_size must be 0 or >= 4, got {self.reference_size}")

    def classifier_config(self):
        """The :class:`cinecam.eval.classifier.ClassifierConfig` ``--train-classifier`` trains:
        the paper's shape, with the film grammar's input (11) and classes for ``film``."""
        from cinecam.eval.classifier import FILM_CLASSES, FILM_IN_DIM, ClassifierConfig

        if self.classifier.grammar == "film":
            return ClassifierConfig(in_dim=FILM_IN_DIM, n_classes=len(FILM_CLASSES))
        return ClassifierConfig()

    def protocol_sizes(self, quick: bool = False) -> ProtocolSizes:
        """The protocols' sample sizes: the paper's (or ``QUICK_SIZES``) with ``sizes`` on top."""
        base = QUICK_SIZES if quick else ProtocolSizes()
        return dataclasses.replace(base, **dict(self.sizes))


_SIZE_FIELDS = {f.name for f in dataclasses.fields(ProtocolSizes)} - {"guidances"}


def _section(path, name: str, value, cls) -> dict:
    """A mapping section checked against ``cls``'s fields (one-line errors naming ``path``)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise InputError(f"{path}: {name} must be a mapping, got {type(value).__name__}")
    known = {f.name: f for f in dataclasses.fields(cls)}
    out = {}
    for key, v in value.items():
        if key not in known:
            raise InputError(f"{path}: unknown {name} key {key!r}; known: {', '.join(known)}")
        out[key] = v
    return out


def _number(path, where: str, value, kind):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{path}: {where} must be a number, got {value!r}")
    if kind is int:
        if float(value) != int(value):
            raise InputError(f"{path}: {where} must be an integer, got {value!r}")
        return int(value)
    return float(value)


def _sampling(path, value) -> dict:
    """The ``sampling`` section: the SamplingConfig fields it sets, checked by
    :meth:`SamplingConfig.from_dict` (one-line errors starting ``PATH: sampling:``)."""
    if value is None:
        return {}
    config = SamplingConfig.from_dict(value, f"{path}: sampling")
    return {key: getattr(config, key) for key in value}


def settings_from_dict(doc, path: str | os.PathLike = "settings") -> EvalSettings:
    """:class:`EvalSettings` from a decoded settings document (None: all defaults)."""
    if doc is None:
        return EvalSettings()
    if not isinstance(doc, Mapping):
        raise InputError(f"{path}: expected a mapping of sections, got {type(doc).__name__}")
    sections = ("sizes", "sampling", "reference_size", "classifier")
    for key in doc:
        if key not in sections:
            raise InputError(f"{path}: unknown section {key!r}; known: {', '.join(sections)}")
    sizes = doc.get("sizes") or {}
    if not isinstance(sizes, Mapping):
        raise InputError(f"{path}: sizes must be a mapping, got {type(sizes).__name__}")
    checked = {}
    for key, v in sizes.items():
        if key not in _SIZE_FIELDS:
            raise InputError(
                f"{path}: unknown size {key!r}; known: {', '.join(sorted(_SIZE_FIELDS))}"
            )
        n = _number(path, f"sizes.{key}", v, int)
        if n is None or n < 1:
            raise InputError(f"{path}: sizes.{key} must be a positive integer, got {v!r}")
        checked[key] = n
    sampling = _sampling(path, doc.get("sampling"))
    classifier = _section(path, "classifier", doc.get("classifier"), ClassifierTraining)
    for f in dataclasses.fields(ClassifierTraining):
        if f.name in classifier and f.name != "grammar":
            kind = float if f.name == "lr" else int
            classifier[f.name] = _number(path, f"classifier.{f.name}", classifier[f.name], kind)
    reference = _number(path, "reference_size", doc.get("reference_size", 2000), int)
    try:
        return EvalSettings(
            sizes=MappingProxyType(checked),
            sampling=MappingProxyType(sampling),
            reference_size=2000 if reference is None else reference,
            classifier=ClassifierTraining(**classifier),
        )
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def load_settings(path: str | os.PathLike | None) -> EvalSettings:
    """Read an evaluation settings file (YAML, or JSON by its ``.json`` suffix); None: defaults."""
    if path is None:
        return EvalSettings()
    from cinecam.structured_files import read_json_or_yaml

    return settings_from_dict(read_json_or_yaml(path, "evaluation settings file"), path)

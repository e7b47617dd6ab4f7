"""Training recipes: one YAML file that rebuilds a model from scratch, stage by stage.

A recipe (read with ``yaml.safe_load``; every key is checked, an unknown one is refused with a
"did you mean")::

    name: cinecam-60              # the model: DIR/cinecam-60.safetensors and its card .json
    config: cpu60                 # a named RunConfig: tiny, cpu, cpu60, paper
    data: {preset: paper, seed: 0}   # `cinecam data generate`: preset or sequences, seed (0),
                                     # frames (default and only value: the config's),
                                     # grammar (paper, the default here, or film)
    init: cinecam-60              # optional: the first stage starts from this model (below)
    text_encoder: minilm          # optional, default the config's; text_encoder_path: optional
    sampling: {guidance: 2.0}     # optional, copied as-is into the model card
    stages:
      - name: base                # trains; fresh weights (the first stage's default)
        steps: 8000
        keyframes_in_null: false
      - name: finetune            # from: base (default: the previous stage)
        lr: 5.0e-4
      - name: other
        from: base
        seed: 3
      - name: soup                # trains nothing: the weight average of the two
        average: {finetune: 0.5, other: 0.5}

Keys of a training stage: ``name`` (required; letters, digits, ``_ . -``; not ``data``),
``from`` (an earlier stage whose EMA weights it starts from; ``null`` = fresh weights),
``stop_at`` (stop at this step of a schedule of ``steps``; the learning rate still decays
over ``steps``), the model switches ``hold_channel`` (a 6-channel parent is grown by the
hold channel), ``keyframes_in_null`` and ``text_clauses``, and every
:class:`~cinecam.model.config.TrainConfig` field by its name (checked by ``TRAIN_RULES``);
``smooth_strides`` is a list of whole numbers, ``oversample`` a list of ``KEY=VALUE:FACTOR``
rules, ``path_only`` one ``KEY=VALUE[&KEY=VALUE...]`` text (``null``: every sequence). A number
written ``5e-4`` (a string to YAML 1.1) is read as a number.

An ``average`` stage holds only ``name`` and ``average``: a mapping of two or more earlier
stages to positive weights (normalised to sum 1), or a list of them (equal weights). It
averages their generation (EMA) weights (:func:`cinecam.model.checkpoint.average_checkpoints`).

The ``data`` forms:

- ``{preset|sequences, seed, frames, grammar}``: a synthetic set, generated into DIR/data.
- ``{path: DIR}``: an existing dataset folder (``cinecam data import``'s, or any generated
  one; a relative path is read from the current folder). Its frames must be the config's.
- ``{mix: [PART, PART, ...]}``: two or more parts of the forms above, concatenated in memory
  (:func:`cinecam.data.dataset.concat_datasets`); the k-th part (from 0), when synthetic, is
  generated into DIR/data-k. Every sequence's meta has ``source`` (``et``, ``datadop`` or
  ``synthetic``), so a stage weights a part with ``oversample: ["source=et:3"]`` (each E.T.
  sequence drawn three times as often as a synthetic one).

``cinecam train --data DIR`` replaces a one-part recipe's data; a mix is refused.

``init: MODEL`` (a shipped model name, a model / checkpoint ``.safetensors`` file or a run
folder; resolved by ``cinecam train``) fine-tunes: the first stage starts from the model's
generation (EMA) weights instead of fresh ones, and every stage keeps the model's feature
normaliser and text standardisation (its weights' scales) instead of fitting new ones on the
data. The model's network must be the recipe config's (a 6-channel model may be grown by
``hold_channel``; a model with the hold channel needs ``hold_channel: true``), and its text
encoder the recipe's. The card records ``init`` (name, sha256) and a folder's dataset.json
sha256; DIR/inputs.json keeps them, and a resume on other contents is refused.

Inheritance: a training stage starts with every setting of its parent stage (the model
switches and the TrainConfig fields; ``stop_at`` is never inherited), and the keys it states
replace them. A stage with fresh weights starts from the named config's settings. An average
stage carries its first member's settings, which a stage started from it inherits.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

from cinecam.errors import InputError
from cinecam.model.config import RunConfig, TrainConfig, get_config, train_value_problem

TOP_KEYS = (
    "name",
    "config",
    "data",
    "init",
    "text_encoder",
    "text_encoder_path",
    "sampling",
    "stages",
)
DATA_KEYS = ("preset", "sequences", "seed", "frames", "grammar")
DATA_FORMS = ("path", "mix", *DATA_KEYS)
MODEL_SWITCHES = ("hold_channel", "keyframes_in_null", "text_clauses")
TRAIN_FIELDS = tuple(f.name for f in dataclasses.fields(TrainConfig))
STAGE_KEYS = ("name", "from", "average", "stop_at", *MODEL_SWITCHES, *TRAIN_FIELDS)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
_FLOAT_FIELDS = tuple(f.name for f in dataclasses.fields(TrainConfig) if f.type == "float")


@dataclass(frozen=True)
class DataSpec:
    """The dataset a recipe trains on, as ``cinecam data generate`` makes it."""

    sequences: int
    seed: int
    frames: int
    preset: str | None = None
    #: generator grammar, "paper" (the shipped models' data; the default of a recipe) or "film"
    grammar: str = "paper"

    def command(self) -> str:
        """The ``cinecam data generate`` command line (without ``--out``); it names the grammar,
        since the command's default (film) is not a recipe's (paper)."""
        size = f"--preset {self.preset}" if self.preset else f"--sequences {self.sequences}"
        line = f"cinecam data generate {size} --seed {self.seed} --frames {self.frames}"
        return f"{line} --grammar {self.grammar}"


@dataclass(frozen=True)
class PathSpec:
    """An existing dataset folder a recipe trains on (``data: {path: DIR}``)."""

    path: str


@dataclass(frozen=True)
class MixSpec:
    """Parts concatenated for training (``data: {mix: [...]}``), two or more."""

    parts: tuple[DataSpec | PathSpec, ...]


@dataclass(frozen=True)
class Stage:
    """One resolved stage.

    Attributes:
        name: the stage's name (its run folder is DIR/<name>/).
        config: the RunConfig it trains with (an average's: its first member's).
        init: the stage whose EMA weights it starts from; None = fresh weights.
        average: ``(stage, weight)`` members, weights summing to 1; ``()`` for a training stage.
        stop_at: the step it stops at, before the end of its schedule; None = ``config.train.steps``.
    """

    name: str
    config: RunConfig
    init: str | None = None
    average: tuple[tuple[str, float], ...] = ()
    stop_at: int | None = None

    @property
    def trains(self) -> bool:
        return not self.average

    @property
    def steps(self) -> int:
        """Optimiser steps the stage takes (0 for an average)."""
        if self.average:
            return 0
        return self.stop_at if self.stop_at is not None else self.config.train.steps


@dataclass(frozen=True)
class Recipe:
    """A loaded recipe: the model's name, its data and its stages in run order."""

    name: str
    config: str
    data: DataSpec | PathSpec | MixSpec
    stages: tuple[Stage, ...]
    text_encoder: str
    text_encoder_path: str | None
    sampling: dict | None
    path: str
    sha256: str
    #: the model the first stage starts from (``init``: a name, file or run folder); None
    init: str | None = None

    def stage(self, name: str) -> Stage:
        return next(s for s in self.stages if s.name == name)

    @property
    def final(self) -> Stage:
        return self.stages[-1]


def with_text_dim(recipe: Recipe, dim: int) -> Recipe:
    """``recipe`` with every stage's model sized for ``dim``-d sentence vectors (a named config
    is sized for MiniLM's 384; CLIP's are 512)."""
    if recipe.final.config.denoiser.text_dim == dim:
        return recipe

    def sized(cfg: RunConfig) -> RunConfig:
        return dataclasses.replace(cfg, denoiser=dataclasses.replace(cfg.denoiser, text_dim=dim))

    stages = tuple(dataclasses.replace(s, config=sized(s.config)) for s in recipe.stages)
    return dataclasses.replace(recipe, stages=stages)


def load_recipe(path: str | Path) -> Recipe:
    """Read and check a recipe file; every problem is a one-line :class:`InputError` naming
    the file (and the stage)."""
    from cinecam.structured_files import read_json_or_yaml

    p = Path(path)
    raw = read_json_or_yaml(p, "recipe")
    sha = hashlib.sha256(p.read_bytes()).hexdigest()
    try:
        return parse_recipe(raw, str(path), sha)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def parse_recipe(raw, path: str = "<recipe>", sha256: str = "") -> Recipe:
    """A :class:`Recipe` from the decoded YAML ``raw`` (errors without the file name)."""
    if not isinstance(raw, dict):
        raise InputError("a recipe is a mapping with name, config, data and stages")
    _check_keys(raw, TOP_KEYS, "")
    for key in ("name", "config", "data", "stages"):
        if key not in raw:
            raise InputError(f"missing {key!r}")
    name = raw["name"]
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise InputError(f"name must be letters, digits, _ . - (a file name), got {name!r}")
    if not isinstance(raw["config"], str):
        raise InputError(f"config must be a named config, got {raw['config']!r}")
    base = get_config(raw["config"])
    encoder = raw.get("text_encoder", base.text_encoder)
    enc_path = raw.get("text_encoder_path")
    if not isinstance(encoder, str) or not encoder:
        raise InputError(f"text_encoder must be an encoder name, got {encoder!r}")
    if enc_path is not None and not isinstance(enc_path, str):
        raise InputError(f"text_encoder_path must be a path, got {enc_path!r}")
    base = dataclasses.replace(base, text_encoder=encoder)
    sampling = raw.get("sampling")
    if sampling is not None and not isinstance(sampling, dict):
        raise InputError(f"sampling must be a mapping, got {sampling!r}")
    data = _data(raw["data"], base.denoiser.frames)
    init = raw.get("init")
    if init is not None and (not isinstance(init, str) or not init.strip()):
        raise InputError(
            f"init must name a model (a shipped name, file or run folder), got {init!r}"
        )
    stages = _stages(raw["stages"], base)
    return Recipe(
        name=name,
        config=raw["config"],
        data=data,
        stages=stages,
        text_encoder=encoder,
        text_encoder_path=enc_path,
        sampling=dict(sampling) if sampling is not None else None,
        path=path,
        sha256=sha256,
        init=init,
    )


def _check_keys(d: dict, known: tuple[str, ...], where: str) -> None:
    for key in d:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
            raise InputError(f"{where}unknown key {key!r}{hint}")


def _whole(v, at_least: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= at_least


def _data(raw, frames: int) -> DataSpec | PathSpec | MixSpec:
    """The recipe's ``data``: a synthetic set, a folder, or a mix of them."""
    if not isinstance(raw, dict):
        raise InputError(f"data must be a mapping like {{preset: paper, seed: 0}}, got {raw!r}")
    if "mix" not in raw:
        return _data_part(raw, frames, "data: ")
    if len(raw) > 1:
        other = next(k for k in raw if k != "mix")
        raise InputError(f"data: mix lists the parts; {other!r} goes inside a part")
    parts = raw["mix"]
    if not isinstance(parts, list) or len(parts) < 2:
        raise InputError(f"data: mix must list two or more parts, got {parts!r}")
    out = []
    for k, part in enumerate(parts):
        where = f"data: mix part {k + 1}: "
        if not isinstance(part, dict):
            raise InputError(f"{where}must be a mapping like {{path: DIR}}, got {part!r}")
        if "mix" in part:
            raise InputError(f"{where}a mix cannot hold a mix")
        out.append(_data_part(part, frames, where))
    return MixSpec(tuple(out))


def _data_part(raw: dict, frames: int, where: str) -> DataSpec | PathSpec:
    """One synthetic spec or ``{path: DIR}``; ``where`` prefixes the errors."""
    _check_keys(raw, DATA_FORMS, where)
    if "path" in raw:
        other = sorted(set(raw) - {"path"})
        if other:
            raise InputError(
                f"{where}give either path or a synthetic set (preset or sequences, ...), "
                f"not both (path with {other[0]!r})"
            )
        p = raw["path"]
        if not isinstance(p, str) or not p.strip():
            raise InputError(f"{where}path must be a dataset folder, got {p!r}")
        return PathSpec(p)
    try:
        return _data_spec(raw, frames)
    except InputError as exc:
        raise InputError(f"{where}{str(exc).removeprefix('data: ')}") from None


def _data_spec(raw, frames: int) -> DataSpec:
    from cinecam.data.synthetic.generator import PRESETS

    _check_keys(raw, DATA_KEYS, "data: ")
    preset, n = raw.get("preset"), raw.get("sequences")
    if (preset is None) == (n is None):
        raise InputError("data: give either preset or sequences")
    if preset is not None:
        if preset not in PRESETS:
            raise InputError(f"data: unknown preset {preset!r} (choose {', '.join(PRESETS)})")
        n = PRESETS[preset]
    elif not _whole(n, 1):
        raise InputError(f"data: sequences must be a positive whole number, got {n!r}")
    seed = raw.get("seed", 0)
    if not _whole(seed, 0):
        raise InputError(f"data: seed must be a whole number >= 0, got {seed!r}")
    got = raw.get("frames", frames)
    if got != frames:
        raise InputError(f"data: frames must be the config's {frames}, got {got!r}")
    grammar = raw.get("grammar", "paper")
    if grammar not in ("film", "paper"):
        raise InputError(f"data: grammar must be film or paper, got {grammar!r}")
    return DataSpec(sequences=n, seed=seed, frames=frames, preset=preset, grammar=grammar)


def _stages(raw, base: RunConfig) -> tuple[Stage, ...]:
    if not isinstance(raw, list) or not raw:
        raise InputError("stages must be a non-empty list")
    names: list[str] = []
    for i, st in enumerate(raw):
        if not isinstance(st, dict):
            raise InputError(f"stage {i + 1} must be a mapping, got {st!r}")
        name = st.get("name")
        if not isinstance(name, str) or not _NAME.fullmatch(name) or name == "data":
            raise InputError(
                f"stage {i + 1}: name must be letters, digits, _ . - (not 'data'), got {name!r}"
            )
        if name in names:
            raise InputError(f"stage {name!r}: the name is used twice")
        names.append(name)
    refs = {st["name"]: _refs(st, i, names) for i, st in enumerate(raw)}
    done: dict[str, Stage] = {}
    for i, st in enumerate(raw):
        where = f"stage {st['name']!r}: "
        try:
            for ref in refs[st["name"]]:
                if ref not in names:
                    close = difflib.get_close_matches(ref, names, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise InputError(f"no stage named {ref!r}{hint}")
                if ref not in done:
                    raise InputError(_order_problem(st["name"], ref, refs))
            done[st["name"]] = _stage(st, i, names, done, base)
        except InputError as exc:
            raise InputError(f"{where}{exc}") from None
    return tuple(done[n] for n in names)


def _refs(st: dict, i: int, names: list[str]) -> list[str]:
    """The stages ``st`` names (its parent or its average's members)."""
    if "average" in st:
        av = st["average"]
        members = list(av) if isinstance(av, dict | list) else []
        return [m for m in members if isinstance(m, str)]
    if "from" in st:
        return [st["from"]] if isinstance(st["from"], str) else []
    return [names[i - 1]] if i > 0 else []


def _order_problem(name: str, ref: str, refs: dict[str, list[str]]) -> str:
    """Why ``name`` may not name the later stage ``ref``: a cycle, or the listing order."""
    path, todo = [name, ref], [(ref, [name, ref])]
    seen = set()
    while todo:
        cur, path = todo.pop()
        for nxt in refs.get(cur, []):
            if nxt == name:
                return f"the stages form a cycle: {' -> '.join([*path, name])}"
            if nxt not in seen:
                seen.add(nxt)
                todo.append((nxt, [*path, nxt]))
    return f"{ref!r} is listed later; stages run in the order listed, so list it first"


def _stage(st: dict, i: int, names: list[str], done: dict[str, Stage], base: RunConfig) -> Stage:
    _check_keys(st, STAGE_KEYS, "")
    name = st["name"]
    if "average" in st:
        return _average(st, done)
    parent = st["from"] if "from" in st else (names[i - 1] if i > 0 else None)
    if parent is not None and not isinstance(parent, str):
        raise InputError(f"from must name an earlier stage (or be null: fresh), got {parent!r}")
    cfg = base if parent is None else done[parent].config
    cfg = _apply(cfg, st)
    stop_at = st.get("stop_at")
    if stop_at is not None and not (_whole(stop_at, 1) and stop_at <= cfg.train.steps):
        raise InputError(
            f"stop_at must be a whole number in [1, steps = {cfg.train.steps}], got {stop_at!r}"
        )
    if parent is not None:
        mine, theirs = cfg.denoiser, done[parent].config.denoiser
        if theirs.hold_channel and not mine.hold_channel:
            raise InputError(f"hold_channel: its parent {parent!r} has the hold channel")
        keep = ("keyframes_in_null", "hold_channel", "channels")
        if _without(mine, keep) != _without(theirs, keep):
            raise InputError(f"its model shape differs from its parent {parent!r}'s")
    return Stage(name=name, config=cfg, init=parent, stop_at=stop_at)


def _without(denoiser, names) -> tuple:
    """The denoiser config's (field, value) pairs, less ``names``."""
    return tuple(
        (f.name, getattr(denoiser, f.name))
        for f in dataclasses.fields(denoiser)
        if f.name not in names
    )


def _average(st: dict, done: dict[str, Stage]) -> Stage:
    extra = sorted(set(st) - {"name", "average"})
    if extra:
        raise InputError(f"an average trains nothing: {extra[0]!r} does not go with average")
    av = st["average"]
    if isinstance(av, list):
        av = {m: 1.0 for m in av}
    if not isinstance(av, dict):
        raise InputError(f"average must map stages to weights or list stages, got {av!r}")
    if len(av) < 2:
        raise InputError(f"average needs two or more stages, got {len(av)}")
    weights = {}
    for m, w in av.items():
        w = _number(w)
        if not (isinstance(w, float) and math.isfinite(w) and w > 0):
            raise InputError(f"average: the weight of {m!r} must be a finite number > 0")
        weights[m] = w
    first = done[next(iter(weights))].config
    for m in weights:
        cfg = done[m].config
        for part in ("denoiser", "diffusion", "text_clauses", "text_encoder"):
            if getattr(cfg, part) != getattr(first, part):
                raise InputError(f"average: {m!r} has another {part} than {next(iter(weights))!r}")
    total = sum(weights.values())
    members = tuple((m, round(w / total, 12)) for m, w in weights.items())
    return Stage(name=st["name"], config=first, average=members)


def _number(v):
    """An int / float / numeric string as a float; anything else unchanged."""
    if isinstance(v, bool):
        return v
    if isinstance(v, int | float):
        return float(v)
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


def _train_value(key: str, v):
    """A stage's YAML value of TrainConfig field ``key`` in the field's own type."""
    from cinecam.train.batching import parse_conditions, parse_oversample

    if key in _FLOAT_FIELDS:
        return _number(v)
    if key == "smooth_strides":
        if isinstance(v, int) and not isinstance(v, bool):
            return (v,)
        return tuple(v) if isinstance(v, list) else v
    if key == "oversample":
        if v is None:
            return ()
        rules = v if isinstance(v, list) else [v]
        if not all(isinstance(r, str) for r in rules):
            raise InputError(f"oversample must be a list of KEY=VALUE:FACTOR rules, got {v!r}")
        return tuple(rule for r in rules for rule in parse_oversample(r))
    if key == "path_only":
        if v is None or v == "":
            return ()
        if not isinstance(v, str):
            raise InputError(f"path_only must be KEY=VALUE[&KEY=VALUE...], got {v!r}")
        return parse_conditions(v, "path_only")
    return v


def _apply(cfg: RunConfig, st: dict) -> RunConfig:
    """``cfg`` with the stage's stated model switches and TrainConfig fields."""
    from cinecam.text.clauses import check_clause_mode

    den = cfg.denoiser
    for key in ("hold_channel", "keyframes_in_null"):
        if key in st and not isinstance(st[key], bool):
            raise InputError(f"{key} must be true or false, got {st[key]!r}")
    if "hold_channel" in st:
        den = dataclasses.replace(
            den, hold_channel=st["hold_channel"], channels=7 if st["hold_channel"] else 6
        )
    if "keyframes_in_null" in st:
        den = dataclasses.replace(den, keyframes_in_null=st["keyframes_in_null"])
    clauses = st.get("text_clauses", cfg.text_clauses)
    check_clause_mode(clauses, "text_clauses")
    changes = {}
    for key in TRAIN_FIELDS:
        if key in st:
            value = _train_value(key, st[key])
            must = train_value_problem(key, value)
            if must:
                raise InputError(f"{key} must be {must}, got {st[key]!r}")
            changes[key] = value
    train = dataclasses.replace(cfg.train, **changes)
    if train.path_only and not train.path_weight > 0:
        raise InputError("path_only restricts the path-shape loss: give path_weight > 0 too")
    if train.end_weight > 0 and not den.hold_channel:
        raise InputError("end_weight needs the hold channel (hold_channel: true)")
    return dataclasses.replace(cfg, denoiser=den, train=train, text_clauses=clauses)

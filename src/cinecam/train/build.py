"""Building a model from its recipe: data, every stage in order, then the model and its card.

Layout of a run folder DIR::

    DIR/recipe.yaml              a byte copy of the recipe (its sha256 names the run)
    DIR/data/                    the dataset, made from the recipe's synthetic ``data``
                                 (unless given; a ``path`` set is read where it is)
    DIR/data-K/                  the K-th part of a ``mix``, when synthetic (from 0)
    DIR/inputs.json              what it read from outside (a ``path`` set, the ``init`` model)
    DIR/<stage>/checkpoint.safetensors, loss.jsonl, config.json   one folder per stage
    DIR/<name>.safetensors       the model: the last stage's EMA weights, the card in its header
    DIR/<name>.json              the model card (:mod:`cinecam.train.card`)

A training stage starts from its parent's checkpoint (its EMA weights) or fresh (the first
stage of a recipe with ``init``: from that model's, :func:`init_model`); an average
stage writes the weighted mean of its members' EMA weights as its checkpoint. Resuming
(``resume=True``) skips the stages whose checkpoint has reached their last step, continues
the one that stopped (the Trainer's exact resume), and refuses a folder made from another
recipe. The model file and its card are written last, the card after the weights, each
atomically; a model file without its card is an unfinished run that a resume finishes.

Under ``torchrun`` every process runs the stages; process 0 alone writes the data, averages
and the model, and the others wait for it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cinecam.atomic import PathLock, atomic_path, atomic_write_bytes
from cinecam.errors import InputError
from cinecam.model.checkpoint import (
    average_checkpoints,
    export_for_inference,
    read_metadata,
    save_checkpoint,
)
from cinecam.train.card import model_card
from cinecam.train.loop import (
    CHECKPOINT_NAME,
    Trainer,
    barrier,
    prepare_data,
    start_distributed,
    training_device,
)
from cinecam.train.recipe import DataSpec, MixSpec, PathSpec, Recipe, with_text_dim

RECIPE_COPY = "recipe.yaml"
#: what a run read from outside its folder (a ``path`` set's card entry, the ``init`` model's
#: name and sha256), written by its first call; a resume on other data or weights is refused
INPUTS_RECORD = "inputs.json"


@dataclass
class BuildResult:
    """What a call of :func:`build_model` reached.

    Attributes:
        finished: every stage done and the model written.
        stage, step: the stage it ended in and that stage's step.
        model: DIR/<name>.safetensors when finished, else None.
    """

    finished: bool
    stage: str
    step: int
    model: Path | None = None


def check_run_folder(recipe: Recipe, out: Path, resume: bool) -> None:
    """Refuse ``out`` before anything is written: a file, a folder of another recipe, or a
    non-empty folder without ``resume``."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    if not out.exists() or not any(out.iterdir()):
        return
    if not resume:
        raise InputError(f"{out}: folder is not empty; pass --resume to continue the run in it")
    copy = out / RECIPE_COPY
    if not copy.is_file():
        raise InputError(f"{out}: not a recipe run folder (no {RECIPE_COPY})")
    import hashlib

    theirs = hashlib.sha256(copy.read_bytes()).hexdigest()
    if theirs != recipe.sha256:
        raise InputError(
            f"{out}: made from another recipe (sha256 {theirs[:12]}), not {recipe.path} "
            f"({recipe.sha256[:12]})"
        )


def check_dataset(data_dir: Path, spec: DataSpec) -> None:
    """A given dataset must be the one the synthetic ``spec`` makes (count, seed, frames,
    grammar; a set without a grammar is a paper set)."""
    info_path = data_dir / "dataset.json"
    if not info_path.is_file():
        raise InputError(f"{data_dir}: not a cinecam dataset (no dataset.json)")
    try:
        info = json.loads(info_path.read_text())
    except (OSError, json.JSONDecodeError):
        raise InputError(f"{info_path}: not valid JSON") from None
    info.setdefault("grammar", "paper")
    for key, want in (
        ("count", spec.sequences),
        ("seed", spec.seed),
        ("frames", spec.frames),
        ("grammar", spec.grammar),
    ):
        if info.get(key) != want:
            raise InputError(
                f"{data_dir}: dataset has {key} {info.get(key)!r}, the recipe's data "
                f"({spec.command()}) has {want}"
            )


def check_conditions(meta: list[dict], recipe: Recipe) -> None:
    """Every stage's ``oversample`` and ``path_only`` conditions must match some sequence of
    the training data (``meta``: one dict per sequence; a typo would otherwise train on
    nothing), checked before any stage runs."""
    from cinecam.train.batching import condition_mask, sequence_weights

    for stage in recipe.stages:
        tc = stage.config.train
        try:
            sequence_weights(meta, tc.oversample)
            if tc.path_only:
                condition_mask(meta, *tc.path_only, flag="path_only")
        except InputError as exc:
            raise InputError(f"{recipe.path}: stage {stage.name!r}: {exc}") from None


def make_data(spec: DataSpec, data_dir: Path, workers: int = 1) -> None:
    """Generate the synthetic ``spec`` into ``data_dir`` unless a complete one matching it is
    there (a partial one, from a killed run, is replaced)."""
    from cinecam.data.synthetic.generator import write_dataset

    if (data_dir / "dataset.json").is_file():
        check_dataset(data_dir, spec)
        return
    write_dataset(
        data_dir,
        spec.sequences,
        spec.seed,
        frames=spec.frames,
        workers=workers,
        overwrite=True,
        grammar=spec.grammar,
    )


def data_parts(recipe: Recipe, out: Path, data=None) -> list[tuple[DataSpec | None, Path]]:
    """The recipe's data as ``(synthetic spec or None, folder)`` parts, in order: a synthetic
    part made by the run goes to DIR/data (one part) or DIR/data-k (the k-th of a mix); a
    folder part (spec None) is read where it is. ``data`` (``--data``) replaces a one-part
    recipe's folder (a synthetic spec's set must match it); a mix refuses it."""
    spec = recipe.data
    if isinstance(spec, MixSpec):
        if data is not None:
            raise InputError(
                f"--data replaces a one-part recipe's data; {recipe.path} mixes "
                f"{len(spec.parts)} parts (name the folders in its data: mix)"
            )
        return [
            (None, Path(p.path)) if isinstance(p, PathSpec) else (p, out / f"data-{k}")
            for k, p in enumerate(spec.parts)
        ]
    if isinstance(spec, PathSpec):
        return [(None, Path(data if data is not None else spec.path))]
    if data is not None:
        check_dataset(Path(data), spec)
        return [(spec, Path(data))]
    return [(spec, out / "data")]


def _folder_sets(recipe: Recipe, parts, given: bool) -> dict[Path, object]:
    """The datasets of the parts read where they are (folders, and ``--data``), loaded and
    checked against the config's frames before anything is written."""
    from cinecam.data.dataset import load_dataset

    frames = recipe.final.config.denoiser.frames
    sets = {}
    for spec, folder in parts:
        if spec is not None and not given:
            continue
        ds = load_dataset(folder)
        if ds.frames != frames:
            raise InputError(
                f"{folder}: dataset has {ds.frames}-frame sequences, the recipe's config "
                f"{recipe.config} trains {frames}-frame models"
            )
        sets[folder] = ds
    return sets


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def data_card(recipe: Recipe, parts, sets: dict) -> str | dict:
    """The card's ``data``: the ``cinecam data generate`` command of a synthetic set; for a
    folder ``{"path", "source" (its dataset.json's, "synthetic" if none), "count",
    "dataset_sha256" (of its dataset.json)}``; for a mix ``{"mix": [entry, ...]}``."""

    def entry(spec, folder):
        if spec is not None:
            return spec.command()
        info = sets[folder].info
        return {
            "path": str(folder),
            "source": info.get("source", "synthetic"),
            "count": info["count"],
            "dataset_sha256": _sha256(folder / "dataset.json"),
        }

    entries = [entry(spec, folder) for spec, folder in parts]
    if isinstance(recipe.data, MixSpec):
        return {"mix": entries}
    if isinstance(recipe.data, DataSpec):
        return recipe.data.command()
    return entries[0]


def init_model(recipe: Recipe, init_file, encoder_id: str):
    """The model file ``init`` names and its standards ``(normaliser, text_mean, text_std)``,
    checked against the recipe before anything is written: its network and diffusion must be
    the first stage's (a 6-channel model may be grown by ``hold_channel``; ``keyframes_in_null``
    may differ) and its text encoder the run's. ``(None, None)`` without ``init``."""
    import dataclasses

    from cinecam.model.checkpoint import load_checkpoint

    if recipe.init is None:
        return None, None
    path = Path(init_file if init_file is not None else recipe.init)
    if not path.is_file():
        raise InputError(
            f"init {recipe.init}: no such model file (`cinecam train` also takes a shipped "
            "model name or a run folder)"
        )
    ck = load_checkpoint(path)
    first = recipe.stages[0].config
    loose = ("keyframes_in_null", "hold_channel", "channels")
    mine, theirs = first.denoiser, ck.config.denoiser
    field = next(
        (
            f.name
            for f in dataclasses.fields(mine)
            if f.name not in loose and getattr(mine, f.name) != getattr(theirs, f.name)
        ),
        None if ck.config.diffusion == first.diffusion else "diffusion",
    )
    if field is not None:
        raise InputError(
            f"init {recipe.init}: the model is config {ck.config.name}'s network, the recipe's "
            f"config {recipe.config} has another ({field}); fine-tune it with config "
            f"{ck.config.name}"
        )
    if theirs.hold_channel and not mine.hold_channel:
        raise InputError(
            f"init {recipe.init}: the model has the hold channel; give the first stage "
            "hold_channel: true"
        )
    if ck.text_encoder_id != encoder_id:
        raise InputError(
            f"init {recipe.init}: the model reads text encoder {ck.text_encoder_id}, the recipe "
            f"embeds with {encoder_id} (give the recipe the model's text_encoder)"
        )
    standards = (ck.normaliser, ck.text_mean.numpy(), ck.text_std.numpy())
    return path, standards


def _stage_seconds(path: Path) -> float:
    return float(read_metadata(path)["info"].get("train_seconds", 0.0))


def build_model(
    recipe: Recipe,
    out: str | Path,
    data: str | Path | None = None,
    resume: bool = False,
    device: str | None = None,
    max_steps: int | None = None,
    workers: int = 1,
    cache=None,
    log: Callable[[str], None] | None = None,
    progress: Callable[[str, int, int, float], None] | None = None,
    init_file: str | Path | None = None,
) -> BuildResult:
    """Run ``recipe`` into run folder ``out`` (layout in the module docstring).

    Args:
        data: a dataset folder replacing a one-part recipe's data (a synthetic recipe's
            must match its ``data``); refused for a mix.
        resume: continue the run in ``out`` (required when it is not empty).
        device: as :func:`cinecam.train.loop.training_device`.
        max_steps: stop after this many optimiser steps in this call, over all stages
            (the run stays resumable); None = to the end.
        workers: processes that generate the data.
        cache: the :class:`~cinecam.text.cache.EmbeddingCache` (default: the user's).
        log: called with progress lines; progress: called after each step with
            (stage, step, stage's last step, loss).
        init_file: the model file of the recipe's ``init`` (``cinecam train`` resolves a
            shipped name or run folder to it); None = ``init`` read as a file path.

    A second call on the same run folder while one runs is refused in one line (a lock file
    ``.DIR.lock`` beside the folder, taken over when its process has died).
    """
    out = Path(out)
    check_run_folder(recipe, out, resume)
    if int(os.environ.get("RANK", "0")) != 0:  # under torchrun, process 0 holds the lock
        return _build(
            recipe, out, data, resume, device, max_steps, workers, cache, log, progress, init_file
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create the folder ({exc.strerror})") from None
    with PathLock(out, "training in"):
        check_run_folder(recipe, out, resume)  # again: another run may have started meanwhile
        return _build(
            recipe, out, data, resume, device, max_steps, workers, cache, log, progress, init_file
        )


def _build(recipe, out, data, resume, device, max_steps, workers, cache, log, progress, init_file):
    """:func:`build_model` once the run folder is checked (and locked)."""
    from cinecam.data.dataset import load_dataset
    from cinecam.text import get_encoder

    log = log or (lambda msg: None)
    dev = training_device(device)
    parts = data_parts(recipe, out, data)
    sets = _folder_sets(recipe, parts, given=data is not None)
    encoder = get_encoder(recipe.text_encoder, path=recipe.text_encoder_path)
    recipe = with_text_dim(recipe, encoder.dim)
    init_path, standards = init_model(recipe, init_file, encoder.id)
    if len(sets) == len(parts):  # nothing to generate: check the rules before writing
        check_conditions(_training_set(parts, sets).meta, recipe)
    card_data = data_card(recipe, parts, sets)
    init_card = {"name": recipe.init, "sha256": _sha256(init_path)} if init_path else None
    inputs = None
    if init_card is not None or any(spec is None for spec, _ in parts):
        inputs = {"data": card_data, "init": init_card}
        _check_inputs(out / INPUTS_RECORD, inputs)
    rank, _ = start_distributed(dev)
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / RECIPE_COPY).is_file():
            atomic_write_bytes(out / RECIPE_COPY, Path(recipe.path).read_bytes())
        if inputs is not None and not (out / INPUTS_RECORD).is_file():
            atomic_write_bytes(out / INPUTS_RECORD, (json.dumps(inputs, indent=2) + "\n").encode())
        for spec, folder in parts:
            if folder not in sets:
                make_data(spec, folder, workers)
    barrier()
    for _, folder in parts:
        if folder not in sets:
            sets[folder] = load_dataset(folder)
    dataset = _training_set(parts, sets)
    check_conditions(dataset.meta, recipe)
    budget = max_steps
    seconds: dict[str, float] = {}
    for stage in recipe.stages:
        folder = out / stage.name
        ckpt = folder / CHECKPOINT_NAME
        if not stage.trains:
            if rank == 0 and not ckpt.is_file():
                members = [out / m / CHECKPOINT_NAME for m, _ in stage.average]
                avg = average_checkpoints(members, [w for _, w in stage.average])
                avg.info = {"train_seconds": 0.0, "average": [list(m) for m in stage.average]}
                folder.mkdir(parents=True, exist_ok=True)
                save_checkpoint(avg, ckpt)
                log(f"{stage.name}: averaged {', '.join(m for m, _ in stage.average)}")
            barrier()
            seconds[stage.name] = 0.0
            continue
        if ckpt.is_file() and read_metadata(ckpt)["step"] >= stage.steps:
            _check_encoder(ckpt, encoder.id)
            seconds[stage.name] = _stage_seconds(ckpt)
            continue
        if budget is not None and budget <= 0:
            return BuildResult(False, stage.name, _step(ckpt))
        prepared = prepare_data(
            dataset, stage.config, encoder=encoder, cache=cache, standards=standards
        )
        init = out / stage.init / CHECKPOINT_NAME if stage.init else None
        if init is None and stage is recipe.stages[0]:
            init = init_path  # the recipe's init model (None: fresh weights)
        trainer = Trainer(
            stage.config, prepared, folder, resume=resume, log=log, init_from=init, device=device
        )
        todo = stage.steps - trainer.step
        if budget is not None:
            todo = min(todo, budget)

        def step_done(step, end, loss, name=stage.name, last=stage.steps):
            if progress is not None:
                progress(name, step, last, loss)

        before = trainer.step
        trainer.run(max_steps=todo, progress=step_done)
        barrier()
        if budget is not None:
            budget -= trainer.step - before
        if trainer.step < stage.steps:
            return BuildResult(False, stage.name, trainer.step)
        seconds[stage.name] = round(trainer.elapsed, 2)
    model = out / f"{recipe.name}.safetensors"
    if rank == 0:
        write_model(recipe, out, seconds, dev, encoder.id, card_data, init_card)
    barrier()
    return BuildResult(True, recipe.final.name, recipe.final.steps, model)


def _check_encoder(ckpt: Path, encoder_id: str) -> None:
    """A finished stage's weights must come from the encoder this run embeds with."""
    theirs = read_metadata(ckpt)["text_encoder_id"]
    if theirs != encoder_id:
        raise InputError(
            f"{ckpt}: checkpoint was trained with text encoder {theirs}, this run embeds its "
            f"sentences with {encoder_id} (give the run the text encoder and path it had)"
        )


def _step(ckpt: Path) -> int:
    return int(read_metadata(ckpt)["step"]) if ckpt.is_file() else 0


def _check_inputs(record: Path, inputs: dict) -> None:
    """A resumed run must read the data folders and init model its first call read."""
    if not record.is_file():
        return
    try:
        theirs = json.loads(record.read_text())
    except (OSError, json.JSONDecodeError):
        raise InputError(f"{record}: not valid JSON") from None
    for key, what in (("data", "its data"), ("init", "its init model")):
        if not isinstance(theirs, dict) or theirs.get(key) != inputs[key]:
            raise InputError(
                f"{record.parent}: the run started on other contents of {what} "
                f"({record.name} differs); train into a new folder"
            )


def _training_set(parts, sets: dict):
    """The dataset the stages train on: the one part, or the parts concatenated."""
    from cinecam.data.dataset import concat_datasets

    if len(parts) == 1:
        return sets[parts[0][1]]
    return concat_datasets([sets[folder] for _, folder in parts])


def write_model(
    recipe: Recipe,
    out: Path,
    seconds: dict[str, float],
    device,
    encoder_id,
    data=None,
    init=None,
) -> Path:
    """DIR/<name>.safetensors (the last stage's EMA weights, no optimiser; the card in its
    header) and then DIR/<name>.json (the card), each atomically; ``data`` and ``init`` as
    :func:`~cinecam.train.card.model_card` takes them."""
    import torch

    card = model_card(
        recipe, out, seconds, str(device), torch.get_num_threads(), encoder_id, data, init
    )
    path = out / f"{recipe.name}.safetensors"
    with atomic_path(out / f"{recipe.name}.json") as card_tmp:
        card_tmp.write_text(json.dumps(card, indent=2) + "\n")
        export_for_inference(out / recipe.final.name / CHECKPOINT_NAME, path, info=card)
    return path

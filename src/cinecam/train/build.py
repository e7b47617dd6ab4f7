"""Building a model from its recipe: data, every stage in order, then the model and its card.

Layout of a run folder DIR::

    DIR/recipe.yaml              a byte copy of the recipe (its sha256 names the run)
    DIR/data/                    the dataset, made from the recipe's ``data`` (unless given)
    DIR/<stage>/checkpoint.safetensors, loss.jsonl, config.json   one folder per stage
    DIR/<name>.safetensors       the model: the last stage's EMA weights, the card in its header
    DIR/<name>.json              the model card (:mod:`cinecam.train.card`)

A training stage starts from its parent's checkpoint (its EMA weights) or fresh; an average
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
from cinecam.train.recipe import Recipe, with_text_dim

RECIPE_COPY = "recipe.yaml"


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


def check_dataset(data_dir: Path, recipe: Recipe) -> None:
    """A given dataset must be the one the recipe's ``data`` makes (count, seed, frames,
    grammar; a set without a grammar is a paper set)."""
    info_path = data_dir / "dataset.json"
    if not info_path.is_file():
        raise InputError(f"{data_dir}: not a cinecam dataset (no dataset.json)")
    try:
        info = json.loads(info_path.read_text())
    except (OSError, json.JSONDecodeError):
        raise InputError(f"{info_path}: not valid JSON") from None
    spec = recipe.data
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


def check_conditions(data_dir: Path, recipe: Recipe) -> None:
    """Every stage's ``oversample`` and ``path_only`` conditions must match some sequence of
    the dataset (a typo would otherwise train on nothing), checked before any stage runs."""
    from cinecam.data.dataset import load_dataset
    from cinecam.train.batching import condition_mask, sequence_weights

    meta = load_dataset(data_dir).meta
    for stage in recipe.stages:
        tc = stage.config.train
        try:
            sequence_weights(meta, tc.oversample)
            if tc.path_only:
                condition_mask(meta, *tc.path_only, flag="path_only")
        except InputError as exc:
            raise InputError(f"{recipe.path}: stage {stage.name!r}: {exc}") from None


def make_data(recipe: Recipe, data_dir: Path, workers: int = 1) -> None:
    """Generate the recipe's dataset into ``data_dir`` unless a complete one matching it is
    there (a partial one, from a killed run, is replaced)."""
    from cinecam.data.synthetic.generator import write_dataset

    if (data_dir / "dataset.json").is_file():
        check_dataset(data_dir, recipe)
        return
    spec = recipe.data
    write_dataset(
        data_dir,
        spec.sequences,
        spec.seed,
        frames=spec.frames,
        workers=workers,
        overwrite=True,
        grammar=spec.grammar,
    )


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
) -> BuildResult:
    """Run ``recipe`` into run folder ``out`` (layout in the module docstring).

    Args:
        data: a dataset folder to train on instead of making DIR/data (it must match the
            recipe's ``data``).
        resume: continue the run in ``out`` (required when it is not empty).
        device: as :func:`cinecam.train.loop.training_device`.
        max_steps: stop after this many optimiser steps in this call, over all stages
            (the run stays resumable); None = to the end.
        workers: processes that generate the data.
        cache: the :class:`~cinecam.text.cache.EmbeddingCache` (default: the user's).
        log: called with progress lines; progress: called after each step with
            (stage, step, stage's last step, loss).

    A second call on the same run folder while one runs is refused in one line (a lock file
    ``.DIR.lock`` beside the folder, taken over when its process has died).
    """
    out = Path(out)
    check_run_folder(recipe, out, resume)
    if int(os.environ.get("RANK", "0")) != 0:  # under torchrun, process 0 holds the lock
        return _build(recipe, out, data, resume, device, max_steps, workers, cache, log, progress)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out}: cannot create the folder ({exc.strerror})") from None
    with PathLock(out, "training in"):
        check_run_folder(recipe, out, resume)  # again: another run may have started meanwhile
        return _build(recipe, out, data, resume, device, max_steps, workers, cache, log, progress)


def _build(recipe, out, data, resume, device, max_steps, workers, cache, log, progress):
    """:func:`build_model` once the run folder is checked (and locked)."""
    from cinecam.text import get_encoder

    log = log or (lambda msg: None)
    dev = training_device(device)
    if data is not None:
        check_dataset(Path(data), recipe)
        check_conditions(Path(data), recipe)
    encoder = get_encoder(recipe.text_encoder, path=recipe.text_encoder_path)
    recipe = with_text_dim(recipe, encoder.dim)
    rank, _ = start_distributed(dev)
    data_dir = Path(data) if data is not None else out / "data"
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / RECIPE_COPY).is_file():
            atomic_write_bytes(out / RECIPE_COPY, Path(recipe.path).read_bytes())
        if data is None:
            make_data(recipe, data_dir, workers)
            check_conditions(data_dir, recipe)
    barrier()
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
        prepared = prepare_data(data_dir, stage.config, encoder=encoder, cache=cache)
        init = out / stage.init / CHECKPOINT_NAME if stage.init else None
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
        write_model(recipe, out, seconds, dev, encoder.id)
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


def write_model(recipe: Recipe, out: Path, seconds: dict[str, float], device, encoder_id) -> Path:
    """DIR/<name>.safetensors (the last stage's EMA weights, no optimiser; the card in its
    header) and then DIR/<name>.json (the card), each atomically."""
    import torch

    card = model_card(recipe, out, seconds, str(device), torch.get_num_threads(), encoder_id)
    path = out / f"{recipe.name}.safetensors"
    with atomic_path(out / f"{recipe.name}.json") as card_tmp:
        card_tmp.write_text(json.dumps(card, indent=2) + "\n")
        export_for_inference(out / recipe.final.name / CHECKPOINT_NAME, path, info=card)
    return path

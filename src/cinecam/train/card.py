"""The model card a recipe run writes beside its weights: fields only, no narrative.

Fields: name, frames, config, data (the ``cinecam data generate`` command of a synthetic set;
a folder's ``{path, source, count, dataset_sha256}``; a mix's ``{"mix": [...]}``), init (a
fine-tuned model's start: ``{name, sha256}`` of the model file; its first stage's ``from`` is
``"init"``), recipe (its path) and recipe_sha256, training_command, steps (optimiser steps over every stage), stages (one
entry per stage: :func:`stage_entry`), train_seconds (their sum), machine, device, threads,
text_encoder (the encoder id), sampling (the recipe's mapping, as-is, when it has one).
``metrics`` is left to whoever evaluates the model.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

from cinecam.train.batching import conditions_text
from cinecam.train.recipe import Recipe, Stage


def stage_settings(stage: Stage) -> dict:
    """A stage's training settings as a card lists them: the null condition, condition
    tokens, peak lr, difference strides, and (where set) the high-noise share and start
    ``[share, from]``, the start / end / path-shape weights, ``path_only`` as
    ``KEY=VALUE[&...]`` and the oversampling rules ``[key, value, factor]``. An average
    stage: its members ``[{"stage", "weight"}]``."""
    if stage.average:
        return {"average": [{"stage": m, "weight": w} for m, w in stage.average]}
    cfg, tc = stage.config, stage.config.train
    out = {
        "keyframes_in_null": cfg.denoiser.keyframes_in_null,
        "text_clauses": cfg.text_clauses,
        "lr": tc.lr,
        "smooth_strides": list(tc.smooth_strides),
    }
    if tc.high_noise_share > 0:
        out["high_noise"] = [tc.high_noise_share, tc.high_noise_from]
    for key in ("start_weight", "end_weight", "path_weight"):
        if getattr(tc, key) > 0:
            out[key] = getattr(tc, key)
    if tc.path_only:
        out["path_only"] = conditions_text(*tc.path_only)
    if tc.oversample:
        out["oversample"] = [list(rule) for rule in tc.oversample]
    return out


def stage_entry(stage: Stage, train_seconds: float) -> dict:
    """The card's entry of one stage: its name, where its weights started (``from``: a stage
    or None for fresh weights; absent for an average), its steps, seed, batch size, hold
    channel, :func:`stage_settings` and its training time in seconds."""
    entry: dict = {"stage": stage.name}
    if stage.trains:
        tc = stage.config.train
        entry.update(
            {
                "from": stage.init,
                "steps": stage.steps,
                "seed": tc.seed,
                "batch_size": tc.batch_size,
                "hold_channel": stage.config.denoiser.hold_channel,
            }
        )
    else:
        entry["steps"] = 0
    entry.update(stage_settings(stage))
    entry["train_seconds"] = round(float(train_seconds), 2)
    return entry


def machine_name(device: str) -> str:
    """ "<CPU model>, <N> cores" and, on CUDA, the GPU's name."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    text = f"{cpu}, {os.cpu_count()} cores"
    if device.startswith("cuda"):
        import torch

        text += f", {torch.cuda.get_device_name(torch.device(device))}"
    return text


def model_card(
    recipe: Recipe,
    out: str | Path,
    stage_seconds: dict[str, float],
    device: str,
    threads: int,
    text_encoder_id: str,
    data: str | dict | None = None,
    init: dict | None = None,
) -> dict:
    """The card of the model ``recipe`` built into run folder ``out``; ``stage_seconds`` maps
    each stage to its training time (seconds); ``data``: the trained data's entry
    (:func:`cinecam.train.build.data_card`; None: the synthetic recipe's command); ``init``:
    ``{name, sha256}`` of the model the first stage started from."""
    stages = [stage_entry(st, stage_seconds.get(st.name, 0.0)) for st in recipe.stages]
    if init is not None:
        stages[0]["from"] = "init"
    card = {
        "name": recipe.name,
        "frames": recipe.final.config.denoiser.frames,
        "config": recipe.config,
        "data": data if data is not None else recipe.data.command(),
        **({"init": dict(init)} if init is not None else {}),
        "recipe": recipe.path,
        "recipe_sha256": recipe.sha256,
        "training_command": f"cinecam train --recipe {recipe.path} --out {out}",
        "steps": sum(st.steps for st in recipe.stages),
        "stages": stages,
        "train_seconds": round(sum(e["train_seconds"] for e in stages), 2),
        "machine": machine_name(device),
        "device": device,
        "threads": threads,
        "text_encoder": text_encoder_id,
    }
    if recipe.sampling is not None:
        card["sampling"] = dict(recipe.sampling)
    return card

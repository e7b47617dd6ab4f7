"""Checkpoints: one safetensors file whose header carries the JSON metadata.

A checkpoint holds the model and EMA weights, optionally the optimiser state and the RNG state,
and in its safetensors metadata (a JSON string under the key ``cinecam``): the RunConfig, the
step, the normaliser, the text encoder id and the training clock. Loading parses JSON and raw
tensors only; it never unpickles, so it never executes code. Files are written atomically
(temp file + rename), so a kill at any moment leaves the previous checkpoint intact.

Layout of tensor names:
    model.<param>        training weights
    ema.<param>          EMA weights (what generation uses)
    optim.<i>.<key>      AdamW state of parameter i (step, exp_avg, exp_avg_sq)
    text.mean, text.std  standardisation of sentence embeddings (E,)
    rng.torch            state of the run's torch.Generator (uint8)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, safe_open, save_file

from cinecam.atomic import atomic_path
from cinecam.data.representation import Normaliser
from cinecam.errors import InputError
from cinecam.model.config import RunConfig

FORMAT = "cinecam.checkpoint"
VERSION = 1


@dataclass
class Checkpoint:
    """What a checkpoint file holds, in memory."""

    config: RunConfig
    normaliser: Normaliser
    text_encoder_id: str
    text_mean: torch.Tensor
    text_std: torch.Tensor
    model: dict[str, torch.Tensor]
    ema: dict[str, torch.Tensor] | None = None
    optimizer: dict | None = None
    rng_state: torch.Tensor | None = None
    step: int = 0
    info: dict = field(default_factory=dict)


def _optim_to_tensors(state: dict) -> tuple[dict[str, torch.Tensor], dict]:
    tensors, meta = {}, {"param_groups": state["param_groups"], "scalars": {}}
    for i, s in state["state"].items():
        for k, v in s.items():
            if isinstance(v, torch.Tensor):
                tensors[f"optim.{i}.{k}"] = v.detach().clone().contiguous()
            else:
                meta["scalars"][f"{i}.{k}"] = v
    return tensors, meta


def _optim_from_tensors(tensors: dict[str, torch.Tensor], meta: dict) -> dict:
    state: dict[int, dict] = {}
    for name, v in tensors.items():
        _, i, k = name.split(".", 2)
        state.setdefault(int(i), {})[k] = v
    for name, v in meta.get("scalars", {}).items():
        i, k = name.split(".", 1)
        state.setdefault(int(i), {})[k] = v
    return {"state": state, "param_groups": meta["param_groups"]}


def save_checkpoint(ckpt: Checkpoint, path: str | Path) -> Path:
    """Write ``ckpt`` to ``path`` atomically."""
    path = Path(path)
    tensors: dict[str, torch.Tensor] = {}
    for prefix, sd in (("model", ckpt.model), ("ema", ckpt.ema or {})):
        for k, v in sd.items():
            tensors[f"{prefix}.{k}"] = v.detach().cpu().clone().contiguous()
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "config": ckpt.config.to_dict(),
        "normaliser": ckpt.normaliser.to_dict(),
        "text_encoder_id": ckpt.text_encoder_id,
        "step": int(ckpt.step),
        "info": ckpt.info,
    }
    if ckpt.optimizer is not None:
        opt_tensors, opt_meta = _optim_to_tensors(ckpt.optimizer)
        tensors.update(opt_tensors)
        meta["optimizer"] = opt_meta
    tensors["text.mean"] = ckpt.text_mean.float().contiguous()
    tensors["text.std"] = ckpt.text_std.float().contiguous()
    if ckpt.rng_state is not None:
        tensors["rng.torch"] = ckpt.rng_state.contiguous()
    try:
        with atomic_path(path) as tmp:
            save_file(tensors, str(tmp), metadata={"cinecam": json.dumps(meta)})
    except (OSError, SafetensorError) as exc:  # a full disk, a vanished folder
        msg = " ".join(str(exc).split())[:160]
        raise InputError(
            f"{path}: could not write the checkpoint ({msg}); the previous one there is unchanged"
        ) from None
    return path


def read_metadata(path: str | Path) -> dict:
    """The JSON metadata of a checkpoint, without loading its tensors."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: checkpoint file not found")
    try:
        with safe_open(str(path), framework="pt") as f:
            raw = (f.metadata() or {}).get("cinecam")
    except (SafetensorError, OSError, ValueError, RuntimeError) as exc:
        msg = " ".join(str(exc).split())[:120]
        raise InputError(f"{path}: not a readable safetensors checkpoint ({msg})") from None
    if raw is None:
        raise InputError(f"{path}: safetensors file without cinecam metadata (foreign checkpoint)")
    try:
        meta = json.loads(raw)
    except json.JSONDecodeError:
        raise InputError(f"{path}: checkpoint metadata is not valid JSON") from None
    if meta.get("format") != FORMAT:
        raise InputError(f"{path}: not a cinecam checkpoint (format {meta.get('format')!r})")
    if meta.get("version", 0) > VERSION:
        raise InputError(f"{path}: checkpoint version {meta['version']} is newer than this cinecam")
    return meta


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint written by :func:`save_checkpoint` (no code is executed)."""
    path = Path(path)
    meta = read_metadata(path)
    try:
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError, RuntimeError) as exc:
        msg = " ".join(str(exc).split())[:120]
        raise InputError(f"{path}: checkpoint tensors are unreadable ({msg})") from None
    groups: dict[str, dict[str, torch.Tensor]] = {"model": {}, "ema": {}, "optim": {}}
    for name, v in tensors.items():
        prefix, _, rest = name.partition(".")
        if prefix in groups:
            groups[prefix][name if prefix == "optim" else rest] = v
    if "text.mean" not in tensors or not groups["model"] and not groups["ema"]:
        raise InputError(f"{path}: checkpoint is missing its weights or text statistics")
    bad = nonfinite_tensor(tensors)
    if bad is not None:  # NaN bytes would reach every sample, and look like a bad trajectory
        raise InputError(f"{path}: checkpoint tensor {bad} holds NaN or infinite values")
    step = meta.get("step", 0)
    if not (isinstance(step, int) and not isinstance(step, bool) and step >= 0):
        raise InputError(f"{path}: checkpoint step must be an integer >= 0, got {step!r:.40}")
    try:
        optimizer = None
        if "optimizer" in meta and groups["optim"]:
            optimizer = _optim_from_tensors(groups["optim"], meta["optimizer"])
        ckpt = Checkpoint(
            config=RunConfig.from_dict(meta["config"]),
            normaliser=Normaliser.from_dict(meta["normaliser"]),
            text_encoder_id=str(meta["text_encoder_id"]),
            text_mean=tensors["text.mean"],
            text_std=tensors["text.std"],
            model=groups["model"],
            ema=groups["ema"] or None,
            optimizer=optimizer,
            rng_state=tensors.get("rng.torch"),
            step=step,
            info=dict(meta.get("info", {})),
        )
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(
            f"{path}: checkpoint metadata is malformed ({type(exc).__name__}: {exc})"
        ) from None
    width = ckpt.config.denoiser.text_dim
    if not ckpt.text_mean.shape == ckpt.text_std.shape == (width,):
        raise InputError(
            f"{path}: checkpoint text statistics are {tuple(ckpt.text_mean.shape)} / "
            f"{tuple(ckpt.text_std.shape)}, its config's text width is {width}"
        )
    if not bool((ckpt.text_std > 0).all()):
        raise InputError(f"{path}: checkpoint tensor text.std has values <= 0")
    return ckpt


def nonfinite_tensor(tensors: dict[str, torch.Tensor]) -> str | None:
    """The name of the first floating-point tensor of ``tensors`` with a NaN or an infinity
    (None: all finite)."""
    for name, v in tensors.items():
        if (
            isinstance(v, torch.Tensor)
            and v.is_floating_point()
            and not bool(torch.isfinite(v).all())
        ):
            return name
    return None


def load_weights_into(model: torch.nn.Module, weights: dict[str, torch.Tensor], path) -> None:
    """Load a state dict, refusing one whose tensors do not match the config's model."""
    expected = model.state_dict()
    missing = sorted(set(expected) - set(weights))
    unexpected = sorted(set(weights) - set(expected))
    bad = [k for k in expected if k in weights and weights[k].shape != expected[k].shape]
    if missing or unexpected or bad:
        detail = (missing or unexpected or bad)[0]
        raise InputError(
            f"{path}: checkpoint tensors do not match its config "
            f"({len(missing)} missing, {len(unexpected)} unexpected, {len(bad)} wrong shape; e.g. {detail})"
        )
    model.load_state_dict({k: v.to(expected[k].dtype) for k, v in weights.items()})


def export_for_inference(src: str | Path, dst: str | Path, info: dict | None = None) -> Path:
    """Write a generation-only copy: EMA weights as ``model``, no optimiser or RNG state;
    ``info`` (e.g. a model card) replaces the source's info in its header (None: keep it)."""
    ckpt = load_checkpoint(src)
    ckpt.model = ckpt.ema or ckpt.model
    ckpt.ema = ckpt.optimizer = ckpt.rng_state = None
    if info is not None:
        ckpt.info = info
    return save_checkpoint(ckpt, dst)


def average_checkpoints(paths, weights=None) -> Checkpoint:
    """The weight average of checkpoints of one model (a "model soup", Wortsman et al., ICML 2022).

    Checkpoints fine-tuned from one run usually lie in one basin of the loss, where the average
    of their generation weights (the EMA weights where a file has them) can keep what each
    learned, without training (docs/MODEL.md, "Recipes and averaging", has the measurement).

    Args:
        paths: two or more checkpoint files (run checkpoints or shipped models) of the same
            network (denoiser and diffusion config), text front end (``text_clauses``), text
            encoder, normaliser and text statistics (to float32 rounding: 1e-6); anything else
            is refused.
        weights: one positive number per path, normalised to sum 1 (default: equal).

    Returns:
        A generation-only :class:`Checkpoint` (averaged weights as ``model``, no EMA, optimiser
        or RNG state) with the first file's config, normaliser and text statistics, the largest
        step and an empty ``info``: the caller writes the card.
    """
    paths = [Path(p) for p in paths]
    if len(paths) < 2:
        raise InputError(f"averaging needs at least two checkpoints, got {len(paths)}")
    if weights is None:
        weights = [1.0] * len(paths)
    weights = [float(w) for w in weights]
    if len(weights) != len(paths):
        raise InputError(f"averaging: {len(weights)} weights for {len(paths)} checkpoints")
    if not all(w > 0 and w < float("inf") for w in weights):
        raise InputError(f"averaging: every weight must be a finite number > 0, got {weights}")
    total = sum(weights)
    first = None
    acc: dict[str, torch.Tensor] = {}
    for path, w in zip(paths, weights):
        ckpt = load_checkpoint(path)
        sd = ckpt.ema or ckpt.model
        if first is None:
            first, ref = ckpt, sd
            acc = {k: v.double() * (w / total) for k, v in sd.items()}
            continue
        cfg, cfg0 = ckpt.config.to_dict(), first.config.to_dict()
        for part in ("denoiser", "diffusion", "text_clauses"):
            if cfg.get(part) != cfg0.get(part):
                raise InputError(f"{path}: its {part} config differs from {paths[0]}'s")
        if ckpt.text_encoder_id != first.text_encoder_id:
            raise InputError(
                f"{path}: text encoder {ckpt.text_encoder_id!r}, not {first.text_encoder_id!r}"
            )
        # the same data embedded on another CPU differs in float32 rounding (up to 4e-8 between
        # an Intel Xeon and an AMD EPYC); other data by far more
        same_stats = torch.allclose(
            ckpt.text_mean, first.text_mean, rtol=1e-5, atol=1e-6
        ) and torch.allclose(ckpt.text_std, first.text_std, rtol=1e-5, atol=1e-6)
        if ckpt.normaliser != first.normaliser or not same_stats:
            raise InputError(
                f"{path}: its normaliser or text statistics differ from {paths[0]}'s "
                "(trained on other data)"
            )
        bad = sorted(set(sd) ^ set(ref)) or [k for k in ref if sd[k].shape != ref[k].shape]
        if bad:
            raise InputError(f"{path}: its tensors do not match {paths[0]}'s (e.g. {bad[0]})")
        for k, v in sd.items():
            acc[k] += v.double() * (w / total)
        first.step = max(first.step, ckpt.step)
    first.model = {k: v.to(ref[k].dtype) for k, v in acc.items()}
    first.ema = first.optimizer = first.rng_state = None
    first.info = {}
    return first

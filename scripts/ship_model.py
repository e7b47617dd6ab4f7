"""Copy a training run's EMA weights into the package as a shipped model, with its model card.

    python scripts/ship_model.py runs/cpu300 cinecam-300 --guidance 2.0
    python scripts/ship_model.py runs/cpu60 cinecam-60

Writes src/cinecam/assets/models/<name>.safetensors (generation-only: EMA weights, config,
normaliser, text statistics; no optimiser) and <name>.json (training command, seed, steps,
training time and machine).

The weight average of two or more shipped stages of one model ("model soup"; no training) is
shipped the same way, its card listing every stage the members were trained through, once:

    python scripts/ship_model.py cinecam-300 --average runs/cinecam-300-stage19.safetensors \
        runs/cinecam-300-stage21.safetensors --guidance-interval 0,0.95 --guidance-start 0.05,1

A shipped model's sampling defaults can be changed later without touching its weights:

    python scripts/ship_model.py --defaults cinecam-60 --guidance-interval 0.1,0.9 \
        --why "benchmarks/results/guidance_interval.json"
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

from cinecam.atomic import atomic_write_text
from cinecam.errors import InputError
from cinecam.train.batching import conditions_text
from cinecam.model.checkpoint import (
    average_checkpoints,
    export_for_inference,
    read_metadata,
    save_checkpoint,
)

ASSETS = Path(__file__).resolve().parents[1] / "src" / "cinecam" / "assets" / "models"


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _stage_settings(meta: dict) -> dict:
    """What differs between stages: null condition, condition tokens, peak lr, strides, and
    (where a stage set them) the high-noise share of its timesteps, its start and end weights,
    its input perturbation, its path-shape weight (and the conditions it was restricted to) and
    its oversampling rules."""
    cfg = meta["config"]
    out = {
        "keyframes_in_null": cfg["denoiser"].get("keyframes_in_null", False),
        "text_clauses": cfg.get("text_clauses", "sentences"),
        "lr": cfg["train"].get("lr"),
        "smooth_strides": cfg["train"].get("smooth_strides", [1]),
    }
    if cfg["train"].get("high_noise_share", 0.0) > 0:
        out["high_noise"] = [cfg["train"]["high_noise_share"], cfg["train"]["high_noise_from"]]
    if cfg["train"].get("start_weight", 0.0) > 0:
        out["start_weight"] = cfg["train"]["start_weight"]
    if cfg["train"].get("end_weight", 0.0) > 0:
        out["end_weight"] = cfg["train"]["end_weight"]
    if cfg["train"].get("input_perturbation", 0.0) > 0:
        out["input_perturbation"] = cfg["train"]["input_perturbation"]
    if cfg["train"].get("path_weight", 0.0) > 0:
        out["path_weight"] = cfg["train"]["path_weight"]
    if cfg["train"].get("path_only"):
        out["path_only"] = conditions_text(*cfg["train"]["path_only"])
    if cfg["train"].get("oversample"):
        out["oversample"] = [list(rule) for rule in cfg["train"]["oversample"]]
    return out


def sampling_defaults(guidance=None, interval=None, start=None) -> dict:
    """The card fields of the given sampling defaults (a guidance scale, "LO,HI", "FRACTION,W0";
    None: not given), checked as the sampler checks them."""
    from cinecam.diffusion.guidance import parse_guidance_interval, parse_guidance_start

    out = {}
    if guidance is not None:
        out["default_guidance"] = float(guidance)
    if interval is not None:
        out["default_guidance_interval"] = list(parse_guidance_interval(interval))
    if start is not None:
        out["default_guidance_start"] = list(parse_guidance_start(start))
    return out


def set_defaults(
    name: str, folder: Path, guidance=None, interval=None, why=None, start=None
) -> Path:
    """Rewrite shipped model ``name``'s default guidance / guidance interval / guidance start in
    both its weights file's card and its .json card; the weights are copied unchanged."""
    weights, card_path = folder / f"{name}.safetensors", folder / f"{name}.json"
    if not weights.is_file() or not card_path.is_file():
        raise SystemExit(f"no shipped model {name!r} in {folder}")
    update = sampling_defaults(guidance, interval, start)
    if why:
        update["defaults_chosen_by"] = why
    if not update:
        raise SystemExit("--defaults: give --guidance, --guidance-interval or --guidance-start")
    card = {**json.loads(card_path.read_text()), **update}
    out = export_for_inference(weights, weights, info=update)
    atomic_write_text(card_path, json.dumps(card, indent=2) + "\n")
    return out


def parse_members(specs: list[str]) -> tuple[list[Path], list[float]]:
    """``--average``'s "FILE[:WEIGHT]" entries as paths and weights (default weight 1)."""
    paths, weights = [], []
    for spec in specs:
        path, sep, w = spec.rpartition(":")
        try:
            weight = float(w) if sep else None
        except ValueError:  # a colon of the path itself
            weight = None
        if weight is None:  # no weight given: the whole entry is the path
            path, weight = spec, 1.0
        paths.append(Path(path))
        weights.append(weight)
    return paths, weights


def _stage_key(stage: dict) -> tuple:
    return stage["run"], int(stage["steps"])


def average_card(name: str, paths: list[Path], weights: list[float], args) -> dict:
    """The card of the average of shipped models ``paths``: the last member's card, with the
    union of the members' stages (a stage two members share counts once, in steps and time)
    and one more stage entry, the average itself (no steps)."""
    metas = [read_metadata(p) for p in paths]
    infos = [m["info"] for m in metas]
    stages: list[dict] = []
    # the last member's chain leads (its card is the base); the others' extra stages follow
    for j in [len(paths) - 1, *range(len(paths) - 1)]:
        own = infos[j].get("stages") or [
            {
                "run": str(paths[j]),
                "steps": int(metas[j]["step"]),
                "train_seconds": infos[j].get("train_seconds"),
            }
        ]
        known = {_stage_key(st) for st in stages}
        stages += [dict(st) for st in own if _stage_key(st) not in known]
    total = sum(weights)
    members = [
        {"model": str(p), "weight": round(w / total, 6), "steps": int(info.get("steps") or 0)}
        for p, w, info in zip(paths, weights, infos)
    ]
    stages.append({"run": "average", "steps": 0, "train_seconds": 0.0, "average": members})
    card = {
        k: v for k, v in infos[-1].items() if k not in ("ema_updates", "init_from", "world_size")
    }
    listed = " ".join(str(p) if w == 1 else f"{p}:{w:g}" for p, w in zip(paths, weights))
    command = f"python scripts/ship_model.py {name} --average {listed}"
    card.update(
        name=name,
        stages=stages,
        steps=sum(int(st["steps"]) for st in stages),
        train_seconds=round(sum(float(st["train_seconds"] or 0.0) for st in stages), 2),
        training_command=f"{infos[-1].get('training_command', '')}; then {command}".lstrip("; "),
    )
    card["planned_steps"] = card["steps"]
    card.update(
        sampling_defaults(
            args.guidance, args.guidance_interval or None, args.guidance_start or None
        )
    )
    if args.note:
        card["note"] = f"{card.get('note', '')} {args.note}".strip()
    if args.machine:
        card["machine"] = args.machine
    return card


def ship_average(name: str, specs: list[str], folder: Path, args) -> Path:
    """Average the shipped models ``specs`` ("FILE[:WEIGHT]") and ship the result as ``name``."""
    paths, weights = parse_members(specs)
    ckpt = average_checkpoints(paths, weights)  # refuses members of another network or data
    card = average_card(name, paths, weights, args)
    ckpt.info = card
    folder.mkdir(parents=True, exist_ok=True)
    out = save_checkpoint(ckpt, folder / f"{name}.safetensors")
    atomic_write_text(folder / f"{name}.json", json.dumps(card, indent=2) + "\n")
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "run", help="the run folder (with --defaults or --average: the shipped model's name)"
    )
    ap.add_argument("name", nargs="?")
    ap.add_argument(
        "--defaults", action="store_true", help="only change a shipped model's sampling defaults"
    )
    ap.add_argument(
        "--guidance-interval",
        metavar="LO,HI",
        help="noise levels t/T at which guidance applies, recorded in the model (default 0,1)",
    )
    ap.add_argument(
        "--guidance-start",
        metavar="FRACTION,W0",
        help="the guidance scale's ramp over the first frames, recorded in the model (default 0,1)",
    )
    ap.add_argument(
        "--average",
        nargs="+",
        metavar="FILE[:WEIGHT]",
        help="ship the weight average of these shipped models of one network (default: equal)",
    )
    ap.add_argument("--why", help="with --defaults: the measurement that chose them")
    ap.add_argument(
        "--guidance", type=float, default=None, help="default guidance recorded in the model (2)"
    )
    ap.add_argument("--command", default="bash scripts/train_shipped.sh")
    ap.add_argument("--note", help="free text recorded in the card (e.g. how the run was paused)")
    ap.add_argument("--out-dir", default=str(ASSETS), help="where the model and card go")
    ap.add_argument(
        "--machine", help="the machine text of the card, when the stages ran on different CPUs"
    )
    args = ap.parse_args(argv)
    if args.defaults:
        out = set_defaults(
            args.run,
            Path(args.out_dir),
            args.guidance,
            args.guidance_interval,
            args.why,
            args.guidance_start,
        )
        print(f"updated the defaults of {out}")
        return
    if args.average:
        try:
            out = ship_average(args.run, args.average, Path(args.out_dir), args)
        except InputError as exc:
            print(f"ship_model.py: error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB) and its card")
        return
    if args.name is None:
        ap.error("the name of the shipped model is required")
    src = Path(args.run) / "checkpoint.safetensors"
    meta = read_metadata(src)
    cfg = meta["config"]
    import os

    card = {
        "name": args.name,
        "frames": cfg["denoiser"]["frames"],
        "config": cfg["name"],
        "steps": meta["step"],
        "planned_steps": cfg["train"]["steps"],
        "seed": cfg["train"]["seed"],
        "train_seconds": meta["info"].get("train_seconds"),
        "machine": args.machine
        or f"{cpu_name()}, {os.cpu_count()} cores, {meta['info'].get('device', 'cpu')}, "
        f"{meta['info'].get('threads')} torch thread(s) per run",
        "text_encoder": meta["text_encoder_id"],
        "default_guidance": 2.0 if args.guidance is None else args.guidance,
        "training_command": args.command,
        "data": "cinecam data generate --preset paper --seed 0 --frames "
        + str(cfg["denoiser"]["frames"]),
    }
    card.update(
        sampling_defaults(None, args.guidance_interval or None, args.guidance_start or None)
    )
    if args.note:
        card["note"] = args.note
    if meta["info"].get("init_from"):
        # a fine-tuned run: record every stage back to the first, and count all stages' time
        stages = [{"run": str(src), "steps": meta["step"], "train_seconds": card["train_seconds"]}]
        stages[0].update(_stage_settings(meta))
        init = meta["info"]["init_from"]
        try:
            while init:
                first = read_metadata(init["path"])
                if first["info"].get("stages"):  # a shipped model: its card lists its stages
                    stages[:0] = [dict(st) for st in first["info"]["stages"]]
                    break
                stage = {
                    "run": init["path"],
                    "steps": int(init["step"]),
                    "train_seconds": first["info"].get("train_seconds"),
                }
                stages.insert(0, {**stage, **_stage_settings(first)})
                init = first["info"].get("init_from")
        except (OSError, ValueError, KeyError) as e:
            print(f"note: could not read an earlier stage {init['path']}: {e}")
        card["stages"] = stages
        card["steps"] = sum(int(st["steps"]) for st in stages)
        card["planned_steps"] = card["steps"] - int(meta["step"]) + int(cfg["train"]["steps"])
        card["train_seconds"] = round(sum(float(st["train_seconds"] or 0.0) for st in stages), 2)
    folder = Path(args.out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    out = export_for_inference(src, folder / f"{args.name}.safetensors", info=card)
    atomic_write_text(folder / f"{args.name}.json", json.dumps(card, indent=2) + "\n")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB) and its card")


if __name__ == "__main__":
    main()

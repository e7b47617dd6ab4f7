"""Training cost: sequences per second and peak RSS of the default config, and the time the
shipped models took to train.

1. **Throughput and memory**: ``cinecam train`` runs a one-stage recipe in a new process (the command users run,
   data loading and text embedding included) for ``--steps`` steps; sequences per second come
   from its loss log (``seconds`` counts optimiser steps only) between the first and the last
   logged row, so the first ``log_every`` steps (warm-up) are left out; peak RSS is the
   process's (``/usr/bin/time -v``).
2. **Time to the shipped quality**: read from the training runs (``--runs``): steps, training
   seconds, final loss, and the seconds the run took to come within 5% of its final loss; plus
   the shipped checkpoint's recorded info (and a model card beside it, if there is one).

    python benchmarks/bench_training.py                       # config cpu, paper-scale data
    python benchmarks/bench_training.py --device cuda         # the same on a GPU
    python benchmarks/bench_training.py --config tiny --steps 20 --sequences 64

Prints the figures and writes ``benchmarks/results/training.json``. No figure is asserted.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from benchmarks.common import (  # noqa: E402
    REPO_ROOT,
    RESULTS_DIR,
    busy_warning,
    cinecam_command,
    header,
    resolve_device,
    run_measured,
    write_result,
)

SHIPPED = {
    "cinecam-300": "src/cinecam/assets/models/cinecam-300.safetensors",
    "cinecam-60": "src/cinecam/assets/models/cinecam-60.safetensors",
}


def read_loss_log(path: Path) -> list[dict]:
    """Rows of a run's loss.jsonl (step, loss, lr, seconds); malformed lines are skipped."""
    rows = []
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and {"step", "loss", "seconds"} <= set(row):
            rows.append(row)
    return rows


def throughput(rows: list[dict], batch: int) -> dict:
    """Sequences per second between the first and last logged rows (all rows if only one)."""
    if not rows:
        return {"sequences_per_s": None, "steps_timed": 0}
    first, last = (rows[0], rows[-1]) if len(rows) > 1 else ({"step": 0, "seconds": 0.0}, rows[0])
    steps = last["step"] - first["step"]
    seconds = last["seconds"] - first["seconds"]
    return {
        "sequences_per_s": round(steps * batch / seconds, 2) if seconds > 0 else None,
        "steps_per_s": round(steps / seconds, 3) if seconds > 0 else None,
        "steps_timed": steps,
        "from_step": first["step"],
    }


def run_summary(run: Path, tolerance: float = 0.05) -> dict:
    """What a training run folder says about its cost: steps, seconds, loss curve landmarks."""
    out: dict = {"run": str(run)}
    log = run / "loss.jsonl"
    if log.is_file():
        rows = read_loss_log(log)
        if rows:
            tail = [r["loss"] for r in rows[-3:]]
            final = sum(tail) / len(tail)
            reach = next((r for r in rows if r["loss"] <= (1 + tolerance) * final), rows[-1])
            out.update(
                {
                    "logged_steps": rows[-1]["step"],
                    "train_seconds": rows[-1]["seconds"],
                    "train_hours": round(rows[-1]["seconds"] / 3600, 2),
                    "final_loss_mean_last3": round(final, 5),
                    f"seconds_to_within_{int(100 * tolerance)}pct_of_final_loss": reach["seconds"],
                    "step_reaching_it": reach["step"],
                }
            )
    ckpt = run / "checkpoint.safetensors" if run.is_dir() else run
    if ckpt.is_file():
        out["checkpoint"] = checkpoint_info(ckpt)
    return out


def checkpoint_info(path: Path) -> dict:
    """The step, config name and recorded info of a checkpoint (and a model card beside it)."""
    from cinecam.model.checkpoint import read_metadata

    meta = read_metadata(path)
    info = {
        "path": str(path),
        "step": meta.get("step"),
        "config": (meta.get("config") or {}).get("name"),
        "info": meta.get("info", {}),
    }
    for card in sorted(path.parent.glob(f"{path.stem}*card*")) + sorted(
        path.parent.glob("MODEL_CARD*")
    ):
        info["model_card"] = str(card)
        text = card.read_text(errors="replace")
        info["model_card_text"] = text if len(text) <= 4000 else text[:4000] + "..."
        break
    return info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default="cpu", help="named config (cinecam train's default)")
    parser.add_argument("--data", default=None, help="dataset folder (default: data/paper<T>)")
    parser.add_argument("--sequences", type=int, default=2000, help="if no dataset is found")
    parser.add_argument("--steps", type=int, default=150, help="steps of the timed run")
    parser.add_argument("--threads", type=int, default=None, help="torch threads of the run")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or auto")
    parser.add_argument("--runs", nargs="*", default=["runs/cpu300", "runs/cpu60"])
    parser.add_argument("--out", default=str(RESULTS_DIR / "training.json"))
    args = parser.parse_args(argv)
    device = resolve_device(args.device)

    import torch

    from cinecam.model.config import get_config

    cfg = get_config(args.config)
    threads = args.threads or torch.get_num_threads()
    result = header("training cost", argv, device, __file__)
    result["machine"]["torch_threads"] = threads  # the training process's setting
    with tempfile.TemporaryDirectory(prefix="cinecam-bench-train-") as tmp:
        data = Path(args.data) if args.data else REPO_ROOT / "data" / f"paper{cfg.denoiser.frames}"
        data_note = str(data)
        if args.data is None and not (data / "dataset.json").is_file():
            from cinecam.data.synthetic.generator import write_dataset

            data = Path(tmp) / "data"
            t0 = time.perf_counter()
            write_dataset(data, args.sequences, seed=0, frames=cfg.denoiser.frames)
            data_note = (
                f"synthetic {args.sequences} sequences made for this benchmark "
                f"({time.perf_counter() - t0:.1f} s; data/paper{cfg.denoiser.frames} not found)"
            )
        info = json.loads((data / "dataset.json").read_text())
        recipe = Path(tmp) / "recipe.yaml"  # one stage: the named config for --steps steps
        recipe.write_text(
            json.dumps(
                {
                    "name": "bench",
                    "config": args.config,
                    "data": {
                        "sequences": info["count"],
                        "seed": info["seed"],
                        "frames": info["frames"],
                    },
                    "stages": [{"name": "timed", "steps": args.steps, "checkpoint_every_s": 1e9}],
                }
            )
        )
        cmd = cinecam_command() + [
            "train",
            "--recipe",
            str(recipe),
            "--data",
            str(data),
            "--out",
            str(Path(tmp) / "run"),
            "--threads",
            str(threads),
            "--quiet",
        ]
        env = dict(os.environ)
        if device == "cpu":
            env["CUDA_VISIBLE_DEVICES"] = ""  # the trainer takes a GPU whenever it sees one
        run = run_measured(cmd, env=env)
        if run["rc"] != 0:
            print(run["stderr"], file=sys.stderr)
            raise SystemExit(f"cinecam train failed (exit {run['rc']})")
        rows = read_loss_log(Path(tmp) / "run" / "timed" / "loss.jsonl")
    speed = throughput(rows, cfg.train.batch_size)
    result.update(
        {
            "config": args.config,
            "batch_size": cfg.train.batch_size,
            "frames": cfg.denoiser.frames,
            "data": data_note,
            "steps_run": args.steps,
            "training": {
                **speed,
                "process_wall_s": round(run["wall_s"], 1),
                "peak_rss_mib": run["peak_rss_mib"],
                "rss_source": run["rss_source"],
                "log_rows": rows,
            },
            "runs": {r: run_summary(REPO_ROOT / r) for r in args.runs if (REPO_ROOT / r).exists()},
            "shipped": {
                name: checkpoint_info(REPO_ROOT / rel)
                for name, rel in SHIPPED.items()
                if (REPO_ROOT / rel).is_file()
            },
            "note": (
                "time to the shipped quality = the training seconds of the run the shipped model "
                "comes from (its loss.jsonl / checkpoint info); the within-5% landmark shows how "
                "much of it the loss needed to flatten"
            ),
        }
    )
    print(
        f"{args.config}: {speed['sequences_per_s']} sequences/s over {speed['steps_timed']} steps "
        f"(batch {cfg.train.batch_size}, {threads} threads, {device}); "
        f"peak RSS {run['peak_rss_mib']:.0f} MiB"
    )
    for name, summary in result["runs"].items():
        print(f"run {name}: {json.dumps({k: v for k, v in summary.items() if k != 'checkpoint'})}")
    result["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    result["warning"] = busy_warning()
    if result["warning"]:
        print("warning: " + result["warning"])
    out = write_result(args.out, result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

"""Kill `cinecam train` with SIGKILL again and again, resuming each time; report what survived.

Run as a script (the fault tests start it in a fresh process)::

    python tests/robustness/kill_driver.py --data D --out RUN --cycles 20 --seed 0 --report R.json

The driver imports cinecam, loads the text encoder and fills the embedding cache once, then for
every cycle forks a child that runs the real command line, ``cinecam.cli.main(["train",
"--recipe", R, "--resume", ...])`` (R: a one-stage tiny recipe the driver writes beside the
report), and kills it with SIGKILL: at a random moment, or (every other cycle) the
instant a checkpoint temp file appears, i.e. in the middle of a checkpoint write. After each kill
it loads the checkpoint and records its step and the temp files left in the run folder. Forking
from a warm parent keeps a cycle under a second instead of paying the interpreter, torch and
encoder start-up twenty times; the child still runs the whole CLI path. Torch runs on one
thread in both processes, so no OpenMP pool exists at fork time.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import torch


def write_recipe(path: Path, steps: int) -> Path:
    """One tiny stage (``only``) of ``steps`` steps, a checkpoint every 0.05 s, on the
    robustness dataset (200 sequences, seed 0)."""
    path.write_text(
        "name: tiny-model\nconfig: tiny\ndata: {sequences: 200, seed: 0}\nstages:\n"
        f"  - name: only\n    steps: {steps}\n    checkpoint_every_s: 0.05\n"
    )
    return path


def train_argv(recipe: Path, data: str, out: str) -> list[str]:
    """The `cinecam train --resume` argv of every cycle."""
    return [
        "train",
        "--recipe",
        str(recipe),
        "--data",
        data,
        "--out",
        out,
        "--resume",
        "--quiet",
        "--threads",
        "1",
    ]


def temps(run: Path) -> list[str]:
    """Names of leftover atomic-write temp files in the stage folder of ``run``."""
    return sorted(p.name for p in run.glob("only/.*.tmp-*"))


def checkpoint_step(run: Path) -> int | None:
    """Step of the run's checkpoint (fully loaded, as a resume would), or None if absent."""
    from cinecam.model.checkpoint import load_checkpoint, load_weights_into
    from cinecam.model.denoiser import CameraDenoiser

    path = run / "only" / "checkpoint.safetensors"
    if not path.exists():
        return None
    ck = load_checkpoint(path)
    load_weights_into(CameraDenoiser(ck.config.denoiser), ck.ema or ck.model, path)
    return ck.step


def run_child(argv: list[str], call=None) -> int:
    """Fork a child that runs ``cinecam <argv>`` (or ``call()``, returning an exit code) with
    its output discarded; returns its pid."""
    pid = os.fork()
    if pid == 0:  # child
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        try:
            from cinecam.cli import main

            code = call() if call is not None else main(argv)
        except BaseException:
            code = 3
        os._exit(code)
    return pid


def wait_for_temp(run: Path, pid: int, timeout: float, old: list[str]) -> bool:
    """Poll until a new checkpoint temp file (not in ``old``) exists (True), or ``timeout``
    passes or the child ends (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if any(p.name not in old for p in run.glob("only/.checkpoint.safetensors.tmp-*")):
            return True
        if os.waitpid(pid, os.WNOHANG) != (0, 0):
            return False
        time.sleep(0.0005)
    return False


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--cycles", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--report", required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)

    from cinecam.cli import build_parser
    from cinecam.model.config import get_config
    from cinecam.train.loop import prepare_data

    build_parser()  # import every command module once, before forking
    prepare_data(args.data, get_config("tiny"))  # load the encoder, fill the embedding cache
    rng = np.random.default_rng(args.seed)
    run = Path(args.out)
    recipe = write_recipe(Path(args.report).with_suffix(".recipe.yaml"), args.steps)
    argv = train_argv(recipe, args.data, args.out)
    cycles = []
    for k in range(args.cycles):
        before = temps(run) if run.exists() else []
        pid = run_child(argv)
        mid_write = k % 2 == 1
        if mid_write:
            # let the resumed run take at least one step, then strike inside a checkpoint write
            time.sleep(float(rng.uniform(0.0, 0.4)))
            hit = wait_for_temp(run, pid, timeout=20.0, old=before)
        else:
            if k == 0:
                # on a loaded machine the first child can take longer than the random window to
                # reach its first checkpoint; without one, "progress across kills" is untestable
                deadline = time.monotonic() + 60.0
                first = run / "only" / "checkpoint.safetensors"
                while not first.exists() and time.monotonic() < deadline:
                    time.sleep(0.01)
            time.sleep(float(rng.uniform(0.05, 2.0)))
            hit = False
        os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
        killed = os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
        try:
            step, error = checkpoint_step(run), None
        except Exception as exc:  # reported, and the test fails on it
            step, error = None, f"{type(exc).__name__}: {exc}"
        cycles.append(
            {
                "cycle": k,
                "mid_write": mid_write,
                "temp_seen": hit,
                "killed": killed,
                "exit": None if killed else os.WEXITSTATUS(status),
                "step": step,
                "error": error,
                "temps_before": before,
                "temps_after": temps(run),
            }
        )

    # a last, uninterrupted resume: three more steps (the library's step budget; the command
    # runs a recipe to its end), then a clean exit
    def three_more_steps() -> int:
        from cinecam.train.build import build_model
        from cinecam.train.recipe import load_recipe

        build_model(load_recipe(recipe), run, data=args.data, resume=True, max_steps=3)
        return 0

    pid = run_child(argv, three_more_steps)
    _, status = os.waitpid(pid, 0)
    report = {
        "cycles": cycles,
        "final_exit": os.WEXITSTATUS(status) if os.WIFEXITED(status) else -1,
        "final_step": checkpoint_step(run),
        "final_temps": temps(run),
    }
    Path(args.report).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

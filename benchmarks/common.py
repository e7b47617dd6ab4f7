"""What every benchmark result file shares: the machine, the date, the command, the device.

Also small helpers: device choice, peak RSS, a timer that synchronises CUDA, target checks.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import resource
import shlex
import sys
import time
from pathlib import Path

RESULTS_DIR = Path(__file__).resolve().parent / "results"
REPO_ROOT = Path(__file__).resolve().parent.parent


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (else ``platform.processor()``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def resolve_device(name: str) -> str:
    """A device name, cpu, cuda or auto (cuda when available) -> a torch device string.

    Raises InputError when cuda is asked for and no GPU is visible.
    """
    import torch

    from cinecam.errors import InputError

    name = str(name).strip().lower()
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name.startswith("cuda"):
        if not torch.cuda.is_available():
            raise InputError(f"--device {name}: no CUDA device is available on this machine")
        return name
    if name != "cpu":
        raise InputError(f"--device {name!r}: use cpu, cuda or auto")
    return "cpu"


def device_name(device: str) -> str:
    """Human name of a device: the GPU's name for cuda, the CPU model for cpu."""
    import torch

    if str(device).startswith("cuda"):
        return torch.cuda.get_device_name(torch.device(device))
    return cpu_model()


def machine_info(device: str = "cpu") -> dict:
    """The machine a figure was measured on: CPU model, cores, torch, threads, device."""
    import torch

    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        usable = os.cpu_count()
    return {
        "cpu_model": cpu_model(),
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "device": str(device),
        "device_name": device_name(device),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def header(benchmark: str, argv: list[str] | None, device: str = "cpu", script: str = "") -> dict:
    """The common head of a result file: benchmark name, UTC date, command, machine."""
    args = sys.argv[1:] if argv is None else list(argv)
    command = " ".join(["python", script or sys.argv[0], *map(shlex.quote, args)])
    return {
        "benchmark": benchmark,
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": command,
        "machine": machine_info(device),
    }


def write_result(path: str | os.PathLike, result: dict) -> Path:
    """Write ``result`` as indented JSON, atomically; returns the path."""
    from cinecam.atomic import atomic_write_text

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(result, indent=2, default=_json_default) + "\n")
    return out


def _json_default(obj):
    if hasattr(obj, "item"):  # numpy / torch scalars
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def peak_rss_mib() -> float:
    """Peak resident set size of this process so far, MiB (Linux ru_maxrss is KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def synchronize(device: str) -> None:
    """Wait for queued GPU work so that a timer measures it."""
    if str(device).startswith("cuda"):
        import torch

        torch.cuda.synchronize(torch.device(device))


def timed(fn, device: str = "cpu") -> float:
    """Seconds one call of ``fn()`` takes, device work included."""
    synchronize(device)
    t0 = time.perf_counter()
    fn()
    synchronize(device)
    return time.perf_counter() - t0


def target(name: str, value: float | None, limit: float, better: str, unit: str) -> dict:
    """A figure against its target: ``better`` is "higher" or "lower"; says by how much it misses."""
    if value is None:
        return {"figure": name, "value": None, "target": limit, "unit": unit, "met": None}
    met = value >= limit if better == "higher" else value <= limit
    row = {"figure": name, "value": value, "target": limit, "unit": unit, "met": bool(met)}
    if not met and better == "higher":
        times = f", {limit / value:.2f}x short" if value > 0 else ""
        row["missed_by"] = f"{limit - value:.3g} {unit} below{times}"
    elif not met:
        times = f", {value / limit:.2f}x the target" if limit > 0 else ""
        row["missed_by"] = f"{value - limit:.3g} {unit} over{times}"
    return row


def torch_profile_top(fn, rows: int = 15) -> list[dict]:
    """Run ``fn()`` under torch.profiler; the top ops by self CPU time (ms, % of total)."""
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        fn()
    events = [e for e in prof.key_averages() if e.self_cpu_time_total > 0]
    total = sum(e.self_cpu_time_total for e in events) or 1.0
    events.sort(key=lambda e: e.self_cpu_time_total, reverse=True)
    return [
        {
            "op": e.key,
            "calls": int(e.count),
            "self_cpu_ms": round(e.self_cpu_time_total / 1e3, 2),
            "self_cpu_pct": round(100.0 * e.self_cpu_time_total / total, 1),
        }
        for e in events[:rows]
    ]


#: Fallbacks when a shipped model is not installed yet: the lead's training runs.
RUN_FALLBACKS = {"cinecam-300": "runs/cpu300", "cinecam-60": "runs/cpu60"}
#: Configs of untrained stand-ins, by frame count (timing does not need trained weights).
UNTRAINED_CONFIGS = {300: "cpu", 60: "cpu60"}


def load_pipeline(spec: str, frames: int | None = None, device: str = "cpu", cache=None):
    """A CameraPipeline for a benchmark, and a line saying what it is.

    ``spec`` is a shipped model name, a run folder or checkpoint file (a shipped name that is
    not installed falls back to the lead's run folder of the same model), or ``untrained`` /
    ``untrained:CONFIG``: random weights of a named config (default: the shipped config for
    ``frames``), with no text encoder (the caller makes random text tokens). ``cache`` is an
    optional :class:`cinecam.text.cache.EmbeddingCache` for the prompt embeddings.
    """
    from cinecam.errors import InputError
    from cinecam.pipeline import CameraPipeline, resolve_model_path

    if str(spec).startswith("untrained"):
        import numpy as np

        from cinecam.data.representation import Normaliser
        from cinecam.data.synthetic.generator import generate_sequences
        from cinecam.model.config import get_config
        from cinecam.model.denoiser import CameraDenoiser

        name = spec.split(":", 1)[1] if ":" in spec else UNTRAINED_CONFIGS.get(frames or 300)
        if name is None:
            raise InputError(f"no untrained config for {frames} frames; use untrained:CONFIG")
        cfg = get_config(name)
        if frames is not None and cfg.denoiser.frames != frames:
            raise InputError(
                f"config {name} makes {cfg.denoiser.frames}-frame models, not {frames}"
            )
        real = generate_sequences(64, seed=0, frames=cfg.denoiser.frames)
        normaliser = Normaliser.fit(np.asarray(real.local))
        model = CameraDenoiser(cfg.denoiser).to(device)
        pipe = CameraPipeline(model, cfg, normaliser, None, source=f"untrained {name}")
        return pipe, f"untrained weights of config {name!r} (timing only)"
    try:
        path = resolve_model_path(spec)
        note = str(path)
    except InputError:
        fallback = RUN_FALLBACKS.get(str(spec))
        if fallback is None or not (REPO_ROOT / fallback / "checkpoint.safetensors").is_file():
            raise
        path = REPO_ROOT / fallback / "checkpoint.safetensors"
        note = f"{path} (shipped {spec} not installed yet: the lead's training run)"
    pipe = CameraPipeline.from_pretrained(path, device=device, cache=cache)
    if frames is not None and pipe.frames != frames:
        raise InputError(f"model {spec} makes {pipe.frames}-frame shots, not {frames}")
    return pipe, note


def run_measured(cmd: list[str], env: dict | None = None, cwd: str | None = None) -> dict:
    """Run ``cmd`` in a new process; its wall time, peak RSS and exit status.

    Peak RSS comes from ``/usr/bin/time -v`` when present, else from
    ``getrusage(RUSAGE_CHILDREN)`` (the largest child so far: an upper bound).

    Returns:
        {"wall_s", "peak_rss_mib", "rss_source", "rc", "stdout", "stderr"} (outputs' last 2000
        characters).
    """
    import subprocess

    timer = Path("/usr/bin/time")
    use_time = timer.is_file() and os.access(timer, os.X_OK)
    full = [str(timer), "-v", *cmd] if use_time else list(cmd)
    t0 = time.perf_counter()
    proc = subprocess.run(full, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    stderr = proc.stderr
    peak = None
    if use_time:
        marker = "Maximum resident set size (kbytes):"
        lines = stderr.splitlines()
        for i, line in enumerate(lines):
            if marker in line:
                peak = int(line.split(":")[-1]) / 1024.0
                # keep the command's own stderr, drop the report of /usr/bin/time
                start = next((j for j in range(i, -1, -1) if "Command being timed" in lines[j]), i)
                stderr = "\n".join(lines[:start])
                break
    if peak is None:
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return {
        "wall_s": wall,
        "peak_rss_mib": round(peak, 1),
        "rss_source": "/usr/bin/time -v" if use_time else "getrusage(RUSAGE_CHILDREN) max",
        "rc": proc.returncode,
        "stdout": proc.stdout[-2000:],
        "stderr": stderr[-2000:],
    }


def cinecam_command() -> list[str]:
    """How to start ``cinecam`` in a new process: the console script beside this Python."""
    script = Path(sys.executable).with_name("cinecam")
    if script.is_file():
        return [str(script)]
    return [sys.executable, "-m", "cinecam.cli"]


def busy_warning() -> str | None:
    """A warning when other work loads the CPUs (the 1-minute load exceeds the core count)."""
    load, cpus = os.getloadavg()[0], os.cpu_count() or 1
    if load <= cpus:
        return None
    return (
        f"the machine was busy (1-minute load {load:.1f} on {cpus} CPUs): timings are not "
        "representative; rerun on an idle machine"
    )


def run_cli(main, argv: list[str] | None = None) -> int:
    """A benchmark's entry point: ``main(argv)``, with bad input (a malformed flag, a missing
    dataset or model: :class:`cinecam.errors.InputError`) printed as one line on stderr and exit
    code 2, as the ``cinecam`` command does, instead of a traceback."""
    from cinecam.errors import InputError

    try:
        return main() if argv is None else main(argv)
    except InputError as exc:
        prog = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "benchmark"
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2

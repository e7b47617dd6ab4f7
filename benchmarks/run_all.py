"""Run every benchmark, one new process each, and write the README's table of figures.

    python -m benchmarks.run_all                      # everything, on this CPU (about an hour)
    python -m benchmarks.run_all --device cuda        # sampling and training on the GPU too
    python -m benchmarks.run_all --only sampling coldstart
    python -m benchmarks.run_all --quick --model-60 RUN   # seconds: tiny settings (smoke run)
    python -m benchmarks.run_all --table-only         # the table again from the files there now

Writes ``benchmarks/results/<name>.json`` per benchmark (``sampling_cuda.json`` and
``training_cuda.json`` for a GPU), ``summary.json`` (every target, met or missed by how much)
and ``README_table.md`` for the README. Benchmarks run in sequence, so they do not compete for
the CPU; each records the machine, date and command. No figure is asserted.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402

from benchmarks.common import RESULTS_DIR, header, machine_info, write_result  # noqa: E402

HERE = Path(__file__).resolve().parent
BENCHMARKS = ("data", "training", "sampling", "quality", "coldstart")
FILES = {
    "data": "data.json",
    "training": "training.json",
    "sampling": "sampling.json",
    "quality": "quality_steps.json",
    "coldstart": "coldstart.json",
}
SCRIPTS = {
    "data": "bench_data.py",
    "training": "bench_training.py",
    "sampling": "bench_sampling.py",
    "quality": "bench_quality_steps.py",
    "coldstart": "bench_memory_coldstart.py",
}
ON_DEVICE = ("training", "sampling")  # the benchmarks that run on a GPU with --device cuda


def result_name(name: str, device: str) -> str:
    """File name of a benchmark's result; GPU runs of sampling / training get a suffix."""
    base = FILES[name]
    if name in ON_DEVICE and device != "cpu":
        return base.replace(".json", f"_{device.split(':')[0]}.json")
    return base


def bench_args(name: str, args, out: Path) -> list[str]:
    """Command-line arguments of one benchmark (full or ``--quick``)."""
    device = ["--device", args.device] if name in ON_DEVICE else []
    uses_threads = name in ("training", "sampling", "quality")
    threads = ["--threads", str(args.threads)] if args.threads and uses_threads else []
    models = {
        "sampling": ["--model-300", args.model_300, "--model-60", args.model_60],
        "quality": ["--model", args.model_60],
        "coldstart": ["--model", args.model_300] if args.model_300 != "cinecam-300" else [],
        "training": [],
        "data": [],
    }[name]
    quick = {
        "data": ["--sequences", "200", "--frames", "60", "--workers", "1"],
        "training": ["--config", "tiny", "--steps", "20", "--sequences", "64", "--runs"],
        "sampling": (
            "--frames 60 --batches 1 2 --steps 10 2 --budget-s 0.3 --repeats 1 "
            "--reference-full-batch 0"
        ).split(),
        "quality": "--steps 4 2 --n 16 --reference-size 32 --replications 1".split(),
        "coldstart": ["--runs", "1"],
    }[name]
    if args.quick and name == "sampling":
        models = ["--model-60", args.model_60]
    if args.quick and name == "coldstart":
        models = ["--model", args.model_60]
    return [*(quick if args.quick else []), *device, *threads, *models, "--out", str(out)]


def stamp_data_result(path: Path, command: list[str]) -> None:
    """bench_data.py records no date / torch / device: add the common header to its file."""
    if not path.is_file():
        return
    result = json.loads(path.read_text())
    result.setdefault("date", header("", []).get("date"))
    result["command"] = " ".join(command)
    result["machine"] = {**machine_info("cpu"), **result.get("machine", {})}
    write_result(path, result)


def _machine_line(r: dict) -> str:
    m = r.get("machine", {})
    return (
        f"{m.get('device_name', m.get('cpu_model', '?'))} ({m.get('device', 'cpu')}), "
        f"{m.get('cpu_count', '?')} CPUs, {m.get('torch_threads', '?')} torch threads, "
        f"torch {m.get('torch', '?')}, {r.get('date', '?')}"
    )


def _load(results: Path, name: str) -> dict | None:
    path = results / name
    return json.loads(path.read_text()) if path.is_file() else None


def build_table(results: Path) -> tuple[str, list[dict]]:
    """README markdown from the result files present in ``results``, and every target row."""
    lines = ["## Benchmarks", ""]
    targets: list[dict] = []
    sampling = sorted(results.glob("sampling*.json"))
    for path in sampling:
        r = json.loads(path.read_text())
        lines += [
            f"**Sampling** (`{path.name}`; {_machine_line(r)}). Seconds per batch (shots/s); "
            f"`*` = timed over part of the steps and extrapolated. Reference: the paper's "
            "configuration (4-layer transformer, one token per frame, 1000-step DDPM, two "
            "guidance passes per step).",
            "",
            r.get("markdown", ""),
            "",
        ]
        targets += [dict(t, source=path.name) for t in r.get("targets", [])]
    q = _load(results, "quality_steps.json")
    if q:
        lines += [
            f"**Quality against steps** (`quality_steps.json`; {q.get('model')}; "
            f"{_machine_line(q)}). R-Prec and FID: script-to-camera; KF dist: near-style "
            "keyframes; same prompts and seeds for every step count.",
            "",
            q.get("markdown", ""),
            "",
        ]
        targets += [dict(t, source="quality_steps.json") for t in q.get("targets", [])]
    rows = []
    for path in sorted(results.glob("training*.json")):
        t = json.loads(path.read_text())
        tr = t.get("training", {})
        rows.append(
            f"| training, config {t.get('config')} ({t.get('machine', {}).get('device')}) | "
            f"{tr.get('sequences_per_s')} sequences/s, peak RSS {tr.get('peak_rss_mib', 0):.0f} MiB |"
        )
        for run, s in t.get("runs", {}).items():
            if "train_seconds" in s:
                rows.append(
                    f"| time to train `{run}` ({s.get('logged_steps')} steps) | "
                    f"{s['train_seconds'] / 3600:.2f} h |"
                )
    d = _load(results, "data.json")
    if d:
        for run in d.get("runs", []):
            rows.append(
                f"| data: {run['sequences']} sequences x {run['frames_total'] // max(1, run['sequences'])} "
                f"frames, {run['workers']} worker(s) | {run['generate_s']} s |"
            )
    c = _load(results, "coldstart.json")
    if c:
        rows.append(
            f"| cold `cinecam generate` (median of {len(c.get('runs', []))}) | "
            f"{c['wall_s_median']:.2f} s, peak RSS {c['peak_rss_mib']:.0f} MiB |"
        )
        targets += [dict(t, source="coldstart.json") for t in c.get("targets", [])]
    if rows:
        lines += ["**Cost**", "", "| what | figure |", "|---|---|", *rows, ""]
    if targets:
        lines += ["**Targets**", "", "| figure | measured | target | met |", "|---|---|---|---|"]
        for t in targets:
            value = "-" if t["value"] is None else f"{t['value']:.3g} {t['unit']}"
            met = {True: "yes", False: f"no: {t.get('missed_by', '')}", None: "not measured"}
            lines.append(
                f"| {t['figure']} | {value} | {t['target']} {t['unit']} | {met[t['met']]} |"
            )
        lines.append("")
    return "\n".join(lines), targets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", choices=BENCHMARKS, default=None)
    parser.add_argument("--skip", nargs="+", choices=BENCHMARKS, default=[])
    parser.add_argument("--device", default="cpu", help="cpu or cuda (sampling, training)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads for all")
    parser.add_argument("--model-300", default="cinecam-300")
    parser.add_argument("--model-60", default="cinecam-60")
    parser.add_argument("--quick", action="store_true", help="tiny settings (a smoke run)")
    parser.add_argument("--results", default=str(RESULTS_DIR), help="folder of the result files")
    parser.add_argument(
        "--table-only",
        action="store_true",
        help="run nothing: write README_table.md and summary.json again from the result files "
        "in --results (after a benchmark was rerun on its own, with its own --out)",
    )
    args = parser.parse_args(argv)
    results = Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    names = [] if args.table_only else [n for n in (args.only or BENCHMARKS) if n not in args.skip]
    status = {}
    for name in names:
        out = results / result_name(name, args.device)
        cmd = [sys.executable, str(HERE / SCRIPTS[name]), *bench_args(name, args, out)]
        print(f"== {name}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd)
        status[name] = {
            "rc": proc.returncode,
            "seconds": round(time.perf_counter() - t0, 1),
            "file": out.name,
        }
        if name == "data" and proc.returncode == 0:
            stamp_data_result(out, ["python", f"benchmarks/{SCRIPTS[name]}", *cmd[2:]])
        if proc.returncode != 0:
            print(f"== {name} failed (exit {proc.returncode})", file=sys.stderr, flush=True)
    table, targets = build_table(results)
    from cinecam.atomic import atomic_write_text

    atomic_write_text(results / "README_table.md", table + "\n")
    summary = header("all benchmarks", argv, args.device, __file__)
    summary.update({"quick": args.quick, "benchmarks": status, "targets": targets})
    if args.table_only:  # the runs themselves: each result file's own date, machine and command
        summary["table_only"] = True
    write_result(results / "summary.json", summary)
    print(table)
    print(f"wrote {results / 'README_table.md'} and {results / 'summary.json'}")
    return 1 if any(s["rc"] != 0 for s in status.values()) else 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

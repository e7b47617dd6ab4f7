"""Cold start and memory of ``cinecam generate``: the README's first command from a new process.

Runs ``cinecam generate "<the README's prompt>" -o shot.json`` ``--runs`` times, each in a new
process with a fresh embedding cache, and records the wall time from process start to exit
(the output file is checked to exist) and the peak RSS (``/usr/bin/time -v``). The OS page
cache is warm after the first run, as it is for a user's second command; the first run's time
is kept apart.

Where the time goes: ``python -X importtime`` of the same command (the slowest top-level
imports), and, when a target is missed or with ``--profile``, a cProfile of one run (the
functions with the most cumulative time).

    python benchmarks/bench_memory_coldstart.py [--runs 5] [--model cinecam-300]

Prints the figures and writes ``benchmarks/results/coldstart.json``. No figure is asserted.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402

from benchmarks.common import (  # noqa: E402
    REPO_ROOT,
    RESULTS_DIR,
    busy_warning,
    cinecam_command,
    header,
    run_measured,
    target,
    write_result,
)

FALLBACK_PROMPT = (
    "The camera pushes in from a long shot to a close-up. Low angle. "
    "The character is on the left of the frame."
)
WALL_TARGET_S = 5.0
RSS_TARGET_MIB = 1.5e9 / 2**20  # 1.5 GB


def readme_prompt(readme: Path = REPO_ROOT / "README.md") -> tuple[str, str]:
    """The prompt of the README's first ``cinecam generate "..." -o FILE`` and where it came from."""
    if readme.is_file():
        m = re.search(r'cinecam generate "([^"]+)"', readme.read_text(encoding="utf-8"))
        if m:
            return m.group(1), f"{readme.name}: first `cinecam generate` command"
    return FALLBACK_PROMPT, "built-in prompt (no `cinecam generate` command found in README.md)"


def default_model_args() -> tuple[list[str], str]:
    """``--model`` flags for the README command: none if the shipped default is installed."""
    from cinecam.errors import InputError
    from cinecam.pipeline import resolve_model_path

    try:
        return [], str(resolve_model_path(None))
    except InputError:
        run = REPO_ROOT / "runs" / "cpu300"
        if (run / "checkpoint.safetensors").is_file():
            return ["--model", str(run)], f"{run} (shipped default not installed yet)"
        raise


def import_profile(cmd: list[str], env: dict, rows: int = 12) -> dict:
    """``python -X importtime`` of ``cmd``: the slowest top-level imports (cumulative ms)."""
    full = [sys.executable, "-X", "importtime", *cmd]
    proc = subprocess.run(full, env=env, capture_output=True, text=True)
    entries = []
    for line in proc.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)", line)
        if m:
            entries.append((int(m.group(2)), len(m.group(3)), m.group(4)))
    top = sorted((e for e in entries if e[1] <= 1), reverse=True)[:rows]
    total = sum(e[0] for e in entries if e[1] <= 1)
    return {
        "top_level_imports_ms": [
            {"module": n, "cumulative_ms": round(c / 1e3, 1)} for c, _, n in top
        ],
        "all_top_level_imports_ms": round(total / 1e3, 1),
    }


#: Phases of ``cinecam generate``, as (file name, function) in the profile.
PHASES = {
    "whole command (cli main)": ("cli.py", "main"),
    "load model + text encoder (from_pretrained)": ("pipeline.py", "from_pretrained"),
    "of which text encoder (get_encoder)": ("base.py", "get_encoder"),
    "embed prompt + sample (pipeline __call__)": ("pipeline.py", "__call__"),
    "write the file (write_outputs)": ("generate.py", "write_outputs"),
}


def cprofile_top(cmd: list[str], env: dict, rows: int = 25) -> dict:
    """cProfile of one run of ``cmd`` (a ``python -m ...`` command): the phases' cumulative
    seconds and the top functions by cumulative time."""
    import pstats

    with tempfile.TemporaryDirectory() as tmp:
        prof = Path(tmp) / "cold.prof"
        subprocess.run(
            [sys.executable, "-m", "cProfile", "-o", str(prof), *cmd],
            env=env,
            capture_output=True,
            text=True,
        )
        if not prof.is_file():
            return {}
        stats = pstats.Stats(str(prof))
        phases = {}
        for label, (file, func) in PHASES.items():
            hits = [
                v[3] for k, v in stats.stats.items() if Path(k[0]).name == file and k[2] == func
            ]
            if hits:
                phases[label] = round(max(hits), 3)
        # import machinery and the interpreter's entry frames wrap everything: leave them out
        items = [
            kv
            for kv in stats.stats.items()
            if not kv[0][0].startswith(("<", "~")) and "runpy" not in kv[0][0]
        ]
        items = sorted(items, key=lambda kv: kv[1][3], reverse=True)[:rows]
    top = [
        {
            "function": f"{Path(file).name}:{line}({name})",
            "cumulative_s": round(ct, 3),
            "own_s": round(tt, 3),
            "calls": nc,
        }
        for (file, line, name), (_, nc, tt, ct, _) in items
    ]
    return {"phases_s": phases, "top_functions": top}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="cold runs (median reported)")
    parser.add_argument("--model", default=None, help="default: the README's (shipped default)")
    parser.add_argument("--profile", action="store_true", help="cProfile even if targets are met")
    parser.add_argument("--no-import-profile", action="store_true", help="skip -X importtime")
    parser.add_argument("--out", default=str(RESULTS_DIR / "coldstart.json"))
    args = parser.parse_args(argv)

    prompt, prompt_source = readme_prompt()
    if args.model is None:
        model_args, model_note = default_model_args()
    else:
        model_args, model_note = ["--model", args.model], args.model
    result = header("cold start and memory of cinecam generate", argv, "cpu", __file__)
    runs = []
    with tempfile.TemporaryDirectory(prefix="cinecam-bench-cold-") as tmp:
        env = dict(os.environ, CUDA_VISIBLE_DEVICES="")

        def command(i: int) -> tuple[list[str], Path]:
            shot = Path(tmp) / f"shot-{i}.json"
            return ["generate", prompt, "-o", str(shot), *model_args], shot

        for i in range(args.runs):
            run_env = dict(env, CINECAM_CACHE=str(Path(tmp) / f"cache-{i}"))
            sub, shot = command(i)
            r = run_measured(cinecam_command() + sub, env=run_env)
            if r["rc"] != 0 or not shot.is_file():
                print(r["stderr"], file=sys.stderr)
                raise SystemExit(f"cinecam generate failed (exit {r['rc']})")
            runs.append({"wall_s": round(r["wall_s"], 3), "peak_rss_mib": r["peak_rss_mib"]})
            print(f"run {i + 1}: {r['wall_s']:.2f} s, peak RSS {r['peak_rss_mib']:.0f} MiB")
        rss_source = r["rss_source"]
        sub, _ = command(args.runs)
        imports = None
        if not args.no_import_profile:
            imports = import_profile(["-m", "cinecam.cli", *sub], dict(env, CINECAM_CACHE=tmp))
        walls = [x["wall_s"] for x in runs]
        median = statistics.median(walls)
        peak = max(x["peak_rss_mib"] for x in runs)
        targets = [
            target(
                "cold `cinecam generate` wall time (median)", median, WALL_TARGET_S, "lower", "s"
            ),
            target(
                "peak RSS of `cinecam generate`", peak, round(RSS_TARGET_MIB, 1), "lower", "MiB"
            ),
        ]
        profile = None
        if args.profile or any(t["met"] is False for t in targets):
            sub, _ = command(args.runs + 1)
            profile = cprofile_top(["-m", "cinecam.cli", *sub], dict(env, CINECAM_CACHE=tmp))
    result.update(
        {
            "command_timed": "cinecam generate "
            + repr(prompt)
            + " -o shot.json "
            + " ".join(model_args),
            "prompt_source": prompt_source,
            "model": model_note,
            "runs": runs,
            "wall_s_median": round(median, 3),
            "wall_s_first": walls[0],
            "wall_s_min": min(walls),
            "peak_rss_mib": peak,
            "rss_source": rss_source,
            "targets": targets,
            "import_profile": imports,
            "cprofile_top": profile,
        }
    )
    print(f"median {median:.2f} s (first {walls[0]:.2f} s), peak RSS {peak:.0f} MiB")
    for t in targets:
        print(
            f"target: {t['figure']}: {t['value']} (target {t['target']} {t['unit']}), met={t['met']}"
        )
    if profile:
        print("where the time goes (cProfile, s): " + json.dumps(profile["phases_s"]))
    if imports:
        slowest = imports["top_level_imports_ms"][:6]
        print(
            "slowest imports: "
            + ", ".join(f"{e['module']} {e['cumulative_ms']:.0f} ms" for e in slowest)
        )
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

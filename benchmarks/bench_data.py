"""Benchmark: generate the paper-scale synthetic set (25,000 x 300 frames) in each grammar (film,
the default, and the paper's) and load it back.

    python benchmarks/bench_data.py [--grammar film paper] [--workers 1 2] [--sequences 25000]
        [--out benchmarks/results/data.json]

Prints the figures and writes them to benchmarks/results/data.json (no pass/fail threshold; the
issue's target is <= 60 s on the 2-core development machine).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from cinecam.atomic import atomic_write_text
from cinecam.data.dataset import load_dataset, sentence_vocabulary
from cinecam.data.synthetic.generator import PRESETS, write_dataset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sequences", type=int, default=PRESETS["paper"])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument(
        "--grammar", nargs="+", default=["film", "paper"], choices=["film", "paper"]
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "data.json"))
    args = parser.parse_args()

    runs = []
    for grammar, workers in ((g, w) for g in args.grammar for w in args.workers):
        with tempfile.TemporaryDirectory(prefix="cinecam-bench-data-") as tmp:
            folder = Path(tmp) / "set"
            start = time.perf_counter()
            info = write_dataset(
                folder, args.sequences, args.seed, args.frames, workers, grammar=grammar
            )
            gen_s = time.perf_counter() - start
            start = time.perf_counter()
            ds = load_dataset(folder)
            load_s = time.perf_counter() - start
            size = sum(p.stat().st_size for p in folder.iterdir())
            run = {
                "grammar": grammar,
                "workers": workers,
                "generate_s": round(gen_s, 2),
                "load_s": round(load_s, 2),
                "sequences": info["count"],
                "frames_total": info["count"] * info["frames"],
                "motion_frames": int(ds.length.sum()),
                "sentences": info["sentences"],
                "distinct_sentences": len(sentence_vocabulary(ds)),
                "disk_mb": round(size / 2**20, 1),
            }
            runs.append(run)
            print(json.dumps(run))
    result = {
        "benchmark": "synthetic dataset generation (paper preset: 25,000 sequences)",
        "command": "python benchmarks/bench_data.py",
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
        },
        "target_s": 60,
        "runs": runs,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

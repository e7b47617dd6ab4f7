"""Movement-only prompts: does each model do the movement it is asked for?

    python benchmarks/bench_movement_prompts.py --models cinecam-60 cinecam-300 --guidance 1.5 2 3

For each of the six movement classes, one plain prompt ("The camera pushes in.", ...), 32
samples at 10 DPM-Solver++ steps, classified by the shipped movement classifier. Prints the
confusion rows and writes benchmarks/results/movement_prompts.json. This is the check that chose
the default model.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

PROMPTS = (
    "The camera stays still.",
    "The camera pushes in.",
    "The camera pulls back.",
    "The camera pans.",
    "The camera booms up.",
    "The camera orbits around the character.",
)


def main(argv: list[str] | None = None) -> int:
    from cinecam.atomic import atomic_write_text
    from cinecam.eval.classifier import load_classifier, predict
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60", "cinecam-300"])
    ap.add_argument("--guidance", nargs="+", type=float, default=[2.0])
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="benchmarks/results/movement_prompts.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    clf = load_classifier()
    results = {}
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        for w in args.guidance:
            rows = []
            for p in PROMPTS:
                cond = pipe.conditioning([[p]] * args.samples)
                gen = torch.Generator().manual_seed(0)
                local = pipe.sample_local(cond, 10, "dpmpp", w, generator=gen).local
                rows.append(np.bincount(predict(clf, local), minlength=6).tolist())
            correct = sum(r[i] for i, r in enumerate(rows))
            results[f"{name}@w={w:g}"] = {
                "correct": correct,
                "total": args.samples * 6,
                "rows": rows,
            }
            print(
                f"{name} w={w:g}: {correct}/{args.samples * 6} correct; rows (prompt x predicted class) {rows}"
            )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(
        args.out, json.dumps({"prompts": PROMPTS, "results": results}, indent=1) + "\n"
    )
    return 0


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

"""Where the shipped push-in prompts start: the counts behind the push-in test.

    python benchmarks/bench_push_in_start.py --models cinecam-300 runs/stage13/cinecam-300.safetensors

``tests/pipeline/test_shipped_model.py::test_cinecam_300_push_in_starts_on_the_named_framing``
samples "The camera pushes in from a long shot to a close-up." and "The camera pushes in. The
camera moves from a medium shot to a close-up." 32 times each, as users get them (the model's
defaults, ``torch.Generator().manual_seed(1)``), and bounds how many first frames lie in the
named start band. This prints and records those counts per model, the ones farther than the
band and the median first distance, so the bound's history can be rerun.

Writes benchmarks/results/push_in_start.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, write_result  # noqa: E402

#: (prompt, named start band) of the test.
PROMPTS = (
    ("The camera pushes in from a long shot to a close-up.", "long"),
    ("The camera pushes in. The camera moves from a medium shot to a close-up.", "medium"),
)


def first_distances(pipe, prompt: str, k: int, seed: int) -> np.ndarray:
    """(k,) first-frame camera distances of ``k`` samples of ``prompt`` at the defaults."""
    trajs = pipe(prompt, num_samples=k, generator=torch.Generator().manual_seed(seed))
    return np.array([np.linalg.norm(t.local[0, :3]) for t in trajs])


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.synthetic.properties import SCALES
    from cinecam.pipeline import CameraPipeline

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-300"])
    ap.add_argument("--k", type=int, default=32)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/push_in_start.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    result = header("push-in start bands", argv if argv is not None else sys.argv[1:])
    result.update({"k": args.k, "seed": args.seed, "models": {}})
    for model in args.models:
        pipe = CameraPipeline.from_pretrained(model)
        rows = []
        for prompt, band in PROMPTS:
            lo, hi = SCALES[band]
            d = first_distances(pipe, prompt, args.k, args.seed)
            row = {
                "prompt": prompt,
                "band": band,
                "in_band": int(np.sum((d >= lo) & (d <= hi))),
                "farther": int(np.sum(d > hi)),
                "median_first_distance": float(np.median(d)),
            }
            rows.append(row)
            print(
                f"{model:45s} {band:7s} in band {row['in_band']:3d} / {args.k}  farther "
                f"{row['farther']:3d}  median {row['median_first_distance']:.2f}"
            )
        result["models"][model] = rows
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

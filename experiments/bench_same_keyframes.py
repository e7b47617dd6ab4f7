"""Same keyframes, other text, split into its halves: who wins, the keyframes or the text?

    python benchmarks/bench_same_keyframes.py --model cinecam-60 --data data/eval60 --pairs 300

The evaluator's ``same_keyframes_other_text`` protocol pairs real sequences of two movements
whose keyframes are closest (``closest_keyframe_pairs``) and generates both prompts with the
first member's keyframes. Its R-Prec mixes two different questions, which this benchmark
separates, at each guidance scale in ``--guidance``:

- **own**: the first prompt with its own keyframes (near-style);
- **borrowed**: the second prompt with the first member's keyframes: right if the sample is
  classified as the second prompt's movement, **keyframes' movement** if it is classified as
  the first member's instead;
- **ceiling**: the second member's real sequence moved onto the borrowed keyframes
  (``onto_keyframes``), i.e. a camera that does exactly what the text says and meets them.

One sample per prompt at 10 DPM-Solver++ steps; writes benchmarks/results/same_keyframes.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, write_result  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from cinecam.commands.evaluate import pipeline_generate_fn
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.classifier import labels_from_meta, load_classifier, predict
    from cinecam.eval.protocols import closest_keyframe_pairs, onto_keyframes

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60", help="held-out set (cinecam data generate)")
    ap.add_argument("--pairs", type=int, default=300)
    ap.add_argument("--guidance", type=float, nargs="+", default=[2.0, 4.0, 8.0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/same_keyframes.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(max(1, args.threads))
    result = header("same_keyframes", argv if argv is not None else sys.argv[1:])
    real = load_dataset(args.data)
    classifier = load_classifier(None)
    labels = labels_from_meta(real.meta)
    pairs = closest_keyframe_pairs(real.local, labels, args.pairs, np.random.default_rng(args.seed))
    a, b = pairs[:, 0], pairs[:, 1]
    start, end = real.local[a, 0], real.local[a, -1]
    sentences = [m["sentences"] for m in real.meta]
    ceiling = predict(classifier, onto_keyframes(real.local[b], start, end))
    gap = np.linalg.norm(
        np.concatenate([start - real.local[b, 0], end - real.local[b, -1]], axis=1), axis=1
    )
    result.update(
        model=args.model,
        pairs=int(len(pairs)),
        keyframe_gap_median=float(np.median(gap)),
        ceiling_borrowed=100.0 * float(np.mean(ceiling == labels[b])),
        rows=[],
    )
    print(f"{len(pairs)} pairs; keyframe gap (10 numbers) median {np.median(gap):.3f}")
    print(
        f"ceiling (real second sequence moved onto the keyframes): {result['ceiling_borrowed']:.1f}%"
    )
    print("| guidance | own % | borrowed % | borrowed: keyframes' movement % |")
    print("|---|---|---|---|")
    gen = pipeline_generate_fn(args.model, "cpu", None, "condition")
    for w in args.guidance:
        own = predict(classifier, gen([sentences[i] for i in a], start, end, args.seed + 1, w))
        other = predict(classifier, gen([sentences[i] for i in b], start, end, args.seed + 2, w))
        row = {
            "guidance": w,
            "own": 100.0 * float(np.mean(own == labels[a])),
            "borrowed": 100.0 * float(np.mean(other == labels[b])),
            "borrowed_as_keyframes_movement": 100.0 * float(np.mean(other == labels[a])),
        }
        result["rows"].append(row)
        print(
            f"| {w:g} | {row['own']:.1f} | {row['borrowed']:.1f} | "
            f"{row['borrowed_as_keyframes_movement']:.1f} |"
        )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

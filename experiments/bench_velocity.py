"""Velocity words: does a generated move take as long as asked, and does it then hold still?

    python benchmarks/bench_velocity.py --models cinecam-60 --data data/eval60 --n 600

The evaluator's velocity accuracy (:func:`cinecam.data.motion.motion_length`, tolerance 1%
of the camera distance) fails a shot in two different ways, which this benchmark separates:

- **timing**: the frame by which the camera is within 5% of its rest pose (relative to its
  largest deviation), divided by the shot's true motion length, per velocity word. The real
  shots give about 0.95; a model that ignores "fast" / "slow" gives the same ratio's spread.
- **settling**: after the true motion length (+2 frames), the largest deviation from the rest
  pose, as the evaluator measures it (position change relative to the rest distance, or screen
  change). The real shots are exactly still (0); above the 1% tolerance the evaluator reads
  the shot as moving until its end.

Prompts are the held-out set's full descriptions (the first ``--n`` with a velocity label),
one sample each at 10 DPM-Solver++ steps and the model's guidance. Prints a table and writes
benchmarks/results/velocity.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

VELOCITY_WORDS = ("fast", "normal", "slow")


def deviation(local: np.ndarray) -> np.ndarray:
    """(N, F) deviation from the rest pose, the evaluator's measure (``rest_deviation``)."""
    from cinecam.data.motion import rest_deviation

    return rest_deviation(local)


def arrival_frame(dev: np.ndarray, share: float = 0.05) -> np.ndarray:
    """(N,) first frame from which the deviation stays within ``share`` of its maximum."""
    above = dev > share * dev.max(axis=1, keepdims=True)
    f = dev.shape[1]
    last = f - 1 - np.argmax(above[:, ::-1], axis=1)
    return np.where(above.any(axis=1), last + 1, 0)


def settle_stats(local: np.ndarray, length: np.ndarray) -> np.ndarray:
    """(N,) largest deviation after frame ``length + 2`` (NaN when no frames are left)."""
    dev = deviation(local)
    out = np.full(len(local), np.nan)
    for i, n in enumerate(length):
        if n + 2 < dev.shape[1] - 5:  # leave the rest-pose window out
            out[i] = dev[i, n + 2 : -5].max()
    return out


def summarise(local: np.ndarray, length: np.ndarray, words: list[str], frames: int) -> dict:
    from cinecam.data.synthetic import properties as P
    from cinecam.data.motion import motion_length

    got = P.classify_velocity(motion_length(local), frames=frames)
    ratio = arrival_frame(deviation(local)) / np.maximum(length, 1)
    settle = settle_stats(local, length)
    rows = {}
    for w in VELOCITY_WORDS:
        m = np.array([x == w for x in words])
        if not m.any():
            continue
        s = settle[m][np.isfinite(settle[m])]
        rows[w] = {
            "n": int(m.sum()),
            "accuracy": 100.0 * float(np.mean([g == w for g in np.asarray(got, object)[m]])),
            "arrival_over_length_median": float(np.median(ratio[m])),
            "arrival_over_length_iqr": [float(q) for q in np.percentile(ratio[m], [25, 75])],
            "settle_median": float(np.median(s)) if len(s) else None,
            "settle_p90": float(np.percentile(s, 90)) if len(s) else None,
            "settle_within_tol": 100.0 * float(np.mean(s <= 0.01)) if len(s) else None,
        }
    return rows


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60"])
    ap.add_argument("--data", default="data/eval60", help="held-out set (cinecam data generate)")
    ap.add_argument("--n", type=int, default=600)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/velocity.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    idx = [i for i, m in enumerate(ds.meta) if m.get("velocity")][: args.n]
    words = [ds.meta[i]["velocity"] for i in idx]
    length = ds.length[idx].astype(np.int64)
    result = header("velocity", argv if argv is not None else sys.argv[1:])
    result.update({"data": args.data, "n": len(idx), "models": {}})
    result["real"] = summarise(ds.local[idx].astype(np.float64), length, words, ds.frames)
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        if pipe.frames != ds.frames:
            raise SystemExit(f"{name}: a {pipe.frames}-frame model, the data has {ds.frames}")
        local = sample_descriptions(pipe, [ds.meta[i]["sentences"] for i in idx], args.batch)
        result["models"][name] = summarise(local, length, words, ds.frames)
    print("set            word    n   acc%  arrival/length (IQR)     settle median  p90   <=1%")
    for name, rows in [("real", result["real"]), *result["models"].items()]:
        for w, r in rows.items():
            lo, hi = r["arrival_over_length_iqr"]
            print(
                f"{name:14s} {w:7s}{r['n']:4d} {r['accuracy']:6.1f}  {r['arrival_over_length_median']:5.2f}"
                f" ({lo:.2f}-{hi:.2f})      {r['settle_median'] or 0:7.3f} {r['settle_p90'] or 0:6.3f}"
                f" {r['settle_within_tol'] or 0:5.1f}"
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

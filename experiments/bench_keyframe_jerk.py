"""Keyframed jerk: where in the shot, and in which samples, the camera's jerk sits.

    python benchmarks/bench_keyframe_jerk.py --models cinecam-300 cinecam-60 --n 1000

The evaluator's far-to-style jerk is well above the bent real shots' at 300 frames
(``eval/cinecam-300-keyframes.md``: 10.1 / 7.9 against 6.4 / 5.8), while the same model with no
keyframes is near the real shots'. This benchmark says where that excess lies. For each model,
``--n`` random held-out shots (``data/eval300`` for 300-frame models, ``data/eval60`` for
60-frame ones; ``--seed`` draws them) are sampled with the evaluator's generator
(:func:`cinecam.commands.evaluate.pipeline_generate_fn`: its sampler, steps, guidance, seam
filter and keyframe projection) under three settings, on the same draws:

- **none**: the full description, no keyframes (script-to-camera);
- **near**: its own first and last frames (near-style);
- **far**: another shot's first and last frames (far-to-style), with the real shot moved onto
  them (:func:`cinecam.eval.protocols.onto_keyframes`, the evaluator's bent reference) and the
  real shots themselves as references.

Reported per setting: the evaluator's jerk (:func:`cinecam.eval.metrics.jerk`, first-frame
distances / s^3); the median of the samples' own jerks; the share of the total carried by the
worst 5% of samples; and the mean jerk magnitude by region of the shot: the first and last
T/20 frames (the snap's fade), the rest of the keyframe projection's window (T/5), and the
middle. The third difference ``x[n..n+3]`` is counted in the region of frame ``n + 1``, its
centre rounded down.

Writes benchmarks/results/keyframe_jerk.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.bench_seams import jerk_by_frame  # noqa: E402
from benchmarks.common import header, write_result  # noqa: E402

DATA = {300: "data/eval300", 60: "data/eval60"}
WORST = 0.05  # the share of samples whose part of the total jerk is reported


def regions(frames: int) -> dict[str, tuple[int, int]]:
    """Frame ranges ``[a, b)`` of the shot's regions (see the module doc)."""
    fade, window = max(1, frames // 20), max(1, frames // 5)
    return {
        "start_fade": (0, fade),
        "start_window": (fade, window),
        "middle": (window, frames - window),
        "end_window": (frames - window, frames - fade),
        "end_fade": (frames - fade, frames),
    }


def summary(local: np.ndarray, fps: float) -> dict:
    """Jerk of (N, F, 5) local frames: overall, per sample, by region (see the module doc)."""
    from cinecam.eval.metrics import jerk

    j = jerk_by_frame(local, fps)  # (N, F - 3)
    centre = np.arange(j.shape[1]) + 1
    per = j.mean(1)  # each sample's own jerk
    worst = max(1, int(round(WORST * len(per))))
    return {
        "jerk": jerk(local, fps),
        "median_sample": float(np.median(per)),
        "worst_share": float(np.sort(per)[-worst:].sum() / per.sum()),
        "by_region": {
            k: float(j[:, (centre >= a) & (centre < b)].mean())
            for k, (a, b) in regions(local.shape[1]).items()
        },
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.commands.evaluate import pipeline_generate_fn
    from cinecam.data.dataset import load_dataset
    from cinecam.errors import InputError
    from cinecam.eval.protocols import onto_keyframes

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-300", "cinecam-60"])
    ap.add_argument("--data", help="held-out set for every model (default: by model length)")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/keyframe_jerk.json")
    args = ap.parse_args(argv)
    if args.n < 2:
        raise InputError(f"--n must be at least 2 (far-to-style pairs two shots), got {args.n}")
    torch.set_num_threads(args.threads)
    result = header("keyframe jerk", argv if argv is not None else sys.argv[1:])
    result.update({"n": args.n, "seed": args.seed, "worst_fraction": WORST, "models": {}})
    names = list(regions(300))
    print(
        f"{'model':12s} {'setting':13s} {'jerk':>6s} {'median':>7s} {'worst5%':>8s}  "
        + " ".join(f"{k:>12s}" for k in names)
    )
    for name in args.models:
        generate = pipeline_generate_fn(name, batch=256)
        data = args.data or DATA[generate.frames]
        ds = load_dataset(data)
        if ds.frames != generate.frames:
            raise InputError(f"{data} has {ds.frames} frames; {name} makes {generate.frames}")
        fps = float(ds.fps)
        rng = np.random.default_rng(args.seed)
        n = min(args.n, len(ds.meta))
        idx = rng.choice(len(ds.meta), size=n, replace=False)
        other = (idx + rng.integers(1, len(ds.meta), size=n)) % len(ds.meta)  # another shot
        real = ds.local[idx].astype(np.float64)
        ends = ds.local[other].astype(np.float64)
        prompts = [ds.meta[i]["sentences"] for i in idx]
        sets = {
            "real": real,
            "none": generate(prompts, None, None, args.seed + 1, None),
            "near": generate(prompts, real[:, 0], real[:, -1], args.seed + 2, None),
            "far": generate(prompts, ends[:, 0], ends[:, -1], args.seed + 3, None),
            "far_bent_real": onto_keyframes(real, ends[:, 0], ends[:, -1]),
        }
        entry = {"data": data, "frames": int(ds.frames), "fps": fps, "settings": {}}
        for key, local in sets.items():
            row = summary(np.asarray(local, dtype=np.float64), fps)
            entry["settings"][key] = row
            print(
                f"{name:12s} {key:13s} {row['jerk']:6.2f} {row['median_sample']:7.2f} "
                f"{100 * row['worst_share']:7.1f}%  "
                + " ".join(f"{row['by_region'][k]:12.2f}" for k in names)
            )
        entry["settings_info"] = dict(generate.settings)
        result["models"][name] = entry
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

"""Patch seams: where the sampled camera's jerk sits, and what the seam filter does to it.

    python benchmarks/bench_seams.py --models cinecam-300 cinecam-60 --n 200

For each model, the first ``--n`` full descriptions of its held-out set (``data/eval300`` for
300-frame models, ``data/eval60`` for 60-frame ones) are sampled once each (10 DPM-Solver++
steps, the model's guidance, same seeds) with the seam filter off and at the default
(``patch / 5`` frames, :mod:`cinecam.model.seams`). Reported per setting:

- **jerk**: the evaluator's :func:`cinecam.eval.metrics.jerk` (first-frame distances / s^3, at
  the set's frame rate), and the real shots' own;
- **by phase**: the mean jerk magnitude of the third differences ``x[n..n+3]`` grouped by
  ``n mod patch``; the groups whose frames straddle a seam (``n mod patch >= patch - 3``) against
  the others;
- **change**: how far the filter moves the camera, relative to its distance (median, p99,
  max over frames), and at the first and last frames (held: 0).

Writes benchmarks/results/seams.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

DATA = {300: "data/eval300", 60: "data/eval60"}


def jerk_by_frame(local: np.ndarray, fps: float) -> np.ndarray:
    """(N, F - 3) jerk magnitudes, positions in first-frame distances (as ``metrics.jerk``)."""
    pos = local[..., :3] / np.linalg.norm(local[:, :1, :3], axis=-1, keepdims=True)
    return np.linalg.norm(np.diff(pos, n=3, axis=1), axis=-1) * fps**3


def by_phase(j: np.ndarray, patch: int) -> dict:
    phase = np.arange(j.shape[1]) % patch
    seam = phase >= patch - 3  # frames n..n+3 cross a patch boundary
    if patch <= 3:
        seam = np.ones_like(seam)
    return {
        "mean_by_phase": [float(j[:, phase == k].mean()) for k in range(patch)],
        "seam": float(j[:, seam].mean()),
        "inside": float(j[:, ~seam].mean()) if (~seam).any() else None,
        "share_at_seams": float(j[:, seam].sum() / j.sum()),
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.metrics import jerk
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-300", "cinecam-60"])
    ap.add_argument("--data", help="held-out set for every model (default: by model length)")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/seams.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    result = header("patch seams", argv if argv is not None else sys.argv[1:])
    result.update({"n": args.n, "models": {}})
    print("model          filter  jerk    real   seam    inside  share@seams  change p99 / max")
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        data = args.data or DATA[pipe.frames]
        ds = load_dataset(data)
        fps = float(ds.fps)
        patch = pipe.config.denoiser.patch
        rows = list(range(min(args.n, len(ds.meta))))
        real = ds.local[rows].astype(np.float64)
        entry = {
            "data": data,
            "patch": patch,
            "fps": fps,
            "real_jerk": jerk(real, fps),
            "settings": {},
        }
        sentences = [ds.meta[i]["sentences"] for i in rows]
        outs = {}
        for setting in (0.0, None):
            local = sample_descriptions(pipe, sentences, args.batch, seam_filter=setting)
            local = local.astype(np.float64)
            scale = pipe.seam_filter_frames(setting)
            outs[scale] = local
            row = {"jerk": jerk(local, fps), **by_phase(jerk_by_frame(local, fps), patch)}
            entry["settings"][f"{scale:g}"] = row
        (off, raw), (on, filt) = sorted(outs.items())
        rel = np.linalg.norm(filt[..., :3] - raw[..., :3], axis=-1) / np.linalg.norm(
            raw[..., :3], axis=-1
        )
        entry["change"] = {
            "median": float(np.median(rel)),
            "p99": float(np.percentile(rel, 99)),
            "max": float(rel.max()),
            "ends_max": float(rel[:, [0, -1]].max()),
        }
        result["models"][name] = entry
        for key, row in entry["settings"].items():
            ch = entry["change"] if key != "0" else None
            print(
                f"{name:14s} {key:>6s} {row['jerk']:7.2f} {entry['real_jerk']:6.2f} "
                f"{row['seam']:7.2f} {row['inside'] or 0:7.2f}  {row['share_at_seams']:6.2f}     "
                + (f"{ch['p99']:.4f} / {ch['max']:.3f}" if ch else "-")
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

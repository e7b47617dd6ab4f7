"""Attribute accuracy against sampling steps and guidance, and how far the scale misses are.

    python benchmarks/bench_attribute_steps.py --model cinecam-60 --steps 10 20 50 --n 2000

The evaluator's attribute accuracy (:func:`cinecam.eval.attributes.attribute_accuracy`: does the
geometry lie in the range of each word of the prompt?) at the default 10 DPM-Solver++ steps
leaves the shot scale and the view under 90%. This asks whether that is the sampler or the
network: the first ``--n`` full descriptions of ``--data`` are sampled once each at every
``--steps`` x ``--guidance`` setting, with the same seeds (so the settings are paired), and
scored like the evaluator. For the scale misses it also reports the relative overshoot beyond
the requested range (:func:`cinecam.eval.attributes.scale_overshoot`): the median, and the
share of misses within 10% of the range (a camera just across a boundary) and beyond 50% (a
different shot size). Per movement, the scale-start and view-start accuracy show where the
misses are, and the share of first frames beyond the start scale's range on either side which
way they go.

Prints a table and writes benchmarks/results/attribute_steps.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

PROPS = ("angle", "scale_start", "scale_end", "view_start", "view_end", "screen_x", "screen_y")


def miss_report(local: np.ndarray, meta: list[dict]) -> dict:
    """Overshoot of the scale misses, for scale_start and scale_end."""
    from cinecam.eval.attributes import scale_overshoot

    out = {}
    for key in ("scale_start", "scale_end"):
        over = scale_overshoot(local, meta, key)
        miss = over[np.isfinite(over) & (over > 1e-6)]
        out[key] = {
            "misses": int(miss.size),
            "median_overshoot": float(np.median(miss)) if miss.size else 0.0,
            "within_10pct": float(np.mean(miss <= 0.10)) if miss.size else 0.0,
            "beyond_50pct": float(np.mean(miss > 0.50)) if miss.size else 0.0,
        }
    return out


def by_movement(local: np.ndarray, meta: list[dict]) -> dict:
    """scale_start and view_start accuracy (%) for each movement, the share (%) whose first
    frame is farther than the requested start scale (``start_too_far``) or nearer
    (``start_too_near``), the median angle between the first frame's azimuth and the named
    start view (``view_start_error_median_deg``; the evaluator's band is 9 degrees), and
    direction for those that name one (pans, orbits)."""
    from cinecam.data.synthetic.properties import SCALES, VIEWS
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.geometry.conventions import cartesian_to_spherical, wrap_angle

    d0 = np.linalg.norm(local[:, 0, :3], axis=-1)
    theta0 = cartesian_to_spherical(np.asarray(local[:, 0, :3], dtype=np.float64))[2]
    out = {}
    for mv in sorted({m["movement"] for m in meta}):
        rows = [i for i, m in enumerate(meta) if m["movement"] == mv]
        acc = attribute_accuracy(local[rows], [meta[i] for i in rows])
        named = [i for i in rows if meta[i].get("scale_start")]
        lo = np.array([SCALES[meta[i]["scale_start"]][0] for i in named])
        hi = np.array([SCALES[meta[i]["scale_start"]][1] for i in named])
        out[mv] = {
            "n": len(rows),
            **{k: 100.0 * acc[k]["accuracy"] for k in ("scale_start", "view_start")},
        }
        if named:
            out[mv]["start_too_far"] = 100.0 * float(np.mean(d0[named] > hi))
            out[mv]["start_too_near"] = 100.0 * float(np.mean(d0[named] < lo))
        viewed = [i for i in rows if meta[i].get("view_start")]
        if viewed:  # how far the first frame's azimuth is from the named view (band: +-9 deg)
            nominal = np.array([VIEWS[meta[i]["view_start"]] for i in viewed])
            err = np.abs(wrap_angle(theta0[viewed] - nominal))
            out[mv]["view_start_error_median_deg"] = float(np.degrees(np.median(err)))
        if acc["direction"]["count"]:
            out[mv]["direction"] = 100.0 * acc["direction"]["accuracy"]
    return out


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60")
    ap.add_argument("--steps", type=int, nargs="+", default=[10, 20, 50])
    ap.add_argument("--guidance", type=float, nargs="+", help="default: the model's")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=500)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/attribute_steps.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    n = min(args.n, len(ds.meta))
    meta = [ds.meta[i] for i in range(n)]
    sentences = [m["sentences"] for m in meta]
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    guidances = args.guidance or [pipe.default_guidance]
    result = header("attribute accuracy against steps", argv if argv is not None else sys.argv[1:])
    result.update({"model": args.model, "data": args.data, "n": n, "sampler": "dpmpp", "rows": []})
    print(
        "steps  w     " + "  ".join(f"{p[:11]:>11s}" for p in PROPS) + "  scale miss median / <=10%"
    )
    for w in guidances:
        for steps in args.steps:
            t0 = time.perf_counter()
            local = sample_descriptions(pipe, sentences, args.batch, steps=steps, guidance=w)
            local = local.astype(np.float64)
            acc = attribute_accuracy(local, meta)
            row = {
                "steps": steps,
                "guidance": w,
                "seconds": round(time.perf_counter() - t0, 1),
                "accuracy": {p: 100.0 * acc[p]["accuracy"] for p in PROPS},
                "counts": {p: acc[p]["count"] for p in PROPS},
                "scale_misses": miss_report(local, meta),
                "by_movement": by_movement(local, meta),
            }
            result["rows"].append(row)
            sm = row["scale_misses"]["scale_start"]
            print(
                f"{steps:5d} {w:4.1f}  "
                + "  ".join(f"{row['accuracy'][p]:11.1f}" for p in PROPS)
                + f"  {100 * sm['median_overshoot']:5.1f}% / {100 * sm['within_10pct']:4.0f}%"
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

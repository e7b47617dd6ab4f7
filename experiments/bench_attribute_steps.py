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
different shot size). Per movement, the scale-start, scale-end and view-start accuracy show
where the misses are; the share of first (last) frames beyond the start (end) scale's range on
either side which way they go; and the median ratio of the sample's first (last) camera
distance to the held-out sequence's own shows whether a movement is exaggerated (a push-in that
starts farther and ends nearer than its sequence: start ratio above 1, end ratio below 1).
``--guidance 2 1`` tells the guidance's share of it from the network's. Per named start scale,
the scale-start accuracy and which way the misses go (``by_scale_start``) show which band is
missed most. ``--guidance-start FRAC,W0`` samples with that start ramp of the guidance scale
(default: the model's). ``movement`` gives the evaluator's R Prec (the movement classifier's
class against the prompt's), per prompted class, and which classes the misses are taken for.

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


def band_shares(d: np.ndarray, lo, hi) -> dict:
    """Shares (%) of the distances ``d`` in the band [lo, hi] (``scale_start``), nearer than it
    (``too_near``) and farther (``too_far``); ``lo`` / ``hi`` a number or one per distance."""
    return {
        "scale_start": 100.0 * float(np.mean((d >= lo) & (d <= hi))),
        "too_near": 100.0 * float(np.mean(d < lo)),
        "too_far": 100.0 * float(np.mean(d > hi)),
    }


def by_movement(local: np.ndarray, meta: list[dict], real: np.ndarray | None = None) -> dict:
    """Per movement: scale_start, scale_end and view_start accuracy (%); the share (%) whose
    first frame is farther than the requested start scale (``start_too_far``) or nearer
    (``start_too_near``), and likewise the last frame and the end scale (``end_too_far`` /
    ``end_too_near``); the median angle between the first frame's azimuth and the named start
    view (``view_start_error_median_deg``; the evaluator's band is 9 degrees); direction for
    those that name one (pans, orbits); and, given the held-out sequences ``real`` (N, T, 5),
    the median ratio of each sample's first and last camera distance to its sequence's
    (``start_distance_ratio`` / ``end_distance_ratio``: 1 is the sequence's own framing)."""
    from cinecam.data.synthetic.properties import SCALES, VIEWS
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.geometry.conventions import cartesian_to_spherical, wrap_angle

    dist = {"start": np.linalg.norm(local[:, 0, :3], axis=-1)}
    dist["end"] = np.linalg.norm(local[:, -1, :3], axis=-1)
    theta0 = cartesian_to_spherical(np.asarray(local[:, 0, :3], dtype=np.float64))[2]
    out = {}
    for mv in sorted({m["movement"] for m in meta}):
        rows = [i for i, m in enumerate(meta) if m["movement"] == mv]
        acc = attribute_accuracy(local[rows], [meta[i] for i in rows])
        out[mv] = {"n": len(rows)}
        for k in ("scale_start", "scale_end", "view_start"):
            if acc[k]["count"]:
                out[mv][k] = 100.0 * acc[k]["accuracy"]
        for side in ("start", "end"):
            named = [i for i in rows if meta[i].get(f"scale_{side}")]
            if named:
                lo, hi = np.array([SCALES[meta[i][f"scale_{side}"]] for i in named]).T
                shares = band_shares(dist[side][named], lo, hi)
                out[mv][f"{side}_too_far"] = shares["too_far"]
                out[mv][f"{side}_too_near"] = shares["too_near"]
            if real is not None:
                frame = 0 if side == "start" else -1
                own = np.linalg.norm(real[rows, frame, :3], axis=-1)
                ratio = dist[side][rows] / own
                out[mv][f"{side}_distance_ratio"] = float(np.median(ratio))
        viewed = [i for i in rows if meta[i].get("view_start")]
        if viewed:  # how far the first frame's azimuth is from the named view (band: +-9 deg)
            nominal = np.array([VIEWS[meta[i]["view_start"]] for i in viewed])
            err = np.abs(wrap_angle(theta0[viewed] - nominal))
            out[mv]["view_start_error_median_deg"] = float(np.degrees(np.median(err)))
        if acc["direction"]["count"]:
            out[mv]["direction"] = 100.0 * acc["direction"]["accuracy"]
    return out


def by_scale_start(local: np.ndarray, meta: list[dict], real: np.ndarray | None = None) -> dict:
    """Per named start scale: how many shots name it, the share (%) whose first frame lies in
    its range, and the shares nearer (``too_near``) and farther (``too_far``) than it. Given the
    held-out sequences ``real``, also where their own first frames lie in the range: the 5, 25,
    50, 75 and 95% quantiles of log(d / lo) / log(hi / lo) (0: the near edge, 1: the far one;
    ``real_position_quantiles``)."""
    from cinecam.data.synthetic.properties import SCALES

    dist = np.linalg.norm(local[:, 0, :3], axis=-1)
    own = None if real is None else np.linalg.norm(real[:, 0, :3], axis=-1)
    out = {}
    for name in SCALES:
        rows = [i for i, m in enumerate(meta) if m.get("scale_start") == name]
        if not rows:
            continue
        lo, hi = SCALES[name]
        out[name] = {"n": len(rows), **band_shares(dist[rows], lo, hi)}
        if own is not None:
            pos = np.log(own[rows] / lo) / np.log(hi / lo)
            q = np.quantile(pos, [0.05, 0.25, 0.5, 0.75, 0.95])
            out[name]["real_position_quantiles"] = [round(float(v), 3) for v in q]
    return out


def movement_confusions(classifier, local: np.ndarray, meta: list[dict]) -> dict:
    """The evaluator's R Prec of ``local`` (the movement classifier's class against the
    prompt's) and where it misses: per prompted class its count and share right, and the
    off-diagonal (prompted -> predicted) counts, most frequent first."""
    from cinecam.eval.classifier import DEFAULT_CLASSES, labels_from_meta, predict

    true = labels_from_meta(meta)
    pred = predict(classifier, local)
    per_class = {}
    for c, name in enumerate(DEFAULT_CLASSES):
        hit = true == c
        if hit.any():
            per_class[name] = {"n": int(hit.sum()), "right": 100.0 * float(np.mean(pred[hit] == c))}
    pairs: dict[str, int] = {}
    for t, p in zip(true, pred, strict=True):
        if t != p:
            key = f"{DEFAULT_CLASSES[t]}->{DEFAULT_CLASSES[p]}"
            pairs[key] = pairs.get(key, 0) + 1
    return {
        "r_precision": 100.0 * float(np.mean(pred == true)),
        "per_class": per_class,
        "confusions": dict(sorted(pairs.items(), key=lambda kv: -kv[1])),
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60")
    ap.add_argument("--steps", type=int, nargs="+", default=[10, 20, 50])
    ap.add_argument("--guidance", type=float, nargs="+", help="default: the model's")
    ap.add_argument("--guidance-start", metavar="FRAC,W0", help="the guidance scale's start ramp")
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
    classifier = load_classifier(None)
    from cinecam.diffusion.guidance import parse_guidance_start

    guidances = args.guidance or [pipe.default_guidance]
    start = (
        pipe.default_guidance_start
        if args.guidance_start is None
        else parse_guidance_start(args.guidance_start)
    )
    result = header("attribute accuracy against steps", argv if argv is not None else sys.argv[1:])
    result.update({"model": args.model, "data": args.data, "n": n, "sampler": "dpmpp", "rows": []})
    result["guidance_start"] = list(start)
    print(
        "steps  w     "
        + "  ".join(f"{p[:11]:>11s}" for p in PROPS)
        + "  scale miss median / <=10%  R Prec"
    )
    for w in guidances:
        for steps in args.steps:
            t0 = time.perf_counter()
            local = sample_descriptions(
                pipe, sentences, args.batch, steps=steps, guidance=w, guidance_start=start
            )
            local = local.astype(np.float64)
            acc = attribute_accuracy(local, meta)
            row = {
                "steps": steps,
                "guidance": w,
                "seconds": round(time.perf_counter() - t0, 1),
                "accuracy": {p: 100.0 * acc[p]["accuracy"] for p in PROPS},
                "counts": {p: acc[p]["count"] for p in PROPS},
                "scale_misses": miss_report(local, meta),
                "by_movement": by_movement(local, meta, ds.local[:n].astype(np.float64)),
                "by_scale_start": by_scale_start(local, meta, ds.local[:n].astype(np.float64)),
                "movement": movement_confusions(classifier, local, meta),
            }
            result["rows"].append(row)
            sm = row["scale_misses"]["scale_start"]
            print(
                f"{steps:5d} {w:4.1f}  "
                + "  ".join(f"{row['accuracy'][p]:11.1f}" for p in PROPS)
                + f"  {100 * sm['median_overshoot']:5.1f}% / {100 * sm['within_10pct']:4.0f}%"
                + f"  {row['movement']['r_precision']:6.1f}"
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

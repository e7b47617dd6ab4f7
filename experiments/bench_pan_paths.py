"""Pans that read as orbits: the movement classifier's verdict and the sideways drift of the path.

    python benchmarks/bench_pan_paths.py --model cinecam-300 --data data/eval300 --n 2000

In the character's frame a pan slides the camera along a straight line (z changes; x, y and
the screen position stay fixed: :func:`cinecam.data.synthetic.movements.pan_motion`), and an
orbit swings it round the character at a fixed distance. The evaluator's R Prec asks its
movement classifier which of the two a sample is. The pans and orbits among the first ``--n``
held-out full descriptions of ``--data`` are sampled once each (``--steps`` DPM-Solver++
steps, seeded as :func:`benchmarks.common.sample_descriptions`) at each ``--setting``
``W@LO,HI+FRAC,W0`` (guidance scale, guidance interval, start ramp; ``default``: the model's)
and the held-out sequences themselves are scored the same way. Per setting and movement it
reports the share the classifier names right, what the rest are taken for, and the path's
median sideways drift |x_last - x_first| / d_first (0 for every real pan), for the pans the
classifier names right and for those it does not, with their median |log(d_last / d_first)|
(a pan that passes the character at a nearly fixed distance looks most like an orbit), and
the share named right (and the median |log(d_last / d_first)|) by each value of each ``--by``
metadata key (default ``scale_start``: the pans that open on an extreme long shot, which pass
the character at a nearly fixed distance, are the ones the classifier takes for orbits).

Writes benchmarks/results/pan_paths.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

MOVEMENTS = ("pan", "orbit")


def path_numbers(local: np.ndarray) -> dict[str, np.ndarray]:
    """(N,) sideways drift |dx| / d0 and |log(d_last / d0)| of (N, T, 5) local frames."""
    xyz = np.asarray(local, np.float64)[..., :3]
    d = np.maximum(np.linalg.norm(xyz, axis=-1), 1e-6)
    return {
        "drift": np.abs(xyz[:, -1, 0] - xyz[:, 0, 0]) / d[:, 0],
        "log_distance_change": np.abs(np.log(d[:, -1] / d[:, 0])),
    }


def _median(v: np.ndarray) -> float | None:
    return float(np.median(v)) if v.size else None


def score(classifier, local: np.ndarray, meta: list[dict], by: tuple[str, ...] = ()) -> dict:
    """{movement: {n, right, taken_for, drift_median (right / wrong), log_distance_change
    median (right / wrong), by: {key: {value: {n, right}}}}} of the pans and orbits in
    ``local``; ``by`` names the metadata keys to split the share named right by."""
    from cinecam.eval.classifier import DEFAULT_CLASSES, labels_from_meta, predict

    true = labels_from_meta(meta)
    pred = predict(classifier, local)
    nums = path_numbers(local)
    out = {}
    for name in MOVEMENTS:
        c = DEFAULT_CLASSES.index(name)
        sel = true == c
        if not sel.any():
            continue
        right = sel & (pred == c)
        wrong = sel & (pred != c)
        taken = {
            DEFAULT_CLASSES[k]: int(np.sum(pred[wrong] == k))
            for k in range(len(DEFAULT_CLASSES))
            if np.any(pred[wrong] == k)
        }
        out[name] = {
            "n": int(sel.sum()),
            "right": 100.0 * float(right.sum() / sel.sum()),
            "taken_for": taken,
            "drift_median": {
                "right": _median(nums["drift"][right]),
                "wrong": _median(nums["drift"][wrong]),
            },
            "log_distance_change_median": {
                "right": _median(nums["log_distance_change"][right]),
                "wrong": _median(nums["log_distance_change"][wrong]),
            },
            "by": {
                key: _shares_by(meta, key, sel, right, nums["log_distance_change"]) for key in by
            },
        }
    return out


def _shares_by(
    meta: list[dict], key: str, sel: np.ndarray, right: np.ndarray, dlogd: np.ndarray
) -> dict:
    """{value: {n, right %, log_distance_change_median}} of the ``sel`` sequences, split by
    their metadata ``key`` (``dlogd``: each sequence's |log(d_last / d_first)|)."""
    values = np.array([str(m.get(key)) for m in meta], object)
    out = {}
    for v in sorted(set(values[sel])):
        g = sel & (values == v)
        out[v] = {
            "n": int(g.sum()),
            "right": 100.0 * float(right[g].sum() / g.sum()),
            "log_distance_change_median": _median(dlogd[g]),
        }
    return out


def parse_setting(text: str, pipe) -> dict:
    """``default`` (the model's) or ``W@LO,HI[+FRAC,W0][~ANCHOR]`` (no ramp without the ``+``
    part, anchor ``none`` without the ``~`` part;
    :func:`benchmarks.bench_guidance_interval.parse_setting`) -> sampling keywords."""
    from benchmarks.bench_guidance_interval import parse_setting as parse_guidance_setting
    from cinecam.errors import InputError

    if text == "default":
        return {
            "guidance": pipe.default_guidance,
            "guidance_interval": tuple(pipe.default_guidance_interval),
            "guidance_start": tuple(pipe.default_guidance_start),
            "guidance_anchor": pipe.default_guidance_anchor,
        }
    if "@" not in text:
        raise InputError(f"--setting wants default or W@LO,HI[+FRAC,W0][~ANCHOR], got {text!r}")
    guidance, interval, start, anchor = parse_guidance_setting(text, "--setting")
    return {
        "guidance": guidance,
        "guidance_interval": interval,
        "guidance_start": start,
        "guidance_anchor": anchor,
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-300")
    ap.add_argument("--data", default="data/eval300")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--setting", nargs="+", default=["default", "1@0,1"])
    ap.add_argument("--by", nargs="*", default=["scale_start"], help="metadata keys to split by")
    ap.add_argument("--batch", type=int, default=700)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/pan_paths.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    n = min(args.n, len(ds.meta))
    idx = [i for i in range(n) if ds.meta[i].get("movement") in MOVEMENTS]
    meta = [ds.meta[i] for i in idx]
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    settings = [(s, parse_setting(s, pipe)) for s in args.setting]
    classifier = load_classifier(None)
    result = header("pans read as orbits", argv if argv is not None else sys.argv[1:])
    result.update({"model": args.model, "data": args.data, "n": n, "steps": args.steps})
    by = tuple(args.by)
    result["real"] = score(classifier, ds.local[idx].astype(np.float64), meta, by)
    result["settings"] = {}
    sentences = [m["sentences"] for m in meta]
    for name, kw in settings:
        local = sample_descriptions(pipe, sentences, args.batch, steps=args.steps, **kw)
        row = score(classifier, local.astype(np.float64), meta, by)
        result["settings"][name] = {
            "sampling": {k: list(v) if isinstance(v, tuple) else v for k, v in kw.items()},
            **row,
        }
    for name, row in [("real", result["real"]), *result["settings"].items()]:
        for mv in MOVEMENTS:
            if mv in row:
                r = row[mv]
                dr = r["drift_median"]
                print(
                    f"{name:22s} {mv:6s} n={r['n']:4d} right {r['right']:5.1f}%  taken for "
                    f"{r['taken_for']}  drift right / wrong {dr['right']} / {dr['wrong']}"
                )
                for key, shares in r["by"].items():
                    cells = "  ".join(
                        f"{v} {c['right']:.0f}% of {c['n']} (|dlog d| {c['log_distance_change_median']:.2f})"
                        for v, c in shares.items()
                    )
                    print(f"{'':22s}   by {key}: {cells}")
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

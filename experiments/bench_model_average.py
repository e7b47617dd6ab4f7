"""Averaging two stages of one model: framing, R Prec and pans read as pans at each weight.

    python benchmarks/bench_model_average.py --members runs/cinecam-300-stage19.safetensors \
        runs/cinecam-300-stage21.safetensors --weights 0 0.25 0.5 0.75 1 --data data/val300

Two fine-tuned stages of one chain can each be better at something: on ``cinecam-300`` stage 21
reads pans as pans (95% against stage 19's 90%) and stage 19 frames the start better. Their
weight average (:func:`cinecam.model.checkpoint.average_checkpoints`, a "model soup") needs no
training. For each ``--weights`` value a (the second member's share; the first gets 1 - a; 0
and 1 are the members themselves) the average samples the first ``--n`` full descriptions of
``--data`` once each (``--steps`` DPM-Solver++ steps at the second member's sampling defaults,
seeded as :func:`benchmarks.common.sample_descriptions`, so the weights are paired) and is
scored like the evaluator: attribute accuracy per property, the movement classifier's R Prec,
and, over the pans and orbits among the first ``--pan-n`` descriptions, the share of each that
the classifier names right (:func:`benchmarks.bench_pan_paths.score`).

Choose the weight on a set other than the one that is reported: ``data/val300`` is made with
``cinecam data generate --preset small --seed 777 --frames 300`` (the evaluation set has seed
12345, the training set seed 0).

Writes benchmarks/results/model_average.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.bench_attribute_steps import PROPS, movement_confusions  # noqa: E402
from benchmarks.bench_pan_paths import MOVEMENTS  # noqa: E402
from benchmarks.bench_pan_paths import score as pan_score  # noqa: E402
from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

#: the evaluator's attributes (its script-to-camera table): the framing ones, then the motion's
COLUMNS = (*PROPS, "velocity", "direction")


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.errors import InputError
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline, resolve_model_path
    from cinecam.text.cache import EmbeddingCache
    from cinecam.model.checkpoint import average_checkpoints, read_metadata, save_checkpoint

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", nargs=2, required=True, metavar="MODEL")
    ap.add_argument("--weights", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    ap.add_argument("--data", default="data/val300")
    ap.add_argument("--n", type=int, default=600, help="descriptions for the attributes")
    ap.add_argument("--pan-n", type=int, default=2000, help="descriptions searched for pans")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--batch", type=int, default=500)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/model_average.json")
    args = ap.parse_args(argv)
    if not all(0.0 <= a <= 1.0 for a in args.weights):
        raise InputError(f"--weights {args.weights}: each must be in [0, 1]")
    members = [str(resolve_model_path(m)) for m in args.members]  # names, run folders, files
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    n = min(args.n, len(ds.meta))
    meta = [ds.meta[i] for i in range(n)]
    pan_idx = [
        i for i in range(min(args.pan_n, len(ds.meta))) if ds.meta[i]["movement"] in MOVEMENTS
    ]
    pan_meta = [ds.meta[i] for i in pan_idx]
    average_checkpoints(members)  # refuses members of two networks before any sampling
    second = read_metadata(members[1])
    info = second["info"]  # the sampling defaults of the average
    frames = second["config"]["denoiser"]["frames"]
    if ds.local.shape[1] != frames:
        raise InputError(
            f"{args.data}: {ds.local.shape[1]}-frame sequences; the members make {frames} frames"
        )
    classifier = load_classifier(None)
    cache = EmbeddingCache()
    result = header("model average", argv if argv is not None else sys.argv[1:])
    result.update({"members": args.members, "data": args.data, "n": n, "steps": args.steps})
    result["pans_and_orbits"] = len(pan_idx)
    result["real_pans"] = pan_score(classifier, ds.local[pan_idx].astype(np.float64), pan_meta)
    result["rows"] = []
    print("weight  " + "  ".join(f"{p[:11]:>11s}" for p in COLUMNS) + "  R Prec  pans  orbits")
    with tempfile.TemporaryDirectory() as tmp:
        for a in args.weights:
            if a in (0.0, 1.0):
                model = members[int(a)]
            else:
                ckpt = average_checkpoints(members, [1.0 - a, a])
                ckpt.info = info
                model = save_checkpoint(ckpt, Path(tmp) / f"average-{a:g}.safetensors")
            pipe = CameraPipeline.from_pretrained(model, cache=cache)
            t0 = time.perf_counter()
            local = sample_descriptions(
                pipe, [m["sentences"] for m in meta], args.batch, steps=args.steps
            ).astype(np.float64)
            acc = attribute_accuracy(local, meta)
            pans_local = sample_descriptions(
                pipe, [m["sentences"] for m in pan_meta], args.batch, steps=args.steps
            ).astype(np.float64)
            pans = pan_score(classifier, pans_local, pan_meta)
            row = {
                "weight": a,
                "seconds": round(time.perf_counter() - t0, 1),
                "accuracy": {p: 100.0 * acc[p]["accuracy"] for p in COLUMNS if acc[p]["count"]},
                "counts": {p: acc[p]["count"] for p in COLUMNS},
                "r_precision": movement_confusions(classifier, local, meta)["r_precision"],
                "named_right": {mv: pans[mv]["right"] for mv in MOVEMENTS if mv in pans},
            }
            result["rows"].append(row)
            right = row["named_right"]
            print(
                f"{a:6.2f}  "
                + "  ".join(f"{row['accuracy'].get(p, float('nan')):11.1f}" for p in COLUMNS)
                + f"  {row['r_precision']:6.1f}  {right.get('pan', float('nan')):4.1f}"
                + f"  {right.get('orbit', float('nan')):6.1f}"
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

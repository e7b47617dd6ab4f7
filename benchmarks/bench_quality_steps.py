"""Quality against sampling steps: R-Prec, FID and KF dist of the default model per step count.

The speed table (``bench_sampling``) compares step counts; this shows what each costs in
quality, with the evaluator's classifier and metrics (:mod:`cinecam.eval`). Every step count
sees the same prompts, keyframes and seeds (the protocol's generator is re-seeded per step
count), so the differences are paired. Protocols:

- ``script_to_camera`` (no keyframes): R-Prec, FID, Diversity;
- ``near_style_keyframes`` (the real sequence's first and last frames): KF dist, R-Prec, FID.

    python benchmarks/bench_quality_steps.py                        # cinecam-60, 1000/50/20/10
    python benchmarks/bench_quality_steps.py --model runs/cpu300 --n 1000

Prints a table and writes ``benchmarks/results/quality_steps.json``. No figure is asserted.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from benchmarks.common import (  # noqa: E402
    RESULTS_DIR,
    header,
    load_pipeline,
    resolve_device,
    target,
    write_result,
)

PROTOCOLS = ("script_to_camera", "near_style_keyframes")
METRICS = ("r_precision", "fid", "kf_dist", "diversity")


def steps_generate_fn(pipe, steps: int, sampler: str = "dpmpp", batch: int = 256):
    """A :class:`cinecam.eval.protocols.GenerateFn` sampling ``pipe`` with the model card's
    sampling config at ``steps`` steps of ``sampler``."""
    from cinecam.pipeline import as_generate_fn

    return as_generate_fn(pipe, pipe.sampling.replace(steps=steps, sampler=sampler), batch)


def paired_accuracy(pipe, classifier, real, steps_list, sampler, n, seed, batch=256) -> dict:
    """Per-sample movement correctness at each step count, on the same prompts and noise.

    Returns {steps: (n,) bool}. Every step count starts from the same initial noise (one
    generator seeded per step count), so the difference of two rows is a paired comparison whose
    interval is much narrower than the two rows' own intervals.
    """
    from cinecam.eval.classifier import labels_from_meta, predict
    from cinecam.eval.protocols import _real_arrays

    local, meta, sentences, _, _ = _real_arrays(real)
    idx = np.random.default_rng(seed + 1).choice(len(local), size=min(n, len(local)), replace=False)
    labels = labels_from_meta([meta[i] for i in idx])
    prompts = [sentences[i] for i in idx]
    out = {}
    for steps in steps_list:
        gen = steps_generate_fn(pipe, steps, sampler, batch)(prompts, None, None, seed, None)
        out[steps] = predict(classifier, gen) == labels
    return out


def paired_difference(correct: np.ndarray, base: np.ndarray) -> tuple[float, float]:
    """Mean of ``correct - base`` in points and its 95% half width (normal approximation)."""
    d = correct.astype(np.float64) - base.astype(np.float64)
    half = 1.96 * d.std(ddof=1) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
    return 100.0 * float(d.mean()), 100.0 * half


def _means(result: dict) -> dict:
    """{metric: mean, metric_ci: half width} of a protocol result's generated row."""
    row = result["rows"]["generated"]["metrics"]
    out = {}
    for name in METRICS:
        if name in row:
            out[name] = row[name]["mean"]
            out[f"{name}_ci95"] = row[name]["half_width"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default="cinecam-60", help="shipped name, run folder or file")
    parser.add_argument("--steps", type=int, nargs="+", default=[1000, 50, 20, 10])
    parser.add_argument("--sampler", default="dpmpp")
    parser.add_argument("--n", type=int, default=1000, help="generated sequences per protocol")
    parser.add_argument("--reference-size", type=int, default=4000, help="real sequences")
    parser.add_argument("--data", default=None, help="real (held-out) dataset folder")
    parser.add_argument(
        "--replications", type=int, default=1, help="> 1 gives 95%% intervals (x the time)"
    )
    parser.add_argument("--classifier", default=None, help="default: the shipped classifier")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--paired-n",
        type=int,
        default=0,
        help="also score this many prompts at every step count from the same noise and report "
        "the paired R-Prec difference to the most-step row with its 95%% interval (0 = off)",
    )
    parser.add_argument("--out", default=str(RESULTS_DIR / "quality_steps.json"))
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    device = resolve_device(args.device)
    if device != "cpu":
        # CameraPipeline.sample_local samples on the CPU; quality does not depend on the device
        print("note: quality is measured with CPU sampling (sample_local draws noise on the CPU)")
        device = "cpu"

    from cinecam.eval.classifier import load_classifier
    from cinecam.eval.protocols import ProtocolSizes, run_protocol

    result = header("quality against sampling steps", argv, device, __file__)
    from cinecam.text.cache import EmbeddingCache

    # the training vocabulary is cached already; a step count's prompts are embedded only once
    pipe, note = load_pipeline(args.model, None, device, cache=EmbeddingCache())
    classifier = load_classifier(args.classifier)
    if args.data:
        from cinecam.data.dataset import load_dataset

        real = load_dataset(args.data)
        real_note = f"dataset {args.data}"
    else:
        from cinecam.data.synthetic.generator import generate_sequences

        # a seed the training sets do not use (they are generated with seed 0)
        real = generate_sequences(args.reference_size, seed=7919, frames=pipe.frames)
        real_note = f"fresh synthetic set of {args.reference_size} sequences, seed 7919"
    sizes = ProtocolSizes(
        n_fid=args.n,
        n_mm_prompts=2,
        n_mm_samples=8,
        div_pairs=min(300, max(10, args.n)),
        batch=1024,
    )
    rows, raw = [], {}
    for steps in args.steps:
        generate = steps_generate_fn(pipe, steps, args.sampler)
        row = {"steps": steps}
        t0 = time.perf_counter()
        for name in PROTOCOLS:
            rng = np.random.default_rng(args.seed)  # same prompts and seeds for every step count
            res = run_protocol(
                name,
                generate,
                real,
                classifier,
                rng,
                replications=args.replications,
                sizes=sizes,
                method=f"cinecam {args.sampler}-{steps}",
            )
            raw[f"{name}@{steps}"] = res["rows"]
            row[name] = _means(res)
        row["seconds"] = round(time.perf_counter() - t0, 1)
        rows.append(row)
        s, k = row["script_to_camera"], row["near_style_keyframes"]
        print(
            f"steps {steps:5d}: R-Prec {s['r_precision']:.2f}  FID {s['fid']:.3g}  "
            f"KF dist {k['kf_dist']:.4f}  (near-style R-Prec {k['r_precision']:.2f})  "
            f"{row['seconds']} s",
            flush=True,
        )

    best = max(args.steps)
    base = next(r for r in rows if r["steps"] == best)["script_to_camera"]["r_precision"]
    for r in rows:
        r["r_precision_minus_most_steps"] = r["script_to_camera"]["r_precision"] - base
    paired = None
    if args.paired_n > 0:
        t0 = time.perf_counter()
        correct = paired_accuracy(
            pipe, classifier, real, args.steps, args.sampler, args.paired_n, args.seed
        )
        paired = {"n": int(len(correct[best])), "rows": []}
        for steps in args.steps:
            diff, half = paired_difference(correct[steps], correct[best])
            paired["rows"].append(
                {
                    "steps": steps,
                    "r_precision": round(100.0 * float(correct[steps].mean()), 3),
                    "minus_most_steps": round(diff, 3),
                    "ci95": round(half, 3),
                }
            )
            print(
                f"paired (n={paired['n']}) steps {steps:5d}: R-Prec "
                f"{100.0 * correct[steps].mean():.2f}, minus {best}-step {diff:+.2f} ± {half:.2f}",
                flush=True,
            )
        paired["seconds"] = round(time.perf_counter() - t0, 1)
    lines = [
        f"| steps | R-Prec % | FID | KF dist | R-Prec - {best}-step |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        s, k = r["script_to_camera"], r["near_style_keyframes"]
        ci = s["r_precision_ci95"]  # NaN with one replication
        ci_text = f" ± {ci:.2f}" if math.isfinite(ci) else ""
        lines.append(
            f"| {r['steps']} | {s['r_precision']:.2f}{ci_text} | "
            f"{s['fid']:.3g} | {k['kf_dist']:.4f} | {r['r_precision_minus_most_steps']:+.2f} |"
        )
    if paired is not None:
        lines += [
            "",
            f"Paired (same {paired['n']} prompts and noise at every step count):",
            "",
            f"| steps | R-Prec % | minus {best}-step (95% interval) |",
            "|---|---|---|",
        ]
        lines += [
            f"| {p['steps']} | {p['r_precision']:.2f} | {p['minus_most_steps']:+.2f} "
            f"± {p['ci95']:.2f} |"
            for p in paired["rows"]
        ]
    table = "\n".join(lines)
    default = next((r for r in rows if r["steps"] == 10), rows[-1])
    result.update(
        {
            "model": note,
            "model_frames": pipe.frames,
            "sampler": args.sampler,
            "guidance": pipe.sampling.guidance,
            "classifier": dict(getattr(classifier, "info", {})),
            "real": real_note,
            "sizes": {"n": args.n, "replications": args.replications},
            "rows": rows,
            "paired": paired,
            "targets": [
                target(
                    f"R-Prec at {default['steps']} steps vs {best} steps (points lost)",
                    round(-default["r_precision_minus_most_steps"], 3),
                    1.0,
                    "lower",
                    "points",
                )
            ]
            + (
                [
                    target(
                        f"R-Prec at {default['steps']} steps vs {best} steps, paired (points lost)",
                        -next(p for p in paired["rows"] if p["steps"] == default["steps"])[
                            "minus_most_steps"
                        ],
                        1.0,
                        "lower",
                        "points",
                    )
                ]
                if paired
                else []
            ),
            "protocol_rows": raw,
            "markdown": table,
        }
    )
    print(table)
    out = write_result(args.out, result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

"""Sampling speed: cinecam's default sampler against the paper's configuration, side by side.

For 60- and 300-frame shots and batches of 1, 16, 64 and 256 shots, in one process with one
thread setting and the same prompt, guidance and seed:

- cinecam: DPM-Solver++(2M) (the default sampler) at 1000 / 50 / 20 / 10 steps (10 is the
  default), guidance as one doubled batch (``CameraPipeline.sample_local``);
- the reference (:mod:`benchmarks.reference_ccdm`): the paper's transformer (4 layers, width
  256, 4 heads, ff 1024, one token per frame), 1000-step DDPM, guidance as two passes per step.

Each cell is timed by one rule: one warm-up run, one probe step, then full runs (the median
of up to ``--repeats`` for cinecam, one for the slow reference) while they fit in
``--budget-s`` seconds; a run that does not fit is timed over k steps and extrapolated
linearly to all steps (every step of a sampler costs the same), which the output flags as
``extrapolated``. The reference's one-shot cells (batch <= ``--reference-full-batch``, default
1) always run the whole 1000-step chain, so the headline ratio is not extrapolated.
Text encoding is excluded (the prompt is embedded once; ``bench_memory_coldstart`` times it).

    python benchmarks/bench_sampling.py                 # the full table (tens of minutes)
    python benchmarks/bench_sampling.py --device cuda   # the same on a GPU
    python benchmarks/bench_sampling.py --frames 60 --batches 1 --steps 10 --budget-s 1

Prints a table and writes ``benchmarks/results/sampling.json``. No figure is asserted.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import argparse  # noqa: E402
import os  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import torch  # noqa: E402

from benchmarks.common import (  # noqa: E402
    RESULTS_DIR,
    busy_warning,
    header,
    load_pipeline,
    peak_rss_mib,
    resolve_device,
    synchronize,
    target,
    timed,
    torch_profile_top,
    write_result,
)
from benchmarks.reference_ccdm import ReferenceConfig, ReferenceDenoiser, reference_sample  # noqa: E402

README_PROMPT = (
    "The camera pushes in from a long shot to a close-up. Low angle. "
    "The character is on the left of the frame."
)
DEFAULT_STEPS = 10  # cinecam generate's default
DEFAULT_MODELS = {300: "cinecam-300", 60: "cinecam-60"}


def time_runs(run_k, steps: int, budget_s: float, repeats: int, device: str) -> dict:
    """Time ``run_k(steps)`` by the shared rule (see the module docstring).

    Args:
        run_k: ``run_k(k)`` samples one batch with k steps.
        steps: the step count being measured.
        budget_s: seconds a cell may spend on its measured runs.
        repeats: most full runs to take the median of.
        device: for CUDA synchronisation.

    Returns:
        {"seconds": per batch, "runs": full runs timed, "timed_steps", "extrapolated"}.
    """
    run_k(1)  # warm-up: allocations, thread pools, kernels
    probe = timed(lambda: run_k(1), device)
    if probe * steps <= budget_s:
        fits = budget_s / max(probe * steps, 1e-9)
        n = max(1, min(repeats, int(fits) if fits < repeats else repeats))
        times = [timed(lambda: run_k(steps), device) for _ in range(n)]
        return {
            "seconds": statistics.median(times),
            "runs": n,
            "timed_steps": steps,
            "extrapolated": False,
        }
    k = max(1, min(steps, int(budget_s / max(probe, 1e-9))))
    seconds = timed(lambda: run_k(k), device) * steps / k
    return {"seconds": seconds, "runs": 1, "timed_steps": k, "extrapolated": k < steps}


def text_tokens(pipe, batch: int, generator: torch.Generator):
    """(B, S, E) tokens and mask of the README prompt (random tokens for untrained models)."""
    if pipe.embedder is not None:
        clauses = pipe.prompt_clauses(README_PROMPT)
        return pipe.embedder.tokens([clauses] * batch)
    cfg = pipe.config.denoiser
    n = min(3, cfg.max_sentences)  # the README prompt has 3 clauses
    text = torch.zeros(batch, cfg.max_sentences, cfg.text_dim)
    text[:, :n] = torch.randn(1, n, cfg.text_dim, generator=generator)
    mask = torch.zeros(batch, cfg.max_sentences, dtype=torch.bool)
    mask[:, :n] = True
    return text, mask


def cinecam_runner(pipe, batch: int, guidance: float, seed: int, device: str):
    """``run(k)``: one batch of ``batch`` shots with k DPM-Solver++ steps, as users sample it."""
    from cinecam.diffusion.guidance import make_guided_denoiser
    from cinecam.diffusion.loop import sample
    from cinecam.diffusion.samplers import make_sampler
    from cinecam.model.conditioning import Conditioning

    cond = pipe.conditioning([None] * batch, text_tokens=text_tokens(pipe, batch, _gen(seed)))
    sampling = pipe.sampling.replace(sampler="dpmpp", guidance=float(guidance))

    def run_cpu(k: int):
        return pipe.sample_local(cond, sampling.replace(steps=k), _gen(seed))

    if device == "cpu":
        return run_cpu
    # sample_local draws its noise on the CPU; on a GPU the same steps run with device tensors
    cfg, dcond = pipe.config.denoiser, cond.to(device)
    denoise = make_guided_denoiser(
        lambda x, t, c: pipe.model(x, t, c),
        dcond,
        dcond.null(),
        float(guidance),
        concat_fn=lambda a, c: Conditioning.cat([a, c]),
    )

    def run_gpu(k: int):
        smp = make_sampler("dpmpp", pipe.schedule, pipe.config.diffusion.prediction)
        with torch.no_grad():
            x0 = sample(
                denoise, (batch, cfg.frames, cfg.channels), smp, k, _gen(seed), device=device
            )
        return pipe.normaliser.decode(x0.double()).cpu()

    return run_gpu


def reference_runner(model: ReferenceDenoiser, batch: int, guidance: float, seed: int, device: str):
    """``run(k)``: the reference's last k DDPM steps for one batch (two passes per step)."""
    g = _gen(seed)
    text = torch.randn(batch, model.cfg.text_dim, generator=g)  # stands in for CLIP
    keyframes = torch.zeros(batch, 2, model.cfg.channels)  # no keyframes given

    def run(k: int):
        return reference_sample(model, text, keyframes, _gen(seed), guidance, k, device)

    return run


def _gen(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def _fmt_cell(cell: dict) -> str:
    mark = "*" if cell["extrapolated"] else ""
    return f"{cell['seconds']:.3g} s{mark} ({cell['shots_per_s']:.3g}/s)"


def markdown_table(rows: list[dict], steps: list[int], ref_steps: int) -> str:
    """Rows of :func:`main`'s result -> a markdown table (seconds per batch, shots/s, ratio)."""
    cols = [f"reference DDPM-{ref_steps}"] + [f"cinecam dpmpp-{s}" for s in steps]
    cols += [f"speed-up at {s} steps" for s in steps]
    lines = [
        "| frames | batch | " + " | ".join(cols) + " |",
        "|---|---|" + "---|" * len(cols),
    ]
    for r in rows:
        cells = [_fmt_cell(r["reference"]) if r.get("reference") else "-"]
        cells += [_fmt_cell(r["cinecam"][str(s)]) for s in steps]
        cells += [f"{r['speedup'][str(s)]:.0f}x" if r.get("speedup") else "-" for s in steps]
        lines.append(f"| {r['frames']} | {r['batch']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[60, 300])
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 16, 64, 256])
    parser.add_argument("--steps", type=int, nargs="+", default=[1000, 50, 20, 10])
    parser.add_argument("--reference-steps", type=int, default=1000)
    parser.add_argument("--no-reference", action="store_true", help="time cinecam only")
    parser.add_argument(
        "--reference-full-batch",
        type=int,
        default=1,
        help="batches up to this size run the reference's whole chain (no extrapolation)",
    )
    parser.add_argument("--model-300", default=DEFAULT_MODELS[300], help="or untrained[:CONFIG]")
    parser.add_argument("--model-60", default=DEFAULT_MODELS[60], help="or untrained[:CONFIG]")
    parser.add_argument("--guidance", type=float, default=None, help="default: the model's")
    parser.add_argument("--budget-s", type=float, default=20.0, help="seconds per timed cell")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--device", default="cpu", help="cpu, cuda or auto")
    parser.add_argument(
        "--threads", type=int, default=None, help="torch threads (default: torch's)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", action="store_true", help="profile even if targets are met")
    parser.add_argument("--out", default=str(RESULTS_DIR / "sampling.json"))
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    device = resolve_device(args.device)
    result = header("sampling speed: cinecam vs the paper's configuration", argv, device, __file__)
    t_start = time.perf_counter()

    rows, models = [], {}
    for frames in args.frames:
        spec = getattr(args, f"model_{frames}", None) or f"untrained:{frames}"
        pipe, note = load_pipeline(spec, frames, device)
        guidance = pipe.sampling.guidance if args.guidance is None else args.guidance
        models[str(frames)] = {
            "model": note,
            "parameters": pipe.model.num_parameters(),
            "guidance": guidance,
            "doubled_batch": guidance not in (0.0, 1.0),
        }
        ref = None
        if not args.no_reference:
            ref = ReferenceDenoiser(ReferenceConfig(frames=frames)).to(device).eval()
            models[str(frames)]["reference_parameters"] = sum(p.numel() for p in ref.parameters())
        t0 = time.perf_counter()
        text_tokens(pipe, 1, _gen(args.seed))
        models[str(frames)]["prompt_encoding_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
        for batch in args.batches:
            row = {"frames": frames, "batch": batch, "cinecam": {}}
            run = cinecam_runner(pipe, batch, guidance, args.seed, device)
            for steps in args.steps:
                cell = time_runs(run, steps, args.budget_s, args.repeats, device)
                cell["shots_per_s"] = batch / cell["seconds"]
                cell["ms_per_shot"] = 1e3 * cell["seconds"] / batch
                row["cinecam"][str(steps)] = cell
            if ref is not None:
                run_ref = reference_runner(ref, batch, guidance, args.seed, device)
                # the headline one-shot figure runs the whole chain, whatever the budget
                budget = float("inf") if batch <= args.reference_full_batch else args.budget_s
                cell = time_runs(run_ref, args.reference_steps, budget, 1, device)
                cell["shots_per_s"] = batch / cell["seconds"]
                cell["ms_per_shot"] = 1e3 * cell["seconds"] / batch
                row["reference"] = cell
                row["speedup"] = {
                    s: cell["seconds"] / c["seconds"] for s, c in row["cinecam"].items()
                }
            rows.append(row)
            print(
                f"frames {frames:4d} batch {batch:4d}: "
                + ", ".join(f"dpmpp-{s} {_fmt_cell(c)}" for s, c in row["cinecam"].items())
                + (f", reference {_fmt_cell(row['reference'])}" if ref is not None else ""),
                flush=True,
            )

    # the figures, where this run measured them
    def find(frames: int, batch: int) -> dict | None:
        return next((r for r in rows if r["frames"] == frames and r["batch"] == batch), None)

    default = str(DEFAULT_STEPS) if DEFAULT_STEPS in args.steps else str(min(args.steps))
    one = find(300, 1)
    b64 = find(300, 64)
    speedup = one["speedup"][default] if one and one.get("speedup") else None
    thru = b64["cinecam"][default]["shots_per_s"] if b64 else None
    targets = [
        target(f"one 300-frame shot, speed-up at {default} steps", speedup, 100.0, "higher", "x"),
        target(f"batch of 64 x 300 frames at {default} steps", thru, 20.0, "higher", "shots/s"),
        target("batch of 64 x 300 frames (the aim)", thru, 50.0, "higher", "shots/s"),
    ]
    profile = None
    missed = any(t["met"] is False for t in targets[:2])
    if args.profile or missed:
        frames = 300 if 300 in args.frames else args.frames[0]
        batch = 64 if 64 in args.batches else args.batches[-1]
        pipe, _ = load_pipeline(getattr(args, f"model_{frames}"), frames, device)
        g = pipe.sampling.guidance if args.guidance is None else args.guidance
        run = cinecam_runner(pipe, batch, g, args.seed, device)
        run(1)
        profile = {
            "what": f"cinecam dpmpp-{default}, {frames} frames, batch {batch}",
            "top_ops_by_self_cpu": torch_profile_top(lambda: run(int(default))),
        }
    synchronize(device)
    result.update(
        {
            "prompt": README_PROMPT,
            "seed": args.seed,
            "default_steps": int(default),
            "timing_rule": (
                f"warm-up run, 1-step probe, then median of up to {args.repeats} full runs "
                f"(reference: 1) within {args.budget_s} s per cell; cells marked extrapolated "
                "were timed over timed_steps steps and scaled linearly to all steps; reference "
                f"cells of batch <= {args.reference_full_batch} run the whole chain"
            ),
            "text_encoding": "excluded (prompt embedded once per batch before timing)",
            "reference": (
                "benchmarks/reference_ccdm.py: transformer encoder 4 layers, width 256, 4 heads, "
                "ff 1024, one token per frame + time token + condition token (512-d text + "
                "keyframes), random weights, DDPM with two separate guidance passes per step"
            ),
            "models": models,
            "rows": rows,
            "targets": targets,
            "profile": profile,
            "peak_rss_mib": round(peak_rss_mib(), 1),
            "wall_s": round(time.perf_counter() - t_start, 1),
        }
    )
    table = markdown_table(rows, args.steps, args.reference_steps) if rows else ""
    result["markdown"] = table
    print(table)
    for t in targets:
        print(
            f"target: {t['figure']}: {t['value']} (target {t['target']} {t['unit']}), met={t['met']}"
        )
    result["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    result["warning"] = busy_warning()
    if result["warning"]:
        print("warning: " + result["warning"])
    out = write_result(args.out, result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))

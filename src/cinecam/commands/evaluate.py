"""``cinecam evaluate``: score trajectories with the paper's metrics and write a report.

External sets (no model needed)::

    cinecam evaluate --trajectories DIR|FILE [--labels LABELS.jsonl] --out report.md|.json

A trained model, with the paper's protocols::

    cinecam evaluate --checkpoint RUN --protocol script_to_camera,near_style_keyframes \
        [--data DIR] [--quick] [--replications 3] --out report.md

For ``--checkpoint`` the generator is :func:`pipeline_generate_fn`, which wraps
``cinecam.pipeline.CameraPipeline`` in :class:`cinecam.eval.protocols.GenerateFn`.
The real reference set is ``--data DIR`` (a dataset folder, ideally held-out data) or, without
it, a freshly generated synthetic set of ``--reference-size`` sequences.
"""

from __future__ import annotations

import argparse

from cinecam.commands.generate import add_guidance_schedule_args
from cinecam.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="score trajectories or a model with the paper's metrics",
        description="FID, R Prec, Div, MM, KF dist, attribute accuracy and jerk, with 95% "
        "intervals, in the paper's table layout.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--trajectories", metavar="DIR|FILE", help="a trajectory set to score")
    src.add_argument("--checkpoint", metavar="RUN", help="a trained model to run protocols on")
    p.add_argument("--labels", metavar="FILE", help="JSON lines: what each trajectory requested")
    p.add_argument(
        "--protocol",
        default="script_to_camera",
        help="comma-separated protocols for --checkpoint, or 'all' (script_to_camera)",
    )
    p.add_argument("--data", metavar="DIR", help="real reference dataset folder")
    p.add_argument(
        "--reference-size",
        type=int,
        default=2000,
        help="synthetic reference sequences when --data is not given; 0 = no FID (2000)",
    )
    p.add_argument("--classifier", metavar="PATH", help="classifier checkpoint (the shipped one)")
    p.add_argument(
        "--out",
        required=True,
        metavar="PATH",
        action="append",
        help="report file, .md or .json (repeatable: --out r.md --out r.json writes both)",
    )
    p.add_argument("--quick", action="store_true", help="small sample sizes")
    p.add_argument(
        "--size",
        action="append",
        default=[],
        metavar="NAME=N",
        help="override one sample size of the protocols, e.g. n_fid=2000 (repeatable; "
        "names: the fields of cinecam.eval.protocols.ProtocolSizes)",
    )
    p.add_argument("--replications", type=int, default=3, help="replications for intervals (3)")
    p.add_argument("--seed", type=int, default=0, help="seed of all sampling (0)")
    p.add_argument("--device", default="cpu", help="device for --checkpoint generation (cpu)")
    p.add_argument(
        "--steps", type=int, default=None, help="sampler steps for --checkpoint (default 20)"
    )
    p.add_argument(
        "--raw-keyframes",
        action="store_true",
        help="score the network's own keyframe residual (no exact keyframe snapping)",
    )
    p.add_argument(
        "--seam-filter",
        type=float,
        default=None,
        metavar="FRAMES",
        help="time scale of the pipeline's correction of the patch seams, model frames; "
        "0 = off (default: the pipeline's, patch / 5)",
    )
    p.add_argument(
        "--keyframe-projection",
        type=int,
        default=None,
        metavar="FRAMES",
        help="move the network's clean estimate onto the keyframes at every sampling step, "
        "fading over FRAMES frames; 0 = off (default: the pipeline's, T // 5; off with "
        "--raw-keyframes)",
    )
    p.add_argument(
        "--sampler", default="dpmpp", help="sampler for --checkpoint (dpmpp, ddim, ddpm)"
    )
    p.add_argument(
        "--guidance",
        type=float,
        default=None,
        help="guidance scale for --checkpoint (default: the model's)",
    )
    add_guidance_schedule_args(p)
    p.add_argument(
        "--keyframe-mode",
        choices=("condition", "inpaint"),
        default="condition",
        help="keyframes as a condition, or the inpainting baseline (condition)",
    )
    p.add_argument("--threads", type=int, default=None, help="CPU threads for torch")
    p.set_defaults(func=run)


def _protocol_names(text: str) -> list[str]:
    from cinecam.eval.protocols import PROTOCOLS

    names = list(PROTOCOLS) if text.strip() == "all" else [s.strip() for s in text.split(",")]
    for name in names:
        if name not in PROTOCOLS:
            raise InputError(f"unknown protocol {name!r} (one of: {', '.join(PROTOCOLS)}, all)")
    return names


def _reference(args, frames: int, rng_seed: int):
    """The real reference set: --data, or a fresh synthetic set (None if size 0)."""
    if args.data is not None:
        from cinecam.data.dataset import load_dataset

        real = load_dataset(args.data)
        if real.local.shape[1] != frames:
            raise InputError(
                f"--data {args.data}: {real.local.shape[1]} frames, the set has {frames}"
            )
        return real
    if args.reference_size <= 0:
        return None
    if args.reference_size < 4:
        raise InputError(f"--reference-size must be 0 or >= 4, got {args.reference_size}")
    from cinecam.data.synthetic.generator import generate_sequences

    return generate_sequences(args.reference_size, seed=rng_seed, frames=frames)


def _projection(args) -> int | None:
    """The keyframe projection window: as given; off for --raw-keyframes (the network alone);
    else None (the pipeline's default)."""
    if args.keyframe_projection is not None:
        return args.keyframe_projection
    return 0 if args.raw_keyframes else None


def _sizes(args):
    """ProtocolSizes from --quick and --size NAME=N overrides (None: the runner's default)."""
    import dataclasses

    from cinecam.eval.protocols import QUICK_SIZES, ProtocolSizes

    if not args.size:
        return None
    base = QUICK_SIZES if args.quick else ProtocolSizes()
    fields = {f.name: f.type for f in dataclasses.fields(ProtocolSizes)}
    changes = {}
    for item in args.size:
        name, _, value = item.partition("=")
        if name not in fields or name == "guidances":
            raise InputError(f"--size {item}: unknown size {name!r}; known: {', '.join(fields)}")
        try:
            changes[name] = int(value)
        except ValueError:
            raise InputError(f"--size {item}: expected NAME=INTEGER") from None
        if changes[name] <= 0:
            raise InputError(f"--size {item}: must be positive")
    return dataclasses.replace(base, **changes)


def pipeline_generate_fn(
    checkpoint: str,
    device: str = "cpu",
    steps: int | None = None,
    keyframe_mode: str = "condition",
    batch: int = 256,
    sampler: str = "dpmpp",
    guidance: float | None = None,
    snap_keyframes: bool = True,
    keyframe_projection: int | None = None,
    seam_filter: float | None = None,
    guidance_interval: tuple[float, float] | None = None,
    guidance_start: tuple[float, float] | None = None,
):
    """A :class:`cinecam.eval.protocols.GenerateFn` sampling a trained cinecam model.

    ``guidance=None`` uses the model's recorded default; each call seeds its own
    ``torch.Generator``; prompts are sampled ``batch`` at a time. ``keyframe_mode="inpaint"``
    gives the paper's inpainting baseline.
    """
    from cinecam.pipeline import DEFAULT_STEPS, CameraPipeline, as_generate_fn
    from cinecam.text.cache import EmbeddingCache

    pipe = CameraPipeline.from_pretrained(checkpoint, device=device, cache=EmbeddingCache())
    if guidance is not None:
        pipe.info["default_guidance"] = float(guidance)
    if guidance_interval is not None:
        pipe.info["default_guidance_interval"] = list(guidance_interval)
    if guidance_start is not None:
        pipe.info["default_guidance_start"] = list(guidance_start)
    steps = DEFAULT_STEPS if steps is None else steps
    if not 1 <= steps <= pipe.schedule.num_train_steps:  # before the classifier and data load
        raise InputError(f"--steps must be in [1, {pipe.schedule.num_train_steps}], got {steps}")
    seam_filter = pipe.seam_filter_frames(seam_filter)
    generate = as_generate_fn(
        pipe,
        steps=steps,
        sampler=sampler,
        keyframe_mode=keyframe_mode,
        batch_size=batch,
        snap_keyframes=snap_keyframes,
        keyframe_projection=keyframe_projection,
        seam_filter=seam_filter,
    )
    generate.frames = pipe.frames
    generate.settings = {  # recorded in the report: what produced its figures
        "sampler": sampler,
        "steps": steps,
        "guidance": pipe.default_guidance,
        "guidance_interval": list(pipe.default_guidance_interval),
        "guidance_start": list(pipe.default_guidance_start),
        "seam_filter": seam_filter,
        "keyframe_mode": keyframe_mode,
        "snap_keyframes": snap_keyframes,
    }
    generate.name = f"cinecam ({keyframe_mode})"
    return generate


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from cinecam.atomic import check_output_path
    from cinecam.eval.classifier import load_classifier
    from cinecam.eval.report import write_report

    outs = [check_output_path(o) for o in args.out]
    for out in outs:
        if out.suffix.lower() not in (".md", ".json"):
            raise InputError(f"--out {out}: report files end in .md or .json")
    if args.replications < 1:
        raise InputError(f"--replications must be >= 1, got {args.replications}")
    if args.threads is not None:
        import torch

        torch.set_num_threads(max(1, args.threads))
    rng = np.random.default_rng(args.seed)
    if args.trajectories is not None:
        from cinecam.eval.protocols import score_set
        from cinecam.eval.sets import read_trajectory_set

        tset = read_trajectory_set(args.trajectories, args.labels)
        classifier = load_classifier(args.classifier)
        real = _reference(args, tset.local.shape[1], args.seed + 7919)
        results = score_set(
            tset.local,
            tset.labels,
            classifier,
            rng,
            real=real,
            fps=tset.fps,
            replications=args.replications,
            name=str(args.trajectories),
        )
        for out in outs:
            write_report(results, out)
            print(f"wrote {out} ({len(tset.local)} trajectories, {tset.local.shape[1]} frames)")
        return 0

    names = _protocol_names(args.protocol)
    sizes = _sizes(args)
    if args.labels is not None:
        raise InputError("--labels applies to --trajectories only")
    from cinecam.diffusion.guidance import parse_guidance_interval, parse_guidance_start
    from cinecam.eval.protocols import run_protocol

    generate_fn = pipeline_generate_fn(
        args.checkpoint,
        args.device,
        args.steps,
        args.keyframe_mode,
        sampler=args.sampler,
        guidance=args.guidance,
        snap_keyframes=not args.raw_keyframes,
        keyframe_projection=_projection(args),
        seam_filter=args.seam_filter,
        guidance_interval=(
            None
            if args.guidance_interval is None
            else parse_guidance_interval(args.guidance_interval)
        ),
        guidance_start=(
            None if args.guidance_start is None else parse_guidance_start(args.guidance_start)
        ),
    )
    if args.raw_keyframes:
        generate_fn.name += ", raw keyframes"
    if args.keyframe_projection is not None:
        generate_fn.name += (
            f", projected over {args.keyframe_projection} frames"
            if args.keyframe_projection
            else ", no projection"
        )
    if args.seam_filter is not None:
        generate_fn.name += (
            f", seam filter {args.seam_filter:g}" if args.seam_filter else ", no seam filter"
        )
    frames = int(getattr(generate_fn, "frames", 60))
    classifier = load_classifier(args.classifier)
    real = _reference(args, frames, args.seed + 7919)
    if real is None:
        raise InputError("protocols need real data: pass --data DIR or --reference-size N")
    results = []
    for name in names:
        results.append(
            run_protocol(
                name,
                generate_fn,
                real,
                classifier,
                rng,
                quick=args.quick,
                replications=args.replications,
                sizes=sizes,
                method=str(getattr(generate_fn, "name", args.checkpoint)),
            )
        )
        results[-1]["sampling"] = dict(getattr(generate_fn, "settings", {}))
        print(f"{name}: done", flush=True)
    for out in outs:
        write_report(results, out)
        print(f"wrote {out} ({len(results)} protocols)")
    return 0

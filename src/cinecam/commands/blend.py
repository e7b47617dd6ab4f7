"""``cinecam blend``: interpolate between two shot descriptions with keyframes held."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub) -> None:
    from cinecam.commands.generate import add_model_args

    p = sub.add_parser("blend", help="blend two prompts (latent interpolation, paper §4.3)")
    p.add_argument("prompt_a")
    p.add_argument("prompt_b")
    p.add_argument(
        "--weights",
        "--blend-steps",
        dest="weights",
        default="0,0.2,0.4,0.6,0.8,1",
        help="comma-separated blend weights in [0, 1] (default 0,0.2,...,1)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        help="output file; single-shot formats get one file per weight (name-w0.20.json)",
    )
    p.add_argument("--start-keyframe", help="x,y,z,px,py held by every blend")
    p.add_argument("--end-keyframe", help="x,y,z,px,py held by every blend")
    add_model_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.commands.generate import (
        cli_cache,
        parse_keyframe,
        sampling_from_args,
        validate_common,
    )
    from cinecam.errors import InputError
    from cinecam.export import BATCH_EXPORTERS, exporter_for, write_trajectories, write_trajectory
    from cinecam.pipeline import CameraPipeline, blend

    validate_common(args)
    try:
        weights = [float(w) for w in args.weights.split(",") if w.strip()]
    except ValueError:
        raise InputError(
            f"--weights: expected comma-separated numbers, got {args.weights!r}"
        ) from None
    if not weights:
        raise InputError("--weights: no weights given")
    start = parse_keyframe(args.start_keyframe, "--start-keyframe") if args.start_keyframe else None
    end = parse_keyframe(args.end_keyframe, "--end-keyframe") if args.end_keyframe else None
    out = Path(args.output)
    exporter_for(out)
    batch = out.suffix.lower() in BATCH_EXPORTERS
    files = [out] if batch else [out.with_name(f"{out.stem}-w{w:.2f}{out.suffix}") for w in weights]
    for f in files:
        check_output_path(f, args.overwrite)
    with OutputSet(files, overwrite=args.overwrite):
        pipe = CameraPipeline.from_pretrained(
            args.model, text_encoder_path=args.text_encoder_path, cache=cli_cache()
        )
        results = blend(
            pipe,
            args.prompt_a,
            args.prompt_b,
            weights,
            seed=args.seed,
            start_keyframe=start,
            end_keyframe=end,
            sampling=sampling_from_args(args, pipe),
            fps=args.fps,
            character_height=args.character_height,
        )
        trajs = [t for _, t in results]
        if batch:
            write_trajectories(trajs, out)
        else:
            for t, f in zip(trajs, files):
                write_trajectory(t, f)
    print("wrote " + ", ".join(str(f) for f in files))
    return 0

"""``cinecam blend``: interpolate between two shot descriptions with keyframes held."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub) -> None:
    from cinecam.commands.generate import add_keyframe_args, add_model_args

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
    add_keyframe_args(p, "every blend's first frame", "every blend's last frame")
    add_model_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import math

    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.commands.generate import (
        cli_cache,
        keyframes_from_args,
        sampling_from_args,
        validate_common,
    )
    from cinecam.errors import InputError

    # every check that needs no model comes before torch is imported
    validate_common(args)
    try:
        weights = [float(w) for w in args.weights.split(",") if w.strip()]
    except ValueError:
        raise InputError(
            f"--weights: expected comma-separated numbers, got {args.weights!r}"
        ) from None
    if not weights:
        raise InputError("--weights: no weights given")
    for w in weights:
        if not (math.isfinite(w) and 0.0 <= w <= 1.0):
            raise InputError(f"blend weight {w} is outside [0, 1]")
    for name, prompt in (("first", args.prompt_a), ("second", args.prompt_b)):
        if not prompt.strip():
            raise InputError(f"the {name} prompt is empty: describe the shot")
    start, end = keyframes_from_args(args)
    from cinecam.commands.progress import Progress
    from cinecam.export import BATCH_EXPORTERS, exporter_for, write_trajectories, write_trajectory
    from cinecam.pipeline import CameraPipeline, blend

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
        sampling = sampling_from_args(args, pipe)
        with Progress("blending", total=len(weights) * sampling.steps) as bar:
            results = blend(
                pipe,
                args.prompt_a,
                args.prompt_b,
                weights,
                seed=args.seed,
                start_keyframe=start,
                end_keyframe=end,
                sampling=sampling,
                fps=args.fps,
                character_height=args.character_height,
                progress=bar.steps,
            )
        trajs = [t for _, t in results]
        if batch:
            write_trajectories(trajs, out)
        else:
            for t, f in zip(trajs, files):
                write_trajectory(t, f)
    print("wrote " + ", ".join(str(f) for f in files))
    return 0

"""``cinecam convert IN -o OUT``: between the paper's text format and cinecam JSON / NPZ.

Formats follow the file extensions (input .txt / .json / .npz; output any of
:data:`cinecam.export.EXPORTERS`). The camera and character options describe a .txt input, which
carries none of its own; given with a .json / .npz input they replace the stored values. The
character is a static pose or a track file (``--character-track`` .json / .csv / .bvh, see
:mod:`cinecam.geometry.tracks`); ``--smooth`` applies :mod:`cinecam.geometry.smoothing`.
``--sample K`` keeps only sample K (from 1) of a batch file.
"""

from __future__ import annotations

import argparse
import math

from cinecam.atomic import OutputSet, check_output_path
from cinecam.commands.character import (
    add_character_args,
    check_character_args,
    parse_position,
    track_from_args,
)
from cinecam.errors import InputError

__all__ = ["parse_aspect", "parse_position", "register", "run"]


def parse_aspect(text: str) -> float:
    """``"16:9"``, ``"16/9"`` or ``"1.778"`` -> width / height."""
    value = text.strip()
    try:
        for sep in (":", "/"):
            if sep in value:
                w, h = value.split(sep)
                result = float(w) / float(h)
                break
        else:
            result = float(value)
    except (ValueError, ZeroDivisionError):
        raise InputError(f"--aspect: {text!r} is not a ratio like 16:9 or 1.778") from None
    if not (math.isfinite(result) and result > 0):
        raise InputError(f"--aspect: {text!r} must be a positive ratio")
    return result


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "convert",
        help="convert trajectories between the paper's text format and cinecam JSON / NPZ",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument(
        "input", metavar="IN", help="input file: .txt (x y z px py per line), .json, .npz"
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output: .json, .npz, .txt, .csv, .glb, .gltf, .usda, .usdc, .chan, "
        "*transforms.json, .kitti, .fbx (needs Blender)",
    )
    p.add_argument(
        "--sample",
        type=int,
        default=None,
        metavar="K",
        help="write only sample K of a batch file (numbered from 1); default: every sample",
    )
    p.add_argument("--fov", type=float, default=None, help="vertical field of view, degrees (45)")
    p.add_argument("--aspect", default=None, help="image width:height, e.g. 16:9 or 1.778 (16:9)")
    p.add_argument("--fps", type=float, default=None, help="frames per second (30)")
    p.add_argument(
        "--character-height", type=float, default=None, help="character height, metres (1.8)"
    )
    add_character_args(p)
    p.add_argument(
        "--smooth",
        type=float,
        default=None,
        metavar="SECONDS",
        help="smooth the camera in world space over about SECONDS (for a moving character); "
        "keeps the first and last frames and the framing within --smooth-tolerance",
    )
    p.add_argument(
        "--smooth-tolerance",
        type=float,
        default=0.01,
        metavar="SCREEN",
        help="largest head framing error allowed by --smooth, normalised screen units (0.01)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace OUT if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from cinecam.data.trajectory import with_params
    from cinecam.export import (
        exporter_for,
        output_files,
        read_trajectories,
        select_sample,
        write_trajectories,
    )

    # Everything about the output and the flags is checked before any reading or writing.
    out = check_output_path(args.output, overwrite=args.overwrite)
    exporter_for(out)
    files = output_files(out)  # with a format's companions (KITTI's intrinsics file)
    for f in files[1:]:
        check_output_path(f, overwrite=args.overwrite)
    aspect = parse_aspect(args.aspect) if args.aspect is not None else None
    check_character_args(args)
    for flag, value in (
        ("--fps", args.fps),
        ("--character-height", args.character_height),
        ("--fov", args.fov),
        ("--smooth-tolerance", args.smooth_tolerance),
    ):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"{flag}: {value} must be a positive number")
    if args.fov is not None and not args.fov < 180:
        raise InputError(f"--fov: {args.fov} degrees must be below 180")
    if args.sample is not None and args.sample < 1:
        raise InputError(f"--sample {args.sample}: samples are numbered from 1")
    if args.smooth is not None and not (math.isfinite(args.smooth) and args.smooth >= 0):
        raise InputError(f"--smooth: {args.smooth} must be a number of seconds >= 0")

    with OutputSet(files, overwrite=args.overwrite):
        trajs = read_trajectories(
            args.input,
            fps=args.fps,
            fov_deg=args.fov,
            aspect=aspect,
            character_height=args.character_height,
        )
        if args.sample is not None:
            trajs = [select_sample(trajs, args.sample, args.input)]
        trajs = [
            with_params(t, track=track_from_args(args, t.n_frames, t.fps, t.character_height))
            for t in trajs
        ]
        reports = []
        if args.smooth:
            from cinecam.geometry.smoothing import SmoothingConfig, smooth_trajectory

            config = SmoothingConfig(
                strength_s=args.smooth, framing_tolerance=args.smooth_tolerance
            )
            pairs = [smooth_trajectory(t, config) for t in trajs]
            trajs, reports = [p[0] for p in pairs], [p[1] for p in pairs]
        write_trajectories(trajs, out)
    frames = sum(t.n_frames for t in trajs)
    noun = "trajectory" if len(trajs) == 1 else "trajectories"
    also = "".join(f" and {f}" for f in files[1:])
    print(f"wrote {out}{also} ({len(trajs)} {noun}, {frames} frames)")
    for b, r in enumerate(reports):
        print(
            f"smoothing {b}: jerk {r.jerk_before.position_m_s3:.3g} -> "
            f"{r.jerk_after.position_m_s3:.3g} m/s^3 (position), "
            f"{r.jerk_before.direction_s3:.3g} -> {r.jerk_after.direction_s3:.3g} 1/s^3 (view); "
            f"aim smoothing {r.aim_strength_s:.3g} s, framing error {r.max_framing_error:.3g}"
        )
    return 0

"""``cinecam generate``: camera trajectories from a shot description."""

from __future__ import annotations

import argparse
import difflib
import math
from pathlib import Path

from cinecam.commands.sampling import (
    add_sampling_args,
    check_sampling_file,
    sampling_from_args,
)


def add_model_args(p: argparse.ArgumentParser) -> None:
    """Flags shared by generate, blend and sequence."""
    p.add_argument(
        "--model",
        default=None,
        help="shipped model name (cinecam-300, cinecam-60), run folder or checkpoint file",
    )
    add_sampling_args(p)
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--fps", type=float, default=30.0, help="frames per second of the output (default 30)"
    )
    p.add_argument(
        "--character-height",
        type=float,
        default=1.8,
        help="character height in metres (default 1.8)",
    )
    p.add_argument(
        "--text-encoder-path", default=None, help="local folder of the CLIP weights for clip models"
    )
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    from cinecam.commands.character import add_character_args

    add_character_args(p)


def register(sub) -> None:
    p = sub.add_parser("generate", help="generate camera trajectories from a shot description")
    p.add_argument(
        "prompt", nargs="?", default=None, help='e.g. "The camera pushes in. Low angle."'
    )
    p.add_argument(
        "-o",
        "--output",
        action="append",
        required=True,
        help="output file; the extension picks the format (repeat for several)",
    )
    p.add_argument(
        "--num-samples", type=int, default=1, help="trajectories to generate (default 1)"
    )
    length = p.add_mutually_exclusive_group()
    length.add_argument("--seconds", type=float, help="shot length in seconds")
    length.add_argument("--frames", type=int, help="shot length in frames")
    p.add_argument(
        "--trim",
        action="store_true",
        help="cut each sample where its motion ends (drop the detected static padding)",
    )
    p.add_argument(
        "--start-keyframe", help="x,y,z,px,py of the first frame (local, character heights)"
    )
    p.add_argument("--end-keyframe", help="x,y,z,px,py of the last frame")
    p.add_argument("--keyframes", help='JSON/YAML file {"start": [x,y,z,px,py], "end": [...]}')
    p.add_argument("--reference-image", nargs="+", help="frames of a reference clip (clip models)")
    p.add_argument(
        "--smooth",
        type=float,
        metavar="SECONDS",
        help="smooth the camera in world space (for a moving character)",
    )
    add_model_args(p)
    p.set_defaults(func=run)


def cli_cache():
    """The on-disk embedding cache ($CINECAM_CACHE or ~/.cache/cinecam), or None if unusable."""
    from cinecam.text.cache import EmbeddingCache

    try:
        return EmbeddingCache()
    except OSError:
        return None


def parse_keyframe(text: str, name: str):
    from cinecam.errors import InputError
    from cinecam.pipeline import check_keyframe

    parts = [s for s in str(text).replace(" ", ",").split(",") if s]
    try:
        values = [float(s) for s in parts]
    except ValueError:
        raise InputError(f"{name}: expected 5 numbers x,y,z,px,py, got {text!r}") from None
    return check_keyframe(values, name)


def read_keyframes_file(path: str) -> dict:
    """{"start": [...], "end": [...]} from JSON or YAML; one-line errors name the file."""
    from cinecam.errors import InputError
    from cinecam.pipeline import check_keyframe
    from cinecam.structured_files import read_json_or_yaml

    data = read_json_or_yaml(path, "keyframes file")
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping with 'start' and/or 'end'")
    out = {}
    for key, value in data.items():
        if key not in ("start", "end"):
            hint = difflib.get_close_matches(str(key), ["start", "end"], n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise InputError(f"{path}: unknown key {key!r}{extra}; expected 'start' and/or 'end'")
        if isinstance(value, dict):
            try:
                value = [value[k] for k in ("x", "y", "z", "px", "py")]
            except KeyError as exc:
                raise InputError(f"{path}: {key} keyframe lacks {exc.args[0]!r}") from None
        try:
            out[key] = check_keyframe([float(v) for v in value], f"{path}: {key} keyframe")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{path}: {key} keyframe must be 5 numbers x,y,z,px,py") from None
    if not out:
        raise InputError(f"{path}: no 'start' or 'end' keyframe")
    return out


def output_paths(outputs: list[str], n: int, overwrite: bool) -> list[list[Path]]:
    """Per output argument, the files to write: one, or one per sample for single-shot formats."""
    from cinecam.atomic import check_output_path
    from cinecam.export import BATCH_EXPORTERS, exporter_for

    plan = []
    for out in outputs:
        path = Path(out)
        exporter_for(path)
        if n == 1 or path.suffix.lower() in BATCH_EXPORTERS:
            files = [path]
        else:
            files = [path.with_name(f"{path.stem}-{i:03d}{path.suffix}") for i in range(n)]
        for f in files:
            check_output_path(f, overwrite)
        plan.append(files)
    return plan


def write_outputs(trajs: list, plan: list[list[Path]]) -> list[Path]:
    from cinecam.export import BATCH_EXPORTERS, write_trajectories, write_trajectory

    written = []
    for files in plan:
        if len(files) == 1 and files[0].suffix.lower() in BATCH_EXPORTERS and len(trajs) > 1:
            write_trajectories(trajs, files[0])
        elif len(files) == 1:
            write_trajectory(trajs[0], files[0])
        else:
            for traj, f in zip(trajs, files):
                write_trajectory(traj, f)
        written.extend(files)
    return written


def validate_common(args) -> None:
    from cinecam.errors import InputError

    if args.steps is not None and args.steps <= 0:
        raise InputError(f"--steps must be positive, got {args.steps}")
    if not 0 <= args.seed < 2**63:  # torch.Generator.manual_seed takes a 64-bit integer
        raise InputError(f"--seed must be an integer in [0, 2**63), got {args.seed}")
    if args.guidance is not None and (not math.isfinite(args.guidance) or args.guidance < 0):
        raise InputError(f"--guidance must be a finite number >= 0, got {args.guidance}")
    if not (math.isfinite(args.fps) and 0 < args.fps <= 1000):
        raise InputError(f"--fps must be in (0, 1000], got {args.fps}")
    if not (math.isfinite(args.character_height) and 0.05 <= args.character_height <= 100):
        raise InputError(
            f"--character-height must be in [0.05, 100] metres, got {args.character_height}"
        )
    check_sampling_file(args)


#: Largest framing change ``--smooth`` allows, screen units (``cinecam convert --smooth`` takes
#: its own ``--smooth-tolerance``).
SMOOTH_TOLERANCE = 0.01


def smooth_all(trajs: list, seconds: float, tolerance: float = SMOOTH_TOLERANCE) -> list:
    from cinecam.errors import InputError
    from cinecam.geometry.smoothing import SmoothingConfig, smooth_trajectory

    if not (math.isfinite(seconds) and seconds >= 0):
        raise InputError(f"--smooth must be a number of seconds >= 0, got {seconds}")
    out = []
    for traj in trajs:
        smoothed, res = smooth_trajectory(
            traj, SmoothingConfig(strength_s=seconds, framing_tolerance=tolerance)
        )
        smoothed.extra["smoothing"] = {
            "strength_s": res.strength_s,
            "max_framing_error": res.max_framing_error,
            "jerk_before": res.jerk_before.position_m_s3,
            "jerk_after": res.jerk_after.position_m_s3,
        }
        print(
            f"smoothing: position jerk {res.jerk_before.position_m_s3:.3g} -> {res.jerk_after.position_m_s3:.3g} m/s^3, "
            f"framing within {res.max_framing_error:.3g}"
        )
        out.append(smoothed)
    return out


def requested_frames(args, model_frames: int) -> int | None:
    from cinecam.errors import InputError

    if args.frames is not None:
        frames = args.frames
    elif args.seconds is not None:
        if not math.isfinite(args.seconds) or args.seconds <= 0:
            raise InputError(f"--seconds must be positive, got {args.seconds}")
        frames = args.seconds * args.fps
        frames = int(round(frames)) if frames < 1e9 else model_frames + 1  # 1e308 s: too long
    else:
        return None
    if frames < 2:
        raise InputError(f"shot length must be at least 2 frames, got {frames}")
    if frames > model_frames:
        raise InputError(
            f"shot length {frames} frames is more than the model supports ({model_frames}); "
            "use `cinecam sequence` to chain shots"
        )
    return frames


def run(args: argparse.Namespace) -> int:
    from cinecam.errors import InputError
    from cinecam.pipeline import CameraPipeline

    validate_common(args)
    if args.num_samples <= 0 or args.num_samples > 1024:
        raise InputError(f"--num-samples must be in [1, 1024], got {args.num_samples}")
    if args.prompt is None and not args.reference_image:
        raise InputError("give a prompt (or --reference-image for clip models)")
    start = parse_keyframe(args.start_keyframe, "--start-keyframe") if args.start_keyframe else None
    end = parse_keyframe(args.end_keyframe, "--end-keyframe") if args.end_keyframe else None
    if args.keyframes:
        kfs = read_keyframes_file(args.keyframes)
        start = kfs.get("start", start)
        end = kfs.get("end", end)
    from cinecam.commands.character import check_character_args, track_from_args

    check_character_args(args)
    plan = output_paths(args.output, args.num_samples, args.overwrite)
    from cinecam.atomic import OutputSet

    with OutputSet([f for files in plan for f in files], overwrite=args.overwrite):
        pipe = CameraPipeline.from_pretrained(
            args.model, text_encoder_path=args.text_encoder_path, cache=cli_cache()
        )
        frames = requested_frames(args, pipe.output_frames(args.fps))
        track = track_from_args(
            args, frames or pipe.output_frames(args.fps), args.fps, args.character_height
        )
        kw = dict(
            num_samples=args.num_samples,
            sampling=sampling_from_args(args, pipe),
            start_keyframe=start,
            end_keyframe=end,
            frames=frames,
            fps=args.fps,
            character_height=args.character_height,
            seed=args.seed,
            track=track,
            trim=args.trim,
        )
        if args.reference_image:
            trajs = pipe.from_reference_images(args.reference_image, prompt=args.prompt, **kw)
        else:
            if not args.prompt or not args.prompt.strip():
                raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
            trajs = pipe(args.prompt, **kw)
        if args.smooth is not None:
            trajs = smooth_all(trajs, args.smooth)
        written = write_outputs(trajs, plan)
    if trajs and trajs[0].extra.get("clauses"):  # how the text front end read the prompt
        print("read as: " + " | ".join(trajs[0].extra["clauses"]))
    for traj in trajs[:8]:
        retimed = traj.extra.get("retimed")
        note = f" (motion retimed from {retimed['from_frames']} frames)" if retimed else ""
        if traj.extra.get("trimmed"):
            note += f" (static padding trimmed from {traj.extra['trimmed']['from_frames']} frames)"
        print(
            f"sample {traj.extra['sample_index']}: {traj.n_frames} frames, motion {traj.motion_length} frames{note}"
        )
    print("wrote " + ", ".join(str(w) for w in written))
    return 0

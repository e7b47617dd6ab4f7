"""``cinecam generate``: camera trajectories from a shot description.

Keyframes pin the first / last frame: ``--start-keyframe x,y,z,px,py`` (local numbers,
character heights and screen units) with the lens optionally pinned too (``,fov,roll``: 7
numbers, degrees), ``--start-framing close_up,low,front,left`` (shot words, as the studio's
pickers: scale, angle, view, screen x, optional screen y, optional ``fov=30`` / ``roll=10``) or
a ``--keyframes`` file. Everything that can be checked without the model is checked before
torch is imported; a bad value is one line and exit 2.

Samples are numbered from 1 wherever a user reads them: the summary lines (``sample 1: ...``)
and the files of single-shot formats (``shot-001.json``, ``shot-002.json``, ...).
"""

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
        "--strict",
        action="store_true",
        help="refuse a prompt with words the reader does not understand or the model cannot make",
    )
    add_keyframe_args(p, "the first frame", "the last frame")
    p.add_argument(
        "--keyframes",
        metavar="FILE",
        help='JSON/YAML file {"start": [x,y,z,px,py(,fov,roll)], "end": [...]}; a keyframe may '
        'also be named: {"x": .., "y": .., "z": .., "px": .., "py": .., "fov_deg": .., '
        '"roll_deg": ..}',
    )
    p.add_argument("--reference-image", nargs="+", help="frames of a reference clip (clip models)")
    p.add_argument(
        "--smooth",
        type=float,
        metavar="SECONDS",
        help="smooth the camera in world space (for a moving character)",
    )
    add_model_args(p)
    p.set_defaults(func=run)


def add_keyframe_args(p: argparse.ArgumentParser, start_what: str, end_what: str) -> None:
    """``--start-keyframe`` / ``--start-framing`` (one or the other) and the same for the end."""
    for end, what in (("start", start_what), ("end", end_what)):
        g = p.add_mutually_exclusive_group()
        g.add_argument(
            f"--{end}-keyframe",
            metavar="X,Y,Z,PX,PY[,FOV,ROLL]",
            help=f"{what} as 5 or 7 numbers: the camera in the character's local frame "
            "(character heights), the head on screen (the image is [-1, 1]), optionally the vertical field "
            "of view and the roll (degrees)",
        )
        g.add_argument(
            f"--{end}-framing",
            metavar="WORDS",
            help=f"{what} in shot words, comma-separated: scale, angle, view, screen x, "
            "optionally screen y, fov=DEG, roll=DEG; e.g. close_up,low,front,left",
        )


def cli_cache():
    """The on-disk embedding cache ($CINECAM_CACHE or ~/.cache/cinecam), or None if unusable."""
    from cinecam.text.cache import EmbeddingCache

    try:
        return EmbeddingCache()
    except OSError:
        return None


#: What a keyframe is, for messages.
KEYFRAME_FORM = "5 numbers x,y,z,px,py or 7 x,y,z,px,py,fov,roll"
#: A named keyframe's keys: the five local numbers, then the lens (optional, degrees).
KEYFRAME_KEYS = ("x", "y", "z", "px", "py")
LENS_KEYS = ("fov_deg", "roll_deg")


def keyframe_numbers(text: str, name: str) -> list[float]:
    """``"x,y,z,px,py[,fov,roll]"`` (commas and/or spaces) -> its numbers, unchecked.

    Raises:
        InputError: a part is not a number.
    """
    from cinecam.errors import InputError

    parts = [s for s in str(text).replace(" ", ",").split(",") if s]
    try:
        return [float(s) for s in parts]
    except ValueError:
        raise InputError(f"{name}: expected {KEYFRAME_FORM}, got {text!r}") from None


def parse_keyframe(text: str, name: str):
    """A ``--start-keyframe`` value -> float64 (5,) or (7,), checked by
    :func:`cinecam.pipeline.inputs.check_keyframe`."""
    numbers = keyframe_numbers(text, name)  # before the import: it needs torch
    from cinecam.pipeline.inputs import check_keyframe

    return check_keyframe(numbers, name)


def parse_framing(text: str, name: str):
    """A ``--start-framing`` value (shot words) -> float64 (5,) or (7,) by
    :func:`cinecam.pipeline.inputs.framing_keyframe`; its errors name ``name``."""
    from cinecam.pipeline.inputs import framing_keyframe

    return framing_keyframe(text, name)


def keyframes_from_args(args) -> tuple:
    """(start, end) keyframes from ``--start-keyframe`` / ``--start-framing`` / ``--keyframes``
    and the same for the end (None where none is given); a frame given twice (a flag and the
    file) is an error."""
    from cinecam.errors import InputError

    out = {}
    for end in ("start", "end"):
        numbers, words = (
            getattr(args, f"{end}_keyframe", None),
            getattr(args, f"{end}_framing", None),
        )
        if numbers is not None:
            out[end] = parse_keyframe(numbers, f"--{end}-keyframe")
        elif words is not None:
            out[end] = parse_framing(words, f"--{end}-framing")
    if getattr(args, "keyframes", None):
        for end, kf in read_keyframes_file(args.keyframes).items():
            if end in out:
                raise InputError(
                    f"--keyframes {args.keyframes} gives the {end} keyframe and so does "
                    f"--{end}-keyframe/--{end}-framing: give it once"
                )
            out[end] = kf
    return out.get("start"), out.get("end")


def read_keyframes_file(path: str) -> dict:
    """{"start": (5,) or (7,), "end": ...} from a JSON or YAML file; one-line errors name it.

    Each keyframe is a list of 5 numbers (x, y, z, px, py) or 7 (with fov, roll in degrees), or
    a mapping with the keys x, y, z, px, py and optionally fov_deg and roll_deg (a missing one of
    the two is the default lens: :data:`cinecam.geometry.conventions.DEFAULT_FOV_DEG`, roll 0),
    checked by :func:`cinecam.pipeline.inputs.check_keyframe`.
    """
    from cinecam.errors import InputError
    from cinecam.pipeline.inputs import check_keyframe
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
            value = _named_keyframe(value, f"{path}: {key} keyframe")
        try:
            numbers = [float(v) for v in value]
        except (TypeError, ValueError):
            raise InputError(f"{path}: {key} keyframe must be {KEYFRAME_FORM}") from None
        out[key] = check_keyframe(numbers, f"{path}: {key} keyframe")
    if not out:
        raise InputError(f"{path}: no 'start' or 'end' keyframe")
    return out


def _named_keyframe(value: dict, where: str) -> list:
    """A named keyframe's values in order: the five local numbers, and the lens (fov_deg,
    roll_deg) when either is given (the other: the default lens)."""
    from cinecam.errors import InputError
    from cinecam.geometry.conventions import DEFAULT_FOV_DEG

    known = (*KEYFRAME_KEYS, *LENS_KEYS)
    for k in value:
        if k not in known:
            hint = difflib.get_close_matches(str(k), known, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise InputError(f"{where}: unknown key {k!r}{extra}; expected {', '.join(known)}")
    missing = [k for k in KEYFRAME_KEYS if k not in value]
    if missing:
        raise InputError(f"{where} lacks {missing[0]!r}")
    out = [value[k] for k in KEYFRAME_KEYS]
    if any(k in value for k in LENS_KEYS):
        out += [value.get("fov_deg", DEFAULT_FOV_DEG), value.get("roll_deg", 0.0)]
    return out


def output_paths(outputs: list[str], n: int, overwrite: bool) -> list[list[Path]]:
    """Per output argument, the files to write: one, or one per sample for single-shot formats
    (``NAME-001.ext`` for sample 1, ...)."""
    from cinecam.atomic import check_output_path
    from cinecam.export import BATCH_EXPORTERS, exporter_for, output_files

    plan = []
    for out in outputs:
        path = Path(out)
        exporter_for(path)
        if n == 1 or path.suffix.lower() in BATCH_EXPORTERS:
            files = [path]
        else:
            files = [path.with_name(f"{path.stem}-{i:03d}{path.suffix}") for i in range(1, n + 1)]
        for f in files:
            for companion in output_files(f):  # with a format's companions (KITTI's K file)
                check_output_path(companion, overwrite)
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
    """The checks of :func:`add_model_args`' flags that need no model (nor torch, unless a
    ``--sampling-config`` file is given)."""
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


def requested_frames(args, model_frames: int | None) -> int | None:
    """Frames of ``--frames`` / ``--seconds`` at ``--fps`` (None: the model's full length).

    With ``model_frames`` None only the checks that need no model run (positive, at least 2
    frames); with it, a shot longer than the model's is refused too.
    """
    from cinecam.errors import InputError

    if args.frames is not None:
        frames = args.frames
    elif args.seconds is not None:
        if not math.isfinite(args.seconds) or args.seconds <= 0:
            raise InputError(f"--seconds must be positive, got {args.seconds}")
        frames = args.seconds * args.fps
        frames = int(round(frames)) if frames < 1e9 else 10**9  # 1e308 s: too long for any model
    else:
        return None
    if frames < 2:
        raise InputError(f"shot length must be at least 2 frames, got {frames}")
    if model_frames is not None and frames > model_frames:
        raise InputError(
            f"shot length {frames} frames is more than the model supports ({model_frames}); "
            "use `cinecam sequence` to chain shots"
        )
    return frames


def read_for(args: argparse.Namespace, pipe):
    """The prompt reader's reading of ``args.prompt`` for the model's grammar
    (:func:`cinecam.text.reader.read_prompt`), or None without a prompt; with ``--strict`` a
    prompt with ignored or unsupported words is refused (one line, exit 2, nothing written)."""
    if not args.prompt:
        return None
    from cinecam.text.reader import read_prompt

    reading = read_prompt(args.prompt, grammar=pipe.grammar)
    if args.strict:
        reading.check_strict()
    return reading


def check_args(args: argparse.Namespace) -> tuple:
    """Every check of ``generate``'s flags that needs no model, before torch is imported
    (keyframes last: :mod:`cinecam.pipeline.inputs` checks them). Returns (start, end)
    keyframes, each None or float64 (5,) / (7,)."""
    from cinecam.commands.character import check_character_args
    from cinecam.errors import InputError

    validate_common(args)
    if args.num_samples <= 0 or args.num_samples > 1024:
        raise InputError(f"--num-samples must be in [1, 1024], got {args.num_samples}")
    if args.prompt is None and not args.reference_image:
        raise InputError("give a prompt (or --reference-image for clip models)")
    if not args.reference_image and not args.prompt.strip():
        raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
    requested_frames(args, None)
    if args.smooth is not None and not (math.isfinite(args.smooth) and args.smooth >= 0):
        raise InputError(f"--smooth must be a number of seconds >= 0, got {args.smooth}")
    check_character_args(args)
    return keyframes_from_args(args)


def motion_summary(traj) -> str:
    """How the sample moves, as the summary line says it.

    ``traj.motion_length`` counts the frames of motion RELATIVE TO THE CHARACTER (the local
    frames'); with a character that walks, a camera locked to it has none but travels with it,
    so the line then says so and gives the camera's path length in world metres.
    """
    import numpy as np

    track = traj.track
    walks = (
        track is not None
        and not track.is_static
        and float(np.ptp(track.head, axis=0).max()) > 0.01  # head moves more than 1 cm
    )
    if not walks:
        return f"motion {traj.motion_length} frames"
    position = traj.world().position  # (F, 3) metres
    metres = float(np.linalg.norm(np.diff(position, axis=0), axis=-1).sum())
    if traj.motion_length == 0:
        return f"camera moves with the character for the whole shot ({metres:.2f} m in the world)"
    return (
        f"motion {traj.motion_length} frames relative to the character, {metres:.2f} m in the world"
    )


def run(args: argparse.Namespace) -> int:
    start, end = check_args(args)
    plan = output_paths(args.output, args.num_samples, args.overwrite)
    from cinecam.atomic import OutputSet
    from cinecam.commands.character import track_from_args
    from cinecam.commands.progress import Progress
    from cinecam.export import output_files
    from cinecam.pipeline import CameraPipeline

    every = [c for files in plan for f in files for c in output_files(f)]
    with OutputSet(every, overwrite=args.overwrite):
        pipe = CameraPipeline.from_pretrained(
            args.model, text_encoder_path=args.text_encoder_path, cache=cli_cache()
        )
        frames = requested_frames(args, pipe.output_frames(args.fps))
        track = track_from_args(
            args, frames or pipe.output_frames(args.fps), args.fps, args.character_height
        )
        sampling = sampling_from_args(args, pipe)
        reading = read_for(args, pipe)
        with Progress("sampling", total=sampling.steps) as bar:
            kw = dict(
                num_samples=args.num_samples,
                sampling=sampling,
                start_keyframe=start,
                end_keyframe=end,
                frames=frames,
                fps=args.fps,
                character_height=args.character_height,
                seed=args.seed,
                track=track,
                trim=args.trim,
                progress=bar.steps,
                lens=None if reading is None else reading.held_lens(),
            )
            if args.reference_image:
                trajs = pipe.from_reference_images(args.reference_image, prompt=args.prompt, **kw)
            else:
                trajs = pipe(args.prompt, **kw)
        if args.smooth is not None:
            trajs = smooth_all(trajs, args.smooth)
        if reading is not None:
            for traj in trajs:
                traj.extra["reading"] = reading.to_dict()
        written = write_outputs(trajs, plan)
    if reading is not None:
        print("\n".join(reading.summary()))
    if trajs and trajs[0].extra.get("clauses"):  # the clauses the model was conditioned on
        print("conditioned on: " + " | ".join(trajs[0].extra["clauses"]))
    for number, traj in enumerate(trajs[:8], start=1):  # samples are numbered from 1
        retimed = traj.extra.get("retimed")
        note = f" (motion retimed from {retimed['from_frames']} frames)" if retimed else ""
        if traj.extra.get("trimmed"):
            note += f" (static padding trimmed from {traj.extra['trimmed']['from_frames']} frames)"
        print(f"sample {number}: {traj.n_frames} frames, {motion_summary(traj)}{note}")
    if len(trajs) > 8:
        print(f"... and {len(trajs) - 8} more samples")
    print("wrote " + ", ".join(str(w) for w in written))
    return 0

"""``cinecam preview SHOT -o shot.mp4|gif``: an overview beside the view through the camera.

Headless and CPU-only: frames are drawn by :mod:`cinecam.viz.render`; MP4 uses the ffmpeg that
imageio-ffmpeg bundles, GIF uses Pillow (see :mod:`cinecam.viz.preview`). Written atomically.
While it draws, a progress bar of the frames goes to stderr (:mod:`cinecam.commands.progress`:
when stderr is a terminal or ``CINECAM_PROGRESS=1``).
"""

from __future__ import annotations

from cinecam.commands.plot import add_input_args, check_sample, read_one
from cinecam.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "preview",
        help="render a preview video (MP4 or GIF) of a shot around a stand-in character",
        description=__doc__.split("\n\n")[0],
    )
    add_input_args(p)
    p.add_argument("-o", "--output", required=True, help="video file: .mp4 or .gif")
    p.add_argument("--size", default=None, help="WIDTHxHEIGHT, even numbers (default 1280x400)")
    p.add_argument(
        "--fps",
        type=float,
        default=None,
        help="video frame rate (default: the shot's; lower skips frames)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    check_sample(args.sample)
    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.commands.progress import Progress
    from cinecam.viz.preview import (
        DEFAULT_SIZE,
        PREVIEW_SUFFIXES,
        frame_indices,
        parse_size,
        write_preview,
    )

    path = check_output_path(args.output)
    if path.suffix.lower() not in PREVIEW_SUFFIXES:
        raise InputError(f"{path}: unknown preview type '{path.suffix}' (use .mp4 or .gif)")
    size = parse_size(args.size) if args.size else DEFAULT_SIZE
    if args.fps is not None and not (0 < args.fps <= 240):
        raise InputError(f"--fps must be in (0, 240], got {args.fps}")
    traj = read_one(args.input, args.sample)
    frames = len(frame_indices(traj.n_frames, float(traj.fps), args.fps))
    with OutputSet([path], overwrite=True), Progress("preview", frames, unit="frame") as bar:
        write_preview(traj, path, size=size, fps=args.fps, progress=bar.steps)
    print(f"wrote {path} ({size[0]}x{size[1]})")
    return 0

"""``cinecam plot SHOT -o shot.png``: top and side views of the path, the 5 local channels and
the lens.

Frustums every ``--every`` frames (each at its frame's fov and roll), the character, the first
and last frames and any requested keyframes the file records are marked; the side view looks
across the camera's main travel; the lens row plots fov (and mm on a 24 mm aperture) and roll
per frame (see :mod:`cinecam.viz.plot`). ``--sample K`` picks a batch file's K-th shot, from 1.
Written atomically.
"""

from __future__ import annotations

from cinecam.errors import InputError


def add_input_args(p, default_all: bool = False) -> None:
    """The shot argument and ``--sample K``, shared by plot, preview and view.

    Samples are numbered from 1, as in the HTML viewer and the studio (``--sample 1`` is a
    file's first trajectory). ``default_all``: without ``--sample`` the command takes every
    trajectory of the file (``view``); otherwise the first.
    """
    p.add_argument("input", metavar="SHOT", help="trajectory file: .json, .npz or .txt")
    default = "every sample" if default_all else "1"
    p.add_argument(
        "--sample",
        type=int,
        default=None,
        metavar="K",
        help=f"which trajectory of a batch file, numbered from 1 (default {default})",
    )


def check_sample(sample: int | None) -> None:
    """A one-line InputError for a ``--sample`` below 1, before the file is read (and before
    torch is imported)."""
    if sample is not None and sample < 1:
        raise InputError(f"--sample {sample}: samples are numbered from 1")


def read_samples(path: str, sample: int | None):
    """The trajectories of the file at ``path``: all of them (``sample`` None) or the one
    numbered ``sample`` (from 1) as a one-item list (:func:`cinecam.export.select_sample`:
    InputError when there is no such sample)."""
    from cinecam.export import read_trajectories, select_sample

    trajs = read_trajectories(path)
    return trajs if sample is None else [select_sample(trajs, sample, path)]


def read_one(path: str, sample: int | None):
    """Trajectory number ``sample`` (from 1; None: the first) of the file at ``path``."""
    return read_samples(path, 1 if sample is None else sample)[0]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "plot",
        help="plot a shot: top and side views with frustums, its channels and lens over time",
        description=__doc__.split("\n\n")[0],
    )
    add_input_args(p)
    p.add_argument("-o", "--output", required=True, help="image file: .png, .pdf or .svg")
    p.add_argument("--every", type=int, default=None, help="draw a frustum every N frames")
    p.add_argument("--dpi", type=int, default=100, help="PNG resolution (default 100: 1200x850)")
    p.set_defaults(func=run)


def run(args) -> int:
    check_sample(args.sample)
    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.viz.plot import save_plot

    check_output_path(args.output)
    if args.every is not None and args.every < 1:
        raise InputError(f"--every must be at least 1, got {args.every}")
    if not 20 <= args.dpi <= 600:
        raise InputError(f"--dpi must be in [20, 600], got {args.dpi}")
    traj = read_one(args.input, args.sample)
    with OutputSet([args.output], overwrite=True):  # locked; moved in at the end, or nothing
        path = save_plot(traj, args.output, every=args.every, dpi=args.dpi)
    print(f"wrote {path} ({traj.n_frames} frames)")
    return 0

"""``cinecam view SHOT --html shot.html``: a self-contained offline HTML viewer of the shot.

The file embeds the trajectories and a small canvas renderer (no network, opens from file://):
play / pause, scrub, frame counter, look through the camera, and a sample picker for a batch
(``--sample K``, from 1, writes only that sample).
"""

from __future__ import annotations

from cinecam.commands.plot import add_input_args, check_sample, read_samples


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "view",
        help="write a self-contained offline HTML viewer of a shot (or a batch of samples)",
        description=__doc__.split("\n\n")[0],
    )
    add_input_args(p, default_all=True)
    p.add_argument("--html", required=True, metavar="OUT", help="the HTML file to write")
    p.add_argument("--title", default=None, help="page title (default: the first prompt)")
    p.set_defaults(func=run)


def run(args) -> int:
    check_sample(args.sample)
    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.viz.html_viewer import write_viewer

    check_output_path(args.html)
    trajs = read_samples(args.input, args.sample)
    with OutputSet([args.html], overwrite=True):  # locked; moved in at the end, or nothing
        path = write_viewer(trajs, args.html, title=args.title)
    print(f"wrote {path} ({len(trajs)} shot(s)); open it in a browser, no network needed")
    return 0

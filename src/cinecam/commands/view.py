"""``cinecam view SHOT --html shot.html``: a self-contained offline HTML viewer of the shot.

The file embeds the trajectories and a small canvas renderer (no network, opens from file://):
play / pause, scrub, frame counter, look through the camera, and a sample picker for a batch.
"""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "view",
        help="write a self-contained offline HTML viewer of a shot (or a batch of samples)",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("input", metavar="SHOT", help="trajectory file: .json, .npz or .txt")
    p.add_argument("--html", required=True, metavar="OUT", help="the HTML file to write")
    p.add_argument("--title", default=None, help="page title (default: the first prompt)")
    p.set_defaults(func=run)


def run(args) -> int:
    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.export import read_trajectories
    from cinecam.viz.html_viewer import write_viewer

    check_output_path(args.html)
    trajs = read_trajectories(args.input)
    with OutputSet([args.html], overwrite=True):  # locked; moved in at the end, or nothing
        path = write_viewer(trajs, args.html, title=args.title)
    print(f"wrote {path} ({len(trajs)} shot(s)); open it in a browser, no network needed")
    return 0

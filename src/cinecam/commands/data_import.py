"""``cinecam data import``: convert a downloaded E.T. or DataDoP copy into a cinecam dataset.

cinecam data import et DIR --out DATA [--frames 300] [--fps FPS] [--source-fps FPS]
                                      [--character-height M] [--clips LIST] [--workers K] [--overwrite]
                                      [--no-progress]
cinecam data import datadop DIR --out DATA [--subject-distance H] ...

Registered under ``cinecam data`` by :func:`add_import_parser`. Each skipped clip prints one
line on stderr ("skip CLIP: reason: detail"); the last line on stdout sums up the counts
(also in DATA/dataset.json under "import"). Bad settings, a folder in neither layout or no
clip converted: one line, exit 2, nothing written.
"""

from __future__ import annotations

import argparse
import sys


def add_import_parser(data_subparsers) -> None:
    """Add the ``import`` action to the ``cinecam data`` sub-parsers."""
    p = data_subparsers.add_parser(
        "import", help="convert a downloaded E.T. or DataDoP copy into a cinecam dataset"
    )
    p.add_argument("kind", choices=("et", "datadop"), help="the dataset's layout")
    p.add_argument("dir", help="the downloaded copy's folder")
    p.add_argument("--out", required=True, help="output dataset folder (created; must be empty)")
    p.add_argument(
        "--frames", type=int, default=300, help="frames per sequence, 2..300 (default 300)"
    )
    p.add_argument(
        "--fps", type=float, help="frame rate of the set (default 30 * frames / 300, as generate)"
    )
    p.add_argument(
        "--source-fps",
        type=float,
        help="the clips' frame rate (default: E.T. 24; DataDoP 120 / the shot's duration "
        "from DIR/metadata.csv, else 24)",
    )
    p.add_argument(
        "--character-height",
        type=float,
        default=1.8,
        help="E.T.: the character's height in metres, the local unit (default 1.8)",
    )
    p.add_argument(
        "--subject-distance",
        type=float,
        default=1.0,
        help="DataDoP: the subject's distance from the first camera in character heights "
        "(the shot's unknown scale; default 1.0, a medium shot)",
    )
    p.add_argument(
        "--clips",
        metavar="LIST",
        help="only the clip ids of this text file, one a line (e.g. E.T.'s "
        "mixed_test_split.txt); default every clip of DIR",
    )
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--overwrite", action="store_true", help="replace a dataset in --out")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run_import)


def run_import(args: argparse.Namespace) -> int:
    """Run the import; returns the exit code (InputError propagates to the CLI: exit 2)."""
    from tqdm import tqdm

    from cinecam.data.importers import import_dataset

    bars: list = []  # created at the first clip, so a settings error prints no bar

    def progress(done: int) -> None:
        if not bars:
            bars.append(tqdm(unit="clip", file=sys.stderr, disable=args.no_progress, desc="import"))
        bars[0].update(done - bars[0].n)

    def on_skip(clip: str, exc) -> None:
        line = f"skip {clip}: {exc.reason}: {exc.detail}"
        if bars:
            bars[0].write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr)

    try:
        result = import_dataset(
            args.kind,
            args.dir,
            args.out,
            frames=args.frames,
            fps=args.fps,
            source_fps=args.source_fps,
            character_height=args.character_height,
            subject_distance=args.subject_distance,
            overwrite=args.overwrite,
            on_skip=on_skip,
            progress=progress,
            workers=args.workers,
            clip_list=args.clips,
        )
    finally:
        for bar in bars:
            bar.close()
    print(f"{result.summary()} -> {args.out}")
    return 0

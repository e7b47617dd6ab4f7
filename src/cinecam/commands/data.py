"""``cinecam data``: generate the synthetic dataset and print its statistics.

cinecam data generate --sequences N --out DIR --seed S [--grammar film|paper] [--frames 300]
                      [--workers K] [--overwrite]
cinecam data generate --preset paper|small|tiny --out DIR --seed S ...
cinecam data stats DIR

``--grammar`` is ``film`` by default (the film crew's moves, the lens, roll and a walking
character); ``paper`` is the paper's six movements, the data of the shipped models.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter

from cinecam.errors import InputError

_LABELS = (
    "movement",
    "movement_class",
    "direction",
    "angle",
    "scale_start",
    "scale_end",
    "view_start",
    "view_end",
    "screen_x",
    "screen_y",
    "velocity",
    "amount",
    "handheld",
    "character",
)


def register(subparsers) -> None:
    parser = subparsers.add_parser("data", help="generate and inspect the synthetic dataset")
    sub = parser.add_subparsers(dest="data_command", metavar="ACTION")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])

    gen = sub.add_parser("generate", help="generate a synthetic dataset folder")
    gen.add_argument("--sequences", type=int, help="number of sequences (or use --preset)")
    gen.add_argument("--preset", help="named size: paper (25,000), small (2,000), tiny (200)")
    gen.add_argument("--out", required=True, help="output folder (created; must be empty)")
    gen.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    gen.add_argument(
        "--grammar",
        default=None,
        help="film (default: the crew's moves, lens, roll, walking character) or paper "
        "(the paper's six movements)",
    )
    gen.add_argument(
        "--frames", type=int, default=300, help="frames per sequence, 2..300 (default 300)"
    )
    gen.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    gen.add_argument(
        "--shard-size", type=int, default=1000, help="sequences per shard (default 1000)"
    )
    gen.add_argument("--overwrite", action="store_true", help="replace a dataset in --out")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    gen.set_defaults(func=run_generate)

    stats = sub.add_parser("stats", help="print counts per label and value of a dataset folder")
    stats.add_argument("dir", help="dataset folder")
    stats.set_defaults(func=run_stats)

    from cinecam.commands.data_import import add_import_parser

    add_import_parser(sub)


def _count(args) -> int:
    from cinecam.data.synthetic.generator import PRESETS

    if args.preset is not None and args.sequences is not None:
        raise InputError("give either --sequences or --preset, not both")
    if args.preset is not None:
        if args.preset not in PRESETS:
            raise InputError(
                f"--preset: unknown preset {args.preset!r} (choose {', '.join(PRESETS)})"
            )
        return PRESETS[args.preset]
    if args.sequences is None:
        raise InputError("give --sequences N or --preset NAME")
    if args.sequences <= 0:
        raise InputError(f"--sequences: {args.sequences} must be > 0")
    return args.sequences


def _grammar(args) -> str:
    from cinecam.data.synthetic.generator import DEFAULT_GRAMMAR, GRAMMARS

    grammar = DEFAULT_GRAMMAR if args.grammar is None else args.grammar
    if grammar not in GRAMMARS:
        raise InputError(f"--grammar: unknown grammar {grammar!r} (choose {', '.join(GRAMMARS)})")
    return grammar


def run_generate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from cinecam.data.synthetic.generator import write_dataset

    n = _count(args)
    grammar = _grammar(args)
    start = time.perf_counter()
    bars: list = []  # created at the first shard, so a settings error prints no bar

    def progress(done: int) -> None:
        if not bars:
            bars.append(
                tqdm(
                    total=n, unit="seq", file=sys.stderr, disable=args.no_progress, desc="generate"
                )
            )
        bars[0].update(done - bars[0].n)

    try:
        info = write_dataset(
            args.out,
            n,
            args.seed,
            frames=args.frames,
            workers=args.workers,
            shard_size=args.shard_size,
            overwrite=args.overwrite,
            progress=progress,
            grammar=grammar,
        )
    finally:
        for bar in bars:
            bar.close()
    elapsed = time.perf_counter() - start
    print(
        f"wrote {info['count']} sequences x {info['frames']} frames "
        f"({info['count'] * info['frames']} frames, {info['sentences']} sentences, "
        f"grammar {grammar}) to {args.out} in {elapsed:.1f} s"
    )
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from cinecam.data.dataset import load_dataset, sentence_vocabulary

    ds = load_dataset(args.dir)
    n_sentences = sum(len(s) for s in ds.sentences)
    print(f"dataset: {args.dir}")
    print(
        f"sequences: {len(ds)}  frames: {ds.frames}  fps: {ds.fps:g}  seed: {ds.info.get('seed')}"
        f"  grammar: {ds.grammar}  format: {ds.info.get('format_version')}"
        + (f"  imported from: {ds.info['source']}" if ds.info.get("source") else "")
    )
    print(f"total frames: {len(ds) * ds.frames}  mean motion frames: {ds.length.mean():.1f}")
    print(f"sentences: {n_sentences}  distinct sentences: {len(sentence_vocabulary(ds))}")
    fov, roll = ds.lens[..., 0], ds.lens[..., 1]
    print(
        f"lens: fov {fov.min():.1f}..{fov.max():.1f} deg  roll {roll.min():.1f}..{roll.max():.1f}"
        f" deg  walking sequences: {int((abs(ds.track).max(axis=(1, 2)) > 0).sum())}"
    )
    print("moves:")
    moves = Counter(str(m.get("movement") or "unlabelled") for m in ds.meta)
    width = max(len(k) for k in moves)
    for name, count in sorted(moves.items()):
        print(f"  {name:<{width}}  {count}")
    for label in _LABELS:
        counts = Counter(str(m.get(label)) for m in ds.meta)
        values = "  ".join(f"{k}={v}" for k, v in sorted(counts.items()))
        print(f"{label}: {values}")
    return 0

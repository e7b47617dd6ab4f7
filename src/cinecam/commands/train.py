"""``cinecam train``: build a model from its recipe (data, every stage, the model and its card).

cinecam train --recipe FILE --out DIR [--data DIR] [--resume] [--threads N] [--device D] [--quiet]

Every training setting is a field of the recipe (:mod:`cinecam.train.recipe`).
"""

from __future__ import annotations

import argparse
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "train",
        help="build a model from its recipe",
        description="Build a model from a recipe (recipes/*.yaml): make its data, train every "
        "stage into DIR/<stage>/, then write DIR/<name>.safetensors and its card DIR/<name>.json. "
        "Works the same under `torchrun --nproc_per_node K -m cinecam.cli train ...`.",
    )
    p.add_argument("--recipe", required=True, help="the recipe file (YAML)")
    p.add_argument("--out", required=True, help="run folder (stages, data, the model)")
    p.add_argument(
        "--data",
        help="train on this dataset folder instead of the recipe's one-part data (a synthetic "
        "recipe's must match it; refused for a mix)",
    )
    p.add_argument(
        "--resume", action="store_true", help="continue the run in --out (finished stages are kept)"
    )
    p.add_argument("--threads", type=int, help="torch CPU threads (and data workers)")
    p.add_argument("--device", help="cpu, cuda or cuda:K (default: the GPU if there is one)")
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress bar (one is drawn on stderr when it is a terminal, or with "
        "CINECAM_PROGRESS=1)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import os

    from cinecam.errors import InputError

    if args.threads is not None and args.threads < 1:  # before torch is imported
        raise InputError(f"--threads must be >= 1, got {args.threads}")
    import torch
    from tqdm import tqdm

    from cinecam.train.build import build_model
    from cinecam.train.loop import close_distributed
    from cinecam.train.recipe import load_recipe

    recipe = load_recipe(args.recipe)
    init_file = None
    if recipe.init is not None:  # a shipped name, run folder or file -> the model file
        from cinecam.pipeline.loading import resolve_model_path

        try:
            init_file = resolve_model_path(recipe.init)
        except InputError as exc:
            raise InputError(f"{args.recipe}: init: {exc}") from None
    if args.threads:
        torch.set_num_threads(args.threads)
    from cinecam.commands.progress import bars_enabled

    bars: dict = {}
    rank0 = int(os.environ.get("RANK", "0")) == 0
    show = not args.quiet and rank0 and bars_enabled(sys.stderr)

    def progress(stage, step, end, loss):
        if not show:
            return
        if stage not in bars:
            for bar in bars.values():
                bar.close()
            bars[stage] = tqdm(total=end, initial=step - 1, file=sys.stderr, desc=stage)
        bars[stage].update(1)
        bars[stage].set_postfix(loss=f"{loss:.4f}")

    try:
        result = build_model(
            recipe,
            args.out,
            data=args.data,
            resume=args.resume,
            device=args.device,
            workers=args.threads or 1,
            progress=progress,
            init_file=init_file,
        )
    finally:
        for bar in bars.values():
            bar.close()
        close_distributed()
    if not result.finished:
        print(
            f"stopped in stage {result.stage} at step {result.step}; continue with --resume",
            file=sys.stderr,
        )
        return 130
    if rank0:
        print(f"wrote {result.model} and its card")
    return 0

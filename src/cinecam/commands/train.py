"""``cinecam train``: train a camera diffusion model on a generated dataset."""

from __future__ import annotations

import argparse
import sys


def register(sub) -> None:
    from cinecam.text.clauses import CLAUSE_MODES

    p = sub.add_parser(
        "train",
        help="train a camera diffusion model",
        description="Train a camera diffusion model. Works the same under "
        "`torchrun --nproc_per_node K -m cinecam.cli train ...` (DistributedDataParallel).",
    )
    p.add_argument("--config", default="cpu", help="named config: tiny, cpu, cpu60, paper")
    p.add_argument("--data", required=True, help="dataset folder from `cinecam data generate`")
    p.add_argument("--out", required=True, help="run folder (checkpoint, loss log, samples)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out")
    p.add_argument(
        "--init-from",
        help="start from this checkpoint's weights (fine-tuning; step and optimiser start afresh)",
    )
    p.add_argument("--steps", type=int, help="override the config's total steps")
    p.add_argument("--batch-size", type=int, help="override the batch size")
    p.add_argument("--lr", type=float, help="override the peak learning rate")
    p.add_argument("--seed", type=int, help="override the run seed")
    p.add_argument(
        "--smooth-strides",
        help="frame strides of the temporal-difference loss, e.g. 1,4,16 (default: the config's)",
    )
    p.add_argument(
        "--keyframe-noise",
        type=float,
        help="largest std of the noise on conditioned keyframes, standardised units (0)",
    )
    p.add_argument(
        "--oversample",
        help="draw sequences whose metadata KEY is VALUE FACTOR times as often, e.g. "
        "movement=orbit:3; KEY sentence matches a phrase in a caption sentence, e.g. "
        "'sentence=a wide shot:2'; & joins conditions, e.g. movement=pan&scale_start=extreme_long:4 "
        "(comma-separated rules multiply)",
    )
    p.add_argument(
        "--high-noise-share",
        type=float,
        help="share of training timesteps drawn from the top of the schedule (default 0: "
        "uniform); see --high-noise-from and docs/MODEL.md",
    )
    p.add_argument(
        "--high-noise-from",
        type=float,
        help="where that top starts, as t / T in [0, 1) (default 0.9)",
    )
    p.add_argument(
        "--start-weight",
        type=float,
        help="extra loss weight on the first frames (a 20th of the shot), where a prompt names "
        "the start framing (default 0: every frame alike); see docs/MODEL.md",
    )
    p.add_argument(
        "--end-weight",
        type=float,
        help="extra loss weight on each shot's held end pose, the same in total however long "
        "it holds (a 20th of the shot's frames' worth times this), where a prompt names the end "
        "framing; needs the hold channel (default 0: every frame alike); see docs/MODEL.md",
    )
    p.add_argument(
        "--input-perturbation",
        type=float,
        help="gamma of input perturbation in [0, 1]: the network's input is noised with "
        "eps + gamma * xi, its target keeps eps, against exposure bias (default 0: off; "
        "Ning et al. 2023); see docs/MODEL.md",
    )
    p.add_argument(
        "--path-weight",
        type=float,
        help="weight of the path-shape loss: the camera's displacement over each smoothness "
        "stride in the character's frame, relative to the shot distance (default 0: off); "
        "see docs/MODEL.md",
    )
    p.add_argument(
        "--path-only",
        metavar="KEY=VALUE[&KEY=VALUE...]",
        help="apply the path-shape loss only to the sequences meeting these metadata "
        "conditions, e.g. movement=pan (default: to every sequence)",
    )
    p.add_argument("--max-steps", type=int, help="stop after this many steps in this invocation")
    p.add_argument("--checkpoint-every", type=float, help="seconds between checkpoints")
    p.add_argument(
        "--hold-channel",
        action="store_true",
        help="add the hold-flag channel (the network marks where a move ends; see docs/MODEL.md); "
        "with --init-from, a 6-channel source is grown by one channel",
    )
    p.add_argument(
        "--text-clauses",
        choices=CLAUSE_MODES,
        help="condition tokens: one per sentence, or also cut a change 'from A to B' into its "
        "start and its end (transitions; see docs/MODEL.md). Default: the config's (sentences)",
    )
    p.add_argument("--threads", type=int, help="torch CPU threads")
    p.add_argument(
        "--text-encoder", help="text encoder name, e.g. minilm or clip (default: the config's)"
    )
    p.add_argument(
        "--text-encoder-path",
        help="the encoder's weights: a local folder (e.g. a CLIP saved by save_pretrained) or, "
        "for clip, a hub id; the model's text width follows the encoder",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _strides(text: str | None) -> tuple[int, ...] | None:
    from cinecam.errors import InputError

    if text is None:
        return None
    try:  # that they are positive is TrainConfig's rule (TRAIN_RULES), checked with the others
        return tuple(int(k) for k in text.split(","))
    except ValueError:
        raise InputError(
            f"--smooth-strides must be whole numbers like 1,4,16, got {text!r}"
        ) from None


def run(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    import torch
    from tqdm import tqdm

    from cinecam.errors import InputError
    from cinecam.model.config import get_config, train_value_problem
    from cinecam.train.batching import parse_conditions, parse_oversample
    from cinecam.train.loop import CHECKPOINT_NAME, Trainer, close_distributed, prepare_data

    cfg = get_config(args.config)
    changes = {
        k: v
        for k, v in {
            "steps": args.steps,
            "batch_size": args.batch_size,
            "lr": args.lr,
            "seed": args.seed,
            "checkpoint_every_s": args.checkpoint_every,
            "smooth_strides": _strides(args.smooth_strides),
            "keyframe_noise": args.keyframe_noise,
            "oversample": None if args.oversample is None else parse_oversample(args.oversample),
            "high_noise_share": args.high_noise_share,
            "high_noise_from": args.high_noise_from,
            "start_weight": args.start_weight,
            "end_weight": args.end_weight,
            "input_perturbation": args.input_perturbation,
            "path_weight": args.path_weight,
            "path_only": None if args.path_only is None else parse_conditions(args.path_only),
        }.items()
        if v is not None
    }
    for key, value in changes.items():  # the config's own rules, named by their flags
        must = train_value_problem(key, value)
        if must:
            raise InputError(f"--{key.replace('_', '-')} must be {must}, got {value}")
    cfg = cfg.replace_train(**changes)
    if cfg.train.path_only and not cfg.train.path_weight > 0:
        raise InputError("--path-only restricts the path-shape loss: give --path-weight > 0 too")
    if args.text_encoder:
        cfg = dataclasses.replace(cfg, text_encoder=args.text_encoder)
    if args.hold_channel:
        cfg = dataclasses.replace(
            cfg, denoiser=dataclasses.replace(cfg.denoiser, channels=7, hold_channel=True)
        )
    if args.text_clauses:
        cfg = dataclasses.replace(cfg, text_clauses=args.text_clauses)
    if args.threads:
        torch.set_num_threads(args.threads)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder")
    if (out / CHECKPOINT_NAME).exists() and not args.resume:
        raise InputError(f"{out}: run folder has a checkpoint; pass --resume to continue it")
    if args.resume and (out / CHECKPOINT_NAME).exists():
        from cinecam.model.checkpoint import read_metadata
        from cinecam.model.config import RunConfig

        saved = RunConfig.from_dict(read_metadata(out / CHECKPOINT_NAME)["config"])
        cfg = saved.replace_train(**changes) if changes else saved
    init = None
    if args.init_from and not (args.resume and (out / CHECKPOINT_NAME).exists()):
        init = Path(args.init_from)
        if not init.is_file():
            raise InputError(f"{init}: --init-from checkpoint not found")
    encoder = None
    if args.text_encoder or args.text_encoder_path:
        from cinecam.text import get_encoder

        encoder = get_encoder(cfg.text_encoder, path=args.text_encoder_path)
        if encoder.dim != cfg.denoiser.text_dim:
            # a named config is sized for MiniLM (384-d); CLIP's sentences are 512-d
            cfg = dataclasses.replace(
                cfg, denoiser=dataclasses.replace(cfg.denoiser, text_dim=encoder.dim)
            )
    data = prepare_data(args.data, cfg, encoder=encoder)
    out.mkdir(parents=True, exist_ok=True)
    trainer = Trainer(cfg, data, out, resume=args.resume, log=lambda m: None, init_from=init)
    bar = None
    if not args.quiet and trainer.rank == 0:
        bar = tqdm(total=cfg.train.steps, initial=trainer.step, file=sys.stderr, desc="train")

    def progress(step, end, loss):
        if bar is not None:
            bar.update(1)
            bar.set_postfix(loss=f"{loss:.4f}")

    try:
        row = trainer.run(max_steps=args.max_steps, progress=progress)
    finally:
        if bar is not None:
            bar.close()
        close_distributed()
    if trainer.rank == 0:
        print(
            f"step {trainer.step}: loss {row.get('loss', float('nan')):.4f}; checkpoint {out / CHECKPOINT_NAME}"
        )
    return 0

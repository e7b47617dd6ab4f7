"""``cinecam evaluate``: score a model or a trajectory set, or train the evaluator's classifier.

A trained model, with protocols (the paper's, the motion checks and the filmmaker prompts)::

    cinecam evaluate [PROTOCOL ...|all] --model NAME|RUN [--data DIR] --out report.md

An external trajectory set (no model needed)::

    cinecam evaluate --trajectories DIR|FILE [--labels LABELS.jsonl] --out report.md|.json

The movement classifier behind FID and R Prec (paper appendix B)::

    cinecam evaluate --train-classifier [--data DIR] --out classifier.safetensors

(``classifier: {grammar: film}`` in ``--settings`` trains the film classifier instead: the film
grammar's 22 classes from the local numbers, lens and track.)

Sample sizes, sampling overrides (steps, guidance, keyframe mode, ...), the synthetic
reference's size and the classifier's training settings come from ``--settings FILE``
(:mod:`cinecam.eval.settings`). The real reference set is ``--data DIR`` (ideally held-out
data) or a freshly generated synthetic set.
"""

from __future__ import annotations

import argparse
import shlex
import time

from cinecam.errors import InputError


def _epilog() -> str:
    """The help's epilog: the protocols (imported only when the help is shown: they need torch)."""
    from cinecam.eval.protocols import PROTOCOLS

    return (
        "protocols: " + ", ".join(PROTOCOLS) + ", all. Research settings (sample sizes, "
        "sampling overrides, classifier training): --settings FILE, see cinecam.eval.settings."
    )


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="score a model or trajectories with the paper's metrics; train the classifier",
        description="FID, R Prec, Div, MM, KF dist, attribute accuracy, jerk, seams, velocity "
        "and filmmaker-prompt checks, with 95% intervals, in the paper's table layout.",
        epilog=_epilog,  # a callable: cinecam.cli's parser calls it when the help is shown
    )
    p.add_argument(
        "protocols",
        nargs="*",
        metavar="PROTOCOL",
        help="protocols to run on --model (default: script_to_camera; 'all': every one)",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--model", metavar="NAME|RUN", help="a trained model to run protocols on")
    src.add_argument("--trajectories", metavar="DIR|FILE", help="a trajectory set to score")
    src.add_argument(
        "--train-classifier",
        action="store_true",
        help="train the movement classifier on --data (or a synthetic set) and save it to --out",
    )
    p.add_argument("--labels", metavar="FILE", help="JSON lines: what each trajectory requested")
    p.add_argument(
        "--data", metavar="DIR", help="real dataset folder: the reference, or the training data"
    )
    p.add_argument("--classifier", metavar="PATH", help="classifier checkpoint (the shipped one)")
    p.add_argument(
        "--out",
        required=True,
        metavar="PATH",
        action="append",
        help="report, .md or .json (repeatable); a .safetensors file for --train-classifier",
    )
    p.add_argument("--settings", metavar="FILE", help="evaluation settings, YAML or JSON")
    p.add_argument("--quick", action="store_true", help="small sample sizes")
    p.add_argument(
        "--replications", type=int, default=3, metavar="N", help="replications for intervals (3)"
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="N", help="seed of all sampling and training (0)"
    )
    p.add_argument(
        "--device", default="cpu", metavar="DEVICE", help="device for --model generation (cpu)"
    )
    p.add_argument("--threads", type=int, default=None, metavar="N", help="CPU threads for torch")
    p.set_defaults(func=run)


def _protocol_names(names: list[str]) -> list[str]:
    from cinecam.eval.protocols import PROTOCOLS

    if not names:
        return ["script_to_camera"]
    if "all" in names:
        return list(PROTOCOLS)
    out = []
    for name in (n.strip() for text in names for n in text.split(",")):
        if name not in PROTOCOLS:
            raise InputError(f"unknown protocol {name!r} (one of: {', '.join(PROTOCOLS)}, all)")
        if name not in out:
            out.append(name)
    return out


def _reference(args, settings, frames: int, rng_seed: int):
    """The real reference set: --data, or a fresh synthetic set (None if its size is 0)."""
    if args.data is not None:
        from cinecam.data.dataset import load_dataset

        real = load_dataset(args.data)
        if real.local.shape[1] != frames:
            raise InputError(
                f"--data {args.data}: {real.local.shape[1]} frames, the set has {frames}"
            )
        return real
    if settings.reference_size <= 0:
        return None
    from cinecam.data.synthetic.generator import generate_sequences

    return generate_sequences(settings.reference_size, seed=rng_seed, frames=frames)


def _report_paths(args):
    from cinecam.atomic import check_output_path

    outs = [check_output_path(o) for o in args.out]
    for out in outs:
        if out.suffix.lower() not in (".md", ".json"):
            raise InputError(f"--out {out}: report files end in .md or .json")
    return outs


def run(args: argparse.Namespace) -> int:
    if args.protocols and args.model is None:
        raise InputError("protocols apply to --model only")
    if args.labels is not None and args.trajectories is None:
        raise InputError("--labels applies to --trajectories only")
    if args.replications < 1:
        raise InputError(f"--replications must be >= 1, got {args.replications}")
    if args.threads is not None and args.threads < 1:
        raise InputError(f"--threads must be >= 1, got {args.threads}")
    from cinecam.eval.settings import load_settings

    names = _protocol_names(args.protocols) if args.model is not None else []
    settings = load_settings(args.settings)
    if args.threads is not None:
        import torch

        torch.set_num_threads(args.threads)
    if args.train_classifier:
        return _train_classifier(args, settings)
    if args.trajectories is not None:
        return _score_trajectories(args, settings)
    return _run_protocols(args, settings, names)


def _score_trajectories(args, settings) -> int:
    import numpy as np

    from cinecam.eval.classifier import load_classifier
    from cinecam.eval.protocols import score_set
    from cinecam.eval.sets import read_trajectory_set

    outs = _report_paths(args)
    tset = read_trajectory_set(args.trajectories, args.labels)
    classifier = load_classifier(args.classifier)
    real = _reference(args, settings, tset.local.shape[1], args.seed + 7919)
    results = score_set(
        tset.local,
        tset.labels,
        classifier,
        np.random.default_rng(args.seed),
        real=real,
        fps=tset.fps,
        replications=args.replications,
        name=str(args.trajectories),
    )
    _write_reports(results, outs)
    for out in outs:
        print(f"wrote {out} ({len(tset.local)} trajectories, {tset.local.shape[1]} frames)")
    return 0


class _CountingGenerateFn:
    """``generate_fn`` (a :class:`cinecam.eval.protocols.GenerateFn`) advancing ``bar`` by the
    sequences each call generates; its other attributes (frames, name, sampling) are
    ``generate_fn``'s."""

    def __init__(self, generate_fn, bar):
        self._fn, self.bar = generate_fn, bar

    def __call__(self, prompts, *args, **kwargs):
        out = self._fn(prompts, *args, **kwargs)
        self.bar.update(len(prompts))
        return out

    def __getattr__(self, name):
        return getattr(self._fn, name)


def _run_protocols(args, settings, names: list[str]) -> int:
    import numpy as np

    from cinecam.commands.progress import Progress
    from cinecam.eval.classifier import FILM_CLASSIFIER_PATH, load_classifier
    from cinecam.eval.generator import pipeline_generate_fn
    from cinecam.eval.protocols import check_classes, run_protocol

    outs = _report_paths(args)
    sizes = settings.protocol_sizes(args.quick)
    where = f"{args.settings}: sampling" if args.settings else "sampling"
    generate_fn = pipeline_generate_fn(args.model, settings.sampling, args.device, where=where)
    classifier = load_classifier(args.classifier)
    real = _reference(args, settings, generate_fn.frames, args.seed + 7919)
    if real is None:
        raise InputError("protocols need real data: pass --data DIR or a reference_size > 0")
    for name in names:  # before anything is generated (an imported set has no classes)
        check_classes(name, real.meta)
    # captions scores in the film classifier's feature space (unless --classifier names one)
    film = None
    if "captions" in names and args.classifier is None:
        film = load_classifier(FILM_CLASSIFIER_PATH)
    rng = np.random.default_rng(args.seed)
    results = []
    for name in names:
        # one bar per protocol, counting generated sequences (protocols do not say how many
        # they will ask for)
        with Progress(f"evaluate {name}", unit="seq") as bar:
            results.append(
                run_protocol(
                    name,
                    _CountingGenerateFn(generate_fn, bar),
                    real,
                    film if name == "captions" and film is not None else classifier,
                    rng,
                    quick=args.quick,
                    replications=args.replications,
                    sizes=sizes,
                    method=generate_fn.name,
                )
            )
        results[-1]["sampling"] = generate_fn.sampling.to_dict()
        print(f"{name}: done", flush=True)
    _write_reports(results, outs)
    for out in outs:
        print(f"wrote {out} ({len(results)} protocols)")
    return 0


def _write_reports(results, outs) -> None:
    """Every ``--out`` report or none (:class:`cinecam.atomic.OutputSet`); reports are replaced."""
    from cinecam.atomic import OutputSet
    from cinecam.eval.report import write_report

    with OutputSet(outs, overwrite=True):
        for out in outs:
            write_report(results, out)


def _training_command(args) -> str:
    """The command line that reproduces a classifier training run."""
    parts = ["cinecam evaluate --train-classifier"]
    if args.data:
        parts.append(f"--data {shlex.quote(args.data)}")
    if args.settings:
        parts.append(f"--settings {shlex.quote(args.settings)}")
    parts.append(f"--seed {args.seed}")
    if args.threads is not None:
        parts.append(f"--threads {args.threads}")
    parts.append(f"--out {shlex.quote(str(args.out[0]))}")
    return " ".join(parts)


def _train_classifier(args, settings) -> int:
    from cinecam.atomic import check_output_path
    from cinecam.eval.classifier import save_classifier, train_classifier

    if len(args.out) != 1:
        raise InputError("--train-classifier writes one checkpoint: give --out once")
    out = check_output_path(args.out[0])
    if out.suffix != ".safetensors":
        raise InputError(f"--out {out}: classifier checkpoints end in .safetensors")
    if args.classifier is not None:
        raise InputError("--classifier names the classifier to evaluate with, not one to train")
    c = settings.classifier
    start = time.monotonic()
    if args.data is not None:
        from cinecam.data.dataset import load_dataset

        data = load_dataset(args.data)
        if data.grammar != c.grammar:
            raise InputError(
                f"--data {args.data}: a {data.grammar}-grammar set; classifier.grammar is {c.grammar}"
            )
    else:
        from cinecam.data.synthetic.generator import generate_sequences

        # the data seed is offset so that the classifier never trains on a default set's shots
        data = generate_sequences(
            c.synthetic, seed=args.seed + 1_000_003, frames=c.frames, grammar=c.grammar
        )
    info = {
        "seed": args.seed,
        "epochs": c.epochs,
        "batch_size": c.batch_size,
        "lr": c.lr,
        "split": "seeded 9:1 (cinecam.eval.classifier.split_indices)",
        "n_sequences": int(len(data.meta)),
        "frames": int(data.local.shape[1]),
        "data": args.data or f"synthetic {c.synthetic} sequences, {c.frames} frames",
        "grammar": c.grammar,
        "training_command": _training_command(args),
    }

    def progress(p: dict) -> None:
        print(
            f"epoch {p['epoch']}/{p['epochs']}: loss {p['train_loss']:.4f}, "
            f"test accuracy {100 * p['test_accuracy']:.2f}% "
            f"({p['n_test']} held out, {time.monotonic() - start:.0f} s)",
            flush=True,
        )

    model, acc = train_classifier(
        data,
        settings.classifier_config(),
        seed=args.seed,
        epochs=c.epochs,
        batch_size=c.batch_size,
        lr=c.lr,
        progress=progress,
        checkpoint=out,
        checkpoint_info=info,
    )
    info.update(test_accuracy=acc, train_seconds=round(time.monotonic() - start, 1))
    save_classifier(model, out, info)
    print(f"wrote {out} (test accuracy {100 * acc:.2f}%)")
    return 0

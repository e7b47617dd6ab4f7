"""``cinecam sequence``: a long take from a shot list, segments chained without jump cuts."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    from cinecam.commands.generate import add_model_args

    p = sub.add_parser("sequence", help="generate a long sequence from a shot list (YAML/JSON)")
    p.add_argument("shots", help="shot list file (see cinecam.sequence for the format)")
    p.add_argument("-o", "--output", required=True, help="output file (extension picks the format)")
    p.add_argument(
        "--transition",
        choices=("keyframe", "average"),
        default=None,
        help="override the shot list's transition",
    )
    add_model_args(p)
    p.set_defaults(func=run)


class _WithProgress:
    """``pipe`` whose calls hand their sampling loop to ``progress`` (every other attribute is
    the pipeline's own): :func:`cinecam.sequence.generate_sequence` calls the pipeline once per
    segment and transition, and one bar follows them all."""

    def __init__(self, pipe, progress):
        self._pipe, self._progress = pipe, progress

    def __call__(self, *args, **kwargs):
        return self._pipe(*args, progress=self._progress, **kwargs)

    def __getattr__(self, name):
        return getattr(self._pipe, name)


def run(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from cinecam.commands.character import check_character_args, track_from_args
    from cinecam.commands.generate import cli_cache, sampling_from_args, validate_common

    validate_common(args)  # the checks that need no model come before torch is imported
    check_character_args(args)
    import torch

    from cinecam.atomic import OutputSet, check_output_path
    from cinecam.commands.progress import Progress
    from cinecam.export import exporter_for, write_trajectory
    from cinecam.pipeline import CameraPipeline
    from cinecam.sequence import generate_sequence, load_shot_list

    out = Path(args.output)
    exporter_for(out)
    check_output_path(out, args.overwrite)
    with OutputSet([out], overwrite=args.overwrite):
        pipe = CameraPipeline.from_pretrained(
            args.model, text_encoder_path=args.text_encoder_path, cache=cli_cache()
        )
        shots = load_shot_list(args.shots, pipe.output_frames)
        if args.transition:
            shots = dataclasses.replace(shots, transition=args.transition)
        seed = shots.seed if shots.seed is not None else args.seed
        sampling = sampling_from_args(args, pipe)
        steps = shots.steps or sampling.steps
        calls = len(shots.shots) if shots.transition == "keyframe" else 2 * len(shots.shots) - 1
        with Progress("sequence", total=calls * steps) as bar:
            traj = generate_sequence(
                _WithProgress(pipe, bar.steps),
                shots,
                torch.Generator().manual_seed(int(seed)),
                sampling,
            )
        track = track_from_args(args, traj.n_frames, shots.fps, shots.character_height)
        if track is not None:
            traj = dataclasses.replace(traj, track=track)
        write_trajectory(traj, out)
    print(
        f"wrote {out}: {traj.n_frames} frames in {len(shots.shots)} segments ({shots.transition})"
    )
    return 0

"""The character flags of ``generate``, ``sequence`` and ``convert``: a static pose or a track file."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from cinecam.errors import InputError

if TYPE_CHECKING:  # the geometry (numpy) is imported by the functions that use it
    from cinecam.geometry.character import CharacterTrack


def parse_position(text: str, flag: str = "--character-position") -> tuple[float, float, float]:
    """``"X,Y,Z"`` (metres) -> a 3-tuple."""
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{flag}: {text!r} is not three numbers X,Y,Z (metres)")
    return values


def add_character_args(parser: argparse.ArgumentParser) -> None:
    """Add the character flags: a static pose or a track file (JSON / CSV / BVH)."""
    g = parser.add_argument_group("character")
    g.add_argument(
        "--character-position",
        default=None,
        metavar="X,Y,Z",
        help="head centre of a static character, world metres "
        "(default 0,0.9*height,0: standing at the origin)",
    )
    g.add_argument(
        "--character-heading",
        type=float,
        default=None,
        metavar="DEG",
        help="heading of a static character, degrees; 0 faces +Z (0)",
    )
    g.add_argument(
        "--character-track",
        default=None,
        metavar="FILE",
        help="moving character: .json / .csv (head position + heading per frame) or .bvh "
        "(head joint + root heading), resampled to the shot's fps",
    )
    g.add_argument(
        "--character-track-scale",
        type=float,
        default=None,
        metavar="M",
        help="metres per track file unit (1 for .json/.csv, 0.01 for .bvh)",
    )
    g.add_argument(
        "--character-head-joint",
        default=None,
        metavar="NAME",
        help="BVH joint used as the head centre (default: the joint named Head)",
    )


def check_character_args(args: argparse.Namespace) -> None:
    """Check the character flags without reading any file; raises :class:`InputError`."""
    from cinecam.geometry.tracks import TRACK_EXTENSIONS

    track = getattr(args, "character_track", None)
    if track is not None and (
        getattr(args, "character_position", None) is not None
        or getattr(args, "character_heading", None) is not None
    ):
        raise InputError(
            "--character-track: give either a track file or --character-position/--character-heading"
        )
    if track is None:
        for flag in ("character_track_scale", "character_head_joint"):
            if getattr(args, flag, None) is not None:
                raise InputError(f"--{flag.replace('_', '-')}: needs --character-track")
    else:
        suffix = Path(track).suffix.lower()
        if suffix not in TRACK_EXTENSIONS:
            raise InputError(
                f"--character-track: {track}: unknown track file type '{Path(track).suffix}' "
                f"(known: {', '.join(TRACK_EXTENSIONS)})"
            )
        scale = getattr(args, "character_track_scale", None)
        if scale is not None and not (math.isfinite(scale) and scale > 0):
            raise InputError(f"--character-track-scale: {scale} must be a positive number")
    if getattr(args, "character_position", None) is not None:
        parse_position(args.character_position)
    heading = getattr(args, "character_heading", None)
    if heading is not None and not math.isfinite(heading):
        raise InputError(f"--character-heading: {heading} is not a finite number of degrees")


def track_from_args(
    args: argparse.Namespace,
    n_frames: int,
    fps: float,
    character_height: float | None = None,
) -> CharacterTrack | None:
    """The character the flags of :func:`add_character_args` describe, or None if none given.

    Args:
        args: parsed flags.
        n_frames: frames of the shot (a track file is resampled to them).
        fps: the shot's frames per second.
        character_height: metres, for the default head height of a static character given only
            a heading (default: ``args.character_height`` or 1.8 m).

    Returns:
        A one-pose track (static) or an ``n_frames``-pose track (file), or None.
    """
    from cinecam.geometry.character import CharacterTrack
    from cinecam.geometry.conventions import DEFAULT_CHARACTER_HEIGHT_M
    from cinecam.geometry.tracks import read_character_track

    check_character_args(args)
    if getattr(args, "character_track", None) is not None:
        return read_character_track(
            args.character_track,
            n_frames,
            fps,
            getattr(args, "character_track_scale", None),
            getattr(args, "character_head_joint", None),
        )
    position, heading = (
        getattr(args, "character_position", None),
        getattr(args, "character_heading", None),
    )
    if position is None and heading is None:
        return None
    height = (
        character_height or getattr(args, "character_height", None) or DEFAULT_CHARACTER_HEIGHT_M
    )
    return CharacterTrack.static(
        parse_position(position) if position is not None else None,
        math.radians(heading or 0.0),
        height,
    )

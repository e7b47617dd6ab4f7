"""Long sequences: a shot list of segments, chained without jump cuts (paper §5.3.5).

Each segment has a prompt, a duration and optional keyframes. With the default ``keyframe``
transition, segment i+1 is generated with its start keyframe set to the last frame of segment i
(the paper's keyframe chaining), and the few-millimetre residual of the keyframe condition is
faded out over the first frames so the cut is exact. With ``average``, segments are generated
independently and each boundary gets a transition generated from the average of the two prompts'
embeddings, keyed to both ends (the paper's comparison).

A shot list (YAML or JSON)::

    fps: 30                      # optional
    character_height: 1.8        # optional, metres
    transition: keyframe         # or average
    shots:
      - prompt: The camera orbits around the character. Medium shot.
        duration: 6              # seconds (or frames: 180)
        start_keyframe: [0.0, 0.0, 1.0, 0.0, 0.0]   # optional; 7 numbers add fov_deg, roll_deg
      - prompt: The camera pushes in to a close-up.
        duration: 4
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cinecam.errors import InputError

SHOT_KEYS = ("prompt", "duration", "frames", "start_keyframe", "end_keyframe")
TOP_KEYS = ("fps", "character_height", "transition", "shots", "seed", "steps", "guidance")
TRANSITIONS = ("keyframe", "average")
FADE_FRAMES = 12
AVERAGE_TRANSITION_FRAMES = 30


@dataclass(frozen=True)
class ShotSpec:
    """One segment: prompt, length in frames, optional local keyframes (5,) or (7,) with the lens."""

    prompt: str
    frames: int
    start_keyframe: tuple | None = None
    end_keyframe: tuple | None = None


@dataclass(frozen=True)
class ShotList:
    shots: tuple[ShotSpec, ...]
    fps: float = 30.0
    character_height: float = 1.8
    transition: str = "keyframe"
    seed: int | None = None
    steps: int | None = None
    guidance: float | None = None


def _unknown(key, allowed, where) -> InputError:
    hint = difflib.get_close_matches(str(key), allowed, n=1)
    extra = f" (did you mean {hint[0]!r}?)" if hint else ""
    return InputError(f"{where}: unknown key {key!r}{extra}")


def parse_shot_list(data, source: str, max_frames) -> ShotList:
    """Validate a decoded shot list; errors name the file, the shot and the field.

    ``max_frames`` is the longest segment: an int, or a function of the list's fps (e.g.
    ``CameraPipeline.output_frames``).
    """
    from cinecam.pipeline import check_keyframe

    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping with a 'shots' list")
    for key in data:
        if key not in TOP_KEYS:
            raise _unknown(key, TOP_KEYS, source)
    fps = data.get("fps", 30.0)
    if not _is_number(fps) or not 0 < fps <= 1000:
        raise InputError(f"{source}: fps must be a number in (0, 1000], got {fps!r}")
    transition = data.get("transition", "keyframe")
    if transition not in TRANSITIONS:
        raise InputError(
            f"{source}: transition must be one of {', '.join(TRANSITIONS)}, got {transition!r}"
        )
    shots_in = data.get("shots")
    if not isinstance(shots_in, list) or not shots_in:
        raise InputError(f"{source}: 'shots' must be a non-empty list")
    shots = []
    for i, s in enumerate(shots_in, 1):
        where = f"{source}: shot {i}"
        if not isinstance(s, dict):
            raise InputError(f"{where}: expected a mapping with prompt and duration")
        for key in s:
            if key not in SHOT_KEYS:
                raise _unknown(key, SHOT_KEYS, where)
        prompt = s.get("prompt")
        if not isinstance(prompt, str) or not prompt.strip():
            raise InputError(f"{where}: missing or empty 'prompt'")
        if "frames" in s:
            frames = s["frames"]
            if not isinstance(frames, int) or isinstance(frames, bool):
                raise InputError(f"{where}: frames must be an integer, got {frames!r}")
        elif "duration" in s:
            dur = s["duration"]
            if not _is_number(dur) or not 0 < dur * fps < 1e9:
                raise InputError(
                    f"{where}: duration must be a positive number of seconds, got {dur!r}"
                )
            frames = int(round(dur * fps))
        else:
            raise InputError(f"{where}: missing 'duration' (seconds) or 'frames'")
        limit = max_frames(float(fps)) if callable(max_frames) else max_frames
        if not 2 <= frames <= limit:
            raise InputError(
                f"{where}: {frames} frames is outside [2, {limit}] (the model's length)"
            )
        kfs = []
        for key in ("start_keyframe", "end_keyframe"):
            v = s.get(key)
            if v is not None:
                try:
                    v = tuple(check_keyframe([float(x) for x in v], f"{where}: {key}"))
                except (TypeError, ValueError) as exc:
                    if isinstance(exc, InputError):
                        raise
                    raise InputError(f"{where}: {key} must be 5 numbers x,y,z,px,py") from None
            kfs.append(v)
        shots.append(ShotSpec(prompt.strip(), frames, kfs[0], kfs[1]))
    height = data.get("character_height", 1.8)
    if not _is_number(height) or not 0.05 <= height <= 100:
        raise InputError(f"{source}: character_height must be in [0.05, 100] metres")
    return ShotList(
        tuple(shots),
        float(fps),
        float(height),
        transition,
        *_run_settings(data, source),
    )


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _run_settings(data: dict, source: str) -> tuple:
    """The optional ``seed``, ``steps`` and ``guidance`` of a shot list, validated."""
    seed, steps, guidance = data.get("seed"), data.get("steps"), data.get("guidance")
    if seed is not None and not (
        isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**63
    ):
        raise InputError(f"{source}: seed must be an integer in [0, 2**63), got {seed!r}")
    if steps is not None and not (
        isinstance(steps, int) and not isinstance(steps, bool) and 1 <= steps <= 1000
    ):
        raise InputError(f"{source}: steps must be an integer in [1, 1000], got {steps!r}")
    if guidance is not None and not (_is_number(guidance) and 0 <= guidance <= 100):
        raise InputError(f"{source}: guidance must be a number in [0, 100], got {guidance!r}")
    return seed, steps, guidance


def load_shot_list(path: str | Path, max_frames: int) -> ShotList:
    from cinecam.structured_files import read_json_or_yaml

    return parse_shot_list(read_json_or_yaml(path, "shot list"), str(path), max_frames)


def _with_lens(traj) -> np.ndarray:
    """(T, 7) a trajectory's local frames followed by its lens (fov_deg, roll_deg)."""
    return np.concatenate([traj.local, traj.lens_frames], axis=1)


def _fade_to(local: np.ndarray, target: np.ndarray, frames: int = FADE_FRAMES) -> np.ndarray:
    """Shift the start of ``local`` (T, C) so frame 0 equals ``target``, fading the offset out."""
    out = local.copy()
    w = np.clip(1.0 - np.arange(len(local)) / max(1, frames), 0.0, 1.0)[:, None]  # (T, 1)
    out += w * (target - local[0])
    return out


def generate_sequence(pipe, shots: ShotList, generator: torch.Generator, sampling=None, track=None):
    """Generate and chain the segments, their noise drawn in order from ``generator``; returns
    one Trajectory whose ``extra['segments']`` holds each segment's frame range. ``sampling``
    (a :class:`cinecam.pipeline.SamplingConfig`; default: the model card's) applies to every
    segment, with the shot list's ``steps`` and ``guidance`` where it gives them."""
    from cinecam.data.trajectory import Trajectory

    kw = dict(sampling=sampling, steps=shots.steps, guidance=shots.guidance)
    kw.update(generator=generator, fps=shots.fps)
    pieces: list[np.ndarray] = []  # (T, 7): local frames and lens
    for shot in shots.shots:
        start = shot.start_keyframe
        if shots.transition == "keyframe" and pieces and start is None:
            start = pieces[-1][-1]
        traj = pipe(
            shot.prompt,
            start_keyframe=start,
            end_keyframe=shot.end_keyframe,
            frames=shot.frames,
            **kw,
        )[0]
        local = _with_lens(traj)
        if shots.transition == "keyframe" and pieces:
            local = _fade_to(local, pieces[-1][-1])[1:]  # frame 0 repeats the previous last frame
        pieces.append(local)
    if shots.transition == "average" and len(pieces) > 1:
        pieces = _average_transitions(pipe, shots, pieces, kw)
    ranges, start = [], 0
    for p in pieces:
        ranges.append([start, start + len(p)])
        start += len(p)
    frames = np.concatenate(pieces, axis=0)
    local, lens = frames[:, :5], frames[:, 5:7]
    local[:, 3:5] = np.clip(local[:, 3:5], -1.0, 1.0)
    return Trajectory(
        local=local,
        lens=None if np.all(lens == lens[0]) and lens[0, 1] == 0.0 else lens,
        fps=shots.fps,
        character_height=shots.character_height,
        track=track,
        prompt=" | ".join(s.prompt for s in shots.shots),
        model=Path(pipe.source).name,
        extra={
            "segments": ranges,
            "transition": shots.transition,
            "segment_prompts": [s.prompt for s in shots.shots],
        },
    )


def _average_transitions(pipe, shots, pieces, kw):
    """Insert a transition from the averaged prompt embedding between consecutive segments."""
    out = [pieces[0]]
    n = min(AVERAGE_TRANSITION_FRAMES, pipe.output_frames(shots.fps))
    for i in range(1, len(pieces)):
        a = pipe.embedder.embed(pipe.prompt_clauses(shots.shots[i - 1].prompt)).mean(0)
        b = pipe.embedder.embed(pipe.prompt_clauses(shots.shots[i].prompt)).mean(0)
        emb = ((a + b) / 2)[None]  # (1, E)
        mid = pipe(
            "transition",
            text_embeddings=emb,
            start_keyframe=out[-1][-1],
            end_keyframe=pieces[i][0],
            frames=n,
            **kw,
        )[0]
        mid = _fade_to(_with_lens(mid), out[-1][-1])[1:]
        out.extend([mid, pieces[i]])
    return out

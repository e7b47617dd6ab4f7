"""The checks of what a caller asks for: prompt, keyframes, length, frame rate, seed, noise
generator, character track and text embeddings."""

from __future__ import annotations

import math
import numbers
import os
import warnings
from dataclasses import dataclass

import numpy as np
import torch

from cinecam.errors import InputError
from cinecam.structured_files import excerpt

MAX_PROMPT_CHARS = 2000
#: Clause tokens a prompt may fill at generation. The denoiser has no per-slot weights, and
#: training already packs a description's every sentence (up to 9 in the paper-size data), so
#: the config's ``max_sentences`` (8) would silently drop the last clause of a long prompt.
MIN_CLAUSE_SLOTS = 12
MAX_SAMPLES = 1024
#: Highest output frame rate; the lowest is the model's: its shot must keep 2 frames
#: (:func:`min_fps`).
MAX_FPS = 1000.0


class PromptWarning(UserWarning):
    """A prompt the model reads less of than it says: clauses beyond its slots, or no word of
    the captions' camera language. Generation goes on."""


def integer(value, name: str, what: str) -> int:
    """``value`` as an int: Python and numpy integers, not bools; else a one-line InputError
    saying what ``name`` must be (``what``) and what it got."""
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        return int(value)
    raise InputError(f"{name} must be {what}, got {_given(value)}")


def number(value, name: str, what: str) -> float:
    """``value`` as a finite float: Python and numpy reals, not bools or text; else a one-line
    InputError."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        v = float(value)
        if math.isfinite(v):
            return v
    raise InputError(f"{name} must be {what}, got {_given(value)}")


def _given(value) -> str:
    """A short excerpt of ``value`` and its type, for a message."""
    name = type(value).__name__
    if not isinstance(value, (str, bytes, numbers.Number, list, tuple)):
        return f"a {type(value).__module__}.{name}"  # an object's repr says little (an address)
    text = excerpt(value, 40)
    return text if isinstance(value, (int, float)) else f"{text} ({name})"


def min_fps(model_frames: int, model_fps: float) -> float:
    """The lowest output frame rate of a model whose shots are ``model_frames`` at
    ``model_fps``: the one that gives its whole shot 2 frames."""
    return 2.0 * model_fps / model_frames


def clause_slots(max_sentences: int) -> int:
    """Clause tokens per prompt for a denoiser trained with ``max_sentences`` per caption."""
    return max(max_sentences, MIN_CLAUSE_SLOTS)


def check_keyframe(kf, name: str) -> np.ndarray:
    """Validate one local keyframe (x, y, z, px, py); returns float64 (5,)."""
    try:
        arr = np.asarray(kf, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected 5 numbers x,y,z,px,py, got {kf!r:.40}") from None
    if arr.shape != (5,):
        raise InputError(f"{name}: expected 5 numbers x,y,z,px,py, got {arr.size}")
    for v, field in zip(arr, ("x", "y", "z", "px", "py")):
        if not math.isfinite(v):
            raise InputError(f"{name}: {field} is {v}, expected a finite number")
    for v, field in zip(arr[3:], ("px", "py")):
        if not -1.0 <= v <= 1.0:
            raise InputError(f"{name}: screen {field[1]} {v:g} is outside [-1, 1]")
    d = float(np.linalg.norm(arr[:3]))
    if not 0.05 <= d <= 10.0:
        raise InputError(
            f"{name}: camera distance {d:.3g} h is outside [0.05, 10] character heights"
        )
    return arr


def prompt_clauses(prompt: str | list[str], mode: str) -> list[str]:
    """The condition clauses of a prompt: split into clauses (a list is taken as its clauses),
    each ending with a full stop like the training sentences, then cut as the model's
    ``text_clauses`` ``mode`` says (:func:`cinecam.text.clauses.condition_clauses`)."""
    from cinecam.text.clauses import condition_clauses, split_clauses

    if isinstance(prompt, (list, tuple)):
        clauses = [str(c) for c in prompt]
    else:
        if not isinstance(prompt, str):
            raise InputError(f"prompt must be text, got {type(prompt).__name__}")
        if len(prompt) > MAX_PROMPT_CHARS:
            raise InputError(f"prompt is {len(prompt)} characters; the limit is {MAX_PROMPT_CHARS}")
        clauses = split_clauses(prompt)
    clauses = [c.strip() for c in clauses if c and c.strip()]
    if not clauses:
        raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
    for c in clauses:  # a byte that is not UTF-8 reaches argv as a lone surrogate (PEP 383)
        bad = next((ch for ch in c if "\ud800" <= ch <= "\udfff"), None)
        if bad is not None:
            byte = f"byte 0x{ord(bad) - 0xDC00:02x}" if ord(bad) >= 0xDC80 else "a lone surrogate"
            raise InputError(
                f"prompt is not UTF-8 text ({byte} at {ascii(c[:40])}): type it again as text"
            )
    if not any(ch.isalnum() for c in clauses for ch in c):  # zero-width spaces, emoji, dashes
        shown = ascii(" ".join(clauses))
        shown = shown if len(shown) <= 40 else shown[:37] + "..."
        raise InputError(
            f"prompt has no letters or digits, nothing to read (got {shown}): describe the "
            "shot, e.g. 'The camera pushes in.'"
        )
    # training sentences end with a full stop; give clauses the same punctuation
    clauses = [c if c[-1] in ".!?" else c + "." for c in clauses]
    return condition_clauses(clauses, mode)


def read_clauses(clauses: list[str], slots: int, warn: bool = True) -> tuple[list[str], list[str]]:
    """(the clauses the model reads, the ones it drops): a model has ``slots`` clause tokens.
    With ``warn``, a :class:`PromptWarning` says what is dropped, and another when no clause
    holds a word of the captions' camera language
    (:func:`cinecam.text.clauses.reads_as_camera_language`)."""
    from cinecam.text.clauses import reads_as_camera_language

    kept, dropped = list(clauses[:slots]), list(clauses[slots:])
    if not warn:
        return kept, dropped
    if dropped:
        first = dropped[0] if len(dropped[0]) <= 40 else dropped[0][:37] + "..."
        warnings.warn(
            f"prompt has {len(clauses)} clauses; the model reads the first {slots}: dropped "
            f"{len(dropped)} from {first!r}",
            PromptWarning,
            stacklevel=4,
        )
    if not reads_as_camera_language(kept):
        warnings.warn(
            "prompt has no word of the English camera language the model was trained on (e.g. "
            "'The camera pushes in. Low angle. A close-up.'); the shot may not follow it",
            PromptWarning,
            stacklevel=4,
        )
    return kept, dropped


def make_generator(seed: int | None, generator: torch.Generator | None):
    """(generator, recorded seed): ``seed`` k gives ``torch.Generator().manual_seed(k)``; a
    ``generator`` is used as it is (its seed is unknown: None); neither is seed 0. Giving both
    is an InputError, since only one of them can draw the noise."""
    if seed is not None and generator is not None:
        raise InputError("give seed or generator, not both (seed=k is generator=manual_seed(k))")
    if generator is not None:
        if isinstance(generator, torch.Generator):
            return generator, None
        if isinstance(generator, numbers.Integral) and not isinstance(generator, bool):
            hint = f"; for a seed, pass seed={int(generator)}"
        else:
            hint = "; for a seed, pass seed=k (a numpy Generator cannot draw torch's noise)"
        raise InputError(f"generator must be a torch.Generator, got {_given(generator)}{hint}")
    seed = integer(0 if seed is None else seed, "seed", "an integer in [0, 2**63)")
    if not 0 <= seed < 2**63:
        raise InputError(f"seed must be an integer in [0, 2**63), got {seed!r}")
    return torch.Generator().manual_seed(seed), seed


def check_track(track, frames: int, fps: float):
    """The character track of a shot of ``frames`` frames at ``fps``: None, a
    :class:`~cinecam.geometry.character.CharacterTrack` (one pose, or at least ``frames``), or a
    track file's path (.json, .csv, .bvh), read as ``cinecam generate --character-track`` reads
    it (:func:`cinecam.geometry.tracks.read_character_track`, default scale and head joint)."""
    from cinecam.geometry.character import CharacterTrack

    if track is None:
        return None
    if isinstance(track, (str, os.PathLike)):
        from cinecam.geometry.tracks import read_character_track

        return read_character_track(track, frames, fps)
    if not isinstance(track, CharacterTrack):
        raise InputError(
            f"track must be a CharacterTrack or a track file's path, got {_given(track)} (read "
            "other options with cinecam.geometry.tracks.read_character_track)"
        )
    track.frames(frames)  # a moving track shorter than the shot: refused before sampling
    return track


def check_text_embeddings(emb, width: int, slots: int) -> torch.Tensor:
    """Condition tokens a caller gives instead of a prompt's: (k, ``width``) real numbers, 1 <= k
    <= ``slots``, finite; returned as a float32 tensor (numpy arrays and float64 accepted)."""
    if isinstance(emb, np.ndarray):
        emb = torch.from_numpy(emb) if emb.dtype.kind in "fiub" else emb
    if not isinstance(emb, torch.Tensor):
        raise InputError(
            f"text_embeddings must be a (k, {width}) tensor of standardised condition tokens, "
            f"got {_given(emb)}"
        )
    if not emb.is_floating_point():
        raise InputError(
            f"text_embeddings must hold floating-point numbers, got dtype {str(emb.dtype)[6:]}"
        )
    if emb.ndim != 2 or emb.shape[1] != width or not 1 <= emb.shape[0] <= slots:
        raise InputError(
            f"text_embeddings must be (k, {width}) with k in [1, {slots}] (the model's clause "
            f"slots and text width), got shape {tuple(emb.shape)}"
        )
    emb = emb.detach().to("cpu", torch.float32)
    if not torch.isfinite(emb).all():
        raise InputError("text_embeddings hold NaN or infinite values")
    return emb


@dataclass(frozen=True)
class Shot:
    """A checked request for one prompt.

    Attributes:
        prompt: the prompt as recorded in the output (a list of clauses joined by spaces).
        clauses: its condition clauses.
        num_samples: N, in [1, :data:`MAX_SAMPLES`].
        start_keyframe, end_keyframe: (5,) float64 local keyframes or None.
        frames: output frames, in [2, ``full``].
        full: frames of the model's whole duration at ``fps``.
        fps: output frames per second, in [:func:`min_fps`, :data:`MAX_FPS`].
        character_height: metres per local unit.
        dropped: the prompt's clauses beyond the model's slots, which it does not read.
    """

    prompt: str
    clauses: list[str]
    num_samples: int
    start_keyframe: np.ndarray | None
    end_keyframe: np.ndarray | None
    frames: int
    full: int
    fps: float
    character_height: float
    dropped: tuple[str, ...] = ()

    def keyframes(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Start and end keyframes repeated per sample: (N, 5) each, or None."""
        n = self.num_samples
        return tuple(None if k is None else np.repeat(k[None], n, 0) for k in (
            self.start_keyframe, self.end_keyframe))  # fmt: skip


def check_shot(
    prompt, num_samples, start_keyframe, end_keyframe, frames, fps, character_height, full_at,
    text_mode: str, slots: int = MIN_CLAUSE_SLOTS, lowest_fps: float = 1e-3, warn: bool = True,
) -> Shot:  # fmt: skip
    """A :class:`Shot`, or a one-line InputError for the first bad argument; ``full_at(fps)`` is
    the model's duration in frames at ``fps``, ``slots`` its clause tokens and ``lowest_fps``
    its :func:`min_fps`; ``warn``: the prompt's :class:`PromptWarning` (not when it is only
    recorded)."""
    samples = f"an integer in [1, {MAX_SAMPLES}]"
    num_samples = integer(num_samples, "num_samples", samples)
    if not 1 <= num_samples <= MAX_SAMPLES:
        raise InputError(f"num_samples must be {samples}, got {num_samples}")
    rate = f"a number of frames per second in [{lowest_fps:.3g}, {MAX_FPS:g}]"
    fps = number(fps, "fps", rate)  # checked before sampling, not after
    if not lowest_fps <= fps <= MAX_FPS:
        raise InputError(
            f"fps must be {rate} (at least 2 frames over the model's shot), got {fps:g}"
        )
    character_height = number(character_height, "character_height", "a positive number (metres)")
    if character_height <= 0:
        raise InputError(
            f"character_height must be a positive number (metres), got {character_height:g}"
        )
    full = full_at(fps)
    length = f"an integer in [2, {full}] for this model at {fps:g} fps"
    frames = full if frames is None else integer(frames, "frames", length)
    if not 2 <= frames <= full:
        raise InputError(f"frames must be {length}, got {frames}")
    clauses, dropped = read_clauses(prompt_clauses(prompt, text_mode), slots, warn)
    skf = None if start_keyframe is None else check_keyframe(start_keyframe, "start keyframe")
    ekf = None if end_keyframe is None else check_keyframe(end_keyframe, "end keyframe")
    text = prompt if isinstance(prompt, str) else " ".join(map(str, prompt))
    return Shot(
        text, clauses, num_samples, skf, ekf, frames, full, fps, character_height, tuple(dropped)
    )

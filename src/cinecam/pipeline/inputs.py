"""The checks of what a caller asks for: prompt, keyframes, length, frame rate, seed."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from cinecam.errors import InputError

MAX_PROMPT_CHARS = 2000
#: Clause tokens a prompt may fill at generation. The denoiser has no per-slot weights, and
#: training already packs a description's every sentence (up to 9 in the paper-size data), so
#: the config's ``max_sentences`` (8) would silently drop the last clause of a long prompt.
MIN_CLAUSE_SLOTS = 12
MAX_SAMPLES = 1024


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
    # training sentences end with a full stop; give clauses the same punctuation
    clauses = [c if c[-1] in ".!?" else c + "." for c in clauses]
    if not clauses:
        raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
    return condition_clauses(clauses, mode)


def make_generator(seed: int | None, generator: torch.Generator | None):
    """(generator, recorded seed): ``seed`` k gives ``torch.Generator().manual_seed(k)``; a
    ``generator`` is used as it is (its seed is unknown: None); neither is seed 0. Giving both
    is an InputError, since only one of them can draw the noise."""
    if seed is not None and generator is not None:
        raise InputError("give seed or generator, not both (seed=k is generator=manual_seed(k))")
    if generator is not None:
        return generator, None
    seed = 0 if seed is None else seed
    if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**63):
        raise InputError(f"seed must be an integer in [0, 2**63), got {seed!r}")
    return torch.Generator().manual_seed(seed), seed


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
        fps: output frames per second, in (0, 1000].
        character_height: metres per local unit.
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

    def keyframes(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Start and end keyframes repeated per sample: (N, 5) each, or None."""
        n = self.num_samples
        return tuple(None if k is None else np.repeat(k[None], n, 0) for k in (
            self.start_keyframe, self.end_keyframe))  # fmt: skip


def check_shot(
    prompt, num_samples, start_keyframe, end_keyframe, frames, fps, character_height, full_at,
    text_mode: str,
) -> Shot:  # fmt: skip
    """A :class:`Shot`, or a one-line InputError for the first bad argument; ``full_at(fps)`` is
    the model's duration in frames at ``fps``."""
    from cinecam.geometry.character import positive_number

    if not isinstance(num_samples, int) or not 1 <= num_samples <= MAX_SAMPLES:
        raise InputError(f"num_samples must be in [1, {MAX_SAMPLES}], got {num_samples}")
    positive_number(fps, "fps")  # checked before sampling, not after
    if fps > 1000:
        raise InputError(f"fps {fps:g} is above 1000")
    positive_number(character_height, "character_height")
    full = full_at(fps)
    frames = full if frames is None else frames
    if not isinstance(frames, int) or not 2 <= frames <= full:
        raise InputError(
            f"frames must be in [2, {full}] for this model at {fps:g} fps, got {frames}"
        )
    clauses = prompt_clauses(prompt, text_mode)
    skf = None if start_keyframe is None else check_keyframe(start_keyframe, "start keyframe")
    ekf = None if end_keyframe is None else check_keyframe(end_keyframe, "end keyframe")
    text = prompt if isinstance(prompt, str) else " ".join(map(str, prompt))
    return Shot(text, clauses, num_samples, skf, ekf, frames, full, fps, character_height)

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


KEYFRAME_FIELDS = ("x", "y", "z", "px", "py", "fov_deg", "roll_deg")


def check_keyframe(kf, name: str) -> np.ndarray:
    """Validate one local keyframe: 5 numbers (x, y, z, px, py) or 7 with the lens
    (..., fov_deg, roll_deg); returns float64 (5,) or (7,).

    Raises:
        InputError: one line: another count (6 included), a non-finite value, the head further
            than SCREEN_LIMIT from the image centre, the camera closer than 0.05 h or further
            than 10 h, a field of view outside (5, 120) or a roll outside (-90, 90) degrees.
    """
    from cinecam.geometry.conventions import SCREEN_LIMIT, check_lens

    expected = "5 numbers x,y,z,px,py or 7 with fov_deg,roll_deg"
    try:
        arr = np.asarray(kf, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected {expected}, got {kf!r:.40}") from None
    if arr.shape not in ((5,), (7,)):
        raise InputError(f"{name}: expected {expected}, got {arr.size}")
    for v, field in zip(arr, KEYFRAME_FIELDS):
        if not math.isfinite(v):
            raise InputError(f"{name}: {field} is {v}, expected a finite number")
    for v, field in zip(arr[3:5], ("px", "py")):
        if not -SCREEN_LIMIT <= v <= SCREEN_LIMIT:
            raise InputError(
                f"{name}: screen {field[1]} {v:g} is outside [-{SCREEN_LIMIT:g}, {SCREEN_LIMIT:g}]"
            )
    d = float(np.linalg.norm(arr[:3]))
    if not 0.05 <= d <= 10.0:
        raise InputError(
            f"{name}: camera distance {d:.3g} h is outside [0.05, 10] character heights"
        )
    if arr.size == 7:
        check_lens(arr[None, 5:7], label=lambda i: name)
    return arr


#: Aliases of shot words accepted by :func:`framing_keyframe` (after lower-casing and turning
#: spaces and hyphens into underscores).
FRAMING_ALIASES = {
    "ecu": "extreme_close_up", "cu": "close_up", "mcu": "medium_close_up", "ms": "medium",
    "mid": "medium", "ls": "long", "wide": "long", "full": "long", "els": "extreme_long",
    "extreme_wide": "extreme_long", "eye": "eye_level", "centre": "center",
    "high_angle": "high", "low_angle": "low", "front_right": "right_front",
    "front_left": "left_front", "back_right": "right_back", "back_left": "left_back",
    "behind": "back", "centered": "center", "centred": "center",
}  # fmt: skip


def _framing_word(word: str) -> str:
    w = word.strip().lower().replace("-", "_").replace(" ", "_")
    return FRAMING_ALIASES.get(w, w)


def framing_keyframe(framing, name: str = "framing") -> np.ndarray:
    """A local keyframe from shot words, each the centre of its property range.

    Args:
        framing: ``"scale[,angle[,view[,screen_x[,screen_y]]]][,fov=DEG][,roll=DEG]"`` or the
            same items as a list, e.g. ``"close_up,low,front,left"`` or
            ``["medium", "eye_level", "right_front", "center", "middle", "fov=30"]``. Words are
            keys of the property tables of :mod:`cinecam.data.synthetic.properties` (``SCALES``,
            ``ANGLES``, ``VIEWS``, ``SCREEN_X``, ``SCREEN_Y``) or their
            :data:`FRAMING_ALIASES`; missing words default to eye_level, front, center, middle.
        name: what the messages call the value (e.g. ``"--start-framing"``).

    Returns:
        float64 (5,) ``(x, y, z, px, py)``, or (7,) with ``(fov_deg, roll_deg)`` when ``fov=``
        or ``roll=`` is given (the other then defaults to 45 degrees / 0).

    Raises:
        InputError: one line naming the unknown word or the bad number.
    """
    from cinecam.data.synthetic.properties import ANGLES, SCALES, SCREEN_X, SCREEN_Y, VIEWS
    from cinecam.geometry.conventions import DEFAULT_FOV_DEG, spherical_to_cartesian

    if isinstance(framing, str):
        items = [w for w in framing.split(",") if w.strip()]
    elif isinstance(framing, (list, tuple)) and all(isinstance(w, str) for w in framing):
        items = list(framing)
    else:
        raise InputError(f"{name}: expected shot words such as 'close_up,low,front,left'")
    words, lens = [], {}
    for item in items:
        if "=" in item:
            key, _, value = item.partition("=")
            key = key.strip().lower()
            if key not in ("fov", "roll") or key in lens:
                raise InputError(f"{name}: unknown or repeated item {excerpt(item)} (fov=, roll=)")
            try:
                lens[key] = float(value)
            except ValueError:
                raise InputError(f"{name}: {key} must be degrees, got {excerpt(value)}") from None
        else:
            words.append(_framing_word(item))
    tables = (("shot scale", SCALES), ("shot angle", ANGLES), ("view", VIEWS),
              ("screen x", SCREEN_X), ("screen y", SCREEN_Y))  # fmt: skip
    if not 1 <= len(words) <= len(tables):
        raise InputError(
            f"{name}: expected 1 to 5 words scale,angle,view,screen_x,screen_y, got {len(words)}"
        )
    chosen = dict(
        zip(("scale", "angle", "view", "sx", "sy"), ("", "eye_level", "front", "center", "middle"))
    )
    for key, word, (what, table) in zip(chosen, words, tables):
        if word not in table:
            raise InputError(f"{name}: unknown {what} {excerpt(word)} (choose {', '.join(table)})")
        chosen[key] = word
    d = sum(SCALES[chosen["scale"]]) / 2
    phi = sum(ANGLES[chosen["angle"]]) / 2
    xyz = spherical_to_cartesian(d, phi, VIEWS[chosen["view"]])
    values = [*xyz, sum(SCREEN_X[chosen["sx"]]) / 2, sum(SCREEN_Y[chosen["sy"]]) / 2]
    if lens:
        values += [lens.get("fov", DEFAULT_FOV_DEG), lens.get("roll", 0.0)]
    return check_keyframe(values, name)


def lens_over_shot(start, end, length: int, frames: int) -> np.ndarray | None:
    """The lens of a generated shot from its pinned keyframe lenses, (frames, 2) or None.

    Args:
        start, end: (2,) (fov_deg, roll_deg) pinned on the first / last keyframe, or None.
        length: frames of motion (the move ends at frame ``length - 1`` and holds after).
        frames: frames of the shot.

    Returns:
        None when neither is pinned (the default lens); one pinned lens held on every frame;
        two eased from one to the other over the move with a smoothstep (zero speed at both
        ends) and held from the move's end on.
    """
    if start is None and end is None:
        return None
    a = np.asarray(start if start is not None else end, np.float64)
    b = np.asarray(end if end is not None else start, np.float64)
    if np.array_equal(a, b):
        return np.tile(a[None], (frames, 1))
    n = np.arange(frames, dtype=np.float64)
    u = np.clip(n / max(min(length, frames) - 1, 1), 0.0, 1.0)
    w = (u * u * (3.0 - 2.0 * u))[:, None]  # (frames, 1)
    return (1.0 - w) * a[None] + w * b[None]


#: What a prompt that names nothing the model can make is read as: a still camera.
STILL_PROMPT = "the camera stays still"


def prompt_clauses(prompt: str | list[str], mode: str, grammar: str | None = None) -> list[str]:
    """The condition clauses of a prompt.

    A list is taken as its clauses (each ending with a full stop like the training sentences,
    then cut as the model's ``text_clauses`` ``mode`` says,
    :func:`cinecam.text.clauses.condition_clauses`). A string is read by the prompt reader
    (:func:`cinecam.text.reader.read_prompt` for the model's ``grammar``) and rewritten into the
    captions' sentences, cut the same way; a string that names nothing the model can make reads
    as a still camera. With ``grammar=None`` a string is only split on its punctuation (the
    route before the reader, kept for comparisons).
    """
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
    if isinstance(prompt, str) and grammar is not None:
        from cinecam.text.reader import read_prompt

        clauses = list(read_prompt(prompt, grammar=grammar).model_clauses(mode))
        clauses = clauses or list(read_prompt(STILL_PROMPT, grammar=grammar).model_clauses(mode))
    # training sentences end with a full stop; give clauses the same punctuation
    clauses = [c if c[-1] in ".!?" else c + "." for c in clauses]
    return condition_clauses(clauses, mode)


def read_clauses(
    clauses: list[str], slots: int, warn: bool = True, typed: list[str] | None = None
) -> tuple[list[str], list[str]]:
    """(the clauses the model reads, the ones it drops): a model has ``slots`` clause tokens.
    With ``warn``, a :class:`PromptWarning` says what is dropped, and another when no clause
    of what was ``typed`` (default: ``clauses``) holds a word of the captions' camera language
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
    if not reads_as_camera_language(kept if typed is None else typed):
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
        start_lens, end_lens: (2,) float64 (fov_deg, roll_deg) pinned on a keyframe, or None.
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
    start_lens: np.ndarray | None = None
    end_lens: np.ndarray | None = None

    def keyframes(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Start and end keyframes repeated per sample: (N, 5) each, or None."""
        n = self.num_samples
        return tuple(None if k is None else np.repeat(k[None], n, 0) for k in (
            self.start_keyframe, self.end_keyframe))  # fmt: skip


def check_shot(
    prompt, num_samples, start_keyframe, end_keyframe, frames, fps, character_height, full_at,
    text_mode: str, slots: int = MIN_CLAUSE_SLOTS, lowest_fps: float = 1e-3, warn: bool = True,
    lens=None, grammar: str | None = None,
) -> Shot:  # fmt: skip
    """A :class:`Shot`, or a one-line InputError for the first bad argument; ``full_at(fps)`` is
    the model's duration in frames at ``fps``, ``slots`` its clause tokens and ``lowest_fps``
    its :func:`min_fps`; ``warn``: the prompt's :class:`PromptWarning` (not when it is only
    recorded); ``lens``: (fov_deg, roll_deg) for frames no keyframe pins the lens of;
    ``grammar``: the model's, for the prompt reader (:func:`prompt_clauses`)."""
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
    # what was typed, split as before the reader, for the camera-language warning only
    typed = prompt_clauses(prompt, text_mode) if warn and isinstance(prompt, str) else None
    clauses, dropped = read_clauses(prompt_clauses(prompt, text_mode, grammar), slots, warn, typed)
    skf = None if start_keyframe is None else check_keyframe(start_keyframe, "start keyframe")
    ekf = None if end_keyframe is None else check_keyframe(end_keyframe, "end keyframe")
    lens_pins = [None if k is None or k.size == 5 else k[5:7] for k in (skf, ekf)]
    if lens is not None and all(x is None for x in lens_pins):
        from cinecam.geometry.conventions import check_lens

        held = check_lens(np.asarray(lens, np.float64).reshape(1, 2), label=lambda i: "lens")[0]
        lens_pins = [held, held]
    lens = lens_pins
    if warn and (lens[0] is not None or lens[1] is not None):
        a, b = (x if x is not None else y for x, y in ((lens[0], lens[1]), (lens[1], lens[0])))
        if not np.array_equal(a, b):
            warnings.warn(
                "this model does not generate the lens: the field of view and roll are eased "
                "from the start keyframe's to the end keyframe's over the move",
                PromptWarning,
                stacklevel=3,
            )
    skf, ekf = (None if k is None else k[:5] for k in (skf, ekf))
    text = prompt if isinstance(prompt, str) else " ".join(map(str, prompt))
    return Shot(
        text, clauses, num_samples, skf, ekf, frames, full, fps, character_height, tuple(dropped),
        lens[0], lens[1],
    )  # fmt: skip

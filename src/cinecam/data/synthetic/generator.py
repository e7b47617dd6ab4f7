"""The synthetic dataset generator (paper section 4.4.1 and appendix A), vectorised and sharded.

Every sequence combines a movement with a shot angle, shot scale(s), view direction(s), screen
position and velocity drawn from :mod:`cinecam.data.synthetic.properties`, and carries its full
description from :mod:`cinecam.data.synthetic.captions`.

Determinism: sequences are made in fixed chunks of :data:`CHUNK_SIZE`; chunk k draws from
``SeedSequence(seed, spawn_key=(k,))`` and always draws a full chunk. Sequence i is therefore the
same for a seed whatever the total count, the shard size or the number of worker processes.

Timing: the motion takes L frames of a 300-frame, 30 fps sequence (L from the velocity's range;
a static shot is all motion, L = 300) and holds its last frame to the end. With ``frames`` F != 300
the same motion is resampled: ``length`` = round(L F / 300) frames of motion, sampled at evenly
spaced progress values, so the last motion frame is exactly the motion's end (linear
interpolation in the movement's own parameters: distance, z, y or azimuth).

Which frames each label describes is recorded per sequence in ``meta["at"]`` (see
:data:`LABEL_FRAMES`): "all" frames, the "first" frame, or the "end" (frame length - 1 and the
padding after it).

Grammars: ``"paper"`` (this module's chunks: the paper's six movements, bit for bit as before
the film grammar existed) and ``"film"`` (:mod:`cinecam.data.synthetic.film`: the crew's moves,
the lens, roll and a walking character). The paper grammar's lens is (45 deg, 0) and its track
zeros.

On disk (format version 2, see docs/DATA.md): ``shard-00000.npz`` ... (``local`` float32
(n, F, 5), ``lens`` float32 (n, F, 2), ``track`` float32 (n, F, 4), ``length`` int32 (n,)),
``meta.jsonl`` (one JSON object per sequence, in order) and ``dataset.json`` (with
``"grammar"``), written last with ``"complete": true``. Each file is written atomically.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from cinecam.atomic import (
    NAME_EXTRA,
    PathLock,
    atomic_path,
    atomic_write_text,
    check_name_length,
    remove_stale_temps,
    write_error,
)
from cinecam.data.synthetic import film
from cinecam.data.synthetic import movements as mv
from cinecam.data.synthetic import properties as props
from cinecam.data.synthetic.captions import Picker, describe
from cinecam.errors import InputError, check
from cinecam.geometry.conventions import DEFAULT_FOV_DEG, TWO_PI, spherical_to_cartesian

#: Sequences per random chunk (fixed: changing it changes every dataset).
CHUNK_SIZE = 256
#: On-disk format version written to dataset.json.
FORMAT_VERSION = 2
#: Generator grammars: the paper's six movements, and the film crew's moves.
GRAMMARS = ("film", "paper")
#: The grammar of ``cinecam data generate`` without ``--grammar``.
DEFAULT_GRAMMAR = "film"
#: Frames and frame rate of the paper's sequences.
BASE_FRAMES = props.VELOCITY_FRAMES
BASE_FPS = props.VELOCITY_FPS
DEFAULT_SHARD_SIZE = 1000
#: Named dataset sizes for ``cinecam data generate --preset``.
PRESETS = {"paper": 25_000, "small": 2_000, "tiny": 200}
#: Views a pan may start from: from straight in front of or behind the character a move along
#: its forward axis is an approach, not a pan.
PAN_VIEWS = ("right_front", "right", "right_back", "left_back", "left", "left_front")

_ALL = {
    "angle": "all",
    "scale_start": "all",
    "scale_end": "all",
    "view_start": "all",
    "view_end": "all",
    "screen_x": "all",
    "screen_y": "all",
}
_DOLLY = {**_ALL, "scale_start": "first", "scale_end": "end"}
_BOOM = {**_ALL, "angle": "first", "scale_start": "first", "scale_end": None, "screen_y": "first"}
#: movement -> label -> the frames the label (and its sentence) describes; None: not stated.
LABEL_FRAMES: dict[str, dict[str, str | None]] = {
    "static": _ALL,
    "push_in": _DOLLY,
    "pull_out": _DOLLY,
    "pan": {
        **_ALL,
        "angle": "first",
        "scale_start": "first",
        "scale_end": None,
        "view_start": "first",
        "view_end": None,
    },
    "boom_up": _BOOM,
    "boom_down": _BOOM,
    "orbit": {**_ALL, "view_start": "first", "view_end": "end"},
}

_SCALE_NAMES = list(props.SCALES)
_VIEW_NAMES = list(props.VIEWS)
_ANGLE_NAMES = list(props.ANGLES)
_SX_NAMES = list(props.SCREEN_X)
_SY_NAMES = list(props.SCREEN_Y)
_VEL_NAMES = list(props.VELOCITIES)
_PAN_VIEW_IDX = np.array([_VIEW_NAMES.index(v) for v in PAN_VIEWS])


@dataclass(frozen=True)
class SyntheticSet:
    """Generated sequences held in memory.

    Attributes:
        local: float32 (N, frames, 5) local frames (x, y, z, px, py), relative to the current
            head and heading.
        length: int32 (N,) frames of motion before the static padding.
        meta: one label dict per sequence (see docs/DATA.md).
        frames: frames per sequence.
        fps: frame rate (30 * frames / 300: the sequences always span 10 s).
        lens: float32 (N, frames, 2) (fov_deg vertical, roll_deg).
        track: float32 (N, frames, 4) the character's head (x, y, z in h, first-frame character
            frame) and heading change (radians); zeros for a standing character.
        grammar: "paper" or "film".
    """

    local: np.ndarray
    length: np.ndarray
    meta: list[dict]
    frames: int
    fps: float
    lens: np.ndarray
    track: np.ndarray
    grammar: str


def fps_for(frames: int) -> float:
    """Frame rate of a ``frames``-frame set (every set spans the paper's 10 s window)."""
    return BASE_FPS * frames / BASE_FRAMES


def _check_frames(frames: int) -> None:
    check(
        isinstance(frames, int) and 2 <= frames <= BASE_FRAMES,
        f"frames: {frames} is outside [2, {BASE_FRAMES}]",
    )


def _draw_ranges(rng: np.random.Generator, table: dict, idx: np.ndarray) -> np.ndarray:
    return props.draw_uniform(rng, props.range_table(table)[idx])


def _draw_theta(rng: np.random.Generator, view_idx: np.ndarray) -> np.ndarray:
    nominal = np.array(list(props.VIEWS.values()))[view_idx]
    jitter = props.VIEW_JITTER * (1.0 - props.DRAW_INSET)
    return np.mod(nominal + rng.uniform(-jitter, jitter, view_idx.shape), TWO_PI)


def _generate_chunk(chunk: int, seed: int, frames: int) -> tuple[np.ndarray, np.ndarray, list]:
    """One chunk of CHUNK_SIZE sequences: (local float32 (C, F, 5), length int32 (C,), meta)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chunk,)))
    c = CHUNK_SIZE

    # 1. labels: every draw is made for the whole chunk, so consumption never depends on data
    cls = rng.integers(0, len(props.MOVEMENT_CLASSES), c)
    boom_up = rng.random(c) < 0.5
    names = np.array(props.MOVEMENT_CLASSES, dtype=object)[cls]
    names[cls == props.movement_class("boom_up")] = "boom_down"
    names[(cls == props.movement_class("boom_up")) & boom_up] = "boom_up"
    angle = rng.integers(0, len(_ANGLE_NAMES), c)
    scale_a = rng.integers(0, len(_SCALE_NAMES), c)
    scale_b = rng.integers(0, len(_SCALE_NAMES) - 1, c)
    scale_b = scale_b + (scale_b >= scale_a)  # a distinct second scale
    view_a = rng.integers(0, len(_VIEW_NAMES), c)
    view_pan = _PAN_VIEW_IDX[rng.integers(0, len(_PAN_VIEW_IDX), c)]
    view_b = rng.integers(0, len(_VIEW_NAMES) - 1, c)
    sx = rng.integers(0, len(_SX_NAMES), c)
    sy = rng.integers(0, len(_SY_NAMES), c)
    vel = rng.integers(0, len(_VEL_NAMES), c)
    vel_lo = np.array([lo for lo, _ in props.VELOCITIES.values()])[vel]
    vel_hi = np.array([hi for _, hi in props.VELOCITIES.values()])[vel]
    motion_300 = rng.integers(vel_lo, vel_hi + 1)
    clockwise = rng.random(c) < 0.5
    pan_plus = rng.random(c) < 0.5
    pan_travel = rng.uniform(*mv.PAN_TRAVEL, c)
    boom_travel = rng.uniform(*mv.BOOM_TRAVEL, c)

    is_ = {m: names == m for m in props.MOVEMENTS}
    # push in ends closer (smaller scale index), pull out farther; other moves keep one scale
    lo_s, hi_s = np.minimum(scale_a, scale_b), np.maximum(scale_a, scale_b)
    scale0 = np.where(is_["push_in"], hi_s, np.where(is_["pull_out"], lo_s, scale_a))
    scale1 = np.where(is_["push_in"], lo_s, np.where(is_["pull_out"], hi_s, scale0))
    view0 = np.where(is_["pan"], view_pan, view_a)
    view1 = view_b + (view_b >= view0)  # orbit end view, distinct from the start
    velocity = np.where(is_["static"], -1, vel)
    motion_300 = np.where(is_["static"], BASE_FRAMES, motion_300)

    # 2. continuous parameters inside the ranges
    phi = _draw_ranges(rng, props.ANGLES, angle)
    d0 = _draw_ranges(rng, props.SCALES, scale0)
    d1 = _draw_ranges(rng, props.SCALES, scale1)
    theta0 = _draw_theta(rng, view0)
    theta1 = _draw_theta(rng, view1)
    px = _draw_ranges(rng, props.SCREEN_X, sx)
    py = _draw_ranges(rng, props.SCREEN_Y, sy)

    # 3. movement parameters within the geometric bounds
    xyz0 = spherical_to_cartesian(d0, phi, theta0)  # (C, 3)
    cap_plus, cap_minus = mv.pan_travel_limits(xyz0)
    want = pan_travel * d0
    cap_pref = np.where(pan_plus, cap_plus, cap_minus)
    cap_other = np.where(pan_plus, cap_minus, cap_plus)
    flip = (cap_pref < mv.PAN_TRAVEL[0] * d0) & (cap_other > cap_pref)
    plus = pan_plus ^ flip
    travel_z = np.where(plus, 1.0, -1.0) * np.minimum(want, np.where(flip, cap_other, cap_pref))
    up = is_["boom_up"]
    dpy = np.minimum(boom_travel, mv.boom_travel_limit(d0, phi, py, up))
    travel_y = np.where(up, 1.0, -1.0) * dpy * d0
    turn = np.where(clockwise, np.mod(theta1 - theta0, TWO_PI), -np.mod(theta0 - theta1, TWO_PI))

    # 4. frames: motion over `length` frames, then the last frame held
    length = np.where(
        is_["static"], frames, np.maximum(np.rint(motion_300 * frames / BASE_FRAMES), 2)
    ).astype(np.int32)
    s = mv.motion_progress(length, frames)  # (C, F)
    local = np.empty((c, frames, 5), np.float64)
    for m, sel in is_.items():
        if not sel.any():
            continue
        a = (d0[sel], phi[sel], theta0[sel], px[sel], py[sel])
        if m == "static":
            local[sel] = mv.static_motion(*a, s[sel])
        elif m in ("push_in", "pull_out"):
            local[sel] = mv.dolly_motion(d0[sel], d1[sel], *a[1:], s[sel])
        elif m == "pan":
            local[sel] = mv.pan_motion(*a, travel_z[sel], s[sel])
        elif m in ("boom_up", "boom_down"):
            local[sel] = mv.boom_motion(*a, travel_y[sel], s[sel])
        else:
            local[sel] = mv.orbit_motion(d0[sel], phi[sel], theta0[sel], turn[sel], *a[3:], s[sel])

    # 5. labels and captions
    pan_dir = mv.pan_direction(xyz0[:, 0], travel_z)
    pick = Picker(rng)
    meta = []
    for i in range(c):
        m = names[i]
        at = LABEL_FRAMES[m]
        direction = None
        if m == "orbit":
            direction = "clockwise" if clockwise[i] else "counter_clockwise"
        elif m == "pan":
            direction = pan_dir[i]
        labels = {
            "movement": m,
            "movement_class": int(cls[i]),
            "direction": direction,
            "angle": _ANGLE_NAMES[angle[i]],
            "scale_start": _SCALE_NAMES[scale0[i]],
            "scale_end": _SCALE_NAMES[scale1[i]] if at["scale_end"] else None,
            "view_start": _VIEW_NAMES[view0[i]],
            "view_end": _VIEW_NAMES[view1[i] if m == "orbit" else view0[i]]
            if at["view_end"]
            else None,
            "screen_x": _SX_NAMES[sx[i]],
            "screen_y": _SY_NAMES[sy[i]],
            "velocity": _VEL_NAMES[velocity[i]] if velocity[i] >= 0 else None,
            "seconds": round(float(motion_300[i]) / BASE_FPS, 3),
            "at": at,
        }
        sentences, sentence_props = describe(labels, pick)
        labels["sentences"] = sentences
        labels["sentence_properties"] = sentence_props
        meta.append(labels)
    return local.astype(np.float32), length, meta


def _paper_chunk(chunk: int, seed: int, frames: int):
    """A paper-grammar chunk with its default lens (45 deg, 0) and standing-character track."""
    local, length, meta = _generate_chunk(chunk, seed, frames)
    lens = np.zeros(local.shape[:2] + (2,), np.float32)
    lens[..., 0] = DEFAULT_FOV_DEG
    track = np.zeros(local.shape[:2] + (4,), np.float32)
    return local, lens, track, length, meta


def _chunk(chunk: int, seed: int, frames: int, grammar: str):
    """(local, lens, track, length, meta) of one chunk of a grammar."""
    if grammar == "paper":
        return _paper_chunk(chunk, seed, frames)
    return film.generate_film_chunk(chunk, seed, frames, CHUNK_SIZE, BASE_FRAMES)


def _generate_range(start: int, stop: int, seed: int, frames: int, grammar: str = "paper"):
    """Sequences [start, stop) of a seed: (local (n, F, 5), lens (n, F, 2), track (n, F, 4),
    length (n,), meta)."""
    first, last = start // CHUNK_SIZE, (stop - 1) // CHUNK_SIZE
    parts = [_chunk(k, seed, frames, grammar) for k in range(first, last + 1)]
    a, b = start - first * CHUNK_SIZE, stop - first * CHUNK_SIZE
    arrays = [np.concatenate([p[j] for p in parts])[a:b] for j in range(4)]
    meta = [m for p in parts for m in p[4]][a:b]
    return (*arrays, meta)


def _check_grammar(grammar: str) -> None:
    check(
        isinstance(grammar, str) and grammar in GRAMMARS,
        f"grammar: {grammar!r} is not one of {', '.join(GRAMMARS)}",
    )


def _check_count(n: int) -> None:
    check(isinstance(n, int) and not isinstance(n, bool) and n > 0, f"sequences: {n} must be > 0")


def _check_seed(seed: int) -> None:
    check(isinstance(seed, int) and seed >= 0, f"seed: {seed} must be an integer >= 0")


def generate_sequences(
    n: int, seed: int, frames: int = BASE_FRAMES, grammar: str = "paper"
) -> SyntheticSet:
    """Generate ``n`` sequences in memory (sequence i is the same for any ``n`` and seed).

    Args:
        n: number of sequences (> 0).
        seed: non-negative integer seed.
        frames: frames per sequence, in [2, 300] (300: the paper's 30 fps; 60: the evaluation
            size, 6 fps over the same 10 s).
        grammar: "paper" (default here, as the evaluator's reference sets and the shipped
            models use it) or "film".
    """
    _check_count(n)
    _check_seed(seed)
    _check_frames(frames)
    _check_grammar(grammar)
    local, lens, track, length, meta = _generate_range(0, n, seed, frames, grammar)
    return SyntheticSet(
        local=local,
        length=length,
        meta=meta,
        frames=frames,
        fps=fps_for(frames),
        lens=lens,
        track=track,
        grammar=grammar,
    )


def shard_name(index: int) -> str:
    """File name of shard ``index``."""
    return f"shard-{index:05d}.npz"


def _write_shard(args: tuple) -> list[dict]:
    """Worker: generate one shard and write it atomically; returns its meta lines."""
    out_dir, index, start, stop, seed, frames, grammar = args
    local, lens, track, length, meta = _generate_range(start, stop, seed, frames, grammar)
    with atomic_path(Path(out_dir) / shard_name(index)) as tmp, open(tmp, "wb") as f:
        np.savez(f, local=local, lens=lens, track=track, length=length)
    return meta


_DATASET_FILE = re.compile(r"^\.?(shard-\d+\.npz|meta\.jsonl|dataset\.json)(\.tmp-.*)?$")


def _is_dataset_file(name: str) -> bool:
    """A file a dataset writer makes (shards, meta.jsonl, dataset.json or their temps)."""
    return bool(_DATASET_FILE.match(name))


def _check_target(out_dir: Path, overwrite: bool) -> str:
    """How the finished dataset goes into ``out_dir``, refused before any work: "rename"
    (missing or empty folder) or "replace" (the files of a dataset there are replaced; other
    files are kept). An unfinished dataset (no dataset.json, only dataset files: a killed or
    interrupted run) is replaced without ``overwrite``."""
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"{out_dir}: exists and is not a folder")
    if not out_dir.exists():
        return "rename"
    entries = list(out_dir.iterdir())
    if not entries:
        return "rename"
    unfinished = not (out_dir / "dataset.json").exists() and all(
        p.is_file() and _is_dataset_file(p.name) for p in entries
    )
    if not (overwrite or unfinished):
        raise InputError(f"{out_dir}: folder is not empty (pass --overwrite to replace it)")
    if not os.access(out_dir, os.W_OK):
        raise InputError(f"{out_dir}: folder is not writable")
    return "replace"


def _install(tmp: Path, out_dir: Path, how: str) -> None:
    """Move the complete dataset in ``tmp`` to ``out_dir``: one rename of the folder, or (into
    a folder with other files) the old dataset files out and the new ones in, dataset.json
    last, so the folder never loads as a mix."""
    if how == "rename":
        mode = stat.S_IMODE(out_dir.stat().st_mode) if out_dir.exists() else 0o777 & ~_umask()
        os.chmod(tmp, mode)
        try:
            os.rename(tmp, out_dir)  # onto nothing or an empty folder
        except OSError as exc:
            if exc.errno in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR):
                raise InputError(
                    f"{out_dir}: files appeared there while this command ran; they were left "
                    "as they are and nothing was written"
                ) from None
            raise
        return
    marker = out_dir / "dataset.json"
    with contextlib.suppress(FileNotFoundError):
        marker.unlink()  # from here on the folder no longer loads as complete
    for p in out_dir.iterdir():
        if p.is_file() and _is_dataset_file(p.name):
            p.unlink()
    for p in sorted(tmp.iterdir(), key=lambda p: p.name == "dataset.json"):
        os.replace(p, out_dir / p.name)
    tmp.rmdir()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_dataset(
    out_dir: str | os.PathLike,
    n: int,
    seed: int,
    frames: int = BASE_FRAMES,
    workers: int = 1,
    shard_size: int = DEFAULT_SHARD_SIZE,
    overwrite: bool = False,
    progress: Callable[[int], None] | None = None,
    grammar: str = "paper",
) -> dict:
    """Generate ``n`` sequences into ``out_dir`` (shards, meta.jsonl, then dataset.json).

    Args:
        out_dir: output folder; created if missing, must be empty unless ``overwrite``.
        n, seed, frames, grammar: as :func:`generate_sequences`.
        workers: worker processes (the output does not depend on it).
        shard_size: sequences per shard file.
        overwrite: replace an existing dataset in ``out_dir``.
        progress: called with the number of sequences finished after each shard.

    Returns:
        The dataset.json content.
    """
    _check_count(n)
    _check_seed(seed)
    _check_frames(frames)
    _check_grammar(grammar)
    check(isinstance(workers, int) and workers >= 1, f"workers: {workers} must be >= 1")
    check(isinstance(shard_size, int) and shard_size >= 1, f"shard size: {shard_size} must be >= 1")
    out_dir = Path(out_dir)
    check_name_length(out_dir, NAME_EXTRA)
    parent = out_dir.parent if str(out_dir.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot create the folder ({exc.strerror})") from None
    with PathLock(out_dir):
        remove_stale_temps(out_dir)  # the temp folders of killed runs
        how = _check_target(out_dir, overwrite)
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=parent))
        except OSError as exc:
            raise InputError(f"{out_dir}: cannot create the folder ({exc.strerror})") from None
        try:
            info = _write_into(tmp, n, seed, frames, workers, shard_size, progress, grammar)
            _install(tmp, out_dir, how)
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            friendly = write_error(exc, out_dir)
            if friendly is not None:
                raise friendly from None
            raise
    return info


def _write_into(
    tmp: Path,
    n: int,
    seed: int,
    frames: int,
    workers: int,
    shard_size: int,
    progress: Callable[[int], None] | None,
    grammar: str,
) -> dict:
    """Write the dataset's shards, meta.jsonl and dataset.json into the folder ``tmp``."""
    n_shards = math.ceil(n / shard_size)
    jobs = [
        (str(tmp), i, i * shard_size, min(n, (i + 1) * shard_size), seed, frames, grammar)
        for i in range(n_shards)
    ]
    metas: list[list[dict]] = []
    done = 0
    if workers == 1 or n_shards == 1:
        results = map(_write_shard, jobs)
        for job, meta in zip(jobs, results):
            metas.append(meta)
            done += job[3] - job[2]
            if progress:
                progress(done)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            for job, meta in zip(jobs, pool.map(_write_shard, jobs)):
                metas.append(meta)
                done += job[3] - job[2]
                if progress:
                    progress(done)

    lines = [json.dumps(m, separators=(",", ":")) for shard in metas for m in shard]
    atomic_write_text(tmp / "meta.jsonl", "\n".join(lines) + "\n")
    info = {
        "format": "cinecam-synthetic",
        "format_version": FORMAT_VERSION,
        "grammar": grammar,
        "frames": frames,
        "fps": fps_for(frames),
        "seed": seed,
        "count": n,
        "chunk_size": CHUNK_SIZE,
        "columns": ["x", "y", "z", "px", "py"],
        "lens_columns": ["fov_deg", "roll_deg"],
        "track_columns": ["x", "y", "z", "heading"],
        "shards": [{"file": shard_name(j[1]), "count": j[3] - j[2]} for j in jobs],
        "sentences": sum(len(m["sentences"]) for shard in metas for m in shard),
        "complete": True,
    }
    atomic_write_text(tmp / "dataset.json", json.dumps(info, indent=2) + "\n")
    return info

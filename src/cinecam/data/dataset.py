"""Loading a synthetic dataset folder, its sentence vocabulary, and prompt augmentation.

A dataset folder (written by :func:`cinecam.data.synthetic.generator.write_dataset`, format in
docs/DATA.md) holds ``dataset.json`` (written last, ``"complete": true``), ``meta.jsonl`` and
``shard-*.npz``. The loader refuses a folder without the completion marker, so an interrupted
run never loads. Format version 2 shards add ``lens`` (n, F, 2) and ``track`` (n, F, 4) and
dataset.json a ``grammar``; version-1 sets load with the defaults (45 degrees, no roll, a
standing character, grammar "paper").

The trainer embeds every sentence once and feeds a sequence's sentences as a set of condition
tokens; :func:`sentence_vocabulary` and :func:`sentence_indices` give the distinct sentences and
each sequence's indices into them, and :func:`augment_prompt` draws the training prompt.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numpy as np

from cinecam.errors import NPZ_READ_ERRORS, InputError, check
from cinecam.geometry.conventions import FOV_LIMITS_DEG, ROLL_LIMITS_DEG
from cinecam.structured_files import (
    MAX_CONFIG_BYTES,
    check_npz_members,
    excerpt,
    parse_json,
    read_text,
)

T = TypeVar("T")
_FORMAT = "cinecam-synthetic"
_SUPPORTED_VERSIONS = (1, 2)
#: Lens of a version-1 set (fov_deg, roll_deg) and its grammar.
DEFAULT_LENS = (45.0, 0.0)
_GRAMMARS = ("film", "paper")
_FOV_LIMITS = FOV_LIMITS_DEG  # open intervals, degrees
_ROLL_LIMITS = ROLL_LIMITS_DEG
_META_KEYS = ("movement", "movement_class", "sentences")
AUGMENT_MODES = ("1-to-N", "1-to-1")


@dataclass(frozen=True)
class CameraDataset:
    """A loaded dataset.

    Attributes:
        local: float32 (N, F, 5) local frames (x, y, z, px, py), relative to the character's
            current head and heading.
        length: int32 (N,) frames of motion before the static padding, in [1, F].
        meta: one label dict per sequence (``movement``, ``angle``, ..., ``sentences``).
        frames: F.
        fps: frame rate of the stored frames.
        info: the dataset.json content.
        lens: float32 (N, F, 2) (fov_deg vertical, roll_deg); (45, 0) for version-1 sets.
        track: float32 (N, F, 4) head (x, y, z) in the first-frame character frame and heading
            change (radians); zeros for version-1 sets.
    """

    local: np.ndarray
    length: np.ndarray
    meta: list[dict]
    frames: int
    fps: float
    info: dict = field(default_factory=dict)
    lens: np.ndarray | None = None
    track: np.ndarray | None = None

    def __post_init__(self):
        n, f = self.local.shape[:2]
        if self.lens is None:
            lens = np.empty((n, f, 2), np.float32)
            lens[...] = DEFAULT_LENS
            object.__setattr__(self, "lens", lens)
        if self.track is None:
            object.__setattr__(self, "track", np.zeros((n, f, 4), np.float32))

    @property
    def grammar(self) -> str:
        """The generator grammar: "film" or "paper" (version-1 sets are "paper")."""
        return self.info.get("grammar", "paper")

    def __len__(self) -> int:
        return len(self.meta)

    @property
    def sentences(self) -> list[list[str]]:
        """Each sequence's full description, one sentence per property."""
        return [m["sentences"] for m in self.meta]

    @property
    def movement_class(self) -> np.ndarray:
        """int64 (N,) evaluation movement class ids."""
        return np.array([m["movement_class"] for m in self.meta], np.int64)


def _read_info(folder: Path) -> dict:
    marker = folder / "dataset.json"
    if not folder.is_dir():
        raise InputError(f"{folder}: no such dataset folder")
    if not marker.exists():
        if any(folder.glob("shard-*.npz")) or (folder / "meta.jsonl").exists():
            raise InputError(f"{folder}: incomplete dataset (interrupted run?)")
        raise InputError(f"{folder}: not a cinecam dataset (no dataset.json)")
    info = parse_json(read_text(marker, "dataset index", MAX_CONFIG_BYTES), str(marker))
    check(isinstance(info, dict), f"{marker}: expected a JSON object")
    if info.get("complete") is not True:
        raise InputError(f"{folder}: incomplete dataset (interrupted run?)")
    check(info.get("format") == _FORMAT, f"{marker}: format is not {_FORMAT!r}")
    check(
        info.get("format_version") in _SUPPORTED_VERSIONS,
        f"{marker}: format_version {excerpt(info.get('format_version'))} is not supported",
    )
    for key in ("frames", "count", "shards", "fps"):
        check(key in info, f"{marker}: missing field {key!r}")
    for key in ("frames", "count"):
        check(
            _is_count(info[key]) and info[key] >= 1,
            f"{marker}: {key} {excerpt(info[key])} must be a positive integer",
        )
    fps = info["fps"]
    check(
        isinstance(fps, int | float) and not isinstance(fps, bool) and 0 < fps < 1e6,
        f"{marker}: fps {excerpt(fps)} must be a positive number",
    )
    check(isinstance(info["shards"], list), f"{marker}: shards must be a list")
    if info["format_version"] >= 2:
        check(
            info.get("grammar") in _GRAMMARS,
            f"{marker}: grammar {excerpt(info.get('grammar'))} is not one of "
            f"{', '.join(_GRAMMARS)}",
        )
    return info


def _is_count(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _read_shard(path: Path, frames: int, expected: int, version: int = 1):
    """(local, length, lens, track) of a shard; lens and track are None in version 1."""
    if not path.is_file():
        raise InputError(f"{path}: shard file is missing")
    # the headers first: a member of another shape is refused before a byte is inflated
    shapes = check_npz_members(path)
    members = [
        ("local", np.float32, (expected, frames, 5)),
        ("length", np.int32, (expected,)),
    ]
    if version >= 2:
        members += [
            ("lens", np.float32, (expected, frames, 2)),
            ("track", np.float32, (expected, frames, 4)),
        ]
    for name, dtype, want in members:
        got, got_dtype = shapes.get(name, (want, np.dtype(dtype)))
        check(
            got == want and got_dtype == dtype,
            f"{path}: {name} must be {np.dtype(dtype)} {want}, got {got_dtype} {excerpt(got)}",
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            names = [m[0] for m in members]
            missing = [m for m in names if m not in z]
            check(not missing, f"{path}: missing array {excerpt(missing[0]) if missing else ''}")
            local, length = z["local"], z["length"]
            lens = z["lens"] if version >= 2 else None
            track = z["track"] if version >= 2 else None
    except FileNotFoundError:
        raise InputError(f"{path}: shard file is missing") from None
    except NPZ_READ_ERRORS as exc:
        raise InputError(f"{path}: not a readable .npz file ({exc})") from None
    check(
        local.dtype == np.float32 and local.shape == (expected, frames, 5),
        f"{path}: local must be float32 ({expected}, {frames}, 5), got {local.dtype} {local.shape}",
    )
    check(
        length.dtype == np.int32 and length.shape == (expected,),
        f"{path}: length must be int32 ({expected},), got {length.dtype} {length.shape}",
    )
    check(bool(np.isfinite(local).all()), f"{path}: local holds NaN or infinite values")
    bad = np.flatnonzero((length < 1) | (length > frames))
    check(bad.size == 0, f"{path}: sequence {bad[:1].tolist()} length outside [1, {frames}]")
    if version >= 2:
        for name, arr in (("lens", lens), ("track", track)):
            check(bool(np.isfinite(arr).all()), f"{path}: {name} holds NaN or infinite values")
        fov, roll = lens[..., 0], lens[..., 1]
        bad = np.flatnonzero(
            ((fov <= _FOV_LIMITS[0]) | (fov >= _FOV_LIMITS[1])).any(-1)
            | ((roll <= _ROLL_LIMITS[0]) | (roll >= _ROLL_LIMITS[1])).any(-1)
        )
        check(
            bad.size == 0,
            f"{path}: sequence {bad[:1].tolist()} has a fov outside {_FOV_LIMITS} or a roll "
            f"outside {_ROLL_LIMITS} degrees",
        )
    return local, length, lens, track


def _read_meta(path: Path, count: int) -> list[dict]:
    if not path.exists():
        raise InputError(f"{path}: meta file is missing")
    meta = []
    with open(path, "rb") as f:
        for lineno, raw in enumerate(f, 1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise InputError(
                    f"{path}: line {lineno}: not a text file (byte 0x{raw[exc.start]:02x} is not UTF-8)"
                ) from None
            if not line.strip():
                continue
            item = parse_json(line, f"{path}: line {lineno}")
            check(isinstance(item, dict), f"{path}: line {lineno}: expected a JSON object")
            for key in _META_KEYS:
                check(key in item, f"{path}: line {lineno}: missing field {key!r}")
            s = item["sentences"]
            check(
                isinstance(s, list) and len(s) > 0 and all(isinstance(x, str) for x in s),
                f"{path}: line {lineno}: sentences must be a non-empty list of strings",
            )
            meta.append(item)
    check(len(meta) == count, f"{path}: {len(meta)} lines, dataset.json says {count} sequences")
    return meta


def load_dataset(folder: str | os.PathLike) -> CameraDataset:
    """Load and validate a dataset folder (one-line :class:`InputError` on any problem)."""
    folder = Path(folder)
    info = _read_info(folder)
    frames = info["frames"]
    version = info["format_version"]
    locals_, lengths, lenses, tracks = [], [], [], []
    for entry in info["shards"]:
        name = entry.get("file") if isinstance(entry, dict) else None
        check(
            isinstance(name, str)
            and name == Path(name).name
            and not name.startswith(".")
            and _is_count(entry.get("count")),
            f"{folder / 'dataset.json'}: bad shard entry {excerpt(entry)} (expected a file "
            "name in the folder and a count)",
        )
        local, length, lens, track = _read_shard(folder / name, frames, entry["count"], version)
        locals_.append(local)
        lengths.append(length)
        lenses.append(lens)
        tracks.append(track)
    total = sum(len(x) for x in lengths)
    check(
        total == info["count"], f"{folder}: shards hold {total} sequences, expected {info['count']}"
    )
    meta = _read_meta(folder / "meta.jsonl", info["count"])
    return CameraDataset(
        local=np.concatenate(locals_),  # (N, F, 5)
        length=np.concatenate(lengths),
        meta=meta,
        frames=frames,
        fps=float(info["fps"]),
        info=info,
        lens=np.concatenate(lenses) if version >= 2 else None,  # (N, F, 2)
        track=np.concatenate(tracks) if version >= 2 else None,  # (N, F, 4)
    )


def concat_datasets(datasets: Sequence[CameraDataset]) -> CameraDataset:
    """The sequences of ``datasets`` one after another, in memory (nothing is written).

    Every sequence's meta is a copy that gets ``"source"``: its own if it has one, else its
    set's dataset.json ``source``, else ``"synthetic"``, so that a rule like ``source=et``
    tells the parts apart. The parts must have the same frames and fps (one-line
    :class:`InputError` otherwise). ``info`` holds ``count``, ``frames``, ``fps``, ``parts``
    (each part's dataset.json) and ``grammar`` where every part has the same.
    """
    check(len(datasets) > 0, "concat_datasets needs at least one dataset")
    first = datasets[0]
    for k, ds in enumerate(datasets[1:], 2):
        check(
            ds.frames == first.frames and ds.fps == first.fps,
            f"data part {k} has {ds.frames} frames at {ds.fps:g} fps, part 1 has "
            f"{first.frames} frames at {first.fps:g} fps",
        )
    meta = [
        {**m, "source": m.get("source") or ds.info.get("source") or "synthetic"}
        for ds in datasets
        for m in ds.meta
    ]
    grammars = {ds.grammar for ds in datasets}
    info = {
        "count": len(meta),
        "frames": first.frames,
        "fps": first.fps,
        "parts": [dict(ds.info) for ds in datasets],
        **({"grammar": grammars.pop()} if len(grammars) == 1 else {}),
    }
    return CameraDataset(
        local=np.concatenate([ds.local for ds in datasets]),  # (N, F, 5)
        length=np.concatenate([ds.length for ds in datasets]),
        meta=meta,
        frames=first.frames,
        fps=first.fps,
        info=info,
        lens=np.concatenate([ds.lens for ds in datasets]),  # (N, F, 2)
        track=np.concatenate([ds.track for ds in datasets]),  # (N, F, 4)
    )


def sentence_vocabulary(dataset: CameraDataset) -> list[str]:
    """Sorted distinct sentences of a dataset (the trainer embeds each once)."""
    return sorted({s for sentences in dataset.sentences for s in sentences})


def sentence_indices(dataset: CameraDataset, vocabulary: Sequence[str]) -> list[np.ndarray]:
    """Per sequence, int32 indices of its sentences (in description order) into ``vocabulary``."""
    index = {s: i for i, s in enumerate(vocabulary)}
    out = []
    for n, sentences in enumerate(dataset.sentences):
        try:
            out.append(np.array([index[s] for s in sentences], np.int32))
        except KeyError as exc:
            raise InputError(
                f"sequence {n}: sentence {exc.args[0]!r} is not in the vocabulary"
            ) from None
    return out


def augment_prompt(
    sentences: Sequence[T], rng: np.random.Generator, mode: str = "1-to-N"
) -> list[T]:
    """The training prompt of one draw of a sequence (paper section 4.4.2).

    Args:
        sentences: the sequence's full description (sentences or their vocabulary indices).
        rng: random source.
        mode: "1-to-N": a uniformly sized random non-empty subset in random order;
            "1-to-1": the full description in order.
    """
    check(
        mode in AUGMENT_MODES,
        f"prompt augmentation mode {mode!r} is not one of {', '.join(AUGMENT_MODES)}",
    )
    check(len(sentences) > 0, "prompt augmentation needs at least one sentence")
    if mode == "1-to-1":
        return list(sentences)
    k = int(rng.integers(1, len(sentences) + 1))
    order = rng.permutation(len(sentences))[:k]
    return [sentences[i] for i in order]

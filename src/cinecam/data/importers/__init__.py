"""Import real camera datasets (E.T., DataDoP) into cinecam's dataset format version 2.

:func:`import_dataset` reads a downloaded copy (:mod:`.et`, :mod:`.datadop`: the files, keys,
axes and units each reads, and the repositories they were taken from), converts each clip
with :func:`.common.convert_clip` (character-relative ``local`` (F, 5), ``lens`` (F, 2),
``track`` (F, 4), ``length``; the assumptions are in :mod:`.common`) and writes one dataset
folder that :func:`cinecam.data.dataset.load_dataset` reads. Clips that cannot be converted are
skipped and counted by reason (``dataset.json["import"]["skipped"]``); a folder in neither
layout, or one where no clip converts, is an :class:`InputError` and nothing is written.

The folder appears all at once: it is built in a temporary folder beside the target and moved
in at the end, under the target's :class:`cinecam.atomic.PathLock`, exactly as the synthetic
generator's ``write_dataset`` installs its sets (its target checks and install are reused).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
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
from cinecam.data.importers import datadop, et
from cinecam.data.importers.common import SKIP_REASONS, ConvertedClip, SkipClip, convert_clip
from cinecam.data.synthetic.generator import (
    BASE_FRAMES,
    DEFAULT_SHARD_SIZE,
    FORMAT_VERSION,
    _check_target,
    _install,
    fps_for,
    shard_name,
)
from cinecam.errors import InputError, check
from cinecam.geometry import DEFAULT_CHARACTER_HEIGHT_M

#: Dataset kinds and their readers.
KINDS = {"et": et, "datadop": datadop}
#: Format name of the written set: the loader reads one format; "source" tells them apart.
_FORMAT = "cinecam-synthetic"


@dataclass(frozen=True)
class ImportResult:
    """What an import did: ``converted`` clips, ``skipped`` counts by reason, ``cropped``
    clips (longer than the set's frames) and the dataset.json content ``info``."""

    converted: int
    skipped: dict
    cropped: int
    info: dict

    def summary(self) -> str:
        """One line: converted, cropped and skipped counts by reason."""
        skipped = sum(self.skipped.values())
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(self.skipped.items()))
        return f"imported {self.converted} clips ({self.cropped} cropped), skipped {skipped}" + (
            f": {reasons}" if reasons else ""
        )


_LABELS = {"et": "an E.T.", "datadop": "a DataDoP"}


def _detect_other(folder: Path, kind: str) -> str:
    other = [k for k, mod in KINDS.items() if k != kind and mod.detect(folder)]
    return f"; it looks like {_LABELS[other[0]]} folder" if other else ""


def iter_converted(
    kind: str,
    folder: str | os.PathLike,
    frames: int = BASE_FRAMES,
    fps: float | None = None,
    source_fps: float | None = None,
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
    subject_distance: float = datadop.SUBJECT_DISTANCE,
    workers: int = 1,
    clip_list: str | os.PathLike | None = None,
) -> Iterator[tuple[str, ConvertedClip | SkipClip]]:
    """Convert every clip of a downloaded copy, one at a time, in clip-id order.

    Args:
        kind: "et" or "datadop".
        folder: the copy's root (E.T.: the folder with traj/, char/, intrinsics/, caption/;
            DataDoP: the folder of <VideoID>/ folders, with metadata.csv if available).
        frames: F, frames per stored sequence (2..300).
        fps: the set's frame rate (default: the synthetic set's for F, 30 F / 300).
        source_fps: override of the dataset's source frame rate.
        character_height: E.T.: metres per character height (local units).
        subject_distance: DataDoP: the subject's distance from the first camera, character
            heights.
        workers: processes converting clips (the output does not depend on it).
        clip_list: a text file of clip ids, one a line (a split file such as E.T.'s
            ``mixed_test_split.txt`` or DataDoP's ``<VideoID>/<ShotID>`` lists): only those are
            converted, in the file's order; a listed clip missing from the folder is skipped as
            ``unreadable``. Default: every clip of the folder, sorted by id.

    Yields:
        (clip id, its :class:`ConvertedClip` or the :class:`SkipClip` that stopped it).

    Raises:
        InputError: bad settings or a folder not in the ``kind``'s layout (before any clip).
    """
    check(kind in KINDS, f"unknown dataset kind {kind!r} (expected {' or '.join(KINDS)})")
    check(isinstance(workers, int) and workers >= 1, f"workers: {workers} must be >= 1")
    check(
        isinstance(frames, int) and 2 <= frames <= BASE_FRAMES,
        f"frames: {frames} is outside [2, {BASE_FRAMES}]",
    )
    fps = float(fps) if fps is not None else fps_for(frames)
    for name, value in (
        ("fps", fps),
        ("source fps", source_fps),
        ("character height", character_height),
        ("subject distance", subject_distance),
    ):
        check(
            value is None or (math.isfinite(value) and value > 0),
            f"{name}: {value} must be a positive number",
        )
    folder = Path(folder)
    check(folder.is_dir(), f"{folder}: no such folder")
    reader = KINDS[kind]
    if not reader.detect(folder):
        label = _LABELS[kind]
        expect = {
            "et": "traj/ or traj_raw/ with <clip>.txt poses",
            "datadop": f"<VideoID>/<ShotID>{datadop.SUFFIX} files",
        }[kind]
        raise InputError(f"{folder}: not {label} folder (no {expect}){_detect_other(folder, kind)}")
    options = {"source_fps": source_fps}
    if kind == "et":
        options["character_height"] = character_height
    else:
        options.update(subject_distance=subject_distance, durations=datadop.read_durations(folder))
    ids = reader.clip_ids(folder) if clip_list is None else _read_clip_list(Path(clip_list))
    jobs = [(kind, folder, clip, options, frames, fps) for clip in ids]
    if workers == 1 or len(jobs) < 2:
        return map(_convert_one, jobs)
    return _pooled(jobs, workers)


def _read_clip_list(path: Path) -> list[str]:
    """Clip ids of a list file, one a line (blank lines skipped, repeats dropped)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise InputError(f"{path}: no such clip list") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the clip list ({exc})") from None
    ids = list(dict.fromkeys(x.strip() for x in lines if x.strip()))
    check(bool(ids), f"{path}: the clip list is empty")
    return ids


def _convert_one(job: tuple) -> tuple[str, ConvertedClip | SkipClip]:
    """Worker: read and convert one clip."""
    kind, folder, clip, options, frames, fps = job
    try:
        return clip, convert_clip(KINDS[kind].read_clip(folder, clip, **options), frames, fps)
    except SkipClip as exc:
        return clip, exc


def _pooled(jobs: list, workers: int):
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        yield from pool.map(_convert_one, jobs, chunksize=32)


def convert_folder(kind: str, folder: str | os.PathLike, **kwargs) -> tuple[list, Counter]:
    """:func:`iter_converted` gathered: (converted clips, skip counts by reason)."""
    clips, skipped = [], Counter()
    for _, out in iter_converted(kind, folder, **kwargs):
        if isinstance(out, SkipClip):
            skipped[out.reason] += 1
        else:
            clips.append(out)
    return clips, skipped


def _write_shard(path: Path, part: list[ConvertedClip]) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(
            f,
            local=np.stack([c.local for c in part]).astype(np.float32),  # (n, F, 5)
            lens=np.stack([c.lens for c in part]).astype(np.float32),  # (n, F, 2)
            track=np.stack([c.track for c in part]).astype(np.float32),  # (n, F, 4)
            length=np.array([c.length for c in part], np.int32),  # (n,)
        )


def _write_into(tmp: Path, converted, info: dict, shard_size: int, on_skip, progress) -> dict:
    """Convert and write shard by shard into the folder ``tmp``: shards, meta.jsonl, then
    dataset.json (the counts filled in). InputError when no clip converts."""
    shards, part, skipped = [], [], Counter()
    count = sentences = cropped = done = 0
    with (
        atomic_path(tmp / "meta.jsonl") as meta_path,
        open(meta_path, "w", encoding="utf-8") as meta,
    ):
        for clip_id, out in converted:
            done += 1
            if isinstance(out, SkipClip):
                skipped[out.reason] += 1
                if on_skip:
                    on_skip(clip_id, out)
            else:
                meta.write(json.dumps(out.meta, separators=(",", ":")) + "\n")
                part.append(out)
                count += 1
                sentences += len(out.meta["sentences"])
                cropped += bool(out.meta["cropped"])
                if len(part) == shard_size:
                    shards.append({"file": shard_name(len(shards)), "count": len(part)})
                    _write_shard(tmp / shards[-1]["file"], part)
                    part = []
            if progress:
                progress(done)
        if part:
            shards.append({"file": shard_name(len(shards)), "count": len(part)})
            _write_shard(tmp / shards[-1]["file"], part)
        if not count:
            reasons = ", ".join(f"{k} {v}" for k, v in sorted(skipped.items())) or "no clips"
            raise InputError(
                f"{info['source_dir']}: no clip could be converted ({reasons}); nothing written"
            )
    info = {
        **info,
        "count": count,
        "sentences": sentences,
        "shards": shards,
        "import": {
            "converted": count,
            "cropped": cropped,
            "skipped": dict(sorted(skipped.items())),
            "skip_reasons": {k: SKIP_REASONS[k] for k in sorted(skipped)},
        },
        "complete": True,
    }
    atomic_write_text(tmp / "dataset.json", json.dumps(info, indent=2) + "\n")
    return info


def import_dataset(
    kind: str,
    folder: str | os.PathLike,
    out_dir: str | os.PathLike,
    frames: int = BASE_FRAMES,
    fps: float | None = None,
    source_fps: float | None = None,
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
    subject_distance: float = datadop.SUBJECT_DISTANCE,
    overwrite: bool = False,
    shard_size: int = DEFAULT_SHARD_SIZE,
    on_skip: Callable[[str, SkipClip], None] | None = None,
    progress: Callable[[int], None] | None = None,
    workers: int = 1,
    clip_list: str | os.PathLike | None = None,
) -> ImportResult:
    """Import a downloaded E.T. or DataDoP copy into a cinecam dataset folder (format v2).

    Arguments as :func:`iter_converted`, plus ``out_dir`` (created; must be empty unless
    ``overwrite``, as for ``cinecam data generate``), ``shard_size`` (clips per shard; clips
    are converted and written a shard at a time, so memory does not grow with the set),
    ``on_skip(clip id, SkipClip)`` for each skipped clip and ``progress(clips read)``.
    With ``clip_list``, dataset.json records it as ``clip_list``.

    dataset.json carries the loader's fields (``format_version`` 2, ``grammar`` "film": real
    film moves with lens, roll and moving characters), ``source`` (the kind), ``source_dir``,
    and ``import``: {``converted``, ``cropped``, ``skipped`` (counts by reason),
    ``skip_reasons`` (their meaning)}.

    Raises:
        InputError: bad settings, a folder in neither layout, no clip converted, or the output
            cannot be written; nothing is written then.
    """
    check(isinstance(shard_size, int) and shard_size >= 1, f"shard size: {shard_size} must be >= 1")
    out_dir = Path(out_dir)
    check_name_length(out_dir, NAME_EXTRA)
    converted = iter_converted(  # settings and layout checked here, clips read lazily
        kind,
        folder,
        frames,
        fps,
        source_fps,
        character_height,
        subject_distance,
        workers,
        clip_list,
    )
    _check_target(out_dir, overwrite)  # refused before any work
    info = {
        "format": _FORMAT,
        "format_version": FORMAT_VERSION,
        "grammar": "film",
        "source": kind,
        "source_dir": str(Path(folder).resolve()),
        "clip_list": str(Path(clip_list).resolve()) if clip_list is not None else None,
        "frames": frames,
        "fps": float(fps) if fps is not None else fps_for(frames),
        "seed": None,
        "columns": ["x", "y", "z", "px", "py"],
        "lens_columns": ["fov_deg", "roll_deg"],
        "track_columns": ["x", "y", "z", "heading"],
    }
    parent = out_dir.parent if str(out_dir.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot create the folder ({exc.strerror})") from None
    with PathLock(out_dir):
        remove_stale_temps(out_dir)
        how = _check_target(out_dir, overwrite)
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=parent))
        except OSError as exc:
            raise InputError(f"{out_dir}: cannot create the folder ({exc.strerror})") from None
        try:
            info = _write_into(tmp, converted, info, shard_size, on_skip, progress)
            _install(tmp, out_dir, how)
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            friendly = write_error(exc, out_dir)
            if friendly is not None:
                raise friendly from None
            raise
    imp = info["import"]
    return ImportResult(imp["converted"], imp["skipped"], imp["cropped"], info)


__all__ = [
    "KINDS",
    "ImportResult",
    "SkipClip",
    "convert_folder",
    "import_dataset",
    "iter_converted",
]

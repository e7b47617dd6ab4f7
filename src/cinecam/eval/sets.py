"""Reading a trajectory set to evaluate: a folder of cinecam files, one file, or a plain NPZ.

Accepted inputs (:func:`read_trajectory_set`):
- a folder: every ``*.json`` / ``*.npz`` cinecam trajectory file in it (sorted by name);
- one cinecam trajectory file (.json single or batch, .npz batch);
- a plain NPZ with an array ``local`` of shape (N, F, 5) (x, y, z, px, py per frame).

Requested labels (what each trajectory's prompt asked for: ``movement_class``, ``angle``,
``scale_start``, ... as in the synthetic metadata; optional ``start_kf`` / ``end_kf`` as 5
numbers) come from a JSON-lines file (one object per trajectory, in order) or from each cinecam
trajectory's ``extra["labels"]``. All trajectories of a set must have the same frame count.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinecam.errors import NPZ_READ_ERRORS, InputError


@dataclass(frozen=True)
class TrajectorySet:
    """Trajectories to score: ``local`` (N, F, 5), labels (N dicts or None), fps, file names."""

    local: np.ndarray
    labels: list[dict | None] | None
    fps: float
    sources: list[str]


def _plain_npz(path: Path) -> TrajectorySet:
    from cinecam.structured_files import check_npz_members

    check_npz_members(path)  # sizes from the headers, before anything is inflated
    try:
        with np.load(path, allow_pickle=False) as z:
            if "local" not in z.files:
                raise InputError(f"{path}: NPZ has no array 'local' (N, F, 5)")
            local = np.asarray(z["local"])
            fps = float(z["fps"]) if "fps" in z.files else 30.0
    except NPZ_READ_ERRORS as exc:
        raise InputError(f"{path}: not a readable NPZ file ({type(exc).__name__})") from None
    if local.ndim != 3 or local.shape[-1] != 5 or local.dtype.kind not in "fiu":
        raise InputError(f"{path}: array 'local' must be numeric (N, F, 5), got {local.shape}")
    local = local.astype(np.float64)
    bad = ~np.isfinite(local)
    if bad.any():
        b, f, c = np.argwhere(bad)[0]
        raise InputError(f"{path}: trajectory {b} frame {f}: column {c} is not finite")
    return TrajectorySet(local, None, fps, [f"{path}[{i}]" for i in range(len(local))])


def _is_cinecam_npz(path: Path) -> bool:
    try:
        with np.load(path, allow_pickle=False) as z:
            return "offsets" in z.files
    except NPZ_READ_ERRORS:
        return True  # let the cinecam reader report what is wrong


def _cinecam_files(paths: list[Path]) -> TrajectorySet:
    from cinecam.data.trajectory import load_trajectories

    trajs, sources = [], []
    for p in paths:
        loaded = load_trajectories(p)
        trajs += loaded
        sources += [str(p) if len(loaded) == 1 else f"{p}[{i}]" for i in range(len(loaded))]
    lengths = {t.n_frames for t in trajs}
    if len(lengths) > 1:
        first = sources[0]
        other = next(s for s, t in zip(sources, trajs) if t.n_frames != trajs[0].n_frames)
        other_n = next(t.n_frames for t in trajs if t.n_frames != trajs[0].n_frames)
        raise InputError(
            f"mixed lengths: {first} has {trajs[0].n_frames} frames, {other} has {other_n} "
            "(evaluate sets of one length)"
        )
    fps = {float(t.fps) for t in trajs}
    if len(fps) > 1:
        raise InputError(f"mixed frame rates {sorted(fps)} in one set")
    local = np.stack([t.local for t in trajs])  # (N, F, 5)
    labels = [t.extra.get("labels") if isinstance(t.extra, dict) else None for t in trajs]
    for s, lab in zip(sources, labels):
        if lab is not None and not isinstance(lab, dict):
            raise InputError(f"{s}: extra.labels must be a JSON object")
    return TrajectorySet(local, labels if any(labels) else None, fps.pop(), sources)


def read_labels(path: str | os.PathLike, n: int) -> list[dict | None]:
    """Read a JSON-lines label file with one object (or null) per trajectory."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    from cinecam.structured_files import MAX_DATA_BYTES, parse_json, read_text

    out: list[dict | None] = []
    text = read_text(path, "label file (JSON lines)", MAX_DATA_BYTES)
    for i, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        row = parse_json(line, f"{path} line {i}")  # depth and integer-size limits
        if row is not None and not isinstance(row, dict):
            raise InputError(f"{path} line {i}: expected a JSON object or null")
        out.append(row)
    if len(out) != n:
        raise InputError(f"{path}: {len(out)} label lines for {n} trajectories")
    return out


def read_trajectory_set(
    path: str | os.PathLike, labels: str | os.PathLike | None = None
) -> TrajectorySet:
    """Read trajectories (and their requested labels) to evaluate; see the module docstring."""
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".json", ".npz"))
        if not files:
            raise InputError(f"{path}: no .json or .npz trajectory files in this folder")
        result = _cinecam_files(files)
    elif path.is_file():
        if path.suffix.lower() == ".npz" and not _is_cinecam_npz(path):
            result = _plain_npz(path)
        else:
            result = _cinecam_files([path])
    else:
        raise InputError(f"{path}: no such file or folder")
    if result.local.shape[1] < 4:
        raise InputError(
            f"{path}: trajectories have {result.local.shape[1]} frames, need 4 or more"
        )
    if labels is not None:
        result = TrajectorySet(
            result.local, read_labels(labels, len(result.local)), result.fps, result.sources
        )
    return result

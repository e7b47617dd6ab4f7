"""The paper authors' trajectory text format: one frame per line, five numbers ``x y z px py``.

The columns are the local 5-DoF frame of :mod:`cinecam.geometry.conventions` (camera position
relative to the head centre in character heights, then the normalised screen position of the
head). Numbers are separated by whitespace and/or commas. Reading skips blank lines and lines
starting with ``#``; writing emits bare numbers (full float64 precision) and nothing else, as the
authors' files do. The format carries no FOV, aspect, fps or character: callers supply them.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text
from cinecam.errors import InputError
from cinecam.geometry.character import check_local
from cinecam.structured_files import MAX_DATA_BYTES, excerpt, read_text

_SEPARATORS = re.compile(r"[,\s]+")


def read_paper_text(path) -> np.ndarray:
    """Read a 5-column text trajectory.

    Args:
        path: the text file.

    Returns:
        (N, 5) float64 local frames, validated (finite, screen in [-1, 1], camera off the head).

    Raises:
        InputError: one line naming the file and line, e.g.
            ``"shot.txt line 7: expected 5 numbers, got 4"``.
    """
    name = str(path)
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{name}: no such file")
    text = read_text(path, "text trajectory (5 numbers per line)", MAX_DATA_BYTES)
    rows, line_numbers = [], []
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        tokens = [t for t in _SEPARATORS.split(line) if t]
        if len(tokens) != 5:
            raise InputError(f"{name} line {k}: expected 5 numbers, got {len(tokens)}")
        try:
            rows.append([float(t) for t in tokens])
        except ValueError:
            bad = next(t for t in tokens if not _is_float(t))
            raise InputError(f"{name} line {k}: {excerpt(bad)} is not a number") from None
        line_numbers.append(k)
    if not rows:
        raise InputError(f"{name}: no frames (the file is empty; expected 5 numbers per line)")
    return check_local(np.array(rows), label=lambda i: f"{name} line {line_numbers[i]}")


def write_paper_text(local, path) -> None:
    """Write (N, 5) local frames as the 5-column text format, atomically, after validation."""
    local = check_local(local)
    lines = [" ".join(repr(float(v)) for v in row) for row in local]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True

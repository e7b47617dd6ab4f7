"""User-facing errors.

Anything a user can cause (a bad file, a bad flag, a value out of range) raises
:class:`InputError` with one line that names the file, line or field and what was expected. The
CLI turns it into that line on stderr and exit code 2; anything else is an internal error (exit 1).
"""

from __future__ import annotations

import zipfile
import zlib

#: What ``np.load`` of a damaged .npz can raise (truncation, bad zip headers, an unsupported
#: compression method, corrupt deflate data); every NPZ reader turns these into an InputError.
NPZ_READ_ERRORS = (
    OSError,
    ValueError,
    EOFError,
    zipfile.BadZipFile,
    NotImplementedError,
    zlib.error,
)


#: Longest message an InputError keeps (the rest is cut, with a count).
MAX_MESSAGE_CHARS = 1000


class InputError(ValueError):
    """Bad user input: the message is one line and is shown as is (exit code 2)."""

    def __init__(self, message: str):
        line = " ".join(str(message).split())
        if len(line) > MAX_MESSAGE_CHARS:  # never quote a huge value whole
            line = (
                f"{line[:MAX_MESSAGE_CHARS]}... ({len(line) - MAX_MESSAGE_CHARS:,} more characters)"
            )
        super().__init__(line)


def check(condition: bool, message: str) -> None:
    """Raise :class:`InputError` with ``message`` unless ``condition`` holds."""
    if not condition:
        raise InputError(message)

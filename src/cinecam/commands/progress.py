"""Progress bars of the commands that take seconds: sampling, blends, evaluation.

A bar is drawn on stderr only when stderr is a terminal; a pipe or a file (``2> log``, CI, a
script reading the output) gets no bar, so its stderr holds only errors and warnings, one line
each. Setting ``CINECAM_PROGRESS=1`` draws bars on a non-terminal stderr too, ``=0`` never.
Bars are tqdm's, cleared when their job ends (``leave=False``): what stays on the terminal is
the command's own summary.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator

#: Environment variable forcing bars on ("1") or off ("0") whatever stderr is.
PROGRESS_ENV = "CINECAM_PROGRESS"


def bars_enabled(stream=None) -> bool:
    """Whether bars are drawn on ``stream`` (default ``sys.stderr``): :data:`PROGRESS_ENV` if set
    to 0 or 1, else whether the stream is a terminal."""
    forced = os.environ.get(PROGRESS_ENV, "").strip()
    if forced in ("0", "1"):
        return forced == "1"
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class Progress:
    """One bar on stderr for a job of ``total`` units (None: unknown, a counter is drawn).

    Use as a context manager. :meth:`steps` is the sampling loop's ``progress=`` wrapper
    (:func:`cinecam.diffusion.loop.sample`): each timestep it yields advances the bar by one, so
    several sampling calls (a blend's weights) can share one bar of their summed steps.
    :meth:`update` advances it by ``n`` units. Disabled (:func:`bars_enabled`), it draws nothing
    and its methods cost nothing.

    Args:
        desc: what the job is, shown before the bar ("sampling").
        total: units of the whole job (e.g. steps x sampling calls), or None.
        unit: the units' name ("step", "seq").
        stream: where to draw (default ``sys.stderr`` at construction).
    """

    def __init__(self, desc: str, total: int | None = None, unit: str = "step", stream=None):
        stream = sys.stderr if stream is None else stream
        self.bar = None
        if bars_enabled(stream):
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, desc=desc, unit=unit, file=stream, leave=False, dynamic_ncols=True
            )

    def steps(self, timesteps: Iterable[int]) -> Iterator[int]:
        """``timesteps`` unchanged, advancing the bar by one after each."""
        for t in timesteps:
            yield t
            self.update(1)

    def update(self, n: int = 1) -> None:
        """Advance the bar by ``n`` units."""
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        """Remove the bar (idempotent)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

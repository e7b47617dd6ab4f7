"""What the studio tests' websocket clients share: viser's first camera message and a poll."""

from __future__ import annotations

import time

#: The camera message a browser tab sends first; viser then creates the tab's session.
CAMERA = dict(
    type="ViewerCameraMessage",
    wxyz=(1.0, 0.0, 0.0, 0.0),
    position=(0.0, 1.0, 3.0),
    fov=0.8,
    near=0.01,
    far=100.0,
    image_height=480,
    image_width=640,
    look_at=(0.0, 1.0, 0.0),
    up_direction=(0.0, 1.0, 0.0),
)


def wait_for(predicate, timeout: float = 60.0, what: str = "", poll_s: float = 0.02) -> None:
    """Return once ``predicate()`` is true; AssertionError naming ``what`` after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(poll_s)
    raise AssertionError(f"timed out waiting for {what}")

"""A bounded load test of the studio: concurrent requests, some malformed, on loopback.

The studio runs on 127.0.0.1 with the tiny trained model. Each simulated browser tab is a real
websocket client speaking viser's protocol (msgpack messages): it sends the first camera message
(viser then creates the tab's :class:`StudioSession`), types its request into the session's
controls with ``GuiUpdateMessage``s and clicks Generate, all tabs at once. Hostile clients send
garbage bytes and unknown messages meanwhile. Every valid request must complete with its
samples, every malformed one must end in an error message in its page, and the server must keep
serving: a new tab connects and generates after the storm.
"""

from __future__ import annotations

import threading

import pytest

viser = pytest.importorskip("viser")
msgpack = pytest.importorskip("msgspec.msgpack")
websockets_sync = pytest.importorskip("websockets.sync.client")

from viser_client import CAMERA  # noqa: E402
from viser_client import wait_for as _wait  # noqa: E402

from cinecam.viz.studio import Studio, StudioConfig  # noqa: E402

TIMEOUT_S = 120.0
CAP = 4  # the test server's samples-per-request cap


def wait_for(predicate, timeout: float = TIMEOUT_S, what: str = "") -> None:
    _wait(predicate, timeout, what, poll_s=0.05)


@pytest.fixture(scope="module")
def studio(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)
    st = Studio(pipe, StudioConfig(port=0, max_samples=CAP))
    yield st
    st.stop()


class Tab:
    """A browser tab: a websocket client that drains what the server sends."""

    def __init__(self, port: int, handshake: bool = True):
        self.ws = websockets_sync.connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=[f"viser-v{viser.__version__}"],
            max_size=None,
            open_timeout=20,
        )
        self.received = 0
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()
        if handshake:
            self.send(CAMERA)

    def _drain(self) -> None:
        try:
            for _ in self.ws:
                self.received += 1
        except Exception:  # closed
            pass

    def send(self, message: dict | bytes) -> None:
        self.ws.send(message if isinstance(message, bytes) else msgpack.encode(message))

    def set(self, handle, value) -> None:
        """What the page sends when the user edits a control (or clicks a button: True)."""
        self.send(dict(type="GuiUpdateMessage", uuid=handle._impl.uuid, updates={"value": value}))

    def close(self) -> None:
        self.ws.close()


def open_tab(studio: Studio):
    """Connect one tab and return it with its server-side session."""
    before = set(studio.sessions)
    tab = Tab(studio.port)
    wait_for(lambda: set(studio.sessions) - before, what="the session")
    (key,) = set(studio.sessions) - before
    return tab, studio.sessions[key]


def fill_in(tab: Tab, session, request: dict) -> None:
    """Type ``request`` into the tab's controls over the socket."""
    for name, value in request.items():
        if name == "start_mode":
            tab.set(session.start.mode, value)
        elif name == "start_numbers":
            tab.set(session.start.numbers, value)
        else:
            tab.set(getattr(session, name), value)


def typed(session, request: dict) -> bool:
    """Whether the server has received every value of ``request``."""
    for name, value in request.items():
        handle = {"start_mode": session.start.mode, "start_numbers": session.start.numbers}.get(
            name
        ) or getattr(session, name)
        if not (handle.value == value or (value != value and handle.value != handle.value)):
            return False
    return True


VALID = [
    dict(prompt="The camera pushes in.", samples=2, steps=2, seed=1),
    dict(prompt="The camera orbits around the character. Low angle.", samples=1, steps=3, seed=2),
    dict(prompt="Static shot. Close-up.", samples=4, steps=2, seed=3),
    dict(prompt="The camera pulls out.", samples=1, steps=2, start_mode="shot words"),
    dict(
        prompt="Boom up.",
        samples=1,
        steps=2,
        start_mode="numbers",
        start_numbers="0, 0, 1.2, 0.3, 0",
    ),
    dict(prompt="The camera pans.", samples=3, steps=2, seed=9),
]
MALFORMED = [
    dict(prompt="   "),  # empty
    dict(prompt="The camera pushes in. " * 500),  # 11,000 characters: over the prompt cap
    dict(prompt="Orbit.", samples=CAP * 100),  # over the samples cap
    dict(prompt="Orbit.", steps=0),
    dict(prompt="Orbit.", guidance=float("nan")),
    dict(prompt="Orbit.", start_mode="numbers", start_numbers="1, 2"),
    dict(prompt="Orbit.", start_mode="numbers", start_numbers="0, 0, 1, 7, 0"),  # off screen
]


def test_binds_to_loopback_by_default(studio):
    assert StudioConfig().host == "127.0.0.1"
    assert studio.url.startswith("http://127.0.0.1:")
    from cinecam.cli import build_parser

    args = build_parser().parse_args(["studio"])
    assert args.host == "127.0.0.1" and args.max_samples <= 64


def test_concurrent_valid_and_malformed_requests(studio):
    jobs = [*VALID, *MALFORMED]
    tabs = [open_tab(studio) for _ in jobs]
    hostile = [Tab(studio.port, handshake=False) for _ in range(2)]
    try:
        for (tab, session), request in zip(tabs, jobs):
            fill_in(tab, session, request)
        for (_, session), request in zip(tabs, jobs):
            wait_for(lambda s=session, r=request: typed(s, r), timeout=30, what=f"typing {request}")
        barrier = threading.Barrier(len(tabs) + len(hostile))

        def click(tab: Tab, session) -> None:
            barrier.wait()
            tab.set(session.generate, True)

        def attack(tab: Tab) -> None:
            barrier.wait()
            for junk in (b"\x00\xff garbage", msgpack.encode({"type": "NoSuchMessage"})):
                try:
                    tab.send(junk)
                except Exception:  # the server may close a hostile connection
                    return

        threads = [threading.Thread(target=click, args=ts) for ts in tabs]
        threads += [threading.Thread(target=attack, args=(h,)) for h in hostile]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        sessions = [s for _, s in tabs]
        wait_for(
            lambda: all(s.status.content.startswith(("Generated", "**Error")) for s in sessions),
            what="every request to finish",
        )
        for s, request in zip(sessions[: len(VALID)], VALID):
            assert s.status.content.startswith("Generated"), s.status.content
            assert len(s.trajectories) == request["samples"]
            assert s.generate.disabled is False
        for s in sessions[len(VALID) :]:
            # an over-cap sample count is refused, or clamped by the page's number control
            if s.status.content.startswith("Generated"):
                assert 1 <= len(s.trajectories) <= CAP
                continue
            assert "internal error" not in s.status.content, s.status.content
            assert s.trajectories == []
        assert sum(s.status.content.startswith("**Error") for s in sessions) >= len(MALFORMED) - 1
        assert all(tab.received > 0 for tab, _ in tabs)
    finally:
        for tab, _ in tabs:
            tab.close()
        for h in hostile:
            h.close()
    # the server is still up: a new tab connects and generates
    tab, late = open_tab(studio)
    try:
        fill_in(tab, late, dict(prompt="The camera pushes in.", samples=1, steps=2))
        wait_for(lambda: late.steps.value == 2, timeout=30, what="typing")
        tab.set(late.generate, True)
        wait_for(lambda: late.status.content.startswith("Generated"), what="the late request")
    finally:
        tab.close()
    wait_for(lambda: late.client.client_id not in studio.sessions, what="the disconnect")


def test_generate_is_enabled_again_before_the_status_says_the_request_is_over(studio):
    """A page that sees "Generated" (or an error) can click again at once: no window in which
    the status says done while the button is still greyed out (the race CI once hit above)."""
    tab, session = open_tab(studio)
    seen = []
    message = session.message

    def recording(text, error=False):
        if text.startswith("Generated") or error:
            seen.append((text.split()[0], session.generate.disabled))
        message(text, error=error)

    session.message = recording
    try:
        for request in (dict(prompt="The camera pushes in.", samples=1, steps=2), dict(steps=0)):
            fill_in(tab, session, request)
            wait_for(lambda r=request: typed(session, r), timeout=30, what="typing")
            n = len(seen)
            tab.set(session.generate, True)
            wait_for(lambda n=n: len(seen) > n, what="the request to finish")
        # steps=0 is refused before the button is ever disabled; the valid one re-enables first
        assert seen == [("Generated", False), ("steps", False)], seen
    finally:
        tab.close()

"""A studio only its user can drive: the Origin check, the token beyond loopback, and every
client value checked on the server.

Each test drives a real studio in this process with a websockets client speaking viser's
protocol (as :mod:`test_studio_load` does): a web page the user visits could open a websocket
to the studio, so a handshake from a foreign ``Origin`` must get HTTP 403 before any message is
handled; bound beyond loopback (here 0.0.0.0, reached through 127.0.0.1: the token rule is keyed
on the bind address) the page and the websocket need the token of the printed URL; and a
crafted client may send any value for any control (a download format with ``../`` parts, seed
1e30, text for numbers, ...): each must end in a one-line message in the page, with no
traceback in the server's log.
"""

from __future__ import annotations

import http.client
import threading
import types

import pytest

viser = pytest.importorskip("viser")
msgpack = pytest.importorskip("msgspec.msgpack")
websockets_sync = pytest.importorskip("websockets.sync.client")
ws_exceptions = pytest.importorskip("websockets.exceptions")

from viser_client import CAMERA, wait_for  # noqa: E402

from cinecam.errors import InputError  # noqa: E402
from cinecam.viz.studio import MAX_SEED, Studio, StudioConfig  # noqa: E402
from cinecam.viz.studio_access import AccessGuard, needs_token, origin_allowed  # noqa: E402

SUBPROTOCOLS = [f"viser-v{viser.__version__}"]


def never_loads():
    """A model loader for the access tests: they never generate."""
    raise RuntimeError("no model in this test")


@pytest.fixture
def loopback_studio():
    st = Studio(never_loads, StudioConfig(port=0))
    yield st
    st.stop()


@pytest.fixture
def network_studio():
    st = Studio(never_loads, StudioConfig(host="0.0.0.0", port=0))
    yield st
    st.stop()


def handshake(port: int, origin: str | None, path: str = "/", headers: dict | None = None,
              **kwargs):  # fmt: skip
    """Open a websocket like a browser page at ``origin`` would; returns the connection, or
    the HTTP status of the refusal."""
    try:
        return websockets_sync.connect(
            f"ws://127.0.0.1:{port}{path}",
            origin=origin,
            subprotocols=SUBPROTOCOLS,
            additional_headers=headers or {},
            open_timeout=10,
            **kwargs,
        )
    except ws_exceptions.InvalidStatus as exc:
        return exc.response.status_code


def page(port: int, path: str = "/", headers: dict | None = None):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.request("GET", path, headers=headers or {})
        response = conn.getresponse()
        return response.status, response.getheader("Set-Cookie"), response.read()
    finally:
        conn.close()


def drives(studio: Studio, ws) -> bool:
    """Whether the connection gets a session: viser makes one on the first camera message."""
    before = set(studio.sessions)
    ws.send(msgpack.encode(CAMERA))
    try:
        wait_for(lambda: set(studio.sessions) - before, timeout=20, what="the session")
        return True
    finally:
        ws.close()


# ----- the rules (pure) -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "origin, host_header, bind, ok",
    [
        (None, "127.0.0.1:8080", "127.0.0.1", True),  # not a browser page
        ("http://127.0.0.1:8080", "127.0.0.1:8080", "127.0.0.1", True),
        ("http://localhost:8080", "localhost:8080", "127.0.0.1", True),
        ("http://[::1]:8080", "[::1]:8080", "127.0.0.1", True),
        ("https://localhost:8080", "localhost:8080", "localhost", True),
        ("http://evil.example", "127.0.0.1:8080", "127.0.0.1", False),
        ("http://127.0.0.1:8081", "127.0.0.1:8080", "127.0.0.1", False),  # another local app
        ("http://127.0.0.1", "127.0.0.1:8080", "127.0.0.1", False),
        ("null", "127.0.0.1:8080", "127.0.0.1", False),  # a sandboxed or file: page
        ("file://", "127.0.0.1:8080", "127.0.0.1", False),
        ("http://127.0.0.1:99999", "127.0.0.1:8080", "127.0.0.1", False),  # malformed
        # DNS rebinding: evil.example resolved to 127.0.0.1, same origin as its Host
        ("http://evil.example:8080", "evil.example:8080", "127.0.0.1", False),
        # beyond loopback: any name of this machine, same origin as the Host (and the token)
        ("http://10.1.2.3:8080", "10.1.2.3:8080", "0.0.0.0", True),
        ("http://box.lan:8080", "box.lan:8080", "0.0.0.0", True),
        ("http://127.0.0.1:8080", "127.0.0.1:8080", "0.0.0.0", True),
        ("http://evil.example:8080", "10.1.2.3:8080", "0.0.0.0", False),
        ("http://10.1.2.3:8080", "10.1.2.3:8080", "10.1.2.3", True),
        ("http://localhost:8080", "10.1.2.3:8080", "10.1.2.3", False),  # not this server
    ],
)
def test_origin_rule(origin, host_header, bind, ok):
    assert origin_allowed(origin, host_header, bind, 8080) is ok


def test_a_token_is_needed_beyond_loopback_only():
    for host in ("127.0.0.1", "127.0.0.2", "localhost", "::1", "[::1]"):
        assert not needs_token(host), host
    for host in ("0.0.0.0", "", "::", "192.168.1.5", "box.lan"):
        assert needs_token(host), host
    with pytest.raises(ValueError, match="needs an access token"):
        AccessGuard("0.0.0.0", None)


# ----- a real studio --------------------------------------------------------------------------


def test_websocket_from_a_foreign_origin_is_refused_before_any_message(loopback_studio):
    st = loopback_studio
    port = st.port
    for origin in (
        "http://evil.example",
        f"http://evil.example:{port}",  # DNS rebinding
        f"http://127.0.0.1:{port + 1}",
        "null",
    ):
        assert handshake(port, origin) == 403, origin
    assert st.guard.refused == 4
    assert st.server.get_clients() == {} and st.sessions == {}
    # the page itself loads on loopback without a token
    status, cookie, body = page(port)
    assert status == 200 and cookie is None and body


def test_websocket_from_the_studios_own_page_is_served(loopback_studio):
    st = loopback_studio
    assert st.token is None and st.url == f"http://127.0.0.1:{st.port}/"
    for origin in (f"http://127.0.0.1:{st.port}", f"http://localhost:{st.port}", None):
        ws = handshake(st.port, origin)
        assert not isinstance(ws, int), (origin, ws)
        assert drives(st, ws), origin
    assert st.guard.refused == 0


def test_beyond_loopback_the_page_and_websocket_need_the_token(network_studio):
    st = network_studio
    port, token = st.port, st.token
    assert token and len(token) >= 32 and st.url == f"http://127.0.0.1:{port}/?token={token}"
    own = f"http://127.0.0.1:{port}"
    cookie = f"{AccessGuard.cookie_name(port)}={token}"
    # the page: refused without the token or with a wrong one
    assert page(port)[0] == 403
    assert page(port, "/?token=wrong")[0] == 403
    assert page(port, "/", {"Cookie": f"{AccessGuard.cookie_name(port)}=wrong"})[0] == 403
    # served with it, and the response sets the cookie the page's websocket will carry
    status, set_cookie, body = page(port, f"/?token={token}")
    assert status == 200 and body
    assert set_cookie.startswith(cookie + ";") and "HttpOnly" in set_cookie
    assert page(port, "/", {"Cookie": cookie})[0] == 200
    # the websocket: refused without the token, even from the studio's own origin
    assert handshake(port, own) == 403
    assert handshake(port, None) == 403
    assert handshake(port, own, "/?token=" + token[:-1]) == 403
    assert handshake(port, "http://evil.example", f"/?token={token}") == 403
    assert st.sessions == {}
    # served with it, in the query string or the cookie
    assert drives(st, handshake(port, own, f"/?token={token}"))
    assert drives(st, handshake(port, own, headers={"Cookie": cookie}))


def test_studio_refuses_to_start_when_the_viser_hook_is_missing(monkeypatch, capsys, tiny_run):
    """A viser that no longer starts its server the way 1.1.1 does must not serve unchecked:
    here viser's module calls a ``serve`` that the hook cannot reach."""
    import websockets
    import websockets.asyncio.server as ws_server
    from viser.infra import _infra

    elsewhere = types.ModuleType("websockets")
    elsewhere.__dict__.update(vars(websockets))
    elsewhere.asyncio = types.SimpleNamespace(server=types.SimpleNamespace(**vars(ws_server)))
    monkeypatch.setattr(_infra, "websockets", elsewhere)
    with pytest.raises(InputError, match="cannot check who connects"):
        Studio(never_loads, StudioConfig(port=0))
    from cinecam.cli import main

    assert main(["studio", "--model", str(tiny_run), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot check who connects" in err[0], err


# ----- crafted client values ------------------------------------------------------------------


@pytest.fixture(scope="module")
def studio(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)
    st = Studio(pipe, StudioConfig(port=0, max_samples=4))
    yield st
    st.stop()


class Tab:
    """A (crafted) browser tab: sends what it likes for any control."""

    def __init__(self, studio: Studio):
        before = set(studio.sessions)
        self.ws = handshake(studio.port, f"http://127.0.0.1:{studio.port}", max_size=None)
        threading.Thread(target=self._drain, daemon=True).start()
        self.ws.send(msgpack.encode(CAMERA))
        wait_for(lambda: set(studio.sessions) - before, what="the session")
        (key,) = set(studio.sessions) - before
        self.session = studio.sessions[key]

    def set(self, handle, value) -> None:
        self.ws.send(
            msgpack.encode(
                dict(type="GuiUpdateMessage", uuid=handle._impl.uuid, updates={"value": value})
            )
        )

    def _drain(self) -> None:
        try:
            for _ in self.ws:
                pass
        except Exception:  # closed
            pass

    def put(self, handle, value) -> None:
        """Set ``handle`` to ``value`` and wait until the server has it (viser casts a value to
        its control's type first: 1e30 is an int for the seed, 7 a string for a dropdown)."""
        expected = type(handle.value)(value)
        self.set(handle, value)
        wait_for(lambda: same(handle.value, expected), timeout=20, what=f"typing {value!r}")

    def outcome(self, handle, value, then=None) -> str:
        """Set ``handle`` to ``value`` (then click ``then``); the status line it leads to."""
        status = self.session.status
        status.content = "(waiting)"
        self.put(handle, value)
        if then is not None:
            self.set(then, True)
        wait_for(lambda: not status.content.startswith(("(waiting)", "Generating")),
                 what=f"the answer to {value!r}")  # fmt: skip
        return status.content

    def click(self, button) -> str:
        status = self.session.status
        status.content = "(waiting)"
        self.set(button, True)
        wait_for(lambda: not status.content.startswith(("(waiting)", "Generating")),
                 what="the answer to the click")  # fmt: skip
        return status.content

    def close(self) -> None:
        self.ws.close()


def same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)


def one_line_error(text: str, starts: str) -> None:
    assert text.startswith(f"**Error:** {starts}"), text
    assert "\n" not in text and "internal error" not in text and len(text) < 300, text


@pytest.fixture
def tab(studio):
    t = Tab(studio)
    yield t
    t.close()


def test_crafted_download_formats_are_refused_and_nothing_is_written(
    tab, studio, monkeypatch, capfd
):
    import cinecam.export

    s = tab.session
    assert tab.outcome(s.steps, 2, then=s.generate).startswith("Generated"), s.status.content
    written = []
    real = cinecam.export.write_trajectory

    def recording(traj, path, *args, **kwargs):
        written.append(path)
        return real(traj, path, *args, **kwargs)

    monkeypatch.setattr(cinecam.export, "write_trajectory", recording)
    for fmt in (
        "../../../../tmp/cinecam-escape.json",
        "./../../escape.json",
        ".json/../../../escape.npz",
        "/etc/passwd",
        ".JSON",
        "x" * 5000,
        7,
        None,
        [".json"],
    ):
        one_line_error(tab.outcome(s.format, fmt, then=s.download), "download format")
    assert written == []
    # a listed format still downloads, inside a temporary folder
    assert tab.outcome(s.format, ".csv", then=s.download).startswith("Sent cinecam_sample1.csv")
    assert [p.name for p in written] == ["cinecam_sample1.csv"]
    assert "Traceback" not in "".join(capfd.readouterr())


@pytest.mark.parametrize(
    "control, values, message",
    [
        ("seed", [1e30, 2**40, MAX_SEED + 1, -1], f"seed must be a whole number in [0, {MAX_SEED}]"),
        ("samples", [1e300, -3, False, 5], "samples must be a whole number in [1, 4]"),
        # the raw text is capped, not only what is left after stripping
        ("prompt", ["Orbit." + " " * 5000, "Orbit. " * 400], "prompt is "),
    ],
)  # fmt: skip
def test_crafted_request_values_get_a_one_line_message(tab, capfd, control, values, message):
    s = tab.session
    for value in values:
        one_line_error(tab.outcome(getattr(s, control), value, then=s.generate), message)
        assert s.generate.disabled is False
    assert "Traceback" not in "".join(capfd.readouterr())


def test_crafted_keyframe_and_playback_values_get_a_one_line_message(tab, capfd):
    s = tab.session
    kf = s.start
    # the mode's handler runs at once (it shows or hides the gizmo), and so does Generate's
    one_line_error(tab.outcome(kf.mode, "bogus"), "start keyframe mode")
    one_line_error(tab.click(s.generate), "start keyframe mode")
    # a shot word's handler runs at once (it moves the gizmo): no click needed
    one_line_error(tab.outcome(kf.scale, ["long"]), "shot scale")
    one_line_error(tab.outcome(kf.scale, "../long"), "shot scale")
    tab.put(kf.scale, "long")
    tab.put(kf.mode, "numbers")
    for text, starts in (
        ("1e999, 0, 1, 0, 0", "start keyframe: x is inf"),
        ("0, 0, 1, 0, 0, " * 100, "start keyframe is 1500 characters"),
        (5, "start keyframe: expected 5 numbers"),
    ):
        one_line_error(tab.outcome(kf.numbers, text, then=s.generate), starts)
    tab.put(kf.mode, "none")
    assert tab.outcome(s.steps, 2, then=s.generate).startswith("Generated"), s.status.content
    for value in (1e30, -1, 10**6):
        one_line_error(tab.outcome(s.frame, value), "frame must be a number")
    one_line_error(tab.outcome(s.pick, "99"), "sample '99' is not one of 1")
    # the session still works: a fair frame shows, a fair request generates
    tab.put(s.frame, 1)
    tab.put(s.pick, "1")
    content = s.status.content  # no new error: the last one, or none (playback may redraw)
    assert not content.startswith("**Error:**") or content.startswith("**Error:** sample '99'"), content
    assert tab.outcome(s.seed, 3, then=s.generate).startswith("Generated"), s.status.content
    assert "Traceback" not in "".join(capfd.readouterr())

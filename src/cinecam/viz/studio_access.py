"""Who may drive the studio: the Origin check and the token of a studio served beyond loopback.

viser serves the page and the websocket on one port and accepts any websocket, so a web page
the user visits could open ``ws://127.0.0.1:8080`` and drive the studio, and ``--host 0.0.0.0``
would serve anyone on the network. :class:`AccessGuard` runs before viser sees a request:

- a websocket handshake whose ``Origin`` header is not this server (``http://HOST:PORT``, with
  localhost / 127.0.0.1 / [::1] as equivalents when the bind covers loopback) gets HTTP 403
  before any message is handled. A handshake without ``Origin`` is not from a browser page
  (browsers always send it), so it is not a cross-site request; it is held to the token below.
- when the studio binds beyond loopback (any address that is not 127.0.0.0/8, ::1 or
  localhost), every HTTP request and websocket handshake must carry the random token printed in
  the start URL (``http://HOST:PORT/?token=...``, as Jupyter does): in the query string or in the
  cookie that the page response sets once the URL's token was right. Others get HTTP 403.

:func:`start_guarded_viser` installs the guard in viser's websockets server.
"""

from __future__ import annotations

import hmac
import http
import http.cookies
import inspect
import ipaddress
import secrets
import sys
import threading
from urllib.parse import parse_qs, urlsplit

from cinecam.errors import InputError

#: The viser release whose server :func:`start_guarded_viser` knows how to hook.
VISER_HOOKED_VERSION = "1.1.1"
_WILDCARD_HOSTS = ("", "0.0.0.0", "::")


def new_token() -> str:
    """A fresh random access token (URL-safe, 256 bits)."""
    return secrets.token_urlsafe(32)


def _bare(host: str) -> str:
    return str(host).strip().strip("[]").lower()


def is_loopback_host(host: str) -> bool:
    """Whether ``host`` (an address or name, IPv6 with or without brackets) is this machine only."""
    h = _bare(host)
    if h == "localhost" or h.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def needs_token(bind_host: str) -> bool:
    """A studio bound to ``bind_host`` requires the token: anything but a loopback bind."""
    return not is_loopback_host(bind_host)


def _host_port(netloc: str | None, default_port: int) -> tuple[str, int] | None:
    """``"host:port"`` (a Host header) -> (bare lower-case host, port), None when malformed."""
    if not netloc:
        return None
    try:
        parts = urlsplit(f"//{netloc}")
        host, port = parts.hostname, parts.port
    except ValueError:
        return None
    return (host, default_port if port is None else port) if host else None


def origin_allowed(origin: str | None, host_header: str | None, bind_host: str, port: int) -> bool:
    """Whether a websocket handshake's ``Origin`` is this server's own page.

    Args:
        origin: the ``Origin`` header (None: absent, not a browser page).
        host_header: the request's ``Host`` header.
        bind_host: the address the studio binds.
        port: the port the request came in on.
    """
    if origin is None:
        return True
    try:
        parts = urlsplit(origin.strip())
        scheme, host, oport = parts.scheme.lower(), parts.hostname, parts.port
    except ValueError:
        return False
    if scheme not in ("http", "https") or not host:  # "null" (a sandboxed or file: page), ...
        return False
    if (oport if oport is not None else (443 if scheme == "https" else 80)) != port:
        return False
    covers_loopback = bind_host in _WILDCARD_HOSTS or is_loopback_host(bind_host)
    if is_loopback_host(host):
        return covers_loopback
    if is_loopback_host(bind_host):  # a page of another name: cross-site, or DNS rebinding
        return False
    if host == _bare(bind_host):
        return True
    # beyond loopback the page can be reached by any name of this machine: same origin as the
    # address the browser connected to (the token is required there as well)
    return _host_port(host_header, 80) == (host, port)


class AccessGuard:
    """The check in front of viser's HTTP and websocket handler (see the module docstring).

    Args:
        bind_host: the address the studio binds.
        token: the access token; None: none required (only for a loopback bind).
    """

    def __init__(self, bind_host: str, token: str | None):
        if token is None and needs_token(bind_host):
            raise ValueError(f"a studio bound to {bind_host!r} needs an access token")
        self.bind_host, self.token = bind_host, token
        self.refused = 0  # handshakes and page requests refused so far

    @staticmethod
    def cookie_name(port: int) -> str:
        """The token cookie of the studio on ``port`` (cookies ignore ports: one name each)."""
        return f"cinecam_studio_token_{port}"

    def _token_ok(self, value: str | None) -> bool:
        return value is not None and hmac.compare_digest(value.encode(), self.token.encode())

    def refusal(self, request, port: int) -> str | None:
        """Why ``request`` (a websockets ``Request``) is refused, or None when it may go on."""
        headers = request.headers
        if headers.get("Upgrade", "").lower() == "websocket" and not origin_allowed(
            headers.get("Origin"), headers.get("Host"), self.bind_host, port
        ):
            return "403 Forbidden: websocket from another origin"
        if self.token is None:
            return None
        if self._token_ok(self.query_token(request)):
            return None
        try:
            cookies = http.cookies.SimpleCookie(headers.get("Cookie", ""))
        except http.cookies.CookieError:
            cookies = {}
        morsel = cookies.get(self.cookie_name(port))
        if morsel is not None and self._token_ok(morsel.value):
            return None
        return "403 Forbidden: open the URL that cinecam studio printed (it carries ?token=...)"

    @staticmethod
    def query_token(request) -> str | None:
        try:
            values = parse_qs(urlsplit(request.path).query).get("token")
        except ValueError:
            return None
        return values[0] if values else None

    def wrap(self, inner):
        """A websockets ``process_request`` that checks first, then calls viser's ``inner``."""

        async def process_request(connection, request):
            port = int(connection.local_address[1])
            reason = self.refusal(request, port)
            if reason is not None:
                self.refused += 1
                return connection.respond(http.HTTPStatus.FORBIDDEN, reason + "\n")
            response = inner(connection, request)
            if inspect.isawaitable(response):
                response = await response
            if response is not None and self.token and self._token_ok(self.query_token(request)):
                response.headers["Set-Cookie"] = (
                    f"{self.cookie_name(port)}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return process_request


_HOOK_LOCK = threading.Lock()


def start_guarded_viser(host: str, port: int, guard: AccessGuard, **kwargs):
    """A started ``viser.ViserServer`` whose every HTTP request and websocket handshake passes
    ``guard`` before viser handles it.

    The one place that reaches into viser (written for viser 1.1.1): viser's
    ``WebsockServer._background_worker`` (viser/infra/_infra.py) serves the page and the
    websocket with ``websockets.asyncio.server.serve(..., process_request=viser_http_server)``,
    a local function with no hook to add a check. While (and only while) the server starts,
    under a lock, ``websockets.asyncio.server.serve`` is a subclass that wraps the
    ``process_request`` that viser's module passes; other callers get the plain class. If viser
    no longer starts its server that way, nothing is wrapped and this stops the server and
    raises :class:`InputError`, so an upgrade cannot serve the studio without the check.
    """
    import viser
    import websockets.asyncio.server as ws_server

    original = ws_server.serve
    wrapped: list[bool] = []

    class _GuardedServe(original):
        def __init__(self, *args, **kw):
            caller = sys._getframe(1).f_globals.get("__name__", "")
            if caller.startswith("viser.") and kw.get("process_request") is not None:
                kw["process_request"] = guard.wrap(kw["process_request"])
                wrapped.append(True)
            super().__init__(*args, **kw)

    with _HOOK_LOCK:
        ws_server.serve = _GuardedServe
        try:
            server = viser.ViserServer(host=host, port=port, **kwargs)
        finally:
            ws_server.serve = original
    if not wrapped:
        server.stop()
        raise InputError(
            f"the studio cannot check who connects to viser {viser.__version__} (its server "
            f"hook is not where viser {VISER_HOOKED_VERSION} has it): "
            f"pip install viser=={VISER_HOOKED_VERSION}"
        )
    return server

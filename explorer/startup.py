"""Starting the explorer: the bind address checked before viser sees it, the address to open printed.

Why the checks come first: viser retries a failed bind on the next port (a taken port becomes
another one without a word) and waits forever for a server that never started (an invalid port
or host hung). Here a bad port or host is a `ParameterError` naming the option, before any
server exists, and the port viser bound is compared with the one asked for afterwards.
"""

from __future__ import annotations

import re
import signal
import socket
import sys
import time
import webbrowser
from dataclasses import dataclass

import viser

from vti.model import ParameterError

from .security import LOOPBACK_HOSTS, WILDCARD_HOSTS, Access, generate_token

TOKEN_PATTERN = re.compile(r"[A-Za-z0-9._~-]{8,128}")
TOKEN_EXPECTED = "auto, or 8 to 128 URL-safe characters (letters, digits, . _ ~ -)"


@dataclass(frozen=True)
class BindRequest:
    host: str
    port: int


def parse_port(text: str) -> int:
    try:
        port = int(text)
    except (TypeError, ValueError):
        port = None
    if port is None or not 0 <= port <= 65535:
        raise ParameterError(f"--port = {text} is invalid: expected an integer in [0, 65535] (0: any free port)")
    return port


def parse_token(option: str, text: str | None) -> str | None:
    """None (no token), a generated one for "auto", or the given secret if it is URL-safe and long enough."""
    if text is None:
        return None
    if text == "auto":
        return generate_token()
    if not TOKEN_PATTERN.fullmatch(text):
        raise ParameterError(f"{option} = {text} is invalid: expected {TOKEN_EXPECTED}")
    return text


def check_bind(host: str, port: int) -> BindRequest:
    """Raise `ParameterError` unless `host` resolves to an address of this machine and `port` is free there."""
    expected_host = "an address of this machine (127.0.0.1, ::1, 0.0.0.0) or a name that resolves to one"
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError, OSError) as error:
        raise ParameterError(f"--host = {host} is invalid: expected {expected_host} ({error})") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server will; a TIME_WAIT port is free
        try:
            probe.bind(address)
        except OSError as error:
            if error.errno in (98, 48, 10048):  # EADDRINUSE on Linux, macOS, Windows
                raise ParameterError(
                    f"--port = {port} is invalid: expected a free port ({host}:{port} is in use; "
                    "choose another --port, or 0 for any free one)"
                ) from None
            raise ParameterError(f"--host = {host} is invalid: expected {expected_host} ({error})") from None
    return BindRequest(host, port)


def exposure_warning(host: str, token: str | None) -> str | None:
    """The warning for a bind beyond this machine (None on loopback)."""
    if host in LOOPBACK_HOSTS:
        return None
    reach = "from every network this machine is on" if host in WILDCARD_HOSTS else f"at {host}"
    if token is None:
        return (
            f"vti: warning: --host {host} makes the explorer reachable {reach}, and the page has no "
            "authentication: anyone who can reach the port can drive the session. Add --token auto to require a secret."
        )
    return f"vti: note: --host {host} makes the explorer reachable {reach}; the page requires the token."


def start_server(request: BindRequest) -> viser.ViserServer:
    """A viser server on exactly the requested port (or raise `ParameterError` and stop it)."""
    server = viser.ViserServer(host=request.host, port=request.port, verbose=False)
    if request.port != 0 and server.get_port() != request.port:
        taken = server.get_port()
        server.stop()
        raise ParameterError(
            f"--port = {request.port} is invalid: expected a free port (it was taken while starting; "
            f"the server would have moved to {taken}). Choose another --port, or 0 for any free one"
        )
    return server


def serve(
    host: str = "127.0.0.1",
    port: int = 8080,
    token: str | None = None,
    presenter_token: str | None = None,
    open_browser: bool = False,
) -> int:
    """Serve the explorer until interrupted (Ctrl-C: exit 0); bad options raise `ParameterError` first."""
    from .app import build_app

    # "Ctrl-C to stop" even when started from a background job, which inherits SIGINT ignored and
    # then gets no KeyboardInterrupt from Python
    signal.signal(signal.SIGINT, signal.default_int_handler)
    request = check_bind(host, port)
    warning = exposure_warning(host, token)
    if warning:
        print(warning, file=sys.stderr, flush=True)
    server = start_server(request)
    access = Access(host=host, token=token, presenter_token=presenter_token)
    app = build_app(server, access=access)
    access = app.access
    shown = "127.0.0.1" if host in WILDCARD_HOSTS else (f"[{host}]" if ":" in host else host)
    url = access.page_url(shown)
    print(f"Track-vibration explorer (Ctrl-C to stop): open {url}", flush=True)
    if presenter_token:
        print(f"presenter: open {access.page_url(shown, presenter=True)}", flush=True)
    if open_browser:
        webbrowser.open(url)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        app.stop()
        server.stop()
    return 0

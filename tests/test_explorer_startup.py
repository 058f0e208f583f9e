"""`vti explore` startup: a bad port or host is one line and exit 2, never a hang or another port."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import urllib.error
import urllib.request

import pytest

from vti.cli import main
from vti.explorer import startup
from vti.explorer.startup import BindRequest, exposure_warning, start_server
from vti.model import ParameterError

ERROR_LINE = re.compile(r"^vti: error: (--[a-z-]+) = (.*) is invalid: expected .+$")


@pytest.fixture
def taken_port():
    """A port some other program listens on (127.0.0.1 only)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def one_error_line(capsys, argv) -> tuple[str, str]:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("vti: error:")]
    assert len(errors) == 1, err
    match = ERROR_LINE.match(errors[0])
    assert match, errors[0]
    return match.group(1), errors[0]


@pytest.mark.parametrize("port", ["-1", "70000", "65536", "abc", "8080.5", ""])
def test_an_invalid_port_is_one_line_and_exit_2(capsys, port):
    option, line = one_error_line(capsys, ["explore", "--port", port])
    assert option == "--port" and "[0, 65535]" in line


@pytest.mark.parametrize("host", ["no-such-host.invalid", "192.0.2.1", "999.1.1.1", "127.0.0.1:80", "bad host"])
def test_an_unresolvable_or_foreign_host_is_one_line_and_exit_2(capsys, host):
    option, line = one_error_line(capsys, ["explore", "--host", host, "--port", "0"])
    assert option == "--host" and "an address of this machine" in line


def test_a_taken_port_is_refused_not_replaced(capsys, taken_port):
    option, line = one_error_line(capsys, ["explore", "--port", str(taken_port)])
    assert option == "--port" and f"{taken_port} is in use" in line


def test_a_port_taken_while_starting_is_refused_after_viser_moved(taken_port):
    with pytest.raises(ParameterError, match=rf"--port = {taken_port} is invalid: expected a free port"):
        start_server(BindRequest("127.0.0.1", taken_port))  # past the early check: viser moves to the next port


@pytest.mark.parametrize("option", ["--token", "--presenter-token"])
@pytest.mark.parametrize("secret", ["short", "has space in it", "semi;colon=cookie", "x" * 129])
def test_a_weak_or_unsafe_token_is_refused(capsys, option, secret):
    named, line = one_error_line(capsys, ["explore", "--port", "0", option, secret])
    assert named == option and "URL-safe" in line


def test_binding_beyond_loopback_warns_that_the_page_has_no_authentication(capsys, monkeypatch):
    assert exposure_warning("127.0.0.1", None) is None and exposure_warning("localhost", None) is None
    wide = exposure_warning("0.0.0.0", None)
    assert "no authentication" in wide and "--token" in wide
    assert "requires the token" in exposure_warning("0.0.0.0", "secret-token")

    # the CLI prints it before the server starts (tests never bind beyond loopback: both steps are stand-ins)
    def refuse_to_start(request):
        raise ParameterError(f"--port = {request.port} is invalid: expected a stand-in")

    monkeypatch.setattr(startup, "check_bind", lambda host, port: BindRequest(host, port))
    monkeypatch.setattr(startup, "start_server", refuse_to_start)
    assert main(["explore", "--host", "0.0.0.0", "--port", "8080"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("vti: warning: --host 0.0.0.0") and "no authentication" in err[0]
    assert err[1].startswith("vti: error: --port = 8080")


def _get(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=60) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


def test_token_auto_prints_the_exact_address_to_open_and_the_page_requires_it():
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    process = subprocess.Popen(
        [sys.executable, "-m", "vti.explorer", "--port", "0", "--token", "auto", "--presenter-token", "auto"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        lines = []
        for line in process.stdout:  # bounded by the process: it prints both lines, or exits
            lines.append(line)
            if line.startswith("presenter: open "):
                break
        text = "".join(lines)
        viewer = re.search(r"open (http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]{20,}))\s", text)
        presenter = re.search(
            r"presenter: open (http://127\.0\.0\.1:\d+/presenter/[A-Za-z0-9_-]{20,}/\?token=\S+)", text
        )
        assert viewer and presenter, text
        url, port, token = viewer.groups()
        assert _get(url) == 200 and _get(presenter.group(1)) == 200
        assert _get(f"http://127.0.0.1:{port}/") == 403
        assert _get(f"http://127.0.0.1:{port}/?token=not-{token}") == 403
        assert _get(f"http://127.0.0.1:{port}/presenter/wrong-presenter/?token={token}") == 403
        process.send_signal(signal.SIGINT)  # answered even if this test runs in a background job
        assert process.wait(timeout=60) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()

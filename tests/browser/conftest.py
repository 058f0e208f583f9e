"""Fixtures for the end-to-end test: the explorer on a free port (in-process) and headless Chromium.

Chromium is Debian's (/usr/bin/chromium) driven by Playwright's sync API with SwiftShader
WebGL. Screenshots go to tests/browser/artifacts/.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from servers import loopback_server

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
ARTIFACTS = Path(__file__).parent / "artifacts"
FIRST_SOLVE_S = 300.0


@pytest.fixture(scope="module")
def explorer():
    """A running explorer (shared default scenario) and its URL; stopped after the module."""
    pytest.importorskip("viser")
    from vti.explorer.app import build_app

    server = loopback_server()
    port = server.get_port()
    app = build_app(server)
    # the first solve of a fresh clone compiles the kernels (a minute or more beside other CPU-heavy
    # jobs): a bound on a condition, not a speed target
    assert app.runner.wait_idle(FIRST_SOLVE_S), "the default scenario did not solve"
    yield app, f"http://127.0.0.1:{port}"
    app.stop()
    server.stop()


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail(f"{CHROMIUM} is not installed: .ci/run must install Debian's chromium")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


def pytest_collection_modifyitems(items):
    """Every test in this folder drives a real browser: mark it so `-m "not browser"` leaves it out."""
    here = Path(__file__).parent
    for item in items:
        if here in Path(item.fspath).parents:
            item.add_marker(pytest.mark.browser)

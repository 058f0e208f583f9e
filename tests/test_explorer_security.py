"""The explorer trusts nothing a browser sends: tested through a real WebSocket speaking viser's protocol.

Each refused input must (1) leave the server's value and the solver untouched, (2) tell the sending
browser which control refused it and its valid range, (3) set that browser's control back, and
(4) leave the shared session working for the next valid change.
"""

from __future__ import annotations

import math
import os

import pytest
import websockets.exceptions
from servers import solved_app, wait_for
from viser_wire import WireClient

from vti.explorer.cost_limit import MAX_SOLVE_SECONDS
from vti.explorer.security import Access

WAIT_S = float(os.environ.get("VTI_TEST_WAIT_S", "60"))  # an upper bound for every poll, not a speed check


@pytest.fixture(scope="module")
def app():
    from vti.explorer.controls import ControlValues

    with solved_app(initial=ControlValues(model="1")) as running:  # Model 1: the quickest solves
        yield running


@pytest.fixture
def client(app):
    c = WireClient(f"ws://127.0.0.1:{app.server.get_port()}")
    assert wait_for(lambda: len(app.server.get_clients()) >= 1, WAIT_S), "the wire client did not connect"
    assert c.wait_for(lambda m: m.get("type") == "ReplayDoneMessage", WAIT_S), "the page's state never arrived"
    yield c
    c.close()


def notified_after(client: WireClient, start: int, title_part: str) -> dict | None:
    """The first notification after message index `start` whose title contains `title_part`."""
    return client.wait_for(
        lambda m: m.get("type") == "NotificationShowMessage" and title_part in m["props"]["title"], WAIT_S, start
    )


def snapped_back_after(client: WireClient, start: int, uuid: str):
    """The value the server sent this client for `uuid` after index `start` (None if none came)."""
    found = client.wait_for(lambda m: m.get("type") == "GuiUpdateMessage" and m["uuid"] == uuid, WAIT_S, start)
    return None if found is None else found["updates"].get("value", "<no value>")


def refuse(app, client: WireClient, handle, updates: dict) -> dict:
    """Send `updates` to `handle` and return the refusal notification; asserts nothing was applied or solved."""
    value_before, generation = handle.value, app.runner.generation
    start = len(client.messages)
    client.send("GuiUpdateMessage", uuid=handle._impl.uuid, updates=updates)
    note = notified_after(client, start, handle._impl.props.label)
    assert note is not None, f"no refusal notification for {updates!r}"
    assert handle.value == value_before and app.runner.generation == generation
    return note


# ---------------------------------------------------------------------------------- dropdowns: allow-lists
@pytest.mark.parametrize(
    "control, bad",
    [
        ("gui_roughness", "/etc/shadow"),
        ("gui_roughness", "../../etc/passwd"),
        ("gui_preset", "/tmp/evil.toml"),
        ("gui_preset", "paper.toml"),
        ("gui_wheel", "x"),
        ("gui_wheel", "5"),
        ("gui_wheel", 1),  # right meaning, wrong type: viser would str() it
        ("gui_model", "3"),
    ],
)
def test_a_dropdown_accepts_only_its_own_options(app, client, control, bad):
    handle = getattr(app.panel, control)
    start = len(client.messages)
    note = refuse(app, client, handle, {"value": bad})
    assert "expected one of" in note["props"]["body"] and repr(handle.options[0]) in note["props"]["body"]
    assert snapped_back_after(client, start, handle._impl.uuid) == handle.value


def test_a_refused_path_is_never_opened_or_echoed_to_other_browsers(app, client):
    other = WireClient(f"ws://127.0.0.1:{app.server.get_port()}")
    try:
        assert wait_for(lambda: len(app.server.get_clients()) >= 2, WAIT_S)
        other_start = len(other.messages)
        refuse(app, client, app.panel.gui_roughness, {"value": "/etc/shadow"})
        assert app.runner.last_status.state == "solved"
        sent_to_other = [m for m in other.messages[other_start:] if "/etc/shadow" in repr(m)]
        assert sent_to_other == [], "the other browser must not see the refused value"
    finally:
        other.close()


# ---------------------------------------------------------------------------------- numbers: range, step, finite
@pytest.mark.parametrize(
    "control, bad, expected_text",
    [
        ("gui_k", 800, "[1, 400]"),
        ("gui_k", 0, "[1, 400]"),
        ("gui_k", 150.5, "an integer"),
        ("gui_k", "150", "an integer"),
        ("gui_speed", 1000.0, "[5, 250]"),
        ("gui_speed", -36.0, "[5, 250]"),
        ("gui_speed", math.nan, "[5, 250]"),
        ("gui_speed", math.inf, "[5, 250]"),
        ("gui_speed", 36.5, "in steps of 1"),
        ("gui_speed", True, "a number"),
        ("gui_speed", "x", "a number"),
        ("gui_speed", None, "a number"),
        ("gui_speed", [36.0], "a number"),
        ("gui_flat", 500.0, "[0, 5]"),
        ("gui_foundation", 0.0, "[0.1, 5]"),
        ("gui_seed", -1, "[0, 10000]"),
        ("gui_seed", 2**63 - 1, "[0, 10000]"),
        ("gui_speed", 1e308, "[5, 250]"),
    ],
)
def test_a_number_must_be_finite_inside_its_range_and_on_its_step(app, client, control, bad, expected_text):
    handle = getattr(app.panel, control)
    note = refuse(app, client, handle, {"value": bad})
    body = note["props"]["body"]
    assert "is invalid: expected" in body and expected_text in body


def test_only_the_value_may_be_sent_so_a_control_cannot_be_disabled_by_a_message(app, client):
    speed = app.panel.gui_speed
    callbacks = list(speed._impl.update_cb)
    for updates in ({"update_cb": []}, {"value": 40.0, "update_cb": []}, {"sync_cb": None}, {"is_button": True}, {}):
        note = refuse(app, client, speed, updates)
        assert "may only send a value" in note["props"]["body"]
    assert speed._impl.update_cb == callbacks and speed._impl.sync_cb is not None
    # the control still drives the session afterwards
    generation = app.runner.generation
    client.set_value(speed._impl.uuid, 40.0)
    assert wait_for(lambda: app.runner.generation > generation and app.runner.wait_idle(0.1), WAIT_S)
    assert app.solved.values.speed_kmh == 40.0


def test_a_stream_of_bad_values_leaves_the_next_good_one_working(app, client):
    wheel = app.panel.gui_wheel
    for bad in ("x", "", "0", "/etc/shadow", None, 3):
        client.set_value(wheel._impl.uuid, bad)
    generation = app.runner.generation
    client.set_value(wheel._impl.uuid, "3")
    assert wait_for(lambda: app.solved.values.flat_wheel == 3 and app.runner.wait_idle(0.1), WAIT_S)
    assert app.runner.generation > generation and app.runner.last_status.state == "solved"
    assert app.solved.prepared.result.scenario.flat.wheel == 3
    client.set_value(wheel._impl.uuid, "1")
    assert wait_for(lambda: app.solved.values.flat_wheel == 1 and app.runner.wait_idle(0.1), WAIT_S)


# ---------------------------------------------------------------------------------- the cost limit
def test_a_solve_over_the_cost_limit_is_refused_with_its_estimate(app, client):
    k, speed = app.panel.gui_k, app.panel.gui_speed
    generation = app.runner.generation
    client.set_value(k._impl.uuid, 400)  # in range, and affordable at the current speed
    assert wait_for(lambda: app.solved.values.n_harmonics == 400 and app.runner.wait_idle(0.1), 3 * WAIT_S)
    assert app.runner.generation > generation
    note = refuse(app, client, speed, {"value": 5.0})  # k = 400 at 5 km/h: 30881 record rows of an 802-coordinate rail
    body = note["props"]["body"]
    assert (
        "too large" in body
        and "33482 time steps over 30881 record rows" in body
        and f"limit is {MAX_SOLVE_SECONDS:g} s" in body
    )
    client.set_value(k._impl.uuid, 150)
    assert wait_for(lambda: app.solved.values.n_harmonics == 150 and app.runner.wait_idle(0.1), WAIT_S)


# ---------------------------------------------------------------------------------- the share tunnel
def test_a_share_request_from_a_client_starts_nothing(app, client, monkeypatch):
    started = []
    monkeypatch.setattr(app.server, "request_share_url", lambda *a, **k: started.append("tunnel"))
    monkeypatch.setattr(app.server, "disconnect_share_url", lambda *a, **k: started.append("disconnect"))
    client.send("ShareUrlRequest")
    client.send("ShareUrlDisconnect")
    refuse(app, client, app.panel.gui_wheel, {"value": "x"})  # processed after the share requests
    assert not wait_for(lambda: started, 2.0), f"a client message reached the share tunnel: {started}"
    assert app.server._share_tunnel is None
    theme = client.wait_for(lambda m: m.get("type") == "ThemeConfigurationMessage", WAIT_S)
    assert theme is not None and theme["show_share_button"] is False


# ---------------------------------------------------------------------------------- the handshake
def test_a_foreign_origin_is_refused_at_the_handshake(app):
    port = app.server.get_port()
    for origin, host in (
        ("http://evil.example", "127.0.0.1"),
        ("null", "127.0.0.1"),
        (f"http://127.0.0.1:{port + 1}", "127.0.0.1"),
        (f"http://evil.example:{port}", "evil.example"),  # DNS rebinding: same origin as Host, a foreign host
    ):
        with pytest.raises(websockets.exceptions.InvalidStatus) as refused:
            WireClient(f"ws://{host}:{port}", headers={"Origin": origin}, via=("127.0.0.1", port))
        assert refused.value.response.status_code == 403, origin
    with pytest.raises(websockets.exceptions.InvalidStatus) as refused:  # two Origins: one of them is foreign
        WireClient(f"ws://127.0.0.1:{port}", headers=[("Origin", f"http://127.0.0.1:{port}"), ("Origin", "http://x")])
    assert refused.value.response.status_code == 403


def test_the_servers_own_origin_and_no_origin_connect(app):
    port = app.server.get_port()
    for host, headers in (
        ("127.0.0.1", {"Origin": f"http://127.0.0.1:{port}"}),
        ("localhost", {"Origin": f"http://localhost:{port}"}),  # a page opened at localhost
        ("127.0.0.1", {}),
    ):
        c = WireClient(f"ws://{host}:{port}", headers=headers, via=("127.0.0.1", port))
        try:
            assert c.wait_for(lambda m: m.get("type") == "ReplayDoneMessage", WAIT_S) is not None, headers
        finally:
            c.close()


# ---------------------------------------------------------------------------------- the page's own lines
def test_a_change_says_at_once_what_is_solved_and_marks_the_charts_stale(app, client):
    state, stale = app.gui_state._impl.uuid, app.gui_stale._impl.uuid
    start = len(client.messages)
    client.set_value(app.panel.gui_speed._impl.uuid, 72.0)
    assert wait_for(lambda: app.solved.values.speed_kmh == 72.0 and app.runner.wait_idle(0.1), WAIT_S)

    def updates():
        return [m for m in client.messages[start:] if m.get("type") == "GuiUpdateMessage"]

    def states():
        return [m["updates"]["_markdown"] for m in updates() if m["uuid"] == state and "_markdown" in m["updates"]]

    def solving_then_solved() -> bool:
        shown = states()
        solving = [i for i, s in enumerate(shown) if s.startswith("**solving:** 72 km/h, 1 mm flat on wheel 1")]
        return bool(solving) and any(s.startswith("Solved in") for s in shown[solving[0] :])

    assert wait_for(solving_then_solved, WAIT_S), states()
    updates = updates()
    stale_visible = [m["updates"]["visible"] for m in updates if m["uuid"] == stale and "visible" in m["updates"]]
    assert stale_visible[:1] == [True] and stale_visible[-1] is False
    summary = app.gui_summary_line._impl.uuid
    lines = [m["updates"]["_markdown"] for m in updates if m["uuid"] == summary and "_markdown" in m["updates"]]
    assert lines[0].startswith("*previous result, being replaced:*") and not lines[-1].startswith("*previous")
    changed_by = app.gui_changed_by.content
    assert changed_by.startswith("changed by viewer ") and changed_by.endswith(": speed 72 km/h"), changed_by


def test_reset_to_defaults_restores_every_control_and_resolves(app, client):
    client.set_value(app.panel.gui_speed._impl.uuid, 90.0)
    client.set_value(app.panel.gui_roughness._impl.uuid, "FRA class 4: good track")
    assert wait_for(lambda: app.solved.values.speed_kmh == 90.0 and app.solved.values.roughness == "fra4", WAIT_S)
    assert app.runner.wait_idle(WAIT_S)
    client.set_value(app.panel.gui_reset._impl.uuid, True)
    assert wait_for(lambda: app.panel.values() == app.panel._defaults and app.runner.wait_idle(0.1), WAIT_S)
    assert wait_for(lambda: app.solved.values == app.panel._defaults, WAIT_S)


# ---------------------------------------------------------------------------------- token (handshake only)
def _http_get(url: str, headers: dict | None = None):
    import urllib.error
    import urllib.request

    request = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=WAIT_S) as response:
            return response.status, dict(response.headers), response.read()
    except urllib.error.HTTPError as error:
        return error.code, dict(error.headers), error.read()


@pytest.fixture
def token_server():
    """A bare viser server with the explorer's access policy and a token (no solver needed)."""
    import viser

    from vti.explorer.security import install_access

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    access = install_access(server, Access(host="127.0.0.1", token="s3cret-token"))
    yield server, access
    server.stop()


def test_with_a_token_the_page_and_the_websocket_need_it(token_server):
    server, access = token_server
    base = f"http://127.0.0.1:{access.port}"
    assert _http_get(base + "/")[0] == 403
    assert _http_get(base + "/?token=wrong-token")[0] == 403
    status, headers, body = _http_get(base + "/?token=s3cret-token")
    assert status == 200 and b"<html" in body.lower()
    cookie = headers["Set-Cookie"]
    assert cookie.startswith(f"{access.cookie_name}=s3cret-token") and "HttpOnly" in cookie and "Strict" in cookie
    ws = f"ws://127.0.0.1:{access.port}"
    for url, headers in ((ws, {}), (ws + "/?token=nope", {}), (ws, {"Cookie": f"{access.cookie_name}=nope"})):
        with pytest.raises(websockets.exceptions.InvalidStatus) as refused:
            WireClient(url, headers=headers)
        assert refused.value.response.status_code == 403
    for url, headers in ((ws + "/?token=s3cret-token", {}), (ws, {"Cookie": f"{access.cookie_name}=s3cret-token"})):
        c = WireClient(url, headers=headers)
        assert c.wait_for(lambda m: m.get("type") == "ReplayDoneMessage", WAIT_S) is not None
        c.close()


def test_a_control_of_one_page_only_passes_the_same_gate(app, client):
    start = len(client.messages)
    client.set_value(app.gui_about._impl.uuid, True)  # opens the About modal on this page only
    close = client.wait_for(
        lambda m: m.get("type") == "GuiButtonMessage" and m["props"]["label"] == "Close", WAIT_S, start
    )
    assert close is not None, "the About modal did not open"
    start = len(client.messages)
    client.send("GuiUpdateMessage", uuid=close["uuid"], updates={"update_cb": []})
    note = client.wait_for(lambda m: m.get("type") == "NotificationShowMessage", WAIT_S, start)
    assert note is not None and note["props"]["title"] == "Close: change refused"
    client.set_value(close["uuid"], True)  # a real click still closes it
    assert client.wait_for(lambda m: m.get("type") == "GuiCloseModalMessage", WAIT_S, start) is not None


# ---------------------------------------------------------------------------------- every control type
@pytest.fixture(scope="module")
def controls():
    """A bare viser server behind the gate with one control of each type (no solver)."""
    import viser

    from vti.explorer.client_values import ClientValueGate

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    ClientValueGate(server.gui)
    gui = server.gui
    handles = {
        "checkbox": gui.add_checkbox("Playing", True),
        "text": gui.add_text("Note", "hi"),
        "rgb": gui.add_rgb("Colour", (10, 20, 30)),
        "vector": gui.add_vector3("Offset", (0.0, 0.0, 0.0), min=(-1.0, -1.0, -1.0), max=(1.0, 1.0, 1.0)),
        "range": gui.add_multi_slider("Window", min=0, max=10, step=1, initial_value=(2, 8)),
        "group": gui.add_button_group("View", ("Side", "Top")),
        "int_slider": gui.add_slider("Frames", min=0, max=100, step=5, initial_value=10),
        "progress": gui.add_progress_bar(50.0),
    }
    client = WireClient(f"ws://127.0.0.1:{server.get_port()}")
    assert wait_for(lambda: len(server.get_clients()) == 1, WAIT_S)
    yield handles, client
    client.close()
    server.stop()


@pytest.mark.parametrize(
    "name, bad, good",
    [
        ("checkbox", 1, False),
        ("checkbox", "false", False),
        ("text", "x" * 1001, "a short note"),
        ("text", 5, "five"),
        ("rgb", [300, 0, 0], [255, 0, 0]),
        ("rgb", [1.5, 0, 0], [1, 2, 3]),
        ("rgb", [1, 2], [4, 5, 6]),
        ("vector", [2.0, 0.0, 0.0], [0.5, 0.0, -0.5]),
        ("vector", [math.nan, 0.0, 0.0], [0.25, 0.0, 0.0]),
        ("range", [8, 2], [1, 9]),
        ("range", [0, 11], [0, 10]),
        ("range", [1.5, 9], [3, 7]),
        ("group", "Front", "Top"),
        ("int_slider", 7, 15),
        ("int_slider", 105, 100),
        ("progress", 10.0, None),
    ],
)
def test_every_control_type_accepts_only_its_own_kind_of_value(controls, name, bad, good):
    handles, client = controls
    handle = handles[name]
    before, start = handle.value, len(client.messages)
    client.set_value(handle._impl.uuid, bad)
    assert notified_after(client, start, "change refused") is not None, f"{name} accepted {bad!r}"
    assert handle.value == before
    if good is not None:
        client.set_value(handle._impl.uuid, good)
        expected = tuple(good) if isinstance(good, list) else good
        assert wait_for(lambda: handle.value == expected, WAIT_S), f"{name} refused the valid {good!r}"

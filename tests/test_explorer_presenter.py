"""Presenter control through real WebSockets: the presenter link changes the session, viewers watch."""

from __future__ import annotations

import os

import pytest
import websockets.exceptions
from servers import solved_app, wait_for
from viser_wire import WireClient

from vti.explorer.controls import ControlValues
from vti.explorer.presenter import VIEWER_REFUSAL, solving_line
from vti.explorer.security import Access

WAIT_S = float(os.environ.get("VTI_TEST_WAIT_S", "60"))  # an upper bound for every poll, not a speed check
SECRET = "presenter-secret"


@pytest.fixture(scope="module")
def app():
    with solved_app(access=Access(host="127.0.0.1", presenter_token=SECRET)) as running:
        yield running


@pytest.fixture(scope="module")
def pages(app):
    port = app.server.get_port()
    presenter = WireClient(f"ws://127.0.0.1:{port}/presenter/{SECRET}")
    viewer = WireClient(f"ws://127.0.0.1:{port}/")
    assert wait_for(lambda: len(app.server.get_clients()) == 2, WAIT_S)
    assert wait_for(lambda: any(app.presenter.is_presenter(i) for i in app.server.get_clients()), WAIT_S)
    yield presenter, viewer
    presenter.close()
    viewer.close()


def disabled_updates(page: WireClient, uuid: str) -> list:
    return [m for m in page.received("GuiUpdateMessage") if m["uuid"] == uuid and m["updates"].get("disabled")]


def test_the_solving_line_names_the_contact_models_being_solved():
    assert ", Hertz, k = 300" in solving_line(ControlValues())  # the default: Hertz, not "Models 1 and 2"
    assert ", Model 1 and Model 2, " in solving_line(ControlValues(model="both"))
    assert ", Hertz, Model 1 and Model 2, " in solving_line(ControlValues(model="all"))
    assert ", Model 2, " in solving_line(ControlValues(model="2"))


def test_a_viewer_cannot_change_the_session_and_is_told_why(app, pages):
    _, viewer = pages
    speed = app.panel.gui_speed
    value, generation, start = speed.value, app.runner.generation, len(viewer.messages)
    viewer.set_value(speed._impl.uuid, 72.0)
    note = viewer.wait_for(
        lambda m: m.get("type") == "NotificationShowMessage" and "change refused" in m["props"]["title"], WAIT_S, start
    )
    assert note is not None and note["props"]["body"] == VIEWER_REFUSAL
    assert speed.value == value and app.runner.generation == generation
    reset = app.panel.gui_reset
    viewer.set_value(reset._impl.uuid, True)
    assert viewer.wait_for(lambda m: "Reset to defaults" in repr(m.get("props", {}).get("title")), WAIT_S, start)


def test_viewers_see_the_shared_controls_disabled_and_the_presenter_does_not(app, pages):
    presenter, viewer = pages
    uuid = app.panel.gui_speed._impl.uuid
    assert wait_for(lambda: disabled_updates(viewer, uuid), WAIT_S)
    assert disabled_updates(presenter, uuid) == []
    assert app.panel.gui_speed._impl.props.disabled is False  # disabled on the viewer's page only


def test_a_viewer_still_moves_its_own_camera(app, pages):
    _, viewer = pages
    start = len(viewer.messages)
    viewer.set_value(app.gui_camera._impl.uuid, "Side")
    assert viewer.wait_for(lambda m: m.get("type") == "SetCameraPositionMessage", WAIT_S, start) is not None
    refused = [m for m in viewer.messages[start:] if "change refused" in repr(m.get("props", {}).get("title"))]
    assert refused == []


def test_the_presenter_changes_the_session_and_everyone_sees_who_changed_what(app, pages):
    presenter, viewer = pages
    start, generation = len(viewer.messages), app.runner.generation
    presenter.set_value(app.panel.gui_speed._impl.uuid, 72.0)
    assert wait_for(lambda: app.solved.values.speed_kmh == 72.0 and app.runner.wait_idle(0.1), WAIT_S)
    assert app.runner.generation > generation
    line = "changed by the presenter: speed 72 km/h"
    assert app.gui_changed_by.content == line
    assert viewer.wait_for(lambda m: line in repr(m.get("updates", {})), WAIT_S, start) is not None


def test_a_wrong_presenter_link_is_refused_at_the_handshake(app):
    with pytest.raises(websockets.exceptions.InvalidStatus) as refused:
        WireClient(f"ws://127.0.0.1:{app.server.get_port()}/presenter/not-the-secret")
    assert refused.value.response.status_code == 403

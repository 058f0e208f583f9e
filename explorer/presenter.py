"""Presenter control and the page's "who changed what / what is being solved" lines.

With a presenter token, the page opened at the presenter link is the only one that may change
the shared session; every other page watches: its shared controls are shown disabled, a change
it sends anyway is refused by the one value gate (`client_values.ClientValueGate`), and it keeps
its own camera and per-browser actions (camera presets, About, downloads: `open_to_all`).
Without a presenter token every page may change the session (the classroom default).
"""

from __future__ import annotations

import threading

import viser
from viser import _messages

from .client_values import ClientValueGate, label_of
from .controls import MODEL_LABELS, MODELS_OF_KEY, ControlValues
from .security import Access, connection_path
from .track_controls import track_words

RESEND_DISABLED_S = 2.0
VIEWER_REFUSAL = "only the presenter can change the session (this page watches; your camera is still yours)"


def solving_line(values: ControlValues) -> str:
    """What the page says at once after a change, before the solve finishes."""
    labels = [MODEL_LABELS[m] for m in MODELS_OF_KEY.get(values.model, ())] or [str(values.model)]
    model = labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1]
    flat = f"{values.flat_depth_mm:g} mm flat on wheel {values.flat_wheel}" if values.flat_depth_mm > 0 else "no flat"
    track = track_words(values)
    return (
        f"**solving:** {values.speed_kmh:g} km/h, {flat}, foundation ×{values.foundation_factor:g}, "
        f"{model}, k = {values.n_harmonics}, roughness {values.roughness}{', ' + track if track else ''}…"
    )


def change_text(handle) -> str:
    """A control and its value as a sentence fragment: "speed 72 km/h", "roughness fra4"."""
    name, _, unit = label_of(handle).partition(" [")
    value = handle.value
    shown = f"{value:g}" if isinstance(value, float) else str(value)
    unit = unit.rstrip("]")
    return f"{name.lower()} {shown}" + (f" {unit}" if unit and unit != "-" else "")


class PresenterControl:
    """Tracks the presenter pages of `server` and tells the gate who may change which control."""

    def __init__(
        self,
        server: viser.ViserServer,
        access: Access,
        gate: ClientValueGate,
        open_to_all: tuple,
        gui_changed_by: viser.GuiMarkdownHandle,
    ):
        self._server = server
        self._access = access
        self._open = {h._impl.uuid for h in open_to_all}
        self._gui_changed_by = gui_changed_by
        self._lock = threading.Lock()
        self._presenters: set[int] = set()
        self.enabled = access.presenter_token is not None
        if self.enabled:
            gate.set_permission(self.refusal)
            server.on_client_connect(self._connected)
            server.on_client_disconnect(self._disconnected)

    def is_presenter(self, client_id: int) -> bool:
        with self._lock:
            return client_id in self._presenters

    def refusal(self, client_id: int, handle) -> str | None:
        if handle._impl.uuid in self._open or self.is_presenter(client_id):
            return None
        return VIEWER_REFUSAL

    def report_change(self, event: viser.GuiEvent) -> None:
        """Show every page who changed which control to what."""
        who = "the presenter" if self.is_presenter(event.client_id) else f"viewer {event.client_id}"
        self._gui_changed_by.content = f"changed by {who}: {change_text(event.target)}"

    def _connected(self, client: viser.ClientHandle) -> None:
        if self._access.is_presenter_path(connection_path(self._server, client.client_id)):
            with self._lock:
                self._presenters.add(client.client_id)
            client.add_notification("Presenter", "This page controls the session.", auto_close_seconds=5.0)
            return
        # Shown disabled on this page only. viser calls this at the page's first camera report, when
        # it may still be building controls (an update for one it has not built yet is dropped), so
        # the same updates are sent again a little later.
        self._disable_shared_controls(client)
        client.add_notification("Watching", VIEWER_REFUSAL.capitalize() + ".", auto_close_seconds=8.0)
        timer = threading.Timer(RESEND_DISABLED_S, self._disable_shared_controls, args=(client,))
        timer.daemon = True
        timer.start()

    def _disconnected(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._presenters.discard(client.client_id)

    def _disable_shared_controls(self, client: viser.ClientHandle) -> None:
        if client.client_id not in self._server.get_clients():
            return  # gone before the resend
        for uuid, handle in tuple(self._server.gui._gui_input_handle_from_uuid.items()):
            if uuid not in self._open and not handle._impl.removed:
                client._websock_connection.queue_message(_messages.GuiUpdateMessage(uuid, {"disabled": True}))

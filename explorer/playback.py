"""Playback of a solved history: play/pause, time scrubber, speed (1 %–200 % of real time), loop.

One thread (started here) owns the animation: it swaps in new results, advances the clock and
computes each frame; the frame (scene, time slider, numbers, live chart, following cameras) is
then applied on viser's event loop by a `FramePump`, so nothing is pushed to viser from this
thread. GUI callbacks only set fields under `_lock` and return, so no slider waits for a frame.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import viser

from .cameras import CameraDirector, set_camera
from .frame_pump import FramePump
from .live_charts import ForceTrace, add_force_uplot, now_markdown
from .scene import PreparedResult, TrackScene

FPS = 30.0
# while a pass's first part plays and the rest is solved (explorer/preview.py): fewer frames, so that
# a browser rendering in software on the same cores leaves the solver more of them
PARTIAL_FPS = 6.0
PANEL_UPDATE_S = 0.1  # scrubber and numbers: 10 Hz
CHART_UPDATE_S = 0.4  # the live chart's cursor (a whole data set each time): 2.5 Hz, to keep the stream light


class Playback:
    """GUI playback controls plus the animation thread."""

    def __init__(
        self,
        server: viser.ViserServer,
        scene: TrackScene,
        cameras: CameraDirector,
        on_pause: Callable[[int], None] | None = None,
        exaggeration: float = 200.0,
        speed_percent: float = 25.0,
        playing: bool = True,
    ):
        self.server, self.scene, self.cameras = server, scene, cameras
        self._on_pause = on_pause or (lambda i: None)
        gui = server.gui
        self.gui_playing = gui.add_checkbox("Playing", playing, hint="Play or pause the animation.")
        self.gui_time = gui.add_slider(
            "Time [s]", min=0.0, max=1.0, step=0.001, initial_value=0.0, hint="Scrub through the run (pauses playback)."
        )
        self.gui_speed = gui.add_slider(
            "Playback speed [%]",
            min=1.0,
            max=200.0,
            step=1.0,
            initial_value=speed_percent,
            hint="100 % is real time; 1 % is a hundred times slower.",
        )
        self.gui_loop = gui.add_checkbox("Loop", True)
        self.gui_peak = gui.add_button(
            "Jump to peak force", icon=viser.Icon.ARROW_BAR_TO_UP, hint="Pause at the largest contact force of the run."
        )
        self.gui_next_impact = gui.add_button(
            "Next impact",
            icon=viser.Icon.PLAYER_TRACK_NEXT,
            hint="Pause at the next impact: a contact force at least 10 % above the static wheel load.",
        )
        self.gui_exaggeration = gui.add_slider(
            "Exaggeration ×",
            min=1.0,
            max=1000.0,
            step=1.0,
            initial_value=exaggeration,
            hint="Every vertical displacement is drawn multiplied by this.",
        )
        self.gui_strip = gui.add_checkbox(
            "Force strip",
            False,
            hint="Colour a strip beside the track by the force each sleeper's ballast block puts on the subgrade.",
        )
        self.gui_strip_legend = gui.add_markdown("", visible=False)
        self.gui_now = gui.add_markdown("")
        self._lock = threading.Lock()
        self._playing, self._speed, self._loop = playing, speed_percent / 100, True
        self._exaggeration = exaggeration
        self._t_anim, self._dirty = 0.0, False
        self._prepared: PreparedResult | None = None
        self._pending: PreparedResult | None = None
        self._pending_keeps_time = False
        self._pending_partial = False
        self._partial = False  # the result playing is the first part of a pass still being solved
        self._held = False
        self._exporting = False
        self._strip = False
        self._ghost = True  # draw the previous run's rail (when the result carries one)
        self._trace: ForceTrace | None = None
        self._stopped = threading.Event()
        self.frames_drawn = 0
        self.first_result_time: float | None = None
        self.gui_uplot = None
        self.gui_uplot_folder = None  # where the app keeps the live uPlot (see add_force_uplot)
        self.pump = FramePump(server, self._apply_frame)
        self._panel_sent_at = self._chart_sent_at = -1e9
        self._flat_key = None
        self._wire_callbacks()
        self._thread = threading.Thread(target=self._loop_forever, name="explorer-playback", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ public API (any thread)
    def set_result(self, prepared: PreparedResult, keep_time: bool = False, partial: bool = False) -> None:
        """Show a new result at the next frame: from its start, or (`keep_time`) at the current time.
        A `partial` one (a pass's first part, explorer/preview.py) waits at its end for the rest
        instead of looping or stopping."""
        with self._lock:
            self._pending, self._pending_keeps_time, self._pending_partial = prepared, keep_time, partial

    @property
    def prepared(self) -> PreparedResult | None:
        with self._lock:
            return self._prepared

    def frame_index(self) -> int:
        with self._lock:
            return self._index_locked()

    def set_playing(self, playing: bool) -> None:
        with self._lock:
            self._playing, self._dirty = playing, True
        self.gui_playing.value = playing

    def set_ghost(self, on: bool) -> None:
        """Draw the previous run's rail beside the rail (the 3D side of "Show previous run (ghost)")."""
        with self._lock:
            self._ghost, self._dirty = bool(on), True

    def hold(self, on: bool) -> None:
        """Freeze the animation (no frames) while a solve runs: on a 2-core machine the solver, the
        frame stream and the browser's rendering of it compete for the same cores."""
        with self._lock:
            self._held = on

    def render_pass(self, client, n_frames: int = 30, width: int = 640, height: int = 360) -> list:
        """Pictures of the whole pass from `client`'s view, riding along with the car: the animation
        steps through `n_frames` frames (every browser sees them), the client renders each, then its
        camera and the playback resume."""
        from .exports import replay_frame_indices

        prepared = self.prepared
        if prepared is None:
            return []
        t_s = prepared.result.t_s
        with self._lock:
            self._exporting, exaggeration = True, self._exaggeration
        pictures = []
        position, look_at = np.array(client.camera.position), np.array(client.camera.look_at)
        x_now = self.scene.car_x(prepared, self.frame_index())
        try:
            for i in replay_frame_indices(t_s, n_frames):
                state = self.scene.frame_state(prepared, int(i), exaggeration, f"t = {t_s[i]:.3f} s")
                shift = np.array([self.scene.car_x(prepared, int(i)) - x_now, 0.0, 0.0])  # the camera rides along
                self.pump.run(lambda shift=shift: set_camera(client, position + shift, look_at + shift))
                self.pump.show((prepared, state, True))
                client.flush()
                time.sleep(0.15)  # the frame travels in the shared stream, the render request in the client's
                pictures.append(client.get_render(height, width, transport_format="jpeg", timeout=20.0))
        finally:
            self.pump.run(lambda: set_camera(client, position, look_at))
            with self._lock:
                self._exporting, self._dirty = False, True
        return pictures

    def stop(self) -> None:
        self._stopped.set()
        self._thread.join(timeout=2.0)
        self.pump.close()

    @property
    def exaggeration(self) -> float:
        with self._lock:
            return self._exaggeration

    def jump_to(self, index: int) -> None:
        """Pause the animation at time index `index` of the current result."""
        with self._lock:
            if self._prepared is None:
                return
            t = self._prepared.result.t_s
            index = int(np.clip(index, 0, len(t) - 1))
            self._t_anim, self._playing, self._dirty = float(t[index]), False, True
        self.gui_playing.value = False
        self._on_pause(index)

    def _jump_to_peak(self) -> None:
        prepared = self.prepared
        if prepared is not None:
            self.jump_to(int(np.argmax(prepared.result.contact_force_N.max(axis=1))))

    def _jump_to_next_impact(self) -> None:
        prepared = self.prepared
        if prepared is None:
            return
        impacts = prepared.result.impact_indices()
        if impacts.size:
            later = impacts[impacts > self.frame_index()]
            self.jump_to(int(later[0] if later.size else impacts[0]))  # after the last one: back to the first

    # ------------------------------------------------------------------ callbacks
    def _wire_callbacks(self) -> None:
        self.gui_peak.on_click(lambda _event: self._jump_to_peak())
        self.gui_next_impact.on_click(lambda _event: self._jump_to_next_impact())

        @self.gui_playing.on_update
        def _(event) -> None:
            if event.client is None:
                return
            with self._lock:
                self._playing, self._dirty = bool(self.gui_playing.value), True
                index = self._index_locked()
            if not self.gui_playing.value:
                self._on_pause(index)

        @self.gui_time.on_update
        def _(event) -> None:
            if event.client is None:  # our own per-frame write
                return
            with self._lock:
                self._t_anim, self._playing, self._dirty = float(self.gui_time.value), False, True
                index = self._index_locked()
            self.gui_playing.value = False
            self._on_pause(index)

        @self.gui_speed.on_update
        def _(_event) -> None:
            with self._lock:
                self._speed = float(self.gui_speed.value) / 100

        @self.gui_loop.on_update
        def _(_event) -> None:
            with self._lock:
                self._loop = bool(self.gui_loop.value)

        @self.gui_strip.on_update
        def _(_event) -> None:
            with self._lock:
                self._strip, self._dirty = bool(self.gui_strip.value), True

        @self.gui_exaggeration.on_update
        def _(_event) -> None:
            with self._lock:
                self._exaggeration, self._dirty = float(self.gui_exaggeration.value), True

    # ------------------------------------------------------------------ the thread
    def _index_locked(self) -> int:
        if self._prepared is None:
            return 0
        t = self._prepared.result.t_s
        return int(np.clip(np.searchsorted(t, self._t_anim), 0, len(t) - 1))

    def _loop_forever(self) -> None:
        next_tick = time.monotonic()
        while not self._stopped.is_set():
            with self._lock:
                period = 1.0 / (PARTIAL_FPS if self._partial else FPS)
            try:
                self._tick(period)
            except Exception:  # noqa: BLE001 - a bad frame must not stop the animation thread
                import traceback

                traceback.print_exc()
            next_tick += period
            delay = next_tick - time.monotonic()
            if delay < -0.5:  # fell far behind (e.g. a long job): do not try to catch up
                next_tick, delay = time.monotonic(), 0.0
            self._stopped.wait(max(delay, 0.0))

    def _tick(self, period: float) -> None:
        new = None
        with self._lock:
            if self._pending is not None:
                new, self._pending = self._pending, None
                t_new_end = float(new.result.t_s[-1])
                t_start = min(self._t_anim, t_new_end) if self._pending_keeps_time else 0.0
                self._prepared, self._t_anim, self._dirty = new, t_start, True
                self._partial = self._pending_partial
            prepared = self._prepared
            if prepared is None or self._exporting or (self._held and new is None):
                return
            t_end = float(prepared.result.t_s[-1])
            finished = False
            if self._playing:
                self._t_anim += period * self._speed
                if self._t_anim > t_end:
                    if self._partial:  # the rest of the pass is being solved: wait at the end for it
                        self._t_anim = t_end
                    elif self._loop:
                        self._t_anim = 0.0
                    else:
                        self._t_anim, self._playing, finished = t_end, False, True
            elif not self._dirty:
                return
            self._dirty = False
            index, exaggeration, playing = self._index_locked(), self._exaggeration, self._playing
            strip, ghost = self._strip, self._ghost
        if new is not None:
            self.pump.run(lambda: self._adopt(new, t_end))
        if self._flat_key != (id(prepared), exaggeration):
            self._flat_key = (id(prepared), exaggeration)
            self.pump.run(lambda: self.scene.show_flat(prepared, exaggeration))
        start = time.perf_counter()
        # the time goes into the 3D label only when paused: label text reaches the picture through the
        # browser's slower interface path, so while playing it would trail the panel clock
        t_label = "" if playing else f"t = {prepared.result.t_s[index]:.3f} s"
        state = self.scene.frame_state(prepared, index, exaggeration, t_label, strip=strip, ghost=ghost)
        _keep(self.scene.frame_ms, 1000 * (time.perf_counter() - start))
        self.frames_drawn += 1
        self.pump.submit((prepared, state, new is not None or finished or not playing))
        if finished:
            self.pump.run(lambda: self._finish(index))

    def _finish(self, index: int) -> None:
        self.gui_playing.value = False
        self._on_pause(index)

    def _apply_frame(self, frame) -> None:
        """On viser's event loop: the scene, the panel numbers and the following cameras of one frame."""
        prepared, state, everything = frame
        start = time.perf_counter()
        # decided here, not when the frame was made: a frame replaced before it was sent must not
        # take the panel's turn with it (the panel would then lag behind the picture)
        with self._lock:
            partial = self._partial
        slow = everything or start - self._panel_sent_at >= PANEL_UPDATE_S
        # a pass's first part moves the live chart's cursor only when it arrives and when it ends
        chart = everything or (not partial and start - self._chart_sent_at >= CHART_UPDATE_S)
        self._panel_sent_at = start if slow else self._panel_sent_at
        self._chart_sent_at = start if chart else self._chart_sent_at
        with self.server.atomic():
            self.scene.apply(state)
            legend = strip_legend_markdown(prepared.subgrade_max_N) if state.strip_colors is not None else ""
            if self.gui_strip_legend.content != legend:
                self.gui_strip_legend.content, self.gui_strip_legend.visible = legend, bool(legend)
            if slow:
                self.gui_time.value = round(float(prepared.result.t_s[state.index]), 3)
                self.gui_now.content = now_markdown(prepared.result, state.index)
            if chart and self.gui_uplot is not None and self._trace is not None:
                self.gui_uplot.data = self._trace.data(float(prepared.result.t_s[state.index]))
            x_car = self.scene.car_x(prepared, state.index)
            self.cameras.update_followers(x_car, float(prepared.result.x_wheels_m[state.index, 0]))
        _keep(self.scene.apply_ms, 1000 * (time.perf_counter() - start))

    def _adopt(self, prepared: PreparedResult, t_end: float) -> None:
        """On viser's event loop: a new result's nodes, scrubber range and live chart."""
        self.scene.set_result(prepared, self.exaggeration)
        self._trace = ForceTrace(prepared.result.t_s, prepared.result.contact_force_N)
        self.gui_time.max = t_end
        if self.gui_uplot_folder is not None:
            old = self.gui_uplot
            with self.gui_uplot_folder:
                self.gui_uplot = add_force_uplot(self.server.gui, self._trace)
            if old is not None:
                old.remove()
        if self.first_result_time is None:
            self.first_result_time = time.monotonic()


def _keep(samples: list, value: float, n: int = 300) -> None:
    """Append a timing sample, keeping the last `n` (memory stays flat)."""
    samples.append(value)
    del samples[:-n]


def strip_legend_markdown(top_N: float) -> str:
    """Ticks of the force strip's scale (the same viridis as `scene.strip_colors`)."""
    ticks = " · ".join(f"{v / 1e3:.0f}" for v in np.linspace(0.0, top_N, 5))
    return f"Strip colour = force into the subgrade under each sleeper [kN], purple → yellow: {ticks}"

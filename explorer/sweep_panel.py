"""The Sweep tab: contact force against speed for the settings on show, filling in after each solve.

The app calls `start(label, result)` once a solve's result is on screen, `cancel()` as soon as a change
arrives, and `stop()` at the end. The worker (`speed_sweep.SpeedSweep`) builds each figure in its own
thread (`vti.speed_sweep_charts`); a `FramePump` applies it on viser's event loop, the newest first.
"""

from __future__ import annotations

import threading
import time

import plotly.graph_objects as go
import viser

from vti import charts
from vti.model.speed_sweep import TRAVEL_M
from vti.speed_sweep_charts import speed_sweep_figure

from .frame_pump import FramePump
from .speed_sweep import SpeedSweep, SweepView

START_DELAY_S = 1.0  # quiet after a solve before the sweep starts (SpeedSweep.start_delay_s)
REDRAW_INTERVAL_S = 1.0  # at most one redraw of the chart per interval while the sweep runs
INTRO = (
    "Peak and minimum contact force against speed for the settings on the Run tab: the first model "
    "solved, on the track's own package (not the comparison one). Each speed runs only the first "
    f"{TRAVEL_M:g} m of "
    "travel, the flat's first impacts, so a soft spot further along is not reached. Computed in the "
    "background after each solve, one speed after the other; a new change stops it. Look for the rise "
    "with speed, the speed from which a wheel leaves the rail (×), and any maximum at low speed."
)


class SweepPanel:
    """The tab's chart and notes (`gui_` handles), fed by one `SpeedSweep` worker."""

    def __init__(self, server: viser.ViserServer, gui: viser.GuiApi, **sweep_options):
        self.server = server
        gui.add_markdown(INTRO)
        self.gui_plot = gui.add_plotly(go.Figure(), aspect=1.05)
        self.gui_note = gui.add_markdown("")
        self.pump = FramePump(server, self._apply)
        self._drawn_at = -1e9
        self._waiting: SweepView | None = None  # the newest view not drawn yet
        self._timer: threading.Timer | None = None
        self._redraw_lock = threading.Lock()
        self.sweep = SpeedSweep(self._show, **{"start_delay_s": START_DELAY_S, **sweep_options})

    def start(self, label: str, result) -> int:
        """Sweep the scenario of `result` (a solved `Result`, labelled by its model)."""
        static = float(result.static_contact_force_N.max())
        return self.sweep.request(result.scenario, label, static)

    def cancel(self) -> None:
        self.sweep.cancel()

    def stop(self) -> None:
        self.sweep.stop()
        with self._redraw_lock:
            if self._timer is not None:
                self._timer.cancel()
            self._timer = self._waiting = None
        self.pump.close()

    def _show(self, view: SweepView) -> None:
        """The sweep thread: build the figure, hand it to the event loop. While the sweep runs the chart
        is redrawn at most every REDRAW_INTERVAL_S (each redraw is a plotly re-render in every browser,
        on the cores the next solve needs): a view that comes sooner waits for the interval's end, and
        only the newest waiting one is drawn then. Its end and a cancel are drawn at once."""
        with self._redraw_lock:
            self._waiting = view
            wait_s = REDRAW_INTERVAL_S - (time.monotonic() - self._drawn_at)
            if view.state == "computing" and view.points and wait_s > 0:
                if self._timer is None:
                    self._timer = threading.Timer(wait_s, self._draw_waiting)
                    self._timer.daemon = True
                    self._timer.start()
                return
        self._draw_waiting()

    def _draw_waiting(self) -> None:
        with self._redraw_lock:
            view, self._waiting, self._timer = self._waiting, None, None
            if view is None:
                return
            self._drawn_at = time.monotonic()
            figure = speed_sweep_figure(view.points, view.speeds_kmh, view.subtitle(), view.static_contact_force_N)
            figure = charts.compact_layout(figure).update_layout(margin=dict(t=84))  # room for the two-line subtitle
            self.pump.submit((figure, view.note()))

    def _apply(self, item) -> None:
        """viser's event loop: the figure and its note together."""
        figure, note = item
        with self.server.atomic():
            self.gui_plot.figure = figure
            self.gui_note.content = note

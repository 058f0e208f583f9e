"""The explorer app: one viser server, one shared scenario, one solve worker, one playback thread.

Shared, classroom-style state (a deliberate choice): the GUI and the 3D scene live on
`server.gui` / `server.scene`, so every open browser sees the same scenario, the same
animation and the same charts, and one person's slider change re-solves for everyone (the
teacher drives, the class watches; a student who joins late sees the current state; with a
presenter token only the presenter's page may change it, see `presenter`). Why not
per-client: on a 2-core box each client would need its own solve (0.3–1 s of CPU) and its own
30 fps scene stream; a shared one costs the same for 1 or 30 browsers and cannot diverge.
What stays per browser: the camera (presets, follow-cam), the About modal and downloads,
which go to the browser that clicked. Concurrency: callbacks from viser's thread pool only
record requests; the solve worker (`runner.LatestRunner`) owns solving, the playback thread
owns the scene (`playback.Playback`), the Sweep tab's worker (`speed_sweep.SpeedSweep`) runs after
each solve and stops at the next change, and `_lock` guards the current solved state.
Trust: the browser is untrusted. Who may connect is `security`; every value a page sends passes
`client_values.ClientValueGate` (its control's options or range, then the cost limit of
`cost_limit`) before viser applies it or any callback here runs.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, replace
from typing import NoReturn

import numpy as np
import plotly.graph_objects as go
import viser

from vti import charts, ground_charts
from vti.model import DivergenceError, ParameterError, bands, ground, simulate, static_solution
from vti.report import scenario_report_html

from .about import ABOUT_MARKDOWN, BASIS_MARKDOWN
from .cameras import PRESETS, CameraDirector, camera_pose
from .client_values import ClientValueGate
from .controls import ControlPanel, ControlValues, scenario_from_controls, scenarios_from_controls, versus_scenario
from .cost_limit import check_solve, solve_refusal
from .exports import caption_lines, csv_bytes, gif_bytes, npz_bytes, png_bytes, replay_html
from .frames import GhostRail
from .ghost import ghost_copy, ghost_label
from .heap import release_freed_memory
from .legend import track_legend_image
from .live_charts import add_force_uplot, status_line
from .playback import Playback
from .presenter import PresenterControl, solving_line
from .preview import PREVIEW_REPORTS, FirstPart, previews
from .runner import LatestRunner, Status
from .scenarios import named_scenarios
from .scene import PreparedResult, TrackScene
from .scene_geometry import color_bar_image, color_legend_markdown
from .security import Access, install_access
from .sweep_panel import SweepPanel

OWN_SETTINGS = "your own settings"
CHART_POINTS = 2000  # samples per run in a time-history chart (peaks kept): a panel is ~800 px wide
ANIMATE_CHOICES = ("Hertz", "Model 1", "Model 2")  # the keys of `scenarios_from_controls`


@dataclass
class Solved:
    """One finished request: its controls, a Result per model, the animated one prepared."""

    values: ControlValues
    results: dict
    prepared: PreparedResult
    seconds: float
    versus: object = None  # the first model on the comparison package (Result), or None
    previous: PreviousRun | None = None  # the run shown while this one was solved: its ghost
    previewed: bool = False  # its first part played while the rest was solved (`preview`)


@dataclass(frozen=True)
class PreviousRun:
    """The run shown before the current one, kept for its ghost: its controls and its animated Result."""

    values: ControlValues
    label: str  # the model it animated ("Hertz", "Model 1", …)
    result: object


class ExplorerApp:
    """Builds the page on `server` and starts the worker threads; `stop()` ends them."""

    def __init__(
        self,
        server: viser.ViserServer,
        initial: ControlValues = ControlValues(),
        playing: bool = True,
        access: Access | None = None,
        sweep_options: dict | None = None,
    ):
        """`sweep_options` go to the Sweep tab's worker (`speed_sweep.SpeedSweep`: speeds, travel, compute)."""
        self.server = server
        # Before anything is shown: only this server's origin (and token) connects, no share tunnel,
        # and every value a browser sends passes one gate (see `security`, `client_values`).
        self.access = install_access(server, access or Access(host=server._websock_server._host))
        self.gate = ClientValueGate(server.gui)
        server.on_client_connect(lambda client: ClientValueGate(client.gui))
        self._lock = threading.Lock()
        self._solved: Solved | None = None
        self._preview: PreparedResult | None = None  # a first part playing in place of `_solved` (`preview`)
        self._chart_lock = threading.Lock()  # the force and rail-shape charts are written from three threads
        self._static_cache: dict = {}
        self._basis_key = None
        server.gui.configure_theme(control_width="large", show_share_button=False, brand_color=(38, 92, 160))
        server.gui.main_panel.dock_right()  # the panel must not cover the 3D view
        scenario = scenario_from_controls(initial)
        self.cameras = CameraDirector(server)
        self.scene = TrackScene(server, scenario)
        x_car = scenario.run.start_position_m
        position, look_at = camera_pose("Front bogie", x_car, x_car + scenario.vehicle.wheel_offsets_m[0])
        server.initial_camera.position, server.initial_camera.look_at = tuple(position), tuple(look_at)
        server.initial_camera.up = (0.0, 0.0, 1.0)
        gui = server.gui
        gui.add_markdown("**Freight wagon on a ballasted track** — wheel-flat impacts, rail and sleeper vibration")
        self.gui_state = gui.add_markdown("Computing the default scenario… (the first solve compiles the solver)")
        self.gui_changed_by = gui.add_markdown("")
        self.gui_progress = gui.add_progress_bar(100.0, animated=True, visible=True)
        self.gui_summary_line = gui.add_markdown("")
        gui_uplot_folder = gui.add_folder("Contact force, following the animation")
        with gui_uplot_folder:
            gui_force_uplot = add_force_uplot(gui)
        tabs = gui.add_tab_group()
        with tabs.add_tab("Run", viser.Icon.ADJUSTMENTS):
            self.gui_scenario = gui.add_dropdown(
                "Named scenario",
                (OWN_SETTINGS, *named_scenarios()),
                hint="Ready-made cases for a lesson (assets/scenarios/); choosing one sets the controls below.",
            )
            self.gui_scenario_text = gui.add_markdown("")
            self.panel = ControlPanel(gui, initial)
        with tabs.add_tab("View", viser.Icon.PLAYER_PLAY):
            self.playback = Playback(
                server, self.scene, self.cameras, on_pause=self._request_rail_shape, playing=playing
            )
            self.playback.gui_uplot, self.playback.gui_uplot_folder = gui_force_uplot, gui_uplot_folder
            self.gui_camera = gui.add_button_group("Camera", PRESETS)
            self.gui_reset_camera = gui.add_button("Reset camera", icon=viser.Icon.REFRESH)
            self.gui_animate = gui.add_dropdown(
                "Animate",
                ANIMATE_CHOICES,
                visible=False,
                hint="Which solved model the 3D scene plays (when several are solved).",
            )
            gui.add_image(color_bar_image(), label="Colours", format="png")
            gui.add_image(track_legend_image()[..., :3].copy(), label="Track", format="png")
            self.gui_legend = gui.add_markdown("")
        with tabs.add_tab("Charts", viser.Icon.CHART_LINE):
            self.gui_ghost = gui.add_checkbox(
                "Show previous run (ghost)",
                True,
                hint="Keep the run before this one to compare: grey and dashed in the force and rail-shape charts, "
                "a faint bar beside the near rail in the 3D scene.",
            )
            self.gui_stale = gui.add_markdown("", visible=False)
            self.gui_summary = gui.add_markdown("")
            self.gui_force_plot = gui.add_plotly(go.Figure(), aspect=1.05)
            self.gui_rail_plot = gui.add_plotly(go.Figure(), aspect=1.05)
            self.gui_shape_plot = gui.add_plotly(go.Figure(), aspect=1.05)
            self.gui_rotation_plot = gui.add_plotly(go.Figure(), aspect=1.05)
        with tabs.add_tab("Sweep", viser.Icon.CHART_DOTS):
            self.sweep_panel = SweepPanel(server, gui, **(sweep_options or {}))
        with tabs.add_tab("Ground", viser.Icon.WAVE_SINE):
            self.gui_ground_text = gui.add_markdown("")
            self.gui_ground_plot = gui.add_plotly(go.Figure(), aspect=1.05)
            self.gui_loss_plot = gui.add_plotly(go.Figure(), aspect=1.05, visible=False)
        with tabs.add_tab("Learn & share", viser.Icon.SCHOOL):
            self.gui_about = gui.add_button("About the model", icon=viser.Icon.INFO_CIRCLE)
            gui.add_markdown(BASIS_MARKDOWN)
            self.gui_basis_plot = gui.add_plotly(go.Figure(), aspect=1.05)
            self.gui_download_npz = gui.add_button("Download result (.npz)", icon=viser.Icon.DOWNLOAD)
            self.gui_download_csv = gui.add_button("Download result (CSV)", icon=viser.Icon.DOWNLOAD)
            self.gui_download_report = gui.add_button("Download report (HTML)", icon=viser.Icon.TABLE)
            self.gui_download_replay = gui.add_button("Export 3D replay (HTML)", icon=viser.Icon.VIDEO)
            self.gui_download_png = gui.add_button("Picture of this view (PNG)", icon=viser.Icon.PHOTO)
            self.gui_download_gif = gui.add_button("Animation of the pass (GIF)", icon=viser.Icon.MOVIE)
        self._wire_callbacks()
        expected = (ParameterError, DivergenceError)
        self.runner = LatestRunner(
            self._solve, self._publish, self._show_status, debounce_s=0.15, expected_errors=expected
        )
        self.shape_runner = LatestRunner(
            self._rail_shape_figure, self._show_rail_shape, debounce_s=0.15, name="rail-shape"
        )
        self.animate_runner = LatestRunner(self._prepare_animated, self._show_animated, debounce_s=0.0, name="animate")
        self.gui_animate.on_update(lambda _: self.animate_runner.request(self.gui_animate.value))
        self.panel.on_change(lambda: self._request_solve(self.panel.values()))
        for handle in self.panel.inputs:  # the cost limit, per change, before the value is applied
            self.gate.add_check(handle, lambda h, v: solve_refusal(self.panel.values((h, v))))
        open_to_all = (self.gui_camera, self.gui_reset_camera, self.gui_about, *self._download_buttons)
        self.presenter = PresenterControl(server, self.access, self.gate, open_to_all, self.gui_changed_by)
        self.panel.on_user_change(self.presenter.report_change)
        self.panel.on_user_change(self._own_settings)
        self.gui_scenario.on_update(self._scenario_chosen)
        self.gui_ghost.on_update(lambda _: self._show_ghost_choice())
        self._request_solve(initial)  # the default scenario; also warms up the numba kernels

    def _request_solve(self, values: ControlValues) -> None:
        """Say at once what is being solved and mark the shown result stale until the new one arrives.
        The animation stops here, not when the solve starts: a browser that cannot keep up with the
        frames (software rendering) works through those already sent for about half a second, and
        the debounce gives it that time before the solve needs the cores."""
        self.playback.hold(True)
        self.gui_state.content = solving_line(values)
        self.gui_stale.content = "*These charts show the previous result; the new one is being solved.*"
        self.sweep_panel.cancel()  # the sweep never competes with a solve
        solved = self.solved
        self.gui_stale.visible = solved is not None
        if solved is not None:
            self.gui_summary_line.content = f"*previous result, being replaced:* {status_line(solved.results)}"
        self.runner.request(values)

    # ------------------------------------------------------------------ named scenarios
    def _scenario_chosen(self, event: viser.GuiEvent) -> None:
        chosen = named_scenarios().get(self.gui_scenario.value)
        self.gui_scenario_text.content = "" if chosen is None else f"**{chosen.title}.** {chosen.explanation}"
        if chosen is not None and event.client is not None:
            self.panel.set_values(chosen.values)

    def _own_settings(self, _event) -> None:
        """A control changed by hand: the page no longer shows a named scenario."""
        if self.gui_scenario.value != OWN_SETTINGS:
            self.gui_scenario.value = OWN_SETTINGS

    # ------------------------------------------------------------------ solving (worker thread)
    def _simulate(self, scenario, rows_so_far=None):
        """One run of a solve, stopped at its next progress report once a newer change has arrived (a
        few reports only: each is a return from the compiled loop, which must then win the GIL back).
        `rows_so_far`: see `preview`."""
        reports = 10 if rows_so_far is None else PREVIEW_REPORTS
        return simulate(scenario, progress=lambda done, total: self.runner.stop_if_superseded(),
                        progress_reports=reports, rows_so_far=rows_so_far)  # fmt: skip

    def _solve(self, values: ControlValues) -> Solved:
        costs = check_solve(values)  # also covers changes made on the server (a preset's k)
        start = time.perf_counter()
        scenarios = scenarios_from_controls(values)
        label = self.gui_animate.value if self.gui_animate.value in scenarios else next(iter(scenarios))
        shown = self.solved  # the run on screen now becomes this one's ghost, in the charts and the scene
        previous = None
        if shown is not None:
            previous = PreviousRun(shown.values, shown.prepared.label, ghost_copy(shown.prepared.result))
        ghost = GhostRail.build(previous.result, self.scene.mesh) if previous is not None else None
        first_part = FirstPart(lambda rows: self._play_first_part(values, rows, label, ghost))
        long_request = previews(sum(c.seconds for c in costs))
        results = {}
        for name, s in scenarios.items():
            results[name] = self._simulate(s, first_part if name == label and long_request else None)
        versus = versus_scenario(values)
        versus_result = self._simulate(versus) if versus is not None else None
        prepared = PreparedResult.build(results[label], label, self.scene.mesh)
        prepared.ghost = ghost
        return Solved(values, results, prepared, time.perf_counter() - start, versus_result, previous, first_part.shown)

    def _play_first_part(self, values: ControlValues, rows, label: str, ghost) -> None:
        """Play the rows of the pass solved so far while the solver goes on (solve worker; `preview`)."""
        prepared = PreparedResult.build(rows, label, self.scene.mesh)
        prepared.ghost = ghost
        self.runner.stop_if_superseded()
        with self._lock:
            self._preview = prepared
            self.playback.set_result(prepared, partial=True)
        self.playback.hold(False)
        self.gui_state.content = solving_line(values) + f" Playing its first {rows.t_s[-1]:.2g} s meanwhile."

    def _publish(self, values: ControlValues, solved: Solved) -> None:
        """Hand the result to playback first (it plays at the next frame), then refresh the charts."""
        with self._lock:  # playback and `_solved` change together (see `_show_animated`)
            self.playback.set_result(solved.prepared, keep_time=solved.previewed)  # on from the preview's time
            self._solved, self._preview = solved, None
            self._static_cache.clear()
        self.playback.hold(False)  # the new result plays now, while the charts below are rebuilt
        self.gui_animate.visible = len(solved.results) > 1
        if solved.prepared.label != self.gui_animate.value and self.gui_animate.value in solved.results:
            self.animate_runner.request(self.gui_animate.value)  # changed during the solve
        self.gui_summary_line.content = status_line(solved.results)
        self.gui_legend.content = _legend_markdown(solved.prepared)
        self._refresh_charts(solved)
        self._request_rail_shape(0)
        release_freed_memory()  # the replaced result's arrays (see `heap`)

    def _prepare_animated(self, label: str):
        """The chosen model's PreparedResult (animate-worker thread); None if nothing changes."""
        with self._lock:
            solved = self._solved
        if solved is None or label not in solved.results or solved.prepared.label == label:
            return None
        prepared = PreparedResult.build(solved.results[label], label, self.scene.mesh)
        prepared.ghost = solved.prepared.ghost
        return solved, prepared

    def _show_animated(self, _label: str, built) -> None:
        if built is None:
            return
        solved, prepared = built
        with self._lock:
            if self._solved is not solved:  # a newer solve was published meanwhile
                return
            self._solved = replace(solved, prepared=prepared)
            self.playback.set_result(prepared, keep_time=True)
        self.gui_legend.content = _legend_markdown(prepared)
        self._request_rail_shape(self.playback.frame_index())

    def _refresh_charts(self, solved: Solved) -> None:
        results = solved.results
        self._show_force_chart()
        builders = (
            (self.gui_rail_plot, lambda: charts.rail_under_wheels_figure(results, max_points=CHART_POINTS)),
            (self.gui_rotation_plot, lambda: charts.bogie_rotation_figure(results, max_points=CHART_POINTS)),
        )
        for handle, build in builders:  # a failure here reaches the page via the runner's status
            handle.figure = _panel_layout(build())
        self.gui_summary.content = charts.summary_markdown(results)
        self._refresh_ground(solved)
        rail = solved.prepared.result.scenario.rail
        if self._basis_key != rail:
            self.gui_basis_plot.figure = _panel_layout(charts.basis_functions_figure(rail, n_show=6))
            self._basis_key = rail

    # ------------------------------------------------------------------ the previous run's ghost
    def ghost(self) -> tuple[str, object] | None:
        """(label, Result) of the previous run for the charts, or None (first solve, or the box unticked)."""
        solved = self.solved
        previous = None if solved is None else solved.previous
        if previous is None or not self.gui_ghost.value:
            return None
        return ghost_label(previous.values, previous.label, solved.values), previous.result

    def _show_force_chart(self) -> None:
        """The contact-force chart of the current result, with the ghost if it is asked for."""
        with self._chart_lock:  # built from the newest state, so the last writer is never stale
            solved = self.solved
            if solved is not None:
                figure = charts.contact_force_figure(solved.results, ghost=self.ghost(), max_points=CHART_POINTS)
                self.gui_force_plot.figure = _panel_layout(figure)

    def _show_ghost_choice(self) -> None:
        self.playback.set_ghost(self.gui_ghost.value)
        self._show_force_chart()
        self._request_rail_shape(self.playback.frame_index())

    def _refresh_ground(self, solved: Solved) -> None:
        """The force into the ground under the mid-track sleeper, per 1/3-octave band, for the track's
        package and the one it is compared with (vti.model.ground), and the insertion loss."""
        first = next(iter(solved.results.values()))
        runs = {solved.values.package: first}
        if solved.versus is not None:
            runs[solved.values.versus_package] = solved.versus
        try:
            levels = [ground.force_density_levels(r) for r in runs.values()]
        except ParameterError as error:
            self.gui_ground_text.content = f"**No band levels for this run:** {error}"
            self.gui_loss_plot.visible = False
            return
        labels = list(runs)
        self.gui_ground_plot.figure = _panel_layout(ground_charts.band_levels_figure(labels, levels))
        overall = ", ".join(
            f"{name}: {bands.overall_level_dB(each.level_dB):.1f} dB" for name, each in zip(labels, levels)
        )
        text = (f"Force into the ground under the sleeper at x = {levels[0].ground_force.x_sleeper_m:.1f} m "
                f"(mid-track), 1/3-octave force-density levels re 1 N/√m. Overall: {overall}.")  # fmt: skip
        if len(levels) == 2:
            loss = ground.insertion_loss_dB(levels[0].level_dB, levels[1].level_dB)
            self.gui_loss_plot.figure = _panel_layout(
                ground_charts.insertion_loss_figure(labels, loss, levels[0].band_index)
            )
            text += f" Insertion loss of {labels[1]} against {labels[0]}: positive bars are less force into the ground."
        self.gui_loss_plot.visible = len(levels) == 2
        self.gui_ground_text.content = text

    def _show_status(self, status: Status) -> None:
        # held from the change (`_request_solve`) until a result or an error: a superseded solve has a
        # newer request behind it
        self.playback.hold(status.state in ("computing", "superseded"))
        if status.state == "computing":
            self.gui_progress.visible = True
        elif status.state == "solved":  # the stale note and the bar go before the page reads "Solved"
            self.gui_progress.visible = False
            self.gui_stale.visible = False
            self.gui_state.content = f"Solved in {status.seconds:.2f} s"
            self._start_sweep()
        elif status.state == "error":
            self.gui_stale.visible = False
            self._start_sweep()  # the last good result's sweep again (its points are cached)
            with self._lock:
                solved, preview, self._preview = self._solved, self._preview, None
                if preview is not None and solved is not None:  # the failed request's preview goes
                    self.playback.set_result(solved.prepared)
            if solved is not None:  # the shown result is the last good one again, not "being replaced"
                self.gui_summary_line.content = status_line(solved.results)
            self.gui_state.content = (
                f"**Error — that change could not be solved:** {status.message}  \n"
                "The page still shows the last good result."
            )
            self.gui_progress.visible = False

    def _start_sweep(self) -> None:
        """Contact force against speed for the result on show (its first model), after its solve."""
        solved = self.solved
        if solved is not None:
            self.sweep_panel.start(*next(iter(solved.results.items())))

    # ------------------------------------------------------------------ rail shape (on pause/scrub)
    def _request_rail_shape(self, index: int) -> None:
        self.shape_runner.request(int(index))

    def _rail_shape_figure(self, index: int):
        """The deflected rail at frame `index` against the static shape with the vehicle at rest there."""
        with self._lock:
            solved = self._solved
        if solved is None:
            return None
        result = solved.prepared.result
        index = int(np.clip(index, 0, len(result.t_s) - 1))
        x_car = float(result.x_wheels_m[index, 0] - result.scenario.vehicle.wheel_offsets_m[0])
        key = (id(result), round(x_car, 2))
        static = self._static_cache.get(key)
        if static is None:
            static = static_solution(result.scenario, x_car, model=result.scenario.run.model)
            self._static_cache[key] = static
        others = {label: other for label, other in solved.results.items() if other is not result}
        return charts.rail_shape_figure(result, index, static=static, others=others, ghost=self.ghost())

    def _show_rail_shape(self, index, figure) -> None:
        if figure is None:
            return
        with self._chart_lock:
            self.gui_shape_plot.figure = _panel_layout(figure)
            t = self.solved.prepared.result.t_s
            t_s = float(t[min(max(int(index), 0), len(t) - 1)])  # the time charts' cursors follow the pause
            for handle in (self.gui_force_plot, self.gui_rail_plot):
                handle.figure = charts.set_time_cursor(handle.figure, t_s)

    # ------------------------------------------------------------------ per-client actions
    def _wire_callbacks(self) -> None:
        @self.gui_camera.on_click
        def _(event: viser.GuiEvent) -> None:
            prepared, index = self.playback.prepared, self.playback.frame_index()
            if event.client is None or prepared is None:
                return
            x_car = self.scene.car_x(prepared, index)
            self.cameras.apply(event.client, self.gui_camera.value, x_car, float(prepared.result.x_wheels_m[index, 0]))

        @self.gui_reset_camera.on_click
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                self.cameras.stop_following(event.client.client_id)
                self.cameras.apply(event.client, "Front bogie", *self._start_positions())

        @self.gui_about.on_click
        def _(event: viser.GuiEvent) -> None:
            if event.client is None:
                return
            with event.client.gui.add_modal("About the model") as modal:
                event.client.gui.add_markdown(ABOUT_MARKDOWN)
                event.client.gui.add_button("Close").on_click(lambda _: modal.close())

        makers = (self._npz, self._csv, self._report, self._replay, self._png, self._gif)
        for handle, make in zip(self._download_buttons, makers):
            handle.on_click(lambda event, make=make: self._download(event, make))

    @property
    def _download_buttons(self) -> tuple:
        return (
            self.gui_download_npz,
            self.gui_download_csv,
            self.gui_download_report,
            self.gui_download_replay,
            self.gui_download_png,
            self.gui_download_gif,
        )

    def _start_positions(self) -> tuple[float, float]:
        scenario = scenario_from_controls(self.panel.values())
        x_car = scenario.run.start_position_m
        return x_car, x_car + scenario.vehicle.wheel_offsets_m[0]

    def _download(self, event: viser.GuiEvent, make) -> None:
        client = event.client
        with self._lock:
            solved = self._solved
        if client is None or solved is None:
            return
        note = client.add_notification("Preparing download…", "", loading=True, with_close_button=False)
        try:
            name, content = make(solved, client)
            client.send_file_download(name, content, save_immediately=True)
            note.title, note.body = "Download ready", f"{name} ({len(content) / 1e6:.1f} MB)"
        except Exception as error:  # noqa: BLE001 - report, never crash the page
            note.title, note.body = "Download failed", str(error)
        note.loading, note.with_close_button = False, True

    def _npz(self, solved: Solved, _client=None):
        return f"{_stem(solved)}.npz", npz_bytes(solved.prepared.result)

    def _csv(self, solved: Solved, _client=None):
        return f"{_stem(solved)}.csv", csv_bytes(solved.prepared.result)

    def _report(self, solved: Solved, _client=None):
        return f"{_stem(solved)}_report.html", scenario_report_html(solved.results).encode("utf-8")

    def _replay(self, solved: Solved, client=None):
        """The 3D replay at the page's exaggeration and playback speed, opening with the asking browser's camera."""
        html = replay_html(
            solved.prepared,
            solved.values.speed_kmh,
            self.playback.exaggeration,
            float(self.playback.gui_speed.value) / 100,
            camera=None if client is None else (client.camera.position, client.camera.look_at),
        )
        return f"{_stem(solved)}_replay.html", html.encode("utf-8")

    def _png(self, solved: Solved, client):
        width = min(int(client.camera.image_width), 1280)  # no larger than the browser's own view
        height = int(width * client.camera.image_height / max(client.camera.image_width, 1))
        picture = client.get_render(height, width, transport_format="png", timeout=30.0)
        lines = caption_lines(solved.prepared, solved.values.speed_kmh, self.playback.exaggeration)
        return f"{_stem(solved)}_view.png", png_bytes(picture, lines)

    def _gif(self, solved: Solved, client):
        pictures = self.playback.render_pass(client)
        lines = caption_lines(solved.prepared, solved.values.speed_kmh, self.playback.exaggeration)
        return f"{_stem(solved)}_pass.gif", gif_bytes(pictures, lines, frame_s=0.12)

    # ------------------------------------------------------------------ lifecycle
    @property
    def solved(self) -> Solved | None:
        with self._lock:
            return self._solved

    def stop(self) -> None:
        self.runner.stop()
        self.shape_runner.stop()
        self.animate_runner.stop()
        self.sweep_panel.stop()
        self.playback.stop()


def _legend_markdown(prepared: PreparedResult) -> str:
    marks = bool(prepared.tint_levels.any() or prepared.hanging.indices)
    return color_legend_markdown(prepared.color_min_m, prepared.color_max_m, track_marks=marks)


def _panel_layout(fig: go.Figure) -> go.Figure:
    """The narrow side panel's layout (reports keep charts.py's full-width one)."""
    return charts.compact_layout(fig)


def _stem(solved: Solved) -> str:
    v = solved.values
    return f"vti_{v.speed_kmh:g}kmh_flat{v.flat_depth_mm:g}mm_model{v.model}"


def build_app(server: viser.ViserServer, **kwargs) -> ExplorerApp:
    """The explorer on an existing server (tests start one on a free port and call `stop()`)."""
    return ExplorerApp(server, **kwargs)


def main(host: str = "127.0.0.1", port: int = 8080, open_browser: bool = False, **access) -> NoReturn:
    """Serve the explorer until interrupted (see `startup.serve`: checks, token, presenter)."""
    from .startup import serve

    raise SystemExit(serve(host=host, port=port, open_browser=open_browser, **access))

"""The Sweep tab's worker: peak and minimum contact force against speed for the settings on show.

After each solve is published the app asks for the sweep of its scenario; one daemon thread runs it a
speed at a time (`vti.model.speed_sweep`, 5 to 200 km/h, each over a short travel) and hands the state
after each point to `show`, which the app passes on to viser's event loop (a `FramePump`: the newest
state wins, and nothing is pushed to viser from this thread). The sweep never delays a solve: it starts
only after a result is published, and `cancel()` (the app calls it as soon as a change arrives, before
that change's solve) or a newer request supersedes it; the run in progress then stops at its next
progress report (a hundredth of the run, or the next stage of its set-up) and nothing more of the old
sweep is shown. The app has it wait `start_delay_s` of quiet before it starts, so that a quick series
of changes goes to the solves alone.

Cost: the same rule as the solve (`cost_limit`), per point and in total: a speed whose estimated run
exceeds `MAX_POINT_SECONDS`, or that would take the sweep above `MAX_SWEEP_SECONDS`, is left out and
the chart says so. Points are cached by their scenario, so returning to earlier settings draws at once.
"""

from __future__ import annotations

import threading
import traceback
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

from vti.model import DivergenceError, ParameterError
from vti.model.cost import estimate_cost
from vti.model.speed_sweep import SPEEDS_KMH, TRAVEL_M, SpeedPoint, run_speed_point, speed_scenario

MAX_POINT_SECONDS = 3.0  # estimated computing per speed (`vti.model.cost`)
MAX_SWEEP_SECONDS = 20.0  # estimated computing for the whole sweep
CACHED_POINTS = 512


class Superseded(Exception):
    """Raised from a run's progress report when a newer request (or a cancel) has arrived."""


@dataclass(frozen=True)
class SweepView:
    """What the chart shows: the points so far and what is left. state: computing, done or superseded."""

    generation: int
    label: str
    speeds_kmh: tuple
    travel_m: float
    static_contact_force_N: float | None
    points: tuple = ()
    skipped: dict = field(default_factory=dict)  # speed → why it was left out
    state: str = "computing"

    def subtitle(self) -> str:
        """What was computed, in the chart's own words (two lines, `<br>` between them)."""
        n, total = len(self.points), len(self.speeds_kmh)
        lo, hi = min(self.speeds_kmh), max(self.speeds_kmh)
        what = f"{self.label}, each speed over {self.travel_m:g} m of travel (the flat's first impacts)"
        if self.state == "superseded":
            return f"{what}<br>previous settings, {n} of {total} speeds: redrawn after the new solve"
        return f"{what}<br>{lo:g}–{hi:g} km/h: {n} of {total} speeds" + (" so far" if self.state == "computing" else "")

    def note(self) -> str:
        """The speeds left out and why (markdown), or ""."""
        if not self.skipped:
            return ""
        return "Left out: " + "; ".join(f"{v:g} km/h ({why})" for v, why in sorted(self.skipped.items()))


def _point_cost_refusal(scenario, speed_kmh: float, travel_m: float, spent_s: float) -> tuple[str | None, float]:
    """(why this speed is left out or None, its estimated seconds)."""
    try:
        seconds = estimate_cost(speed_scenario(scenario, speed_kmh, travel_m)).seconds
    except ParameterError as error:
        return str(error), 0.0
    if seconds > MAX_POINT_SECONDS:
        return f"estimated {seconds:.1f} s, above the {MAX_POINT_SECONDS:g} s a point may take", seconds
    if spent_s + seconds > MAX_SWEEP_SECONDS:
        return f"the sweep would exceed {MAX_SWEEP_SECONDS:g} s of computing", seconds
    return None, seconds


class SpeedSweep:
    """`request(scenario, label, static_N)` from any thread; `show(SweepView)` is called from this worker.

    `compute(scenario, speed_kmh, travel_m, progress) -> SpeedPoint` runs one point (default the model's
    `run_speed_point`; tests pass a slower or gated one).
    """

    def __init__(
        self,
        show: Callable[[SweepView], None],
        compute: Callable[..., SpeedPoint] = run_speed_point,
        speeds_kmh=SPEEDS_KMH,
        travel_m: float = TRAVEL_M,
        start_delay_s: float = 0.0,
    ):
        self._show, self._compute = show, compute
        self.start_delay_s = float(start_delay_s)
        self.speeds_kmh, self.travel_m = tuple(float(v) for v in speeds_kmh), float(travel_m)
        self._cond = threading.Condition()
        self._generation = 0
        self._request = None  # (generation, scenario, label, static_N) or ("cancel", generation)
        self._busy = False
        self._stopped = False
        self._cache: OrderedDict[str, SpeedPoint] = OrderedDict()
        self.last_view: SweepView | None = None
        self.points_computed = 0  # runs done (not from the cache)
        self._thread = threading.Thread(target=self._loop, name="explorer-speed-sweep", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ API (any thread)
    def request(self, scenario, label: str, static_contact_force_N: float | None = None) -> int:
        """Sweep `scenario` (superseding any sweep running or queued); returns its generation."""
        with self._cond:
            self._generation += 1
            self._request = (self._generation, scenario, label, static_contact_force_N)
            self._cond.notify_all()
            return self._generation

    def cancel(self) -> None:
        """Stop the running sweep (a change arrived); its chart is marked as the previous settings'."""
        with self._cond:
            self._generation += 1
            self._request = ("cancel", self._generation)
            self._cond.notify_all()

    @property
    def generation(self) -> int:
        with self._cond:
            return self._generation

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Block until nothing is queued or running (True), or `timeout` passes (False)."""
        with self._cond:
            return self._cond.wait_for(lambda: self._request is None and not self._busy, timeout)

    def stop(self) -> None:
        with self._cond:
            self._stopped = True
            self._generation += 1
            self._cond.notify_all()

    # ------------------------------------------------------------------ worker
    def _take(self):
        with self._cond:
            self._cond.wait_for(lambda: self._request is not None or self._stopped)
            if self._stopped:
                return None
            request, self._request, self._busy = self._request, None, True
            return request

    def _loop(self) -> None:
        while (request := self._take()) is not None:
            try:
                if request[0] == "cancel":
                    self._emit_superseded(request[1])
                else:
                    self._sweep(*request)
            except Exception:  # noqa: BLE001 - a failed sweep must not end the worker
                traceback.print_exc()
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()

    def _current(self, generation: int) -> bool:
        with self._cond:
            return self._generation == generation and not self._stopped

    def _emit(self, view: SweepView) -> None:
        self.last_view = view
        self._show(view)

    def _emit_superseded(self, generation: int) -> None:
        last = self.last_view
        if last is not None and last.state != "superseded" and self._current(generation):
            self._emit(SweepView(**{**last.__dict__, "generation": generation, "state": "superseded"}))

    def _sweep(self, generation: int, scenario, label: str, static_N) -> None:
        with self._cond:  # quiet first: a lecturer moving a slider again gets the cores to the solve
            if self._cond.wait_for(lambda: self._generation != generation or self._stopped, self.start_delay_s):
                return
        view = SweepView(generation, label, self.speeds_kmh, self.travel_m, static_N)
        self._emit(view)
        points, skipped, spent = [], {}, 0.0

        def progress(_done, _total):
            if not self._current(generation):
                raise Superseded

        for speed in self.speeds_kmh:
            if not self._current(generation):
                return
            try:
                point, refusal, seconds = self._point(scenario, speed, spent, progress)
            except Superseded:
                return
            spent += seconds
            if point is not None:
                points.append(point)
            else:
                skipped[speed] = refusal
            if not self._current(generation):
                return
            self._emit(SweepView(generation, label, self.speeds_kmh, self.travel_m, static_N, tuple(points), skipped))
        self._emit(
            SweepView(generation, label, self.speeds_kmh, self.travel_m, static_N, tuple(points), skipped, "done")
        )

    def _point(self, scenario, speed: float, spent_s: float, progress):
        """(the point or None, why it is left out, the estimated seconds it cost): cached, gated, or run."""
        try:
            key = speed_scenario(scenario, speed, self.travel_m).to_json()
        except ParameterError as error:
            return None, str(error), 0.0
        if key in self._cache:
            return self._cache[key], None, 0.0
        refusal, seconds = _point_cost_refusal(scenario, speed, self.travel_m, spent_s)
        if refusal is not None:
            return None, refusal, 0.0
        try:
            point = self._compute(scenario, speed, self.travel_m, progress)
        except (ParameterError, DivergenceError) as error:
            return None, str(error), seconds
        self.points_computed += 1
        self._remember(key, point)
        return point, None, seconds

    def _remember(self, key: str, point: SpeedPoint) -> None:
        self._cache[key] = point
        while len(self._cache) > CACHED_POINTS:
            self._cache.popitem(last=False)

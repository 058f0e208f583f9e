"""The Sweep tab's worker: points arrive one by one in speed order, a newer request or a cancel stops the
running sweep and nothing of it is shown afterwards, the cost rule leaves out what is too long, and points
already computed are not run again.

The fake runs wait on a condition instead of sleeping, so each test fixes the order of what it checks
whatever the machine's load; every wait is bounded but generous.
"""

import threading

import pytest
from servers import WAIT_S, wait_for

from vti.explorer.speed_sweep import SpeedSweep
from vti.model import preset
from vti.model.cost import estimate_cost
from vti.model.speed_sweep import SpeedPoint, speed_scenario

SPEEDS = (5.0, 10.0, 20.0, 40.0)


class FakeRuns:
    """A point per call (peak = 1000 × speed), each run waiting until the test has allowed it (`allowed`
    None: all); it reports progress while it waits, as a real run does, so a superseded sweep stops in it."""

    def __init__(self, allowed=None):
        self.cond, self.allowed, self.calls, self.stopped = threading.Condition(), allowed, [], []

    def allow(self, n=None):
        with self.cond:
            self.allowed = None if n is None else self.allowed + n
            self.cond.notify_all()

    def __call__(self, scenario, speed_kmh, travel_m, progress):
        with self.cond:
            self.calls.append((scenario.run.model, speed_kmh, travel_m))
            number = len(self.calls)
        try:
            with self.cond:
                while not self.cond.wait_for(lambda: self.allowed is None or number <= self.allowed, timeout=0.02):
                    progress(0, 1)
            progress(1, 1)
        except BaseException:
            self.stopped.append(speed_kmh)
            raise
        return SpeedPoint(speed_kmh, 1000.0 * speed_kmh, -speed_kmh, 100.0, speed_kmh >= 20, 1)


class Views:
    def __init__(self):
        self.lock, self.items = threading.Lock(), []

    def __call__(self, view):
        with self.lock:
            self.items.append(view)

    def snapshot(self):
        with self.lock:
            return list(self.items)


@pytest.fixture
def sweep_of():
    made = []

    def make(runs, views, speeds=SPEEDS):
        sweep = SpeedSweep(views, compute=runs, speeds_kmh=speeds)
        made.append(sweep)
        return sweep

    yield make
    for sweep in made:
        sweep.stop()


def test_points_arrive_one_at_a_time_in_speed_order_and_the_last_view_says_done(sweep_of):
    runs, views = FakeRuns(), Views()
    sweep = sweep_of(runs, views)
    generation = sweep.request(preset("paper"), "Model 1", 100.0)
    assert sweep.wait_idle(WAIT_S)
    seen = views.snapshot()
    assert [len(v.points) for v in seen] == [0, 1, 2, 3, 4, 4]
    assert [v.state for v in seen] == ["computing"] * 5 + ["done"]
    assert all(v.generation == generation for v in seen)
    assert [p.speed_kmh for p in seen[-1].points] == list(SPEEDS)
    assert [c[1:] for c in runs.calls] == [(v, 4.0) for v in SPEEDS]  # each speed over the short travel
    assert "Model 1, each speed over 4 m of travel" in seen[-1].subtitle()
    assert "4 of 4 speeds" in seen[-1].subtitle() and "so far" not in seen[-1].subtitle()


def test_a_newer_request_stops_the_running_sweep_and_nothing_of_it_is_shown_after(sweep_of):
    runs, views = FakeRuns(allowed=0), Views()
    sweep = sweep_of(runs, views)
    first = sweep.request(preset("paper"), "Model 1")
    assert wait_for(lambda: len(runs.calls) == 1)  # the first sweep is inside its first run
    second = sweep.request(preset("paper", {"run.model": 2}), "Model 2")
    assert wait_for(lambda: runs.stopped == [5.0])  # the run in progress stopped at a progress report
    runs.allow()
    assert sweep.wait_idle(WAIT_S)
    seen = views.snapshot()
    first_views = [i for i, v in enumerate(seen) if v.generation == first]
    assert first_views and all(len(seen[i].points) == 0 for i in first_views)
    assert max(first_views) < min(i for i, v in enumerate(seen) if v.generation == second)
    assert seen[-1].generation == second and seen[-1].state == "done" and seen[-1].label == "Model 2"
    assert [c[0] for c in runs.calls] == [1, 2, 2, 2, 2]


def test_cancel_stops_the_sweep_and_marks_its_chart_as_the_previous_settings(sweep_of):
    runs, views = FakeRuns(allowed=1), Views()
    sweep = sweep_of(runs, views, speeds=(5.0, 10.0, 20.0))
    sweep.request(preset("paper"), "Model 1")
    assert wait_for(lambda: len(runs.calls) == 2)  # the first point done, the second one running
    sweep.cancel()
    assert sweep.wait_idle(WAIT_S)
    runs.allow()
    assert runs.stopped == [10.0] and len(runs.calls) == 2  # the third speed never started
    last = views.snapshot()[-1]
    assert last.state == "superseded" and "previous settings, 1 of 3 speeds" in last.subtitle()
    assert [p.speed_kmh for p in last.points] == [5.0]


def test_speeds_whose_runs_are_estimated_too_long_are_left_out_and_named(sweep_of, monkeypatch):
    """With a limit halfway between the estimates of the slowest and the fastest speed (the explorer's
    largest k on Hertz: the slow speeds take the most steps)."""
    import vti.explorer.speed_sweep as explorer_sweep

    scenario = preset("converged", {"rail.n_harmonics": 400, "run.model": "hertz"})
    estimates = [estimate_cost(speed_scenario(scenario, v)).seconds for v in SPEEDS]
    limit_s = (max(estimates) + min(estimates)) / 2
    monkeypatch.setattr(explorer_sweep, "MAX_POINT_SECONDS", limit_s)
    slow = [v for v in SPEEDS if estimate_cost(speed_scenario(scenario, v)).seconds > limit_s]
    assert slow and len(slow) < len(SPEEDS)
    runs, views = FakeRuns(), Views()
    sweep = sweep_of(runs, views)
    sweep.request(scenario, "Model 1")
    assert sweep.wait_idle(WAIT_S)
    last = views.snapshot()[-1]
    assert sorted(last.skipped) == slow and [c[1] for c in runs.calls] == [v for v in SPEEDS if v not in slow]
    assert f"{slow[0]:g} km/h (estimated" in last.note() and f"above the {limit_s:g} s" in last.note()


def test_points_already_computed_are_drawn_from_the_cache(sweep_of):
    runs, views = FakeRuns(), Views()
    sweep = sweep_of(runs, views)
    for label in ("Model 1", "Model 1 again"):
        sweep.request(preset("paper"), label)
        assert sweep.wait_idle(WAIT_S)
    assert len(runs.calls) == len(SPEEDS) and sweep.points_computed == len(SPEEDS)
    assert views.snapshot()[-1].state == "done" and len(views.snapshot()[-1].points) == len(SPEEDS)
    sweep.request(preset("paper", {"flat.depth_mm": 2}), "Model 1")  # another scenario: new runs
    assert sweep.wait_idle(WAIT_S)
    assert len(runs.calls) == 2 * len(SPEEDS)


@pytest.mark.slow
def test_in_the_app_a_change_stops_the_sweep_before_its_solve_and_the_new_result_sweeps_again():
    import dataclasses

    from servers import solved_app

    runs = FakeRuns(allowed=1)
    with solved_app(playing=False, sweep_options={"compute": runs, "speeds_kmh": SPEEDS}) as app:
        sweep = app.sweep_panel.sweep
        assert wait_for(lambda: len(runs.calls) == 2)  # after the first solve: one point done, one running
        first = sweep.generation
        solves = app.runner.generation
        app._request_solve(dataclasses.replace(app.solved.values, speed_kmh=72.0))
        assert wait_for(lambda: runs.stopped == [10.0])  # stopped at once, not after the new solve
        assert app.runner.generation == solves + 1
        assert wait_for(lambda: app.solved.values.speed_kmh == 72.0 and sweep.generation > first + 1)
        runs.allow()
        assert sweep.wait_idle(WAIT_S) and wait_for(lambda: sweep.last_view.state == "done")
        last = sweep.last_view
        assert [p.speed_kmh for p in last.points] == list(SPEEDS)
        # the new sweep is of the new result's scenario (all but speed and travel)
        assert last.static_contact_force_N == app.solved.results["Hertz"].static_contact_force_N.max()
        assert wait_for(lambda: "4 of 4 speeds" in _subtitle(app))  # and the page's chart shows it


def _subtitle(app):
    return " ".join(a.text for a in app.sweep_panel.gui_plot.figure.layout.annotations)

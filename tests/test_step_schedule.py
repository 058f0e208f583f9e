"""Two-rate stepping (step_schedule.py): the plan covers the run, a change of step keeps the state,
and a two-rate run agrees with the same run on the fine step throughout."""

import dataclasses
import importlib

import numpy as np
import pytest

from vti.model import build_system, integrate, preset, simulate
from vti.model import step_schedule as ss
from vti.model.contact_laws import contact_law
from vti.model.stepping import build_stepper
from vti.model.track import Zone

simulate_module = importlib.import_module("vti.model.simulate")

RNG = np.random.default_rng(11)


def flat_pass(**overrides):
    """Hertz (unless `run.model` says otherwise) over 8 m with a 1 mm flat on a rail that resolves the
    sleeper spacing (k = N = 150), as the impact's substeps ask (timestep.substeps)."""
    base = {"flat.depth_mm": 1.0, "run.model": "hertz", "run.speed_kmh": 36.0, "run.travel_m": 8.0}
    return preset("paper", {**base, "rail.n_harmonics": 150, **overrides})


@pytest.mark.parametrize("stride", [1, 3, 12])
def test_plan_covers_the_run_and_steps_finely_wherever_asked(stride):
    n = 1000
    active = np.zeros(n + 1, dtype=bool)
    active[[200, 201, 202, 640, 641, 999]] = True
    fine = ss.fine_rows(active, lead_rows=5, ring_rows=30)
    plan = ss.segments(fine, stride)
    assert plan[0].start == 0 and plan[-1].stop == n
    for a, b in zip(plan, plan[1:]):
        assert a.stop == b.start and a.stride != b.stride
    for seg in plan:
        assert (seg.stop - seg.start) % seg.stride == 0
        if seg.stride > 1:  # a long step never ends on a row that asked for fine steps
            assert not fine[seg.start + 1 : seg.stop + 1].any()
    assert fine[:31].all() and fine[195:233].all() and not fine[300]


@pytest.mark.parametrize("zones", [(), (Zone(4.0, 9.0, {"subgrade_factor": 0.3}),)], ids=["uniform", "zones"])
def test_change_of_step_keeps_displacement_velocity_and_acceleration(zones):
    """The converted state equals the state built directly for the new step from the same (u, v, a),
    also when the two steps order the rail coordinates differently."""
    scenario = dataclasses.replace(flat_pass(), zones=zones)
    system = build_system(scenario)
    law = contact_law("hertz")
    fine, coarse = build_stepper(system, 1.6e-4, law), build_stepper(system, 12 * 1.6e-4, law)
    u, v, a = RNG.standard_normal((3, system.n_dofs))
    converted = simulate_module._loop_state(system, fine, u, v, a, np.zeros(4))
    simulate_module._change_step(system, fine, coarse, converted)
    direct = simulate_module._loop_state(system, coarse, u, v, a, np.zeros(4))
    for name in direct._fields:
        x, y = getattr(converted, name), getattr(direct, name)
        assert x.shape == y.shape, name
        assert y.size == 0 or np.allclose(x, y, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(y).max())), name


@pytest.mark.parametrize("model, speed_kmh", [("hertz", 36.0), ("hertz", 120.0), (2, 36.0)])
def test_two_rate_run_agrees_with_the_fine_step_throughout(model, speed_kmh):
    """Peak and minimum contact force within 0.2 % of the static load of the run on the fine step
    everywhere (the accuracy budget is 0.5 %), the whole force history within 1 %: for Hertz and for
    the rigid contact, whose wheel-on-pad mode also rings only after an impact."""
    scenario = flat_pass(**{"run.model": model, "run.speed_kmh": speed_kmh})
    two_rate = simulate(scenario)
    assert two_rate.info["coarse_dt_s"] >= 2 * two_rate.dt_s
    fine = integrate(scenario, long_steps=False)
    assert two_rate.info["time_steps_taken"] < fine.info["time_steps_taken"]
    assert "coarse_dt_s" not in fine.info and fine.steps == two_rate.steps
    summary = two_rate.summary()  # the long step is reported with the a-priori error of what it resolves
    assert summary["coarse_dt_s"] == two_rate.info["coarse_dt_s"]
    long_steps = summary["estimated_error"]["long_steps"]
    assert long_steps["dt_s"] == summary["coarse_dt_s"] and long_steps["time_scale"] != "contact mode period"
    static = float(np.mean(two_rate.static_contact_force_N))
    assert np.abs(two_rate.contact_force_peak_N() - fine.contact_force_peak_N()).max() / static < 2e-3
    assert np.abs(two_rate.contact_force_lowest_N() - fine.contact_force_lowest_N()).max() / static < 2e-3
    assert np.abs(two_rate.contact_force_N - fine.contact_force_N).max() / static < 1e-2


def _schedules_asked(monkeypatch) -> list[dict]:
    """The (long_steps, impact_periods) of every step_schedule a run asks for, in order."""
    asked, schedule = [], ss.step_schedule

    def spy(*args, **kwargs):
        asked.append({k: kwargs[k] for k in ("long_steps", "impact_periods")})
        return schedule(*args, **kwargs)

    monkeypatch.setattr(ss, "step_schedule", spy)
    return asked


def test_a_flight_outside_the_windows_drops_the_long_steps_and_widens_the_substeps(monkeypatch):
    """Windows too short for the flight (no ring-down, substeps over the flat's passage only): the
    landing falls on long steps, so the run is redone without them and with the impact's substeps
    over wider windows, and its result is that run's: the wheel flies, no long step in it."""
    monkeypatch.setattr(ss, "RING_CONTACT_PERIODS", 0.0)
    asked = _schedules_asked(monkeypatch)
    scenario = flat_pass(**{"run.speed_kmh": 150.0, "flat.depth_mm": 2.0, "flat.shape": "sharp"})
    result = integrate(scenario, impact_periods=0.0)
    assert asked[0] == {"long_steps": True, "impact_periods": 0.0}
    assert asked[1] == {"long_steps": False, "impact_periods": simulate_module.RING_CONTACT_PERIODS}
    assert "coarse_dt_s" not in result.info and result.info["impact_dt_s"] < result.dt_s
    assert (result.contact_force_N == 0).any()


def test_a_flight_beyond_the_impacts_substeps_widens_them(monkeypatch):
    """Substeps over the flat's passage only, long steps kept out of reach of the flight (they start
    10 contact periods on): the wheel is still in flight after the substeps, so the run is redone
    with them over the ring-down windows, keeping its long steps."""
    asked = _schedules_asked(monkeypatch)
    scenario = flat_pass(**{"run.speed_kmh": 150.0, "flat.depth_mm": 2.0, "flat.shape": "sharp"})
    result = integrate(scenario, impact_periods=0.0)
    assert asked[:2] == [{"long_steps": True, "impact_periods": 0.0},
                         {"long_steps": True, "impact_periods": simulate_module.RING_CONTACT_PERIODS}]  # fmt: skip
    assert result.info["coarse_dt_s"] > result.dt_s > result.info["impact_dt_s"]


def test_no_long_steps_where_the_coarse_rule_gains_nothing():
    """Model 1's soft contact sets nearly the same step with or without the flat: no long steps, only
    the impact's substeps (a quarter of the record's step over the flat's passages)."""
    result = simulate(flat_pass(**{"run.model": 1}))
    summary = result.summary()
    assert "coarse_dt_s" not in result.info and summary["coarse_dt_s"] is None
    assert summary["impact_dt_s"] == pytest.approx(result.dt_s / 4)
    assert result.steps < summary["time_steps_taken"] < 4 * result.steps


def test_substeps_everywhere_are_the_single_rate_run_at_the_substep(monkeypatch):
    """n Newmark steps per record row equal the run whose record step is n times shorter, at every
    n-th row of it (the excitation on the substeps' grid, the record only at rows)."""
    scenario = flat_pass(**{"run.travel_m": 1.0, "flat.first_impact_m": 0.3})
    plan_with = ss.with_substeps
    monkeypatch.setattr(ss, "with_substeps", lambda plan, impact, n, ring: plan_with(plan, np.ones_like(impact), n, n))
    monkeypatch.setattr(ss, "TURN_FOLLOW_RATIO", 0.0)  # the same n at the path's turn too
    substeps = integrate(scenario, long_steps=False)
    n = round(substeps.dt_s / substeps.info["impact_dt_s"])
    assert n > 1 and substeps.info["impact_dt_s"] == pytest.approx(substeps.dt_s / n)
    fine = simulate(scenario.with_overrides({"run.dt_s": substeps.dt_s / n}))
    # to rounding: 1e-3 N is 1e-8 of the wheel load, 1e-12 m of the Hertz compression
    assert np.allclose(substeps.contact_force_N, fine.contact_force_N[::n], rtol=0, atol=1e-3)
    assert np.allclose(substeps.rail_coords, fine.rail_coords[::n], rtol=0, atol=1e-12)
    # the extremes between rows are the fine run's own
    assert np.allclose(
        substeps.contact_force_step_max_N[1:], fine.contact_force_N[1:].reshape(-1, n, 4).max(axis=1), rtol=0, atol=1e-3
    )


@pytest.mark.parametrize("zones", [(), (Zone(30.0, 34.0, {"subgrade_factor": 0.1}),)], ids=["uniform", "soft spot"])
def test_most_downward_rail_displacement_equals_the_whole_grid_at_every_row(zones):
    """Result.rail_displacement_min_m scans a subset of rows: it must find the minimum of all of them."""
    from vti.model.rail_basis import rail_basis

    scenario = preset(
        "converged", {"run.model": "hertz", "flat.depth_mm": 2.0, "run.speed_kmh": 60.0, "run.travel_m": 10.0}
    )
    result = simulate(dataclasses.replace(scenario, zones=zones))
    rail = scenario.rail
    x = np.linspace(0.0, rail.length_m, int(rail.length_m / scenario.foundation.sleeper_spacing_m * 4) + 1)
    everywhere = (result.rail_coords @ rail_basis(x, rail.length_m, rail.n_harmonics).T).min()
    assert result.rail_displacement_min_m() == min(everywhere, result.rail_under_wheels_m.min())


def test_the_text_and_the_explorer_summary_state_every_step_of_a_two_rate_run():
    from vti import charts
    from vti.output import run_text

    result = simulate(flat_pass())
    summary = result.summary()
    coarse_ms = f"{summary['coarse_dt_s'] * 1e3:.4g} ms elsewhere"
    assert coarse_ms in run_text(summary, result.scenario)
    assert f"{summary['time_steps_taken']} time steps over {result.steps} record rows" in run_text(
        summary, result.scenario
    )
    assert f"{summary['impact_dt_s'] * 1e3:.4g} ms over the impacts" in run_text(summary, result.scenario)
    ring_ms = f"{summary['ring_down_dt_s'] * 1e3:.4g}"  # Hertz: the contact mode left to these steps
    assert f"the record's rows; {ring_ms} ms around the flat's passages" in run_text(summary, result.scenario)
    assert f"| step around the flat's passages [ms] | {ring_ms} |" in charts.summary_markdown({"Hertz": result})
    table = charts.summary_markdown({"Hertz": result})
    assert f"| long step away from the flat [ms] | {summary['coarse_dt_s'] * 1e3:.4g} |" in table
    assert f"| step over the impacts [ms] | {summary['impact_dt_s'] * 1e3:.4g} |" in table
    assert f"| time steps taken | {summary['time_steps_taken']} |" in table


@pytest.mark.parametrize("speed_kmh", [10.0, 36.0])
def test_the_contact_mode_the_record_step_leaves_out_is_resolved_by_the_substeps(speed_kmh):
    """Hertz on a smooth rail with a flat records at the flat's and the sleeper bay's step, longer than
    the contact mode allows; the ring-down steps resolve it (24 per period), the impact steps more
    finely, and away from the flat the run still takes long steps, also where the long step is the
    record's own (at 10 km/h both are 2 ms)."""
    from vti.model.timestep import STEPS_PER_CONTACT_PERIOD, contact_period_s

    scenario = flat_pass(**{"run.speed_kmh": speed_kmh})
    result = simulate(scenario)
    period = contact_period_s(scenario)
    assert result.dt_s > 2 * period / STEPS_PER_CONTACT_PERIOD
    assert result.info["ring_down_dt_s"] <= period / STEPS_PER_CONTACT_PERIOD
    assert result.info["impact_dt_s"] < result.info["ring_down_dt_s"]
    assert result.info["coarse_dt_s"] >= result.dt_s
    everywhere_ring_down = result.steps * result.dt_s / result.info["ring_down_dt_s"]
    assert result.info["time_steps_taken"] < everywhere_ring_down / 2


@pytest.mark.parametrize("speed_kmh, turns_finer", [(36.0, True), (120.0, False)])
def test_rows_where_the_wheels_path_turns_take_finer_steps_while_the_wheel_follows_it(speed_kmh, turns_finer):
    """Over a 1 mm flat the wheel follows the rolling path at 36 km/h (follow ratio 0.8) and flies at
    120 km/h (8.8): only the first takes TURN_SUBSTEP_FACTOR times the impact's substeps, on the rows
    from each turn of the path to TURN_CONTACT_PERIODS after it, and reports that step."""
    from vti.model.flat_trajectory import turn_times_s
    from vti.model.timestep import automatic_time_step, contact_period_s, follow_ratio

    scenario = preset("converged", {"run.model": "hertz", "run.speed_kmh": speed_kmh, "flat.depth_mm": 1.0,
                                    "run.travel_m": 8.0})  # fmt: skip
    assert (follow_ratio(scenario) < ss.TURN_FOLLOW_RATIO) == turns_finer
    dt = automatic_time_step(scenario)
    n_rows = int(round(scenario.run.duration_s / dt))
    plan = ss.run_plan(scenario, dt, n_rows)
    finest = {
        row
        for seg in plan.segments
        if seg.substeps > plan.impact_substeps
        for row in range(seg.start + 1, seg.stop + 1)
    }
    turns = turn_times_s(scenario.flat, scenario.vehicle.wheel_radius_m, scenario.run.speed_m_s, n_rows * dt)
    after = ss.TURN_CONTACT_PERIODS * contact_period_s(scenario)
    expected = {row for t in turns for row in range(int(np.ceil(t / dt)), int(np.ceil((t + after) / dt)) + 1)}
    assert finest == (expected if turns_finer else set())
    assert all(seg.substeps == ss.TURN_SUBSTEP_FACTOR * plan.impact_substeps for seg in plan.segments
               if seg.substeps > plan.impact_substeps)  # fmt: skip
    result = simulate(scenario)
    if turns_finer:
        assert result.info["turn_dt_s"] == pytest.approx(result.info["impact_dt_s"] / ss.TURN_SUBSTEP_FACTOR)
    else:
        assert "turn_dt_s" not in result.info and result.summary()["turn_dt_s"] is None


def test_the_excitation_is_evaluated_wherever_the_loop_reads_it():
    """RunPlan.landings holds every grid index the loop reads (step_loop.advance_steps: for each step
    of `stride` rows in `substeps` substeps, e = (step − stride)·per_row + sub·stride·per_row/substeps)
    and every record row; the rest of the grid is NaN and must never be read."""
    plan = ss.RunPlan([ss.Segment(0, 4, 1, 6), ss.Segment(4, 10, 2, 1), ss.Segment(10, 13, 1, 21),
                       ss.Segment(13, 16, 1, 6)], 6, 21)  # fmt: skip
    per_row = plan.per_row
    assert per_row == 42
    read = {0}
    for seg in plan.segments:
        e_step = seg.stride * per_row // seg.substeps
        for step in range(seg.start + seg.stride, seg.stop + 1, seg.stride):
            read.update((step - seg.stride) * per_row + sub * e_step for sub in range(1, seg.substeps + 1))
    rows = set(range(0, 16 * per_row + 1, per_row))
    assert set(plan.landings(16).tolist()) == read | rows


def test_the_rows_reported_so_far_are_the_finished_runs_rows():
    """`rows_so_far` hands out, at each progress report, the Result over the rows done: each is the
    start of the finished run, row for row (they are views of rows that no longer change), and the
    last covers it all."""
    scenario = preset("converged", {"run.model": "hertz", "run.travel_m": 5.0})
    seen = []
    whole = simulate(scenario, progress_reports=8, rows_so_far=lambda part: seen.append(part))
    assert len(seen) >= 8 and all(a.steps < b.steps for a, b in zip(seen, seen[1:]))
    assert seen[-1].steps == whole.steps
    for part in seen:
        stop = part.steps + 1
        np.testing.assert_array_equal(part.t_s, whole.t_s[:stop])
        np.testing.assert_array_equal(part.contact_force_step_max_N, whole.contact_force_step_max_N[:stop])
        np.testing.assert_array_equal(part.rail_coords, whole.rail_coords[:stop])
        np.testing.assert_array_equal(part.vehicle, whole.vehicle[:stop])

"""Contact force against speed (`vti.model.speed_sweep`) and its chart: each point is the run's own extremes,
the scenario keeps everything but speed and travel, and the chart shows what is done and what is to come."""

import dataclasses

import numpy as np
import pytest

from vti.model import preset, simulate
from vti.model.speed_sweep import SPEEDS_KMH, TRAVEL_M, SpeedPoint, run_speed_point, speed_point, speed_scenario
from vti.model.track import Zone
from vti.speed_sweep_charts import LOSS_NAME, MIN_NAME, PEAK_NAME, PENDING_NAME, UNCERTAIN_NAME, speed_sweep_figure


def test_the_sweep_runs_5_to_200_kmh_over_the_first_impacts_of_the_flat():
    assert SPEEDS_KMH[0] == 5 and SPEEDS_KMH[-1] == 200 and len(SPEEDS_KMH) == 21
    assert np.all(np.diff(SPEEDS_KMH) > 0)
    scenario = preset("converged")
    circumference_m = 2 * np.pi * scenario.vehicle.wheel_radius_m
    assert scenario.flat.first_impact_m + circumference_m < TRAVEL_M  # the first two impacts of the flat wheel


def test_a_speed_scenario_changes_only_the_speed_and_the_travel():
    import dataclasses

    base = dataclasses.replace(
        preset("paper", {"run.model": "hertz", "flat.depth_mm": 2, "roughness.profile": "fra4", "roughness.seed": 7}),
        zones=(Zone(40, 46, {"subgrade_factor": 0.3}),),
    )
    fast = speed_scenario(base, 120, travel_m=3)
    assert fast.run.speed_kmh == pytest.approx(120) and fast.run.travel_m == 3
    assert dataclasses.replace(fast, run=base.run) == base


def test_a_point_is_the_runs_extremes_over_every_wheel_and_the_static_load():
    scenario = preset("paper", {"flat.depth_mm": 1.5})
    point = run_speed_point(scenario, 60)
    result = simulate(speed_scenario(scenario, 60))
    assert speed_point(result).contact_force_peak_N == point.contact_force_peak_N
    assert point.speed_kmh == 60.0
    assert point.contact_force_peak_N == result.contact_force_peak_N().max() >= result.contact_force_N.max()
    assert point.contact_force_min_N == result.contact_force_lowest_N().min() <= result.contact_force_N.min()
    assert point.contact_force_peak_N > point.static_contact_force_N > point.contact_force_min_N
    assert point.wheel_of_peak == scenario.flat.wheel  # the flat wheel takes the impact
    assert point.contact_loss == bool(result.contact_loss.any())


def test_a_deeper_flat_at_a_higher_speed_hits_harder():
    scenario = preset("paper", {"flat.depth_mm": 0.5})
    gentle = run_speed_point(scenario, 20)
    hard = run_speed_point(scenario.with_overrides({"flat.depth_mm": 2}), 100)
    assert hard.contact_force_peak_N > gentle.contact_force_peak_N
    assert hard.contact_force_min_N < gentle.contact_force_min_N


def _point(v, loss=False):
    return SpeedPoint(v, 150e3 + 1e3 * v, 50e3 - 500 * v, 107e3, loss, 1)


def test_the_chart_draws_the_done_points_in_kn_and_the_rest_as_still_to_compute():
    speeds = (5.0, 10.0, 20.0, 30.0)
    fig = speed_sweep_figure([_point(20.0, loss=True), _point(5.0)], speeds, "Hertz, each speed over 4 m")
    traces = {t.name: t for t in fig.data}
    assert list(traces[PEAK_NAME].x) == [5.0, 20.0]  # in speed order, whatever the order computed
    assert list(traces[PEAK_NAME].y) == pytest.approx([155.0, 170.0])
    assert list(traces[MIN_NAME].y) == pytest.approx([47.5, 40.0])
    assert list(traces[LOSS_NAME].x) == [20.0]
    assert list(traces[PENDING_NAME].x) == [10.0, 30.0]
    assert list(fig.layout.xaxis.range) == pytest.approx([0.0, 30.9])  # the whole range, from the start
    assert any("Hertz, each speed over 4 m" in a.text for a in fig.layout.annotations)
    assert any("static load 107.0 kN" in a.text for a in fig.layout.annotations)


def test_an_empty_chart_already_spans_the_speeds_on_the_static_load():
    fig = speed_sweep_figure([], SPEEDS_KMH, static_contact_force_N=107e3)
    traces = {t.name: t for t in fig.data}
    assert len(traces[PEAK_NAME].x) == 0 and list(traces[PENDING_NAME].x) == list(SPEEDS_KMH)
    assert set(traces[PENDING_NAME].y) == {107.0}


def test_a_point_carries_why_it_may_lie_beyond_the_accuracy_target_and_the_chart_rings_it():
    """Model 2 at 200 km/h: its flat edges' estimate is over the target, and the point says so with the k
    that would meet it; Hertz at the same speed is within. The chart rings the first point's peak and
    minimum and names the reason on hover."""
    fast_m2 = run_speed_point(preset("converged", {"run.model": 2}), 200, travel_m=0.5)
    fast_hertz = run_speed_point(preset("converged", {"run.model": "hertz"}), 200, travel_m=0.5)
    assert fast_hertz.accuracy_limits == ()
    (why,) = fast_m2.accuracy_limits
    assert "rail.n_harmonics ≥" in why
    fig = speed_sweep_figure([dataclasses.replace(_point(20.0), accuracy_limits=(why,)), _point(30.0)], (20.0, 30.0))
    ringed = {t.name: t for t in fig.data}[UNCERTAIN_NAME]
    assert list(ringed.x) == [20.0, 20.0] and list(ringed.y) == pytest.approx([170.0, 40.0])
    assert list(ringed.customdata) == [why, why]

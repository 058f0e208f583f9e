"""Hanging sleepers: a unilateral support that acts once its gap has closed (model/hanging.py)."""

import dataclasses

import numpy as np
import pytest
from dense_reference import dense_newmark

from vti.cli import build_parser, scenario_from_args
from vti.model import ParameterError, build_system, integrate, preset, simulate, static_solution
from vti.model.sleeper_space import DENSE_H, SLEEPER_SPACE
from vti.model.timestep import checked_time_step
from vti.model.track import HangingSleeper


def _front_wheel_x_m(scenario) -> float:
    return float(static_solution(scenario).x_wheels_m.max())


@pytest.mark.parametrize(
    "model", [1, pytest.param(2, marks=pytest.mark.slow), pytest.param("hertz", marks=pytest.mark.slow)]
)
def test_hanging_supports_on_the_fast_route_equal_an_active_set_on_dense_matrices(model):
    """Two hanging sleepers under the front bogie's path (gaps 1 and 0.5 mm) open and close during
    the run; the stepper solves their supports with the contact forces in each step, the dense
    reference by an active set on the whole system: same contact and support forces."""
    base = preset(
        "paper",
        {
            "run.model": model, "run.travel_m": 2.0, "run.speed_kmh": 100, "flat.depth_mm": 2,
            "flat.first_impact_m": 0.05, "roughness.profile": "fra4",
        },
    )  # fmt: skip
    x = _front_wheel_x_m(base)
    s = dataclasses.replace(base, hanging_sleepers=(HangingSleeper(x + 0.5, 1.0), HangingSleeper(x + 1.1, 0.5)))
    n = 120
    system = build_system(s)
    dense = None
    for rail_route in (DENSE_H, SLEEPER_SPACE):  # both ways of applying the rail's H (sleeper_space.py)
        fast = integrate(s, system=system, dt_s=checked_time_step(s), rail_route=rail_route)  # one step throughout
        dense = dense or dense_newmark(s, fast.dt_s, n, with_supports=True)
        _, force, coords, supports = dense
        closed = supports > 0
        assert closed.any() and not closed.all()  # the gaps do open and close
        assert np.abs(fast.contact_force_N[: n + 1] - force).max() <= 1e-8 * np.abs(force).max()
        assert np.abs(fast.hanging_support_force_N[: n + 1] - supports).max() <= 1e-8 * np.abs(supports).max()
        assert (
            np.abs(fast.sleeper_m[: n + 1] - coords[:, system.sleepers]).max()
            <= 1e-8 * np.abs(coords[:, system.sleepers]).max()
        )


@pytest.mark.parametrize("model", [1, "hertz"])
def test_a_zero_gap_is_the_supported_track(model):
    """With no gap and the support in compression throughout, the unilateral support is the
    supported track's ballast element: the same forces to rounding (on the same steps: a run with a
    hanging sleeper takes no long steps, step_schedule.py)."""
    base = preset("paper", {"run.model": model, "run.travel_m": 6.0, "run.speed_kmh": 60})
    s = dataclasses.replace(base, hanging_sleepers=(HangingSleeper(_front_wheel_x_m(base) + 3.0, 0.0),))
    hanging = simulate(s)
    supported = integrate(base, long_steps=False)
    assert np.all(hanging.hanging_support_force_N > 0)
    assert np.abs(hanging.contact_force_N - supported.contact_force_N).max() <= 1e-9 * supported.contact_force_N.max()
    assert np.abs(hanging.sleeper_m - supported.sleeper_m).max() <= 1e-9 * np.abs(supported.sleeper_m).max()


def test_the_static_support_falls_with_the_gap_and_the_weight_still_reaches_the_ground():
    base = preset("paper")
    x = static_solution(base).x_wheels_m[0]
    supports = []
    for gap_mm in (0.0, 0.25, 0.5, 2.0):
        s = static_solution(dataclasses.replace(base, hanging_sleepers=(HangingSleeper(x, gap_mm),)))
        weight = -s.system.gravity_load.sum()
        assert abs(s.ground_reaction_N - weight) <= 1e-9 * weight
        supports.append(float(s.support_force_N[0]))
    assert supports[0] > supports[1] > supports[2] > 0.0
    assert supports[3] == 0.0  # the sleeper hangs from the rail: its gap never closes


@pytest.mark.slow
def test_the_force_on_a_hanging_sleepers_neighbours_rises_with_the_gap():
    """Converged track, Hertz, 36 km/h, no flat: the neighbours' peak ballast force rises by tens of
    per cent at a 1 mm gap (the load the hanging sleeper does not take goes to them), monotonically."""
    base = preset("converged", {"run.model": "hertz", "run.travel_m": 3.0, "run.speed_kmh": 36, "flat.depth_mm": 0})
    system = build_system(base)
    j = int(np.argmin(np.abs(system.x_sleepers_m - (_front_wheel_x_m(base) + 1.5))))
    k_b = base.foundation.ballast_stiffness_N_m
    peaks = []
    for gap_mm in (0.0, 0.5, 1.0, 2.0):
        r = simulate(dataclasses.replace(base, hanging_sleepers=(HangingSleeper(system.x_sleepers_m[j], gap_mm),)))
        compression = k_b * (r.ballast_m - r.sleeper_m)
        peaks.append(compression[:, [j - 1, j + 1]].max(axis=0))
    peaks = np.array(peaks)
    assert np.all(np.diff(peaks, axis=0) > 0)
    assert np.all(peaks[2] / peaks[0] > 1.2)


def test_hanging_sleeper_option_is_parsed_and_checked():
    parse = build_parser().parse_args
    s = scenario_from_args(parse(["run", "--hanging-sleeper", "45:1.5", "--hanging-sleeper", "30:0"]))[0]
    assert s.hanging_sleepers == (HangingSleeper(45.0, 1.5), HangingSleeper(30.0, 0.0))
    for text, message in (
        ("45", "expected X_M:GAP_MM"),
        ("45:-1", r"GAP_MM = -1.0 is invalid: expected a gap in \[0, 20\] mm"),
        ("200:1", r"X_M = 200.0 is invalid: expected a position on the rail"),
    ):
        with pytest.raises(ParameterError, match=message):
            scenario_from_args(parse(["run", "--hanging-sleeper", text]))
    with pytest.raises(ParameterError, match="two options name the same sleeper"):
        build_system(scenario_from_args(parse(["run", "--hanging-sleeper", "45:1", "--hanging-sleeper", "45.1:2"]))[0])

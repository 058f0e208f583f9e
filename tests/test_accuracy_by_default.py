"""Accurate by default: a run's automatic steps and k put its peak and minimum contact force within
0.5 % of the static wheel load of the refined run (every step 4 times shorter; twice the harmonics),
over the laws, speeds 10–200 km/h (Hertz and Model 1 up to the fastest the results claim it for,
convergence.TESTED_SPEED_MAX_KMH), deeper and sharp flats and a rough rail (the slow set's version
of benchmarks/accuracy_table.py, over the converged track and the flat's first impacts)."""

import functools

import numpy as np
import pytest

from vti.model import integrate, preset
from vti.model.convergence import ACCURACY_TARGET, TESTED_SPEED_MAX_KMH

TOLERANCE = ACCURACY_TARGET  # of the static wheel load
SPEEDS_KMH = (10.0, 36.0, 100.0, 200.0)
EXTRA = (
    ("hertz", TESTED_SPEED_MAX_KMH, ()),
    (1, TESTED_SPEED_MAX_KMH, ()),
    ("hertz", 100.0, (("flat.depth_mm", 3.0),)),
    ("hertz", 60.0, (("flat.depth_mm", 2.0), ("flat.shape", "sharp"))),
    ("hertz", 100.0, (("flat.depth_mm", 0.0), ("roughness.profile", "fra4"), ("run.travel_m", 10.0))),
)
CASES = [(law, speed, ()) for law in (1, 2, "hertz") for speed in SPEEDS_KMH] + list(EXTRA)


def _case_id(case) -> str:
    law, speed, overrides = case
    return f"{law}-{speed:g}kmh" + "".join(f"-{value}" for _, value in overrides)


@functools.cache
def _extremes(law, speed_kmh: float, overrides: tuple, refine: int = 1, k_factor: int = 1) -> np.ndarray:
    """(peak, minimum) of the integration over the first wheel's impacts, ÷ the static wheel load."""
    scenario = preset(
        "converged",
        {"run.model": law, "run.speed_kmh": speed_kmh, "run.travel_m": 5.0, "flat.depth_mm": 1.0, **dict(overrides)},
    )
    if k_factor != 1:
        scenario = scenario.with_overrides({"rail.n_harmonics": k_factor * scenario.rail.n_harmonics})
    result = integrate(scenario, refine=refine)
    static = float(np.mean(result.static_contact_force_N))
    return np.array([result.contact_force_peak_N().max(), result.contact_force_lowest_N().min()]) / static


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_default_extremes_are_within_half_a_percent_of_steps_four_times_shorter(case):
    law, speed, overrides = case
    difference = _extremes(law, speed, overrides, refine=4) - _extremes(law, speed, overrides)
    assert np.abs(difference).max() < TOLERANCE, difference


K_NOT_MET = pytest.mark.xfail(
    strict=True,
    reason="Model 2's rigid point contact meets the flat's edges with a force set by the rail's highest "
    "harmonics: its minimum moves by 1.1 % (100 km/h) and 5.8 % (200 km/h) from k = 300 to 600 (README)",
)


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=K_NOT_MET) if c[0] == 2 and c[1] >= 100 else c for c in CASES],
    ids=[_case_id(c) for c in CASES],
)
def test_default_extremes_are_within_half_a_percent_of_twice_the_harmonics(case):
    law, speed, overrides = case
    difference = _extremes(law, speed, overrides, k_factor=2) - _extremes(law, speed, overrides)
    assert np.abs(difference).max() < TOLERANCE, difference


PHASE_CASES = ((36.0, ()), (30.0, (("flat.shape", "sharp"),)))


@pytest.mark.slow
@pytest.mark.parametrize(
    "case", PHASE_CASES, ids=[f"{v:g}kmh" + "".join(f"-{x}" for _, x in o) for v, o in PHASE_CASES]
)
def test_hertz_extremes_do_not_move_with_where_the_wheels_path_turns_between_steps(case):
    """Hertz where the wheel follows the rolling path over a 1 mm flat: with the record step scaled
    by 0.9, 1 and 1.1 (the same rules; the path's turn falls elsewhere in its step) the peak and the
    minimum stay within 0.3 % of the static load of the run with every step 8 times shorter. Without
    the finer steps at the turn (step_schedule.TURN_SUBSTEP_FACTOR) they moved by up to 0.82 % (36 km/h)
    and 0.51 % (the sharp flat at 30 km/h)."""
    from vti.model.timestep import automatic_time_step

    speed, overrides = case
    scenario = preset(
        "converged",
        {"run.model": "hertz", "run.speed_kmh": speed, "run.travel_m": 5.0, "flat.depth_mm": 1.0, **dict(overrides)},
    )
    fine = integrate(scenario, refine=8, long_steps=False)
    static = float(np.mean(fine.static_contact_force_N))
    reference = np.array([fine.contact_force_peak_N().max(), fine.contact_force_lowest_N().min()])
    dt = automatic_time_step(scenario)
    for scale in (0.9, 1.0, 1.1):
        run = integrate(scenario, dt_s=scale * dt, long_steps=False)
        extremes = np.array([run.contact_force_peak_N().max(), run.contact_force_lowest_N().min()])
        assert np.abs(extremes - reference).max() / static < 0.003, (scale, (extremes - reference) / static)

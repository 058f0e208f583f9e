"""Contact force against speed: one scenario run at a row of speeds over a short travel.

A wheel flat's impact grows with speed, and at some speed the wheel leaves the rail after it (the
minimum contact force reaches zero for Hertz, goes negative for Model 1's spring and Model 2's
constraint). `speed_points` runs `scenario` once per speed, each over `travel_m` (the flat's first
impacts: by default 4 m, the first impact at `flat.first_impact_m` = 1 m and the second one wheel
circumference, 2.64 m, later), and keeps the extremes of the contact force over all four wheels and
the whole run. Everything else of the scenario (model, track, zones, roughness and its seed) stays.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from .convergence import accuracy_limits
from .cost import RunCost, estimate_cost
from .parameters import Scenario
from .result import Result
from .simulate import simulate

SPEEDS_KMH = (5.0, *(float(v) for v in range(10, 201, 10)))  # 5, 10, 20, ..., 200 km/h
TRAVEL_M = 4.0  # the car body's travel per speed [m]


@dataclass(frozen=True)
class SpeedPoint:
    """The extremes of one run's contact forces (all wheels, the whole run), compression positive [N]."""

    speed_kmh: float
    contact_force_peak_N: float
    contact_force_min_N: float
    static_contact_force_N: float  # the largest static wheel load at the start
    contact_loss: bool  # some wheel left the rail (`Result.contact_loss`)
    wheel_of_peak: int  # 1..4
    accuracy_limits: tuple = ()  # why the extremes may lie beyond the accuracy target (`convergence.accuracy_limits`)


def speed_scenario(scenario: Scenario, speed_kmh: float, travel_m: float = TRAVEL_M) -> Scenario:
    """`scenario` at `speed_kmh` over `travel_m` (raises `ParameterError` if that is invalid)."""
    return scenario.with_overrides({"run.speed_kmh": float(speed_kmh), "run.travel_m": float(travel_m)})


def speed_point(result: Result) -> SpeedPoint:
    """The contact-force extremes of one run."""
    peaks = result.contact_force_peak_N()
    peak_wheel = int(np.argmax(peaks))
    return SpeedPoint(
        speed_kmh=float(result.scenario.run.speed_kmh),
        contact_force_peak_N=float(peaks.max()),
        contact_force_min_N=float(result.contact_force_lowest_N().min()),
        static_contact_force_N=float(np.max(result.static_contact_force_N)),
        contact_loss=bool(result.contact_loss.any()),
        wheel_of_peak=peak_wheel + 1,
        accuracy_limits=tuple(accuracy_limits(result.scenario)),
    )


def speed_costs(scenario: Scenario, speeds_kmh=SPEEDS_KMH, travel_m: float = TRAVEL_M) -> list[RunCost]:
    """The estimated cost of each speed's run (`vti.model.cost`), before any runs."""
    return [estimate_cost(speed_scenario(scenario, v, travel_m)) for v in speeds_kmh]


def run_speed_point(
    scenario: Scenario, speed_kmh: float, travel_m: float = TRAVEL_M, progress: Callable | None = None
) -> SpeedPoint:
    """Run `scenario` at one speed over `travel_m` and keep its extremes. `progress(steps_done, n_steps)` is
    passed to the run (`simulate`), about a hundred times a run: an exception it raises ends the run there."""
    point = speed_point(simulate(speed_scenario(scenario, speed_kmh, travel_m), progress=progress))
    return replace(point, speed_kmh=float(speed_kmh))  # as asked, not as km/h → m/s → km/h rounds it


def speed_points(
    scenario: Scenario, speeds_kmh=SPEEDS_KMH, travel_m: float = TRAVEL_M, progress: Callable | None = None
) -> Iterator[SpeedPoint]:
    """One `SpeedPoint` per speed, in the given order, as each run finishes (`run_speed_point`)."""
    for speed in speeds_kmh:
        yield run_speed_point(scenario, speed, travel_m, progress)

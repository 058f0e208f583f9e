"""How far a result is from its converged answer: an a-priori figure, and a measured check.

The a-priori figure is the average-acceleration rule's period error, (ω dt)²/12, of the fastest
time scale the automatic step resolves (contact mode, flat passage, sleeper bay, roughness),
a lower bound on what the step costs in accuracy; it says nothing about the rail basis. The
check (`vti run --check-convergence`) measures instead: it reruns the scenario at half the time
step and at twice k and reports how much the peak and the minimum contact force move, relative
to the static wheel load, the measure the accuracy targets are stated in (docs/model.md, Resolution).
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import Scenario
from .timestep import coarse_time_scales, resolved_time_scales


def _worst_period_error(scales: dict, dt_s: float) -> tuple[float, str | None]:
    worst, what = 0.0, None
    for name, duration_s in scales.items():
        error = (2 * math.pi * dt_s / duration_s) ** 2 / 12
        if error > worst:
            worst, what = error, name
    return worst, what


def a_priori_error(result) -> dict:
    """{method, relative, time_scale}: the largest period error of the resolved time scales at dt; a
    two-rate run (step_schedule.py) adds the same for its long step and the scales it resolves."""
    worst, what = _worst_period_error(resolved_time_scales(result.scenario), result.dt_s)
    out = {"method": "a priori: period error (ω·dt)²/12 of the fastest resolved time scale",
           "relative": worst, "time_scale": what}  # fmt: skip
    coarse_dt = result.info.get("coarse_dt_s")
    if coarse_dt:
        worst, what = _worst_period_error(coarse_time_scales(result.scenario), coarse_dt)
        out["long_steps"] = {"dt_s": coarse_dt, "relative": worst, "time_scale": what}
        out["relative"] = max(out["relative"], worst)
    return out


def _extremes(result) -> tuple[float, float, float]:
    force = result.contact_force_N
    static = float(np.mean(result.static_contact_force_N))
    return float(force.max()), float(force.min()), static


def check_convergence(scenario: Scenario, result, simulate) -> dict:
    """Rerun at dt/2 and at 2k; the differences of the peak and minimum contact force / static load."""
    peak, low, static = _extremes(result)
    checks = {
        "half_dt": scenario.with_overrides({"run.dt_s": result.dt_s / 2}),
        "double_k": scenario.with_overrides({"run.dt_s": result.dt_s, "rail.n_harmonics": 2 * scenario.rail.n_harmonics}),
    }  # fmt: skip
    out = {"method": "measured: reruns at dt/2 and at 2k (differences relative to the static wheel load)"}
    for name, refined in checks.items():
        other = simulate(refined)
        peak_r, low_r, _ = _extremes(other)
        out[name] = {
            "dt_s": float(other.dt_s),
            "n_harmonics": refined.rail.n_harmonics,
            "peak_force_difference": (peak_r - peak) / static,
            "min_force_difference": (low_r - low) / static,
        }
    out["relative"] = max(abs(v) for name in checks for k, v in out[name].items() if k.endswith("difference"))
    return out

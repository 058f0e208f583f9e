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

from .contact_laws import contact_law
from .foundation import n_sleepers
from .parameters import Scenario
from .rail_matrices import resolves_sleeper_spacing
from .timestep import FLAT_PASSAGE, coarse_time_scales, contact_period_s, resolved_time_scales, rigid_jump_ratio

# Model 2's force at the flat's edges against the rail's resolution: the minimum's distance from
# k → ∞ per unit of the jump ratio J (timestep.rigid_jump_ratio) at the converged k = 2l/l_s,
# falling as 1/k². The largest figure per unit of J measured (150 and 200 km/h, k = 300–2400,
# benchmarks/README.md), so that it is an upper bound: at 100 km/h and below it states up to twice
# the distance. Stated only where k resolves the sleeper spacing, as the fit does.
RIGID_EDGE_ERROR_PER_JUMP = 1.05e-3
ACCURACY_TARGET = 0.005  # of the static wheel load: the peak and the minimum contact force (docs/model.md)
HARMONICS_PER_SLEEPER = 2  # the converged k: shortest wavelength l/k half the sleeper spacing (docs/model.md)
# The fastest speed the automatic steps' accuracy is tested at (tests/test_accuracy_by_default.py, Hertz and
# Model 1; Model 2's flat-edge estimate is over the target from 48 km/h at the converged k anyway).
TESTED_SPEED_MAX_KMH = 250.0


def _worst_period_error(scales: dict, dt_s: float) -> tuple[float, str | None]:
    worst, what = 0.0, None
    for name, duration_s in scales.items():
        error = (2 * math.pi * dt_s / duration_s) ** 2 / 12
        if error > worst:
            worst, what = error, name
    return worst, what


def a_priori_error(result) -> dict:
    """{method, relative, time_scale}: the largest period error over the time scales each of the run's
    steps resolves. The record step resolves the record's scales, except the flat's passage where the
    impact's substeps take it (`impact`); a two-rate run (step_schedule.py) adds its long step and
    the scales it resolves (`long_steps`), and the ring-down's substeps with the contact mode where
    they resolve it (`ring_down`). `relative` and `time_scale` are the worst of them all. A rigid
    contact on a flat wheel adds `rigid_edges`, its extremes' distance from k → ∞ relative to the
    static wheel load."""
    scenario, info = result.scenario, result.info
    record = resolved_time_scales(scenario)
    parts = {}
    if info.get("impact_dt_s") and FLAT_PASSAGE in record:  # the whole passage is on impact steps
        parts["impact"] = (info["impact_dt_s"], {FLAT_PASSAGE: record.pop(FLAT_PASSAGE)})
    if info.get("coarse_dt_s"):
        parts["long_steps"] = (info["coarse_dt_s"], coarse_time_scales(scenario))
    if info.get("ring_down_dt_s"):  # the contact mode, left to the ring-down's substeps (timestep.substeps)
        parts["ring_down"] = (info["ring_down_dt_s"], {"contact mode period": contact_period_s(scenario)})
    worst, what = _worst_period_error(record, result.dt_s)
    out = {"method": "a priori: period error (ω·dt)²/12 of the fastest time scale each step resolves",
           "relative": worst, "time_scale": what}  # fmt: skip
    for name, (dt_s, scales) in parts.items():
        error, scale = _worst_period_error(scales, dt_s)
        out[name] = {"dt_s": dt_s, "relative": error, "time_scale": scale}
        if error > out["relative"]:
            out["relative"], out["time_scale"] = error, scale
    limits = accuracy_limits(scenario)
    out.update(within_target=not limits, target_relative=ACCURACY_TARGET, limits=limits)
    edges = _rigid_edge_error(scenario)
    if edges is not None:
        out["rigid_edges"] = {
            "relative": edges,
            "what": "Model 2's force at the flat's edges against the rail's k",
            "target_relative": ACCURACY_TARGET,
            "n_harmonics_for_target": rigid_edge_k_for(scenario, ACCURACY_TARGET),
        }
    return out


def converged_n_harmonics(scenario: Scenario) -> int:
    """k = 2l/l_s: the rail resolves the bending between sleepers (HARMONICS_PER_SLEEPER)."""
    return HARMONICS_PER_SLEEPER * n_sleepers(scenario.rail, scenario.foundation)


def accuracy_limits(scenario: Scenario) -> list[str]:
    """Why a run of `scenario` may lie further than ACCURACY_TARGET from its converged answer, one
    sentence per reason, each naming the option it comes from; empty where the defaults' tested
    accuracy holds (the automatic step, the converged k, speeds up to TESTED_SPEED_MAX_KMH, Model 2's
    flat edges within the target)."""
    run, out = scenario.run, []
    if run.dt_s is not None:
        out.append(f"a fixed time step (run.dt_s = {run.dt_s * 1e3:.4g} ms), not the automatic one")
    k, converged_k = scenario.rail.n_harmonics, converged_n_harmonics(scenario)
    if k < converged_k:
        out.append(f"k = {k} below 2l/l_s = {converged_k} (rail.n_harmonics): sleeper bays not resolved")
    if run.speed_kmh > TESTED_SPEED_MAX_KMH:
        out.append(f"{run.speed_kmh:g} km/h above the {TESTED_SPEED_MAX_KMH:g} km/h tested (run.speed_kmh)")
    edges = _rigid_edge_error(scenario)
    if edges is not None and edges > ACCURACY_TARGET:
        out.append(f"Model 2's flat edges up to {100 * edges:.2g} % off (rail.n_harmonics ≥ "
                   f"{rigid_edge_k_for(scenario, ACCURACY_TARGET)} for {100 * ACCURACY_TARGET:.2g} %)")  # fmt: skip
    return out


def accuracy_sentence(limits: list[str]) -> str:
    """`accuracy_limits` as one sentence for a reader: the target met, or why not."""
    target = f"{100 * ACCURACY_TARGET:.2g} % of the static load"
    if not limits:
        return f"peak and min force within {target} of the converged answer (as tested)"
    return f"not known to be within {target}: " + "; ".join(limits)


def rigid_edge_k_for(scenario: Scenario, relative: float) -> int:
    """The smallest k at which the `rigid_edges` estimate is at most `relative` (the rail's own k if it
    already is): the estimate falls as 1/k², so k·√(estimate/relative)."""
    k = scenario.rail.n_harmonics
    edges = _rigid_edge_error(scenario)
    if edges is None or edges <= relative:
        return k
    return math.ceil(k * math.sqrt(edges / relative))


def _rigid_edge_error(scenario: Scenario) -> float | None:
    """The estimate of RIGID_EDGE_ERROR_PER_JUMP for a rigid contact on a flat wheel and a rail that
    resolves the sleeper spacing (None otherwise)."""
    rail = scenario.rail
    if not contact_law(scenario.run.model).rigid or scenario.flat.depth_m == 0 or scenario.run.speed_m_s == 0:
        return None
    if not resolves_sleeper_spacing(rail, n_sleepers(rail, scenario.foundation)):
        return None
    k, converged_k = scenario.rail.n_harmonics, converged_n_harmonics(scenario)
    return RIGID_EDGE_ERROR_PER_JUMP * rigid_jump_ratio(scenario) * (converged_k / k) ** 2


def _extremes(result) -> tuple[float, float, float]:
    static = float(np.mean(result.static_contact_force_N))
    return float(result.contact_force_peak_N().max()), float(result.contact_force_lowest_N().min()), static


def check_convergence(scenario: Scenario, result) -> dict:
    """Rerun with every step halved and at 2k; the differences of the peak and minimum contact force /
    static load. An automatic step keeps its schedule (step_schedule.py): the fine, long and impact
    steps are all halved, and the 2k rerun takes the same steps as `result`. `within_target` as in
    `a_priori_error`, and the reruns' differences within the target too."""
    from .simulate import integrate  # simulate imports this module's a-priori estimate

    peak, low, static = _extremes(result)
    given = scenario.run.dt_s is not None
    checks = {
        "half_dt": (scenario.with_overrides({"run.dt_s": result.dt_s / 2}) if given else scenario, 1 if given else 2),
        "double_k": (scenario.with_overrides({"rail.n_harmonics": 2 * scenario.rail.n_harmonics}), 1),
    }
    out = {"method": "measured: reruns with the steps halved and at 2k (differences relative to the static wheel load)"}
    for name, (refined, refine) in checks.items():
        other = integrate(refined, refine=refine)
        peak_r, low_r, _ = _extremes(other)
        out[name] = {
            "dt_s": float(other.dt_s),
            "n_harmonics": refined.rail.n_harmonics,
            "peak_force_difference": (peak_r - peak) / static,
            "min_force_difference": (low_r - low) / static,
        }
    out["relative"] = max(abs(v) for name in checks for k, v in out[name].items() if k.endswith("difference"))
    limits = accuracy_limits(scenario)  # what the reruns cannot vouch for (k = 20 is no nearer k → ∞ than 10)
    if out["relative"] > ACCURACY_TARGET:
        limits.append(f"the reruns moved the extremes by {100 * out['relative']:.2g} % of the static load")
    out.update(within_target=not limits, target_relative=ACCURACY_TARGET, limits=limits)
    return out

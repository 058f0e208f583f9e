"""The time step: chosen from the excitation and the resolved frequencies, or checked when given.

Newmark's average-acceleration rule is unconditionally stable for a linear time-invariant
system, so the step is set by accuracy: enough steps per wheel-flat passage (L_f / V), per
sleeper bay (l_s / V), per period of the wheel-on-contact mode, and per shortest roughness
wavelength. A step that would jump over a flat's passage or a sleeper bay is refused.
"""

from __future__ import annotations

import math

from .contact_laws import HERTZ, contact_law
from .errors import ParameterError
from .flat_trajectory import falling_curvature_max_1_m
from .foundation import n_sleepers
from .irregularity import flat_curvature_jump_1_m
from .parameters import Scenario, flat_chord_length_m
from .rail_matrices import resolves_sleeper_spacing

STEPS_PER_FLAT = 7  # automatic choice
STEPS_PER_BAY = 24
STEPS_PER_CONTACT_PERIOD = 24
STEPS_PER_ROUGHNESS_WAVELENGTH = 12
MIN_STEPS_PER_FLAT = 4  # below this a given dt is refused
MIN_STEPS_PER_BAY = 4
MAX_DT_S = 2e-3  # also the step of a run at rest (V = 0)
# The impact itself (the flat's passage, a flight's landing) needs finer steps than the record's for
# its peak and minimum force to settle within 0.5 % of the static load (benchmarks/accuracy_table.py):
# they are taken as substeps between record rows (step_schedule.py). Per contact period, and per
# flat passage: on Hertz's stiff contact a landing at line speed is as sharp as the passage is short;
# the rigid contact's force jumps where the flat's curvature does.
IMPACT_STEPS_PER_CONTACT_PERIOD = 96
IMPACT_STEPS_PER_FLAT = {"spring": 28, "hertz": 112, "rigid": 56}
IMPACT_STEPS_PER_CONTACT_PERIOD_RIGID = 192
# The rolling wheel's centre turns from falling to rising where it pivots over the flat (a kink of
# its path for a sharp flat): on Hertz's stiff contact the error of a step across that turn grows
# with dt · (the centre's velocity swing V·L_f/R); the step keeps it to this fraction of the static
# compression (deep and sharp flats at speed: their landing peaks moved by ±1.4 % of the static load
# with the step's phase at the rules above alone, benchmarks/README.md).
IMPACT_KINK_COMPRESSION_FRACTION = 0.5
# The rigid contact meets each jump of the flat's curvature with a jump of its force, which the rail's
# highest retained bending mode (period T_k) carries away; taken exactly within its step
# (curvature_jumps.py), the extremes still move with how finely the steps resolve that mode, in
# proportion to the jump of the wheel's inertia force M_w·V²·Δd″ against the static load (J, 21 for a
# 1 mm flat at 100 km/h). The step is RIGID_JUMP_RAIL_PERIODS · T_k / J.
RIGID_JUMP_RAIL_PERIODS = 2.0
RECORD_ROUNDING_LOSS = 0.1  # automatic_time_step
FLAT_PASSAGE = "wheel-flat passage (L_f / V)"  # the name of that time scale


def static_wheel_load_N(scenario: Scenario) -> float:
    """The vehicle's weight shared by its four wheels."""
    return scenario.vehicle.total_mass_kg * scenario.run.gravity_m_s2 / 4


def contact_mode_stiffness_N_m(scenario: Scenario) -> float:
    """The stiffness the wheel bounces on: Model 1's contact spring, Hertz linearised at the static
    wheel load (1.5 P^{1/3}/G), or for a rigid contact the rail pad."""
    run, v = scenario.run, scenario.vehicle
    law = contact_law(run.model)
    if law.rigid:
        return scenario.foundation.pad_stiffness_N_m
    if law.code == HERTZ:
        return 1.5 * max(static_wheel_load_N(scenario), 1.0) ** (1 / 3) / law.flexibility(v)
    return v.contact_stiffness_N_m


def contact_period_s(scenario: Scenario) -> float:
    """The period of the wheel bouncing on its contact (`contact_mode_stiffness_N_m`)."""
    return 2 * math.pi * math.sqrt(scenario.vehicle.wheel_mass_kg / contact_mode_stiffness_N_m(scenario))


def _limits(scenario: Scenario) -> dict[str, tuple[float, float]]:
    """{what: (time it takes [s], automatic steps over it)} for each time scale that must be resolved."""
    run, v, f = scenario.run, scenario.vehicle, scenario.foundation
    speed = run.speed_m_s
    scales = {"contact mode period": (contact_period_s(scenario), STEPS_PER_CONTACT_PERIOD)}
    if speed > 0:
        scales["sleeper bay passage (l_s / V)"] = (f.sleeper_spacing_m / speed, STEPS_PER_BAY)
        if scenario.flat.depth_m > 0:
            chord = flat_chord_length_m(scenario.flat.depth_m, v.wheel_radius_m)
            scales[FLAT_PASSAGE] = (chord / speed, STEPS_PER_FLAT)
        if scenario.roughness.profile != "none":
            scales["shortest roughness wavelength / V"] = (
                scenario.roughness.wavelength_min_m / speed,
                STEPS_PER_ROUGHNESS_WAVELENGTH,
            )
    return scales


def _substeps_resolve_contact_mode(scenario: Scenario) -> bool:
    """Whether the record step may leave the contact mode to substeps: on a smooth rail only an impact
    excites a stiff contact's mode (`_coarse_limits`), and with a flat the impact and its ring-down
    take them (`substeps`)."""
    return (
        "contact mode period" not in _coarse_limits(scenario)
        and scenario.run.speed_m_s > 0
        and scenario.flat.depth_m > 0
    )


def _record_limits(scenario: Scenario) -> dict[str, tuple[float, float]]:
    """`_limits` without the contact mode where substeps resolve it (`_substeps_resolve_contact_mode`)."""
    limits = _limits(scenario)
    if _substeps_resolve_contact_mode(scenario):
        limits.pop("contact mode period")
    return limits


def uniform_time_step(scenario: Scenario) -> float:
    """The largest step that resolves every time scale of `scenario` with its automatic step count,
    taken throughout: the step of a run given one `run.dt_s` (model comparisons share it)."""
    return min([MAX_DT_S] + [duration / n for duration, n in _limits(scenario).values()])


def automatic_time_step(scenario: Scenario) -> float:
    """The record step of an automatic run: `uniform_time_step`, or longer where the impact's and the
    ring-down's substeps resolve the contact mode (`substeps`). There it is shortened to a whole number
    of ring-down steps (exactly STEPS_PER_CONTACT_PERIOD per period, not up to one more per row) when
    that costs less than RECORD_ROUNDING_LOSS of it and a long step still spans two rows."""
    dt = min([MAX_DT_S] + [duration / n for duration, n in _record_limits(scenario).values()])
    if _substeps_resolve_contact_mode(scenario):
        ring_down = contact_period_s(scenario) / STEPS_PER_CONTACT_PERIOD
        rounded = math.floor(dt / ring_down + 1e-9) * ring_down
        if rounded >= (1 - RECORD_ROUNDING_LOSS) * dt and coarse_time_step(scenario) >= 2 * rounded:
            dt = rounded
    return dt


def _coarse_limits(scenario: Scenario) -> dict[str, tuple[float, float]]:
    """`_limits` without the flat and, for Hertz and the rigid contact on a smooth rail, without the
    contact mode, which only an impact excites there: what the long steps away from a flat's passages
    resolve. (Model 1's soft spring keeps its slow mode: 24 steps of it are no finer than the flat's.)"""
    limits = _limits(scenario)
    limits.pop(FLAT_PASSAGE, None)
    law = contact_law(scenario.run.model)
    if (law.code == HERTZ or law.rigid) and scenario.roughness.profile == "none":
        limits.pop("contact mode period")
    return limits


def coarse_time_step(scenario: Scenario) -> float:
    """The step away from a flat's passages (step_schedule.py)."""
    return min([MAX_DT_S] + [duration / n for duration, n in _coarse_limits(scenario).values()])


def coarse_time_scales(scenario: Scenario) -> dict[str, float]:
    """{time scale: its duration [s]} of every scale the long steps resolve."""
    return {what: duration for what, (duration, _) in _coarse_limits(scenario).items()}


def impact_time_step(scenario: Scenario) -> float:
    """The largest step that resolves a flat's impact: IMPACT_STEPS_PER_CONTACT_PERIOD per contact
    period and IMPACT_STEPS_PER_FLAT per passage of the flat (by law); for Hertz also the turn of the
    wheel centre's path over the flat (IMPACT_KINK_COMPRESSION_FRACTION)."""
    law = contact_law(scenario.run.model)
    kind = "rigid" if law.rigid else ("hertz" if law.code == HERTZ else "spring")
    per_period = IMPACT_STEPS_PER_CONTACT_PERIOD_RIGID if law.rigid else IMPACT_STEPS_PER_CONTACT_PERIOD
    steps = [contact_period_s(scenario) / per_period]
    speed, v = scenario.run.speed_m_s, scenario.vehicle
    if speed > 0 and scenario.flat.depth_m > 0:
        chord = flat_chord_length_m(scenario.flat.depth_m, v.wheel_radius_m)
        steps.append(chord / speed / IMPACT_STEPS_PER_FLAT[kind])
        if law.code == HERTZ:
            compression = law.flexibility(v) * static_wheel_load_N(scenario) ** (2 / 3)
            swing = speed * chord / v.wheel_radius_m
            steps.append(IMPACT_KINK_COMPRESSION_FRACTION * compression / swing)
        if law.rigid:
            steps.append(RIGID_JUMP_RAIL_PERIODS * top_rail_mode_period_s(scenario.rail) / rigid_jump_ratio(scenario))
    return min(steps)


def rigid_jump_ratio(scenario: Scenario) -> float:
    """J = M_w V² Δd″ / P_0: the jump of the wheel's inertia force at the radial flat's edges against the
    static wheel load, which a rigid contact meets with a jump of its force."""
    v = scenario.vehicle
    jump_N = v.wheel_mass_kg * scenario.run.speed_m_s**2 * flat_curvature_jump_1_m(scenario.flat, v.wheel_radius_m)
    return jump_N / static_wheel_load_N(scenario)


def follow_ratio(scenario: Scenario) -> float:
    """M_w V² κ / P_0, κ the rolling path's largest curvature as it falls into the flat
    (flat_trajectory.falling_curvature_max_1_m): the downward pull the wheel's inertia needs to follow
    the path against the static wheel load. Below about 1 the wheel keeps contact over the flat (its
    least force is roughly P_0 (1 − ratio)); well above it, it flies."""
    v = scenario.vehicle
    curvature = falling_curvature_max_1_m(scenario.flat, v.wheel_radius_m)
    return v.wheel_mass_kg * scenario.run.speed_m_s**2 * curvature / static_wheel_load_N(scenario)


def top_rail_mode_period_s(rail) -> float:
    """The period of the rail's highest retained bending mode, EI κ_k⁴ against its mass (κ_k = 2πk/l)."""
    kappa = 2 * math.pi * rail.n_harmonics / rail.length_m
    return 2 * math.pi / (kappa**2 * math.sqrt(rail.bending_stiffness_N_m2 / rail.mass_per_length_kg_m))


def substeps(scenario: Scenario, dt_s: float) -> tuple[int, int]:
    """(ring-down, impact) Newmark steps per record row of `dt_s`. Ring-down rows take
    STEPS_PER_CONTACT_PERIOD per contact period where the record step leaves the contact mode to
    them; impact rows (a flat's passage and what follows, step_schedule.py) take steps of
    `impact_time_step`, but only where the rail resolves the sleeper spacing: the paper's k = 10 is
    not converged in k, and a finer step would not make it so."""
    ring = 1
    if _substeps_resolve_contact_mode(scenario):
        ring = max(1, math.ceil(dt_s * STEPS_PER_CONTACT_PERIOD / contact_period_s(scenario) - 1e-9))
    if not resolves_sleeper_spacing(scenario.rail, n_sleepers(scenario.rail, scenario.foundation)):
        return ring, ring
    impact = max(1, math.ceil(dt_s / impact_time_step(scenario) - 1e-9))
    return ring, max(ring, impact)


def checked_time_step(scenario: Scenario) -> float:
    """The run's dt (automatic if None), refused with a clear error if it cannot resolve the excitation."""
    dt = scenario.run.dt_s
    if dt is None:
        return automatic_time_step(scenario)
    minimum = {"sleeper bay passage (l_s / V)": MIN_STEPS_PER_BAY, FLAT_PASSAGE: MIN_STEPS_PER_FLAT}
    for what, (duration, _) in _limits(scenario).items():
        if what in minimum and dt > duration / minimum[what]:
            raise ParameterError(
                f"run.dt_s = {dt!r} is invalid: it takes fewer than {minimum[what]} steps over one {what} "
                f"= {duration:.4g} s; expected 0 < dt <= {duration / minimum[what]:.3g} s "
                f"(automatic choice: {automatic_time_step(scenario):.3g} s)"
            )
    if dt > 10 * MAX_DT_S:
        raise ParameterError(
            f"run.dt_s = {dt!r} is invalid: expected 0 < dt <= {10 * MAX_DT_S} s, "
            "beyond which the vehicle's own modes are no longer integrated accurately"
        )
    return float(dt)


def resolved_time_scales(scenario: Scenario) -> dict[str, float]:
    """{time scale: its duration [s]} of every scale the record step must resolve (`_record_limits`)."""
    return {what: duration for what, (duration, _) in _record_limits(scenario).items()}

"""Model 2's force jumps where the flat's curvature does: each jump is taken exactly within its step.

The rigid contact's force carries the wheel's inertia M_w r̈, and a radial flat's r̈ jumps at its
edges. Newmark's average-acceleration rule integrates r̈ over a step as the mean of its two end
values, which misses the step's change of ṙ by a share of the jump whenever an edge falls inside
the step: the extremes then move with where the edges fall between the steps and converge only in
proportion to dt. The step that holds an edge ends instead on the r̈ whose mean with the start's is
exactly that change,

    r̈_used = 2 (ṙ_end − ṙ_start) / h − r̈_start,

and the loop then restarts the accelerations at the true r̈_end (step_loop: `restart_at_jump`).
Positions and velocities are continuous there and only the rail and the wheels carry inertia at
the contact, so the restart moves the contact forces by δμ = (diag(1/M_w) + Φᵀ M_r⁻¹ Φ)⁻¹ δr̈ and
the rail's accelerations by −M_r⁻¹ Φ δμ (docs/model.md, "Model 2's curvature jumps").
"""

from __future__ import annotations

import numpy as np

from .contact_laws import contact_law
from .irregularity import flat_curvature_jumps_s
from .parameters import Scenario


def rigid_jump_times_s(scenario: Scenario, duration_s: float) -> np.ndarray:
    """When the flat's curvature jumps under its wheel in (0, duration_s], for a rigid contact on a
    radial flat (the only flat Model 2 takes); empty for every other run."""
    if not contact_law(scenario.run.model).rigid or scenario.flat.rolling_for(scenario.run.model):
        return np.zeros(0)
    run = scenario.run
    return flat_curvature_jumps_s(scenario.flat, scenario.vehicle.wheel_radius_m, run.speed_m_s, duration_s)


def jumps_within_steps(
    spans: tuple[np.ndarray, np.ndarray], grid_dt_s: float, jump_times_s: np.ndarray, wheel: int, rd, rdd
) -> tuple[np.ndarray, np.ndarray]:
    """(r̈ the loop uses, the restart δr̈) on the excitation grid, for wheel `wheel`'s jumps at
    `jump_times_s`: `spans` = (start, end) grid indices of every step (step_schedule.RunPlan.step_spans),
    `rd`, `rdd` ṙ and r̈ on the grid (valid where steps start and end). The restart is zero where no
    step ends on a jump; the other wheels and steps keep their r̈."""
    starts, ends = spans
    used, restart = rdd.copy(), np.zeros_like(rdd)
    if jump_times_s.size == 0 or ends.size == 0:
        return used, restart
    holding = np.searchsorted(ends * grid_dt_s, jump_times_s, side="left")
    for i in np.unique(holding[holding < ends.size]):
        a, b = starts[i], ends[i]
        h = (b - a) * grid_dt_s
        used[b, wheel] = 2.0 * (rd[b, wheel] - rd[a, wheel]) / h - rdd[a, wheel]
        restart[b, wheel] = rdd[b, wheel] - used[b, wheel]
    return used, restart

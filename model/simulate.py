"""The pipeline of one run: build the system, solve the static start, integrate, assemble a Result.

`simulate(scenario)` only chains the stages; each stage is callable on its own.
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import contact
from . import foundation as fnd
from .contact_laws import HERTZ, contact_law
from .curvature_jumps import jumps_within_steps, rigid_jump_times_s
from .errors import DivergenceError, ParameterError
from .irregularity import rail_profile, wheel_irregularities
from .parameters import Scenario
from .result import Result
from .static import static_solution
from .step_kernels import to_predictors
from .step_loop import DIVERGED, NO_CONTACT_CONVERGENCE, OK, Excitation, LoopState, Record, advance_steps
from .step_schedule import RING_CONTACT_PERIODS, convert_predictors, impact_contact_periods, run_plan
from .stepping import Stepper, build_stepper
from .system import System, build_system, check_fits_in_memory
from .timestep import checked_time_step
from .vehicle import WHEELS, wheel_positions

PROGRESS_CHUNKS = 100  # a run with a progress callback reports about this many times
BLOWUP_RAIL_M = 0.5  # a rail displacement this large means the integration diverged
STATIC_SAG_LIMIT_M = 0.1  # a static deflection this large is outside any linear track model


def initial_state(system: System, scenario: Scenario, r0, rd0, model: int, rdd0=None):
    """Static equilibrium at x0 with the wheels moving with the static rail (docs/model.md, Initial state).

    Returns full coordinates, velocities and accelerations (Model 1 layout), the accelerations
    from the equations of motion at t = 0.
    """
    static = static_solution(scenario, irregularity_m=r0, system=system, model=model)
    u = static.coordinates
    v = np.zeros_like(u)
    x_w = static.x_wheels_m
    speed = scenario.run.speed_m_s
    w = list(WHEELS)
    v[w] = speed * system.rail_basis_at(x_w, derivative=1) @ static.rail_coords + rd0
    if not contact_law(model).rigid:
        # u solves K u = F for this very K and F (gravity and the irregularity at x_w), so
        # M a = F − C v − K u leaves the damping forces of the initial velocities; those are the
        # wheels' alone, which only the vehicle's (primary) dampers see (contacts have none)
        a = np.zeros_like(u)
        a[:10] = -(system.vehicle_damping @ v[:10]) / system.vehicle_mass
        return static, u, v, a
    # Model 2: Lᵀ M L q̈ = Lᵀ(F − C ẏ − K y − M(2L̇q̇ + L̈q + s̈)), with y, ẏ the full coordinates
    # above; Lᵀ M L is diagonal plus the wheels' rank-4 term, inverted by the Woodbury identity.
    M, C, K = system.full_matrices(x_w, contact_stiffness_N_m=0.0)
    dK, dF = system.hanging.closed_terms(system.hanging_vectors, static.support_force_N > 0)
    K += dK  # a new array (System.full_matrices)
    mass = np.diag(M)
    keep = contact.kept_dofs(system)
    W = contact.wheel_rows(system, x_w)
    known_wheel_acc = (
        2 * contact.wheel_rows(system, x_w, 1, speed) @ v[keep]
        + contact.wheel_rows(system, x_w, 2, speed) @ u[keep]
        + (0.0 if rdd0 is None else rdd0)
    )
    residual = system.gravity_load + dF - C @ v - K @ u
    residual[w] -= mass[w] * known_wheel_acc
    rhs = residual[keep] + W.T @ residual[w]
    d_inv = 1.0 / mass[keep]
    small = np.diag(1.0 / mass[w]) + (W * d_inv) @ W.T
    a_red = d_inv * rhs - d_inv * (W.T @ np.linalg.solve(small, W @ (d_inv * rhs)))
    a = np.zeros_like(u)
    a[keep] = a_red
    return static, u, v, a


def _rail_at_sleepers(system: System, layout, rail_natural: np.ndarray) -> np.ndarray:
    """The rail's value at each sleeper (Φ_s z, z in natural order) in the foundation layout, (2h,)."""
    return np.ascontiguousarray(layout.to_layout(system.sleeper_basis @ rail_natural).reshape(-1))


def _loop_state(system: System, stepper: Stepper, u, v, a, mu0) -> LoopState:
    """(u, v, a) in full coordinates → the loop's predictor-form state in its layouts."""
    dt, order, layout = stepper.dt_s, stepper.rail.order, stepper.layout
    rows = stepper.vehicle_rows
    vh, ah = to_predictors(u, v, a, dt)

    def foundation(x):
        return np.ascontiguousarray(layout.to_layout(x[system.foundation].reshape(2, -1)).reshape(2, -1))

    def layer_nodes(x):
        if system.n_layers == 0:
            return np.zeros((0, 2 * layout.h))
        nodes = x[system.layer_nodes].reshape(system.n_layers, -1)
        return np.ascontiguousarray(layout.to_layout(nodes).reshape(system.n_layers, -1))

    return LoopState(
        u_z=np.ascontiguousarray(u[system.rail][order]),
        vh_z=np.ascontiguousarray(vh[system.rail][order]),
        ah_z=np.ascontiguousarray(ah[system.rail][order]),
        u_f=foundation(u),
        vh_f=foundation(vh),
        ah_f=foundation(ah),
        ys_vh=_rail_at_sleepers(system, layout, vh[system.rail]),
        u_p=layer_nodes(u),
        vh_p=layer_nodes(vh),
        ah_p=layer_nodes(ah),
        u_s=np.ascontiguousarray(u[rows]),
        vh_s=np.ascontiguousarray(vh[rows]),
        ah_s=np.ascontiguousarray(ah[rows]),
        mu=np.array(mu0, dtype=float),
    )


def _march(
    steppers: dict,
    plan,
    system: System,
    excitation: Excitation,
    state: LoopState,
    record: Record,
    n_steps: int,
    progress,
    reports: int = PROGRESS_CHUNKS,
):
    """Run the compiled loop over the plan's segments (step_schedule.Segment), converting the state's
    predictors where the step changes; each in one call, or in about `reports` chunks that report
    `progress`."""
    chunk = n_steps if progress is None else max(1, -(-n_steps // reports))
    key_now = (plan[0].stride, plan[0].substeps)
    for segment in plan:
        key = (segment.stride, segment.substeps)
        stepper = steppers[key]
        if key != key_now:
            _change_step(system, steppers[key_now], stepper, state)
            key_now = key
        done = segment.start
        while done < segment.stop:
            stop = min(segment.stop, done + max(segment.stride, chunk // segment.stride * segment.stride))
            last, status = advance_steps(done, stop, segment.stride, segment.substeps, stepper.rail,
                                         stepper.foundation, stepper.vehicle, stepper.contact, stepper.supports,
                                         excitation, state, record, BLOWUP_RAIL_M)  # fmt: skip
            if status != OK:
                return last, status
            if progress is not None:
                progress(last, n_steps)
            done = stop
    return n_steps, OK


def _change_step(system: System, old: Stepper, new: Stepper, state: LoopState) -> None:
    """The loop state from `old`'s step to `new`'s (same u, v, a), in place; the two may order the
    rail coordinates differently (stepping.split_by_symmetry decides per step)."""
    convert_predictors(
        [(state.u_z, state.vh_z, state.ah_z), (state.u_f, state.vh_f, state.ah_f), (state.u_p, state.vh_p, state.ah_p),
         (state.u_s, state.vh_s, state.ah_s)], old.dt_s, new.dt_s)  # fmt: skip
    for x in (state.u_z, state.vh_z, state.ah_z):
        natural = np.empty_like(x)
        natural[old.rail.order] = x
        x[...] = natural[new.rail.order]
    u_natural = np.empty_like(state.u_z)
    u_natural[new.rail.order] = state.u_z
    state.ys_vh[...] += (2 / new.dt_s - 2 / old.dt_s) * _rail_at_sleepers(system, new.layout, u_natural)


def _contact_lost_where(plan, lowest_force_N: np.ndarray, where) -> bool:
    """Whether a wheel's contact force reached 0 (or below) on a row of a segment `where` holds for."""
    for segment in plan:
        if where(segment) and (lowest_force_N[segment.start + 1 : segment.stop + 1] <= 0).any():
            return True
    return False


def integrate(
    scenario: Scenario,
    system: System | None = None,
    dt_s: float | None = None,
    state0=None,
    progress=None,
    progress_reports: int = PROGRESS_CHUNKS,
    rail_route: int | None = None,
    refine: int = 1,
    long_steps: bool = True,
    impact_periods: float | None = None,
    rows_so_far=None,
) -> Result:
    """March the scenario from its static start (or from `state0` = (u, v, a), full coordinates).

    `progress(steps_done, n_steps)`, if given, is called from this thread as the run advances, about
    `progress_reports` times and at each stage of the set-up (an exception it raises ends the run).
    `rows_so_far(result)`, if given, is called at each of those reports with the Result over the rows
    done so far (views of rows that no longer change; a run redone, see below, reports again from its
    start).
    `rail_route` forces the rail's route (sleeper_space.py; the tests take both); `refine` divides
    every automatic step, fine, long and impact, by that factor (convergence.check_convergence);
    `long_steps=False` keeps the automatic fine and impact steps but takes no long ones (with `dt_s`
    given: that record step); `impact_periods` is how long the impact's substeps go on after each
    passage of the flat, in contact periods (inf: to the end of the run; None: the law's,
    step_schedule.impact_contact_periods).
    """
    wall0 = time.perf_counter()
    impact_periods = impact_contact_periods(scenario) if impact_periods is None else impact_periods
    system = system or build_system(scenario)
    run, model = scenario.run, scenario.run.model
    law = contact_law(model)
    dt = dt_s if dt_s is not None else checked_time_step(scenario) / refine
    # a whole number of steps covers the run exactly (dt shrinks by less than one part in n_steps)
    n_steps = max(1, int(np.ceil(run.duration_s / dt - 1e-9)))
    dt = run.duration_s / n_steps
    check_fits_in_memory(scenario, n_steps)
    report = progress or (lambda done, total: None)  # each set-up stage reports too: a caller may stop there
    t = np.arange(n_steps + 1) * dt
    x_w = wheel_positions(scenario.vehicle, run.start_position_m + run.speed_m_s * t)
    profile = rail_profile(scenario.roughness, scenario.rail.length_m)
    automatic = (dt_s is None or not long_steps) and run.dt_s is None
    planned = run_plan(scenario, dt, n_steps, automatic, refine, long_steps, impact_periods)
    plan, ring_substeps, impact_substeps = planned
    # the excitation on a grid every substep lies on, per_row points per record row (the rows' own among
    # them), evaluated where a step lands (step_schedule.RunPlan.landings); NaN elsewhere, never read
    per_row = planned.per_row
    landings = planned.landings(n_steps)
    t_e = landings * (dt / per_row)
    x_e = wheel_positions(scenario.vehicle, run.start_position_m + run.speed_m_s * t_e) if per_row > 1 else x_w
    at_landings = wheel_irregularities(
        scenario.flat,
        profile,
        scenario.vehicle.wheel_radius_m,
        run.speed_m_s,
        t_e,
        x_e,
        scenario.flat.rolling_for(model),
    )
    if per_row > 1:
        r_e, rd_e, rdd_e = (np.full((n_steps * per_row + 1, x_w.shape[1]), np.nan) for _ in range(3))
        for full, values in zip((r_e, rd_e, rdd_e), at_landings):
            full[landings] = values
    else:
        r_e, rd_e, rdd_e = at_landings
    r, rd, rdd = (np.ascontiguousarray(x[::per_row]) for x in (r_e, rd_e, rdd_e))
    restart_e = np.zeros((0, x_w.shape[1]))
    jumps = rigid_jump_times_s(scenario, run.duration_s)  # taken exactly within their steps (curvature_jumps.py)
    if jumps.size:
        spans = planned.step_spans(n_steps)
        rdd_e, restart_e = jumps_within_steps(spans, dt / per_row, jumps, scenario.flat.wheel - 1, rd_e, rdd_e)
    n_w = x_w.shape[1]
    if state0 is None:
        report(0, n_steps)
        static, u, v, a = initial_state(system, scenario, r[0], rd[0], model, rdd[0])
        static_force = static.contact_force_N
        sag = float(np.abs(static.rail_under_wheels_m).max())
        if sag > STATIC_SAG_LIMIT_M:
            raise ParameterError(
                f"the static rail deflection under the wheels is {sag:.3g} m: this track is far "
                "too soft for a linear model (check the sleeper spacing and the stiffnesses)"
            )
    else:
        u, v, a = (np.array(s, dtype=float) for s in state0)
        static_force = np.full(n_w, np.nan)
    report(0, n_steps)
    steppers = {
        key: build_stepper(system, key[0] * dt / key[1], law, rail_route)
        for key in sorted({(seg.stride, seg.substeps) for seg in plan})
    }
    stepper = steppers[plan[0].stride, plan[0].substeps]
    nz, n_sl = system.n_rail, system.n_sleepers
    rows = stepper.vehicle_rows
    support0 = static.support_force_N if state0 is None else np.zeros(system.hanging.n)
    state = _loop_state(system, stepper, u, v, a, np.concatenate([np.nan_to_num(static_force), support0]))
    record = Record(
        z=np.empty((n_steps + 1, nz)),
        f=np.empty((n_steps + 1, 3 * n_sl)),
        s=np.empty((n_steps + 1, rows.stop)),
        mu=np.empty((n_steps + 1, n_w)),
        mu_max=np.empty((n_steps + 1, n_w)),
        mu_min=np.empty((n_steps + 1, n_w)),
        under=np.empty((n_steps + 1, n_w)),
        support=np.empty((n_steps + 1, system.hanging.n)),
    )
    record.z[0], record.s[0] = u[system.rail], u[rows]
    record.f[0, : 2 * n_sl] = u[system.foundation]
    props = system.sleeper_props
    record.f[0, 2 * n_sl :] = fnd.ground_reaction_N(
        fnd.subgrade_top(u[system.below_pads], props), fnd.subgrade_top(v[system.below_pads], props), props
    )
    record.mu[0] = record.mu_max[0] = record.mu_min[0] = static_force
    record.support[0] = support0
    record.under[0] = system.rail_basis_at(x_w[0]) @ u[system.rail] - stepper.contact.residual_m_N * record.mu[0]
    excitation = Excitation(
        x_wheels0=x_w[0].copy(), speed=float(run.speed_m_s), dt=float(dt), per_row=int(per_row),
        r=np.ascontiguousarray(r_e), rd=np.ascontiguousarray(rd_e), rdd=np.ascontiguousarray(rdd_e),
        restart=np.ascontiguousarray(restart_e),
    )  # fmt: skip

    def result_until(stop: int, info: dict) -> Result:
        """The Result over record rows [0, stop)."""
        vehicle = np.empty((stop, 10))
        vehicle[:, : rows.stop] = record.s[:stop]
        if law.rigid:
            vehicle[:, 6:] = record.under[:stop] + r[:stop]
        return Result(
            scenario=scenario,
            t_s=t[:stop],
            x_wheels_m=x_w[:stop],
            contact_force_N=record.mu[:stop],
            contact_force_step_max_N=record.mu_max[:stop],
            contact_force_step_min_N=record.mu_min[:stop],
            rail_under_wheels_m=record.under[:stop],
            vehicle=vehicle,
            rail_coords=record.z[:stop],
            sleeper_m=record.f[:stop, :n_sl],
            ballast_m=record.f[:stop, n_sl : 2 * n_sl],
            subgrade_force_N=record.f[:stop, 2 * n_sl :],
            x_sleepers_m=system.x_sleepers_m,
            irregularity_m=r[:stop],
            static_contact_force_N=np.asarray(static_force),
            hanging_support_force_N=record.support[:stop],
            dt_s=dt,
            steps=stop - 1,
            wall_time_s=time.perf_counter() - wall0,
            info=info,
        )

    reporting = progress
    if rows_so_far is not None:

        def reporting(done: int, total: int) -> None:
            if progress is not None:
                progress(done, total)
            rows_so_far(result_until(done + 1, {}))

    last, status = _march(steppers, plan, system, excitation, state, record, n_steps, reporting, progress_reports)
    steps_taken = planned.steps
    long_dt = max(seg.step_rows for seg in plan) * dt

    def is_long(seg) -> bool:  # a step longer than the fine (ring-down) one
        return seg.step_rows * ring_substeps > 1

    has_long = any(is_long(seg) for seg in plan)
    impact_dt = min(seg.step_rows for seg in plan if seg.substeps <= impact_substeps) * dt  # the passages'
    turn_dt = min(seg.step_rows for seg in plan) * dt  # finer where a rolling path turns
    steps_said = (
        f"dt = {dt:.3g} s"
        + (f", long steps of {long_dt:.3g} s" if has_long else "")
        + (f", impact steps of {impact_dt:.3g} s" if impact_dt < dt else "")
    )
    on_long = status == OK and _contact_lost_where(plan, record.mu_min, is_long)
    on_plain = (status == OK and impact_substeps > ring_substeps and law.code == HERTZ
                and _contact_lost_where(plan, record.mu_min, lambda seg: seg.substeps < impact_substeps))  # fmt: skip
    if on_long or (on_plain and impact_periods < math.inf):
        # a flight the windows did not foresee (step_schedule.py): its landing needs the fine step, and
        # for Hertz the impact's substeps, over wider windows (then everywhere after the first passage)
        wider = impact_periods if not on_plain else (RING_CONTACT_PERIODS if impact_periods < RING_CONTACT_PERIODS
                                                     else math.inf)  # fmt: skip
        return integrate(scenario, system, dt_s=dt_s, state0=state0, progress=progress,
                         progress_reports=progress_reports, rail_route=rail_route, refine=refine,
                         long_steps=long_steps and not on_long, impact_periods=wider,
                         rows_so_far=rows_so_far)  # fmt: skip
    if status == NO_CONTACT_CONVERGENCE:
        raise DivergenceError(
            f"the integration diverged at t = {t[last + 1]:.4g} s (step {last + 1} of {n_steps}, {steps_said}): "
            f"the contact forces did not converge in {stepper.contact.max_iterations} Newton iterations. "
            "Try a smaller run.dt_s."
        )
    if status == DIVERGED:
        raise DivergenceError(
            f"the integration diverged at t = {t[last]:.4g} s (step {last} of {n_steps}, {steps_said}): "
            f"a displacement became non-finite or exceeded {BLOWUP_RAIL_M} m. Try a smaller run.dt_s."
        )
    return result_until(
        n_steps + 1,
        {}
        if len(steppers) == 1 and per_row == 1
        else {
            "time_steps_taken": steps_taken,
            **({"coarse_dt_s": long_dt} if has_long else {}),
            **({"impact_dt_s": impact_dt} if impact_dt < dt else {}),
            **({"turn_dt_s": turn_dt} if turn_dt < impact_dt else {}),
            **({"ring_down_dt_s": dt / ring_substeps} if ring_substeps > 1 else {}),
        },
    )


def simulate(scenario: Scenario, progress=None, progress_reports: int = PROGRESS_CHUNKS, rows_so_far=None) -> Result:
    """Run `scenario` from its static equilibrium at x0 and return its Result (`progress`, `rows_so_far`:
    see `integrate`)."""
    return integrate(scenario, progress=progress, progress_reports=progress_reports, rows_so_far=rows_so_far)

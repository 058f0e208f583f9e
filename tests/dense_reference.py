"""An independent, slow route through the same equations: dense global matrices and a textbook
Newmark average-acceleration step, for Model 1 (full coordinates, K(t) with the contact springs)
and Model 2 (reduced coordinates, docs/model.md's M_red, C_res, K_res with L, L̇, L̈)."""

from __future__ import annotations

import numpy as np

from vti.model import contact
from vti.model.contact_laws import HERTZ, contact_law, hertz_in_series
from vti.model.curvature_jumps import jumps_within_steps, rigid_jump_times_s
from vti.model.irregularity import rail_profile, wheel_irregularities
from vti.model.simulate import initial_state
from vti.model.system import build_system
from vti.model.vehicle import WHEELS, wheel_positions


def dense_newmark(scenario, dt_s: float, n_steps: int, with_supports: bool = False):
    """March `n_steps` with dense matrices; returns (t, contact forces (n+1, 4), full coordinates (n+1, n)),
    and the hanging sleepers' support forces (n+1, n_h) `with_supports`."""
    system = build_system(scenario)
    run, model = scenario.run, scenario.run.model
    t = np.arange(n_steps + 1) * dt_s
    x_w = wheel_positions(scenario.vehicle, run.start_position_m + run.speed_m_s * t)
    profile = rail_profile(scenario.roughness, scenario.rail.length_m)
    r, rd, rdd = wheel_irregularities(
        scenario.flat, profile, scenario.vehicle.wheel_radius_m, run.speed_m_s, t, x_w, scenario.flat.rolling_for(model)
    )
    static, u, v, a = initial_state(system, scenario, r[0], rd[0], model, rdd[0])
    jump = np.zeros_like(rdd)
    times = rigid_jump_times_s(scenario, t[-1])  # the same jumps as the fast route
    if times.size:
        spans = (np.arange(n_steps), np.arange(1, n_steps + 1))
        rdd, jump = jumps_within_steps(spans, dt_s, times, scenario.flat.wheel - 1, rd, rdd)
    keep = contact.kept_dofs(system)
    am, ac = 4 / dt_s**2, 2 / dt_s
    forces = np.zeros((n_steps + 1, 4))
    coords = np.zeros((n_steps + 1, system.n_dofs))
    forces[0], coords[0] = static.contact_force_N, u
    if contact_law(model).rigid:
        u, v, a = u[keep], v[keep], a[keep]
    w = list(WHEELS)
    law = contact_law(model)
    hanging = system.hanging
    d_full = system.hanging_vectors
    d = d_full[:, keep] if law.rigid else d_full
    closed = static.support_force_N > 0
    supports = np.zeros((n_steps + 1, hanging.n))
    supports[0] = static.support_force_N
    for n in range(1, n_steps + 1):
        if law.rigid:
            M, C, K = contact.reduced_matrices(system, x_w[n], run.speed_m_s)
            F = contact.reduced_load(system, x_w[n], system.gravity_load, r[n], rd[n], rdd[n])
        elif law.code != HERTZ:
            M, C, K = system.full_matrices(x_w[n])
            F = system.gravity_load + system.contact_irregularity_load(x_w[n], r[n])
        v_hat = ac * u + v
        # the hanging supports by an active set: closed ones are springs and dampers with the gap as a load
        for _ in range(4 * hanging.n + 4):
            k = np.where(closed, hanging.stiffness_N_m + ac * hanging.damping_N_s_m, 0.0)
            extra_S = (d.T * k) @ d
            extra_rhs = d.T @ np.where(
                closed, -hanging.stiffness_N_m * hanging.gap_m + hanging.damping_N_s_m * (d @ v_hat), 0.0
            )
            if law.code == HERTZ:
                u_new, forces[n] = _hertz_step(system, scenario, law, x_w[n], r[n], u, v, a, dt_s, extra_S, extra_rhs)
            else:
                rhs = F + M @ (am * u + 4 / dt_s * v + a) + C @ v_hat + extra_rhs
                u_new = np.linalg.solve(K + am * M + ac * C + extra_S, rhs)
            push = -(hanging.stiffness_N_m + ac * hanging.damping_N_s_m) * (d @ u_new) + (
                -hanging.stiffness_N_m * hanging.gap_m + hanging.damping_N_s_m * (d @ v_hat)
            )
            if np.array_equal(push > 0, closed):
                break
            closed = push > 0
        else:
            raise RuntimeError("the dense reference found no consistent set of closed supports")
        supports[n] = np.where(closed, push, 0.0)
        v_new = ac * (u_new - u) - v
        a = am * (u_new - u) - 4 / dt_s * v - a
        u, v = u_new, v_new
        if jump[n].any():  # restart at t_n⁺: the reduced equations' accelerations under the true r̈
            none = np.zeros(4)
            a = a + np.linalg.solve(
                M, contact.reduced_load(system, x_w[n], np.zeros(system.n_dofs), none, none, jump[n])
            )
            rdd[n] = rdd[n] + jump[n]
        if law.code == HERTZ:
            coords[n] = u
            continue
        if model == 1:
            full = u
            forces[n] = scenario.vehicle.contact_stiffness_N_m * (system.contact_vectors(x_w[n]) @ u + r[n])
        else:
            full = contact.expand(system, u, x_w[n], r[n])
            Mf, Cf, Kf = system.full_matrices(x_w[n], contact_stiffness_N_m=0.0)
            Wd = contact.wheel_rows(system, x_w[n], 1, run.speed_m_s)
            Wdd = contact.wheel_rows(system, x_w[n], 2, run.speed_m_s)
            W = contact.wheel_rows(system, x_w[n])
            acc_w = W @ a + 2 * Wd @ v + Wdd @ u + rdd[n]
            vel = np.zeros(system.n_dofs)
            vel[keep] = v
            vel[w] = W @ v + Wd @ u + rd[n]
            forces[n] = np.diag(Mf)[w] * acc_w + (Cf @ vel)[w] + (Kf @ full)[w] - system.gravity_load[w]
        coords[n] = full
    return (t, forces, coords, supports) if with_supports else (t, forces, coords)


def _hertz_step(system, scenario, law, x_w, r, u, v, a, dt_s, extra_S=0.0, extra_rhs=0.0):
    """One step with the Hertz contacts by Newton's method on the whole dense system."""
    am, ac = 4 / dt_s**2, 2 / dt_s
    M, C, K = system.full_matrices(x_w, contact_stiffness_N_m=0.0)
    S = K + am * M + ac * C + extra_S
    rhs = system.gravity_load + M @ (am * u + 4 / dt_s * v + a) + C @ (ac * u + v) + extra_rhs
    A = system.contact_vectors(x_w)
    g = law.flexibility(scenario.vehicle)
    series = law.series_flexibility_m_N(scenario.rail, system.n_sleepers)
    x = u.copy()
    for _ in range(100):
        delta = A @ x + r
        force, slope = hertz_in_series(delta, g, series)
        residual = S @ x + A.T @ force - rhs
        step = np.linalg.solve(S + (A.T * slope) @ A, -residual)
        x += step
        if np.abs(step).max() <= 1e-15 * max(1.0, np.abs(x).max()):
            break
    return x, hertz_in_series(A @ x + r, g, series)[0]

"""The compiled time loop: Newmark average-acceleration steps [start, stop) of one run.

Each step solves ``(K + 4/dt² M + 2/dt C) u_{n+1} = b`` for the whole vehicle–track system with
its structure exploited (stepping.py builds the operators):

    rail:    u_z = H b'_z − H Φ_w μ
    contact: μ_i = law(g_i),  g_i = Σ_d A_id ψ_d(x_wi)ᵀ u_z + (B u_s)_i + m0_i     (contact_laws.py)
    vehicle: D u_s + G μ + E Ψᵀ u_z = b_s

with μ the contact forces, Ψ the wheel probes [φ, φ', φ''](x_w) and b'_z the rail's right-hand side
with the foundation condensed in. D is constant and eliminated once, leaving an n_w × n_w system
in μ per step: solved directly for a linear law, by Newton's method for Hertz. Hanging sleepers'
supports (hanging.py) join μ as unknowns with their unilateral law (SupportOps). The foundation's
part is two solves of its chain, as two half chains (foundation_step.py). The state is carried
as Newmark predictors (u, v̂, â): see step_kernels.advance. The loop returns after `stop` or at
the first step whose state is not finite or beyond `blowup_m` (status DIVERGED), or whose
contact iteration fails (status NO_CONTACT_CONVERGENCE), so a caller can run it in chunks.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .compiled import kernel
from .contact_laws import LINEAR, UNILATERAL, contact_force
from .foundation_step import (
    advance_foundation,
    advance_layers,
    foundation_load_on_rail,
    layer_loads,
    record_foundation,
)
from .step_kernels import (
    advance,
    columns_times,
    fill_rows,
    matvec,
    probes,
    row_dots,
    rows_dot_add,
    solve_small,
    symmetric_times,
)

OK, DIVERGED, NO_CONTACT_CONVERGENCE = 0, 1, 2


class RailOps(NamedTuple):
    """The condensed rail: H as its even/odd blocks (H_odd empty when the track is not symmetric)."""

    H_even: np.ndarray
    H_odd: np.ndarray
    order: np.ndarray  # the loop's order of the rail coordinates
    probe_pos: np.ndarray  # where basis function j sits in that order
    mass: np.ndarray  # diagonal of M_r, loop order
    load: np.ndarray  # F_z (gravity), loop order
    maps: tuple  # Φ_s per half chain, transposed: (rows, h) each
    map_rows: np.ndarray  # (2, 2): the loop-order rail coordinates [start, stop) each map uses
    length: float
    k: int


class FoundationOps(NamedTuple):
    """The foundation as two half chains (foundation_layout.py, foundation_step.py)."""

    chain: tuple  # (mult, 1/d, off/d), (2h,) each
    middle: np.ndarray  # (g_a, g_b, w) joining the halves' last blocks
    damping: tuple  # (bb, off) of C_f, (2h,) each
    coef: tuple  # (1/ss, sb, m_s, m_b, c_ss, c_sb, c_p, k_p,eff, k_sg, c_sg): scalars or (2h,)
    load: tuple  # (sleepers, blocks) gravity, (2h,) each
    kind: int  # foundation_layout.MIRROR or TWISTED
    scale: np.ndarray  # (h,) mirror scale
    index: np.ndarray  # (2h,) physical sleeper of each element (TWISTED record)
    layers: np.ndarray  # (L, 8, 2h) the resilient layers' nodes (layer_chain.py); L = 0: none
    ground_layer: int  # the layer whose nodes the subgrade carries (−1: the blocks)


class VehicleOps(NamedTuple):
    """The vehicle rows the law keeps (all 10, or 6 for a rigid contact), with D eliminated."""

    elimination: tuple  # (D⁻¹, D⁻¹G, D⁻¹E, B D⁻¹, B D⁻¹G, B D⁻¹E, n_E): stepping.eliminate_vehicle
    mass: np.ndarray
    damping: np.ndarray
    load: np.ndarray


class ContactOps(NamedTuple):
    """The contact law's share (contact_laws.py)."""

    code: int
    flexibility: float
    derivatives: bool  # the law reads φ'(x_w), φ''(x_w) (rigid contact)
    wheel_equation: bool  # g is the wheel's own equation (rigid contact)
    A: np.ndarray  # (n_w, 3)
    coupling: tuple  # (K_v[s, w], C_v[s, w], C_v[w, s], k_r, c_ww, M_w, F_w): rigid contact's wheel terms
    tolerance_N: float
    max_iterations: int


class SupportOps(NamedTuple):
    """The hanging sleepers' unilateral supports (hanging.py) as extra unknowns of the contact system:
    P_h = max(0, −k_eff e_h − K_b g_h + C_b ê_h) with e_h = y_s − y_b at the sleeper. With d_h the unit
    pair on its sleeper and block, W_h = S_ff⁻¹ d_h is the foundation's answer to P_h = 1, β_h =
    Φ_sᵀ(k_p,eff W_h,s) what it puts on the rail, and −Hβ_h the rail's answer (a column like a wheel's)."""

    element: np.ndarray  # (n_h,) layout element of each hanging sleeper
    W_s: np.ndarray  # (n_h, 2h) S_ff⁻¹ d_h, sleepers and blocks, layout
    W_b: np.ndarray
    beta: np.ndarray  # (n_h, n_z) loop rail order
    columns: np.ndarray  # (n_h, n_z) −H β_h, loop order
    C: np.ndarray  # (n_h, n_h) d_hᵀ S_ff⁻¹ d_h'
    k_eff: np.ndarray  # (n_h,) K_b + (2/dt) C_b
    k_gap: np.ndarray  # (n_h,) K_b g
    c: np.ndarray  # (n_h,) C_b


class Excitation(NamedTuple):
    x_wheels0: np.ndarray  # (n_w,) wheel positions at t = 0
    speed: float
    dt: float
    r: np.ndarray  # (n_t, n_w) irregularity at each wheel, and its time derivatives
    rd: np.ndarray
    rdd: np.ndarray


class LoopState(NamedTuple):
    """Predictor-form state in the loop's layout (changed in place)."""

    u_z: np.ndarray
    vh_z: np.ndarray
    ah_z: np.ndarray
    u_f: np.ndarray  # (2, 2h): [sleepers, blocks] × layout
    vh_f: np.ndarray
    ah_f: np.ndarray
    ys_vh: np.ndarray  # (2h,) rail at the sleepers, velocity predictor
    u_p: np.ndarray  # (L, 2h) resilient-layer nodes × layout
    vh_p: np.ndarray
    ah_p: np.ndarray
    u_s: np.ndarray
    vh_s: np.ndarray
    ah_s: np.ndarray
    mu: np.ndarray  # (n_w + n_h,) the last contact and support forces (Newton's start)


class Record(NamedTuple):
    z: np.ndarray  # (n_t, n_z) rail coordinates, natural order
    f: np.ndarray  # (n_t, 3N) sleepers, blocks, subgrade force
    s: np.ndarray  # (n_t, n_s) vehicle rows
    mu: np.ndarray  # (n_t, n_w) contact forces
    under: np.ndarray  # (n_t, n_w) rail under the wheels
    support: np.ndarray  # (n_t, n_h) the hanging sleepers' support forces


@kernel(inline="always")
def _solve_contacts(contact, n_w, small, rhs, mu, work, jac, step_out):
    """μ = law(g0 − J μ) with g0 = `rhs` and J = `small` (g is linear in μ): for a linear law
    (I + J) μ = g0; for a nonlinear one Newton's method from the previous μ. J is kept apart from
    the identity because its entries (compliances × the law's scale) can be far below 1. The
    unknowns after the n_w wheels' are hanging sleepers' supports (UNILATERAL).
    Returns the iterations (−1: failed)."""
    n = rhs.shape[0]
    if contact.code == LINEAR and n == n_w:
        for i in range(n):
            small[i, i] += 1.0
        solve_small(small, rhs, mu)
        return 1
    for iteration in range(1, contact.max_iterations + 1):
        worst = 0.0
        for i in range(n):
            g = rhs[i]
            for j in range(n):
                g -= small[i, j] * mu[j]
            force, slope = contact_force(contact.code if i < n_w else UNILATERAL, g, contact.flexibility)
            work[i] = force - mu[i]  # −F(μ)
            for j in range(n):
                jac[i, j] = slope * small[i, j]
            jac[i, i] += 1.0
        solve_small(jac, work, step_out)
        for i in range(n):
            mu[i] += step_out[i]
            worst = max(worst, abs(step_out[i]))
        if worst <= contact.tolerance_N:
            return iteration
        if not worst < 1e300:
            return -1
    return -1


@kernel
def advance_steps(start, stop, stride, rail, fnd, veh, contact, sup, excitation, state, record, blowup_m):
    """March from record row `start` to row `stop` in steps of `stride` rows (stop − start a multiple
    of it; the operators are built for dt = stride · excitation.dt), filling the rows a long step
    passes over by linear interpolation (`fill_rows`); returns (last row done, status)."""
    nz = state.u_z.shape[0]
    h = state.u_f.shape[1] // 2
    n_w = excitation.x_wheels0.shape[0]
    ns = state.u_s.shape[0]
    dt_row, speed = excitation.dt, excitation.speed
    dt = stride * dt_row
    ac, c4 = 2.0 / dt, 4.0 / dt
    kv_sw, cv_sw, cv_ws, k_r, c_ww, m_w, f_w = contact.coupling
    D_inv, D_inv_G, D_inv_E, BD_inv, BD_inv_G, BD_inv_E, n_E = veh.elimination
    A = contact.A
    ne = rail.H_even.shape[0]
    no = nz - ne
    u_z, vh_z, ah_z = state.u_z, state.vh_z, state.ah_z
    u_s, vh_s, ah_s = state.u_s, state.vh_s, state.ah_s
    fu_s, fu_b, fvh_s, fvh_b, fah_s, fah_b = (
        state.u_f[0],
        state.u_f[1],
        state.vh_f[0],
        state.vh_f[1],
        state.ah_f[0],
        state.ah_f[1],
    )
    ys_vh = state.ys_vh
    n_h = sup.element.shape[0]
    n_mu = n_w + n_h  # unknowns of the contact system: wheels, then hanging sleepers' supports
    n_step_col = 1 + n_w  # columns H is applied to each step; the supports' columns are constant
    n_col = 1 + n_mu
    n_probes = 3 * n_w if contact.derivatives else n_w
    # ---- work arrays
    prb = np.zeros((3 * n_w, nz))  # row d·n_w + w: ψ_d(x_w), loop rail order
    Xa, Ya = np.zeros((n_step_col, ne)), np.zeros((n_step_col, ne))  # [b'_z, φ(x_w)…] as rows, even block, H times them
    Xb, Yb = np.zeros((n_step_col, no)), np.zeros((n_step_col, no))
    YT = np.zeros((n_col, nz))
    for s_ in range(n_h):
        for i in range(nz):
            YT[n_step_col + s_, i] = sup.columns[s_, i]
    PY = np.zeros((3 * n_w, n_col))  # Ψᵀ [H b'_z, HΦ_w, −Hβ] (rows of unused derivatives stay 0)
    BY = np.zeros((n_h, n_col))  # β_h · [H b'_z, HΦ_w, −Hβ]
    e_w, e_v = np.zeros(n_h), np.zeros(n_h)
    prb_used, PY_used = prb[:n_probes], PY[:n_probes]
    x_now, probe_work = np.zeros(n_w), np.zeros((7, n_w))
    bz, new_z, ys_new = np.zeros(nz), np.zeros(nz), np.zeros(2 * h)
    w_s, w_b, pad_v, r_s = np.zeros(2 * h), np.zeros(2 * h), np.zeros(2 * h), np.zeros(2 * h)
    pad_load, force = np.zeros(2 * h), np.zeros(2 * h)
    n_layers = fnd.layers.shape[0]
    r_p, load_s, load_b = np.zeros((n_layers, 2 * h)), np.zeros(2 * h), np.zeros(2 * h)
    f_load = fnd.load if n_layers == 0 else (load_s, load_b)
    u_top, vh_top = fu_b, fvh_b
    if fnd.ground_layer >= 0:
        u_top, vh_top = state.u_p[fnd.ground_layer], state.vh_p[fnd.ground_layer]
    b_s, cvs, q_s, new_s = np.zeros(ns), np.zeros(ns), np.zeros(ns), np.zeros(ns)
    small, rhs, m0 = np.zeros((n_mu, n_mu)), np.zeros(n_mu), np.zeros(n_w)
    work, jac, delta = np.zeros(n_mu), np.zeros((n_mu, n_mu)), np.zeros(n_mu)
    for step in range(start + stride, stop + 1, stride):
        t = step * dt_row
        # ---------------- condensed foundation and the rail's right-hand side b'_z
        if n_layers > 0:
            layer_loads(
                fnd.layers,
                state.u_p,
                state.vh_p,
                state.ah_p,
                fvh_s,
                fvh_b,
                fnd.load[0],
                fnd.load[1],
                r_p,
                load_s,
                load_b,
            )
        foundation_load_on_rail(
            fnd.chain,
            fnd.middle,
            fnd.damping,
            fnd.coef,
            f_load,
            fvh_s,
            fvh_b,
            fah_s,
            fah_b,
            ys_vh,
            w_s,
            w_b,
            pad_v,
            r_s,
            pad_load,
        )
        for s_ in range(n_h):  # the hanging supports' elongation from the foundation's own part, and its rate
            k = sup.element[s_]
            e_w[s_] = w_s[k] - w_b[k]
            e_v[s_] = fvh_s[k] - fvh_b[k]
        for i in range(nz):
            bz[i] = 0.0
        for p in range(2):
            rows_dot_add(rail.maps[p], pad_load[p * h : (p + 1) * h], bz[rail.map_rows[p, 0] : rail.map_rows[p, 1]])
        for i in range(ne):
            Xa[0, i] = bz[i] + rail.load[i] + rail.mass[i] * ah_z[i]
        for i in range(no):
            Xb[0, i] = bz[ne + i] + rail.load[ne + i] + rail.mass[ne + i] * ah_z[ne + i]
        matvec(veh.damping, vh_s, cvs)
        for i in range(ns):
            b_s[i] = veh.load[i] + veh.mass[i] * ah_s[i] + cvs[i]
        # ---------------- wheel probes at t_{n+1}, one pass over H for [b'_z, φ(x_w)…]
        for w in range(n_w):
            x_now[w] = excitation.x_wheels0[w] + speed * t
        probes(x_now, rail.length, rail.k, rail.probe_pos, prb, contact.derivatives, probe_work)
        for w in range(n_w):
            for i in range(ne):
                Xa[1 + w, i] = prb[w, i]
            for i in range(no):
                Xb[1 + w, i] = prb[w, ne + i]
        symmetric_times(rail.H_even, Xa, Ya)
        if no > 0:
            symmetric_times(rail.H_odd, Xb, Yb)
        for c in range(n_step_col):
            for i in range(ne):
                YT[c, i] = Ya[c, i]
            for i in range(no):
                YT[c, ne + i] = Yb[c, i]
        row_dots(prb_used, YT, PY_used)
        if n_h > 0:
            row_dots(sup.beta, YT, BY)
        r, rd, rdd = excitation.r[step], excitation.rd[step], excitation.rdd[step]
        for w in range(n_w):
            m0[w] = k_r[w] * r[w]
        if contact.wheel_equation:
            for w in range(n_w):
                phi_ah, phi_vh, dphi_vh = 0.0, 0.0, 0.0
                for i in range(nz):
                    phi_ah += prb[w, i] * ah_z[i]
                    phi_vh += prb[w, i] * vh_z[i]
                    dphi_vh += prb[n_w + w, i] * vh_z[i]
                cv = 0.0
                for j in range(ns):
                    cv += cv_ws[w, j] * vh_s[j]
                m0[w] += -f_w[w] + m_w[w] * (-phi_ah - 2.0 * speed * dphi_vh + rdd[w]) + c_ww[w] * (rd[w] - phi_vh) - cv
                for j in range(ns):
                    b_s[j] -= kv_sw[j, w] * r[w] + cv_sw[j, w] * (rd[w] - phi_vh)
        # ---------------- the contact system left after eliminating the vehicle (stepping.eliminate_vehicle):
        # g = rhs − small μ
        matvec(D_inv, b_s, q_s)
        for i in range(n_w):
            acc = m0[i]
            for d in range(3):
                acc += A[i, d] * PY[d * n_w + i, 0]
            for j in range(ns):
                acc += BD_inv[i, j] * b_s[j]
            for p in range(n_E):
                acc -= BD_inv_E[i, p] * PY[p, 0]
            rhs[i] = acc
            for j in range(n_mu):
                acc = BD_inv_G[i, j] if j < n_w else 0.0  # a support acts on the vehicle through the rail only
                for d in range(3):
                    acc += A[i, d] * PY[d * n_w + i, 1 + j]
                for p in range(n_E):
                    acc -= BD_inv_E[i, p] * PY[p, 1 + j]
                small[i, j] = acc
        for s_ in range(n_h):  # G = −k_eff e − K_b g + C_b ê, e = e_w + β·z + Σ C P (SupportOps)
            i = n_w + s_
            ke = sup.k_eff[s_]
            rhs[i] = -ke * (e_w[s_] + BY[s_, 0]) - sup.k_gap[s_] + sup.c[s_] * e_v[s_]
            for j in range(n_mu):
                small[i, j] = -ke * BY[s_, 1 + j] + (ke * sup.C[s_, j - n_w] if j >= n_w else 0.0)
        if _solve_contacts(contact, n_w, small, rhs, state.mu, work, jac, delta) < 0:
            return step - stride, NO_CONTACT_CONVERGENCE
        mu = state.mu
        for a_ in range(ns):
            acc = q_s[a_]
            for p in range(n_E):
                acc -= D_inv_E[a_, p] * PY[p, 0]
            for j in range(n_mu):
                g = D_inv_G[a_, j] if j < n_w else 0.0
                for p in range(n_E):
                    g -= D_inv_E[a_, p] * PY[p, 1 + j]
                acc -= g * mu[j]
            new_s[a_] = acc
        # ---------------- back-substitution, the foundation's answer, Newmark updates, records
        for i in range(nz):
            new_z[i] = YT[0, i]
        for j in range(n_mu):
            m = mu[j]
            for i in range(nz):
                new_z[i] -= YT[1 + j, i] * m
        for s_ in range(n_h):  # the supports' push on their sleepers and blocks
            p_s = mu[n_w + s_]
            for k in range(2 * h):
                w_s[k] += p_s * sup.W_s[s_, k]
                w_b[k] += p_s * sup.W_b[s_, k]
        for p in range(2):
            columns_times(rail.maps[p], new_z[rail.map_rows[p, 0] : rail.map_rows[p, 1]], ys_new[p * h : (p + 1) * h])
        advance_foundation(
            fnd.chain, fnd.middle, fnd.coef, ys_new, w_s, w_b, fu_s, fu_b, fvh_s, fvh_b, fah_s, fah_b, ys_vh, c4
        )
        if n_layers > 0:
            advance_layers(fnd.layers, r_p, fu_s, fu_b, state.u_p, state.vh_p, state.ah_p, c4)
        record_foundation(
            fu_s, fu_b, u_top, vh_top, ac, fnd.coef, fnd.kind, fnd.scale, fnd.index, force, record.f[step]
        )
        advance(new_z, u_z, vh_z, ah_z, c4)
        advance(new_s, u_s, vh_s, ah_s, c4)
        ok = True
        for i in range(nz):
            record.z[step, rail.order[i]] = u_z[i]
        for i in range(ns):
            record.s[step, i] = u_s[i]
            ok = ok and abs(u_s[i]) < 10.0 * blowup_m
        for w in range(n_w):
            record.mu[step, w] = mu[w]
            under = PY[w, 0]
            for j in range(n_mu):
                under -= PY[w, 1 + j] * mu[j]
            record.under[step, w] = under
            ok = ok and abs(under) < blowup_m and abs(mu[w]) < 1e300
        for s_ in range(n_h):
            record.support[step, s_] = mu[n_w + s_]
        if stride > 1:
            for rows in (record.z, record.f, record.s, record.mu, record.under, record.support):
                fill_rows(rows, step - stride, step)
        if not ok:
            return step, DIVERGED
    return stop, OK

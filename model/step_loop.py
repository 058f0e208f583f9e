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
from .sleeper_space import SLEEPER_SPACE
from .step_kernels import (
    advance,
    arrow_solve,
    columns_times,
    fill_rows,
    fold_rows,
    matvec,
    probes,
    row_dots,
    rows_dot_add,
    rows_times,
    solve_small,
    symmetric_times,
)

OK, DIVERGED, NO_CONTACT_CONVERGENCE = 0, 1, 2


class RailOps(NamedTuple):
    """The condensed rail, on one of two routes (sleeper_space.py): DENSE_H, H as its even/odd blocks
    (H_odd empty when the track is not symmetric); SLEEPER_SPACE, H by Woodbury's identity from D⁻¹
    (an arrow) and N × N matrices in the foundation layout (the other route's arrays empty)."""

    route: int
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
    inv_d: np.ndarray  # SLEEPER_SPACE: D⁻¹ (sleeper_space.Arrow)
    border: np.ndarray
    inv_schur: float
    hub: int
    fold_index: np.ndarray  # Φ_L = Φ_base,L[:, fold_index] · fold_sign (sleeper_space.Fold)
    fold_sign: np.ndarray
    blocks: np.ndarray  # (2, 4) [base start, stop, layout start, stop]: Φ_base,L, W, Q block-diagonal
    base_T: tuple  # Φ_base,Lᵀ per block
    W: tuple  # Φ_L D⁻¹ Φ_Lᵀ per block
    Q: tuple  # (K_f⁻¹ + W)⁻¹ in the layout, per block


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
    residual_m_N: float  # the rail's truncated harmonics in series with the contact (ContactLaw.series_flexibility_m_N)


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
    at_sleepers: np.ndarray  # (n_h, 2h) Φ_L columns_h: the columns at the sleepers, layout
    cross: np.ndarray  # (n_h, n_h) β_h · columns_h'
    C: np.ndarray  # (n_h, n_h) d_hᵀ S_ff⁻¹ d_h'
    k_eff: np.ndarray  # (n_h,) K_b + (2/dt) C_b
    k_gap: np.ndarray  # (n_h,) K_b g
    c: np.ndarray  # (n_h,) C_b


class Excitation(NamedTuple):
    x_wheels0: np.ndarray  # (n_w,) wheel positions at t = 0
    speed: float
    dt: float  # between record rows
    per_row: int  # the excitation's rows per record row (a finer grid for substeps)
    r: np.ndarray  # ((n_t − 1)·per_row + 1, n_w) irregularity at each wheel, and its time derivatives
    rd: np.ndarray
    rdd: np.ndarray  # for the rigid contact, on a step that holds a curvature jump: the r̈ it ends on
    restart: np.ndarray  # (that grid or 0 rows, n_w): the true r̈ minus that r̈ (curvature_jumps.py)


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
    mu_max: np.ndarray  # (n_t, n_w) their largest and smallest over the steps ending in (row − 1, row]
    mu_min: np.ndarray
    under: np.ndarray  # (n_t, n_w) rail under the wheels
    support: np.ndarray  # (n_t, n_h) the hanging sleepers' support forces


class StepWork(NamedTuple):
    """The loop's scratch arrays, made by `advance_steps` for `_march_rows` (which makes none)."""

    prb: np.ndarray  # (3 n_w, n_z) row d·n_w + w: ψ_d(x_w), loop rail order
    Xa: np.ndarray  # (1 + n_w, n_e) [b'_z, φ(x_w)…] as rows, even block
    Ya: np.ndarray  # H_even times them
    Xb: np.ndarray  # the odd block's
    Yb: np.ndarray
    YT: np.ndarray  # (1 + n_w + n_h, n_z) [H b'_z, HΦ_w, −Hβ] as rows, loop order (the supports' rows constant)
    PY: np.ndarray  # (3 n_w, 1 + n_w + n_h) Ψᵀ [H b'_z, HΦ_w, −Hβ] (rows of unused derivatives stay 0)
    BY: np.ndarray  # (n_h, 1 + n_w + n_h) β_h · [H b'_z, HΦ_w, −Hβ]
    e_w: np.ndarray  # (n_h,) each
    e_v: np.ndarray
    x_now: np.ndarray  # (n_w,)
    probe_work: np.ndarray  # (7, n_w)
    bz: np.ndarray  # (n_z,) each
    new_z: np.ndarray
    ys_new: np.ndarray  # (2h,) each
    w_s: np.ndarray
    w_b: np.ndarray
    pad_v: np.ndarray
    r_s: np.ndarray
    pad_load: np.ndarray
    force: np.ndarray
    load_s: np.ndarray
    load_b: np.ndarray
    r_p: np.ndarray  # (L, 2h)
    b_s: np.ndarray  # (n_s,) each
    cvs: np.ndarray
    q_s: np.ndarray
    new_s: np.ndarray
    small: np.ndarray  # (n_mu, n_mu)
    rhs: np.ndarray  # (n_mu,)
    m0: np.ndarray  # (n_w,)
    newton: tuple  # (residual (n_mu,), Jacobian (n_mu, n_mu), step (n_mu,))
    rail_work: tuple  # SLEEPER_SPACE's (`_sleeper_space_products`; empty on DENSE_H)
    mu_hi: np.ndarray  # (n_w,) each
    mu_lo: np.ndarray
    shift: np.ndarray  # (n_w,) the contact forces' move at a curvature jump's restart (`restart_at_jump`)
    jump: tuple  # (its matrix (n_w, n_w), right-hand side (n_w,), solution (n_w,))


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


@kernel(inline="always")
def _dot(a, b):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@kernel(inline="always")
def restart_at_jump(jump, prb, rail_mass, wheel_mass, ah_z, mu, shift, A, b, x):
    """Restart the accelerations where a step ended on a curvature jump (curvature_jumps.py): the
    wheels' r̈ moves by `jump`, the contact forces by δμ = (diag(1/M_w) + Φᵀ M_r⁻¹ Φ)⁻¹ jump (kept in
    `shift`) and the rail's accelerations, in â_z, by −M_r⁻¹ Φ δμ. Returns whether it did."""
    n_w, nz = jump.shape[0], ah_z.shape[0]
    any_jump = False
    for w in range(n_w):
        shift[w] = 0.0
        any_jump = any_jump or jump[w] != 0.0
    if not any_jump:
        return False
    for i in range(n_w):
        b[i] = jump[i]
        for j in range(i, n_w):
            acc = 0.0
            for k in range(nz):
                acc += prb[i, k] * prb[j, k] / rail_mass[k]
            A[i, j] = A[j, i] = acc
        A[i, i] += 1.0 / wheel_mass[i]
    solve_small(A, b, x)
    for w in range(n_w):
        mu[w] += x[w]
        shift[w] = x[w]
    for k in range(nz):
        acc = 0.0
        for w in range(n_w):
            acc += prb[w, k] * x[w]
        ah_z[k] -= acc / rail_mass[k]
    return True


@kernel(inline="always")
def _block_times(X, mats, blocks, n_rows, rows_from, buf_in, buf_out, Y):
    """Y[:n_rows, layout span_b] = X[:n_rows, span_b] mats[b] for the two diagonal blocks b (an empty
    one gives zeros), X's span being block b's base span (`rows_from` 0) or its layout span (1);
    through contiguous buffers."""
    for b in range(2):
        r0, r1 = blocks[b, 2 * rows_from], blocks[b, 2 * rows_from + 1]
        c0, c1 = blocks[b, 2], blocks[b, 3]
        if r1 == r0 or c1 == c0:
            for c in range(n_rows):
                for j in range(c0, c1):
                    Y[c, j] = 0.0
            continue
        x_in = buf_in[: n_rows * (r1 - r0)].reshape((n_rows, r1 - r0))
        y_out = buf_out[: n_rows * (c1 - c0)].reshape((n_rows, c1 - c0))
        for c in range(n_rows):
            for j in range(r1 - r0):
                x_in[c, j] = X[c, r0 + j]
        rows_times(x_in, mats[b], y_out)
        for c in range(n_rows):
            for j in range(c1 - c0):
                Y[c, c0 + j] = y_out[c, j]


@kernel(inline="always")
def _sleeper_space_products(rail, sup, pad_load, ah_z, prb, n_w, n_probes, work, PY, BY):
    """PY = Ψᵀ[H b'_z, HΦ_w, −Hβ] and BY = β·[…] on the SLEEPER_SPACE route, b'_z = Φ_Lᵀ p + q with
    p the pads' load (layout) and q = F_z + M_r â_z. With H = D⁻¹ − D⁻¹Φ_LᵀQΦ_L D⁻¹ (sleeper_space.py),
    H b'_z = D⁻¹(Φ_Lᵀ s₀ + q) with s₀ = p − Q(W p + Φ_L D⁻¹q), and ψᵀHφ_j = ψᵀD⁻¹φ_j − (Φ_L D⁻¹ψ)ᵀQ(Φ_L D⁻¹φ_j).
    Leaves in `work` what `_sleeper_space_response` needs once μ is known."""
    q, Dq, DP, XF, G, Wp, QX, QY, s0, t, yb, rr, buf_in, buf_out = work
    nz, n2 = q.shape[0], Wp.shape[0]
    n_h = sup.element.shape[0]
    for i in range(nz):
        q[i] = rail.load[i] + rail.mass[i] * ah_z[i]
    arrow_solve(rail.inv_d, rail.border, rail.inv_schur, rail.hub, q, Dq)
    for c in range(n_probes):
        arrow_solve(rail.inv_d, rail.border, rail.inv_schur, rail.hub, prb[c], DP[c])
    fold_rows(Dq.reshape((1, nz)), rail.fold_index, rail.fold_sign, XF[:1])
    fold_rows(DP[:n_probes], rail.fold_index, rail.fold_sign, XF[1 : 1 + n_probes])
    # G[0] = Φ_L D⁻¹q, G[1 + c] = Φ_L D⁻¹ψ_c; Wp = W p
    _block_times(XF, rail.base_T, rail.blocks, 1 + n_probes, 0, buf_in, buf_out, G)
    _block_times(pad_load.reshape((1, n2)), rail.W, rail.blocks, 1, 1, buf_in, buf_out, Wp.reshape((1, n2)))
    for i in range(Wp.shape[0]):
        QX[0, i] = Wp[i] + G[0, i]
    for w in range(n_w):
        for i in range(Wp.shape[0]):
            QX[1 + w, i] = G[1 + w, i]
    _block_times(QX, rail.Q, rail.blocks, 1 + n_w, 1, buf_in, buf_out, QY)
    for i in range(Wp.shape[0]):
        s0[i] = pad_load[i] - QY[0, i]
    for c in range(n_probes):
        PY[c, 0] = _dot(prb[c], Dq) + _dot(G[1 + c], s0)
        for j in range(n_w):
            if j < c < n_w:  # ψ_cᵀHψ_j = ψ_jᵀHψ_c: H (and so D⁻¹ and Q) is symmetric
                PY[c, 1 + j] = PY[j, 1 + c]
            else:
                PY[c, 1 + j] = _dot(prb[c], DP[j]) - _dot(G[1 + c], QY[1 + j])
        for s_ in range(n_h):
            PY[c, 1 + n_w + s_] = _dot(prb[c], sup.columns[s_])
    for s_ in range(n_h):
        BY[s_, 0] = -(_dot(sup.at_sleepers[s_], pad_load) + _dot(sup.columns[s_], q))
        for j in range(n_w):
            BY[s_, 1 + j] = -_dot(sup.columns[s_], prb[j])
        for s2 in range(n_h):
            BY[s_, 1 + n_w + s2] = sup.cross[s_, s2]


@kernel(inline="always")
def _sleeper_space_response(rail, sup, mu, n_w, prb, work, new_z, ys_new):
    """The rail's new coordinates and its values at the sleepers (layout) on the SLEEPER_SPACE route:
    with t = s₀ + Σ_j μ_j Q Φ_L D⁻¹φ_j, new_z = D⁻¹(Φ_Lᵀ t + q − Σ_j μ_j φ_j) − Σ_h μ_h columns_h and
    Φ_L new_z = W t + Φ_L D⁻¹q − Σ_j μ_j Φ_L D⁻¹φ_j − Σ_h μ_h at_sleepers_h."""
    q, Dq, DP, XF, G, Wp, QX, QY, s0, t, yb, rr, buf_in, buf_out = work
    nz, n2 = q.shape[0], Wp.shape[0]
    n_h = sup.element.shape[0]
    for i in range(t.shape[0]):
        acc = s0[i]
        for j in range(n_w):
            acc += mu[j] * QY[1 + j, i]
        t[i] = acc
    for b in range(2):  # yb = Φ_base,Lᵀ t, block by block
        r0, r1, c0, c1 = rail.blocks[b, 0], rail.blocks[b, 1], rail.blocks[b, 2], rail.blocks[b, 3]
        if r1 > r0:
            matvec(rail.base_T[b], t[c0:c1], yb[r0:r1])
    for i in range(nz):
        acc = rail.fold_sign[i] * yb[rail.fold_index[i]] + q[i]
        for j in range(n_w):
            acc -= mu[j] * prb[j, i]
        rr[i] = acc
    arrow_solve(rail.inv_d, rail.border, rail.inv_schur, rail.hub, rr, new_z)
    for s_ in range(n_h):
        m = mu[n_w + s_]
        for i in range(nz):
            new_z[i] -= m * sup.columns[s_, i]
    _block_times(t.reshape((1, n2)), rail.W, rail.blocks, 1, 1, buf_in, buf_out, ys_new.reshape((1, n2)))
    for i in range(ys_new.shape[0]):
        acc = ys_new[i] + G[0, i]
        for j in range(n_w):
            acc -= mu[j] * G[1 + j, i]
        for s_ in range(n_h):
            acc -= mu[n_w + s_] * sup.at_sleepers[s_, i]
        ys_new[i] = acc


@kernel(allocates=True)
def advance_steps(start, stop, stride, substeps, rail, fnd, veh, contact, sup, excitation, state, record, blowup_m):
    """March from record row `start` to row `stop` in steps of `stride` rows, each as `substeps` Newmark
    steps (stop − start a multiple of stride; the operators are built for dt = stride · excitation.dt /
    substeps, and stride · excitation.per_row a multiple of substeps), filling the rows a long step
    passes over by linear interpolation (`fill_rows`); returns (last row done, status). The scratch
    arrays are made here, the steps taken by `_march_rows`, which makes none and so runs without
    reference counting (compiled.py)."""
    nz = state.u_z.shape[0]
    h = state.u_f.shape[1] // 2
    n_w = excitation.x_wheels0.shape[0]
    ns = state.u_s.shape[0]
    ne = rail.H_even.shape[0]
    no = nz - ne
    n_h = sup.element.shape[0]
    n_mu = n_w + n_h
    n_step_col = 1 + n_w
    YT = np.zeros((1 + n_mu, nz))
    for s_ in range(n_h):
        for i in range(nz):
            YT[n_step_col + s_, i] = sup.columns[s_, i]
    sleeper_space = rail.route == SLEEPER_SPACE
    nzs, n_base, n2 = (nz, rail.blocks[1, 1], 2 * h) if sleeper_space else (0, 0, 0)
    n_buf = (1 + 3 * n_w) * max(n_base, n2)
    rail_work = (
        np.zeros(nzs), np.zeros(nzs), np.zeros((3 * n_w, nzs)), np.zeros((1 + 3 * n_w, n_base)),
        np.zeros((1 + 3 * n_w, n2)), np.zeros(n2), np.zeros((1 + n_w, n2)), np.zeros((1 + n_w, n2)),
        np.zeros(n2), np.zeros(n2), np.zeros(n_base), np.zeros(nzs), np.zeros(n_buf), np.zeros(n_buf),
    )  # fmt: skip
    z2 = 2 * h
    work = StepWork(
        prb=np.zeros((3 * n_w, nz)), Xa=np.zeros((n_step_col, ne)), Ya=np.zeros((n_step_col, ne)),
        Xb=np.zeros((n_step_col, no)), Yb=np.zeros((n_step_col, no)), YT=YT, PY=np.zeros((3 * n_w, 1 + n_mu)),
        BY=np.zeros((n_h, 1 + n_mu)), e_w=np.zeros(n_h), e_v=np.zeros(n_h), x_now=np.zeros(n_w),
        probe_work=np.zeros((7, n_w)), bz=np.zeros(nz), new_z=np.zeros(nz), ys_new=np.zeros(z2), w_s=np.zeros(z2),
        w_b=np.zeros(z2), pad_v=np.zeros(z2), r_s=np.zeros(z2), pad_load=np.zeros(z2), force=np.zeros(z2),
        load_s=np.zeros(z2), load_b=np.zeros(z2), r_p=np.zeros((fnd.layers.shape[0], z2)), b_s=np.zeros(ns),
        cvs=np.zeros(ns), q_s=np.zeros(ns), new_s=np.zeros(ns), small=np.zeros((n_mu, n_mu)), rhs=np.zeros(n_mu),
        m0=np.zeros(n_w), newton=(np.zeros(n_mu), np.zeros((n_mu, n_mu)), np.zeros(n_mu)), rail_work=rail_work,
        mu_hi=np.empty(n_w), mu_lo=np.empty(n_w), shift=np.zeros(n_w),
        jump=(np.zeros((n_w, n_w)), np.zeros(n_w), np.zeros(n_w)),
    )  # fmt: skip
    return _march_rows(start, stop, stride, substeps, rail, fnd, veh, contact, sup, excitation, state, record,
                       blowup_m, work)  # fmt: skip


@kernel
def _march_rows(start, stop, stride, substeps, rail, fnd, veh, contact, sup, excitation, state, record, blowup_m, work):
    """`advance_steps` with its scratch arrays `work` (StepWork)."""
    nz = state.u_z.shape[0]
    h = state.u_f.shape[1] // 2
    n_w = excitation.x_wheels0.shape[0]
    ns = state.u_s.shape[0]
    dt_row, speed = excitation.dt, excitation.speed
    dt = stride * dt_row / substeps
    per_row = excitation.per_row
    e_step = stride * per_row // substeps
    dt_e = dt_row / per_row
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
    n_probes = 3 * n_w if contact.derivatives else n_w
    # ---- work arrays
    prb, Xa, Ya, Xb, Yb, YT, PY, BY = work.prb, work.Xa, work.Ya, work.Xb, work.Yb, work.YT, work.PY, work.BY
    e_w, e_v, x_now, probe_work = work.e_w, work.e_v, work.x_now, work.probe_work
    bz, new_z, ys_new = work.bz, work.new_z, work.ys_new
    w_s, w_b, pad_v, r_s, pad_load, force = work.w_s, work.w_b, work.pad_v, work.r_s, work.pad_load, work.force
    prb_used, PY_used = prb[:n_probes], PY[:n_probes]
    n_layers = fnd.layers.shape[0]
    r_p, load_s, load_b = work.r_p, work.load_s, work.load_b
    f_load = fnd.load if n_layers == 0 else (load_s, load_b)
    u_top, vh_top = fu_b, fvh_b
    if fnd.ground_layer >= 0:
        u_top, vh_top = state.u_p[fnd.ground_layer], state.vh_p[fnd.ground_layer]
    b_s, cvs, q_s, new_s = work.b_s, work.cvs, work.q_s, work.new_s
    small, rhs, m0 = work.small, work.rhs, work.m0
    sleeper_space = rail.route == SLEEPER_SPACE
    rail_work = work.rail_work
    residual, jac, delta = work.newton
    mu_hi, mu_lo = work.mu_hi, work.mu_lo
    jumps = excitation.restart.shape[0] > 0
    shift, (jump_A, jump_b, jump_x) = work.shift, work.jump
    for step in range(start + stride, stop + 1, stride):
        for w in range(n_w):
            mu_hi[w], mu_lo[w] = -np.inf, np.inf
        for sub in range(1, substeps + 1):  # substeps Newmark steps, the record at the last
            e = (step - stride) * per_row + sub * e_step  # excitation row (the sub-grid excitation.per_row per row)
            t = e * dt_e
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
            if not sleeper_space:
                for i in range(nz):
                    bz[i] = 0.0
                for p in range(2):
                    rows_dot_add(
                        rail.maps[p], pad_load[p * h : (p + 1) * h], bz[rail.map_rows[p, 0] : rail.map_rows[p, 1]]
                    )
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
            if sleeper_space:
                _sleeper_space_products(rail, sup, pad_load, ah_z, prb, n_w, n_probes, rail_work, PY, BY)
            else:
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
            r, rd, rdd = excitation.r[e], excitation.rd[e], excitation.rdd[e]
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
                    m0[w] += (
                        -f_w[w] + m_w[w] * (-phi_ah - 2.0 * speed * dphi_vh + rdd[w]) + c_ww[w] * (rd[w] - phi_vh) - cv
                    )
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
                small[i, i] += A[i, 0] * contact.residual_m_N
            for s_ in range(n_h):  # G = −k_eff e − K_b g + C_b ê, e = e_w + β·z + Σ C P (SupportOps)
                i = n_w + s_
                ke = sup.k_eff[s_]
                rhs[i] = -ke * (e_w[s_] + BY[s_, 0]) - sup.k_gap[s_] + sup.c[s_] * e_v[s_]
                for j in range(n_mu):
                    small[i, j] = -ke * BY[s_, 1 + j] + (ke * sup.C[s_, j - n_w] if j >= n_w else 0.0)
            if _solve_contacts(contact, n_w, small, rhs, state.mu, residual, jac, delta) < 0:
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
            if sleeper_space:
                _sleeper_space_response(rail, sup, mu, n_w, prb, rail_work, new_z, ys_new)
            else:
                for i in range(nz):
                    new_z[i] = YT[0, i]
                for j in range(n_mu):
                    m = mu[j]
                    for i in range(nz):
                        new_z[i] -= YT[1 + j, i] * m
                for p in range(2):
                    columns_times(
                        rail.maps[p], new_z[rail.map_rows[p, 0] : rail.map_rows[p, 1]], ys_new[p * h : (p + 1) * h]
                    )
            for s_ in range(n_h):  # the supports' push on their sleepers and blocks
                p_s = mu[n_w + s_]
                for k in range(2 * h):
                    w_s[k] += p_s * sup.W_s[s_, k]
                    w_b[k] += p_s * sup.W_b[s_, k]
            advance_foundation(
                fnd.chain, fnd.middle, fnd.coef, ys_new, w_s, w_b, fu_s, fu_b, fvh_s, fvh_b, fah_s, fah_b, ys_vh, c4
            )
            if n_layers > 0:
                advance_layers(fnd.layers, r_p, fu_s, fu_b, state.u_p, state.vh_p, state.ah_p, c4)
            advance(new_z, u_z, vh_z, ah_z, c4)
            advance(new_s, u_s, vh_s, ah_s, c4)
            if jumps:
                restart_at_jump(excitation.restart[e], prb, rail.mass, m_w, ah_z, mu, shift, jump_A, jump_b, jump_x)
            for w in range(n_w):
                mu_hi[w], mu_lo[w] = max(mu_hi[w], mu[w]), min(mu_lo[w], mu[w])
        record_foundation(
            fu_s, fu_b, u_top, vh_top, ac, fnd.coef, fnd.kind, fnd.scale, fnd.index, force, record.f[step]
        )
        ok = True
        for i in range(nz):
            record.z[step, rail.order[i]] = u_z[i]
        for i in range(ns):
            record.s[step, i] = u_s[i]
            ok = ok and abs(u_s[i]) < 10.0 * blowup_m
        for w in range(n_w):
            record.mu[step, w] = mu[w]
            record.mu_max[step, w], record.mu_min[step, w] = mu_hi[w], mu_lo[w]
            under = PY[w, 0] - contact.residual_m_N * mu[w]
            for j in range(n_mu):
                under -= PY[w, 1 + j] * (mu[j] - shift[j] if j < n_w else mu[j])  # μ as the rail was solved with
            record.under[step, w] = under
            ok = ok and abs(under) < blowup_m and abs(mu[w]) < 1e300
        for s_ in range(n_h):
            record.support[step, s_] = mu[n_w + s_]
        if stride > 1:
            for rows in (record.z, record.f, record.s, record.mu, record.mu_max, record.mu_min, record.under,
                         record.support):  # fmt: skip
                fill_rows(rows, step - stride, step)
        if not ok:
            return step, DIVERGED
    return stop, OK

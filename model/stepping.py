"""Newmark average-acceleration stepping with the system's structure exploited.

Each step solves ``(K + 4/dt² M + 2/dt C) u_{n+1} = b`` for the whole vehicle–track system. The
constant track part (rail + pads + foundation) is condensed once onto the rail coordinates:
the foundation is banded (sleeper i couples to block i, block i to i ± 1), so
``H = (S_zz − S_zf S_ff⁻¹ S_fz)⁻¹`` is formed once and reused. Only the four contacts move; they
enter through the wheel "probes" φ(x_w), φ'(x_w), φ''(x_w) and a generalized contact force μ
(the contact force itself in both models), which leaves a small dense system per step:

    rail:    u_z = H b'_z − H Φ_w μ
    contact: μ_i = Σ_d A_id ψ_d(x_wi)ᵀ u_z + (B u_s)_i + m0_i
    vehicle: D u_s + G μ + E Ψᵀ u_z = b_s

Model 1 (contact springs): A = (K_w, 0, 0), B = −K_w E_w, G = −E_wᵀ, E = 0, m0 = K_w r.
Model 2 (rigid contact): μ_i is the wheel's own equation M_w ÿ_w + C ẏ + K y − F with
ÿ_w = φᵀz̈ + 2Vφ'ᵀż + V²φ''ᵀz + r̈ (the L̇, L̈ terms of MODEL.md), and the wheels leave u_s.
Trapezoidal time integration conserves the energy of an undamped linear system exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.linalg as sla

from .chain import chain_factor, chain_parts, chain_solve, sleeper_compliance
from .system import System
from .vehicle import WHEELS

@dataclass(frozen=True)
class Stepper:
    """Everything the compiled loop needs for one (system, dt, model), precomputed once."""

    model: int
    dt_s: float
    speed_m_s: float
    H_blocks: tuple                  # condensed rail inverse H as diagonal blocks (see split_by_symmetry)
    H_index: tuple                   # the rail coordinates of each block
    rail_mass_diag: np.ndarray
    rail_load: np.ndarray            # F_z (gravity)
    sleeper_map: tuple               # Φ_s split by symmetry for the loop: see sleeper_map
    chain_factors: tuple             # S_ff in chain form, factorized (chain.chain_factor)
    chain_damping: tuple             # C_f in chain form (ss, sb, bb, bb_off), for C v̂
    foundation_mass: np.ndarray      # (2N,) [sleepers, ballast]
    foundation_load: np.ndarray
    pad_stiffness_eff: float         # K_p + 2/dt C_p
    pad_damping: float
    subgrade_stiffness: float
    subgrade_damping: float
    vehicle_elimination: tuple       # the constant vehicle block eliminated: see eliminate_vehicle
    small_mass: np.ndarray           # (n_s,)
    small_damping: np.ndarray        # (n_s, n_s)
    small_load: np.ndarray           # (n_s,)
    A: np.ndarray                    # (4, 3)
    wheel_coupling: tuple            # Model 2: (K_v[:6, w], C_v[:6, w], C_v[w, :6], k_ww, c_ww, M_w, F_w)
    length_m: float
    n_harmonics: int

    def loop_operators(self) -> tuple:
        """The operators in the order `newmark_loop` takes them."""
        return (self.H_blocks, self.H_index, self.rail_mass_diag, self.rail_load, self.sleeper_map,
                self.chain_factors, self.chain_damping, self.foundation_mass, self.foundation_load,
                self.pad_stiffness_eff, self.pad_damping, self.subgrade_stiffness, self.subgrade_damping,
                self.vehicle_elimination, self.small_mass, self.small_damping, self.small_load, self.A,
                self.wheel_coupling)


def split_by_symmetry(H: np.ndarray, k: int):
    """Split H into its even and odd parts when the track is symmetric about mid-rail.

    Under x → l − x the basis functions 1 and cos κ_n x are even and f and sin κ_n x odd; with
    sleepers at (i − ½)·l_s filling the rail, the track is symmetric, so H does not couple the two
    sets and each step needs two half-size products instead of one full one. Otherwise (a sleeper
    spacing that does not divide the rail) H stays whole.
    """
    even = np.concatenate([[0], np.arange(2 + k, 2 + 2 * k)])
    odd = np.concatenate([[1], np.arange(2, 2 + k)])
    if np.abs(H[np.ix_(even, odd)]).max() <= 1e-13 * np.abs(H).max():
        return ((np.ascontiguousarray(H[np.ix_(even, even)]), np.ascontiguousarray(H[np.ix_(odd, odd)])),
                (even, odd))
    return (np.ascontiguousarray(H), np.zeros((0, 0))), (np.arange(2 + 2 * k), np.zeros(0, dtype=np.int64))


def sleeper_map(Phi: np.ndarray, index: tuple) -> tuple:
    """Φ_s in the form the loop multiplies with: (half, Pe, Po, PeT, PoT, ie, io).

    When H splits (the track is symmetric), an even function has equal values at mirrored
    sleepers i and N−1−i and an odd one opposite values, so Φ_s z and Φ_sᵀp need only the first
    ⌈N/2⌉ sleepers' rows of the even and odd columns: half the work. Otherwise `half` is 0 and Pe
    is the whole Φ_s.
    """
    even, odd = index
    n = Phi.shape[0]
    if odd.shape[0] == 0:
        return (0, np.ascontiguousarray(Phi), np.zeros((0, 0)), np.ascontiguousarray(Phi.T), np.zeros((0, 0)),
                even, odd)
    half = (n + 1) // 2
    Pe, Po = Phi[:half][:, even], Phi[:half][:, odd]
    return (half, np.ascontiguousarray(Pe), np.ascontiguousarray(Po), np.ascontiguousarray(Pe.T),
            np.ascontiguousarray(Po.T), even, odd)


def eliminate_vehicle(D: np.ndarray, B: np.ndarray, G: np.ndarray, E: np.ndarray) -> tuple:
    """The vehicle block D is the same at every step, so it is eliminated once.

    From D u_s = b_s − E P₀ − (G − E P₁) μ (P = Ψᵀ[H b'_z, HΦ_w], the step's probe products),
    u_s = D⁻¹b_s − D⁻¹E P₀ − (D⁻¹G − D⁻¹E P₁) μ, which leaves a 4×4 system in μ per step.
    Returns (D⁻¹, D⁻¹G, D⁻¹E, B D⁻¹, B D⁻¹G, B D⁻¹E, n_E) with n_E the probe columns E uses.
    """
    D_inv = np.linalg.inv(D)
    used = np.flatnonzero(np.abs(E).max(axis=0) > 0)
    n_E = int(used.max()) + 1 if used.size else 0
    BD = B @ D_inv
    return tuple(np.ascontiguousarray(x) for x in (D_inv, D_inv @ G, D_inv @ E, BD, BD @ G, BD @ E)) + (n_E,)


def build_stepper(system: System, dt_s: float, model: int) -> Stepper:
    """Precompute the condensed rail inverse and the small system for steps of `dt_s`."""
    sc = system.scenario
    f, v = sc.foundation, sc.vehicle
    am, ac = 4.0 / dt_s**2, 2.0 / dt_s
    n_s = system.n_sleepers
    kp_eff = f.pad_stiffness_N_m + ac * f.pad_damping_N_s_m
    # ---- foundation (sleepers + ballast below the pads, the pads' sleeper side included)
    S_ff = system.foundation_stiffness + am * np.diag(system.foundation_mass) + ac * system.foundation_damping
    S_ff[np.arange(n_s), np.arange(n_s)] += kp_eff
    chain = chain_factor(S_ff, n_s)
    G_ss = sleeper_compliance(chain)                                   # (S_ff⁻¹)_ss, once
    Phi = system.sleeper_basis
    S_cond = (system.rail_stiffness + am * system.rail_mass + kp_eff * Phi.T @ Phi
              - kp_eff**2 * Phi.T @ G_ss @ Phi)
    H = sla.cho_solve(sla.cho_factor(S_cond), np.eye(system.n_rail))
    H_blocks, H_index = split_by_symmetry(0.5 * (H + H.T), sc.rail.n_harmonics)
    # ---- vehicle: the small system
    Kv, Cv, Mv = system.vehicle_stiffness, system.vehicle_damping, system.vehicle_mass
    Fv = system.gravity_load[:10]
    w = list(WHEELS)
    speed = sc.run.speed_m_s
    if model == 1:
        kw = v.contact_stiffness_N_m
        D = Kv + am * np.diag(Mv) + ac * Cv
        A = np.tile([kw, 0.0, 0.0], (4, 1))
        Ew = np.zeros((4, 10))
        Ew[np.arange(4), w] = 1.0
        B, G, E = -kw * Ew, -Ew.T, np.zeros((10, 12))
        small_mass, small_damping, small_load = Mv, Cv, Fv
        coupling = (np.zeros((10, 4)), np.zeros((10, 4)), np.zeros((4, 10))) + tuple(np.zeros(4) for _ in range(4))
    else:
        s = slice(0, 6)
        D = (Kv + am * np.diag(Mv) + ac * Cv)[s, s]
        mw, cww, kww = Mv[w], np.diag(Cv)[w], np.diag(Kv)[w]
        A = np.column_stack([mw * am + cww * ac + kww, speed * (2 * mw * ac + cww), mw * speed**2])
        B = (Kv + ac * Cv)[np.ix_(w, range(6))]
        G = np.zeros((6, 4))
        E = np.zeros((6, 12))
        E[:, 0:4] = (Kv + ac * Cv)[s, w]
        E[:, 4:8] = speed * Cv[s, w]
        small_mass, small_damping, small_load = Mv[s], Cv[s, s], Fv[s]
        coupling = tuple(np.ascontiguousarray(a) for a in (Kv[s, w], Cv[s, w], Cv[np.ix_(w, range(6))],
                                                           kww, cww, mw, Fv[w]))
    return Stepper(
        model=model, dt_s=float(dt_s), speed_m_s=speed, H_blocks=H_blocks, H_index=H_index,
        rail_mass_diag=np.diag(system.rail_mass).copy(), rail_load=system.gravity_load[system.rail].copy(),
        sleeper_map=sleeper_map(Phi, H_index), chain_factors=chain,
        chain_damping=chain_parts(system.foundation_damping, n_s),
        foundation_mass=system.foundation_mass.copy(), foundation_load=system.gravity_load[system.foundation].copy(),
        pad_stiffness_eff=kp_eff, pad_damping=f.pad_damping_N_s_m,
        subgrade_stiffness=f.subgrade_stiffness_N_m, subgrade_damping=f.subgrade_damping_N_s_m,
        vehicle_elimination=eliminate_vehicle(D, B, G, E), small_mass=np.ascontiguousarray(small_mass),
        small_damping=np.ascontiguousarray(small_damping), small_load=np.ascontiguousarray(small_load),
        A=np.ascontiguousarray(A), wheel_coupling=coupling, length_m=sc.rail.length_m,
        n_harmonics=sc.rail.n_harmonics)


# ====================================================================== compiled kernels
@numba.njit(cache=True, fastmath=True, nogil=True)
def _probes(x, length, k, out, w):
    """φ(x), φ'(x), φ''(x) into rows w, 4 + w, 8 + w of out (basis order of rail_basis.py),
    by angle recurrence."""
    kappa1 = 2.0 * np.pi / length
    c1, s1 = np.cos(kappa1 * x), np.sin(kappa1 * x)
    c, s = 1.0, 0.0
    f0 = x / length - 0.5
    f1 = 1.0 / length
    f2 = 0.0
    for n in range(1, k + 1):
        c, s = c * c1 - s * s1, s * c1 + c * s1
        kap = kappa1 * n
        a = 1.0 / (np.pi * n)
        out[w, 1 + n], out[w, 1 + k + n] = s, c
        out[4 + w, 1 + n], out[4 + w, 1 + k + n] = kap * c, -kap * s
        out[8 + w, 1 + n], out[8 + w, 1 + k + n] = -kap * kap * s, -kap * kap * c
        f0 += a * s
        f1 += a * kap * c
        f2 -= a * kap * kap * s
    out[w, 0], out[4 + w, 0], out[8 + w, 0] = 1.0, 0.0, 0.0
    out[w, 1], out[4 + w, 1], out[8 + w, 1] = f0, f1, f2


@numba.njit(cache=True, fastmath=True, nogil=True)
def _foundation_rhs(u, v, a, ys_u, ys_v, am, ac, c4, c_ss, c_sb, c_bb, c_off, m_f, f_f, cp, vh, b, pad_v):
    """b = F + M â + C v̂ for the foundation (chain damping C_f, pads' damping on the sleeper side)
    and the pads' relative velocity v̂_rail(x_i) − v̂_s,i; branch-free loops that vectorize."""
    n = ys_u.shape[0]
    for i in range(2 * n):
        vh[i] = ac * u[i] + v[i]
        b[i] = f_f[i] + m_f[i] * (am * u[i] + c4 * v[i] + a[i])
    for i in range(n):
        pad_v[i] = ac * ys_u[i] + ys_v[i] - vh[i]
        b[i] += c_ss[i] * vh[i] + c_sb[i] * vh[n + i] - cp * pad_v[i]
        b[n + i] += c_sb[i] * vh[i] + c_bb[i] * vh[n + i]
    for i in range(n - 1):                   # ballast shear damping, block i – block i + 1
        b[n + i] += c_off[i] * vh[n + i + 1]
    for i in range(1, n):
        b[n + i] += c_off[i - 1] * vh[n + i - 1]


@numba.njit(cache=True, fastmath=True, nogil=True)
def _matvec(A, x, y):
    """y = A x: BLAS for large matrices, a plain loop for small ones (where a BLAS call costs more)."""
    if A.shape[0] * A.shape[1] >= 4096:
        np.dot(A, x, y)
        return
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        y[i] = acc


@numba.njit(cache=True, fastmath=True, nogil=True)
def _symmetric_times(A, XT, YT):
    """YT = (A X)ᵀ = XT A for a symmetric A, columns of X stored as rows of XT (contiguous loops)."""
    if A.shape[0] * A.shape[1] >= 1024:
        np.dot(XT, A, YT)
        return
    for c in range(XT.shape[0]):
        for i in range(A.shape[0]):
            acc = 0.0
            for j in range(A.shape[1]):
                acc += A[i, j] * XT[c, j]
            YT[c, i] = acc


@numba.njit(cache=True, fastmath=True, nogil=True)
def _row_dots(P, YT, out):
    """out[p, c] = P[p] · YT[c]: every probe against every column."""
    for p in range(P.shape[0]):
        for c in range(YT.shape[0]):
            acc = 0.0
            for i in range(P.shape[1]):
                acc += P[p, i] * YT[c, i]
            out[p, c] = acc


@numba.njit(cache=True, fastmath=True, nogil=True)
def _columns_times(AT, x, y):
    """y = A x with A stored transposed (AT = Aᵀ, contiguous rows): a sum of contiguous axpys,
    which vectorizes (BLAS only pays for large A)."""
    if AT.shape[0] * AT.shape[1] >= 4096:
        np.dot(x, AT, y)
        return
    for i in range(y.shape[0]):
        y[i] = 0.0
    for j in range(AT.shape[0]):
        xj = x[j]
        for i in range(AT.shape[1]):
            y[i] += AT[j, i] * xj


@numba.njit(cache=True, fastmath=True, nogil=True)
def _sleeper_values(smap, z, ys, ze, zo, ve, vo):
    """ys = Φ_s z (rail displacement at the sleepers), using the mirror symmetry when present."""
    half, Pe, Po, PeT, PoT, ie, io = smap
    if half == 0:
        _columns_times(PeT, z, ys)
        return
    n = ys.shape[0]
    for i in range(ie.shape[0]):
        ze[i] = z[ie[i]]
    for i in range(io.shape[0]):
        zo[i] = z[io[i]]
    _columns_times(PeT, ze, ve)
    _columns_times(PoT, zo, vo)
    for i in range(half):
        ys[i] = ve[i] + vo[i]
        ys[n - 1 - i] = ve[i] - vo[i]


@numba.njit(cache=True, fastmath=True, nogil=True)
def _sleeper_loads(smap, p, out, pe, po, ze, zo):
    """out = Φ_sᵀ p (generalized rail force of the sleeper forces p), using the mirror symmetry."""
    half, Pe, Po, PeT, PoT, ie, io = smap
    if half == 0:
        _matvec(PeT, p, out)
        return
    n = p.shape[0]
    for i in range(half):
        j = n - 1 - i
        if j == i:
            pe[i], po[i] = p[i], 0.0
        else:
            pe[i], po[i] = p[i] + p[j], p[i] - p[j]
    _matvec(PeT, pe, ze)
    _matvec(PoT, po, zo)
    for i in range(ie.shape[0]):
        out[ie[i]] = ze[i]
    for i in range(io.shape[0]):
        out[io[i]] = zo[i]


@numba.njit(cache=True, fastmath=True, nogil=True)
def _solve_small(A, b, x):
    """Gaussian elimination with partial pivoting for the per-step 4×4 system; A, b are overwritten."""
    n = b.shape[0]
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(A[i, c]) > abs(A[p, c]):
                p = i
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            b[c], b[p] = b[p], b[c]
        inv = 1.0 / A[c, c]
        for i in range(c + 1, n):
            f = A[i, c] * inv
            if f != 0.0:
                for j in range(c, n):
                    A[i, j] -= f * A[c, j]
                b[i] -= f * b[c]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]


@numba.njit(cache=True, fastmath=True, nogil=True)
def _newmark_update(u_new, u, v, a, am, ac, c4):
    """Average-acceleration update of (u, v, a) to the new displacement, in place."""
    for i in range(u.shape[0]):
        du = u_new[i] - u[i]
        v_new = ac * du - v[i]
        a[i] = am * du - c4 * v[i] - a[i]
        v[i] = v_new
        u[i] = u_new[i]


@numba.njit(cache=True, fastmath=True, nogil=True)
def newmark_loop(model, dt, speed, x_wheels0, n_steps, length, k,
                 H_blocks, H_index, m_r, f_z, smap, chain, cdamp, m_f, f_f, kp_eff, cp, ksg, csg,
                 elimination, m_s, C_s, f_s, A, coupling,
                 r_all, rd_all, rdd_all,
                 u_z, v_z, a_z, u_f, v_f, a_f, u_s, v_s, a_s,
                 out_z, out_f, out_s, out_mu, out_under, blowup_m):
    """March n_steps; state arrays are updated in place; returns the last good step (n_steps if none blew)."""
    nz = u_z.shape[0]
    nf = u_f.shape[0]
    n_sl = nf // 2
    ns = u_s.shape[0]
    am, ac, c4 = 4.0 / (dt * dt), 2.0 / dt, 4.0 / dt
    inv_ss, sb, off, mth, inv_d = chain
    kv_sw, cv_sw, cv_ws, k_ww, c_ww, m_w, f_w = coupling
    c_ss, c_sb, c_bb, c_off = cdamp
    probes = np.zeros((12, nz))                   # row d*4 + w: ψ_d(x_w)
    XT = np.zeros((5, nz))                        # columns [b'_z, φ(x_w1..4)] as rows
    YT = np.zeros((5, nz))                        # H applied to them
    Ha, Hb = H_blocks
    ia, ib = H_index
    Xa, Ya = np.zeros((5, ia.shape[0])), np.zeros((5, ia.shape[0]))
    Xb, Yb = np.zeros((5, ib.shape[0])), np.zeros((5, ib.shape[0]))
    PY = np.zeros((12, 5))                        # Ψᵀ [h0, HΦ_w]
    ys_u, ys_v, ys_a = np.zeros(n_sl), np.zeros(n_sl), np.zeros(n_sl)
    half = smap[0]
    ze, zo = np.zeros(ia.shape[0]), np.zeros(ib.shape[0])
    ve, vo, pe, po = np.zeros(max(half, 1)), np.zeros(max(half, 1)), np.zeros(max(half, 1)), np.zeros(max(half, 1))
    _sleeper_values(smap, u_z, ys_u, ze, zo, ve, vo)
    _sleeper_values(smap, v_z, ys_v, ze, zo, ve, vo)
    _sleeper_values(smap, a_z, ys_a, ze, zo, ve, vo)
    ys_new = np.zeros(n_sl)
    ah_z, vh_z, bz, new_z = np.zeros(nz), np.zeros(nz), np.zeros(nz), np.zeros(nz)
    vh_f, b_f, w_f, tmp_f, e_f, new_f = (np.zeros(nf), np.zeros(nf), np.zeros(nf), np.zeros(nf),
                                         np.zeros(nf), np.zeros(nf))
    ah_s, vh_s, b_s, cvs = np.zeros(ns), np.zeros(ns), np.zeros(ns), np.zeros(ns)
    pad_v = np.zeros(n_sl)
    D_inv, D_inv_G, D_inv_E, BD_inv, BD_inv_G, BD_inv_E, n_E = elimination
    q_s, new_s = np.zeros(ns), np.zeros(ns)
    small4, rhs4, mu = np.zeros((4, 4)), np.zeros(4), np.zeros(4)
    m0 = np.zeros(4)
    for step in range(1, n_steps + 1):
        t = step * dt
        # ---------------- right-hand sides from the known state (b = F + M â + C v̂)
        for i in range(nz):
            ah_z[i] = am * u_z[i] + c4 * v_z[i] + a_z[i]
            vh_z[i] = ac * u_z[i] + v_z[i]
        _foundation_rhs(u_f, v_f, a_f, ys_u, ys_v, am, ac, c4, c_ss, c_sb, c_bb, c_off, m_f, f_f, cp, vh_f,
                        b_f, pad_v)
        chain_solve(inv_ss, sb, off, mth, inv_d, b_f, w_f)
        for i in range(n_sl):
            pad_v[i] = cp * pad_v[i] + kp_eff * w_f[i]
        _sleeper_loads(smap, pad_v, bz, pe, po, ze, zo)
        for i in range(nz):
            XT[0, i] = bz[i] + f_z[i] + m_r[i] * ah_z[i]
        for i in range(ns):
            ah_s[i] = am * u_s[i] + c4 * v_s[i] + a_s[i]
            vh_s[i] = ac * u_s[i] + v_s[i]
        _matvec(C_s, vh_s, cvs)
        for i in range(ns):
            b_s[i] = f_s[i] + m_s[i] * ah_s[i] + cvs[i]
        # ---------------- wheel probes at t_{n+1}, one pass over H for [b'_z, φ(x_w1..4)]
        for w in range(4):
            _probes(x_wheels0[w] + speed * t, length, k, probes, w)
        for w in range(4):
            XT[1 + w] = probes[w]
        for c in range(5):
            for i in range(ia.shape[0]):
                Xa[c, i] = XT[c, ia[i]]
            for i in range(ib.shape[0]):
                Xb[c, i] = XT[c, ib[i]]
        _symmetric_times(Ha, Xa, Ya)
        if ib.shape[0] > 0:
            _symmetric_times(Hb, Xb, Yb)
        for c in range(5):
            for i in range(ia.shape[0]):
                YT[c, ia[i]] = Ya[c, i]
            for i in range(ib.shape[0]):
                YT[c, ib[i]] = Yb[c, i]
        _row_dots(probes, YT, PY)
        r, rd, rdd = r_all[step], rd_all[step], rdd_all[step]
        if model == 1:
            for w in range(4):
                m0[w] = A[w, 0] * r[w]
        else:
            for w in range(4):
                phi_ah, phi_vh, dphi_vh = 0.0, 0.0, 0.0
                for i in range(nz):
                    phi_ah += probes[w, i] * ah_z[i]
                    phi_vh += probes[w, i] * vh_z[i]
                    dphi_vh += probes[4 + w, i] * vh_z[i]
                cv = 0.0
                for j in range(ns):
                    cv += cv_ws[w, j] * vh_s[j]
                m0[w] = (-f_w[w] + m_w[w] * (-phi_ah - 2.0 * speed * dphi_vh + rdd[w])
                         + c_ww[w] * (rd[w] - phi_vh) - cv + k_ww[w] * r[w])
                for j in range(ns):
                    b_s[j] -= kv_sw[j, w] * r[w] + cv_sw[j, w] * (rd[w] - phi_vh)
        # ---------------- the 4×4 system in μ left after eliminating the vehicle (eliminate_vehicle)
        _matvec(D_inv, b_s, q_s)
        for i in range(4):
            acc = m0[i]
            for d in range(3):
                acc += A[i, d] * PY[d * 4 + i, 0]
            for j in range(ns):
                acc += BD_inv[i, j] * b_s[j]
            for p in range(n_E):
                acc -= BD_inv_E[i, p] * PY[p, 0]
            rhs4[i] = acc
            for j in range(4):
                acc = BD_inv_G[i, j] + (1.0 if i == j else 0.0)
                for d in range(3):
                    acc += A[i, d] * PY[d * 4 + i, 1 + j]
                for p in range(n_E):
                    acc -= BD_inv_E[i, p] * PY[p, 1 + j]
                small4[i, j] = acc
        _solve_small(small4, rhs4, mu)
        for a_ in range(ns):
            acc = q_s[a_]
            for p in range(n_E):
                acc -= D_inv_E[a_, p] * PY[p, 0]
            for j in range(4):
                g = D_inv_G[a_, j]
                for p in range(n_E):
                    g -= D_inv_E[a_, p] * PY[p, 1 + j]
                acc -= g * mu[j]
            new_s[a_] = acc
        # ---------------- back-substitution and Newmark updates
        for i in range(nz):
            new_z[i] = YT[0, i] - YT[1, i] * mu[0] - YT[2, i] * mu[1] - YT[3, i] * mu[2] - YT[4, i] * mu[3]
        _sleeper_values(smap, new_z, ys_new, ze, zo, ve, vo)
        for i in range(n_sl):
            e_f[i] = kp_eff * ys_new[i]
            e_f[n_sl + i] = 0.0
        chain_solve(inv_ss, sb, off, mth, inv_d, e_f, tmp_f)
        for i in range(nf):
            new_f[i] = w_f[i] + tmp_f[i]
        _newmark_update(new_f, u_f, v_f, a_f, am, ac, c4)
        for i in range(n_sl):                 # record the foundation while it is in cache
            out_f[step, i] = u_f[i]
            out_f[step, n_sl + i] = u_f[n_sl + i]
            out_f[step, nf + i] = -(ksg * u_f[n_sl + i] + csg * v_f[n_sl + i])
        _newmark_update(new_z, u_z, v_z, a_z, am, ac, c4)
        _newmark_update(ys_new, ys_u, ys_v, ys_a, am, ac, c4)
        _newmark_update(new_s, u_s, v_s, a_s, am, ac, c4)
        # ---------------- record
        out_z[step] = u_z
        out_s[step] = u_s
        worst = 0.0
        for w in range(4):
            out_mu[step, w] = mu[w]
            under = PY[w, 0] - PY[w, 1] * mu[0] - PY[w, 2] * mu[1] - PY[w, 3] * mu[2] - PY[w, 4] * mu[3]
            out_under[step, w] = under
            worst = max(worst, abs(under))
        for i in range(ns):
            worst = max(worst, abs(u_s[i]) / 10.0)
        if not worst < blowup_m:
            return step
    return n_steps

"""Setup of the structured Newmark stepper: the operators `step_loop.advance_steps` runs on.

The constant track part (rail + pads + foundation) is condensed once onto the rail coordinates,
``H = (S_zz − S_zf S_ff⁻¹ S_fz)⁻¹``, the foundation chain S_ff being solved in O(N) per sleeper
(chain.py). The foundation is stepped as two half chains (foundation_layout.py): the mirror
split when the track is mirror-symmetric, the twisted one otherwise. The rail splits into its
even and odd functions when H does not couple them (a symmetric track). The vehicle block D
is the same at every step, so it is eliminated once (`eliminate_vehicle`). The contact law
decides the rest (contact_laws.py). Every route is tested against a dense Newmark reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from . import foundation as fnd
from .chain import chain_solve_rows, factor_parts, sleeper_compliance
from .contact_laws import HERTZ, ContactLaw
from .foundation_layout import MIRROR, FoundationLayout
from .layer_chain import INV_S_PP, LOAD
from .sleeper_space import DENSE_H, SLEEPER_SPACE, cheaper_route, sleeper_space_rail
from .step_loop import ContactOps, FoundationOps, RailOps, SupportOps, VehicleOps
from .system import System
from .vehicle import WHEELS

CONTACT_TOLERANCE_OF_LOAD = 1e-9  # Newton's step on the contact forces, relative to the static wheel load
CONTACT_MAX_ITERATIONS = 60


@dataclass(frozen=True)
class Stepper:
    """Everything the compiled loop needs for one (system, dt, contact law), precomputed once."""

    law: ContactLaw
    dt_s: float
    speed_m_s: float
    layout: FoundationLayout
    rail: RailOps
    foundation: FoundationOps
    vehicle: VehicleOps
    contact: ContactOps
    supports: SupportOps

    @property
    def vehicle_rows(self) -> slice:
        """The vehicle coordinates the loop carries: all 10, or 6 when the wheels ride the rail."""
        return slice(0, self.vehicle.mass.shape[0])


def split_by_symmetry(H: np.ndarray, k: int):
    """Split H into its even and odd parts when the track is symmetric about mid-rail.

    Under x → l − x the basis functions 1 and cos κ_n x are even and f and sin κ_n x odd; with a
    symmetric track H does not couple the two sets and each step needs two half-size products
    instead of one full one. Otherwise H stays whole. Returns ((H_even, H_odd), order) with
    `order` the rail coordinates of the blocks one after the other.
    """
    even = np.concatenate([[0], np.arange(2 + k, 2 + 2 * k)])
    odd = np.concatenate([[1], np.arange(2, 2 + k)])
    if np.abs(H[np.ix_(even, odd)]).max() <= 1e-13 * np.abs(H).max():
        return (
            (np.ascontiguousarray(H[np.ix_(even, even)]), np.ascontiguousarray(H[np.ix_(odd, odd)])),
            np.concatenate([even, odd]),
        )
    return (np.ascontiguousarray(H), np.zeros((0, 0))), np.arange(2 + 2 * k)


def sleeper_maps(Phi_layout: np.ndarray, order: np.ndarray, n_even: int) -> tuple[tuple, np.ndarray]:
    """Φ_s per half chain in the loop's rail order, as (maps, rows).

    `Phi_layout` (n_z, 2, h) is Φ_sᵀ in the foundation layout. When H splits (a symmetric track)
    the even half chain sees only the even rail functions and the odd one only the odd ones, so
    each map keeps just its block's rows; otherwise both take every rail coordinate.
    """
    n_z = Phi_layout.shape[0]
    P = Phi_layout[order]
    rows = np.array([[0, n_z], [0, n_z]])
    # the cross-parity entries are 0 up to the rounding of sin κ_n x_i, which grows with n (2e-13 at
    # k = 150, 4e-13 at k = 300); a layout that is really asymmetric makes them O(1)
    if n_even < n_z and max(np.abs(P[n_even:, 0]).max(), np.abs(P[:n_even, 1]).max()) <= 1e-10 * np.abs(P).max():
        rows = np.array([[0, n_even], [n_even, n_z]])
    return tuple(np.ascontiguousarray(P[rows[p, 0] : rows[p, 1], p]) for p in range(2)), rows


def eliminate_vehicle(D: np.ndarray, B: np.ndarray, G: np.ndarray, E: np.ndarray) -> tuple:
    """The vehicle block D is the same at every step, so it is eliminated once.

    From D u_s = b_s − E P₀ − (G − E P₁) μ (P = Ψᵀ[H b'_z, HΦ_w], the step's probe products),
    u_s = D⁻¹b_s − D⁻¹E P₀ − (D⁻¹G − D⁻¹E P₁) μ, which leaves an n_w × n_w system in μ per step.
    Returns (D⁻¹, D⁻¹G, D⁻¹E, B D⁻¹, B D⁻¹G, B D⁻¹E, n_E) with n_E the probe columns E uses.
    """
    D_inv = np.linalg.inv(D)
    used = np.flatnonzero(np.abs(E).max(axis=0) > 0)
    n_E = int(used.max()) + 1 if used.size else 0
    BD = B @ D_inv
    return tuple(np.ascontiguousarray(x) for x in (D_inv, D_inv @ G, D_inv @ E, BD, BD @ G, BD @ E)) + (n_E,)


def _scalar_if_uniform(values: np.ndarray, real: np.ndarray):
    """One float when every real element shares the value (the kernels' uniform specialization)."""
    v = values[real]
    return float(v[0]) if np.all(v == v[0]) else np.ascontiguousarray(values)


def foundation_operators(
    system: System, dt_s: float, layout: FoundationLayout
) -> tuple[FoundationOps, np.ndarray, tuple]:
    """The foundation's half chains for steps of dt, K_f = k_p − k_p (S_ff⁻¹)_ss k_p (the foundation as
    the pads see it, N × N, physical order), and the factorized chain of S_ff (chain.factor_parts)."""
    am, ac = 4.0 / dt_s**2, 2.0 / dt_s
    props = system.sleeper_props
    kp_eff = props.pad_stiffness_N_m + ac * props.pad_damping_N_s_m
    K_f, C_f = system.foundation_chains
    n = system.n_sleepers
    m_s, m_b = system.foundation_mass[:n], system.foundation_mass[n : 2 * n]
    S_ff = [k + ac * c for k, c in zip(K_f, C_f)]  # K + (4/dt²) M + (2/dt) C + the pads, as a chain
    S_ff[0] = S_ff[0] + am * m_s + kp_eff
    S_ff[2] = S_ff[2] + am * m_b
    layers = system.layer_couplings
    S_ff = layers.condensed_chain(S_ff, layers.step_matrix(dt_s))  # the layers' nodes eliminated
    # ---- the foundation as the pads see it: the rail is condensed to S_zz + Φᵀ K_f Φ
    physical_chain = factor_parts(*S_ff)
    compliance = sleeper_compliance(physical_chain)
    K_f = np.diag(kp_eff) - kp_eff[:, None] * compliance * kp_eff[None, :]
    # ---- the half chains
    halves, coupling = layout.chain(S_ff, pad=1.0)
    h = layout.h
    first, second = (factor_parts(*halves[:, p * h : (p + 1) * h]) for p in range(2))
    inv_ss, sb, off, mult, inv_d = (np.concatenate(parts) for parts in zip(first, second))
    g_a, g_b = coupling * inv_d[h - 1], coupling * inv_d[2 * h - 1]
    damping, damping_coupling = layout.chain(C_f, pad=0.0)
    real = layout.element_index >= 0
    ev = layout.element_values
    coef = tuple(
        _scalar_if_uniform(values, real)
        for values in (
            inv_ss, sb, ev(props.sleeper_mass_kg), ev(props.ballast_mass_kg), damping[0], damping[1],
            ev(props.pad_damping_N_s_m), ev(kp_eff), ev(props.subgrade_stiffness_N_m), ev(props.subgrade_damping_N_s_m),
        )
    )  # fmt: skip
    gravity = layout.to_layout(system.gravity_load[system.foundation].reshape(2, -1)).reshape(2, -1)
    ops = FoundationOps(
        chain=tuple(np.ascontiguousarray(a) for a in (mult, inv_d, off * inv_d)),
        middle=np.array([g_a, g_b, 1.0 / (1.0 - g_a * g_b)]),
        damping=(np.ascontiguousarray(damping[2]), np.ascontiguousarray(damping[3]), np.array([damping_coupling])),
        coef=coef,
        load=(np.ascontiguousarray(gravity[0]), np.ascontiguousarray(gravity[1])),
        kind=layout.kind,
        scale=layout.record_scale,
        index=layout.element_index,
        layers=_layer_elements(layers.step_coefficients(dt_s, system.scenario.run.gravity_m_s2), layout),
        ground_layer=_ground_layer(system),
    )
    return ops, K_f, physical_chain


def _layer_elements(coefficients: np.ndarray, layout: FoundationLayout) -> np.ndarray:
    """(L, 8, N) per-sleeper layer coefficients → (L, 8, 2h) at the layout's elements; a padding
    element gets an inert node (1/S_pp = 1, nothing else). The nodes' weights are a load vector,
    transformed as one (foundation_layout.to_layout), the rest are coefficients."""
    out = np.zeros(coefficients.shape[:2] + (2 * layout.h,))
    for layer, rows in enumerate(coefficients):
        for row, values in enumerate(rows):
            if row == LOAD:
                out[layer, row] = layout.to_layout(values).reshape(-1)
            else:
                out[layer, row] = layout.element_values(values, padding=1.0 if row == INV_S_PP else 0.0)
    return out


def _ground_layer(system: System) -> int:
    names = fnd.layer_names(system.sleeper_props)
    return names.index("under_ballast_mat") if "under_ballast_mat" in names else -1


def rail_operators(
    system: System, dt_s: float, K_f: np.ndarray, layout: FoundationLayout, route: int
) -> tuple[RailOps, callable]:
    """The rail's operators on `route` (sleeper_space.DENSE_H or SLEEPER_SPACE), and X ↦ H X (natural
    order) for the hanging supports' columns."""
    rail = system.scenario.rail
    D = system.rail_stiffness + (4.0 / dt_s**2) * system.rail_mass
    Phi = system.sleeper_basis
    n_z = system.n_rail
    empty1, empty2 = np.zeros(0), np.zeros((0, 0))
    common = {
        "mass": np.diag(system.rail_mass),
        "load": system.gravity_load[system.rail],
        "length": float(rail.length_m),
        "k": int(rail.n_harmonics),
    }
    if route == SLEEPER_SPACE:
        ss = sleeper_space_rail(D, Phi, K_f, layout, system.sleeper_fold)
        order = np.arange(n_z)
        ops = RailOps(
            route=SLEEPER_SPACE, H_even=empty2, H_odd=empty2, order=order, probe_pos=order,
            mass=np.ascontiguousarray(common["mass"]), load=np.ascontiguousarray(common["load"]),
            maps=(empty2, empty2), map_rows=np.zeros((2, 2), dtype=np.int64), length=common["length"], k=common["k"],
            inv_d=ss.arrow.inv_d, border=ss.arrow.border, inv_schur=float(ss.arrow.inv_schur), hub=int(ss.arrow.hub),
            fold_index=ss.fold.index, fold_sign=ss.fold.sign, blocks=ss.blocks, base_T=ss.base_T, W=ss.W, Q=ss.Q,
        )  # fmt: skip
        return ops, ss.times_H
    S_cond = D + Phi.T @ K_f @ Phi
    H = sla.cho_solve(sla.cho_factor(S_cond), np.eye(n_z))
    (H_even, H_odd), order = split_by_symmetry(0.5 * (H + H.T), rail.n_harmonics)
    maps, map_rows = sleeper_maps(layout.to_layout(Phi.T), order, H_even.shape[0])
    ops = RailOps(
        route=DENSE_H, H_even=H_even, H_odd=H_odd, order=order, probe_pos=np.argsort(order),
        mass=np.ascontiguousarray(common["mass"][order]), load=np.ascontiguousarray(common["load"][order]),
        maps=maps, map_rows=map_rows, length=common["length"], k=common["k"],
        inv_d=empty1, border=empty1, inv_schur=0.0, hub=0, fold_index=np.zeros(0, dtype=np.int64),
        fold_sign=empty1, blocks=np.zeros((2, 4), dtype=np.int64), base_T=(empty2, empty2), W=(empty2, empty2),
        Q=(empty2, empty2),
    )  # fmt: skip
    return ops, lambda X: H @ X


def choose_rail_route(system: System, layout: FoundationLayout, law: ContactLaw) -> int:
    """The cheaper of the two routes for this track (sleeper_space.cheaper_route). The sleeper space's
    cost grows with the fold's base columns, so where the dense route is cheaper even with none the
    fold (the basis at the sleepers folded, a System property computed on first use) is not needed."""
    symmetric = layout.kind == MIRROR and system.sleeper_props.is_mirror_symmetric()
    sizes = (system.n_rail, system.n_sleepers)
    if cheaper_route(*sizes, 0, symmetric, len(WHEELS), law.rigid) == DENSE_H:
        return DENSE_H
    return cheaper_route(*sizes, system.sleeper_fold.base.shape[1], symmetric, len(WHEELS), law.rigid)


def vehicle_and_contact_operators(system: System, dt_s: float, law: ContactLaw) -> tuple[VehicleOps, ContactOps]:
    """The vehicle rows the law keeps, D eliminated, and the law's coefficients (contact_laws.py)."""
    am, ac = 4.0 / dt_s**2, 2.0 / dt_s
    v = system.scenario.vehicle
    Kv, Cv, Mv = system.vehicle_stiffness, system.vehicle_damping, system.vehicle_mass
    Fv = system.gravity_load[:10]
    w = list(WHEELS)
    n_w = len(w)
    speed = system.scenario.run.speed_m_s
    if not law.rigid:
        # g = a_r δ with δ = φᵀz − y_w + r: the spring's force (a_r = K_w) or the compression (Hertz, a_r = 1)
        a_r = 1.0 if law.code == HERTZ else v.contact_stiffness_N_m
        D = Kv + am * np.diag(Mv) + ac * Cv
        A = np.tile([a_r, 0.0, 0.0], (n_w, 1))
        Ew = np.zeros((n_w, 10))
        Ew[np.arange(n_w), w] = 1.0
        B, G, E = -a_r * Ew, -Ew.T, np.zeros((10, 3 * n_w))
        rows = slice(0, 10)
        zeros = np.zeros(n_w)
        coupling = (
            np.zeros((10, n_w)),
            np.zeros((10, n_w)),
            np.zeros((n_w, 10)),
            np.full(n_w, a_r),
            zeros,
            zeros,
            zeros,
        )
    else:
        rows = slice(0, 6)
        D = (Kv + am * np.diag(Mv) + ac * Cv)[rows, rows]
        mw, cww, kww = Mv[w], np.diag(Cv)[w], np.diag(Kv)[w]
        A = np.column_stack([mw * am + cww * ac + kww, speed * (2 * mw * ac + cww), mw * speed**2])
        B = (Kv + ac * Cv)[np.ix_(w, range(6))]
        G = np.zeros((6, n_w))
        E = np.zeros((6, 3 * n_w))
        E[:, 0:n_w] = (Kv + ac * Cv)[rows, w]
        E[:, n_w : 2 * n_w] = speed * Cv[rows, w]
        coupling = tuple(
            np.ascontiguousarray(a) for a in (Kv[rows, w], Cv[rows, w], Cv[np.ix_(w, range(6))], kww, cww, mw, Fv[w])
        )
    vehicle = VehicleOps(
        elimination=eliminate_vehicle(D, B, G, E),
        mass=np.ascontiguousarray(Mv[rows]),
        damping=np.ascontiguousarray(Cv[rows, rows]),
        load=np.ascontiguousarray(Fv[rows]),
    )
    wheel_load = -Fv.sum() / n_w
    contact = ContactOps(
        code=law.code,
        flexibility=float(law.flexibility(v)),
        derivatives=law.rigid,
        wheel_equation=law.rigid,
        A=np.ascontiguousarray(A),
        coupling=coupling,
        tolerance_N=CONTACT_TOLERANCE_OF_LOAD * wheel_load,
        max_iterations=CONTACT_MAX_ITERATIONS,
        residual_m_N=law.series_flexibility_m_N(system.scenario.rail, system.n_sleepers),
    )
    return vehicle, contact


def support_operators(
    system: System, dt_s: float, layout: FoundationLayout, chain: tuple, times_H, order: np.ndarray
) -> SupportOps:
    """The hanging sleepers' supports (step_loop.SupportOps) from the factorized chain S_ff (physical
    order) and the condensed rail's X ↦ H X."""
    hanging, n, n_z = system.hanging, system.n_sleepers, system.n_rail
    d = system.hanging_vectors[:, system.foundation]  # the unit pairs on [sleepers, blocks]
    W = chain_solve_rows(chain, d) if hanging.n else np.zeros((0, 2 * n))
    props = system.sleeper_props
    kp_eff = props.pad_stiffness_N_m + (2.0 / dt_s) * props.pad_damping_N_s_m
    beta = (W[:, :n] * kp_eff) @ system.sleeper_basis  # (n_h, n_z) natural order
    element = np.array([int(np.flatnonzero(layout.element_index == j)[0]) for j in hanging.index], dtype=np.int64)
    columns = -times_H(beta.T).T.reshape(hanging.n, n_z)  # −H β_h, natural order
    in_layout = [layout.to_layout(W[:, p * n : (p + 1) * n]).reshape(hanging.n, 2 * layout.h) for p in range(2)]
    return SupportOps(
        element=element,
        W_s=np.ascontiguousarray(in_layout[0]),
        W_b=np.ascontiguousarray(in_layout[1]),
        beta=np.ascontiguousarray(beta[:, order]),
        columns=np.ascontiguousarray(columns[:, order]),
        at_sleepers=np.ascontiguousarray(
            layout.to_layout(columns @ system.sleeper_basis.T).reshape(hanging.n, 2 * layout.h)
        ),
        cross=np.ascontiguousarray(beta @ columns.T),
        C=np.ascontiguousarray(d @ W.T),
        k_eff=hanging.stiffness_N_m + (2.0 / dt_s) * hanging.damping_N_s_m,
        k_gap=hanging.stiffness_N_m * hanging.gap_m,
        c=hanging.damping_N_s_m.copy(),
    )


def build_stepper(system: System, dt_s: float, law: ContactLaw, rail_route: int | None = None) -> Stepper:
    """Precompute the operators of steps of `dt_s` with the contact law `law`, the rail on `rail_route`
    (sleeper_space.DENSE_H or SLEEPER_SPACE; default: the cheaper for this track)."""
    mirror = system.sleeper_props.is_mirror_symmetric() and system.hanging.n == 0
    layout = FoundationLayout.for_track(mirror, system.n_sleepers)
    route = choose_rail_route(system, layout, law) if rail_route is None else rail_route
    foundation, K_f, chain = foundation_operators(system, dt_s, layout)
    rail, times_H = rail_operators(system, dt_s, K_f, layout, route)
    supports = support_operators(system, dt_s, layout, chain, times_H, rail.order)
    vehicle, contact = vehicle_and_contact_operators(system, dt_s, law)
    return Stepper(
        law=law,
        dt_s=float(dt_s),
        speed_m_s=system.scenario.run.speed_m_s,
        layout=layout,
        rail=rail,
        foundation=foundation,
        vehicle=vehicle,
        contact=contact,
        supports=supports,
    )

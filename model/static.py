"""Static equilibrium with the vehicle at rest at any position: K(x) q = F_g (Model 2: reduced form)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import contact
from . import foundation as fnd
from .chain import solve_with_chain
from .contact_laws import HERTZ, contact_law, hertz_in_series
from .errors import DivergenceError
from .layer_chain import eliminate_nodes
from .parameters import RAIL_END_CLEARANCE_M, Scenario
from .system import System, build_system
from .vehicle import WHEELS, wheel_positions


@dataclass(frozen=True)
class StaticSolution:
    """Static state of the whole system with the car-body centre at `x_car_m`."""

    scenario: Scenario
    x_car_m: float
    x_wheels_m: np.ndarray  # (4,)
    coordinates: np.ndarray  # full global q (Model 1 layout, wheels included)
    contact_force_N: np.ndarray  # (4,), compression positive
    system: System
    support_force_N: np.ndarray = field(default_factory=lambda: np.zeros(0))  # hanging sleepers' supports

    @property
    def vehicle(self) -> np.ndarray:
        return self.coordinates[:10]

    @property
    def rail_coords(self) -> np.ndarray:
        return self.coordinates[self.system.rail]

    @property
    def sleeper_m(self) -> np.ndarray:
        return self.coordinates[self.system.sleepers]

    @property
    def ballast_m(self) -> np.ndarray:
        return self.coordinates[self.system.ballast]

    def rail_deflection(self, x_m) -> np.ndarray:
        return self.system.rail_basis_at(x_m) @ self.rail_coords

    @property
    def rail_under_wheels_m(self) -> np.ndarray:
        return self.rail_deflection(self.x_wheels_m)

    @property
    def ground_reaction_N(self) -> float:
        """Total force into the ground: subgrade springs plus the end blocks' shear ties (downward positive)."""
        props = self.system.sleeper_props
        top = fnd.subgrade_top(self.coordinates[self.system.below_pads], props)
        subgrade = fnd.ground_reaction_N(top, np.zeros_like(top), props).sum()
        return float(subgrade + fnd.end_shear_reaction_N(self.ballast_m, props))

    def summary(self) -> dict:
        return {
            "x_car_m": self.x_car_m,
            "model": self.scenario.run.model,
            "x_wheels_m": [float(v) for v in self.x_wheels_m],
            "contact_force_N": [float(v) for v in self.contact_force_N],
            "rail_displacement_under_wheels_m": [float(v) for v in self.rail_under_wheels_m],
            "ground_reaction_N": self.ground_reaction_N,
            "total_weight_N": float(-self.system.gravity_load.sum()),
            "rail_displacement_min_m": float(
                self.rail_deflection(np.linspace(0, self.scenario.rail.length_m, 1501)).min()
            ),
            "sleeper_displacement_max_m": float(np.abs(self.sleeper_m).max()),
            **(
                {"hanging_support_force_N": [float(v) for v in self.support_force_N]}
                if self.scenario.hanging_sleepers
                else {}
            ),
        }


def static_solution(
    scenario: Scenario,
    x_car_m: float | None = None,
    irregularity_m=None,
    system: System | None = None,
    model: int | None = None,
) -> StaticSolution:
    """Solve the static equilibrium with the car-body centre at `x_car_m` (default: the run's x0).

    `irregularity_m` (4,) is r_i at the wheels (default 0). `model` defaults to the scenario's.
    """
    system = system or build_system(scenario)
    x_car = scenario.run.start_position_m if x_car_m is None else float(x_car_m)
    x_w = wheel_positions(scenario.vehicle, x_car)
    _check_on_rail(scenario, x_w, x_car)
    r = np.zeros(4) if irregularity_m is None else np.asarray(irregularity_m, dtype=float)
    model = scenario.run.model if model is None else model
    law = contact_law(model)
    q, force, closed = _with_hanging_supports(
        system, lambda dK, dF: _equilibrium(system, scenario, x_w, r, law, dK, dF)
    )
    d = system.hanging_vectors
    return StaticSolution(
        scenario=scenario,
        x_car_m=x_car,
        x_wheels_m=x_w,
        coordinates=q,
        contact_force_N=force,
        system=system,
        support_force_N=np.where(closed, system.hanging.force_N(d @ q), 0.0),
    )


def _with_hanging_supports(system: System, solve):
    """Solve with each hanging sleeper's support closed or open (hanging.py), by an active set: start
    with all closed, open those that would pull, close those whose gap the sleeper has crossed, until
    the set holds. `solve(ΔK, ΔF)` solves with the closed supports' terms. Returns (q, force, closed)."""
    hanging, d = system.hanging, system.hanging_vectors
    closed = np.ones(hanging.n, dtype=bool)
    for _ in range(2 * hanging.n + 2):
        q, force = solve(*hanging.closed_terms(d, closed))
        now = -(d @ q + hanging.gap_m) > 0  # the gap has closed: the support pushes
        if np.array_equal(now, closed):
            return q, force, closed
        closed = now
    raise DivergenceError("the static start with hanging sleepers found no consistent set of closed supports")


def _equilibrium(system: System, scenario: Scenario, x_w, r, law, dK, dF):
    """(q, contact forces) of the static equilibrium with the extra stiffness and load (ΔK, ΔF)."""
    if law.code == HERTZ:
        return _hertz_equilibrium(system, scenario, x_w, r, law, dK, dF)
    if not law.rigid:
        K = system.stiffness_matrix(x_w)
        K += dK
        q = _solve(system, K, system.gravity_load + system.contact_irregularity_load(x_w, r) + dF)
        a = system.contact_vectors(x_w)
        return q, scenario.vehicle.contact_stiffness_N_m * (a @ q + r)
    K = system.stiffness_matrix(x_w, contact_stiffness_N_m=0.0)
    K += dK
    keep = contact.kept_dofs(system)
    W = contact.wheel_rows(system, x_w)
    K_red = contact.project(K, keep, W, W)
    q_red = _solve(system, K_red, contact.reduced_load(system, x_w, system.gravity_load + dF, r, 0 * r, 0 * r))
    q = contact.expand(system, q_red, x_w, r)
    # constraint force from each wheel's own equation: P = M_w g + (K q)_w − F_w without M ÿ
    w = list(WHEELS)
    return q, (K @ q)[w] - system.gravity_load[w]


def _solve(system: System, K: np.ndarray, F: np.ndarray) -> np.ndarray:
    """K q = F for the global K (or Model 2's reduced one): the resilient layers' nodes (the trailing
    coordinates, layer_chain.py) eliminated first, then the sleeper–block chain (chain.py)."""
    n_nodes = system.n_layers * system.n_sleepers
    if n_nodes == 0:
        return solve_with_chain(K, F, system.n_sleepers)
    K_red, F_red, back = eliminate_nodes(K, F, n_nodes)
    return back(solve_with_chain(K_red, F_red, system.n_sleepers))


def _hertz_equilibrium(system: System, scenario: Scenario, x_w, r, law, dK=0.0, dF=0.0, tolerance: float = 1e-10):
    """K_track q + Σ a_i P_i(δ_i) = F by Newton's method: each iteration a contact spring of the tangent
    stiffness dP/dδ per wheel and the rest of the force, P(δ_n) − k δ_n, as a load (δ = aᵀq + r; the
    law with the rail's truncated harmonics in series, contact_laws.hertz_in_series)."""
    g = law.flexibility(scenario.vehicle)
    series = law.series_flexibility_m_N(scenario.rail, system.n_sleepers)
    a = system.contact_vectors(x_w)
    force = np.full(len(x_w), -system.gravity_load[:10].sum() / len(x_w))  # start from the even share
    delta = g * force ** (2 / 3) + series * force
    for _ in range(50):
        stiffness = hertz_in_series(np.maximum(delta, 1e-9 * g), g, series)[1]  # dP/dδ, kept > 0 while a wheel lifts
        offset = force - stiffness * delta
        K = system.stiffness_matrix(x_w, stiffness)
        K += dK
        load = system.gravity_load + dF - a.T @ (stiffness * r) - a.T @ offset
        q = _solve(system, K, load)
        delta = a @ q + r
        new = law.static_force_N(delta, scenario.vehicle, series)
        converged = np.abs(new - force).max() <= tolerance * np.abs(new).max()
        force = new
        if converged:
            return q, force
    raise DivergenceError("the static equilibrium with Hertz contact did not converge in 50 Newton iterations")


def _check_on_rail(scenario: Scenario, x_wheels_m, x_car_m: float) -> None:
    from .errors import require

    lo, hi = float(np.min(x_wheels_m)), float(np.max(x_wheels_m))
    offsets = scenario.vehicle.wheel_offsets_m
    clear = RAIL_END_CLEARANCE_M
    require(
        lo >= clear and hi <= scenario.rail.length_m - clear,
        "position_m (car-body centre)",
        x_car_m,
        f"[{clear - min(offsets):.3f}, {scenario.rail.length_m - clear - max(offsets):.3f}] m so that every wheel is "
        f"at least {clear:g} m from the rail's ends (docs/model.md, Rail ends)",
    )

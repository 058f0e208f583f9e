"""The wheel–rail contact laws, in one place: how each turns the contact kinematics into a force.

After the vehicle is eliminated, every step leaves one small system in the contact forces μ
(one per wheel). Each law is written on a linear "contact measure" g_i of the new state,

    g = Σ_d A_id ψ_d(x_wi)ᵀ u_z + (B u_s)_i + m0_i,

(ψ_d: the rail basis or its derivatives at the wheel) and a scalar law μ_i = law(g_i):

- **spring** (Model 1): g = K_w δ with δ = φ(x_w)ᵀ z + r − y_w the compression; law(g) = g.
- **rigid** (Model 2): g is the wheel's own equation of motion under the constraint
  y_w = φ(x_w(t))ᵀ z + r (docs/model.md), the force that keeps the wheel on the rail; law(g) = g.
- **hertz**: g = δ; law(δ) = (δ/G)^{3/2} for δ > 0, 0 otherwise (the wheel flies).

`contact_force(code, g, G)` is the compiled law the stepper calls; the `ContactLaw` objects carry
what the setup needs (which vehicle rows the law keeps, the coefficients A, B, the r terms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .compiled import kernel

LINEAR, HERTZ, UNILATERAL = 0, 1, 2  # codes of `contact_force`; UNILATERAL: a hanging sleeper's support


@kernel(inline="always")
def contact_force(code, g, flexibility):
    """(μ, dμ/dg) of one contact for its measure g (`flexibility` = Zhai's G for HERTZ). A hanging
    sleeper's support (hanging.py) is UNILATERAL: g is the force it would push with, cut at 0."""
    if code == HERTZ:
        if g <= 0.0:
            return 0.0, 0.0
        root = math.sqrt(g / flexibility)
        return root * g / flexibility, 1.5 * root / flexibility
    if code == UNILATERAL:
        return (g, 1.0) if g > 0.0 else (0.0, 0.0)
    return g, 1.0


def hertz_in_series(compression_m, flexibility, series_m_N: float):
    """(P, dP/dδ) of Hertz contact in series with a linear flexibility c: P = ((δ − c P)/G)^{3/2} for
    δ > 0 (Newton's method per contact, numpy), dP/dδ = k_t/(1 + c k_t) with k_t Hertz's tangent."""
    import numpy as np

    d = np.maximum(np.asarray(compression_m, dtype=float), 0.0)
    force = (d / flexibility) ** 1.5
    for _ in range(50):
        if series_m_N == 0.0:
            break
        e = np.maximum(d - series_m_N * force, 0.0)
        k_t = 1.5 * np.sqrt(e / flexibility) / flexibility
        step = ((e / flexibility) ** 1.5 - force) / (1.0 + series_m_N * k_t)
        force = force + step
        if np.abs(step).max(initial=0.0) <= 1e-13 * max(1.0, np.abs(force).max(initial=0.0)):
            break
    e = np.maximum(d - series_m_N * force, 0.0)
    k_t = 1.5 * np.sqrt(e / flexibility) / flexibility
    return force, k_t / (1.0 + series_m_N * k_t)


def zhai_flexibility_m_N23(radius_m: float) -> float:
    """Zhai's Hertz coefficient G = 4.57·R^−0.149·10⁻⁸ m/N^{2/3} of a new conical tread, R in m."""
    return 4.57e-8 * radius_m**-0.149


@dataclass(frozen=True)
class ContactLaw:
    """One contact law: `key` is the run.model value that chooses it."""

    key: object
    code: int
    rigid: bool  # the wheels are constrained to the rail (their DOFs leave the unknowns)
    label: str

    def flexibility(self, vehicle) -> float:
        if self.code != HERTZ:
            return 1.0
        g = vehicle.hertz_flexibility_m_N23
        return zhai_flexibility_m_N23(vehicle.wheel_radius_m) if g is None else g

    def static_force_N(self, compression_m, vehicle, series_m_N: float = 0.0):
        """Contact forces of compressions δ [m] (non-rigid laws); for Hertz with a flexibility
        `series_m_N` in series (the rail's truncated harmonics, `residual_flexibility_m_N`)."""
        if self.code == HERTZ:
            return hertz_in_series(compression_m, self.flexibility(vehicle), series_m_N)[0]
        return vehicle.contact_stiffness_N_m * compression_m

    def series_flexibility_m_N(self, rail, n_sleepers: int) -> float:
        """The rail's truncated harmonics in series with the contact: for Hertz, whose stiffness
        (≈ 1.4 GN/m) they soften by ~0.2 % at k = 300; Model 1's spring is 35 times softer (< 0.01 %),
        Model 2 has no compliance to put them in series with."""
        from .rail_matrices import residual_flexibility_m_N

        return residual_flexibility_m_N(rail, n_sleepers) if self.code == HERTZ else 0.0


SPRING = ContactLaw(1, LINEAR, False, "Model 1 (contact spring)")
RIGID = ContactLaw(2, LINEAR, True, "Model 2 (rigid contact)")
HERTZIAN = ContactLaw("hertz", HERTZ, False, "Hertz (nonlinear, unilateral)")
LAWS = {law.key: law for law in (SPRING, RIGID, HERTZIAN)}


def contact_law(model) -> ContactLaw:
    """The law of `run.model` (1, 2 or "hertz")."""
    return LAWS[model]

"""Rail mass and stiffness in the weak (energy) Galerkin form, closed form and by quadrature.

M_r = ρA ∫ φ φᵀ dx and K_r = EI ∫ φ'' φ''ᵀ dx (docs/model.md). The closed form corrects the paper's
eq. (14) (erratum 1: the f-row mass and its stiffness coupling to the sines) and eq. (11)
(erratum 2: κ⁴, not (κx)⁴). `*_by_quadrature` is the independent route the tests compare with.
"""

from __future__ import annotations

import numpy as np

from .parameters import Rail
from .rail_basis import f_coefficients, rail_basis, wavenumbers


def _sin_slice(k: int) -> slice:
    return slice(2, 2 + k)


def rail_mass_matrix(rail: Rail) -> np.ndarray:
    k, l, m = rail.n_harmonics, rail.length_m, rail.mass_per_length_kg_m
    p = np.arange(1, k + 1)
    diag = np.full(2 + 2 * k, m * l / 2)
    diag[0] = m * l
    diag[1] = m * (l / 12 - np.sum(l / (2 * p**2 * np.pi**2)))
    return np.diag(diag)


def rail_stiffness_matrix(rail: Rail) -> np.ndarray:
    k, l, ei = rail.n_harmonics, rail.length_m, rail.bending_stiffness_N_m2
    kappa4 = wavenumbers(l, k) ** 4
    a = f_coefficients(k)
    K = np.zeros((2 + 2 * k, 2 + 2 * k))
    idx = np.arange(2, 2 + 2 * k)
    K[idx, idx] = ei * (l / 2) * np.concatenate([kappa4, kappa4])
    K[1, 1] = ei * (l / 2) * np.sum(a**2 * kappa4)
    K[1, _sin_slice(k)] = K[_sin_slice(k), 1] = ei * (l / 2) * a * kappa4
    return K


def _gauss_points(rail: Rail, points_per_wavelength: int = 8):
    """Composite Gauss–Legendre rule on [0, l], exact for the basis products to round-off."""
    n_cells = max(4, 2 * rail.n_harmonics)
    nodes, weights = np.polynomial.legendre.leggauss(points_per_wavelength)
    edges = np.linspace(0.0, rail.length_m, n_cells + 1)
    half = np.diff(edges) / 2
    x = (edges[:-1, None] + half[:, None] * (nodes[None, :] + 1)).ravel()
    w = (half[:, None] * weights[None, :]).ravel()
    return x, w


def rail_mass_matrix_by_quadrature(rail: Rail) -> np.ndarray:
    x, w = _gauss_points(rail)
    phi = rail_basis(x, rail.length_m, rail.n_harmonics)
    return rail.mass_per_length_kg_m * (phi.T * w) @ phi


def rail_stiffness_matrix_by_quadrature(rail: Rail) -> np.ndarray:
    x, w = _gauss_points(rail)
    ddphi = rail_basis(x, rail.length_m, rail.n_harmonics, derivative=2)
    return rail.bending_stiffness_N_m2 * (ddphi.T * w) @ ddphi


def rail_weight_load(rail: Rail, gravity_m_s2: float) -> np.ndarray:
    """Generalized force of the rail's own weight: −ρA g l on the `1` row only (∫f = ∫sin = ∫cos = 0)."""
    load = np.zeros(rail.n_coords)
    load[0] = -rail.mass_per_length_kg_m * gravity_m_s2 * rail.length_m
    return load


def resolves_sleeper_spacing(rail: Rail, n_sleepers: int) -> bool:
    """Whether the shortest wavelength l/k is at most the sleeper spacing (k ≥ N): the converged
    resolution that the corrections for what lies beyond it (the truncated harmonics in series with
    Hertz contact, the impact's substeps) are worth making on. The paper's k = 10 is not."""
    return rail.n_harmonics >= n_sleepers


def residual_flexibility_m_N(rail: Rail, n_sleepers: int) -> float:
    """The static flexibility the truncated harmonics n > k add under a point load, with k resolving
    the sleeper spacing (k ≥ N = l/l_s; else 0: below that the foundation stiffens those harmonics).

    Up there the pads and the inertia are negligible against EI κ_n⁴, so each pair sin, cos adds
    (sin² + cos²)/(EI κ_n⁴ l/2) wherever the load is: Σ_{n>k} = (2/(EI l)) (l/2π)⁴ ζ(4, k + 1).
    docs/model.md, "Resolution"."""
    from scipy.special import zeta

    l, k = rail.length_m, rail.n_harmonics
    if not resolves_sleeper_spacing(rail, n_sleepers):
        return 0.0
    return float(2.0 / (rail.bending_stiffness_N_m2 * l) * (l / (2 * np.pi)) ** 4 * zeta(4, k + 1))

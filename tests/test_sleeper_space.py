"""The sleeper-space route's pieces: the aliasing fold of the basis at the sleepers, and H by
Woodbury's identity against the inverse of the assembled condensed rail matrix."""

import dataclasses

import numpy as np
import pytest

from vti.model import build_system, preset
from vti.model.contact_laws import contact_law
from vti.model.foundation_layout import MIRROR, TWISTED, FoundationLayout
from vti.model.sleeper_space import DENSE_H, SLEEPER_SPACE, fold_columns, layout_transforms
from vti.model.stepping import build_stepper, foundation_operators, rail_operators
from vti.model.track import Zone

SOFT_SPOT = Zone(20.0, 23.0, {"subgrade_factor": 0.3, "pad_factor": 2.0})


@pytest.mark.parametrize("k", [10, 150, 300])
def test_aliased_harmonics_fold_onto_about_n_sleepers_columns(k):
    """On 150 sleepers spanning the 90 m rail, harmonic n and n ± 150, 150 − n agree at the sleepers up
    to sign, so at most 1 + 1 + 75 + 75 distinct columns remain, and they reproduce Φ."""
    system = build_system(preset("converged", {"rail.n_harmonics": k}))
    fold = fold_columns(system.sleeper_basis)
    assert fold.base.shape[1] == min(2 + 2 * k, 152)
    assert np.allclose(fold.base[:, fold.index] * fold.sign, system.sleeper_basis, rtol=0, atol=1e-11)


def test_sleepers_that_do_not_span_the_rail_evenly_keep_every_column():
    system = build_system(preset("converged", {"foundation.sleeper_spacing_m": 0.65}))
    fold = fold_columns(system.sleeper_basis)
    assert fold.base.shape[1] == system.n_rail
    assert np.array_equal(fold.base[:, fold.index] * fold.sign, system.sleeper_basis)


@pytest.mark.parametrize("zones, kind", [((), MIRROR), ((SOFT_SPOT,), TWISTED)])
def test_woodbury_H_equals_the_inverse_of_the_condensed_rail_matrix(zones, kind):
    scenario = dataclasses.replace(preset("converged", {"rail.n_harmonics": 160}), zones=zones)
    system = build_system(scenario)
    dt = 2e-4
    layout = FoundationLayout.for_track(kind == MIRROR, system.n_sleepers)
    _, K_f, _ = foundation_operators(system, dt, layout)
    Phi = system.sleeper_basis
    S = system.rail_stiffness + 4 / dt**2 * system.rail_mass + Phi.T @ K_f @ Phi
    X = np.random.default_rng(1).standard_normal((system.n_rail, 3))
    _, times_H = rail_operators(system, dt, K_f, layout, SLEEPER_SPACE)
    assert np.allclose(times_H(X), np.linalg.solve(S, X), rtol=0, atol=1e-12 * np.abs(np.linalg.solve(S, X)).max())
    ops, _ = rail_operators(system, dt, K_f, layout, SLEEPER_SPACE)
    T, T_plus = layout_transforms(layout)
    assert np.allclose(T_plus @ T, np.eye(system.n_sleepers))
    base_L = np.zeros((T.shape[0], ops.blocks[1, 1]))
    for (r0, r1, c0, c1), block in zip(ops.blocks, ops.base_T):
        base_L[c0:c1, r0:r1] = block.T
    assert np.allclose(base_L[:, ops.fold_index] * ops.fold_sign, T @ Phi, rtol=0, atol=1e-11)
    assert (ops.blocks[1, 0] < ops.blocks[1, 1]) == (kind == MIRROR)  # a symmetric track splits into halves


@pytest.mark.parametrize(
    "k, zones, route", [(10, (), DENSE_H), (150, (SOFT_SPOT,), SLEEPER_SPACE), (300, (), SLEEPER_SPACE)]
)
def test_the_stepper_takes_the_cheaper_route(k, zones, route):
    """The paper's k = 10 rail (22 coordinates against 150 sleepers) stays dense; a non-uniform track,
    which loses H's even/odd split, and a fine rail go through sleeper space."""
    system = build_system(dataclasses.replace(preset("converged", {"rail.n_harmonics": k}), zones=zones))
    assert build_stepper(system, 1e-4, contact_law("hertz")).rail.route == route

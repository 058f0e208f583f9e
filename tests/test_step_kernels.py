"""Each compiled kernel of the time loop against a plain-numpy twin, and the loop itself run
uncompiled (NUMBA_DISABLE_JIT=1) on a tiny system against the compiled one."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from vti.model import build_system, preset
from vti.model import foundation_step as fs
from vti.model import step_kernels as sk
from vti.model.contact_laws import HERTZ, LINEAR, SPRING, contact_force, zhai_flexibility_m_N23
from vti.model.foundation_layout import MIRROR, TWISTED, FoundationLayout
from vti.model.rail_basis import rail_basis
from vti.model.sleeper_space import Arrow
from vti.model.step_loop import _solve_contacts, restart_at_jump
from vti.model.stepping import build_stepper
from vti.model.track import Zone

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("derivatives", [False, True])
def test_probes_equal_the_rail_basis_and_its_derivatives(derivatives):
    length, k = 90.0, 12
    x = np.array([3.1, 17.0, 44.4, 80.9, 89.0])
    order = RNG.permutation(2 + 2 * k)
    pos = np.argsort(order)
    out = np.zeros((3 * len(x), 2 + 2 * k))
    sk.probes(x, length, k, pos, out, derivatives, np.zeros((7, len(x))))
    for d in range(3 if derivatives else 1):
        expected = rail_basis(x, length, k, d)[:, order]
        assert np.allclose(out[d * len(x) : (d + 1) * len(x)], expected, rtol=0, atol=1e-10 * np.abs(expected).max())


@pytest.mark.parametrize("n", [5, 40])  # below and above the BLAS thresholds
def test_small_products_equal_numpy(n):
    A = RNG.standard_normal((n, n))
    S = A + A.T
    XT = RNG.standard_normal((5, n))
    x = RNG.standard_normal(n)
    y = np.zeros(n)
    sk.matvec(A, x, y)
    assert np.allclose(y, A @ x)
    YT = np.zeros((5, n))
    sk.symmetric_times(S, XT, YT)
    assert np.allclose(YT, (S @ XT.T).T)
    out = np.zeros((3, 5))
    sk.row_dots(A[:3], XT, out)
    assert np.allclose(out, A[:3] @ XT.T)
    AT = RNG.standard_normal((n + 3, n))
    z = RNG.standard_normal(n + 3)
    sk.columns_times(AT, z, y)
    assert np.allclose(y, AT.T @ z)
    acc = RNG.standard_normal(n + 3)
    expected = acc + AT @ x
    sk.rows_dot_add(AT, x, acc)
    assert np.allclose(acc, expected)


def test_general_rows_times_equals_numpy():
    for n in (5, 40):  # below and above the BLAS threshold
        A = RNG.standard_normal((n + 2, n))
        XT = RNG.standard_normal((5, n + 2))
        YT = np.zeros((5, n))
        sk.rows_times(XT, A, YT)
        assert np.allclose(YT, XT @ A)


def test_arrow_solve_equals_a_dense_solve():
    """D diagonal but for its hub row and column (the rail's f coupled to the sines)."""
    n, hub = 9, 1
    D = np.diag(RNG.uniform(2.0, 3.0, n))
    D[hub, 2:6] = D[2:6, hub] = RNG.uniform(-0.5, 0.5, 4)
    arrow = Arrow.of(D, hub)
    x = RNG.standard_normal(n)
    y = np.zeros(n)
    sk.arrow_solve(arrow.inv_d, arrow.border, arrow.inv_schur, arrow.hub, x, y)
    assert np.allclose(y, np.linalg.solve(D, x), rtol=1e-13, atol=0)
    assert np.allclose(arrow.solve(np.column_stack([x, 2 * x])), np.linalg.solve(D, np.column_stack([x, 2 * x])))


def test_fold_rows_is_the_signed_gather_of_the_fold():
    index, sign = np.array([0, 2, 1, 2, 0]), np.array([1.0, -1.0, 1.0, 1.0, 0.0])
    F = np.zeros((3, 5))
    F[index, np.arange(5)] = sign
    X = RNG.standard_normal((2, 5))
    XF = np.full((2, 3), 7.0)
    sk.fold_rows(X, index, sign, XF)
    assert np.allclose(XF, X @ F.T)


def test_small_solve_equals_numpy_with_pivoting():
    A = RNG.standard_normal((4, 4))
    A[0, 0] = 0.0  # needs a row swap
    b = RNG.standard_normal(4)
    x = np.zeros(4)
    sk.solve_small(A.copy(), b.copy(), x)
    assert np.allclose(x, np.linalg.solve(A, b))


def test_predictor_update_is_the_average_acceleration_rule():
    dt, n = 1e-3, 6
    u0, v0, a0, u1 = (RNG.standard_normal(n) for _ in range(4))
    vh, ah = sk.to_predictors(u0, v0, a0, dt)
    u = u0.copy()
    sk.advance(u1, u, vh, ah, 4 / dt)
    v1 = 2 / dt * (u1 - u0) - v0
    a1 = 4 / dt**2 * (u1 - u0) - 4 / dt * v0 - a0
    v, a = sk.from_predictors(u, vh, ah, dt)
    assert np.allclose(v, v1) and np.allclose(a, a1)


def _chain(n):
    ss, sb, bb = 2 + RNG.random(n), -RNG.random(n), 3 + RNG.random(n)
    off = -RNG.random(n - 1) * 0.5
    S = np.zeros((2 * n, 2 * n))
    i = np.arange(n)
    S[i, i], S[n + i, n + i], S[i, n + i], S[n + i, i] = ss, bb, sb, sb
    S[n + i[:-1], n + i[1:]] = S[n + i[1:], n + i[:-1]] = off
    return (ss, sb, bb, off), S


@pytest.mark.parametrize("n", [10, 11])
def test_twisted_thomas_pair_solves_any_chain(n):
    """The twisted layout's two half chains and their 2×2 join solve the block chain exactly."""
    from vti.model.chain import factor_parts

    (ss, sb, bb, off), S = _chain(n)
    layout = FoundationLayout(TWISTED, n)
    halves, c = layout.chain((ss, sb, bb, off), pad=1.0)
    h = layout.h
    parts = [factor_parts(*halves[:, p * h : (p + 1) * h]) for p in range(2)]
    _, _, hoff, mult, inv_d = (np.concatenate(x) for x in zip(*parts))
    middle = np.array([c * inv_d[h - 1], c * inv_d[2 * h - 1], 0.0])
    middle[2] = 1 / (1 - middle[0] * middle[1])
    rhs = RNG.standard_normal(n)  # a load on the blocks, sleepers unloaded
    y = layout.to_layout(rhs).reshape(-1)
    fs.thomas_pair(mult, inv_d, hoff * inv_d, middle, y)
    schur = np.diag(bb - sb**2 / ss) + np.diag(off, 1) + np.diag(off, -1)
    assert np.allclose(layout.from_layout(y.reshape(2, h)), np.linalg.solve(schur, rhs))


@pytest.mark.parametrize("kind", [MIRROR, TWISTED])
def test_layouts_round_trip_and_record_in_physical_order(kind):
    n = 11
    layout = FoundationLayout(kind, n)
    y = RNG.standard_normal(n)
    x = layout.to_layout(y)
    assert np.allclose(layout.from_layout(x), y)
    out = np.zeros(n)
    fs.to_physical(x.reshape(-1), kind, layout.record_scale, layout.element_index, out)
    assert np.allclose(out, y)


@pytest.mark.parametrize("zones", [(), (Zone(20, 25, {"subgrade_factor": 0.4, "pad_factor": 3.0}),)])
def test_foundation_solves_equal_a_dense_solve_of_the_chain(zones):
    """The first foundation solve of a step is S_ff⁻¹ b on the chain with the pads' sleeper side."""
    import dataclasses

    s = dataclasses.replace(preset("paper"), zones=zones)
    system = build_system(s)
    dt = 1e-3
    st = build_stepper(system, dt, SPRING)
    f, layout = st.foundation, st.layout
    n = system.n_sleepers
    props = system.sleeper_props
    kp_eff = props.pad_stiffness_N_m + 2 / dt * props.pad_damping_N_s_m
    M, C, K = system.track_mass, system.track_damping, system.track_stiffness
    fnd = system.foundation
    S_ff = (K + 4 / dt**2 * M + 2 / dt * C)[fnd, fnd]
    vh, ah = RNG.standard_normal(2 * n), RNG.standard_normal(2 * n)
    ys_vh = RNG.standard_normal(n)  # rail velocity predictor at the sleepers
    to = lambda v: np.ascontiguousarray(layout.to_layout(v).reshape(-1))
    w_s, w_b, pad_v, r_s, pad_load = (np.zeros(2 * layout.h) for _ in range(5))
    fs.foundation_load_on_rail(f.chain, f.middle, f.damping, f.coef, f.load, to(vh[:n]), to(vh[n:]), to(ah[:n]),
                               to(ah[n:]), to(ys_vh), w_s, w_b, pad_v, r_s, pad_load)  # fmt: skip
    C_ff = C[fnd, fnd]
    b = system.gravity_load[fnd] + system.foundation_mass * ah + C_ff @ vh
    b[:n] -= props.pad_damping_N_s_m * ys_vh  # the pad dampers' rail side (their sleeper side is in C_ff)
    w = np.linalg.solve(S_ff, b)
    back = lambda x: layout.from_layout(x.reshape(2, -1))
    assert np.allclose(back(w_s), w[:n], rtol=1e-9, atol=1e-12 * np.abs(w).max())
    assert np.allclose(back(w_b), w[n:], rtol=1e-9, atol=1e-12 * np.abs(w).max())
    expected_pad = props.pad_damping_N_s_m * (ys_vh - vh[:n]) + kp_eff * w[:n]
    assert np.allclose(back(pad_load), expected_pad, rtol=1e-8, atol=1e-10 * np.abs(expected_pad).max())


def test_hertz_law_and_its_slope():
    g = zhai_flexibility_m_N23(0.42)
    assert g == pytest.approx(5.20e-8, rel=0.01)
    delta = 117.5e-6
    force, slope = contact_force(HERTZ, delta, g)
    assert force == pytest.approx((delta / g) ** 1.5)
    assert slope == pytest.approx(1.5 * np.sqrt(delta / g) / g)
    assert contact_force(HERTZ, -1e-6, g) == (0.0, 0.0)
    assert contact_force(LINEAR, 3.0, g) == (3.0, 1.0)


def test_newton_contact_solve_satisfies_the_hertz_law_and_unilateral_contact():
    """μ = law(g0 − J μ): one wheel pressed, one lifted off (its force exactly 0)."""
    from collections import namedtuple

    Contact = namedtuple("Contact", "code flexibility max_iterations tolerance_N")
    contact = Contact(HERTZ, 5.2e-8, 60, 1e-6)
    J = np.array([[2e-9, 3e-10], [3e-10, 2e-9]])
    g0 = np.array([1.5e-4, -2e-5])
    mu = np.array([1e5, 1e5])
    iterations = _solve_contacts(contact, 2, J.copy(), g0.copy(), mu, np.zeros(2), np.zeros((2, 2)), np.zeros(2))
    assert 0 < iterations < 30
    g = g0 - J @ mu
    assert mu[1] == 0.0 and g[1] < 0
    assert mu[0] == pytest.approx((g[0] / 5.2e-8) ** 1.5, rel=1e-9)


def test_uncompiled_loop_equals_the_compiled_one_on_a_tiny_system():
    """The loop's Python source itself (NUMBA_DISABLE_JIT=1), for coverage and as a third route, with the
    rail on both of its routes (sleeper_space.py)."""
    script = (
        "import json, dataclasses; from vti.model import preset, simulate; from vti.model.track import Zone\n"
        "s = preset('paper', {'rail.length_m': 30.0, 'rail.n_harmonics': 3, 'run.start_position_m': 14.0,"
        " 'run.travel_m': 0.3, 'run.speed_kmh': 60, 'flat.first_impact_m': 0.05, 'vehicle.car_to_front_bogie_m': 6.0,"
        " 'vehicle.car_to_rear_bogie_m': 6.0})\n"
        "s = dataclasses.replace(s, zones=(Zone(10, 12, {'subgrade_factor': 0.5}),))\n"
        "from vti.model import integrate; from vti.model.sleeper_space import DENSE_H, SLEEPER_SPACE\n"
        "r = [integrate(s, rail_route=route).contact_force_N.tolist() for route in (DENSE_H, SLEEPER_SPACE)]\n"
        "print(json.dumps(r))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    plain = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    assert plain.returncode == 0, plain.stderr[-2000:]
    compiled = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    a, b = (np.array(json.loads(p.stdout.strip().splitlines()[-1])) for p in (plain, compiled))
    assert a.shape == b.shape and a.shape[1] > 10  # (route, step, wheel)
    assert np.allclose(a, b, rtol=1e-9, atol=1e-6)
    assert np.allclose(a[0], a[1], rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("g0_support", [3e4, -3e4])
def test_contact_solve_with_a_unilateral_support_matches_the_active_set_found_by_enumeration(g0_support):
    """A linear wheel (Model 1) and a hanging sleeper's support: μ_w = g_w, P = max(0, g_s) with
    g = g0 − J μ. Each of the two candidate sets (support closed or open) is a linear solve; exactly
    one is consistent, and the Newton iteration must land on it."""
    from collections import namedtuple

    Contact = namedtuple("Contact", "code flexibility max_iterations tolerance_N")
    contact = Contact(LINEAR, 1.0, 60, 1e-6)
    J = np.array([[0.05, -0.2], [-0.3, 0.4]])
    g0 = np.array([1e5, g0_support])
    mu = np.array([1e5, 0.0])
    assert _solve_contacts(contact, 1, J.copy(), g0.copy(), mu, np.zeros(2), np.zeros((2, 2)), np.zeros(2)) > 0
    closed = np.linalg.solve(np.eye(2) + J, g0)
    open_ = np.array([g0[0] / (1 + J[0, 0]), 0.0])
    expected = closed if closed[1] > 0 else open_
    if closed[1] <= 0:
        assert g0[1] - J[1, 0] * open_[0] <= 0  # the open set is consistent: the support would not push
    assert mu == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_layer_kernels_equal_the_node_elimination_in_plain_numpy():
    """foundation_step.layer_loads and advance_layers against layer_chain's formulas written out."""
    from vti.model.foundation_step import advance_layers, layer_loads

    rng = np.random.default_rng(3)
    L, n, c4 = 2, 7, 4.0 / 1e-4
    layers = rng.uniform(0.1, 1.0, (L, 8, n))
    u_p, vh_p, ah_p = (rng.normal(size=(L, n)) for _ in range(3))
    vh_s, vh_b, f_s, f_b, u_s, u_b = (rng.normal(size=n) for _ in range(6))
    r_p, load_s, load_b = np.zeros((L, n)), np.zeros(n), np.zeros(n)
    layer_loads(layers, u_p, vh_p, ah_p, vh_s, vh_b, f_s, f_b, r_p, load_s, load_b)
    m, cpp, cps, cpb, gs, gb, inv, weight = (layers[:, row] for row in range(8))
    r = weight + m * ah_p + cpp * vh_p + cps * vh_s + cpb * vh_b
    assert r_p == pytest.approx(r, rel=1e-13)
    assert load_s == pytest.approx(f_s + (cps * vh_p - gs * r).sum(axis=0), rel=1e-12)
    assert load_b == pytest.approx(f_b + (cpb * vh_p - gb * r).sum(axis=0), rel=1e-12)
    vh_old, ah_old = vh_p.copy(), ah_p.copy()
    advance_layers(layers, r_p, u_s, u_b, u_p, vh_p, ah_p, c4)
    p = r * inv - gs * u_s - gb * u_b
    assert u_p == pytest.approx(p, rel=1e-12)
    assert vh_p == pytest.approx(c4 * p - vh_old, rel=1e-12)
    assert ah_p == pytest.approx(c4 * (c4 * p - vh_old) - ah_old, rel=1e-12)


def test_fill_rows_is_linear_between_its_end_rows():
    rows = RNG.standard_normal((9, 4))
    expected = rows.copy()
    w = np.arange(1, 8)[:, None] / 8
    expected[1:8] = (1 - w) * rows[0] + w * rows[8]
    sk.fill_rows(rows, 0, 8)
    assert np.allclose(rows, expected, rtol=0, atol=1e-15)


def test_restart_at_a_curvature_jump_keeps_the_constraint_at_the_acceleration_level():
    """After r̈ moves by δ, the new accelerations satisfy the constraint's δÿ_w = Φᵀδa_z + δ, with
    M_r δa_z = −Φ δP (the rail) and M_w δÿ_w = δP (the wheels), solved in plain numpy."""
    n_w, nz = 4, 30
    prb, mass, wheel_mass = RNG.normal(size=(n_w, nz)), RNG.uniform(20, 200, nz), RNG.uniform(400, 600, n_w)
    jump = np.array([0.0, 3.0e3, 0.0, -1.0e3])
    ah, mu, shift = RNG.normal(size=nz), RNG.normal(size=n_w), np.full(n_w, 7.0)
    ah0, mu0 = ah.copy(), mu.copy()
    assert restart_at_jump(
        jump, prb, mass, wheel_mass, ah, mu, shift, np.zeros((n_w, n_w)), np.zeros(n_w), np.zeros(n_w)
    )
    dP = np.linalg.solve(np.diag(1 / wheel_mass) + (prb / mass) @ prb.T, jump)
    assert np.allclose(mu - mu0, dP) and np.allclose(shift, dP)
    assert np.allclose(ah - ah0, -(prb.T @ dP) / mass)
    assert np.allclose(dP / wheel_mass, prb @ (ah - ah0) + jump)  # the constraint, at t⁺
    assert not restart_at_jump(
        np.zeros(n_w), prb, mass, wheel_mass, ah, mu, shift, *(np.zeros((n_w, n_w)), np.zeros(n_w), np.zeros(n_w))
    )
    assert not shift.any()

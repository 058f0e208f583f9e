"""Model 2 (rigid mass-to-mass contact): the constraint's time derivatives, the stiff-spring limit and
the flat's curvature jumps."""

import numpy as np
import pytest

from vti.model import build_system, integrate, preset, simulate
from vti.model.contact import constraint_matrix, reduced_matrices
from vti.model.curvature_jumps import jumps_within_steps
from vti.model.metrics import compare_signals
from vti.model.vehicle import wheel_positions


@pytest.mark.parametrize("derivative", [1, 2])
def test_constraint_rate_matrices_match_finite_differences_of_L(derivative):
    s = preset("paper", {"run.speed_kmh": 90})
    system = build_system(s)
    speed, h = s.run.speed_m_s, 1e-5

    def L(t):
        return constraint_matrix(system, wheel_positions(s.vehicle, 31.0 + speed * t))

    t = 0.37
    fd = (L(t + h) - L(t - h)) / (2 * h) if derivative == 1 else (L(t + h) - 2 * L(t) + L(t - h)) / h**2
    exact = constraint_matrix(system, wheel_positions(s.vehicle, 31.0 + speed * t), derivative, speed)
    assert np.abs(exact).max() > 0
    assert np.abs(fd - exact).max() <= 1e-4 * np.abs(exact).max()


def test_reduced_mass_matrix_is_symmetric_positive_definite():
    s = preset("paper", {"run.speed_kmh": 90})
    system = build_system(s)
    M_red, C_res, K_res = reduced_matrices(system, wheel_positions(s.vehicle, 40.0), s.run.speed_m_s)
    assert np.abs(M_red - M_red.T).max() <= 1e-12 * np.abs(M_red).max()
    assert np.linalg.eigvalsh(M_red).min() > 0
    assert np.abs(C_res - C_res.T).max() > 0  # the moving constraint's gyroscopic-like terms


def test_both_models_start_from_the_same_state():
    s = preset("paper", {"run.travel_m": 1.0})
    one, two = simulate(s), simulate(s.with_overrides({"run.model": 2}))
    np.testing.assert_allclose(one.rail_coords[0], two.rail_coords[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(one.static_contact_force_N, two.static_contact_force_N, rtol=1e-9)


def test_stiff_contact_spring_approaches_rigid_contact():
    """As K_w grows ×10, ×100, ×1000, Model 1's bogie-2 rotation and dynamic contact force approach
    Model 2's: the combined Sprague & Geers error falls monotonically, below 0.05 at ×1000."""
    base = preset("paper", {"run.travel_m": 10.0, "flat.depth_mm": 0.0, "roughness.profile": "fra5"})
    errors = {"theta_b2": [], "contact_force_dynamic_w1": []}
    for factor in (1, 10, 100, 1000):
        s = base.with_overrides({"vehicle.contact_stiffness_N_m": base.vehicle.contact_stiffness_N_m * factor})
        spring = simulate(s)
        rigid = simulate(s.with_overrides({"run.model": 2, "run.dt_s": spring.dt_s}))
        np.testing.assert_array_equal(spring.t_s, rigid.t_s)
        errors["theta_b2"].append(compare_signals(spring.t_s, spring.vehicle[:, 5], rigid.vehicle[:, 5])["sg_combined"])
        dyn = [r.contact_force_N[:, 0] - r.static_contact_force_N[0] for r in (spring, rigid)]
        errors["contact_force_dynamic_w1"].append(compare_signals(spring.t_s, *dyn)["sg_combined"])
    for name, values in errors.items():
        assert all(a > b for a, b in zip(values, values[1:])), (name, values)
        assert values[-1] < 0.05, (name, values)


def test_initial_accelerations_satisfy_the_reduced_equations_of_motion():
    """The Woodbury route of `initial_state` against docs/model.md's M_red q̈ + C_res q̇ + K_res q = Lᵀ(F − …)."""
    from vti.model.contact import kept_dofs, reduced_load
    from vti.model.simulate import initial_state

    s = preset("paper", {"run.model": 2, "run.speed_kmh": 150, "roughness.profile": "fra3"})
    system = build_system(s)
    x_w = wheel_positions(s.vehicle, s.run.start_position_m)
    r0, rd0, rdd0 = np.array([1e-4, -2e-4, 0, 3e-4]), np.array([0.01, 0, -0.02, 0]), np.array([1.0, 0, 0, -2.0])
    _, u, v, a = initial_state(system, s, r0, rd0, 2, rdd0)
    keep = kept_dofs(system)
    M_red, C_res, K_res = reduced_matrices(system, x_w, s.run.speed_m_s)
    rhs = reduced_load(system, x_w, system.gravity_load, r0, rd0, rdd0) - C_res @ v[keep] - K_res @ u[keep]
    np.testing.assert_allclose(M_red @ a[keep], rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())


def test_a_step_holding_a_curvature_jump_takes_its_exact_impulse():
    """r̈ jumps from 0 to c at τ inside a step: the r̈ that step ends on makes the trapezoid of r̈ over
    it equal its change of ṙ, c·(t_end − τ) (closed form), and the restart is the rest of the jump;
    every other step keeps its r̈ and no restart."""
    grid = np.arange(11) * 0.5
    tau, c = 2.3, 4.0
    rd = c * np.maximum(grid - tau, 0.0)[:, None] * np.array([0.0, 1.0])
    rdd = c * (grid > tau)[:, None] * np.array([0.0, 1.0])
    spans = (np.arange(0, 10, 2), np.arange(2, 11, 2))  # steps of two grid points
    used, restart = jumps_within_steps(spans, 0.5, np.array([tau]), 1, rd, rdd)
    a, b = 4, 6  # the step (2.0, 3.0] s holds τ
    assert 0.5 * (used[b, 1] + rdd[a, 1]) * (grid[b] - grid[a]) == pytest.approx(c * (grid[b] - tau))
    assert restart[b, 1] == pytest.approx(c - used[b, 1])
    others = np.ones(11, dtype=bool)
    others[b] = False
    assert np.array_equal(used[others], rdd[others]) and not restart[others].any() and not restart[:, 0].any()


def test_rigid_contact_extremes_do_not_move_with_where_the_flat_edges_fall_between_steps():
    """With each curvature jump taken exactly within its step (curvature_jumps.py), steps of 20, 18.6
    and 17.4 µs give the same peak and minimum within 0.5 % of the static load at 100 km/h; the
    mean of the step's two end values instead moved them by 4 %."""
    s = preset("converged", {"run.model": 2, "run.speed_kmh": 100, "run.travel_m": 3.0, "rail.n_harmonics": 150})
    extremes = []
    for dt in (20e-6, 18.6e-6, 17.4e-6):
        r = integrate(s, dt_s=dt)
        static = r.static_contact_force_N.mean()
        extremes.append((r.contact_force_peak_N()[0] / static, r.contact_force_lowest_N()[0] / static))
    spread = np.ptp(np.array(extremes), axis=0)
    assert spread.max() < 0.005, spread

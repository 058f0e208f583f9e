"""Static equilibrium: global matrices, equilibrium of forces, load sharing and convergence in k."""

import numpy as np
import pytest

from vti.model import build_system, preset, static_solution
from vti.model.vehicle import wheel_positions

QUARTER_WEIGHT_N = (38_800 + 2 * 1500 + 4 * 500) / 4 * 9.81  # 107.4 kN for Table 1


@pytest.mark.parametrize("name", ["paper", "converged"])
def test_global_matrices_are_symmetric_and_mass_is_positive_definite(name):
    system = build_system(preset(name))
    M, C, K = system.full_matrices(wheel_positions(system.scenario.vehicle, 37.3))
    for A in (M, C, K):
        assert np.abs(A - A.T).max() <= 1e-12 * np.abs(A).max()
    assert np.linalg.eigvalsh(M).min() > 0
    assert np.linalg.eigvalsh(K).min() > 0  # the ground restrains every rigid mode


@pytest.mark.parametrize("model", [1, 2])
@pytest.mark.parametrize("x_car_m", [16.6, 25.0, 51.7])
def test_static_reactions_into_the_ground_equal_total_weight(paper, model, x_car_m):
    s = static_solution(paper, x_car_m, model=model)
    weight = -s.system.gravity_load.sum()
    assert abs(s.ground_reaction_N - weight) <= 1e-9 * weight


def lever_rule_wheel_loads_N(scenario) -> np.ndarray:
    """Wheel loads of the half vehicle by statics alone (it is statically determinate): the car body
    rests on its two bogies by the lever rule, each bogie on its two wheels likewise."""
    v, g = scenario.vehicle, scenario.run.gravity_m_s2
    front, rear = v.car_to_front_bogie_m, v.car_to_rear_bogie_m
    bogie_loads = v.car_mass_kg * g * np.array([rear, front]) / (front + rear) + v.bogie_mass_kg * g
    ahead, behind = v.bogie_to_front_wheel_m, v.bogie_to_rear_wheel_m
    split = np.array([behind, ahead]) / (ahead + behind)
    return np.concatenate([load * split for load in bogie_loads]) + v.wheel_mass_kg * g


@pytest.mark.parametrize("name", ["paper", "converged"])
@pytest.mark.parametrize("model", [1, 2])
def test_static_contact_forces_are_a_quarter_of_the_vehicle_weight(name, model):
    s = static_solution(preset(name), model=model)
    np.testing.assert_allclose(s.contact_force_N, QUARTER_WEIGHT_N, rtol=1e-9)


@pytest.mark.parametrize("model", [1, 2])
def test_static_contact_forces_follow_the_lever_rule_on_an_asymmetric_vehicle(paper, model):
    """Moving the car body's centre of mass towards the front bogie and the bogies' pivots towards their
    front wheels loads each wheel as statics alone predicts, independently of the track."""
    scenario = paper.with_overrides(
        {
            "vehicle.car_to_front_bogie_m": 8.0,
            "vehicle.car_to_rear_bogie_m": 14.0,
            "vehicle.bogie_to_front_wheel_m": 0.5,
            "vehicle.bogie_to_rear_wheel_m": 0.8,
            "vehicle.wheel_mass_kg": 650.0,
        }
    )
    s = static_solution(scenario, 30.0, model=model)
    expected = lever_rule_wheel_loads_N(scenario)
    assert expected[0] > expected[1] > expected[2] > expected[3]  # the case really is asymmetric
    np.testing.assert_allclose(s.contact_force_N, expected, rtol=1e-9)


@pytest.mark.parametrize("factor", [1e1, 1e2, 1e4])
def test_rigid_contact_static_is_the_stiff_spring_limit(paper, factor):
    """Model 1 differs from Model 2 only by the spring's compression P/K_w, so by O(1/K_w)."""
    rigid = static_solution(paper, 31.0, model=2)
    kw = paper.vehicle.contact_stiffness_N_m * factor
    stiff = static_solution(paper.with_overrides({"vehicle.contact_stiffness_N_m": kw}), 31.0, model=1)
    np.testing.assert_allclose(stiff.rail_coords, rigid.rail_coords, rtol=0, atol=1e-12)
    compression = QUARTER_WEIGHT_N / kw
    shift = rigid.vehicle - stiff.vehicle  # every body rides higher by the compression
    np.testing.assert_allclose(shift[[0, 2, 4, 6, 7, 8, 9]], compression, rtol=1e-6)
    np.testing.assert_allclose(shift[[1, 3, 5]], 0.0, atol=1e-15)


def test_rail_deflects_downward_under_the_wheels_and_sags_most_there(converged):
    s = static_solution(converged, 45.0)
    x = np.linspace(0, 90, 1801)
    y = s.rail_deflection(x)
    assert np.all(s.rail_under_wheels_m < 0)
    deepest = x[np.argmin(y)]
    assert np.min(np.abs(deepest - s.x_wheels_m)) < 1.0


def test_static_deflection_converges_as_k_grows(paper):
    deflection = {}
    for k in (25, 50, 100, 150, 200, 300):
        s = static_solution(paper.with_overrides({"rail.n_harmonics": k}), 45.0)
        deflection[k] = s.rail_under_wheels_m[0]
    reference = deflection[300]
    errors = [abs(deflection[k] - reference) for k in (25, 50, 100, 150, 200)]
    assert all(a > b for a, b in zip(errors, errors[1:]))
    assert errors[3] < 0.01 * abs(reference)  # k = 150 (l/k = l_s) is within 1 % of k = 300


def test_a_wheel_at_the_end_clearance_deflects_like_one_in_mid_rail(converged):
    """The rule of docs/model.md, Rail ends: 4 m from an end, the rail under the trailing wheel is
    within 1 % of its deflection with the vehicle in mid-rail; closer is refused."""
    from vti.model.errors import ParameterError
    from vti.model.parameters import RAIL_END_CLEARANCE_M

    offset = converged.vehicle.wheel_offsets_m[3]
    near = static_solution(converged, RAIL_END_CLEARANCE_M - offset).rail_under_wheels_m[3]
    middle = static_solution(converged, 45.0).rail_under_wheels_m[3]
    assert abs(near / middle - 1) < 0.01
    with pytest.raises(ParameterError, match="at least 4 m from the rail's ends"):
        static_solution(converged, RAIL_END_CLEARANCE_M - 0.5 - offset)


def _rail_deflection_under_a_point_load_m(scenario, x_m, load_N: float = 1e5):
    """The track alone (no vehicle) under a point load on the rail at x (one or several positions,
    each loaded on its own), solved densely: the deflection under the load."""
    system = build_system(scenario)
    K = system.track_stiffness[10:, 10:]
    phi = system.rail_basis_at(np.atleast_1d(np.asarray(x_m, dtype=float)))  # (n_x, n_z)
    F = np.zeros((K.shape[0], len(phi)))
    F[: system.n_rail] = -load_N * phi.T
    w = -np.einsum("xz,zx->x", phi, np.linalg.solve(K, F)[: system.n_rail])
    return float(w[0]) if np.ndim(x_m) == 0 else w


def test_a_point_load_over_a_stiffness_jump_matches_two_semi_infinite_winkler_beams():
    """Subgrade 4× stiffer from x = 45 m (mid-bay) on, shear links off so that each support acts
    alone: at converged k the rail deflection under a load at the jump is the closed form of two
    semi-infinite beams joined there, w = P / [2EI(β₁³ + β₁²β₂ + β₁β₂² + β₂³)], with each side's
    Winkler modulus the pad, ballast and subgrade in series per sleeper spacing (and, as a check
    of the same formula, Pβ/(2k) on the uniform track)."""
    import dataclasses

    from vti.model.track import Zone

    base = preset("converged", {"foundation.shear_stiffness_N_m": 0.0, "foundation.shear_damping_N_s_m": 0.0})
    f, EI = base.foundation, base.rail.bending_stiffness_N_m2

    def winkler_N_m2(subgrade_N_m):
        return 1 / (1 / f.pad_stiffness_N_m + 1 / f.ballast_stiffness_N_m + 1 / subgrade_N_m) / f.sleeper_spacing_m

    k1, k2 = winkler_N_m2(f.subgrade_stiffness_N_m), winkler_N_m2(4 * f.subgrade_stiffness_N_m)
    b1, b2 = (k1 / (4 * EI)) ** 0.25, (k2 / (4 * EI)) ** 0.25
    P = 1e5
    jump = dataclasses.replace(base, zones=(Zone(45.0, 90.0, {"subgrade_factor": 4.0}),))
    w_jump = _rail_deflection_under_a_point_load_m(jump, 45.0, P)
    w_uniform = _rail_deflection_under_a_point_load_m(base, 45.0, P)
    assert w_jump == pytest.approx(P / (2 * EI * (b1**3 + b1**2 * b2 + b1 * b2**2 + b2**3)), rel=0.02)
    assert w_uniform == pytest.approx(P * b1 / (2 * k1), rel=0.02)
    assert w_jump < w_uniform


def _discrete_fe_deflection_under_load_m(scenario, x_m, elements_per_bay: int = 8) -> np.ndarray:
    """An independent track: the rail as Euler–Bernoulli beam elements (Hermite cubics, exact at the
    nodes for nodal loads) with free ends, a node at every sleeper, the pads as discrete springs onto
    the same sleeper–ballast chain, under a unit point load at the node at each x in turn."""
    from vti.model import foundation as fnd

    rail, f = scenario.rail, scenario.foundation
    props = build_system(scenario).sleeper_props
    h = f.sleeper_spacing_m / elements_per_bay
    n_el = int(round(rail.length_m / h))
    n_r = 2 * (n_el + 1)
    K = np.zeros((n_r + 2 * props.n, n_r + 2 * props.n))
    EI = rail.bending_stiffness_N_m2
    element = EI / h**3 * np.array(
        [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
    )  # fmt: skip
    for e in range(n_el):
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += element
    K[n_r:, n_r:] += fnd.foundation_stiffness(props)
    for i, node in enumerate(np.rint(props.x_m / h).astype(int)):
        rail_dof, sleeper_dof = 2 * node, n_r + i
        k = props.pad_stiffness_N_m[i]
        K[rail_dof, rail_dof] += k
        K[sleeper_dof, sleeper_dof] += k
        K[rail_dof, sleeper_dof] -= k
        K[sleeper_dof, rail_dof] -= k
    load_dofs = 2 * np.rint(np.asarray(x_m) / h).astype(int)
    F = np.zeros((K.shape[0], len(load_dofs)))
    F[load_dofs, np.arange(len(load_dofs))] = -1.0
    return -np.linalg.solve(K, F)[load_dofs, np.arange(len(load_dofs))]


def test_the_deflection_varies_across_a_sleeper_bay_as_in_a_discrete_finite_element_track():
    """A load moved across the bay around the sleeper at 45.3 m: how much the rail under it deflects
    more at mid-bay than over the sleeper. The global basis needs its shortest wavelength at half the
    sleeper spacing, k = 2l/l_s = 300, for this variation: there it is within 2 % of the discrete FE
    track's, while k = 150 (the converged preset) gives about 25 % less (docs/model.md, Resolution)."""
    base = preset("converged")
    x = 45.3 + np.linspace(-0.3, 0.3, 9)
    fe = _discrete_fe_deflection_under_load_m(base, x)
    spread_fe = fe.max() - fe.min()
    assert spread_fe > 0.005 * fe.mean()  # the bay variation is there to be resolved

    def spread(k):
        w = _rail_deflection_under_a_point_load_m(base.with_overrides({"rail.n_harmonics": k}), x, 1.0)
        return w.max() - w.min(), w.mean()

    spread_300, mean_300 = spread(2 * round(base.rail.length_m / base.foundation.sleeper_spacing_m))
    spread_150, _ = spread(150)
    assert spread_300 == pytest.approx(spread_fe, rel=0.02)
    assert mean_300 == pytest.approx(fe.mean(), rel=2e-3)
    assert spread_150 < 0.8 * spread_fe

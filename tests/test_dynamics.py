"""Model 1 and 2 in time: agreement with a dense reference, the paper's Figure 2 check, time-step
convergence, energy conservation, and the response to wheel flats."""

import dataclasses
import importlib

import numpy as np
import pytest
from dense_reference import dense_newmark

from vti.model import DivergenceError, build_system, integrate, preset, simulate, static_solution
from vti.model import foundation as fnd
from vti.model.contact_laws import contact_law
from vti.model.foundation_layout import MIRROR, TWISTED
from vti.model.simulate import initial_state
from vti.model.sleeper_space import DENSE_H, SLEEPER_SPACE
from vti.model.stepping import build_stepper
from vti.model.timestep import checked_time_step
from vti.model.track import Zone

SOFT_SPOT = Zone(20.0, 23.0, {"subgrade_factor": 0.3, "pad_factor": 2.0, "ballast_damping_factor": 0.5})
MIRRORED_SPOTS = (Zone(20.0, 23.0, {"subgrade_factor": 0.3}), Zone(67.0, 70.0, {"subgrade_factor": 0.3}))
TRANSITION = Zone(40.0, 52.0, {"subgrade_factor": 4.0, "shear_factor": 3.0, "sleeper_mass_factor": 1.5}, ramp_m=3.0)
USP = {"foundation.under_sleeper_pad_stiffness_N_m": 52.5e6, "foundation.under_sleeper_pad_damping_N_s_m": 41.8e3}
UBM = {"foundation.under_ballast_mat_stiffness_N_m": 30e6, "foundation.under_ballast_mat_damping_N_s_m": 23.9e3}
SOFT_MAT = Zone(20.0, 23.0, {"under_ballast_mat_factor": 0.3, "under_sleeper_pad_damping_factor": 2.0})


@pytest.mark.parametrize("model", [1, 2, "hertz"])
@pytest.mark.parametrize(
    "name, length_m, spacing_m, zones, route, layers",
    [
        ("paper", 90.0, 0.6, (), MIRROR, {}),
        ("paper", 89.4, 0.6, (), MIRROR, {}),
        ("paper", 90.0, 0.65, (), MIRROR, {}),
        ("paper", 90.0, 0.6, (SOFT_SPOT,), TWISTED, {}),
        ("paper", 89.4, 0.6, (TRANSITION,), TWISTED, {}),
        ("paper", 90.0, 0.6, MIRRORED_SPOTS, MIRROR, {}),
        ("converged", 90.0, 0.6, (), MIRROR, {}),
        pytest.param("paper", 89.4, 0.6, (), MIRROR, USP, marks=pytest.mark.slow),
        pytest.param("paper", 90.0, 0.6, (SOFT_MAT,), TWISTED, {**USP, **UBM}, marks=pytest.mark.slow),
    ],
    ids=[
        "symmetric-track", "symmetric-track-odd-N", "asymmetric-layout", "soft-spot", "transition-odd-N",
        "mirrored-soft-spots", "converged-default", "under-sleeper-pads-odd-N", "both-layers-soft-mat",
    ],
)  # fmt: skip
def test_structured_stepper_equals_dense_reference_newmark(model, name, length_m, spacing_m, zones, route, layers):
    """Three routes through the same equations: the condensed stepper on the foundation's two half
    chains, with the rail's H dense or in sleeper space (sleeper_space.py), and textbook dense Newmark. 149 sleepers make the middle one its own mirror image; 0.65 m
    sleepers do not fill the rail symmetrically, so the rail's even/odd split is not used; a soft
    spot or a transition breaks the mirror symmetry, so the chain is solved twisted; two mirrored
    soft spots keep it (per-sleeper coefficients on the mirror route); the default preset (k = 150)
    checks the split on sines whose rounding grows with the harmonic. Resilient layers add nodes
    that the stepper eliminates into the chain each step and the dense route carries as coordinates;
    with a mat the subgrade hangs on the mat's nodes, so the force into the ground is compared too."""
    s = preset(
        name,
        {
            **layers,
            "run.model": model,
            "run.speed_kmh": 100,
            "flat.depth_mm": 2,
            "flat.first_impact_m": 0.05,
            "run.travel_m": 2.0,
            "roughness.profile": "fra4",
            "rail.length_m": length_m,
            "foundation.sleeper_spacing_m": spacing_m,
        },
    )
    s = dataclasses.replace(s, zones=zones)
    system = build_system(s)
    assert build_stepper(system, 1e-3, contact_law(model)).layout.kind == route
    n = 40 if name == "converged" else 120
    dense = None
    for rail_route in (DENSE_H, SLEEPER_SPACE):
        fast = integrate(s, system=system, dt_s=checked_time_step(s), rail_route=rail_route)  # one step throughout
        dense = dense or dense_newmark(s, fast.dt_s, n)
        _agrees_with_dense_reference(system, fast, dense, n)


def _agrees_with_dense_reference(system, fast, dense, n):
    _, force, coords = dense
    assert np.abs(fast.contact_force_N[: n + 1] - force).max() <= 1e-8 * np.abs(force).max()
    assert (
        np.abs(fast.rail_coords[: n + 1] - coords[:, system.rail]).max() <= 1e-8 * np.abs(coords[:, system.rail]).max()
    )
    assert np.abs(fast.vehicle[: n + 1] - coords[:, :10]).max() <= 1e-8 * np.abs(coords[:, :10]).max()
    assert (
        np.abs(fast.ballast_m[: n + 1] - coords[:, system.ballast]).max()
        <= 1e-8 * np.abs(coords[:, system.ballast]).max()
    )
    assert (
        np.abs(fast.sleeper_m[: n + 1] - coords[:, system.sleepers]).max()
        <= 1e-8 * np.abs(coords[:, system.sleepers]).max()
    )
    ground = _dense_ground_force_N(system, coords, fast.dt_s)
    assert np.abs(fast.subgrade_force_N[: n + 1] - ground).max() <= 1e-8 * np.abs(ground).max()


def _dense_ground_force_N(system, coords, dt_s):
    """The subgrade force from dense coordinates, the velocities rebuilt by Newmark's own update
    v_{n+1} = (2/dt)(u_{n+1} − u_n) − v_n from rest (the foundation starts static)."""
    below = coords[:, system.below_pads]
    velocity = np.zeros_like(below)
    for step in range(1, len(below)):
        velocity[step] = 2 / dt_s * (below[step] - below[step - 1]) - velocity[step - 1]
    props = system.sleeper_props
    return fnd.ground_reaction_N(fnd.subgrade_top(below, props), fnd.subgrade_top(velocity, props), props)


def test_initial_accelerations_satisfy_the_equations_of_motion():
    """Model 1 at t = 0: M a + C v + K u = F with the static start u, the wheels' velocities following
    the static rail, and an irregularity already under the wheels (r, ṙ ≠ 0)."""
    s = preset("paper", {"run.speed_kmh": 150, "roughness.profile": "fra3"})
    system = build_system(s)
    x_w = static_solution(s, model=1).x_wheels_m
    r0, rd0 = np.array([1e-4, -2e-4, 0, 3e-4]), np.array([0.01, 0, -0.02, 0])
    _, u, v, a = initial_state(system, s, r0, rd0, 1)
    assert np.abs(v[:10]).max() > 0
    M, C, K = system.full_matrices(x_w)
    F = system.gravity_load + system.contact_irregularity_load(x_w, r0)
    residual = M @ a + C @ v + K @ u - F
    assert np.abs(residual).max() <= 1e-9 * np.abs(F).max()


def _slow_vs_static_difference(name: str, positions_m=(40.0, 42.5)) -> float:
    s = preset(name, {"run.speed_kmh": 1.0, "flat.depth_mm": 0, "run.travel_m": 5.5})
    res = simulate(s)
    x = np.linspace(0, s.rail.length_m, 901)
    worst = 0.0
    for x_lead in positions_m:
        i = int(np.argmin(np.abs(res.x_wheels_m[:, 0] - x_lead)))
        static = static_solution(s, res.x_wheels_m[i, 0] - s.vehicle.wheel_offsets_m[0])
        y_static = static.rail_deflection(x)
        worst = max(worst, np.abs(res.rail_deflection(x, i) - y_static).max() / np.abs(y_static).max())
    return worst


def test_slow_run_matches_static_shape_paper_figure_2():
    assert _slow_vs_static_difference("paper") < 0.01


@pytest.mark.slow
def test_slow_run_matches_static_shape_converged():
    assert _slow_vs_static_difference("converged") < 0.01


def _peak_change_on_halving_dt(name: str, model: int = 1, refine: int = 1) -> float:
    """Relative change of each wheel's peak contact force from dt to dt/2 (dt = automatic / refine)."""
    s = preset(name, {"run.travel_m": 6.0, "run.model": model})
    dt = simulate(s).dt_s / refine
    a = integrate(s, dt_s=dt).contact_force_N.max(axis=0)
    b = integrate(s, dt_s=dt / 2).contact_force_N.max(axis=0)
    return float(np.max(np.abs(a - b) / b))


def test_halving_dt_changes_peak_contact_force_by_less_than_half_a_percent():
    assert _peak_change_on_halving_dt("paper") < 0.005


def test_rigid_contact_peak_force_converges_with_dt():
    """Model 2's rigid contact turns the haversine flat's curvature jumps into force jumps, so its
    peaks need about 4× finer steps than Model 1's for the same 0.5 % (README, Time step)."""
    assert _peak_change_on_halving_dt("paper", model=2, refine=4) < 0.005


@pytest.mark.slow
def test_halving_dt_converged_preset():
    assert _peak_change_on_halving_dt("converged") < 0.005


def test_undamped_free_vibration_keeps_its_energy():
    """Trapezoidal Newmark conserves ½vᵀMv + ½uᵀKu − Fᵀu exactly for an undamped LTI system."""
    s = preset("paper", {"run.speed_kmh": 0.0, "flat.depth_mm": 0, "run.rest_duration_s": 0.5})
    undamped = {
        f.name: 0.0
        for group in (s.vehicle, s.foundation)
        for f in dataclasses.fields(group)
        if f.name.endswith("damping_N_s_m")
    }
    s = dataclasses.replace(
        s,
        vehicle=dataclasses.replace(s.vehicle, **{k: v for k, v in undamped.items() if hasattr(s.vehicle, k)}),
        foundation=dataclasses.replace(s.foundation, **{k: v for k, v in undamped.items() if hasattr(s.foundation, k)}),
    )
    system = build_system(s)
    _, u, v, _ = initial_state(system, s, np.zeros(4), np.zeros(4), 1)
    u = u.copy()
    u[0] += 0.01  # lift the car body 10 mm, kick a rail mode and a sleeper
    v[system.rail.start + 5] = 0.02
    v[system.sleepers.start + 40] = -0.05
    M, C, K = system.full_matrices(static_solution(s, model=1).x_wheels_m)
    assert np.abs(C).max() == 0
    a = np.linalg.solve(M, system.gravity_load - K @ u)
    res = integrate(s, system=system, state0=(u, v, a))
    full = np.column_stack([res.vehicle, res.rail_coords, res.sleeper_m, res.ballast_m])
    velocity = np.zeros_like(full)
    velocity[0] = v
    for n in range(1, len(full)):
        velocity[n] = 2 / res.dt_s * (full[n] - full[n - 1]) - velocity[n - 1]
    energy = (
        0.5 * np.einsum("ti,ij,tj->t", velocity, M, velocity)
        + 0.5 * np.einsum("ti,ij,tj->t", full, K, full)
        - full @ system.gravity_load
    )
    swing = 0.5 * (full[0] - full[-1]) @ K @ (full[0] - full[-1])
    assert swing > 0
    assert np.abs(energy - energy[0]).max() <= 1e-9 * (abs(energy[0]) + swing)


def test_deeper_flat_gives_larger_impact():
    peaks = [
        simulate(preset("paper", {"flat.depth_mm": d, "run.travel_m": 4.0})).contact_force_N[:, 0].max()
        for d in (0.25, 0.5, 1.0, 2.0)
    ]
    assert all(a < b for a, b in zip(peaks, peaks[1:]))
    assert peaks[0] > 1.005 * 107_419.5


def test_flat_impact_happens_on_its_wheel_at_its_first_impact_position():
    res = simulate(preset("paper", {"flat.wheel": 3, "flat.first_impact_m": 2.0, "run.travel_m": 4.0}))
    dynamic = np.abs(res.contact_force_N - res.static_contact_force_N)
    rolled = res.x_wheels_m[:, 2] - res.x_wheels_m[0, 2]
    before = rolled < 2.0 - 0.05
    after = (rolled > 2.0) & (rolled < 2.3)
    assert dynamic[after, 2].max() > 5 * dynamic[before, 2].max()
    assert dynamic[after, 2].max() > 3 * dynamic[after, 0].max()


def test_contact_loss_is_detected_and_reported():
    res = simulate(preset("paper", {"flat.depth_mm": 3.0, "run.speed_kmh": 120, "run.travel_m": 6.0}))
    summary = res.summary()
    assert res.contact_force_N[:, 0].min() < 0
    assert summary["contact_loss"] and summary["contact_loss_time_s"] > 0
    assert summary["contact_loss_intervals"][0]["wheel"] == 1
    assert summary["contact_loss_intervals"][0]["min_force_N"] < 0


def test_divergence_stops_with_an_error_that_says_so(monkeypatch):
    monkeypatch.setattr(
        importlib.import_module("vti.model.simulate"), "BLOWUP_RAIL_M", 1e-5
    )  # any real deflection now counts as a blow-up
    with pytest.raises(DivergenceError, match="diverged at t ="):
        simulate(preset("paper", {"run.travel_m": 1.0}))


@pytest.mark.parametrize("model", [1, 2, "hertz"])
def test_a_non_finite_state_is_a_divergence_with_its_time(model):
    """NaN must not slip past the check (fast-math keeps NaN and Inf visible): a NaN in the start
    state stops the run at its first step with a DivergenceError that says when."""
    s = preset("paper", {"run.model": model, "run.travel_m": 0.5})
    system = build_system(s)
    _, u, v, a = initial_state(system, s, np.zeros(4), np.zeros(4), model)
    u = u.copy()
    u[system.rail.start + 3] = np.nan
    with pytest.raises(DivergenceError, match=r"diverged at t = [\d.e-]+ s \(step 1 of"):
        integrate(s, system=system, state0=(u, v, a))


def test_the_command_line_reports_a_divergence_with_exit_code_3(monkeypatch, capsys):
    from vti.cli import main

    monkeypatch.setattr(importlib.import_module("vti.model.simulate"), "BLOWUP_RAIL_M", 1e-5)
    assert main(["run", "--preset", "paper", "--travel-m", "1"]) == 3
    err = capsys.readouterr().err
    assert "diverged at t =" in err and err.count("\n") == 1

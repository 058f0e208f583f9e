"""Resilient layers (under-sleeper pads, under-ballast mats): closed forms of a layer in series."""

import dataclasses
import math

import numpy as np
import pytest

from vti.cli import main
from vti.model import Foundation, build_system, preset, static_solution
from vti.model import foundation as fnd
from vti.model.layer_chain import eliminate_nodes
from vti.model.track import sleeper_properties


def _one_block(**fields):
    """A single sleeper and block (no shear links) with the given foundation fields."""
    f = Foundation(shear_stiffness_N_m=0.0, shear_damping_N_s_m=0.0, **fields)
    return sleeper_properties(f, np.array([0.3]), 0.6)


def _transmissibility(props, f_Hz, driven: int) -> np.ndarray:
    """|ground force / force applied to coordinate `driven`| of the foundation matrices at f."""
    M, K, C = np.diag(fnd.foundation_masses(props)), fnd.foundation_stiffness(props), fnd.foundation_damping(props)
    load = np.zeros(M.shape[0])
    load[driven] = 1.0
    out = []
    for f in np.atleast_1d(f_Hz):
        w = 2 * np.pi * f
        u = np.linalg.solve(K - w**2 * M + 1j * w * C, load)
        top = fnd.subgrade_top(u, props)
        out.append(abs((props.subgrade_stiffness_N_m + 1j * w * props.subgrade_damping_N_s_m) @ top))
    return np.array(out)


def test_a_mass_on_an_under_ballast_mat_follows_the_single_degree_of_freedom_isolator_law():
    """A block (with the sleeper riding on a stiff ballast) on a mat over rigid ground: the force it
    passes on is T = |(k + iωc) / (k − mω² + iωc)| of the force applied, so the mat's insertion loss
    against the block standing on the ground directly is 0 dB at √2·f₀, negative (amplification) at
    f₀ and 20 log₁₀ 3 ≈ 9.5 dB at 2·f₀ for light damping."""
    k, zeta = 30e6, 0.02
    rigid = {"subgrade_stiffness_N_m": 1e12, "subgrade_damping_N_s_m": 0.0, "ballast_stiffness_N_m": 1e12}
    mass = Foundation().ballast_mass_kg + Foundation().sleeper_mass_kg
    c = 2 * zeta * math.sqrt(k * mass)
    f0 = math.sqrt(k / mass) / (2 * math.pi)
    with_mat = _one_block(under_ballast_mat_stiffness_N_m=k, under_ballast_mat_damping_N_s_m=c, **rigid)
    without = _one_block(**rigid)
    f = np.array([f0, math.sqrt(2) * f0, 2 * f0])
    loss_dB = 20 * np.log10(_transmissibility(without, f, 1) / _transmissibility(with_mat, f, 1))
    ratio = 4.0  # (2 f0 / f0)²
    expected_2f0 = 10 * np.log10(((1 - ratio) ** 2 + ratio * (2 * zeta) ** 2) / (1 + ratio * (2 * zeta) ** 2))
    assert loss_dB[0] < -20  # 1/(2ζ) = 25: +28 dB of amplification at resonance
    assert loss_dB[1] == pytest.approx(0.0, abs=0.05)
    assert loss_dB[2] == pytest.approx(expected_2f0, abs=0.05)
    assert expected_2f0 == pytest.approx(9.5, abs=0.1)


@pytest.mark.parametrize("layer", ["under_sleeper_pad", "under_ballast_mat"])
def test_a_layer_adds_its_compliance_in_series_under_a_static_load(layer):
    """A static force on the sleeper of a single support: the layer's spring in series with pad-less
    ballast and subgrade, 1/k = 1/k_b + 1/k_layer + 1/k_sg."""
    f = Foundation()
    props = _one_block(**{f"{layer}_stiffness_N_m": 50e6, f"{layer}_damping_N_s_m": 1e4})
    K = fnd.foundation_stiffness(props)
    load = np.zeros(K.shape[0])
    load[0] = 1e5
    K_red, F_red, back = eliminate_nodes(K, load, K.shape[0] - 2)
    u = back(np.linalg.solve(K_red, F_red))
    assert np.allclose(u, np.linalg.solve(K, load), rtol=1e-12, atol=0)
    series = 1 / (1 / f.ballast_stiffness_N_m + 1 / 50e6 + 1 / f.subgrade_stiffness_N_m)
    assert u[0] == pytest.approx(1e5 / series, rel=1e-12)


@pytest.mark.parametrize("package", ["usp", "ubm"])
def test_a_resilient_layer_package_lowers_the_track_and_keeps_the_ground_reaction_equal_to_the_weight(package):
    from vti.model.packages import load_package

    plain = preset("paper")
    layered = load_package(package).apply(plain)
    system = build_system(layered)
    assert system.n_layers == 1
    s, s0 = static_solution(layered), static_solution(plain)
    weight = -system.gravity_load.sum()
    assert abs(s.ground_reaction_N - weight) <= 1e-9 * weight
    assert min(s.rail_under_wheels_m) < min(s0.rail_under_wheels_m)  # a softer support deflects further


def test_a_layer_without_damping_is_not_an_equivalent_spring_when_damped():
    """The node keeps the layer's damper in series: with the mat's damper the ground force at the
    block's resonance is bounded by it, and it differs from the undamped one (an equivalent stiffness
    would drop the damper's effect altogether)."""
    rigid = {"subgrade_stiffness_N_m": 1e12, "subgrade_damping_N_s_m": 0.0, "ballast_stiffness_N_m": 1e12}
    mass = Foundation().ballast_mass_kg + Foundation().sleeper_mass_kg
    f0 = math.sqrt(30e6 / mass) / (2 * math.pi)
    damped = _one_block(under_ballast_mat_stiffness_N_m=30e6, under_ballast_mat_damping_N_s_m=24e3, **rigid)
    light = _one_block(under_ballast_mat_stiffness_N_m=30e6, under_ballast_mat_damping_N_s_m=2.4e3, **rigid)
    assert _transmissibility(light, f0, 1)[0] > 5 * _transmissibility(damped, f0, 1)[0]


def test_vti_ground_reports_an_insertion_loss_for_an_under_ballast_mat(capsys, tmp_path):
    """End to end: the mat isolates above its resonance (positive insertion loss in the top bands)."""
    import json

    argv = ["ground", "--preset", "paper", "--speed-kmh", "60", "--flat-depth-mm", "1", "--travel-m", "8"]
    assert main([*argv, "--versus-package", "ubm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    loss = np.array(out["insertion_loss_dB"])
    centres = np.array(out["band_centre_Hz"])
    assert np.all(np.isfinite(loss))
    assert loss[centres >= 100].mean() > 3.0


def test_zone_factors_scale_the_layers_sleeper_by_sleeper():
    from vti.model.track import Zone

    s = dataclasses.replace(
        preset("paper", {"foundation.under_ballast_mat_stiffness_N_m": 30e6}),
        zones=(Zone(30.0, 33.0, {"under_ballast_mat_factor": 0.5}),),
    )
    props = build_system(s).sleeper_props
    inside = (props.x_m >= 30) & (props.x_m < 33)
    assert np.all(props.under_ballast_mat_stiffness_N_m[inside] == 15e6)
    assert np.all(props.under_ballast_mat_stiffness_N_m[~inside] == 30e6)

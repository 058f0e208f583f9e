"""Hertz contact: its static compression, real loss of contact, the trend with speed, and its
limits (rigid as G → 0, Model 1 when linearised for small oscillations)."""

import dataclasses

import numpy as np
import pytest

from vti.model import preset, simulate, static_solution
from vti.model.contact_laws import hertz_in_series, zhai_flexibility_m_N23
from vti.model.flat_trajectory import rolling_drop, sharp_drop
from vti.model.parameters import WheelFlat

R = 0.42


def _hertz(name="paper", **overrides):
    return preset(name, {"run.model": "hertz", **overrides})


def test_static_compression_is_g_times_the_load_to_the_two_thirds():
    s = _hertz()
    static = static_solution(s)
    g = zhai_flexibility_m_N23(R)
    compression = static.system.contact_vectors(static.x_wheels_m) @ static.coordinates
    assert np.allclose(compression, g * static.contact_force_N ** (2 / 3), rtol=1e-9)
    assert static.contact_force_N.sum() == pytest.approx(s.vehicle.total_mass_kg * 9.81, rel=1e-9)
    assert compression[0] == pytest.approx(117.5e-6, rel=2e-3)  # 107.4 kN on R = 0.42 m


def test_hertz_in_series_with_a_flexibility_satisfies_both_and_its_slope_is_the_series_one():
    g, c = zhai_flexibility_m_N23(R), 2e-12
    delta = np.array([-1e-5, 0.0, 2e-5, 1.2e-4, 3e-4])
    force, slope = hertz_in_series(delta, g, c)
    assert np.allclose(force, (np.maximum(delta - c * force, 0) / g) ** 1.5, rtol=1e-12, atol=1e-9)
    assert np.all(force[:2] == 0) and np.all(slope[:2] == 0)
    h = 1e-10
    numeric = (hertz_in_series(delta + h, g, c)[0] - hertz_in_series(delta - h, g, c)[0]) / (2 * h)
    assert np.allclose(slope[2:], numeric[2:], rtol=1e-5)
    assert np.array_equal(hertz_in_series(delta, g, 0.0)[0], (np.maximum(delta, 0) / g) ** 1.5)


def test_the_truncated_harmonics_flexibility_is_their_free_rails_point_load_deflection():
    """r_k − r_2k (rail_matrices.residual_flexibility_m_N) is the deflection per unit point load that the
    harmonics k+1..2k of the free rail add under the load, from the assembled rail stiffness matrix."""
    from vti.model.rail_basis import rail_basis
    from vti.model.rail_matrices import rail_stiffness_matrix, residual_flexibility_m_N

    rail = preset("converged", {"rail.n_harmonics": 600}).rail
    k, n = 300, 150
    K = rail_stiffness_matrix(rail)
    high = np.r_[2 + k : 2 + 2 * k, 2 + 2 * k + k : 2 + 4 * k]  # sines and cosines k+1..2k
    phi = rail_basis([31.7], rail.length_m, rail.n_harmonics)[0, high]
    added = phi @ np.linalg.solve(K[np.ix_(high, high)], phi)
    truncated = dataclasses.replace(rail, n_harmonics=k)
    assert added == pytest.approx(residual_flexibility_m_N(truncated, n) - residual_flexibility_m_N(rail, n), rel=1e-9)
    assert residual_flexibility_m_N(preset("paper").rail, n) == 0.0  # k = 10 < l/l_s: the pads stiffen them


@pytest.mark.slow
def test_the_rails_truncated_harmonics_in_series_make_the_hertz_peak_settle_in_k(monkeypatch):
    """At 100 km/h (a flight and its landing) the peak at k = 300 is within 0.3 % of the static load of
    k = 600's with the truncated harmonics in series with the contact, and off by more without them."""
    from vti.model.contact_laws import ContactLaw

    def peaks():
        out = []
        for k in (300, 600):
            r = simulate(_hertz("converged", **{"run.speed_kmh": 100, "run.travel_m": 3.0, "rail.n_harmonics": k}))
            out.append(r.contact_force_peak_N().max() / r.static_contact_force_N.mean())
        return out

    with_series = peaks()
    monkeypatch.setattr(ContactLaw, "series_flexibility_m_N", lambda self, rail, n: 0.0)
    without = peaks()
    assert abs(with_series[0] - with_series[1]) < 3e-3 < abs(without[0] - without[1])


def test_sharp_flat_trajectory_is_the_support_function_of_the_cut_circle():
    """Against brute force: the centre's height is the largest projection of the profile's points
    (circle outside the chord, and the chord) on the downward direction."""
    depth = 1e-3
    alpha = np.arccos(1 - depth / R)
    theta = np.linspace(-np.pi, np.pi, 200001)
    circle = np.abs(theta) >= alpha
    points = np.column_stack([R * np.sin(theta[circle]), -R * np.cos(theta[circle])])
    chord_x = np.linspace(-R * np.sin(alpha), R * np.sin(alpha), 2001)
    points = np.vstack([points, np.column_stack([chord_x, np.full_like(chord_x, -(R - depth))])])
    phi = np.linspace(-1.3 * alpha, 1.3 * alpha, 301)
    down = np.column_stack([np.sin(phi), -np.cos(phi)])  # wheel turned by φ: downward in wheel axes
    height = (points @ down.T).max(axis=0)
    drop, slope, _ = sharp_drop(phi, depth, R)
    assert np.allclose(R - drop, height, rtol=0, atol=2e-9)
    assert drop.max() == pytest.approx(depth, rel=1e-6)
    assert np.all(np.diff(np.sign(slope[np.abs(phi) < alpha])) >= 0)  # falls, then rises


def test_rounded_flat_trajectory_bridges_the_worn_hollow():
    """A rolling haversine flat drops its centre by less than d (the wheel rests on the hollow's
    sides), never below, and only over its passage, once per turn."""
    flat = WheelFlat(depth_m=1e-3, first_impact_m=0.5)
    s = np.linspace(0, 3.5, 20001)
    drop, _, _ = rolling_drop(s, flat, R)
    assert 0.5e-3 < drop.max() < 1e-3
    assert np.all(drop >= -1e-12)
    chord = 2 * np.sqrt(2 * R * 1e-3 - 1e-6)
    centre = 0.5 + chord / 2
    away = (np.abs(s - centre) > chord) & (np.abs(s - centre - 2 * np.pi * R) > chord)
    assert drop[away].max() == 0.0
    assert drop[np.abs(s - centre - 2 * np.pi * R) < 1e-3].max() == pytest.approx(drop.max(), rel=1e-3)


def test_flat_keeps_contact_at_walking_pace_and_flies_at_line_speed():
    slow = simulate(_hertz(**{"run.speed_kmh": 10, "run.travel_m": 3.0, "flat.depth_mm": 1.0}))
    fast = simulate(_hertz(**{"run.speed_kmh": 100, "run.travel_m": 6.0, "flat.depth_mm": 1.0}))
    assert slow.contact_force_N.min() > 0.1 * slow.static_contact_force_N.min()
    assert not slow.summary()["contact_loss"]
    flight = fast.contact_force_N[:, 0] == 0.0
    assert flight.any(), "the wheel must leave the rail after the impact at 100 km/h"
    assert fast.contact_force_N.min() == 0.0  # a unilateral contact never pulls
    assert fast.summary()["contact_loss"]
    # while it flies the wheel is above the rail: its compression is negative
    compression = fast.rail_under_wheels_m[:, 0] + fast.irregularity_m[:, 0] - fast.vehicle[:, 6]
    assert np.all(compression[flight] <= 1e-12)


def test_impact_grows_with_speed_beyond_the_loss_of_contact():
    peaks = [
        simulate(_hertz("converged", **{"run.speed_kmh": v, "run.travel_m": 4.0})).contact_force_N[:, 0].max()
        for v in (30, 60, 100, 150)
    ]
    assert all(a < b for a, b in zip(peaks, peaks[1:])), peaks


def test_peak_force_has_its_low_speed_maximum_where_contact_is_lost_and_then_rises_on_a_stiff_track():
    """The published curve (docs/model.md, "Impact force against speed"): on a stiff track (hard pads of
    300 MN/m on 5 × the paper's ballast and subgrade; the rail 0.41 mm down under the static load, the
    explorer's pad × 2.5 and foundation × 5) the 1 mm flat's peak force rises with speed while the wheel
    follows the flat, peaks where it first leaves the rail (about 35 km/h), falls as the flights
    lengthen and rises again at line speed."""
    stiff = {
        "foundation.pad_stiffness_N_m": 2.5 * 120e6,
        "foundation.ballast_stiffness_N_m": 5 * 182e6,
        "foundation.subgrade_stiffness_N_m": 5 * 78.4e6,
    }
    runs = {
        v: simulate(_hertz("converged", **{"run.speed_kmh": v, "run.travel_m": 5.0, "flat.depth_mm": 1.0, **stiff}))
        for v in (20, 35, 60, 130)
    }
    peak = {v: r.contact_force_peak_N().max() for v, r in runs.items()}
    static = float(np.mean(runs[20].static_contact_force_N))
    assert peak[35] > 1.1 * peak[20] and peak[35] > 1.1 * peak[60], peak
    assert peak[130] > 1.3 * peak[60], peak
    assert runs[20].contact_force_lowest_N().min() > 0.4 * static  # it follows the flat
    assert runs[35].contact_force_lowest_N().min() < 0.05 * static  # it is about to fly
    assert runs[60].contact_force_lowest_N().min() == 0.0  # it flies


def test_hertz_approaches_the_rigid_contact_as_g_tends_to_zero():
    """On a rough rail the wheel keeps contact; a stiffer and stiffer Hertz law approaches Model 2's
    extreme dynamic forces (a flat's kinked centre path would give the rigid contact an infinite force)."""
    base = {"run.speed_kmh": 30, "run.travel_m": 2.0, "flat.depth_mm": 0, "roughness.profile": "fra4",
            "roughness.seed": 3}  # fmt: skip
    rigid = simulate(preset("paper", {**base, "run.model": 2}))
    reference = rigid.contact_force_N[:, 0] - rigid.static_contact_force_N[0]
    errors = []
    for g in (5.2e-8, 5.2e-9, 5.2e-10):
        run = simulate(_hertz(**base, **{"vehicle.hertz_flexibility_m_N23": g}))
        dynamic = run.contact_force_N[:, 0] - run.static_contact_force_N[0]
        assert dynamic.min() > -run.static_contact_force_N[0]  # no loss of contact
        errors.append(max(abs(dynamic.max() / reference.max() - 1), abs(dynamic.min() / reference.min() - 1)))
    assert errors[2] < errors[1] < errors[0] and errors[2] < 0.01, errors


def test_hertz_is_model_1_with_the_linearised_stiffness_for_small_oscillations():
    base = {"run.speed_kmh": 40, "run.travel_m": 2.0, "flat.depth_mm": 0.02, "flat.first_impact_m": 0.3,
            "flat.trajectory": "rolling"}  # fmt: skip
    hertz = simulate(_hertz(**base))
    load = hertz.static_contact_force_N[0]
    k_lin = 1.5 * load ** (1 / 3) / zhai_flexibility_m_N23(R)
    linear = simulate(preset("paper", {**base, "run.model": 1, "vehicle.contact_stiffness_N_m": k_lin,
                                       "run.dt_s": hertz.dt_s}))  # fmt: skip
    dh = hertz.contact_force_N[:, 0] - load
    dl = linear.contact_force_N[:, 0] - linear.static_contact_force_N[0]
    assert np.abs(dh).max() > 500.0  # the flat excites the contact
    assert np.abs(dh - dl).max() < 0.03 * np.abs(dl).max()


def test_a_sharp_flat_under_hertz_contact_runs_with_its_corner_path():
    run = simulate(_hertz(**{"flat.shape": "sharp", "run.speed_kmh": 30, "run.travel_m": 3.0}))
    assert run.contact_force_N[:, 0].max() > 1.5 * run.static_contact_force_N[0]
    assert dataclasses.asdict(run.scenario.flat)["trajectory"] == "auto"

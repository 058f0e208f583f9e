"""The control panel's mapping: GUI values (page units) → the model's Scenario (SI units)."""

import numpy as np
import pytest

from vti.explorer.controls import ControlValues, scenario_from_controls, scenarios_from_controls, stiffness_markdown
from vti.model import ParameterError, preset

BASE = preset("converged").foundation


def test_defaults_are_the_converged_default_run():
    s = scenario_from_controls(ControlValues())
    assert s.run.speed_m_s == pytest.approx(10.0)
    assert s.flat.depth_m == pytest.approx(1e-3) and s.flat.wheel == 1
    assert s.run.model == "hertz" and s.rail.n_harmonics == preset("converged").rail.n_harmonics == 300
    assert s.roughness.profile == "none"


def test_units_kmh_to_m_s_and_mm_to_m():
    s = scenario_from_controls(ControlValues(speed_kmh=72.0, flat_depth_mm=2.5, flat_wheel=3))
    assert s.run.speed_m_s == pytest.approx(20.0)
    assert s.flat.depth_m == pytest.approx(2.5e-3) and s.flat.wheel == 3


def test_foundation_factor_scales_ballast_and_subgrade_only():
    s = scenario_from_controls(ControlValues(foundation_factor=2.0))
    f = s.foundation
    assert f.ballast_stiffness_N_m == pytest.approx(2 * BASE.ballast_stiffness_N_m)
    assert f.subgrade_stiffness_N_m == pytest.approx(2 * BASE.subgrade_stiffness_N_m)
    assert f.pad_stiffness_N_m == pytest.approx(BASE.pad_stiffness_N_m)
    assert f.shear_stiffness_N_m == pytest.approx(BASE.shear_stiffness_N_m)
    assert "364.0" in stiffness_markdown(s) and "156.8" in stiffness_markdown(s)


def test_advanced_factors_multiply_on_top_of_the_foundation_factor():
    v = ControlValues(foundation_factor=2.0, ballast_factor=1.5, subgrade_factor=0.5, pad_factor=3.0, shear_factor=0.2)
    f = scenario_from_controls(v).foundation
    assert f.ballast_stiffness_N_m == pytest.approx(3.0 * BASE.ballast_stiffness_N_m)
    assert f.subgrade_stiffness_N_m == pytest.approx(1.0 * BASE.subgrade_stiffness_N_m)
    assert f.pad_stiffness_N_m == pytest.approx(3.0 * BASE.pad_stiffness_N_m)
    assert f.shear_stiffness_N_m == pytest.approx(0.2 * BASE.shear_stiffness_N_m)


def test_both_models_give_one_scenario_each():
    scenarios = scenarios_from_controls(ControlValues(model="both"))
    assert list(scenarios) == ["Model 1", "Model 2"]
    assert [s.run.model for s in scenarios.values()] == [1, 2]


def test_paper_preset_with_its_k():
    s = scenario_from_controls(ControlValues(preset="paper", n_harmonics=10))
    assert s.rail.n_harmonics == 10 and s.name == "paper"


@pytest.mark.parametrize(
    "values, named",
    [
        (ControlValues(foundation_factor=0.0), "foundation stiffness factor"),
        (ControlValues(speed_kmh=1000.0), "run.speed_m_s"),
        (ControlValues(flat_wheel=5), "flat.wheel"),
        (ControlValues(flat_depth_mm=500.0), "flat.depth_m"),
        (ControlValues(preset="nonsense"), "preset"),
        (ControlValues(model="3"), "model"),
    ],
    ids=["zero-factor", "too-fast", "wheel-5", "flat-deeper-than-wheel", "unknown-preset", "unknown-model"],
)
def test_invalid_values_raise_a_readable_parameter_error(values, named):
    with pytest.raises(ParameterError) as error:
        scenario_from_controls(values)
    assert named in str(error.value) and "expected" in str(error.value)


def test_panel_reads_its_widgets_back():
    pytest.importorskip("viser")
    from servers import running_server

    from vti.explorer.controls import ControlPanel

    with running_server() as server:
        panel = ControlPanel(server.gui)
        assert panel.values() == ControlValues()
        changes = []
        panel.on_change(lambda: changes.append(panel.values()))
        panel.gui_speed.value = 90.0
        panel.gui_model.value = "1 and 2"
        assert changes[-1].speed_kmh == 90.0 and changes[-1].model == "both"
        panel.gui_foundation.value = 0.5
        assert "91.0" in panel.gui_stiffness.content


def test_a_transition_is_one_ramp_to_the_rails_end_and_none_at_zero():
    from vti.model.track import sleeper_properties

    assert scenario_from_controls(ControlValues()).zones == ()
    s = scenario_from_controls(ControlValues(transition_x_m=60.0, transition_factor=4.0, transition_ramp_m=6.0))
    (zone,) = s.zones
    x = np.array([59.7, 60.3, 63.0, 65.7, 66.3, 89.7])
    k = (
        sleeper_properties(s.foundation, x, s.rail.length_m, s.zones).subgrade_stiffness_N_m
        / BASE.subgrade_stiffness_N_m
    )
    np.testing.assert_allclose(k, [1.0, 1.15, 2.5, 3.85, 4.0, 4.0])  # ramped in over 6 m, stiff to the rail's end
    assert zone.ramp_m == 6.0 and zone.factors == {"subgrade_factor": 4.0}


def test_a_transition_ramp_longer_than_the_track_beyond_it_is_refused_by_its_control():
    with pytest.raises(ParameterError) as error:
        scenario_from_controls(ControlValues(transition_x_m=80.0, transition_ramp_m=15.0))
    assert "Transition ramp [m] = 15" in str(error.value) and "10 m" in str(error.value)


def test_a_hanging_sleeper_needs_a_position_and_a_gap_and_no_under_sleeper_pads():
    from vti.explorer.cost_limit import solve_refusal

    (hanging,) = scenario_from_controls(ControlValues(hanging_sleeper_x_m=45.0, hanging_gap_mm=1.2)).hanging_sleepers
    assert (hanging.x_m, hanging.gap_mm) == (45.0, 1.2)
    assert scenario_from_controls(ControlValues(hanging_sleeper_x_m=45.0, hanging_gap_mm=0.0)).hanging_sleepers == ()
    assert scenario_from_controls(ControlValues(hanging_gap_mm=2.0)).hanging_sleepers == ()
    refusal = solve_refusal(ControlValues(package="usp", hanging_sleeper_x_m=45.0))
    assert refusal.startswith("Hanging sleeper at [m] = 45") and "under-sleeper pads" in refusal
    versus = solve_refusal(ControlValues(versus_package="usp", hanging_sleeper_x_m=45.0))
    assert versus is not None and "usp" in versus  # the comparison run would need it too


def test_track_folder_reads_and_sets_its_widgets_and_the_gate_checks_their_ranges():
    pytest.importorskip("viser")
    from servers import running_server

    from vti.explorer.client_values import refusal_for
    from vti.explorer.controls import ControlPanel

    values = ControlValues(transition_x_m=60.0, transition_factor=2.5, hanging_sleeper_x_m=44.5, hanging_gap_mm=0.8)
    with running_server() as server:
        panel = ControlPanel(server.gui)
        panel.set_values(values)
        assert panel.values() == values
        track = panel.track
        assert refusal_for(track.gui_transition_factor, 0.1) == "expected a number in [0.25, 10] in steps of 0.25"
        assert refusal_for(track.gui_hanging_gap, 7.0).startswith("expected a number in [0, 5]")
        assert refusal_for(track.gui_hanging_x, 44.75).endswith("in steps of 0.5")
        assert refusal_for(track.gui_transition_ramp, 20.0) is None

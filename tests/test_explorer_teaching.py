"""The explorer's teaching aids: named scenarios as data, roughness classes in words, jumps to the
peak force and to the next impact."""

import pytest
from servers import solved_app, wait_for

from vti.explorer.controls import ROUGHNESS_CHOICES, ROUGHNESS_KEYS, ControlValues, scenario_from_controls
from vti.explorer.scenarios import named_scenarios


def test_every_named_scenario_is_valid_and_explained():
    scenarios = named_scenarios()
    assert {"Flat wheel at walking pace", "Flat wheel at line speed", "Soft ground"} <= set(scenarios)
    for s in scenarios.values():
        assert len(s.explanation) > 80  # a paragraph, not a label
        scenario_from_controls(s.values)  # the model accepts it
    walking, line = scenarios["Flat wheel at walking pace"].values, scenarios["Flat wheel at line speed"].values
    assert walking.speed_kmh < 20 < 90 < line.speed_kmh and walking.flat_depth_mm == line.flat_depth_mm


def test_roughness_classes_are_named_in_words_and_map_to_their_spectra():
    assert len(ROUGHNESS_CHOICES) == len(ROUGHNESS_KEYS)
    assert all(" " in label for label in ROUGHNESS_CHOICES)
    assert ROUGHNESS_CHOICES[ROUGHNESS_KEYS.index("fra4")].startswith("FRA class 4")


def test_choosing_a_named_scenario_sets_the_controls_and_jumps_find_the_impacts():
    pytest.importorskip("viser")
    initial = ControlValues(preset="paper", n_harmonics=10, speed_kmh=100.0, model="hertz")
    with solved_app(initial=initial, playing=False) as app:
        result = app.playback.prepared.result
        app.playback._jump_to_peak()
        peak = int(result.contact_force_N.max(axis=1).argmax())
        assert wait_for(lambda: app.playback.frame_index() == peak, 10)
        impacts = result.impact_indices()
        assert impacts.size >= 2  # the flat hits once per wheel turn
        app.playback.jump_to(0)
        app.playback._jump_to_next_impact()
        assert app.playback.frame_index() == impacts[0]
        app.playback._jump_to_next_impact()
        assert app.playback.frame_index() == impacts[1]

        class Event:
            client = object()

        app.gui_scenario.value = "Soft ground"
        app._scenario_chosen(Event())
        assert app.panel.values().foundation_factor == pytest.approx(0.3)
        assert "Soft ground" in app.gui_scenario_text.content
        assert wait_for(lambda: app.solved.values.foundation_factor == pytest.approx(0.3), 180)


def test_track_section_sets_the_package_and_a_soft_spot_and_the_ground_chart_compares_packages():
    """A soft spot and a second package reach the solver, and the Ground tab shows both packages' band
    levels and the insertion loss between them (no second run when the comparison is the same package)."""
    pytest.importorskip("viser")
    from vti.explorer.controls import versus_scenario

    values = ControlValues(preset="paper", n_harmonics=10, model="1", soft_spot_x_m=45.0, versus_package="soft-pads")
    s = scenario_from_controls(values)
    assert len(s.zones) == 1 and s.zones[0].factors == {"subgrade_factor": 0.3}
    assert versus_scenario(values).foundation.pad_stiffness_N_m < s.foundation.pad_stiffness_N_m
    assert versus_scenario(ControlValues(versus_package="ballasted")) is None  # the same package
    with solved_app(initial=values, playing=False) as app:
        assert app.solved.versus is not None
        assert (
            app.gui_loss_plot.visible and "Insertion loss of soft-pads against ballasted" in app.gui_ground_text.content
        )
        traces = app.gui_ground_plot.figure.data
        assert [t.name for t in traces] == ["ballasted", "soft-pads"]
        assert any(abs(a - b) > 0.1 for a, b in zip(traces[0].y, traces[1].y))


def test_the_hanging_sleeper_and_mat_scenarios_set_up_what_they_explain():
    from vti.explorer.controls import versus_scenario

    scenarios = named_scenarios()
    hanging = scenario_from_controls(scenarios["Hanging sleeper"].values)
    assert [(h.x_m, h.gap_mm) for h in hanging.hanging_sleepers] == [(45.0, 1.0)] and hanging.flat.depth_m == 0
    assert "magenta" in scenarios["Hanging sleeper"].explanation
    mat = scenarios["Under-ballast mat vs plain ballast"].values
    assert (mat.package, mat.versus_package) == ("ballasted", "ubm")
    assert versus_scenario(mat).foundation.has_under_ballast_mat
    assert not scenario_from_controls(mat).foundation.has_under_ballast_mat


def test_the_stiff_track_scenario_is_the_track_of_the_low_speed_maximum():
    """The scenario sets the stiff track on which tests/test_hertz.py finds the published maximum."""
    named = named_scenarios()["Stiff track: the impact's low-speed maximum"]
    f = scenario_from_controls(named.values).foundation
    assert (f.pad_stiffness_N_m, f.ballast_stiffness_N_m, f.subgrade_stiffness_N_m) == pytest.approx(
        (2.5 * 120e6, 5 * 182e6, 5 * 78.4e6)
    )
    assert (named.values.model, named.values.flat_depth_mm) == ("hertz", 1.0) and "Sweep tab" in named.explanation


def test_the_summary_states_each_models_accuracy_where_they_differ():
    """A lecturer comparing Hertz with Model 2 at 200 km/h reads that Hertz is within the target and
    Model 2's minimum may not be, with the k that would bring it there."""
    from cached_runs import cached_run

    from vti.explorer.live_charts import status_line

    fast = (("run.speed_kmh", 200.0), ("run.travel_m", 0.5))
    line = status_line({"Hertz": cached_run("converged", (("run.model", "hertz"), *fast)),
                        "Model 2": cached_run("converged", (("run.model", 2), *fast))})  # fmt: skip
    hertz, model2 = (part for part in line.split("  \n") if part.startswith("*Accuracy ("))
    assert hertz.startswith("*Accuracy (Hertz):* peak and min force within 0.5 %")
    assert model2.startswith("*Accuracy (Model 2):* not known to be within 0.5 %")
    assert "rail.n_harmonics ≥ 1264" in model2

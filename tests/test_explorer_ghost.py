"""The ghost of the previous run: after a second solve the force and rail-shape charts carry the
first run, labelled with its settings, and the 3D scene draws its rail; never after the first
solve, and not when unticked."""

import numpy as np
import pytest
from servers import solved_app, wait_for

from vti import charts
from vti.explorer.controls import ControlValues
from vti.explorer.frames import BONE_STEP_M
from vti.explorer.ghost import ghost_label

CHEAP = ControlValues(preset="paper", n_harmonics=10, model="1")


def ghost_traces(figure) -> list:
    return [t for t in figure.data if t.legendgroup == charts.GHOST_GROUP]


def test_the_label_names_speed_flat_model_and_every_other_setting_that_changed():
    before = ControlValues()
    assert ghost_label(before, "Hertz", ControlValues(speed_kmh=72)) == "previous: 36 km/h, 1 mm flat, Hertz"
    changed = ControlValues(foundation_factor=0.3, roughness="fra4", flat_depth_mm=0.0, package="soft-pads")
    assert ghost_label(changed, "Model 1", before) == (
        "previous: 36 km/h, no flat, Model 1, foundation ×0.3, roughness FRA class 4 (seed 0), package soft-pads"
    )
    assert ghost_label(before, "Hertz", changed) == (
        "previous: 36 km/h, 1 mm flat, Hertz, foundation ×1, roughness none, package ballasted"
    )


def test_after_two_solves_the_charts_carry_the_previous_run_until_unticked():
    pytest.importorskip("viser")
    with solved_app(initial=CHEAP, playing=False) as app:
        first = app.solved.prepared.result
        assert wait_for(lambda: len(app.gui_shape_plot.figure.data) > 0)
        assert app.ghost() is None  # nothing to compare with after the first solve
        assert not ghost_traces(app.gui_force_plot.figure) and not ghost_traces(app.gui_shape_plot.figure)
        assert app.gui_ghost.value is True  # on by default
        assert app.playback.prepared.ghost is None and not app.scene.ghost_rail.visible

        app.panel.gui_speed.value = 50.0  # a second solve
        assert wait_for(lambda: app.solved.values.speed_kmh == 50.0 and app.runner.wait_idle(0.05), 120)
        label = "previous: 36 km/h, 1 mm flat, Model 1"
        force = ghost_traces(app.gui_force_plot.figure)
        assert [t.name for t in force] == [label] * 4 and [t.showlegend for t in force] == [True] + [False] * 3
        rows = np.searchsorted(first.t_s, force[2].x)  # the chart draws a peak-keeping subset of the rows
        np.testing.assert_allclose(force[2].x, first.t_s[rows])
        np.testing.assert_allclose(force[2].y, first.contact_force_N[rows, 2] / 1e3)
        assert np.isclose(max(force[2].y), first.contact_force_N[:, 2].max() / 1e3)
        assert force[0].line.dash == "dash" and force[0].line.color == charts.GHOST_LINE["color"]
        assert wait_for(lambda: len(ghost_traces(app.gui_shape_plot.figure)) == 1)
        (shape,) = ghost_traces(app.gui_shape_plot.figure)
        assert shape.name == label
        np.testing.assert_allclose(shape.y, first.rail_deflection(np.asarray(shape.x), 0) * 1e3, atol=1e-4)
        kept = app.solved.previous.result  # only what the ghost draws is kept (see ghost.ghost_copy)
        assert kept.sleeper_m.size == 0 and kept.rail_coords.dtype == np.float32
        # the 3D scene draws the previous run's rail beside the rail, at the same time and exaggeration
        assert wait_for(lambda: app.scene.ghost_rail.visible)
        prepared = app.playback.prepared
        i = len(prepared.result.t_s) // 3
        j = int(np.searchsorted(first.t_s, prepared.result.t_s[i]))
        state = app.scene.frame_state(prepared, i, 100.0, ghost=True)
        e = prepared.drawn_exaggeration(100.0)
        drawn = e * first.rail_deflection(app.scene.mesh.x_stations_m, j)
        np.testing.assert_allclose(state.ghost_rail, drawn, atol=0.51 * BONE_STEP_M)
        assert state.ghost_rail.min() < -4 * BONE_STEP_M  # the previous run's dip shows

        # a page may only send true or false to the box (the one value gate)
        assert app.gate.refusal(0, app.gui_ghost, {"value": "yes"}) is not None
        assert app.gate.refusal(0, app.gui_ghost, {"value": False}) is None
        app.gui_ghost.value = False
        assert not ghost_traces(app.gui_force_plot.figure)
        assert wait_for(lambda: not ghost_traces(app.gui_shape_plot.figure))
        assert len(app.gui_force_plot.figure.data) == 4  # the current run is still drawn
        assert wait_for(lambda: not app.scene.ghost_rail.visible)

        app.gui_ghost.value = True
        app.panel.gui_speed.value = 60.0  # the ghost moves on: now the 50 km/h run
        assert wait_for(lambda: app.solved.values.speed_kmh == 60.0 and app.runner.wait_idle(0.05), 120)
        assert {t.name for t in ghost_traces(app.gui_force_plot.figure)} == {"previous: 50 km/h, 1 mm flat, Model 1"}

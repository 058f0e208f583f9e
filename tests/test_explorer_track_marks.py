"""The drawn track marks what varies along it: zones tint their ballast (graded over a ramp), and the void
under a hanging sleeper is drawn exag × its open gap, closing when the sleeper rests on its ballast."""

import numpy as np
import pytest
from servers import running_server
from test_explorer_scene import EXAG, fake_result

from vti.explorer.controls import ControlValues, scenario_from_controls
from vti.explorer.frames import BONE_STEP_M, PreparedResult
from vti.explorer.scene_geometry import MIN_GAP_M, rail_mesh, track_layout
from vti.explorer.track_marks import TRACK_COLORS, VOID_COLOR, subgrade_factors, tint_color, tint_levels

SPOT_AND_TRANSITION = ControlValues(
    soft_spot_x_m=30.0, soft_spot_factor=0.25, transition_x_m=60.0, transition_ramp_m=6.0
)
HANGING = ControlValues(hanging_sleeper_x_m=45.0, hanging_gap_mm=1.0)


def _prepared(values, n_t=3):
    result = fake_result(scenario_from_controls(values), n_t=n_t)
    return result, PreparedResult.build(result, "Hertz", rail_mesh(90.0))


def test_zone_tint_follows_the_models_subgrade_factor_and_grades_over_the_ramp():
    result, prepared = _prepared(SPOT_AND_TRANSITION)
    x, levels = result.x_sleepers_m, prepared.tint_levels
    factors = subgrade_factors(result.scenario, x)
    spot = (x >= 27) & (x < 33)
    assert np.allclose(factors[spot], 0.25) and (levels[spot] == -8).all()  # fully sand-tinted
    ramp = (x >= 60) & (x < 66)
    assert (np.diff(levels[ramp]) >= 0).all() and levels[ramp][0] < levels[ramp][-1]  # graded over the ramp
    assert (levels[x >= 66] == 8).all()  # ×4 to the rail's end
    assert (levels[(x < 27) | ((x >= 33) & (x < 60))] == 0).all()
    assert tint_color(0) == TRACK_COLORS["ballast"] and tint_color(-8) != tint_color(8)


def test_tint_levels_are_symmetric_in_log_of_the_factor():
    assert list(tint_levels([0.25, 0.5, 1.0, 2.0, 4.0, 10.0])) == [-8, -4, 0, 4, 8, 8]


def test_the_zone_bed_is_recoloured_per_result_and_the_track_meshes_are_never_rebuilt():
    """Zones change colours only: viser's page fails when a skinned mesh is removed and another added."""
    pytest.importorskip("viser")
    from vti.explorer.scene import TrackScene
    from vti.explorer.scene_geometry import to_instance_colors

    result, prepared = _prepared(SPOT_AND_TRANSITION)
    with running_server() as server:
        scene = TrackScene(server, result.scenario)
        meshes = dict(scene.track_handles)
        assert not scene.zone_bed.visible and not scene.track_legend.visible
        scene.set_result(prepared)
        assert scene.track_handles == meshes  # the same skinned meshes, nothing sent again
        expected = to_instance_colors(np.array([tint_color(level) for level in prepared.tint_levels]))
        np.testing.assert_array_equal(scene.zone_bed.batched_colors, expected)
        assert scene.zone_bed.visible and scene.track_legend.visible
        scene.set_result(_prepared(ControlValues())[1])  # back to a uniform track
        assert not scene.zone_bed.visible and not scene.track_legend.visible
        state = scene.frame_state(prepared, 0, EXAG)
        scene.apply(state)  # the bed lies on the drawn ground, under the subgrade layer
        assert np.allclose(scene.zone_bed.batched_positions[:, 2], scene.zone_bed.batched_positions[0, 2])
        assert abs(scene.zone_bed.batched_positions[0, 2] - state.ground_z) < 0.1


def test_the_void_under_a_hanging_sleeper_is_drawn_exag_times_its_open_gap_and_hidden_once_shut():
    pytest.importorskip("viser")
    from vti.explorer.scene import TrackScene

    result, prepared = _prepared(HANGING, n_t=3)
    j = prepared.hanging.indices[0]
    assert abs(result.x_sleepers_m[j] - 45.0) <= 0.3
    result.sleeper_m[0, j], result.ballast_m[0, j] = -0.7e-3, -0.6e-3  # hangs: 0.9 mm of the 1 mm gap open
    result.sleeper_m[1, j], result.ballast_m[1, j] = -1.9e-3, -0.8e-3  # rests on its ballast: 0.1 mm into it
    prepared = PreparedResult.build(result, "Hertz", rail_mesh(90.0))
    with running_server() as server:
        scene = TrackScene(server, result.scenario)
        scene.set_result(prepared)
        assert scene.void_marker.color == VOID_COLOR and scene.track_legend.visible
        assert scene.void_marker.position[0] == pytest.approx(result.x_sleepers_m[j])
        open_state, shut_state = scene.frame_state(prepared, 0, EXAG), scene.frame_state(prepared, 1, EXAG)
        top, bottom = open_state.void_bones
        assert top - bottom == pytest.approx(EXAG * 0.9e-3, abs=BONE_STEP_M)
        assert top == open_state.track_bones["ballast"][j]  # the void's top is the drawn sleeper's bottom
        scene.apply(open_state)
        sent = [scene.void_marker.bones[k].position[2] for k in range(2)]
        assert sent[0] - sent[1] == pytest.approx(EXAG * 0.9e-3, abs=BONE_STEP_M) and scene.void_marker.visible
        top, bottom = shut_state.void_bones
        assert top == bottom
        scene.apply(shut_state)
        assert not scene.void_marker.visible
        # the ballast layers are drawn tall enough to hold the whole gap: the void never reaches the block
        assert track_layout(EXAG, prepared.compressions).ballast_gap_m >= MIN_GAP_M + EXAG * 1.15e-3

"""A long pass plays its first part while the solver is still on the rest (explorer/preview.py)."""

import dataclasses

import numpy as np
from servers import solved_app, wait_for

from vti.explorer.preview import PREVIEW_SHARE, FirstPart, previews
from vti.model import ParameterError, preset, simulate


def _spy_on_results(app) -> list:
    """Every (prepared, keep_time, partial) handed to the playback from now on, in order."""
    shown, set_result = [], app.playback.set_result

    def spy(prepared, keep_time=False, partial=False):
        shown.append((prepared, keep_time, partial))
        set_result(prepared, keep_time=keep_time, partial=partial)

    app.playback.set_result = spy
    return shown


def test_the_first_part_is_shown_once_when_the_rows_cover_its_share():
    shown = []
    first_part = FirstPart(shown.append)
    runs = [simulate(preset("paper", {"run.travel_m": 4.0}), progress_reports=10, rows_so_far=first_part)]
    runs.append(simulate(preset("paper", {"run.travel_m": 4.0}), progress_reports=10, rows_so_far=first_part))
    assert len(shown) == 1 and first_part.shown  # a run redone from its start is not shown twice
    duration = runs[0].t_s[-1]
    assert PREVIEW_SHARE * duration <= shown[0].t_s[-1] < (PREVIEW_SHARE + 0.15) * duration
    assert not previews(0.05) and previews(0.5)  # the paper's quick pass plays whole; the default's first


def test_a_long_change_plays_its_first_rows_then_the_whole_pass_from_where_it_got_to():
    """After a change the playback shows the rows solved so far once they cover a quarter of the pass
    (waiting at their end for the rest), then the whole pass taken over at the animation's time; the
    first part is the whole pass's own rows; the charts' result is the whole pass."""
    with solved_app(playing=True) as app:
        shown = _spy_on_results(app)
        values = dataclasses.replace(app.solved.values, speed_kmh=40.0)
        app._request_solve(values)
        assert wait_for(lambda: app.solved.values == values and app.runner.wait_idle(0.1))
        (first, kept, partial), (whole, kept_whole, partial_whole) = shown
        assert (kept, partial) == (False, True) and (kept_whole, partial_whole) == (True, False)
        rows = first.result.steps + 1
        assert PREVIEW_SHARE <= first.result.t_s[-1] / whole.result.t_s[-1] < PREVIEW_SHARE + 0.1
        np.testing.assert_array_equal(first.result.contact_force_N, whole.result.contact_force_N[:rows])
        assert whole is app.solved.prepared and first.ghost is whole.ghost is not None
        assert app.playback.prepared is whole and app.solved.previewed


def test_a_change_whose_whole_pass_fails_goes_back_to_the_last_good_result():
    """The first part played, then the rest of the pass failed: the page says so and plays the last
    good result again, not the failed request's first part."""
    with solved_app(playing=True) as app:
        good = app.solved
        simulate_run = app._simulate

        def fail_after_the_first_part(scenario, rows_so_far=None):
            simulate_run(scenario, rows_so_far)
            raise ParameterError("run.speed_kmh = 40 is invalid: a failure made up by this test")

        app._simulate = fail_after_the_first_part
        shown = _spy_on_results(app)
        app._request_solve(dataclasses.replace(good.values, speed_kmh=40.0))
        assert wait_for(lambda: app.runner.last_status.state == "error" and app.runner.wait_idle(0.1))
        assert "made up by this test" in app.gui_state.content
        assert [(p is good.prepared, partial) for p, _, partial in shown] == [(False, True), (True, False)]
        assert app.solved is good and wait_for(lambda: app.playback.prepared is good.prepared)

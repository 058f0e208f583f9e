"""With Model = both, the View tab's "Animate" dropdown swaps the animated result without re-solving."""

import pytest
from servers import solved_app
from servers import wait_for as _wait_for

from vti.explorer.controls import ControlValues


@pytest.fixture(scope="module")
def app():
    with solved_app(initial=ControlValues(preset="paper", model="both", n_harmonics=10), playing=False) as app:
        yield app


def test_animate_dropdown_swaps_the_animated_model_without_resolving(app):
    assert set(app.solved.results) == {"Model 1", "Model 2"}
    assert app.gui_animate.visible
    assert app.playback.prepared.result.scenario.run.model == 1
    generation, results = app.runner.generation, app.solved.results
    app.playback.gui_time.value = 0.0  # (Python-side writes do not move the clock; set it directly)
    with app.playback._lock:
        app.playback._t_anim = 0.3

    app.gui_animate.value = "Model 2"
    assert _wait_for(lambda: app.playback.prepared.result.scenario.run.model == 2), "Model 2 is not animated"
    assert app.playback.prepared.result is results["Model 2"] and app.playback.prepared.label == "Model 2"
    assert app.solved.prepared.result is results["Model 2"]  # downloads and the rail-shape chart follow
    assert app.solved.results is results and app.runner.generation == generation  # no re-solve
    assert app.playback._t_anim == pytest.approx(0.3), "switching models must keep the current time"

    app.gui_animate.value = "Model 1"
    assert _wait_for(lambda: app.playback.prepared.result.scenario.run.model == 1), "Model 1 is not animated back"
    assert app.playback.prepared.result is results["Model 1"]


def test_charts_get_the_compact_panel_layout(app):
    figure = app.gui_force_plot.figure
    # the legend sits below the plot (never over the title), in a small font
    assert figure.layout.legend.orientation == "h" and figure.layout.legend.yanchor == "top"
    assert figure.layout.legend.y < 0 and figure.layout.legend.font.size == 9


def test_the_summary_says_the_papers_k_is_not_converged_once_for_both_models(app):
    line = app.gui_summary_line.content
    assert "Model 1: peak P =" in line and "Model 2: peak P =" in line
    assert line.count("*Accuracy:*") == 1 and "k = 10 below 2l/l_s = 300" in line

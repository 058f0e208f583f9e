"""The chart builders draw the results' own numbers, in the units their axis titles state."""

import numpy as np
import plotly.graph_objects as go
import pytest

from vti import charts
from vti.model import preset, simulate, static_solution
from vti.model.compare import compare_models, compare_results, slow_vs_static
from vti.model.rail_basis import rail_basis

SHORT = {"run.travel_m": 3.0}


@pytest.fixture(scope="module")
def results():
    return compare_models(preset("paper", SHORT)).results


def _trace(fig: go.Figure, name: str):
    matches = [t for t in fig.data if t.name == name]
    assert len(matches) == 1, [t.name for t in fig.data]
    return matches[0]


def test_contact_force_traces_are_in_kN_with_a_zero_line(results):
    fig = charts.contact_force_figure(results, t_cursor_s=0.1)
    assert "[kN]" in fig.layout.yaxis.title.text and "[s]" in fig.layout.xaxis.title.text
    assert len(fig.data) == 8
    for label, r in results.items():
        for w in range(4):
            trace = _trace(fig, f"{label} · w{w + 1}")
            np.testing.assert_allclose(trace.y, r.contact_force_N[:, w] / 1e3)
            np.testing.assert_allclose(trace.x, r.t_s)
    assert _trace(fig, "Model 1 · w1").line.dash == "solid" and _trace(fig, "Model 2 · w1").line.dash == "dash"
    lines = [(s.y0, s.y1) for s in fig.layout.shapes if s.type == "line"]
    assert (0.0, 0.0) in lines  # the contact-loss line
    assert any(s.x0 == 0.1 for s in fig.layout.shapes)  # the time cursor


def test_rail_under_wheels_is_in_mm(results):
    fig = charts.rail_under_wheels_figure(results)
    assert "[mm]" in fig.layout.yaxis.title.text
    np.testing.assert_allclose(_trace(fig, "Model 2 · w3").y, results["Model 2"].rail_under_wheels_m[:, 2] * 1e3)


def test_rail_shape_is_in_mm_along_the_whole_rail(results):
    r = results["Model 1"]
    i = len(r.t_s) // 2
    static = static_solution(r.scenario, r.x_wheels_m[i, 0] - 12.5)
    fig = charts.rail_shape_figure(r, i, static)
    assert "[mm]" in fig.layout.yaxis.title.text and "[m]" in fig.layout.xaxis.title.text
    rail = _trace(fig, "rail (dynamic)")
    assert rail.x[0] == 0.0 and rail.x[-1] == pytest.approx(r.scenario.rail.length_m)
    np.testing.assert_allclose(rail.y, r.rail_deflection(rail.x, i) * 1e3)
    np.testing.assert_allclose(_trace(fig, "rail (static)").y, static.rail_deflection(rail.x) * 1e3)
    assert _trace(fig, "rail (static)").line.dash == "dash"
    wheels = _trace(fig, "wheels")
    np.testing.assert_allclose(wheels.x, r.x_wheels_m[i])
    np.testing.assert_allclose(wheels.y, r.rail_under_wheels_m[i] * 1e3)
    assert "rail (static)" not in [t.name for t in charts.rail_shape_figure(r, i).data]


def test_bogie_rotation_is_in_mrad(results):
    fig = charts.bogie_rotation_figure(results)
    assert "[mrad]" in fig.layout.yaxis.title.text
    np.testing.assert_allclose(_trace(fig, "Model 2").y, results["Model 2"].vehicle[:, 5] * 1e3)


def test_static_vs_slow_has_both_shapes_in_mm_and_the_difference_in_um():
    data = slow_vs_static(preset("paper"), wheel_positions_m=(30.0,), lead_m=0.3)
    fig = charts.static_vs_slow_figure(data)
    assert "[mm]" in fig.layout.yaxis.title.text and "[µm]" in fig.layout.yaxis2.title.text
    np.testing.assert_allclose(_trace(fig, "1 km/h, x_w1 = 30 m").y, data.slow_m[0] * 1e3)
    np.testing.assert_allclose(_trace(fig, "static, x_w1 = 30 m").y, data.static_m[0] * 1e3)
    np.testing.assert_allclose(_trace(fig, "difference, x_w1 = 30 m").y, (data.slow_m[0] - data.static_m[0]) * 1e6)


@pytest.mark.parametrize("n_show", [1, 6, 1000])
def test_basis_functions_are_the_rail_basis(results, n_show):
    rail = results["Model 1"].scenario.rail
    fig = charts.basis_functions_figure(rail, n_show=n_show)
    assert len(fig.data) == min(n_show, rail.n_coords)
    phi = rail_basis(fig.data[0].x, rail.length_m, rail.n_harmonics)
    if n_show >= 4:
        assert [t.name for t in fig.data[:4]] == ["1", "f(x)", "sin(κ_1x)", "cos(κ_1x)"]
        np.testing.assert_allclose(fig.data[3].y, phi[:, 2 + rail.n_harmonics])
    np.testing.assert_allclose(fig.data[0].y, phi[:, 0])


def test_metrics_table_lists_every_output(results):
    metrics = compare_results(results["Model 1"], results["Model 2"])
    fig = charts.metrics_table_figure(metrics)
    table = fig.data[0]
    assert isinstance(table, go.Table)
    assert list(table.cells.values[0]) == list(metrics)
    assert float(table.cells.values[3][0]) == pytest.approx(metrics["theta_b2"]["sg_combined"], rel=1e-2)
    wide = charts.metric_by_case_table_figure({"a": metrics, "b": metrics})
    assert list(wide.data[0].header.values) == ["output", "a", "b"]


def test_summary_markdown_reports_forces_loss_and_cost(results):
    text = charts.summary_markdown(results)
    r = results["Model 2"]
    assert f"| peak contact force w1 [kN] | {results['Model 1'].contact_force_N[:, 0].max() / 1e3:.2f} |" in text
    assert f"{r.contact_force_N[:, 0].min() / 1e3:.2f}" in text
    for words in (
        "contact loss",
        "most downward rail displacement [mm]",
        "max sleeper displacement [mm]",
        "time step dt [ms]",
        "steps",
        "solve time [s]",
    ):
        assert words in text
    for label, run in results.items():
        headline = f"{label}: CONTACT LOSS (P < 0)" if run.contact_loss_intervals() else f"{label}: no contact loss"
        assert headline in text


def test_summary_markdown_states_k_and_each_runs_estimated_error():
    """k and the a-priori error with the time scale it comes from, per run; Model 2 on a flat wheel
    on a rail that resolves the sleeper spacing adds what the rail's k leaves at the flat's edges."""
    runs = {
        "Hertz": simulate(preset("converged", {"run.model": "hertz", "run.travel_m": 2.0})),
        "Model 2": simulate(preset("converged", {"run.model": 2, "run.travel_m": 2.0})),
    }
    text = charts.summary_markdown(runs)
    errors = [r.summary()["estimated_error"] for r in runs.values()]
    assert "| rail harmonics k | 300 | 300 |" in text
    cells = " | ".join(f"{100 * e['relative']:.2g} ({e['time_scale']})" for e in errors)
    assert f"| estimated error (a priori, % of a period) | {cells} |" in text
    edges = f"{100 * errors[1]['rigid_edges']['relative']:.2g}"
    assert f"| Model 2 at the flat's edges, from k [% of P0] | — | {edges} |" in text
    assert (
        "| peak and min force within 0.5 % of P0 of the converged answer | yes (as tested) | yes (as tested) |" in text
    )


def test_a_ghost_is_grey_and_dashed_under_the_runs_and_left_out_after_its_run_ended(results):
    r, first = results["Model 1"], results["Model 2"]
    ghost = ("previous: 30 km/h, Model 2", first)
    fig = charts.contact_force_figure({"Model 1": r}, ghost=ghost)
    assert [t.name for t in fig.data[:4]] == [ghost[0]] * 4 and len(fig.data) == 8  # under the run's lines
    assert sum(t.showlegend is not False for t in fig.data[:4]) == 1  # one legend entry
    np.testing.assert_allclose(fig.data[3].y, first.contact_force_N[:, 3] / 1e3)
    assert fig.data[0].line.dash == "dash" and fig.data[0].line.color == charts.GHOST_LINE["color"]
    i = len(r.t_s) // 2
    shape = charts.rail_shape_figure(r, i, ghost=ghost)
    ghost_trace = _trace(shape, ghost[0])
    j = int(np.searchsorted(first.t_s, r.t_s[i]))
    np.testing.assert_allclose(ghost_trace.y, first.rail_deflection(np.asarray(ghost_trace.x), j) * 1e3)
    shorter = ("previous: a shorter run", simulate(preset("paper", {"run.travel_m": 1.0})))
    assert shorter[1].t_s[-1] < r.t_s[-1]
    late = charts.rail_shape_figure(r, len(r.t_s) - 1, ghost=shorter)
    assert shorter[0] not in [t.name for t in late.data]  # no shape after the ghost's run ended
    assert shorter[0] in [t.name for t in charts.rail_shape_figure(r, 0, ghost=shorter).data]


def test_thinned_histories_keep_every_peak_and_trough():
    """envelope_samples: at most about max_points rows, in time order, the ends and each bucket's
    extremes of every column kept, so the drawn line has the whole history's peaks and troughs."""
    from vti.charts import envelope_samples

    rng = np.random.default_rng(3)
    y = np.cumsum(rng.standard_normal((25303, 4)), axis=0)
    y[12345, 2] = 1e3  # a one-sample impact
    rows = envelope_samples(len(y), y, 2000)
    assert len(rows) <= 2000 + 2 and np.all(np.diff(rows) > 0) and rows[0] == 0 and rows[-1] == len(y) - 1
    assert 12345 in rows
    assert np.array_equal(y[rows].max(axis=0), y.max(axis=0)) and np.array_equal(y[rows].min(axis=0), y.min(axis=0))
    per_bucket = -(-2 * len(y) * 4 // 2000)
    for start in range(0, len(y), per_bucket * 37):  # a sample of buckets: each keeps its own extremes
        bucket = y[start : start + per_bucket]
        kept = y[rows[(rows >= start) & (rows < start + per_bucket)]]
        assert np.array_equal(kept.max(axis=0), bucket.max(axis=0))
        assert np.array_equal(kept.min(axis=0), bucket.min(axis=0))
    assert np.array_equal(envelope_samples(500, y[:500], 2000), np.arange(500))

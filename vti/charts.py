"""Plotly figure builders shared by the explorer and the HTML reports (no viser, no physics).

Every builder takes finished model objects (`Result`, `StaticSolution`, `SlowVsStatic`, `Rail`,
metrics dicts) and returns a `plotly.graph_objects.Figure`; nothing here solves anything.
Runs are passed as ``{label: Result}`` so that one chart can overlay Model 1 and Model 2;
the first run is drawn solid, the next ones dashed, and each wheel keeps one colour everywhere.
A `ghost` is one more run ``(label, Result)``, e.g. the explorer's previous run, drawn faint grey
and dashed under the others with one legend entry (its label says which settings it was).
Units: time in s, forces in kN, displacements in mm (sleeper and Fig. 2 difference in µm),
rotations in mrad; the axis titles say so and the traces hold exactly those numbers.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from vti.model.convergence import ACCURACY_TARGET
from vti.model.rail_basis import rail_basis
from vti.model.result import VEHICLE_DOFS

TEMPLATE = "plotly_white"
WHEEL_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
RUN_DASHES = ("solid", "dash", "dot", "dashdot")
GHOST_LINE = dict(color="#9a9a9a", width=1.2, dash="dash")
GHOST_GROUP = "ghost"  # the legendgroup of a ghost's traces
_HEIGHT = 420


def _layout(fig: go.Figure, title: str, x_title: str, y_title: str, **extra) -> go.Figure:
    fig.update_layout(
        template=TEMPLATE,
        title=title,
        height=extra.pop("height", _HEIGHT),
        margin=extra.pop("margin", dict(l=60, r=20, t=60, b=50)),
        legend=dict(orientation="h", y=-0.18, yanchor="top"),
        **extra,
    )
    fig.update_layout(xaxis_title=x_title, yaxis_title=y_title)
    return fig


CURSOR_NAME = "time cursor"


def _cursor(fig: go.Figure, t_cursor_s) -> None:
    if t_cursor_s is not None:
        set_time_cursor(fig, t_cursor_s)


def set_time_cursor(fig: go.Figure, t_s: float) -> go.Figure:
    """Draw (or move) the vertical time cursor at t_s: one named shape, labelled with the time."""
    shapes = [shape for shape in fig.layout.shapes if shape.name != CURSOR_NAME]
    cursor = go.layout.Shape(
        type="line",
        name=CURSOR_NAME,
        xref="x",
        yref="paper",
        x0=float(t_s),
        x1=float(t_s),
        y0=0.0,
        y1=1.0,
        line=dict(color="#111111", width=1.5, dash="dot"),
        label=dict(text=f"t = {float(t_s):.3f} s", textposition="end", font=dict(size=10)),
    )
    fig.layout.shapes = (*shapes, cursor)
    return fig


def compact_layout(fig: go.Figure) -> go.Figure:
    """A narrow panel's layout: the title on top, the legend below the x axis title (never over the
    title or the traces), tight side margins."""
    n_entries = sum(1 for trace in fig.data if trace.showlegend is not False)
    rows = max(1, -(-n_entries // 4))
    labels_above = any(a.yref == "paper" and (a.y or 0) >= 1 for a in fig.layout.annotations)
    return fig.update_layout(
        title=dict(y=0.98, yanchor="top", font=dict(size=13)),
        legend=dict(orientation="h", x=0.0, xanchor="left", y=-0.2, yanchor="top", font=dict(size=9)),
        margin=dict(l=50, r=10, t=64 if labels_above else 36, b=60 + 18 * rows),
    )


def envelope_samples(n: int, y: np.ndarray, max_points: int | None) -> np.ndarray:
    """Indices of at most about `max_points` samples of the n rows of `y` (n, m) that keep every
    bucket's lowest and highest value of every column, in time order: a line drawn through them has
    the same peaks and troughs as the whole history (all rows when `max_points` is None or ≥ n)."""
    if max_points is None or n <= max_points:
        return np.arange(n)
    y = np.asarray(y).reshape(n, -1)
    per_bucket = max(1, -(-2 * n * y.shape[1] // max_points))
    starts = np.arange(0, n, per_bucket)
    keep = [np.array([0, n - 1])]
    for reduce in (np.minimum, np.maximum):
        for column in y.T:
            extreme = reduce.reduceat(column, starts)
            index = np.flatnonzero(column == np.repeat(extreme, np.diff(np.append(starts, n))))
            bucket = np.searchsorted(starts, index, side="right") - 1
            keep.append(index[np.unique(bucket, return_index=True)[1]])
    return np.unique(np.concatenate(keep))


def _wheel_series(result, history: str, scale: float, max_points: int | None) -> list:
    """(t, `getattr(result, history)[:, w] * scale`) of each wheel, on the rows `envelope_samples` keeps."""
    data = getattr(result, history)
    rows = envelope_samples(len(result.t_s), data, max_points)
    return [(result.t_s[rows], data[rows, w] * scale) for w in range(data.shape[1])]


def _lines_per_wheel(
    fig: go.Figure, results: dict, history: str, scale: float, max_points: int | None = None
) -> go.Figure:
    """One line per wheel per run: `getattr(result, history)[:, w] * scale` against t_s (at most about
    `max_points` samples per run, peaks kept: `envelope_samples`)."""
    for run_index, (label, result) in enumerate(results.items()):
        for w, (x, y) in enumerate(_wheel_series(result, history, scale, max_points)):
            fig.add_trace(
                go.Scatter(
                    x=x,
                    y=y,
                    mode="lines",
                    name=f"{label} · w{w + 1}",
                    legendgroup=label,
                    line=dict(color=WHEEL_COLOURS[w], width=1.4, dash=RUN_DASHES[run_index % len(RUN_DASHES)]),
                )
            )
    return fig


def _ghost_per_wheel(fig: go.Figure, ghost, history: str, scale: float, max_points: int | None = None) -> go.Figure:
    """The ghost run's four wheels, grey and dashed, behind everything else; one legend entry."""
    if ghost is None:
        return fig
    label, result = ghost
    for w, (x, y) in enumerate(_wheel_series(result, history, scale, max_points)):
        fig.add_trace(
            go.Scatter(
                x=x,
                y=y,
                mode="lines",
                name=label,
                legendgroup=GHOST_GROUP,
                showlegend=w == 0,
                hovertext=f"{label} · w{w + 1}",
                opacity=0.8,
                line=GHOST_LINE,
            )
        )
    return fig


def contact_force_figure(results: dict, t_cursor_s=None, ghost=None, max_points: int | None = None) -> go.Figure:
    """Contact force P_i(t) [kN] of wheels 1–4 (compression positive); below the zero line the wheel would lift.

    `ghost` is ``(label, Result)`` drawn faint under the runs, or None. `max_points` thins each run's
    lines to about that many samples, every peak and trough kept (`envelope_samples`).
    """
    fig = _ghost_per_wheel(go.Figure(), ghost, "contact_force_N", 1e-3, max_points)
    fig = _lines_per_wheel(fig, results, "contact_force_N", 1e-3, max_points)
    fig.add_hline(
        y=0.0,
        line=dict(color="black", width=1),
        annotation_text="contact loss below 0",
        annotation_position="bottom right",
    )
    _cursor(fig, t_cursor_s)
    return _layout(fig, "Wheel–rail contact force", "time t [s]", "contact force P [kN]")


def rail_under_wheels_figure(results: dict, t_cursor_s=None, max_points: int | None = None) -> go.Figure:
    """Rail displacement under each wheel y_r(x_wi(t), t) [mm], upward positive (`max_points`: as
    `contact_force_figure`)."""
    fig = _lines_per_wheel(go.Figure(), results, "rail_under_wheels_m", 1e3, max_points)
    _cursor(fig, t_cursor_s)
    return _layout(fig, "Rail displacement under the wheels", "time t [s]", "rail displacement y_r [mm]")


def rail_points(rail, per_metre: float = 20.0) -> np.ndarray:
    """Evaluation points along the whole rail, fine enough for the bending between 0.6 m sleepers."""
    return np.linspace(0.0, rail.length_m, int(rail.length_m * per_metre) + 1)


def rail_shape_figure(result, time_index: int, static=None, others: dict | None = None, ghost=None) -> go.Figure:
    """y_r(x) [mm] along the whole rail at one time sample, with the wheels, the sleepers and, dashed, `static`.

    `static` is a `StaticSolution` (e.g. at the same car-body position), or None. `others` are
    more runs ``{label: Result}`` (e.g. Model 2) drawn at the time sample nearest the same t.
    `ghost` is ``(label, Result)`` drawn faint at the same t, or None; a ghost whose run ended
    before t is left out (its rail has no shape then).
    """
    x = rail_points(result.scenario.rail)
    t_now = float(result.t_s[time_index])
    fig = go.Figure()
    if ghost is not None and ghost[1].t_s[0] <= t_now <= ghost[1].t_s[-1]:
        label, previous = ghost
        j = int(np.clip(np.searchsorted(previous.t_s, t_now), 0, len(previous.t_s) - 1))
        x_ghost = rail_points(previous.scenario.rail)
        fig.add_trace(
            go.Scatter(
                x=x_ghost,
                y=previous.rail_deflection(x_ghost, j) * 1e3,
                mode="lines",
                name=label,
                legendgroup=GHOST_GROUP,
                opacity=0.8,
                line=GHOST_LINE,
            )
        )
    fig.add_trace(
        go.Scatter(
            x=x,
            y=result.rail_deflection(x, time_index) * 1e3,
            mode="lines",
            name="rail (dynamic)",
            line=dict(color="#333333", width=1.6),
        )
    )
    for run_index, (label, other) in enumerate((others or {}).items(), start=1):
        j = int(np.clip(np.searchsorted(other.t_s, t_now), 0, len(other.t_s) - 1))
        fig.add_trace(
            go.Scatter(
                x=x,
                y=other.rail_deflection(x, j) * 1e3,
                mode="lines",
                name=f"rail ({label})",
                line=dict(width=1.4, dash=RUN_DASHES[run_index % len(RUN_DASHES)]),
            )
        )
    if static is not None:
        fig.add_trace(
            go.Scatter(
                x=x,
                y=static.rail_deflection(x) * 1e3,
                mode="lines",
                name="rail (static)",
                line=dict(color="#ff7f0e", width=1.4, dash="dash"),
            )
        )
    if result.sleeper_m.size:
        fig.add_trace(
            go.Scatter(
                x=result.x_sleepers_m,
                y=result.sleeper_m[time_index] * 1e3,
                mode="markers",
                name="sleepers",
                marker=dict(color="#8c564b", size=3),
            )
        )
    fig.add_trace(
        go.Scatter(
            x=result.x_wheels_m[time_index],
            y=result.rail_under_wheels_m[time_index] * 1e3,
            mode="markers",
            name="wheels",
            marker=dict(color=list(WHEEL_COLOURS), size=10, symbol="triangle-up"),
            hovertext=[f"w{w + 1}" for w in range(4)],
        )
    )
    # wheel names above the plot area, alternately high and low, so that the close pairs of a
    # bogie never print over each other or over the curves
    for w, x_w in enumerate(result.x_wheels_m[time_index]):
        fig.add_annotation(
            x=float(x_w),
            y=1.0,
            yref="paper",
            yanchor="bottom",
            text=f"w{w + 1}",
            showarrow=False,
            yshift=2 + 11 * (w % 2),
            font=dict(size=10, color=WHEEL_COLOURS[w]),
        )
    title = f"Rail shape at t = {t_now:.3f} s"
    return _layout(
        fig, title, "position along the rail x [m]", "rail displacement y_r [mm]", margin=dict(l=60, r=20, t=80, b=50)
    )


def bogie_rotation_figure(results: dict, max_points: int | None = None) -> go.Figure:
    """Rotation of bogie 2, θ_b2(t) [mrad], one line per run (the paper's Figure 3; `max_points`: as
    `contact_force_figure`)."""
    column = VEHICLE_DOFS.index("theta_b2")
    fig = go.Figure()
    for run_index, (label, result) in enumerate(results.items()):
        rows = envelope_samples(len(result.t_s), result.vehicle[:, column], max_points)
        fig.add_trace(
            go.Scatter(
                x=result.t_s[rows],
                y=result.vehicle[rows, column] * 1e3,
                mode="lines",
                name=label,
                line=dict(width=1.4, dash=RUN_DASHES[run_index % len(RUN_DASHES)]),
            )
        )
    return _layout(fig, "Rotation of bogie 2 (paper Fig. 3)", "time t [s]", "bogie-2 rotation θ_b2 [mrad]")


def static_vs_slow_figure(slow_vs_static_data) -> go.Figure:
    """Paper Fig. 2: rail shape of the slow pass (solid) and the static one (dashed) [mm]; difference [µm] below."""
    d = slow_vs_static_data
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.68, 0.32], vertical_spacing=0.08)
    speed = d.scenario.run.speed_kmh
    for p, position in enumerate(d.positions_m):
        colour = WHEEL_COLOURS[p % len(WHEEL_COLOURS)]
        tag = f"x_w1 = {position:g} m"
        # the two shapes coincide: the slow one wide and pale, the static one dashed on top of it
        fig.add_trace(
            go.Scatter(
                x=d.x_m,
                y=d.slow_m[p] * 1e3,
                mode="lines",
                name=f"{speed:g} km/h, {tag}",
                legendgroup=tag,
                opacity=0.45,
                line=dict(color=colour, width=5),
            ),
            row=1,
            col=1,
        )
        fig.add_trace(
            go.Scatter(
                x=d.x_m,
                y=d.static_m[p] * 1e3,
                mode="lines",
                name=f"static, {tag}",
                legendgroup=tag,
                line=dict(color=colour, width=1.5, dash="dash"),
            ),
            row=1,
            col=1,
        )
        fig.add_trace(
            go.Scatter(
                x=d.x_m,
                y=(d.slow_m[p] - d.static_m[p]) * 1e6,
                mode="lines",
                name=f"difference, {tag}",
                legendgroup=tag,
                showlegend=False,
                line=dict(color=colour, width=1.2),
            ),
            row=2,
            col=1,
        )
    title = (
        f"Static vs {speed:g} km/h rail deflection (paper Fig. 2): max relative difference "
        f"{100 * d.max_relative_difference:.3g} %"
    )
    fig.update_layout(
        template=TEMPLATE,
        title=title,
        height=560,
        margin=dict(l=60, r=20, t=60, b=50),
        legend=dict(orientation="h", y=-0.14),
    )
    fig.update_yaxes(title_text="rail displacement y_r [mm]", row=1, col=1)
    fig.update_yaxes(title_text="slow − static [µm]", row=2, col=1)
    fig.update_xaxes(title_text="position along the rail x [m]", row=2, col=1)
    return fig


def basis_labels(n_harmonics: int) -> list[str]:
    """Names of the 2 + 2k rail functions in basis order [1, f, sin κ_1x …, cos κ_1x …]."""
    return (
        ["1", "f(x)"]
        + [f"sin(κ_{n}x)" for n in range(1, n_harmonics + 1)]
        + [f"cos(κ_{n}x)" for n in range(1, n_harmonics + 1)]
    )


def basis_functions_figure(rail, n_show: int = 6) -> go.Figure:
    """The first `n_show` global interpolation functions φ_j(x) of `rail` (paper eqs. 8–10), by wavenumber.

    Shown in the order 1, f, sin κ_1x, cos κ_1x, sin κ_2x, … rather than the storage order,
    so that a small `n_show` shows the longest wavelengths.
    """
    k = rail.n_harmonics
    order = [0, 1] + [j for n in range(k) for j in (2 + n, 2 + k + n)]
    order = order[: max(1, min(n_show, len(order)))]
    x = rail_points(rail)
    phi = rail_basis(x, rail.length_m, k)
    labels = basis_labels(k)
    fig = go.Figure([go.Scatter(x=x, y=phi[:, j], mode="lines", name=labels[j]) for j in order])
    return _layout(
        fig,
        f"Rail interpolation functions (first {len(order)} of {2 + 2 * k})",
        "position along the rail x [m]",
        "φ_j(x) [–]",
    )


def _table_figure(header: list[str], columns: list[list[str]], title: str) -> go.Figure:
    fig = go.Figure(
        go.Table(
            header=dict(values=header, fill_color="#e8e8e8", align="left"), cells=dict(values=columns, align="left")
        )
    )
    fig.update_layout(
        template=TEMPLATE, title=title, height=70 + 22 * (len(columns[0]) + 1), margin=dict(l=20, r=20, t=50, b=10)
    )
    return fig


METRIC_LABELS = {
    "sg_magnitude": "S&G magnitude M [–]",
    "sg_phase": "S&G phase P [–]",
    "sg_combined": "S&G combined C [–]",
    "nrms": "normalized RMS difference [–]",
}


def metrics_table_figure(metrics: dict, computed: str = "Model 1", reference: str = "Model 2") -> go.Figure:
    """`{output: {sg_magnitude, sg_phase, sg_combined, nrms}}` of `computed` against `reference` as a table."""
    names = list(metrics)
    columns = [names] + [[f"{metrics[n][c]:.3g}" for n in names] for c in METRIC_LABELS]
    return _table_figure(
        ["output"] + list(METRIC_LABELS.values()),
        columns,
        f"{computed} vs {reference} (reference): Sprague & Geers and nRMS",
    )


def metric_by_case_table_figure(cases: dict, metric: str = "sg_combined") -> go.Figure:
    """One metric of several comparisons side by side: `cases` is {case label: metrics dict}."""
    names = list(next(iter(cases.values())))
    columns = [names] + [[f"{m[n][metric]:.3g}" for n in names] for m in cases.values()]
    return _table_figure(
        ["output"] + list(cases), columns, f"{METRIC_LABELS[metric]} of Model 1 against Model 2, by case"
    )


def summary_rows(results: dict) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the per-run summary table: one column per run, quantities in display units."""
    summaries = {label: r.summary() for label, r in results.items()}
    header = ["quantity"] + list(summaries)

    def row(label: str, value) -> list[str]:
        return [label] + [value(s) for s in summaries.values()]

    rows = []
    for w in range(4):
        rows.append(row(f"peak contact force w{w + 1} [kN]", lambda s: f"{s['contact_force_peak_N'][w] / 1e3:.2f}"))
        rows.append(row(f"min contact force w{w + 1} [kN]", lambda s: f"{s['contact_force_min_N'][w] / 1e3:.2f}"))
    rows += [
        row("static contact force [kN]", lambda s: f"{np.mean(s['static_contact_force_N']) / 1e3:.2f}"),
        row("contact loss time [s]", lambda s: f"{s['contact_loss_time_s'] or 0.0:.4g}"),
        row("contact loss intervals", lambda s: str(len(s["contact_loss_intervals"]))),
        row("most downward rail displacement [mm]", lambda s: f"{s['rail_displacement_min_m'] * 1e3:.3f}"),
        row("max sleeper displacement [mm]", lambda s: f"{s['sleeper_displacement_max_m'] * 1e3:.3f}"),
        row("time step dt [ms]", lambda s: f"{s['dt_s'] * 1e3:.4g}"),
        row(
            "long step away from the flat [ms]",
            lambda s: f"{s['coarse_dt_s'] * 1e3:.4g}" if s.get("coarse_dt_s") else "—",
        ),
        row(
            "step around the flat's passages [ms]",
            lambda s: f"{s['ring_down_dt_s'] * 1e3:.4g}" if s.get("ring_down_dt_s") else "—",
        ),
        row(
            "step over the impacts [ms]",
            lambda s: f"{s['impact_dt_s'] * 1e3:.4g}" if s.get("impact_dt_s") else "—",
        ),
        row(
            "step where the wheel's path turns [ms]",
            lambda s: f"{s['turn_dt_s'] * 1e3:.4g}" if s.get("turn_dt_s") else "—",
        ),
        row("steps", lambda s: str(s["steps"])),
        row("time steps taken", lambda s: str(s.get("time_steps_taken", s["steps"]))),
        row("rail harmonics k", lambda s: str(s["n_harmonics"])),
        row("estimated error (a priori, % of a period)", _a_priori_cell),
    ]
    if any("rigid_edges" in (s.get("estimated_error") or {}) for s in summaries.values()):
        rows.append(row("Model 2 at the flat's edges, from k [% of P0]", _rigid_edges_cell))
    target = f"{100 * ACCURACY_TARGET:.2g} %"
    rows.append(row(f"peak and min force within {target} of P0 of the converged answer", _accuracy_cell))
    rows.append(row("solve time [s]", lambda s: f"{s['wall_time_s']:.3f}"))
    return header, rows


def _a_priori_cell(summary: dict) -> str:
    """The run's a-priori error and the time scale it comes from (model/convergence.py)."""
    error = summary.get("estimated_error") or {}
    return f"{100 * error['relative']:.2g} ({error['time_scale']})" if "time_scale" in error else "—"


def _accuracy_cell(summary: dict) -> str:
    """Whether the run lies where the defaults' accuracy is tested (convergence.accuracy_limits), or why not."""
    error = summary.get("estimated_error") or {}
    if "limits" not in error:
        return "—"
    return "yes (as tested)" if not error["limits"] else "not known: " + "; ".join(error["limits"])


def _rigid_edges_cell(summary: dict) -> str:
    edges = (summary.get("estimated_error") or {}).get("rigid_edges")
    return f"{100 * edges['relative']:.2g}" if edges else "—"


def loss_lines(results: dict, limit: int = 20) -> list[tuple[str, list[str]]]:
    """Per run, a headline and one line per contact-loss interval (wheel, time span, minimum force).

    Model 1's contact spring also works in tension, so every interval of P < 0 is listed
    (docs/model.md: say so in every summary); at most `limit` intervals per run.
    """
    out = []
    for label, result in results.items():
        intervals = result.contact_loss_intervals()
        if not intervals:
            out.append((f"{label}: no contact loss (P ≥ 0 throughout).", []))
            continue
        items = [
            f"w{i['wheel']}: {i['t_start_s']:.4f}–{i['t_end_s']:.4f} s, min {i['min_force_N'] / 1e3:.1f} kN"
            for i in intervals[:limit]
        ]
        if len(intervals) > limit:
            items.append(f"… {len(intervals) - limit} more")
        out.append(
            (
                f"{label}: CONTACT LOSS (P < 0) in {len(intervals)} interval(s), "
                f"{result.contact_loss_time_s():.4g} s in all:",
                items,
            )
        )
    return out


def summary_markdown(results: dict) -> str:
    """Markdown summary of each run: contact forces per wheel, contact loss, rail and sleeper extremes, cost."""
    header, rows = summary_rows(results)
    table = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    table += ["| " + " | ".join(row) + " |" for row in rows]
    bullets = [line for head, items in loss_lines(results) for line in [f"- {head}"] + [f"  - {i}" for i in items]]
    return "\n".join(table + [""] + bullets) + "\n"

"""The plotly figure of contact force against speed (`vti.model.speed_sweep`), drawn as points come in.

A pure builder: it takes the points computed so far and the speeds still to come and draws the peak and
the minimum contact force [kN] against speed [km/h], the static wheel load, where a wheel left the
rail, and which points are not known to be within the accuracy target (ringed; the reason on hover).
The x axis always spans the whole speed range, so a chart that is filling in shows how far it is.
"""

from __future__ import annotations

import plotly.graph_objects as go

from vti.charts import _layout
from vti.model.convergence import ACCURACY_TARGET

PEAK_NAME = "peak contact force"
MIN_NAME = "minimum contact force"
PENDING_NAME = "still to compute"
LOSS_NAME = "a wheel left the rail"
UNCERTAIN_NAME = f"not known within {100 * ACCURACY_TARGET:.2g} % of the static load"
TITLE = "Contact force against speed"


def speed_sweep_figure(
    points: list, speeds_kmh, subtitle: str = "", static_contact_force_N: float | None = None
) -> go.Figure:
    """Peak and minimum contact force over all wheels and the run, per speed, from `SpeedPoint`s.

    `speeds_kmh`: every speed of the sweep (those without a point are drawn as "still to compute" on the
    static load's line); `subtitle`: what was computed (model, travel, how many speeds).
    """
    points = sorted(points, key=lambda p: p.speed_kmh)
    done = {p.speed_kmh for p in points}
    speeds = [float(v) for v in speeds_kmh]
    static = static_contact_force_N
    if static is None and points:
        static = points[0].static_contact_force_N
    fig = go.Figure()
    x = [p.speed_kmh for p in points]
    fig.add_trace(
        go.Scatter(
            x=x,
            y=[p.contact_force_peak_N / 1e3 for p in points],
            mode="lines+markers",
            name=PEAK_NAME,
            line=dict(color="#d62728", width=2),
            marker=dict(size=7),
            customdata=[p.wheel_of_peak for p in points],
            hovertemplate="V = %{x:g} km/h<br>peak P = %{y:.1f} kN (wheel %{customdata})<extra></extra>",
        )
    )
    fig.add_trace(
        go.Scatter(
            x=x,
            y=[p.contact_force_min_N / 1e3 for p in points],
            mode="lines+markers",
            name=MIN_NAME,
            line=dict(color="#1f77b4", width=2),
            marker=dict(size=7),
            hovertemplate="V = %{x:g} km/h<br>min P = %{y:.1f} kN<extra></extra>",
        )
    )
    lost = [p for p in points if p.contact_loss]
    fig.add_trace(
        go.Scatter(
            x=[p.speed_kmh for p in lost],
            y=[p.contact_force_min_N / 1e3 for p in lost],
            mode="markers",
            name=LOSS_NAME,
            marker=dict(symbol="x-thin", size=13, line=dict(width=3, color="#ff7f0e"), color="#ff7f0e"),
            hovertemplate="V = %{x:g} km/h: loss of contact<extra></extra>",
        )
    )
    uncertain = [p for p in points if p.accuracy_limits]
    fig.add_trace(
        go.Scatter(
            x=[p.speed_kmh for p in uncertain for _ in (0, 1)],
            y=[f / 1e3 for p in uncertain for f in (p.contact_force_peak_N, p.contact_force_min_N)],
            mode="markers",
            name=UNCERTAIN_NAME,
            marker=dict(symbol="circle-open", size=15, line=dict(width=1.5, color="#555555"), color="#555555"),
            customdata=["; ".join(p.accuracy_limits) for p in uncertain for _ in (0, 1)],
            hovertemplate="V = %{x:g} km/h: %{customdata}<extra></extra>",
        )
    )
    pending = [v for v in speeds if v not in done]
    fig.add_trace(
        go.Scatter(
            x=pending,
            y=[(static or 0.0) / 1e3] * len(pending),
            mode="markers",
            name=PENDING_NAME,
            marker=dict(symbol="circle-open", size=7, color="#9a9a9a"),
            hovertemplate="V = %{x:g} km/h: not computed yet<extra></extra>",
        )
    )
    if static is not None:
        fig.add_hline(
            y=static / 1e3,
            line=dict(color="#555555", width=1, dash="dash"),
            annotation_text=f"static load {static / 1e3:.1f} kN",
            annotation_position="top right",
            annotation_font_size=10,
        )
    fig.add_hline(y=0.0, line=dict(color="black", width=1))
    if subtitle:  # below the title, above the plot: what was computed
        fig.add_annotation(
            text=subtitle,
            xref="paper",
            yref="paper",
            x=0.0,
            y=1.02,
            xanchor="left",
            yanchor="bottom",
            align="left",
            showarrow=False,
            font=dict(size=10, color="#444444"),
        )
    fig = _layout(fig, TITLE, "speed V [km/h]", "contact force P [kN]")
    top = max(speeds) if speeds else 200.0
    fig.update_xaxes(range=[0.0, top * 1.03])
    return fig

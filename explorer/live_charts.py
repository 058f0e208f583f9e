"""uPlot data for the chart that follows the animation, and the one-line status summary.

Why uPlot: plotly rebuilds and resends the whole figure on each update (14 ms, 22 kB), which
drops the browser to a few fps at 30 Hz. The uPlot chart is sent
decimated (peak-preserving, ~250 points, float32) and its cursor moved 2.5 times a second; its "now" marker is
a vertical line made of two extra samples at t_now.
"""

from __future__ import annotations

import numpy as np

from vti.model.convergence import accuracy_limits, accuracy_sentence

WHEEL_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")


def decimation_indices(values: np.ndarray, n_points: int = 600) -> np.ndarray:
    """Sample indices that keep each bucket's largest deviation from the median (peaks survive)."""
    n = len(values)
    if n <= n_points:
        return np.arange(n)
    deviation = np.abs(values - np.median(values, axis=0)).max(axis=1) if values.ndim == 2 else np.abs(values)
    edges = np.linspace(0, n, n_points + 1).astype(int)
    picks = [a + int(np.argmax(deviation[a:b])) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    return np.unique(np.concatenate([[0], picks, [n - 1]]))


class ForceTrace:
    """Decimated contact-force history (kN) of one result, and its uPlot data with a "now" line."""

    def __init__(self, t_s: np.ndarray, contact_force_N: np.ndarray, n_points: int = 250):
        idx = decimation_indices(np.asarray(contact_force_N), n_points)
        self.t = np.asarray(t_s, dtype=float)[idx]
        self.force_kN = np.asarray(contact_force_N, dtype=float)[idx] / 1e3
        lo, hi = float(self.force_kN.min()), float(self.force_kN.max())
        pad = 0.05 * max(hi - lo, 1.0)
        self.y_range = (min(lo - pad, 0.0), hi + pad)

    def data(self, t_now_s: float) -> tuple[np.ndarray, ...]:
        """(t, P1..P4, now): the four traces plus a vertical line at t_now spanning the y range."""
        j = int(np.searchsorted(self.t, t_now_s))
        t = np.insert(self.t, [j, j], [t_now_s, t_now_s])
        forces = [
            np.insert(self.force_kN[:, w], [j, j], [np.interp(t_now_s, self.t, self.force_kN[:, w])] * 2)
            for w in range(4)
        ]
        # uPlot's autoscale breaks on NaN, so the "now" line is drawn with a fixed y range: the
        # series sits far below the visible range except for the two samples at t_now.
        now = np.full(len(t), self.y_range[0] - 1e6)
        now[j], now[j + 1] = self.y_range
        # float32: the chart is resent whole at each cursor move, and half the bytes is a lighter stream
        return tuple(np.asarray(a, np.float32) for a in (t, *forces, now))

    def scales(self) -> dict:
        import viser.uplot as uplot

        return {"x": uplot.Scale(time=False), "y": uplot.Scale(auto=False, range=self.y_range)}


def add_force_uplot(gui, trace: ForceTrace | None = None, t_now_s: float = 0.0):
    """The contact-force uPlot that follows the animation, created with its scales: changing a
    uPlot's scales later leaves it blank in the browser (viser 1.1.1), so a new result gets a new plot."""
    import viser.uplot as uplot

    if trace is None:
        data, scales = tuple(np.zeros(2) for _ in range(6)), {"x": uplot.Scale(time=False)}
    else:
        data, scales = trace.data(t_now_s), trace.scales()
    return gui.add_uplot(data, uplot_series(), scales=scales, aspect=2.4, title="Contact force P [kN] — now")


def uplot_series():
    """Series definitions matching `ForceTrace.data`."""
    import viser.uplot as uplot

    return (
        uplot.Series(label="t [s]"),
        *(uplot.Series(label=f"P{w + 1} [kN]", stroke=WHEEL_COLORS[w], width=1.5) for w in range(4)),
        uplot.Series(label="now", stroke="#111111", width=2),
    )


def status_line(label_results: dict) -> str:
    """The line the user (and the browser test) reads after each solve: peak/min force per model, and
    how far from the converged answer they may be (one sentence for the models that share it)."""
    parts, labels_of = [], {}
    for label, result in label_results.items():
        p = np.asarray(result.contact_force_N)
        loss = " · LOSS OF CONTACT (the wheel leaves the rail)" if result.contact_loss.any() else ""
        parts.append(f"{label}: peak P = {p.max() / 1e3:.1f} kN, min P = {p.min() / 1e3:.1f} kN{loss}")
        labels_of.setdefault(accuracy_sentence(accuracy_limits(result.scenario)), []).append(label)
    for sentence, labels in labels_of.items():
        who = "" if len(labels_of) == 1 else f" ({', '.join(labels)})"
        parts.append(f"*Accuracy{who}:* {sentence}.")
    return "  \n".join(parts)


def now_markdown(result, i: int) -> str:
    """The numbers at the current frame: time, car position, contact forces."""
    i = int(np.clip(i, 0, len(result.t_s) - 1))
    p = result.contact_force_N[i] / 1e3
    forces = " · ".join(f"P{w + 1} = {p[w]:.1f}" for w in range(4))
    return (
        f"t = {result.t_s[i]:.3f} s · x₁ = {result.x_wheels_m[i, 0]:.2f} m  \n"
        f"{forces} kN · y_r(w1) = {1e3 * result.rail_under_wheels_m[i, 0]:+.3f} mm"
    )

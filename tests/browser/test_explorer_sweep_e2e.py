"""End to end in headless Chromium: the Sweep tab's chart of contact force against speed fills in point by
point after the solve and finally covers 5–200 km/h.

The sweep's runs pass through a gate the test opens a few points at a time, so "progressively" is seen
as states of the chart (1 point, then 5, then all), not as timings.
"""

from __future__ import annotations

import threading

import pytest
from servers import loopback_server

from vti.model.speed_sweep import SPEEDS_KMH, run_speed_point

pytestmark = pytest.mark.browser

WAIT_MS = 120_000  # an upper bound on each wait, not a speed check (software WebGL on 2 shared cores)

# the sweep chart's traces in the page, read from plotly's own graph div
SWEEP_TRACES = """() => {
  for (const gd of document.querySelectorAll('.js-plotly-plot')) {
    if (!(gd.layout?.title?.text ?? '').startsWith('Contact force against speed')) continue;
    const title = (gd.layout.annotations ?? []).map(a => a.text).join(' ');  // what was computed
    const traces = {};
    for (const t of gd.data) traces[t.name] = {x: Array.from(t.x ?? []), y: Array.from(t.y ?? [])};
    return {title, traces};
  }
  return null;
}"""


class PointGate:
    """Lets the sweep run only as many points as the test has allowed (a cancel still gets through)."""

    def __init__(self):
        self.allowed, self.started = 0, 0
        self.cond = threading.Condition()

    def allow(self, n: int) -> None:
        with self.cond:
            self.allowed += n
            self.cond.notify_all()

    def __call__(self, scenario, speed_kmh, travel_m, progress):
        with self.cond:
            while not self.cond.wait_for(lambda: self.started < self.allowed, timeout=0.1):
                progress(0, 1)  # raises when the sweep is superseded
            self.started += 1
        return run_speed_point(scenario, speed_kmh, travel_m, progress)


@pytest.fixture(scope="module")
def gated_explorer():
    pytest.importorskip("viser")
    from vti.explorer.app import build_app

    gate = PointGate()
    server = loopback_server()
    app = build_app(server, playing=False, sweep_options={"compute": gate})
    assert app.runner.wait_idle(120), "the default scenario did not solve"
    yield app, gate, f"http://127.0.0.1:{server.get_port()}"
    gate.allow(1000)
    app.stop()
    server.stop()


def _wait_for_points(page, n: int):
    """Wait until the page's sweep chart shows exactly `n` points; return its traces."""
    page.wait_for_function(
        f"() => {{ const s = ({SWEEP_TRACES})(); return s && s.traces['peak contact force'].x.length === {n}; }}",
        timeout=WAIT_MS,
    )
    return page.evaluate(SWEEP_TRACES)


def test_the_sweep_chart_fills_in_point_by_point_and_covers_the_speed_range(gated_explorer, browser, artifacts):
    app, gate, url = gated_explorer
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.set_default_timeout(WAIT_MS)
    page.goto(url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting...')", timeout=WAIT_MS)
    page.wait_for_function("() => /Solved in [\\d.]+ s/.test(document.body.innerText)", timeout=WAIT_MS)
    page.get_by_role("tab", name="Sweep").click()
    speeds = [float(v) for v in SPEEDS_KMH]

    before = _wait_for_points(page, 0)  # the solve is shown; the sweep waits at its first point
    assert before["traces"]["still to compute"]["x"] == speeds

    gate.allow(1)
    one = _wait_for_points(page, 1)
    assert one["traces"]["peak contact force"]["x"] == [5.0]
    assert one["traces"]["still to compute"]["x"] == speeds[1:]
    assert "1 of 21 speeds so far" in one["title"]

    gate.allow(4)
    five = _wait_for_points(page, 5)
    assert five["traces"]["peak contact force"]["x"] == speeds[:5]
    assert len(five["traces"]["still to compute"]["x"]) == 16
    page.screenshot(path=str(artifacts / "explorer_sweep_filling.png"))

    gate.allow(1000)
    page.wait_for_function(
        f"() => {{ const s = ({SWEEP_TRACES})(); return s && s.title.includes('21 of 21 speeds') "
        "&& !s.title.includes('so far'); }",
        timeout=WAIT_MS,
    )
    final = page.evaluate(SWEEP_TRACES)
    peak, low = final["traces"]["peak contact force"], final["traces"]["minimum contact force"]
    assert peak["x"] == speeds and low["x"] == speeds and final["traces"]["still to compute"]["x"] == []
    assert "4 m of travel" in final["title"] and "Hertz" in final["title"]
    # the page draws what the model computed: the server's points, in kN
    view = app.sweep_panel.sweep.last_view
    assert view.state == "done" and len(view.points) == 21
    assert peak["y"] == pytest.approx([p.contact_force_peak_N / 1e3 for p in view.points])
    # the physics a lecturer shows: the flat hits harder than the static load at every speed, the wheel
    # unloads below it, and at the top speed the impact is far above the walking-pace one
    static_kN = app.solved.results["Hertz"].static_contact_force_N.max() / 1e3
    assert all(p > static_kN > q >= 0 for p, q in zip(peak["y"], low["y"]))
    assert peak["y"][-1] > 2 * peak["y"][0]
    lost = final["traces"]["a wheel left the rail"]["x"]
    assert lost == [p.speed_kmh for p in view.points if p.contact_loss]
    page.locator(".js-plotly-plot").filter(has_text="Contact force against speed").screenshot(
        path=str(artifacts / "explorer_sweep_chart.png")
    )
    page.close()

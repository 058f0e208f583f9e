"""In real headless Chromium: a slider change leaves the previous run as a labelled ghost in the charts
and as a faint rail in the 3D scene."""

from __future__ import annotations

import pytest
from test_explorer_e2e import WAIT_MS, type_into_slider

pytestmark = pytest.mark.browser

# The names of every trace of every plotly chart the page holds (plotly keeps them on its div).
PLOT_TRACE_NAMES = "() => [...document.querySelectorAll('.js-plotly-plot')].map(d => (d.data || []).map(t => t.name))"
GHOST = "previous: 36 km/h, 1 mm flat, Hertz"
# The 3D ghost rail as the page holds it: shown or not, and its lowest bone (its drawn dip) [m]
READ_GHOST_RAIL = """() => {
  const node = window.__viserMutable.nodeRefFromName['/track/ghost_rail'];
  let skinned = null;
  node.traverse((o) => { if (o.isSkinnedMesh) skinned = o; });
  return [node.visible, Math.min(...skinned.skeleton.bones.map((b) => b.position.z))];
}"""


def test_a_slider_change_leaves_the_previous_run_as_a_ghost_in_the_charts(explorer, browser, artifacts):
    app, url = explorer
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.set_default_timeout(WAIT_MS)
    page.goto(url)
    page.wait_for_function("() => /Solved in [\\d.]+ s/.test(document.body.innerText)", timeout=WAIT_MS)
    page.get_by_role("tab", name="Charts").click()
    page.wait_for_function(f"() => ({PLOT_TRACE_NAMES})().filter(n => n.length > 0).length >= 3", timeout=WAIT_MS)
    assert not any(GHOST in names for names in page.evaluate(PLOT_TRACE_NAMES)), "a ghost after the first solve"
    assert page.get_by_role("checkbox", name="Show previous run (ghost)").is_checked()

    page.get_by_role("tab", name="Run").click()
    type_into_slider(page, "Speed [km/h]", "60")
    page.get_by_role("tab", name="Charts").click()
    # the force chart and the rail-shape chart both carry the 36 km/h run, and its legend entry shows
    page.wait_for_function(
        f"() => ({PLOT_TRACE_NAMES})().filter(names => names.includes({GHOST!r})).length >= 2", timeout=WAIT_MS
    )
    assert app.solved.values.speed_kmh == 60
    page.locator(".legendtext", has_text=GHOST).first.wait_for(timeout=WAIT_MS)
    # paused from here: software WebGL redrawing the playing scene made each chart screenshot take ~6 s
    page.get_by_role("tab", name="View").click()
    page.get_by_role("checkbox", name="Playing").uncheck()
    page.get_by_role("tab", name="Charts").click()
    page.wait_for_timeout(500)
    for title, name in (("Wheel–rail contact force", "force"), ("Rail shape at t", "rail_shape")):
        chart = page.locator(".js-plotly-plot", has_text=title)
        chart.scroll_into_view_if_needed()
        chart.screenshot(path=str(artifacts / f"explorer_ghost_{name}.png"))

    # the 3D scene draws the previous run's rail, dipping where its wheels were at this time
    page.get_by_role("tab", name="View").click()
    page.get_by_role("button", name="Side").click()
    page.wait_for_function(f"() => ({READ_GHOST_RAIL})()[0] && ({READ_GHOST_RAIL})()[1] < -0.01", timeout=WAIT_MS)
    page.wait_for_timeout(1500)
    page.locator("canvas").first.screenshot(path=str(artifacts / "explorer_ghost_scene.png"))
    page.get_by_role("tab", name="Charts").click()

    page.get_by_role("checkbox", name="Show previous run (ghost)").uncheck()
    page.wait_for_function(f"() => !({PLOT_TRACE_NAMES})().some(names => names.includes({GHOST!r}))", timeout=WAIT_MS)
    assert app.gui_ghost.value is False
    page.wait_for_function(f"() => !({READ_GHOST_RAIL})()[0]", timeout=WAIT_MS)
    page.close()

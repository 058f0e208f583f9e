"""End to end in headless Chromium: the Track folder's soft spot changes what reaches the ground (the Ground
chart's levels, read from the page), and a hanging sleeper's void is drawn in the page's 3D scene at the
exaggeration, open while the sleeper hangs and shut while a wheel presses it onto its ballast.

Everything is read back from what the page holds (plotly's graph data, the three.js skeleton behind
`window.__viserMutable`), and every wait is for a condition, bounded by WAIT_MS (not a speed check).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from servers import loopback_server
from test_explorer_e2e import type_into_slider

from vti.model import ground

pytestmark = pytest.mark.browser

WAIT_MS = 180_000  # software WebGL and solves on 2 shared cores: an upper bound, not a speed check

# the Ground chart's traces as plotly drew them (`_fullData`: `data` may still hold base64-packed arrays)
GROUND_LEVELS = """() => {
  for (const gd of document.querySelectorAll('.js-plotly-plot')) {
    if ((gd.layout?.title?.text ?? '').startsWith('Force density into the ground') && gd._fullData)
      return gd._fullData.map((t) => ({name: t.name, x: Array.from(t.x ?? []), y: Array.from(t.y ?? [])}));
  }
  return null;
}"""

# the drawn void under the hanging sleeper: shown or not, its x, and its height (bone 0 follows the
# sleeper's bottom, bone 1 the ballast top under it)
DRAWN_VOID = """() => {
  const node = window.__viserMutable?.nodeRefFromName?.['/track/hanging_void'];
  if (!node) return null;
  let skinned = null;
  node.traverse((o) => { if (o.isSkinnedMesh) skinned = o; });
  if (!skinned) return null;
  const b = skinned.skeleton.bones;
  return {visible: node.visible, x: node.position.x, height: b[0].position.z - b[1].position.z};
}"""

SHOWN = "(n) => window.__viserMutable?.nodeRefFromName?.[n]?.visible === true"


@pytest.fixture(scope="module")
def paused_explorer():
    pytest.importorskip("viser")
    from vti.explorer.app import build_app

    _compile_track_kernels()
    server = loopback_server()
    app = build_app(server, playing=False)
    assert app.runner.wait_idle(WAIT_MS / 1000), "the default scenario did not solve"
    yield app, f"http://127.0.0.1:{server.get_port()}"
    app.stop()
    server.stop()


def _compile_track_kernels() -> None:
    """In a fresh clone a soft spot's and a hanging sleeper's runs first compile their own kernel
    specializations (about a minute on 2 idle cores, far longer beside a rendering browser): done here,
    before any wait, so that the waits bound the page and the solve alone."""
    from dataclasses import replace

    from vti.explorer.controls import ControlValues, scenarios_from_controls
    from vti.model import simulate

    for track in ({"soft_spot_x_m": 45.0}, {"hanging_sleeper_x_m": 45.0}):
        for scenario in scenarios_from_controls(replace(ControlValues(), **track)).values():
            simulate(scenario.with_overrides({"run.travel_m": 0.5}))


def _open(browser, url):
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.set_default_timeout(WAIT_MS)
    page.goto(url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting...')", timeout=WAIT_MS)
    page.wait_for_function("() => /Solved in [\\d.]+ s/.test(document.body.innerText)", timeout=WAIT_MS)
    page.wait_for_function(
        "n => window.__viserMutable?.nodeRefFromName?.[n] != null", arg="/track/ballast", timeout=WAIT_MS
    )
    toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    if toast.count():
        toast.locator("button").first.click()
    return page


def _wait_for_solve(app, condition) -> None:
    """Until the published result satisfies `condition(values)` and nothing more is being solved. On a
    timeout the message holds every thread's stack, to tell a slow solve from a stuck one."""
    import sys
    import threading
    import time
    import traceback

    deadline = time.monotonic() + WAIT_MS / 1000
    while time.monotonic() < deadline:
        solved = app.solved
        if solved is not None and condition(solved.values) and app.runner.wait_idle(0.1):
            return
        time.sleep(0.1)
    names = {t.ident: t.name for t in threading.enumerate()}
    stacks = "".join(
        f"\n--- {names.get(ident, ident)}\n" + "".join(traceback.format_stack(frame)[-8:])
        for ident, frame in sys._current_frames().items()
    )
    solved = app.solved
    raise AssertionError(
        f"the change was not solved within {WAIT_MS / 1000:g} s; the page says: {app.gui_state.content!r}; "
        f"published: {solved is not None and condition(solved.values)}, last status: {app.runner.last_status}" + stacks
    )


def test_a_soft_spot_added_in_the_page_changes_the_ground_chart_and_tints_its_ballast(
    paused_explorer, browser, artifacts
):
    app, url = paused_explorer
    page = _open(browser, url)
    page.get_by_role("tab", name="Ground").click()
    page.wait_for_function(f"() => ({GROUND_LEVELS})()?.[0]?.y.length > 10", timeout=WAIT_MS)
    before = page.evaluate(GROUND_LEVELS)
    assert [t["name"] for t in before] == ["ballasted"]
    assert not page.evaluate(SHOWN, "/track/zone_bed")

    page.get_by_role("tab", name="Run").click()
    type_into_slider(page, "Soft spot at [m]", "45")  # under the mid-track sleeper the chart reports
    _wait_for_solve(app, lambda v: v.soft_spot_x_m == 45.0)
    page.get_by_role("tab", name="Ground").click()
    page.wait_for_function(
        f"before => JSON.stringify(({GROUND_LEVELS})()?.[0]?.y) !== before",
        arg=json.dumps(before[0]["y"]),
        timeout=WAIT_MS,
    )
    after = page.evaluate(GROUND_LEVELS)
    assert after[0]["x"] == before[0]["x"]  # the same bands
    change = np.asarray(after[0]["y"]) - np.asarray(before[0]["y"])
    assert np.max(np.abs(change)) > 1.0, f"a 6 m soft spot under the receiver barely changed the levels: {change}"
    # the page draws the server's levels for the soft-spot run
    expected = ground.force_density_levels(next(iter(app.solved.results.values()))).level_dB
    np.testing.assert_allclose(after[0]["y"], expected, atol=1e-6)
    # and the bed under the soft spot's ballast is tinted in the 3D scene, with the track legend shown
    page.wait_for_function(SHOWN, arg="/track/zone_bed", timeout=WAIT_MS)
    page.wait_for_function(SHOWN, arg="/labels/track_legend", timeout=WAIT_MS)
    page.screenshot(path=str(artifacts / "explorer_soft_spot_ground.png"))
    page.close()


def test_a_hanging_sleeper_set_in_the_page_shows_its_void_open_and_then_shut_under_a_wheel(
    paused_explorer, browser, artifacts
):
    from vti.explorer.cameras import set_camera
    from vti.explorer.track_marks import void_m

    app, url = paused_explorer
    page = _open(browser, url)
    page.get_by_role("tab", name="Run").click()
    type_into_slider(page, "Soft spot at [m]", "0")
    type_into_slider(page, "Hanging gap [mm]", "1")
    type_into_slider(page, "Hanging sleeper at [m]", "45")
    _wait_for_solve(app, lambda v: v.hanging_sleeper_x_m == 45.0 and v.soft_spot_x_m == 0 and v.hanging_gap_mm == 1)

    prepared = app.playback.prepared
    result, (j,) = prepared.result, prepared.hanging.indices
    void = void_m(result.sleeper_m[:, j], result.ballast_m[:, j], 1e-3)
    assert void.min() == 0.0 < 0.5e-3 < void.max(), "the void should open and close in this pass"
    shown_at = {"open": int(np.argmax(void)), "shut": int(np.flatnonzero(void == 0.0)[0])}
    x = float(result.x_sleepers_m[j])
    for client in app.server.get_clients().values():  # beside the hanging sleeper, a little above the rail
        set_camera(client, (x + 1.5, -6.5, 0.9), (x, 0.0, -0.4))
    app.playback.jump_to(shown_at["open"])
    state = app.scene.frame_state(prepared, shown_at["open"], app.playback.exaggeration)
    expected_m = float(state.void_bones[0] - state.void_bones[1])  # exag × the open gap: tens of centimetres
    assert expected_m == pytest.approx(state.exaggeration * void[shown_at["open"]], abs=0.005) and expected_m > 0.1
    page.wait_for_function(
        f"e => {{ const v = ({DRAWN_VOID})(); return v && v.visible && Math.abs(v.height - e) < 1e-4; }}",
        arg=expected_m,
        timeout=WAIT_MS,
    )
    assert page.evaluate(DRAWN_VOID)["x"] == pytest.approx(x, abs=1e-3)  # under the hanging sleeper
    page.screenshot(path=str(artifacts / "explorer_hanging_void_open.png"))
    app.playback.jump_to(shown_at["shut"])  # a wheel presses the sleeper onto its ballast: the void is gone
    page.wait_for_function(f"() => ({DRAWN_VOID})()?.visible === false", timeout=WAIT_MS)
    page.screenshot(path=str(artifacts / "explorer_hanging_void_shut.png"))
    page.close()

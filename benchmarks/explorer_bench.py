"""Explorer benchmarks (a script, not a test): prints a table of medians.

Measures
1. slider change → new result playing: a control is changed on the server (as a browser
   change would arrive) and the clock stops when the playback thread has drawn the first
   frame of the new result (target <= 1 s on the converged default, debounce included): of its
   first part where the pass is long (explorer/preview.py); the whole pass is solved later (the
   solve row covers preview and whole pass; "whole pass solved" is when it is published);
2. server-side work per animation frame while playing (target <= 5 ms at 30 fps);
3. launch → first frame in the browser: `python -m vti explore` is started as a subprocess and
   headless Chromium waits until the solved scene and its summary are on the page.

Run: python benchmarks/explorer_bench.py [--repeats 5] [--no-browser] [--no-preview]
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))  # browser_setup

from browser_setup import free_port, launch_chromium  # noqa: E402


def open_page(playwright, url: str):
    browser = launch_chromium(playwright)
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    page.goto(url)
    return browser, page


def wait_until(predicate, timeout: float = 30.0, poll: float = 0.002) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if predicate():
            return True
        time.sleep(poll)
    return False


def bench_in_process(repeats: int, with_browser: bool) -> dict:
    import viser

    from vti.explorer.app import build_app

    port = free_port()
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    app = build_app(server)
    assert app.runner.wait_idle(60)
    ctx = browser = None
    if with_browser:
        from playwright.sync_api import sync_playwright

        ctx = sync_playwright().start()
        browser, page = open_page(ctx, f"http://127.0.0.1:{port}")
        page.wait_for_function("() => !document.body.innerText.includes('Connecting...')", timeout=30_000)
    time.sleep(2.0)
    # 2. per-frame work while playing
    app.scene.frame_ms.clear()
    time.sleep(5.0)
    frame_ms = list(app.scene.frame_ms)
    fps = len(frame_ms) / 5.0
    # 1. slider change → first frame of the new result
    change_s, solve_s, whole_s = [], [], []
    for k in range(repeats):
        before = app.playback.prepared
        app.panel.gui_speed.value = 40.0 if k % 2 == 0 else 36.0
        t0 = time.perf_counter()
        assert wait_until(
            lambda: app.playback.prepared is not before and app.scene.frame_ms and app.playback._pending is None,
            timeout=30,
        )
        frames = app.playback.frames_drawn
        assert wait_until(lambda: app.playback.frames_drawn > frames, timeout=5)
        change_s.append(time.perf_counter() - t0)
        app.runner.wait_idle(30)
        whole_s.append(time.perf_counter() - t0)
        solve_s.append(app.runner.last_status.seconds)
        time.sleep(0.5)
    if browser is not None:
        browser.close()
        ctx.stop()
    app.stop()
    server.stop()
    return {"change_s": change_s, "solve_s": solve_s, "whole_s": whole_s, "frame_ms": frame_ms, "fps": fps}


def bench_launch(repeats: int) -> list[float]:
    from playwright.sync_api import sync_playwright

    times = []
    with sync_playwright() as p:
        for _ in range(repeats):
            port = free_port()
            t0 = time.perf_counter()
            proc = subprocess.Popen(
                [sys.executable, "-m", "vti", "explore", "--port", str(port)],
                cwd=ROOT,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env={**os.environ, "PYTHONPATH": str(ROOT)},
            )
            try:

                def port_open():
                    with socket.socket() as s:
                        return s.connect_ex(("127.0.0.1", port)) == 0

                assert wait_until(port_open, timeout=60, poll=0.05)
                browser, page = open_page(p, f"http://127.0.0.1:{port}")
                page.wait_for_function(
                    "n => window.__viserMutable?.nodeRefFromName?.[n] != null", arg="/track/rails", timeout=60_000
                )
                page.wait_for_function(
                    "() => /Hertz: peak P = [\\d.]+ kN/.test(document.body.innerText)", timeout=60_000, polling=20
                )
                times.append(time.perf_counter() - t0)
                browser.close()
            finally:
                proc.terminate()
                proc.wait(timeout=10)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-browser", action="store_true", help="skip Chromium (in-process numbers only)")
    parser.add_argument(
        "--no-preview", action="store_true", help="solve every change whole before playing it (the A/B of preview.py)"
    )
    args = parser.parse_args()
    if args.no_preview:
        from vti.explorer import preview

        preview.PREVIEW_ABOVE_S = float("inf")
    numbers = bench_in_process(args.repeats, not args.no_browser)
    launch = (
        [] if args.no_browser or args.no_preview else bench_launch(max(1, args.repeats // 2))
    )  # a subprocess: previews
    med = statistics.median
    rows = [
        ("slider change → new result playing [s]", med(numbers["change_s"]), "<= 1.0"),
        ("  the solve: preview and whole pass (simulate + prepare) [s]", med(numbers["solve_s"]), ""),
        ("slider change → whole pass solved [s]", med(numbers["whole_s"]), ""),
        ("server work per frame [ms]", med(numbers["frame_ms"]), "<= 5"),
        ("server work per frame, 95th pct [ms]", sorted(numbers["frame_ms"])[int(0.95 * len(numbers["frame_ms"]))], ""),
        ("frames drawn per second", numbers["fps"], "30"),
    ]
    if launch:
        rows.append(("launch → first solved frame in browser [s]", med(launch), ""))
    print(f"\n{'quantity':46s} {'median':>9s}  target")
    print("-" * 66)
    for name, value, target in rows:
        print(f"{name:46s} {value:9.3f}  {target}")
    print(f"\n(repeats: {args.repeats}; CPU cores: {os.cpu_count()}; browser: {not args.no_browser})")


if __name__ == "__main__":
    main()

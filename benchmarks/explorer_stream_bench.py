"""Explorer stream benchmark (a script, not a test): bytes per browser while the animation plays.

Starts the explorer in-process on a free port, opens headless Chromium (SwiftShader WebGL), lets
the default scenario solve and the shaders warm up, then counts the WebSocket bytes the page
receives while playing at 30 fps, and while paused. viser's page opens its WebSocket inside a Web
Worker, which Playwright's `framereceived` does not see, so the page is loaded through a small
byte-counting TCP proxy on localhost (it counts every server → browser byte, framing included). Also reports
frames the server applied, the server's resident memory before and after, and the server-side
frame work. Target: <= 100 kB/s per browser while playing.

With `--ghost`, a second solve (60 km/h) runs first, so the scene also draws the previous run's
rail (the 3D ghost) while it plays.

Run: python benchmarks/explorer_stream_bench.py [--seconds 20] [--ghost]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import platform
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))  # browser_setup

from browser_setup import free_port, launch_chromium  # noqa: E402


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


class CountingProxy:
    """A localhost TCP proxy to `target_port` that counts the bytes sent back to the browser."""

    def __init__(self, target_port: int):
        self.bytes = 0
        self.chunks = 0
        self.port = free_port()
        self._target = target_port
        ready = threading.Event()
        threading.Thread(target=lambda: asyncio.run(self._serve(ready)), daemon=True).start()
        ready.wait(10)

    async def _serve(self, ready: threading.Event) -> None:
        server = await asyncio.start_server(self._client, "127.0.0.1", self.port)
        ready.set()
        async with server:
            await server.serve_forever()

    async def _client(self, reader, writer) -> None:
        up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self._target)

        async def pipe(src, dst, count: bool) -> None:
            try:
                while data := await src.read(65536):
                    if count:
                        self.bytes += len(data)
                        self.chunks += 1
                    dst.write(data)
                    await dst.drain()
            except (ConnectionError, asyncio.CancelledError):
                pass
            finally:
                dst.close()

        await asyncio.gather(pipe(reader, up_writer, False), pipe(up_reader, writer, True))


class RawClient:
    """A WebSocket client that only counts bytes (no rendering): the stream at the server's full rate."""

    def __init__(self, port: int):
        import viser
        from websockets.sync.client import connect

        self.bytes = 0
        self.chunks = 0
        self._ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        try:
            for message in self._ws:
                self.bytes += len(message)
                self.chunks += 1
        except Exception:  # noqa: BLE001 - closed at the end of the run
            pass

    def close(self) -> None:
        self._ws.close()


def measure(app, counter, seconds: float) -> dict:
    b0, m0, f0 = counter.bytes, counter.chunks, app.playback.pump.frames_applied
    s0 = app.playback.pump.frames_submitted
    app.scene.frame_ms.clear()
    t0 = time.perf_counter()
    time.sleep(seconds)
    dt = time.perf_counter() - t0
    return {
        "kB/s": (counter.bytes - b0) / dt / 1e3,
        "reads/s": (counter.chunks - m0) / dt,
        "frames/s": (app.playback.pump.frames_applied - f0) / dt,
        "made/s": (app.playback.pump.frames_submitted - s0) / dt,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--ghost", action="store_true", help="solve a second scenario first: the ghost rail plays too")
    args = parser.parse_args()
    import viser
    from playwright.sync_api import sync_playwright

    from vti.explorer.app import build_app
    from vti.explorer.security import Access

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    # The page reaches the server through the proxy's port, so its Host header names that port, which
    # the same-origin check refuses for a loopback policy; the wildcard policy accepts any Host (the
    # server still listens on 127.0.0.1 only).
    app = build_app(server, access=Access(host="0.0.0.0"))
    assert app.runner.wait_idle(120), "the default scenario did not solve"
    if args.ghost:
        app.panel.gui_speed.value = 60.0
        time.sleep(0.5)
        assert app.runner.wait_idle(120) and app.solved.prepared.ghost is not None, "no second solve"
    counter = CountingProxy(server.get_port())
    with sync_playwright() as p:
        browser = launch_chromium(p)
        page = browser.new_page(viewport={"width": 1000, "height": 700})
        page.goto(f"http://127.0.0.1:{counter.port}")
        page.wait_for_function("() => !document.body.innerText.includes('Connecting...')", timeout=60_000)
        page.wait_for_timeout(8000)  # initial scene, plotly.js and SwiftShader warm-up
        rss_before = rss_mb()
        app.playback.set_playing(True)
        playing = measure(app, counter, args.seconds)
        frame_ms = sorted(app.scene.frame_ms) or [float("nan")]
        apply_ms = sorted(app.scene.apply_ms) or [float("nan")]
        rss_after = rss_mb()
        app.playback.set_playing(False)
        time.sleep(1.0)
        paused = measure(app, counter, min(args.seconds, 5.0))
        browser.close()
    raw = RawClient(server.get_port())
    time.sleep(3.0)  # the initial scene
    app.playback.set_playing(True)
    raw_playing = measure(app, raw, args.seconds)
    raw.close()
    app.stop()
    server.stop()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}; browser: headless Chromium")
    print(f"{'client, state':<34}{'kB/s':>8}{'reads/s':>9}{'frames/s made':>15}{'frames/s sent':>15}")
    rows = (
        ("Chromium page, playing", playing),
        ("Chromium page, paused", paused),
        ("bare WebSocket, playing", raw_playing),
    )
    for name, row in rows:
        print(f"{name:<34}{row['kB/s']:>8.1f}{row['reads/s']:>9.1f}{row['made/s']:>15.1f}{row['frames/s']:>15.1f}")
    print(f"server RSS: {rss_before:.0f} MB before, {rss_after:.0f} MB after {args.seconds:g} s of play")
    print(
        f"server work per frame: compute median {frame_ms[len(frame_ms) // 2]:.1f} ms (playback thread), "
        f"send median {apply_ms[len(apply_ms) // 2]:.1f} ms (viser's event loop)"
    )


if __name__ == "__main__":
    main()

"""Explorer memory benchmark (a script, not a test): the server's resident memory over a long play.

Starts the explorer in a child process (loopback, port 0: the OS picks the port), opens one
headless Chromium page (SwiftShader WebGL) that plays the default scenario with Loop on, and
samples the child's RSS (/proc/PID/statm) every `--sample-s` seconds for `--minutes`. Every
`--solve-every-min` minutes the page types a new speed into the Speed slider (36, 40, 44, 36, …
km/h), so each solve replaces the result, its charts and its skinned frames (result churn).
Prints a table (minutes, RSS MB, solves so far) and the slope in MB per hour of a least-squares
line through the samples after `--warmup-min`. Target (issue 14): flat over an hour of play.

With `--tracemalloc` the child traces Python allocations (it costs memory and time, so RSS is
then not comparable) and the script prints the 15 largest growths between the end of the
warm-up and the end of the run, by source line.

Run: nice -n 10 python benchmarks/explorer_memory_bench.py [--minutes 60] [--sample-s 30]
"""

from __future__ import annotations

import argparse
import os
import platform
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))  # browser_setup

from browser_setup import launch_chromium  # noqa: E402

SPEEDS_KMH = (40, 44, 36)  # cycled by the solves; 36 is the default
WAIT_MS = 180_000


def serve_child(trace: bool) -> None:
    """The child: the explorer on a free loopback port; prints it, then obeys stdin ("snapshot PATH")."""
    if trace:
        import tracemalloc

        tracemalloc.start(10)
    import viser

    from vti.explorer.app import build_app

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = build_app(server)
    print(f"PORT {server.get_port()}", flush=True)
    for line in sys.stdin:
        command, _, argument = line.strip().partition(" ")
        if command == "snapshot" and trace:
            import gc
            import tracemalloc

            gc.collect()
            tracemalloc.take_snapshot().dump(argument)
        elif command == "stats":
            print(f"STATS solves={app.runner.generation} frames={app.playback.frames_drawn}", flush=True)
        if command in ("snapshot", "stats"):
            print("OK", flush=True)
    app.stop()
    server.stop()


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def slope_mb_per_hour(rows: list[tuple[float, float, int]], warmup_min: float) -> float:
    import numpy as np

    kept = [(m, r) for m, r, _ in rows if m >= warmup_min]
    if len(kept) < 2:
        return float("nan")
    minutes, rss = np.array(kept).T
    return float(np.polyfit(minutes / 60.0, rss, 1)[0])


def type_speed(page, value: int) -> None:
    """Type into the Speed slider's number box (label → Flex-root row → input), as a person would."""
    page.get_by_role("tab", name="Run").click()
    row = page.locator("label", has_text="Speed [km/h]").locator("xpath=ancestor::div[contains(@class,'Flex-root')][1]")
    box = row.locator("input:not([type=hidden])")
    box.fill(str(value))
    box.press("Enter")


class Child:
    """The server process; a thread drains its stdout (so a chatty child never blocks on a full pipe)."""

    def __init__(self, trace: bool):
        command = [sys.executable, __file__, "--serve"] + (["--tracemalloc"] if trace else [])
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT)
        self.lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._drain, daemon=True).start()
        while not (line := self.lines.get(timeout=WAIT_MS / 1e3)).startswith("PORT "):
            pass
        self.port = int(line.split()[1])

    def _drain(self) -> None:
        for line in self.process.stdout:
            self.lines.put(line.strip())
        self.lines.put("EOF")

    def ask(self, command: str) -> str:
        self.process.stdin.write(command + "\n")
        self.process.stdin.flush()
        reply = []
        while (line := self.lines.get(timeout=WAIT_MS / 1e3)) not in ("OK", "EOF"):
            reply.append(line)
        return "\n".join(reply)

    def stop(self) -> None:
        self.process.stdin.close()
        try:
            self.process.wait(30)
        except subprocess.TimeoutExpired:
            self.process.kill()


def print_growth(before: str, after: str) -> None:
    import tracemalloc

    first, last = tracemalloc.Snapshot.load(before), tracemalloc.Snapshot.load(after)
    print("largest Python allocation growths (warm-up end → run end):")
    for stat in last.compare_to(first, "lineno")[:15]:
        print(f"  {stat.size_diff / 1e6:+8.2f} MB {stat.count_diff:+8d} blocks  {stat.traceback}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--sample-s", type=float, default=30.0)
    parser.add_argument("--warmup-min", type=float, default=5.0, help="samples before this are left out of the fit")
    parser.add_argument("--solve-every-min", type=float, default=3.0, help="0: never change a slider")
    parser.add_argument("--tracemalloc", action="store_true")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve_child(args.tracemalloc)
        return
    from playwright.sync_api import sync_playwright

    child = Child(args.tracemalloc)
    snapshots = [f"/tmp/vti_memory_{child.process.pid}_{name}.snap" for name in ("warm", "end")]
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}; server pid {child.process.pid}"
    )
    print(f"{'min':>7}{'RSS MB':>9}{'solves':>8}", flush=True)
    rows: list[tuple[float, float, int]] = []
    with sync_playwright() as p:
        browser = launch_chromium(p)
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        page.set_default_timeout(WAIT_MS)
        page.goto(f"http://127.0.0.1:{child.port}")
        page.wait_for_function("() => /Solved in [\\d.]+ s/.test(document.body.innerText)", timeout=WAIT_MS)
        page.get_by_role("tab", name="View").click()
        page.get_by_role("checkbox", name="Loop").check()
        page.get_by_role("checkbox", name="Playing").check()
        start = time.monotonic()
        solves, next_solve, traced_warm = 0, args.solve_every_min * 60.0, False
        while (elapsed := time.monotonic() - start) < args.minutes * 60.0:
            if args.solve_every_min > 0 and elapsed >= next_solve:
                type_speed(page, SPEEDS_KMH[solves % len(SPEEDS_KMH)])
                page.get_by_role("tab", name="View").click()  # back to the playing view
                solves += 1
                next_solve += args.solve_every_min * 60.0
            if args.tracemalloc and not traced_warm and elapsed >= args.warmup_min * 60.0:
                child.ask(f"snapshot {snapshots[0]}")
                traced_warm = True
            rows.append((elapsed / 60.0, rss_mb(child.process.pid), solves))
            print(f"{rows[-1][0]:7.1f}{rows[-1][1]:9.1f}{solves:8d}", flush=True)
            time.sleep(max(0.0, args.sample_s - (time.monotonic() - start - elapsed)))
        rows.append(((time.monotonic() - start) / 60.0, rss_mb(child.process.pid), solves))
        print(f"{rows[-1][0]:7.1f}{rows[-1][1]:9.1f}{solves:8d}")
        print(child.ask("stats"))
        if args.tracemalloc:
            child.ask(f"snapshot {snapshots[1]}")
        browser.close()
    child.stop()
    after_warmup = [r for m, r, _ in rows if m >= args.warmup_min] or [rows[-1][1]]
    print(
        f"RSS: {rows[0][1]:.0f} MB at start, {after_warmup[0]:.0f} MB after the {args.warmup_min:g} min warm-up, "
        f"{rows[-1][1]:.0f} MB at the end ({rows[-1][0]:.1f} min, {solves} solves); "
        f"slope after the warm-up {slope_mb_per_hour(rows, args.warmup_min):+.1f} MB/h"
    )
    if args.tracemalloc and traced_warm:
        print_growth(*snapshots)


if __name__ == "__main__":
    main()

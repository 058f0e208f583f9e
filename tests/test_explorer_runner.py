"""The background solve worker: latest request wins, errors keep the last good result.

The fake solves block on events instead of sleeping, so each test fixes the order of events it
checks, whatever the load on the machine; waits are bounded but generous.
"""

import threading
import time
from types import SimpleNamespace

import pytest
from servers import WAIT_S, wait_for

from vti.explorer import runner as runner_module
from vti.explorer.runner import LatestRunner
from vti.model import ParameterError


class Recorder:
    def __init__(self):
        self.results, self.statuses, self.calls = [], [], []
        self.lock = threading.Lock()

    def on_result(self, request, result):
        with self.lock:
            self.results.append((request, result))

    def on_status(self, status):
        with self.lock:
            self.statuses.append(status)


class GatedSquare:
    """compute(x) = x², which waits for `release` once `gate` is set (so a solve can be held running)."""

    def __init__(self, rec: Recorder, gate: bool = False):
        self.rec, self.release = rec, threading.Event()
        if not gate:
            self.release.set()

    def __call__(self, x):
        self.rec.calls.append(x)
        if x == "bad":
            raise ParameterError("flat.depth_m = 1.0 is invalid: expected 0 <= depth <= wheel radius 0.42 m")
        if x == "crash":
            raise RuntimeError("boom")
        assert self.release.wait(WAIT_S), "the test never released the solve"
        return x * x


def test_a_newer_request_supersedes_a_running_one():
    rec = Recorder()
    compute = GatedSquare(rec, gate=True)
    runner = LatestRunner(compute, rec.on_result, rec.on_status, debounce_s=0.01)
    runner.request(2)
    assert wait_for(lambda: rec.calls == [2]), "the solve of 2 did not start"
    runner.request(3)  # while 2 is still running
    compute.release.set()
    assert runner.wait_idle(WAIT_S)
    assert rec.calls == [2, 3]
    assert rec.results == [(3, 9)]  # the stale result of 2 was never published
    assert [s.state for s in rec.statuses] == ["computing", "superseded", "computing", "solved"]
    assert runner.last_good == 9
    runner.stop()


def test_rapid_requests_are_debounced_into_one_solve():
    rec = Recorder()
    runner = LatestRunner(GatedSquare(rec), rec.on_result, rec.on_status, debounce_s=1.0)
    for x in range(1, 6):  # back to back: all inside one debounce window
        runner.request(x)
    assert runner.wait_idle(WAIT_S)
    assert rec.calls == [5] and rec.results == [(5, 25)]
    runner.stop()


def test_an_error_reports_its_message_and_keeps_the_last_good_result():
    rec = Recorder()
    runner = LatestRunner(
        GatedSquare(rec), rec.on_result, rec.on_status, debounce_s=0.01, expected_errors=(ParameterError,)
    )
    runner.request(4)
    assert runner.wait_idle(WAIT_S) and runner.last_good == 16
    runner.request("bad")
    assert runner.wait_idle(WAIT_S)
    assert runner.last_good == 16 and rec.results == [(4, 16)]
    error = rec.statuses[-1]
    assert error.state == "error" and error.message.startswith("flat.depth_m = 1.0 is invalid")
    runner.stop()


def test_an_unexpected_exception_is_reported_with_its_type_and_the_worker_survives():
    rec = Recorder()
    runner = LatestRunner(GatedSquare(rec), rec.on_result, rec.on_status, debounce_s=0.01)
    runner.request("crash")
    assert runner.wait_idle(WAIT_S)
    assert rec.statuses[-1].state == "error" and rec.statuses[-1].message == "RuntimeError: boom"
    runner.request(5)
    assert runner.wait_idle(WAIT_S) and runner.last_good == 25
    runner.stop()


def test_status_reports_the_time_spent_in_compute_alone(monkeypatch):
    """The reported seconds are the compute's own: read from the clock around it, without the debounce."""
    clock = SimpleNamespace(now=100.0)
    fake_time = SimpleNamespace(monotonic=time.monotonic, perf_counter=lambda: clock.now)
    monkeypatch.setattr(runner_module, "time", fake_time)

    def compute(x):
        clock.now += 2.5  # the solve "takes" 2.5 s on the runner's clock
        return x

    rec = Recorder()
    runner = LatestRunner(compute, rec.on_result, rec.on_status, debounce_s=0.05)
    runner.request(1)
    assert runner.wait_idle(WAIT_S)
    assert rec.statuses[-1].state == "solved" and rec.statuses[-1].seconds == pytest.approx(2.5, abs=1e-12)
    runner.stop()


def test_freed_memory_is_handed_back_where_the_c_library_can():
    import platform

    from vti.explorer.heap import release_freed_memory

    assert release_freed_memory() is (platform.libc_ver()[0] == "glibc")


def test_a_compute_that_checks_stops_as_soon_as_a_newer_request_arrives():
    """A compute calling stop_if_superseded (the solve does, from its progress reports) ends there:
    the newer request is computed next and only its result is published."""
    rec = Recorder()
    started = threading.Event()

    def compute(x):
        rec.calls.append(x)
        while x == 1:  # a long solve that reports progress
            started.set()
            runner.stop_if_superseded()
            time.sleep(0.001)
        return x * x

    runner = LatestRunner(compute, rec.on_result, rec.on_status, debounce_s=0.01)
    runner.request(1)
    assert started.wait(WAIT_S)
    runner.request(2)
    assert runner.wait_idle(WAIT_S)
    assert rec.calls == [1, 2] and rec.results == [(2, 4)]
    assert [s.state for s in rec.statuses] == ["computing", "superseded", "computing", "solved"]
    runner.stop()

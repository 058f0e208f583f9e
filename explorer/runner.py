"""A background worker that always computes the LATEST request, off the GUI threads.

Why: a slider drag sends a value every ~50 ms and a solve takes ~0.3–1 s. Solving in each
callback would start overlapping solves and show stale results. Here a request only records
itself; one worker thread waits until the requests pause for `debounce_s`, computes the
newest, and publishes it only if no newer request arrived meanwhile (also after a quiet spell:
at the change itself the solve would compete with the page redrawing it). A compute that calls `stop_if_superseded()` now and then (the solve does, from its progress
reports) stops there as soon as a newer request arrives; one that does not runs to its end and its
result is dropped. A failed request reports its error and leaves `last_good` untouched, so the
page keeps showing the last good result.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

Req = TypeVar("Req")
Res = TypeVar("Res")


class Superseded(Exception):
    """Raised by `LatestRunner.stop_if_superseded` in a compute that a newer request has replaced."""


@dataclass(frozen=True)
class Status:
    """What the worker is doing: state is "computing", "solved", "error" or "superseded"."""

    state: str
    generation: int
    message: str = ""
    seconds: float = 0.0


class LatestRunner(Generic[Req, Res]):
    """Run `compute(request)` in one daemon thread for the newest request only.

    Args:
        compute: the (slow) function; exceptions become an "error" Status.
        on_result: called in the worker thread with (request, result) for each published result.
        on_status: called in the worker thread with each `Status`.
        debounce_s: quiet time required after the last request before computing.
        expected_errors: exception types whose message alone is shown (others add their type).
    """

    def __init__(
        self,
        compute: Callable[[Req], Res],
        on_result: Callable[[Req, Res], None] | None = None,
        on_status: Callable[[Status], None] | None = None,
        debounce_s: float = 0.2,
        expected_errors: tuple[type[BaseException], ...] = (),
        name: str = "solver",
    ):
        self._compute = compute
        self._on_result = on_result or (lambda req, res: None)
        self._on_status = on_status or (lambda status: None)
        self._debounce_s = debounce_s
        self._running = -1  # generation of the compute in progress
        self._expected = expected_errors
        self._cond = threading.Condition()
        self._request: Any = None
        self._has_request = False
        self._generation = 0
        self._last_request_time = 0.0
        self._busy = False
        self._stopped = False
        self.last_good: Res | None = None
        self.last_status: Status | None = None
        self._thread = threading.Thread(target=self._loop, name=f"explorer-{name}", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ API
    def request(self, request: Req) -> int:
        """Queue `request`, superseding any queued or running one; returns its generation number."""
        with self._cond:
            self._generation += 1
            self._request, self._has_request = request, True
            self._last_request_time = time.monotonic()
            self._cond.notify_all()
            return self._generation

    def stop_if_superseded(self) -> None:
        """Raise `Superseded` when a newer request has arrived since the running compute started
        (call it from that compute, e.g. from a solver's progress report)."""
        with self._cond:
            if self._generation != self._running:
                raise Superseded

    @property
    def generation(self) -> int:
        with self._cond:
            return self._generation

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until no request is queued or running (True) or `timeout` passes (False)."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._has_request or self._busy:
                remaining = end - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(remaining)
            return True

    def stop(self) -> None:
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    # ------------------------------------------------------------------ worker
    def _take(self):
        """Wait for a request and for `debounce_s` of quiet; return (generation, request) or None."""
        with self._cond:
            while not self._has_request and not self._stopped:
                self._cond.wait()
            while not self._stopped:
                quiet = time.monotonic() - self._last_request_time
                if quiet >= self._debounce_s:
                    break
                self._cond.wait(self._debounce_s - quiet)
            if self._stopped:
                return None
            self._has_request, self._busy = False, True
            self._running = self._generation
            return self._generation, self._request

    def _loop(self) -> None:
        while True:
            taken = self._take()
            if taken is None:
                return
            generation, request = taken
            try:
                self._run_one(generation, request)
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()

    def _run_one(self, generation: int, request) -> None:
        self._status(Status("computing", generation))
        start = time.perf_counter()
        try:
            result = self._compute(request)
        except Superseded:
            self._status(Status("superseded", generation))
            return
        except Exception as error:  # noqa: BLE001 - every failure must reach the page, not kill the worker
            if self.generation != generation:
                self._status(Status("superseded", generation))
                return
            message = str(error) if isinstance(error, self._expected) else f"{type(error).__name__}: {error}"
            if not isinstance(error, self._expected):
                traceback.print_exc()
            self._status(Status("error", generation, message, time.perf_counter() - start))
            return
        seconds = time.perf_counter() - start
        if self.generation != generation:
            self._status(Status("superseded", generation, seconds=seconds))
            return
        self.last_good = result
        try:
            self._on_result(request, result)
        except Exception as error:  # noqa: BLE001
            traceback.print_exc()
            self._status(Status("error", generation, f"showing the result failed: {error}", seconds))
            return
        self._status(Status("solved", generation, seconds=seconds))

    def _status(self, status: Status) -> None:
        self.last_status = status
        try:
            self._on_status(status)
        except Exception:  # noqa: BLE001
            traceback.print_exc()

"""Running tasks in batches over any `concurrent.futures.Executor`: serial, local processes or Dask.

One code path for every engine: batches of tasks are submitted, at most a few per worker at a time, and
each finished batch's rows go to `on_rows` at once, so an interrupted sweep loses only the batches in flight.
A scenario that fails (bad input, divergence) is a row with its error, never the end of the sweep.
"""

from __future__ import annotations

import json
import math
import time
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait

from vti.model import bands, ground
from vti.model.presets import preset
from vti.model.simulate import simulate

from .tasks import Task, base_row

BATCHES_IN_FLIGHT_PER_WORKER = 2
_warmed_up = False


def warm_up() -> None:
    """Load the compiled kernels (numba's on-disk cache) once per worker process, before its first batch."""
    global _warmed_up
    if not _warmed_up:
        simulate(preset("paper", {"run.travel_m": 0.2}))
        _warmed_up = True


def summary_columns(summary: dict) -> dict:
    """`Result.summary()` as flat columns: per-wheel lists of 4 as `<key>_w1..4`, other lists as JSON text."""
    columns = {}
    for key, value in summary.items():
        if isinstance(value, list) and len(value) == 4 and all(isinstance(v, int | float) for v in value):
            columns.update({f"{key}_w{i}": v for i, v in enumerate(value, start=1)})
        elif isinstance(value, list | dict):
            columns[key] = json.dumps(value)
        else:
            columns[key] = value
    return columns


GROUND_PREFIX = "force_density_level_"  # the columns `--ground` adds, all of them starting so


def ground_column_names(band_index=bands.DEFAULT_BAND_INDICES) -> list[str]:
    """`force_density_level_dB_<nominal centre>Hz` per band (3.15 ... 315 Hz), then the overall level."""
    names = [f"{GROUND_PREFIX}dB_{centre:g}Hz" for centre in bands.nominal_centres_Hz(band_index)]
    return [*names, f"{GROUND_PREFIX}overall_dB"]


def ground_columns(result) -> dict:
    """`vti ground`'s force-density levels [dB re 1 N/√m] under the mid-track sleeper, one column per band;
    a level of silence (−inf) or a band without data (NaN) is empty, as `vti ground --json` gives null."""
    levels = ground.force_density_levels(result)
    values = [*levels.level_dB, levels.overall_dB]
    names = ground_column_names(levels.band_index)
    return {name: float(v) if math.isfinite(v) else None for name, v in zip(names, values)}


def run_task(task: Task) -> dict:
    row = base_row(task)
    if task.scenario is None:
        return {**row, "error": task.error}
    wall0 = time.perf_counter()
    try:
        result = simulate(task.scenario)
        columns = summary_columns(result.summary())
        if task.ground:
            columns.update(ground_columns(result))
        row.update(columns)  # all or nothing: a row with an error has no results
        error = ""
    except Exception as exc:  # a failing scenario is a row with its message
        error = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["scenario_wall_time_s"] = time.perf_counter() - wall0
    row["error"] = error
    return row


def run_batch(tasks: list[Task]) -> list[dict]:
    warm_up()
    return [run_task(task) for task in tasks]


def pack(tasks: list[Task], target_s: float) -> list[list[Task]]:
    """Consecutive tasks grouped until each group's estimated cost reaches `target_s` seconds."""
    batches, batch, cost = [], [], 0.0
    for task in tasks:
        batch.append(task)
        cost += task.cost_s
        if cost >= target_s:
            batches.append(batch)
            batch, cost = [], 0.0
    if batch:
        batches.append(batch)
    return batches


class SerialExecutor(Executor):
    """Runs each call at submission in this process (no pickling, no workers): the reference engine."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # delivered through the future, as other executors do
            future.set_exception(exc)
        return future


def run_batches(batches: list[list[Task]], executor: Executor, slots: int, on_rows, on_failure) -> None:
    """Submit `batches`, keeping about `slots` of them in flight; `on_rows(rows)` as each one finishes,
    `on_failure(batch, exception)` if the engine itself fails a batch (a worker lost, say)."""
    pending: dict[Future, list[Task]] = {}
    queue = iter(batches)
    limit = max(1, slots)

    def fill():
        while len(pending) < limit:
            batch = next(queue, None)
            if batch is None:
                return
            pending[executor.submit(run_batch, batch)] = batch

    fill()
    while pending:
        done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
        for future in done:
            batch = pending.pop(future)
            try:
                rows = future.result()
            except Exception as exc:  # reported, and left for --resume
                on_failure(batch, exc)
                continue
            on_rows(rows)
        fill()

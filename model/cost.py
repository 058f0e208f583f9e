"""What a run will cost before it starts: time steps, memory of its histories, and seconds.

The command line and the explorer use this one estimate to warn about (or refuse) a run
before any work is done. Seconds are a rough figure for one core of a typical machine, counted
over the steps the run will take (step_schedule.run_plan: long steps, substeps): the per-step work
grows with the rail products of the cheaper route (sleeper_space.rail_multiply_adds), the rail's
coordinates (probes, updates) and the foundation sweeps (∝ N); each record row costs its writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .contact_laws import contact_law
from .parameters import Scenario
from .sleeper_space import rail_multiply_adds
from .step_schedule import run_plan
from .timestep import checked_time_step
from .vehicle import WHEELS

BYTES_PER_FLOAT = 8
# fitted to the solver's wall time per step at k = 10-600 (benchmarks/solver_bench.py's machine)
SECONDS_PER_STEP_FIXED = 1.5e-6  # vehicle, contacts, bookkeeping
SECONDS_PER_MULTIPLY_ADD = 4e-11  # the rail products
SECONDS_PER_RAIL_COORD = 5e-8  # probes, back-substitution, Newmark updates, per rail coordinate
SECONDS_PER_SLEEPER = 3e-8  # foundation sweeps, per sleeper
SECONDS_PER_RECORD_FLOAT = 2e-9  # a record row's writes and a long step's interpolated rows


@dataclass(frozen=True)
class RunCost:
    """The estimated cost of one run: record rows and the time steps taken over them, bytes of
    histories kept, seconds of one core."""

    n_steps: int  # record rows (of dt_s), what the histories keep
    dt_s: float
    n_rail_coords: int
    n_sleepers: int
    history_bytes: int
    seconds: float
    steps_taken: int | None = None  # Newmark steps, long steps and substeps counted (None: one per row)

    @property
    def history_gib(self) -> float:
        return self.history_bytes / 2**30

    @property
    def time_steps(self) -> int:
        """The Newmark steps the run takes: what its computing grows with."""
        return self.n_steps if self.steps_taken is None else self.steps_taken

    def describe(self) -> str:
        step = f"{self.dt_s * 1e3:.3g} ms"
        if self.time_steps == self.n_steps:
            steps = f"{self.n_steps} time steps of {step}"
        else:
            steps = f"{self.time_steps} time steps over {self.n_steps} record rows of {step}"
        return f"{steps}, about {self.seconds:.1f} s of computing and {self.history_bytes / 2**20:.0f} MB of results"


def estimate_cost(scenario: Scenario) -> RunCost:
    """The cost of `integrate(scenario)` with its time step (automatic or given; checked)."""
    dt = checked_time_step(scenario)
    n_steps = max(1, math.ceil(scenario.run.duration_s / dt - 1e-9))
    n_z = scenario.rail.n_coords
    n_sleepers = round(scenario.rail.length_m / scenario.foundation.sleeper_spacing_m)
    per_step_floats = n_z + 3 * n_sleepers + 30
    history = BYTES_PER_FLOAT * (n_steps + 1) * per_step_floats
    steps = run_plan(scenario, scenario.run.duration_s / n_steps, n_steps, scenario.run.dt_s is None).steps
    symmetric = not scenario.zones and not scenario.hanging_sleepers
    multiply_adds = min(rail_multiply_adds(n_z, n_sleepers, min(n_z, n_sleepers + 2), symmetric, len(WHEELS),
                                           contact_law(scenario.run.model).rigid))  # fmt: skip
    per_step_s = (
        SECONDS_PER_STEP_FIXED
        + SECONDS_PER_MULTIPLY_ADD * multiply_adds
        + SECONDS_PER_RAIL_COORD * n_z
        + SECONDS_PER_SLEEPER * n_sleepers
    )
    return RunCost(
        n_steps=n_steps,
        dt_s=scenario.run.duration_s / n_steps,
        n_rail_coords=n_z,
        n_sleepers=n_sleepers,
        history_bytes=int(history),
        seconds=steps * per_step_s + (n_steps + 1) * per_step_floats * SECONDS_PER_RECORD_FLOAT,
        steps_taken=steps,
    )

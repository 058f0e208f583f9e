"""What a run may cost before it starts: refused above a minute or a gigabyte unless `--yes`, capped by `--max-steps`.

The estimate is `vti.model.cost.estimate_cost`, the one the explorer uses too. A script that
must never start a long run passes `--max-steps`; one that knows the run is long passes `--yes`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from vti.model.cost import RunCost, estimate_cost
from vti.model.errors import ParameterError
from vti.model.parameters import Scenario

LONG_RUN_S = 60.0  # estimated seconds above which a run needs --yes
LARGE_RUN_BYTES = 2**30  # estimated history bytes above which a run needs --yes
PROGRESS_ABOVE_S = 2.0  # estimated seconds above which a terminal shows a progress bar


def time_step_cause(scenario: Scenario) -> str:
    """What makes a run long: its size, and which time scale sets the automatic step."""
    size = f"k = {scenario.rail.n_harmonics}, {scenario.rail.n_coords} rail coordinates"
    if scenario.run.dt_s is not None:
        return f"{size}; the time step given"
    try:
        from vti.model.timestep import _limits

        what, (duration, n) = min(_limits(scenario).items(), key=lambda item: item[1][0] / item[1][1])
    except (ImportError, AttributeError, ValueError, TypeError):
        return size
    return f"{size}; the automatic step resolves the {what} = {duration:.3g} s in {n} steps"


def estimate(scenarios: Sequence[Scenario]) -> RunCost:
    """The cost of running `scenarios` one after another (their histories all kept)."""
    costs = [estimate_cost(s) for s in scenarios]
    first = costs[0]
    return RunCost(
        n_steps=sum(c.n_steps for c in costs),
        steps_taken=sum(c.time_steps for c in costs),
        dt_s=min(c.dt_s for c in costs),
        n_rail_coords=first.n_rail_coords,
        n_sleepers=first.n_sleepers,
        history_bytes=sum(c.history_bytes for c in costs),
        seconds=sum(c.seconds for c in costs),
    )


def check_budget(cost: RunCost, cause: str, yes: bool, max_steps: int | None, ask=None) -> None:
    """Refuse a run over `max_steps`, or over a minute or a gigabyte without `yes` (or a 'y' from `ask`)."""
    why = f"; {cause}" if cause else ""
    if max_steps is not None and cost.time_steps > max_steps:
        raise ParameterError(
            f"--max-steps = {max_steps} is invalid: expected at least the {cost.time_steps} time steps this run takes "
            f"({cost.describe()}{why})"
        )
    if yes or (cost.seconds <= LONG_RUN_S and cost.history_bytes <= LARGE_RUN_BYTES):
        return
    question = (
        f"this run is estimated at {cost.describe()}{why}: more than {LONG_RUN_S:.0f} s or "
        f"{LARGE_RUN_BYTES / 2**30:g} GiB"
    )
    if ask is not None and ask(f"vti: {question}. Start it? [y/N] "):
        return
    raise ParameterError(f"{question}: pass --yes to start it anyway, or --max-steps N to cap runs")


def ask_on_terminal(prompt: str) -> bool:
    """A yes from the user when stdin and stderr are a terminal; None (no asking) otherwise."""
    print(prompt, end="", file=sys.stderr, flush=True)
    try:
        return input().strip().lower() in ("y", "yes")
    except EOFError:
        return False


def terminal_asker():
    return ask_on_terminal if sys.stdin.isatty() and sys.stderr.isatty() else None

"""The largest solve the shared explorer starts: one rule, checked per change and again before solving.

Why: every browser shares one solver thread, so one oversized request (k = 800, or a slow run
with a large rail basis) would stall the lecture for minutes. The limit is on the model's own
cost estimate (`vti.model.cost.estimate_cost`) summed over the models of one request, both in
seconds of computing and in record rows × rail coordinates (the histories' memory grows with it).
Larger runs belong to `vti run`.
"""

from __future__ import annotations

from vti.model import ParameterError
from vti.model.cost import estimate_cost

from .controls import ControlValues, scenarios_from_controls, versus_scenario

MAX_SOLVE_SECONDS = 10.0
MAX_ROWS_X_COORDS = 20_000_000  # record rows × rail coordinates, summed over the request's models


def request_costs(values: ControlValues) -> list:
    """The cost estimate of every run a request solves, the comparison package's included."""
    solves = [*scenarios_from_controls(values).values(), versus_scenario(values)]
    return [estimate_cost(s) for s in solves if s is not None]


def solve_refusal(values: ControlValues) -> str | None:
    """Why the explorer will not solve `values` (an invalid parameter, or over the limit), else None."""
    try:
        return _over_limit(request_costs(values))
    except ParameterError as error:
        return str(error)


def _over_limit(costs: list) -> str | None:
    """Why runs of these costs are too large for the shared explorer, else None."""
    seconds = sum(c.seconds for c in costs)
    work = sum(c.n_steps * c.n_rail_coords for c in costs)  # record rows
    if seconds <= MAX_SOLVE_SECONDS and work <= MAX_ROWS_X_COORDS:
        return None
    estimate = "; ".join(c.describe() for c in costs)
    return (
        f"this run is too large for the shared explorer: estimated {estimate} "
        f"({work:.3g} record rows × rail coordinates); the limit is {MAX_SOLVE_SECONDS:g} s of computing "
        f"and {MAX_ROWS_X_COORDS:.3g} rows × coordinates. Use a smaller k or a higher speed, or `vti run`."
    )


def check_solve(values: ControlValues) -> list:
    """The cost estimates of the request's runs (`request_costs`); raises `ParameterError` if the
    explorer must not solve `values`."""
    costs = request_costs(values)
    reason = _over_limit(costs)
    if reason is not None:
        raise ParameterError(reason)
    return costs

"""The first part of a long pass, played while the solver is still on the rest of it.

Why: after a slider change the whole default pass takes about a second to solve on a 2-core
machine shared with the browser. The solve hands out the rows it has done at each progress report
(`vti.model.simulate`'s `rows_so_far`); once they cover PREVIEW_SHARE of the pass, they play, and
the whole pass then takes over where the animation has got to. They are the finished run's own
rows, so nothing is solved twice and the swap is not seen. The charts, the downloads and the ghost
wait for the whole pass.
"""

from __future__ import annotations

from collections.abc import Callable

PREVIEW_ABOVE_S = 0.3  # estimated seconds of computing (model.cost) of a request above which it previews
PREVIEW_SHARE = 0.15  # of the pass's duration
PREVIEW_REPORTS = 20  # progress reports of a run that may preview: one every 5 % of it


class FirstPart:
    """A `rows_so_far` callback that hands the rows to `show` once, when they cover PREVIEW_SHARE of
    the run (a run redone from its start reports again: it is shown once all the same)."""

    def __init__(self, show: Callable) -> None:
        self._show = show
        self.shown = False

    def __call__(self, rows) -> None:
        if not self.shown and rows.t_s[-1] >= PREVIEW_SHARE * rows.scenario.run.duration_s:
            self.shown = True
            self._show(rows)


def previews(estimated_s: float) -> bool:
    """Whether a request estimated at `estimated_s` seconds of computing plays its first part first."""
    return estimated_s > PREVIEW_ABOVE_S

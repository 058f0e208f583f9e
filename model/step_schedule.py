"""Where a run takes its fine steps: two-rate average acceleration.

A stiff contact (Hertz) needs steps of a small fraction of its contact period, but only while a
flat passes under its wheel and the impact rings down; between impacts the track's slower scales
set the step. With a flat and an automatic step, the run takes the fine step dt over a window
around every passage of the flat and m·dt elsewhere. The record stays on the fine grid: the rows
a long step passes over are interpolated linearly, so every output keeps one uniform time base.
At each change of step the state (u, v, a) carries over exactly (`convert_predictors`): only the
predictor forms depend on the step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .contact_laws import contact_law
from .flat_trajectory import turn_times_s
from .irregularity import flat_drop_m
from .parameters import Scenario
from .step_kernels import from_predictors, to_predictors
from .timestep import coarse_time_step, contact_period_s, follow_ratio, substeps

LEAD_COARSE_STEPS = 1  # fine steps start this many long steps before the flat reaches the contact
RING_CONTACT_PERIODS = 10  # ... and go on this many periods of the contact mode after it has passed
MIN_STRIDE = 2  # a long step shorter than this many fine ones (substeps counted) is not worth a second stepper
IMPACT_CONTACT_PERIODS = 0.5  # the impact's substeps last this many contact periods after the flat has passed
# ... for the rigid contact, whose impact steps resolve the rail's fastest mode at the flat's curvature
# jumps (timestep.impact_time_step), not its slow wheel-on-pad mode: the extremes move by less than
# 0.3 % of the static load between windows of 0.02 and 0.5 of that mode's period
IMPACT_CONTACT_PERIODS_RIGID = 0.1
# Where the rolling path turns (flat_trajectory.turn_times_s) the force, falling until then, rises
# steeply, and a step across the turn errs with where the turn falls in it. So the record rows from
# the turn to TURN_CONTACT_PERIODS after it take TURN_SUBSTEP_FACTOR times the impact's substeps, while
# the wheel can follow the path (timestep.follow_ratio below TURN_FOLLOW_RATIO): a wheel in flight at
# the turn does not feel it, and its landing is the impact's own. (The figures that chose them:
# benchmarks/README.md, the step-phase table.)
TURN_CONTACT_PERIODS = 0.1
TURN_SUBSTEP_FACTOR = 3
TURN_FOLLOW_RATIO = 2.0


class Segment(NamedTuple):
    start: int  # record row
    stop: int
    stride: int  # record rows per step
    substeps: int = 1  # Newmark steps per step (the impact's finer steps between record rows)

    @property
    def step_rows(self) -> float:
        """One Newmark step in record rows."""
        return self.stride / self.substeps

    @property
    def steps(self) -> int:
        return (self.stop - self.start) // self.stride * self.substeps


def fine_rows(flat_active: np.ndarray, lead_rows: int, ring_rows: int, start_rows: int | None = None) -> np.ndarray:
    """Rows that take fine steps: where the flat is under its wheel (`flat_active`, one per row),
    widened by `lead_rows` before and `ring_rows` after each passage, and the first `start_rows`
    (default `ring_rows`: the start from static equilibrium at speed rings too)."""
    n = flat_active.shape[0]
    rows = np.flatnonzero(flat_active)
    fine = np.zeros(n, dtype=bool)
    fine[: (ring_rows if start_rows is None else start_rows) + 1] = True
    if rows.size == 0:
        return fine
    breaks = np.flatnonzero(np.diff(rows) > 1)
    starts = np.concatenate([[rows[0]], rows[breaks + 1]])
    stops = np.concatenate([rows[breaks], [rows[-1]]])
    for a, b in zip(starts, stops):
        fine[max(0, a - lead_rows) : min(n, b + ring_rows + 1)] = True
    return fine


def segments(fine: np.ndarray, stride: int, fine_substeps: int = 1) -> list[Segment]:
    """The run's [start, stop) row spans, their stride and substeps: steps ending on a fine row are
    fine (one row in `fine_substeps` steps), the rest long ones (`stride` rows in one step); a span of
    long steps that is not a whole number of them gives its remainder to the fine steps after it."""
    n_steps = fine.shape[0] - 1
    same = stride == 1 and fine_substeps == 1  # a long step is a fine one
    out: list[Segment] = []
    row = 0
    while row < n_steps:
        if fine[row + 1] or same:
            stop = row + 1
            while stop < n_steps and (fine[stop + 1] or same):
                stop += 1
            out.append(Segment(row, stop, 1, fine_substeps))
        else:
            stop = row + 1
            while stop < n_steps and not fine[stop + 1]:
                stop += 1
            long_stop = row + (stop - row) // stride * stride
            if long_stop > row:
                out.append(Segment(row, long_stop, stride))
            if long_stop < stop:
                out.append(Segment(long_stop, stop, 1, fine_substeps))
        row = stop
    merged: list[Segment] = []
    for seg in out:
        if merged and (merged[-1].stride, merged[-1].substeps) == (seg.stride, seg.substeps):
            merged[-1] = Segment(merged[-1].start, seg.stop, seg.stride, seg.substeps)
        else:
            merged.append(seg)
    return merged


def with_substeps(plan: list[Segment], impact: np.ndarray, substeps: int, ring_substeps: int = 1) -> list[Segment]:
    """The fine segments (one row per step, `ring_substeps` steps per row) split where `impact` (one
    per row) holds a row a step ends on, those rows taken in `substeps` Newmark steps each."""
    if substeps <= ring_substeps:
        return plan
    return finer_rows(plan, impact, substeps)


def finer_rows(plan: list[Segment], rows: np.ndarray, substeps: int) -> list[Segment]:
    """`plan` with the steps ending on `rows` (one per row) split off from their one-row segments and
    taken in at least `substeps` Newmark steps per row."""
    if not rows.any():
        return plan
    out: list[Segment] = []
    for seg in plan:
        if seg.stride != 1 or seg.substeps >= substeps:
            out.append(seg)
            continue
        row = seg.start
        while row < seg.stop:
            fine = bool(rows[row + 1])
            stop = row + 1
            while stop < seg.stop and bool(rows[stop + 1]) == fine:
                stop += 1
            out.append(Segment(row, stop, 1, substeps if fine else seg.substeps))
            row = stop
    return out


def turn_rows(n_rows: int, dt_s: float, times_s: np.ndarray, after_s: float) -> np.ndarray:
    """Rows a step ends on from the one whose step holds a time of `times_s` to `after_s` after it
    (one per row, row r's step spanning ((r − 1) dt, r dt])."""
    rows = np.zeros(n_rows, dtype=bool)
    for t in times_s:
        first = max(1, int(math.ceil(t / dt_s - 1e-9)))
        last = min(n_rows - 1, int(math.ceil((t + after_s) / dt_s - 1e-9)))
        rows[first : last + 1] = True
    return rows


def impact_contact_periods(scenario: Scenario) -> float:
    """How many contact periods the impact's substeps go on after each passage, by law."""
    return IMPACT_CONTACT_PERIODS_RIGID if contact_law(scenario.run.model).rigid else IMPACT_CONTACT_PERIODS


def _long_stride(scenario: Scenario, dt_s: float, refine: int) -> int:
    """Record rows per long step (the coarse rule's step, divided as the caller divided `dt_s`)."""
    return int(math.floor(coarse_time_step(scenario) / refine / dt_s + 1e-9))


def _takes_long_steps(scenario: Scenario, stride: int, ring_substeps: int, long_steps: bool) -> bool:
    """Whether long steps of `stride` rows are worth a stepper against fine ones of 1/`ring_substeps`
    row (MIN_STRIDE); never with a hanging sleeper, whose support closes under every passing wheel."""
    return long_steps and stride * ring_substeps >= MIN_STRIDE and not scenario.hanging_sleepers


def step_schedule(
    scenario: Scenario, dt_s: float, flat_active: np.ndarray, contact_period_s: float, substeps: int = 1,
    ring_substeps: int = 1, long_steps: bool = True, refine: int = 1, impact_periods: float = IMPACT_CONTACT_PERIODS,
) -> list[Segment]:  # fmt: skip
    """The segments of a run with record step `dt_s` (automatic): long steps of the coarse rule
    away from the flat's passages, when they are at least MIN_STRIDE fine ones (and `long_steps`); over
    each passage and `impact_periods` contact periods after it, `substeps` steps per record row, and
    `ring_substeps` on the other fine rows (timestep.substeps). A hanging
    sleeper's support closes under every passing wheel, an impact no window foresees: such a run
    takes no long steps. `refine` divides the long step as the caller divided `dt_s`."""
    n_steps = flat_active.shape[0] - 1
    after = n_steps if math.isinf(impact_periods) else int(math.ceil(impact_periods * contact_period_s / dt_s))
    impact = fine_rows(flat_active, 0, after, 0)
    stride = _long_stride(scenario, dt_s, refine)
    if not _takes_long_steps(scenario, stride, ring_substeps, long_steps) or not flat_active.any():
        return with_substeps([Segment(0, n_steps, 1, ring_substeps)], impact, substeps, ring_substeps)
    lead = LEAD_COARSE_STEPS * stride
    ring = int(math.ceil(RING_CONTACT_PERIODS * contact_period_s / dt_s))
    plan = segments(fine_rows(flat_active, lead, ring), stride, ring_substeps)
    return with_substeps(plan, impact, substeps, ring_substeps)


class RunPlan(NamedTuple):
    segments: list[Segment]
    ring_substeps: int  # timestep.substeps
    impact_substeps: int

    @property
    def steps(self) -> int:
        """Newmark steps the run takes."""
        return sum(seg.steps for seg in self.segments)

    @property
    def per_row(self) -> int:
        """Points per record row of the excitation's grid: one that every substep lands on."""
        return math.lcm(*{seg.substeps for seg in self.segments})

    def step_spans(self, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
        """(start, end) of every Newmark step on that grid (row r at r · per_row), in order."""
        per_row, ends = self.per_row, []
        for seg in self.segments:
            step = seg.stride * per_row // seg.substeps
            ends.append(np.arange(seg.start * per_row + step, seg.stop * per_row + 1, step))
        end = np.concatenate(ends) if ends else np.zeros(0, dtype=int)
        return np.concatenate([[0], end[:-1]]), end

    def landings(self, n_steps: int) -> np.ndarray:
        """Indices on that grid where a step ends, every row's among them: where the loop reads the
        excitation."""
        per_row = self.per_row
        if per_row == 1:
            return np.arange(n_steps + 1)
        rows = np.arange(0, n_steps * per_row + 1, per_row)
        return np.unique(np.concatenate([rows, self.step_spans(n_steps)[1]]))


def run_plan(scenario: Scenario, dt_s: float, n_steps: int, automatic: bool = True, refine: int = 1,
             long_steps: bool = True, impact_periods: float | None = None) -> RunPlan:  # fmt: skip
    """The steps of a run of `n_steps` record rows of `dt_s`: `step_schedule` if the step is
    `automatic` (`refine`, `impact_periods`: see simulate.integrate), else one step throughout."""
    if not automatic:
        return RunPlan([Segment(0, n_steps, 1)], 1, 1)
    ring, impact = substeps(scenario, dt_s * refine)
    if ring == impact and not _takes_long_steps(scenario, _long_stride(scenario, dt_s, refine), ring, long_steps):
        return RunPlan([Segment(0, n_steps, 1, ring)], ring, impact)  # one step throughout: no windows to find
    run = scenario.run
    t = np.arange(n_steps + 1) * dt_s
    rolling = scenario.flat.rolling_for(run.model)
    flat_active = flat_drop_m(scenario.flat, scenario.vehicle.wheel_radius_m, run.speed_m_s, t, rolling) > 0
    periods = impact_contact_periods(scenario) if impact_periods is None else impact_periods
    plan = step_schedule(scenario, dt_s, flat_active, contact_period_s(scenario), impact, ring,
                         long_steps=long_steps, refine=refine, impact_periods=periods)  # fmt: skip
    if rolling and impact > ring and follow_ratio(scenario) < TURN_FOLLOW_RATIO:
        turns = turn_times_s(scenario.flat, scenario.vehicle.wheel_radius_m, run.speed_m_s, n_steps * dt_s)
        rows = turn_rows(n_steps + 1, dt_s, turns, TURN_CONTACT_PERIODS * contact_period_s(scenario))
        plan = finer_rows(plan, rows, TURN_SUBSTEP_FACTOR * impact)
    return RunPlan(plan, ring, impact)


def convert_predictors(triples, dt_from: float, dt_to: float) -> None:
    """Carry (u, v̂, â) arrays from steps of dt_from to steps of dt_to, in place (same u, v, a)."""
    for u, vh, ah in triples:
        v, a = from_predictors(u, vh, ah, dt_from)
        vh[...], ah[...] = to_predictors(u, v, a, dt_to)

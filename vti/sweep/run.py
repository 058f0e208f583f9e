"""One sweep from parsed options to its finished table: design, tasks, the cost check, the engine with a
progress bar, the table's consolidation, the Sobol indices and the report."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from vti.model.errors import ParameterError

from . import engine, sensitivity
from .design import design_points
from .executors import open_executor
from .spec import parse_factors, scenario_option_table
from .store import open_store
from .tasks import build_tasks

REFUSE_ABOVE_S = 3600.0  # estimated wall time that needs --yes
MIN_TASK_S = 0.1  # estimated work per task below which the engines' per-task cost would show
BATCHES_PER_WORKER = 4  # enough for the workers to finish together


@dataclass
class SweepOutcome:
    scenarios: int
    skipped: int
    rows_written: int = 0
    failed: int = 0
    engine_failures: int = 0
    engine_error: str = ""
    interrupted: bool = False
    sobol: dict | None = None

    def describe(self) -> str:
        return (
            f"{self.scenarios} scenarios: {self.skipped} already done, {self.rows_written} run now, "
            f"{self.failed} with an error (see the error column)"
        )


def estimate_text(seconds: float, workers: int) -> str:
    return f"about {seconds:.3g} s of computing, {seconds / workers:.3g} s on {workers} worker(s)"


@dataclass(frozen=True)
class SweepPlan:
    factors: list
    tasks: list  # distinct scenarios, in design order
    point_hashes: list  # every design point's scenario hash, in design order
    sweep_seed: int


def plan_sweep(args) -> SweepPlan:
    """The sweep's tasks from the parsed `vti sweep` options (every option checked first)."""
    from vti import cli

    factors = parse_factors(args.vary, scenario_option_table(cli.add_scenario_options))
    sweep_seed = 0 if args.seed is None else args.seed
    cli.scenario_only(args)  # the fixed part alone: its errors are the user's, not one scenario's
    points = design_points(factors, args.design, args.samples, sweep_seed)
    tasks, point_hashes = build_tasks(points, factors, args, cli.scenario_only, sweep_seed, ground=args.ground)
    if all(task.scenario is None for task in tasks):
        raise ParameterError(f"--vary gives no valid scenario: {tasks[0].error}")
    return SweepPlan(factors, tasks, point_hashes, sweep_seed)


def _check_same_ground(columns: list[str], args) -> None:
    """A resumed table keeps its columns: `--ground` must be given if and only if the table has the levels
    (else the scenarios already done would lack them, or the new ones would)."""
    if "steps" not in columns:  # only failed rows so far: nothing to compare with
        return
    has_levels = any(c.startswith(engine.GROUND_PREFIX) for c in columns)
    if has_levels != args.ground:
        raise ParameterError(
            f"--ground = {'given' if args.ground else 'absent'} is invalid: expected "
            f"{'--ground, as' if has_levels else 'no --ground, as'} when {args.out} was written "
            f"(it {'has' if has_levels else 'has no'} {engine.GROUND_PREFIX}* columns)"
        )


def run_sweep(args, workers: int) -> SweepOutcome:
    from vti import cli

    plan = plan_sweep(args)
    store = open_store(args.out, args.resume)
    factors, tasks, point_hashes, sweep_seed = plan.factors, plan.tasks, plan.point_hashes, plan.sweep_seed
    done = store.done_hashes() if args.resume else set()
    if done:
        _check_same_ground(store.column_names(), args)
    todo = [task for task in tasks if task.scenario_hash not in done]
    outcome = SweepOutcome(scenarios=len(tasks), skipped=len(tasks) - len(todo))
    seconds = sum(task.cost_s for task in todo)
    n_workers = 1 if (args.dask is None and workers == 1) else workers
    print(
        f"sweep: {len(todo)} scenarios to run ({outcome.skipped} done), {estimate_text(seconds, n_workers)}",
        file=sys.stderr,
    )
    if seconds / n_workers > REFUSE_ABOVE_S and not args.yes:
        raise ParameterError(
            f"--yes = absent is invalid: expected --yes for a sweep above an hour ({estimate_text(seconds, n_workers)})"
        )
    # --batch-s, shrunk towards MIN_TASK_S when the sweep is too small to give every worker a few batches
    batch_s = min(args.batch_s, max(MIN_TASK_S, seconds / (BATCHES_PER_WORKER * n_workers)))
    batches = engine.pack(todo, batch_s)
    if todo:
        _execute(batches, args, workers, store, outcome, len(todo))
    if outcome.interrupted:
        return outcome
    design_index: dict[str, int] = {}
    for index, hash_hex in enumerate(point_hashes):
        design_index.setdefault(hash_hex, index)
    table = store.finish(design_index)
    columns = table.to_pydict()
    if table.num_rows == 0:  # every batch lost by the engine: nothing to analyse or draw
        return outcome
    if args.design == "sobol":
        outcome.sobol = sensitivity.sweep_indices(columns, [f.name.name for f in factors], point_hashes, sweep_seed)
    if args.report:
        from vti.report import scenario_rows

        from .report import sweep_report_html

        settings = {"design": args.design, "scenarios": len(tasks), "sweep seed": sweep_seed}
        settings.update({f"--vary {f.name.name}": f.spec for f in factors})
        settings.update({f"fixed: {k}": v for k, v in scenario_rows(cli.scenario_only(args))})
        html = sweep_report_html(columns, [f.name.name for f in factors], settings, outcome.sobol)
        Path(args.report).write_text(html)
    return outcome


def _execute(batches, args, workers: int, store, outcome: SweepOutcome, total: int) -> None:
    bar = None

    def on_rows(rows):
        store.append(rows)
        outcome.rows_written += len(rows)
        outcome.failed += sum(1 for row in rows if row["error"])
        bar.update(len(rows))

    def on_failure(batch, error):
        outcome.engine_failures += len(batch)
        outcome.engine_error = f"{type(error).__name__}: {error}"
        print(f"vti: a batch of {len(batch)} scenarios failed in the engine: {outcome.engine_error}", file=sys.stderr)

    try:
        with open_executor(workers, args.dask) as (executor, slots, description):
            print(f"sweep: {len(batches)} tasks on {description}", file=sys.stderr)
            bar = tqdm(total=total, unit="scenario", file=sys.stderr, mininterval=0.5, dynamic_ncols=True)
            engine.run_batches(batches, executor, slots, on_rows, on_failure)
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        if bar is not None:
            bar.close()

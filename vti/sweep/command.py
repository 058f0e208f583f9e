"""`vti sweep`: the scenario options as the fixed part, `--vary` for the varied part, one row per scenario.

Heavy libraries (pyarrow, SALib, dask, plotly) are imported when the command runs, so the rest of the
command line works without the `sweep` extra.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from vti.model.errors import require

DEFAULT_BATCH_S = 0.2  # estimated seconds of work per task: well above the per-task cost of any engine


def add_sweep_parser(sub) -> None:
    from vti import cli  # here, not at import: vti.cli imports this module

    p = sub.add_parser(
        "sweep",
        help="run many scenarios (a grid, a Latin hypercube or a Sobol design) into one table",
        description="Run the scenario options as the fixed part with each --vary NAME=SPEC varied; one row "
        "per scenario in --out. Engines: local processes (default), --workers 1 (serial), --dask.",
    )
    cli.add_scenario_options(p)
    for action in p._actions:
        if action.dest == "seed":
            action.help = "the sweep's seed: each scenario's roughness seed (and the sampled designs) derive from it"
    g = p.add_argument_group("sweep")
    g.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="a scenario option (speed_kmh, flat_depth_mm, k, foundation_factor, …) or a dotted --set name, "
        "with a list 0.5,1,2, a range LO:HI:STEP (inclusive) or, for lhs and sobol, uniform:LO:HI, "
        "loguniform:LO:HI, normal:MU:SIGMA, triangular:LO:MODE:HI (repeatable)",
    )
    g.add_argument("--design", default="grid", choices=("grid", "lhs", "sobol"), help="default grid")
    g.add_argument("--samples", type=int, metavar="N", help="lhs: N scenarios; sobol: base sample N (N (d+2) runs)")
    g.add_argument("--out", required=True, metavar="FILE.parquet|FILE.csv", help="the table, one row per scenario")
    g.add_argument(
        "--ground",
        action="store_true",
        help="also the 1/3-octave force-density levels of `vti ground` (3.15-315 Hz, dB re 1 N/sqrt(m), under the "
        "mid-track sleeper) per scenario: columns force_density_level_dB_<band>Hz and "
        "force_density_level_overall_dB; a scenario whose dt cannot resolve 315 Hz is a row with that error",
    )
    g.add_argument("--report", metavar="FILE.html", help="write a self-contained plotly report")
    g.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes (default: the number of cores; 1: serial in this process); with --dask local "
        "the cluster's workers, with --dask ADDRESS the workers the cost estimate assumes",
    )
    g.add_argument("--dask", metavar="ADDRESS|local", help="run on a Dask scheduler, or 'local': a LocalCluster")
    g.add_argument("--resume", action="store_true", help="skip the scenarios already in --out")
    g.add_argument(
        "--batch-s",
        type=float,
        default=DEFAULT_BATCH_S,
        metavar="T",
        help=f"estimated seconds of work per task [s] (default {DEFAULT_BATCH_S})",
    )
    g.add_argument("--yes", action="store_true", help="run even if the estimate is above an hour")
    p.set_defaults(func=cmd_sweep)


def _check_options(args) -> int:
    from .executors import default_workers

    workers = default_workers() if args.workers is None else args.workers
    require(1 <= workers <= 4096, "--workers", args.workers, "an integer in [1, 4096]")
    require(args.batch_s > 0 and args.batch_s <= 3600, "--batch-s", args.batch_s, "seconds in (0, 3600]")
    if args.report is not None:
        require(args.report.lower().endswith(".html"), "--report", args.report, "a FILE.html")
    require(args.dask is None or args.dask.strip() != "", "--dask", args.dask, "a scheduler address or 'local'")
    return workers


def _print_sobol(sobol: dict) -> None:
    inputs = sobol["inputs"]
    print("Sobol indices (S1 first order, ST total order; ± 95 % confidence)")
    print(f"{'output':34s}" + "".join(f"{name[:22]:>24s}" for name in inputs))
    for output, idx in sobol["outputs"].items():
        for key in ("S1", "ST"):
            cells = "".join(f"{idx[key][n]:>14.3f} ± {idx[key + '_conf'][n]:<7.3f}" for n in inputs)
            print(f"{output[:30]:30s} {key:3s}" + cells)
    for output, why in sobol["skipped"].items():
        print(f"{output}: no indices ({why})")


def cmd_sweep(args) -> int:
    try:
        from . import run
    except ImportError as error:
        print(
            f"vti: error: vti sweep needs the sweep extra ({error.name}): pip install 'vti-explorer[sweep]'",
            file=sys.stderr,
        )
        return 2
    workers = _check_options(args)
    outcome = run.run_sweep(args, workers)
    if outcome.interrupted:
        print(
            f"vti: interrupted: {outcome.rows_written} scenarios kept in {args.out}; "
            "run the same command with --resume to finish",
            file=sys.stderr,
        )
        return 130
    print(outcome.describe())
    if outcome.sobol is not None:
        side = Path(args.out).with_suffix(".sobol.json")
        side.write_text(json.dumps(outcome.sobol, indent=1))
        _print_sobol(outcome.sobol)
        print(f"wrote {side}")
    if args.report:
        print(f"wrote {args.report}")
    if outcome.engine_failures:
        print(
            f"vti: {outcome.engine_failures} scenarios were not run ({outcome.engine_error}); "
            "run the same command with --resume to retry them",
            file=sys.stderr,
        )
        return 1
    return 0

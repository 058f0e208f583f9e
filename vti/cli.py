"""The `vti` command line: run a scenario, print a static solution, compare the models, explore.

The option names are a contract with users' scripts: new options may be added, none renamed.
Every user mistake — a bad value, an unusable file, a run too long to start unasked — is one
line `vti: error: …` with exit code 2, found before any long work starts; a diverged run exits 3.
`compare` and `explore` import the plotting/GUI side lazily, so the solver stays usable without it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from vti import ground_command
from vti.budget import PROGRESS_ABOVE_S, check_budget, estimate, terminal_asker, time_step_cause
from vti.files import check_output, check_roughness_file, write_output
from vti.model.convergence import check_convergence
from vti.model.errors import DivergenceError, ParameterError, require
from vti.model.result import Result, result_path
from vti.model.roughness import psd_names
from vti.model.simulate import simulate
from vti.model.static import static_solution
from vti.options import Typed, add_scenario_options, scenario_from_args
from vti.output import run_text, scenario_line, static_text
from vti.progress import ProgressBar, wants_progress
from vti.sweep.command import add_sweep_parser


class Parser(argparse.ArgumentParser):
    """argparse with its errors in the one-line `vti: error:` form (exit code 2, as argparse's own)."""

    def error(self, message: str):
        print(f"vti: error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        raise SystemExit(2)


def _number(args, name: str, flag: str, kind=float):
    raw = getattr(args, name)
    if raw is None:
        return None
    try:
        return kind(raw)
    except ValueError:
        raise ParameterError(
            f"{flag} = {raw} is invalid: expected {'an integer' if kind is int else 'a number'}"
        ) from None


def _refuse_what_cannot_apply(scenario, typed: Typed) -> None:
    """An option that would change nothing in this scenario is refused with the reason, never ignored."""
    given = typed.flags
    reasons = {}
    if scenario.run.speed_m_s == 0:
        reasons["--travel-m"] = (
            f"at speed 0 the vehicle stands still and the run lasts run.rest_duration_s = "
            f"{scenario.run.rest_duration_s:g} s (set that with --set run.rest_duration_s=T)"
        )
    if scenario.flat.depth_m == 0:
        for flag in ("--flat-wheel", "--flat-shape", "--flat-first-impact-m"):
            reasons[flag] = "there is no flat (its depth is 0; give --flat-depth-mm)"
    if scenario.roughness.profile.strip().lower() not in psd_names():
        reasons["--seed"] = "the seed draws a generated roughness profile (--roughness fra1..fra6 or iso3095) only"
    for flag, reason in reasons.items():
        if flag in given:
            raise ParameterError(f"{flag} = {given[flag]} is invalid: expected no {flag} here: {reason}")


def _prepare(args, dynamic: bool = True):
    """The scenario, with options that cannot apply refused and the roughness file checked."""
    scenario, typed = scenario_from_args(args)
    args.typed = typed
    if dynamic:
        _refuse_what_cannot_apply(scenario, typed)
    check_roughness_file(scenario, typed.by_name.get("roughness.profile", ("--roughness",))[0])
    return scenario


def _gate(args, scenarios):
    """Refuse a run too long to start unasked; its estimated cost otherwise."""
    max_steps = _number(args, "max_steps", "--max-steps", int)
    if max_steps is not None:
        require(max_steps >= 1, "--max-steps", max_steps, "an integer >= 1")
    cost = estimate(scenarios)
    check_budget(cost, time_step_cause(scenarios[0]), args.yes, max_steps, ask=terminal_asker())
    return cost


def note_first_compile() -> None:
    """Say once, before the first solve in a fresh environment, that numba is compiling the kernels."""
    from pathlib import Path

    import vti.model.step_loop as loop

    cache = Path(loop.__file__).parent / "__pycache__"
    if not any(cache.glob("step_loop.advance_steps*.nbi")):
        print(
            "vti: compiling the solver's kernels (once per installation and contact law: 10–30 s on a "
            "2-core machine; cached afterwards)",
            file=sys.stderr,
        )


def cmd_run(args) -> int:
    scenario = _prepare(args)
    out = check_output("--out", args.out, result_path(args.out)) if args.out else None
    csv = check_output("--csv", args.csv) if args.csv else None
    cost = _gate(args, [scenario])
    note_first_compile()
    if wants_progress(cost.seconds, args.progress, PROGRESS_ABOVE_S):
        with ProgressBar("solving", total=cost.n_steps) as bar:
            result = simulate(scenario, progress=bar)
    else:
        result = simulate(scenario)
    if out:
        write_output("--out", out, result.save_to)
        print(f"wrote {out}", file=sys.stderr)
    if csv:
        text = result.to_csv()
        write_output("--csv", csv, lambda file: file.write(text), mode="w")
        print(f"wrote {csv}", file=sys.stderr)
    if args.check_convergence:
        print("checking convergence: rerunning at dt/2 and at 2k …", file=sys.stderr)
        result.info["estimated_error"] = check_convergence(scenario, result)
    summary = result.summary()
    print(json.dumps(summary) if args.json else run_text(summary, result.scenario))
    return 0


def static_summary(solution) -> dict:
    """The static solution's summary with the weights split into vehicle and track, and signed sleepers."""
    summary = solution.summary()
    scenario = solution.scenario
    vehicle = scenario.run.gravity_m_s2 * scenario.vehicle.total_mass_kg
    summary["vehicle_weight_N"] = vehicle
    summary["track_weight_N"] = summary["total_weight_N"] - vehicle
    summary["sleeper_displacement_min_m"] = float(np.min(solution.sleeper_m))
    return summary


def cmd_static(args) -> int:
    scenario = _prepare(args, dynamic=False)
    position = _number(args, "position_m", "--position-m")
    points = _number(args, "shape_points", "--shape-points", int)
    if points is not None and not args.shape_csv:
        raise ParameterError(f"--shape-points = {points} is invalid: expected no --shape-points without --shape-csv")
    points = 1501 if points is None else points
    require(2 <= points <= 1_000_000, "--shape-points", points, "an integer in [2, 1000000]")
    shape = check_output("--shape-csv", args.shape_csv) if args.shape_csv else None
    solution = static_solution(scenario, position)
    summary = static_summary(solution)
    if shape:
        x = np.linspace(0.0, scenario.rail.length_m, points)
        table = np.column_stack([x, solution.rail_deflection(x)])
        write = lambda file: np.savetxt(file, table, delimiter=",", header="x_m,y_rail_m", comments="", fmt="%.9g")
        write_output("--shape-csv", shape, write)
        print(f"wrote {shape}", file=sys.stderr)
    print(json.dumps(summary) if args.json else static_text(summary, scenario))
    return 0


def cmd_compare(args) -> int:
    from vti.compare_command import DEFAULT_MODELS, METRIC_EXPLANATIONS, MODEL_NAMES, compared_scenarios, run_compare
    from vti.model.compare import reference_of
    from vti.output import compare_text

    models = _compared_models(args.model) if args.model else list(DEFAULT_MODELS)
    args.model = None
    scenario = _prepare(args)
    skip = _number(args, "skip_s", "--skip-s")
    report = check_output("--report", args.report)
    scenarios = list(compared_scenarios(scenario, models).values())
    cost = _gate(args, scenarios)
    names = ", ".join(MODEL_NAMES[m] for m in models)
    if wants_progress(cost.seconds, args.progress, PROGRESS_ABOVE_S):
        print(f"vti: running {names}: {cost.describe()}", file=sys.stderr)
    out = run_compare(scenario, report, with_figure2=args.figure2, skip_s=skip or 0.0, models=models)
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"wrote {report}", file=sys.stderr)
    shared = scenarios[0]
    note = "given" if scenario.run.dt_s is not None else "the smallest automatic step, shared"
    print(scenario_line(shared, shared.run.dt_s, models="models " + ", ".join(map(str, models)), dt_note=note))
    reference = reference_of(models)
    for model in (m for m in models if m != reference):
        part = {**out, "metrics": out["metrics_by_model"][f"model_{model}"],
                "dynamic_metrics": out["dynamic_metrics_by_model"][f"model_{model}"]}  # fmt: skip
        print(compare_text(part, METRIC_EXPLANATIONS, MODEL_NAMES[reference], MODEL_NAMES[model]))
    return 0


def _compared_models(given: list[str]) -> list:
    """The --model values of `vti compare` (repeatable), each one of MODEL_CHOICES, at least two."""
    from vti.model.parameters import MODEL_CHOICES

    models = []
    for raw in given:
        match = [m for m in MODEL_CHOICES if str(m) == raw.strip().lower()]
        if not match:
            raise ParameterError(f"--model = {raw} is invalid: expected one of {', '.join(map(str, MODEL_CHOICES))}")
        models.append(match[0])
    models = list(dict.fromkeys(models))
    if len(models) < 2:
        raise ParameterError(
            f"--model = {' '.join(given)} is invalid: expected at least two different models to compare "
            "(give --model twice or more, e.g. --model 1 --model hertz)"
        )
    return models


def cmd_explore(args) -> int:
    from vti.explorer.startup import parse_port, parse_token, serve

    return serve(
        host=args.host,
        port=parse_port(args.port),
        token=parse_token("--token", args.token),
        presenter_token=parse_token("--presenter-token", args.presenter_token),
    )


def cmd_summary(args) -> int:
    result = Result.load(args.file)
    summary = result.summary()
    print(json.dumps(summary) if args.json else run_text(summary, result.scenario))
    return 0


def _add_run_limits(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("limits and progress")
    g.add_argument("--yes", action="store_true", help="start a run estimated above a minute or 1 GiB without asking")
    g.add_argument("--max-steps", metavar="N", help="refuse any run of more than N time steps [-] (for scripts)")
    g.add_argument("--progress", action="store_true", help="show a progress bar on stderr even when it is no terminal")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="vti",
        description="Freight vehicle–track interaction: a reduced 2D "
        "solver (Model 1 contact springs, Model 2 rigid contact) and its explorer.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="integrate a scenario and print its summary")
    add_scenario_options(run)
    run.add_argument("--out", metavar="FILE.npz", help="write the result (.npz with the parameters as JSON inside)")
    run.add_argument("--csv", metavar="FILE.csv", help="write the time histories as CSV")
    run.add_argument("--json", action="store_true", help="print one JSON object")
    run.add_argument(
        "--check-convergence",
        action="store_true",
        help="rerun at half the time step and at twice k and report how far the peak and minimum contact "
        "force move (relative to the static load) as estimated_error",
    )
    _add_run_limits(run)
    run.set_defaults(func=cmd_run)
    static = sub.add_parser("static", help="print the static solution with the vehicle at rest")
    add_scenario_options(static, dynamic=False)
    static.add_argument("--position-m", metavar="X", help="car-body centre x [m] (default: x0 = 25 m)")
    static.add_argument(
        "--shape-csv", metavar="FILE.csv", help="write the deflected rail shape y_r(x) [m] along the rail"
    )
    static.add_argument("--shape-points", metavar="N", help="points of that shape [-] (default 1501)")
    static.add_argument("--json", action="store_true", help="print one JSON object")
    static.set_defaults(func=cmd_static)
    compare = sub.add_parser("compare", help="run the contact models on one scenario and write a plotly HTML report")
    add_scenario_options(compare)
    for action in compare._actions:
        if action.dest == "model":  # repeatable here: the models to compare
            action.__class__, action.default = argparse._AppendAction, None
            action.help = (
                "a contact model to compare (1, 2, hertz), repeatable; default 1 and 2. The reference is "
                "Model 2 when it runs, else Hertz"
            )
    compare.add_argument("--report", required=True, metavar="FILE.html", help="HTML file to write (self-contained)")
    compare.add_argument("--figure2", action="store_true", help="also run the paper's Figure 2 check at 1 km/h")
    compare.add_argument(
        "--skip-s",
        default="0",
        metavar="T",
        help="leave the first T seconds (the start-up transient) out of the metrics [s] (default 0)",
    )
    compare.add_argument("--json", action="store_true", help="print one JSON object (metrics, wall times)")
    _add_run_limits(compare)
    compare.set_defaults(func=cmd_compare)
    explore = sub.add_parser("explore", help="start the browser explorer")
    explore.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    explore.add_argument("--port", default="8080", help="port in [0, 65535] (default 8080; 0: any free port)")
    explore.add_argument(
        "--token",
        metavar="SECRET",
        help="require SECRET in the page's address (?token=SECRET); 'auto' generates one and prints the address",
    )
    explore.add_argument(
        "--presenter-token",
        metavar="SECRET",
        help="only the page opened at /presenter/SECRET/ may change the scenario; others watch ('auto' generates one)",
    )
    explore.set_defaults(func=cmd_explore)
    summary = sub.add_parser("summary", help="print the summary of a saved result file")
    summary.add_argument("file", help="a .npz written by `vti run --out`")
    summary.add_argument("--json", action="store_true", help="print one JSON object")
    summary.set_defaults(func=cmd_summary)
    ground_command.register(sub, add_scenario_options, _prepare)
    add_sweep_parser(sub)
    return parser


def _quiet_broken_pipe() -> int:
    """The reader went away (`vti run --json | head -c1`): no traceback, and none at exit either."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return 1


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = args.func(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except ParameterError as error:
        typed = getattr(args, "typed", None) or Typed()
        print(f"vti: error: {typed.restate(error)}", file=sys.stderr)
        return 2
    except DivergenceError as error:
        print(f"vti: the solver diverged: {error}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("vti: interrupted; no output file was left half written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())


def scenario_only(args):
    """The scenario of parsed scenario options alone (what `vti sweep` builds each point from)."""
    return scenario_from_args(args)[0]

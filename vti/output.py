"""What `vti run`, `summary`, `static` and `compare` print as text: one scenario line, then tables.

Every table comes from `vti.tables.format_table`; every displacement is signed, upward positive,
and "most downward" is the most negative value.
"""

from __future__ import annotations

from vti.model.convergence import accuracy_sentence
from vti.model.parameters import Scenario
from vti.model.roughness import psd_names
from vti.tables import format_table, number

MAX_INTERVALS_SHOWN = 8


def scenario_line(
    scenario: Scenario,
    dt_s: float | None = None,
    steps: int | None = None,
    models: str | None = None,
    dt_note: str | None = None,
    static_at_m: float | None = None,
) -> str:
    """The whole scenario in one line: preset, model, k, dt, speed, travel, flat and roughness.

    `static_at_m`: a static solution with the car-body centre there (no motion, flat or roughness).
    """
    run, flat, rough = scenario.run, scenario.flat, scenario.roughness
    parts = [f"preset {scenario.name}", models or f"model {run.model}", f"k = {scenario.rail.n_harmonics}"]
    if static_at_m is not None:
        return "scenario: " + " | ".join([*parts, f"static, car-body centre at x = {static_at_m:.3f} m"])
    if dt_s is not None:
        note = dt_note or ("automatic" if run.dt_s is None else "given")
        parts.append(f"dt = {dt_s * 1e3:.4g} ms ({note})")
    if steps is not None:  # a str says it all (a two-rate run's steps taken and record rows)
        parts.append(steps if isinstance(steps, str) else f"{steps} steps")
    if run.speed_m_s > 0:
        parts += [f"V = {run.speed_kmh:.4g} km/h", f"travel {run.travel_m:g} m from x0 = {run.start_position_m:g} m"]
    else:
        parts.append(f"at rest for {run.rest_duration_s:g} s at x0 = {run.start_position_m:g} m")
    if scenario.package:
        parts.append(f"package {scenario.package}")
    for zone in scenario.zones:
        factors = ", ".join(f"{k.removesuffix('_factor')} ×{v:g}" for k, v in zone.factors.items())
        ramp = f", ramps {zone.ramp_m:g} m" if zone.ramp_m else ""
        parts.append(f"zone {zone.start_m:g}–{zone.end_m:g} m: {factors}{ramp}")
    for hanging in scenario.hanging_sleepers:
        parts.append(f"sleeper nearest {hanging.x_m:g} m hanging {hanging.gap_mm:g} mm above its ballast")
    if flat.depth_m > 0:
        path = "rolling centre path" if flat.rolling_for(run.model) else "radial loss"
        parts.append(
            f"flat {flat.depth_m * 1e3:g} mm on wheel {flat.wheel} ({flat.shape}, {path}, "
            f"first impact at {flat.first_impact_m:g} m)"
        )
    else:
        parts.append("no flat")
    if rough.profile.strip().lower() == "none":
        parts.append("no roughness")
    elif rough.profile.strip().lower() in psd_names():
        parts.append(f"roughness {rough.profile} seed {rough.seed}")
    else:
        parts.append(f"roughness from {rough.profile}")
    return "scenario: " + " | ".join(parts)


def run_text(summary: dict, scenario: Scenario) -> str:
    """`vti run` / `vti summary`: the scenario line, the per-wheel table, extremes, contact loss."""
    kn = lambda key: [number(v, 1e-3, 2) for v in summary[key]]
    wheels = format_table(
        ["wheel", "1", "2", "3", "4"],
        [
            ["peak contact force [kN]", *kn("contact_force_peak_N")],
            ["min contact force [kN]", *kn("contact_force_min_N")],
            ["static contact force [kN]", *kn("static_contact_force_N")],
        ],
    )
    loss = summary["contact_loss_time_s"]
    extremes = format_table(
        ["quantity (upward positive)", "value"],
        [
            ["most downward rail displacement [mm]", number(summary["rail_displacement_min_m"], 1e3)],
            ["most downward sleeper displacement [mm]", number(summary["sleeper_displacement_min_m"], 1e3)],
            ["most upward sleeper displacement [mm]", number(summary["sleeper_displacement_upward_max_m"], 1e3)],
            ["peak subgrade force [kN]", number(summary["subgrade_force_peak_N"], 1e-3, 2)],
            *[
                [
                    f"hanging sleeper {i + 1}: peak support force [kN], gap closed [%]",
                    f"{number(peak, 1e-3, 2)}, {100 * closed:.0f}",
                ]
                for i, (peak, closed) in enumerate(
                    zip(summary.get("hanging_support_force_peak_N", ()), summary.get("hanging_gap_closed_fraction", ()))
                )
            ],
            ["total time in flight (no contact) [ms]", number(loss, 1e3)],
            ["wall time [s]", number(summary["wall_time_s"])],
        ],
    )
    error = summary.get("estimated_error") or {}
    if "half_dt" in error:
        extremes += "\n\n" + format_table(
            ["convergence check (÷ static load)", "peak force", "min force"],
            [
                [f"{name.replace('_', ' ')} ({error[name]['dt_s'] * 1e3:.4g} ms, k = {error[name]['n_harmonics']})",
                 f"{100 * error[name]['peak_force_difference']:+.2f} %", f"{100 * error[name]['min_force_difference']:+.2f} %"]
                for name in ("half_dt", "double_k")
            ],
        )  # fmt: skip
    elif error:
        edges = error.get("rigid_edges")
        extremes += (
            f"\n\nestimated error (a priori, {error['time_scale']}): {100 * error['relative']:.2g} % of its period;"
            + (f" Model 2 at the flat's edges, from the rail's k: {100 * edges['relative']:.2g} % of the static load"
               + (f" (k ≥ {edges['n_harmonics_for_target']} for {100 * edges['target_relative']:.2g} %)"
                  if edges["relative"] > edges["target_relative"] else "") + ";"
               if edges else "")
            + " --check-convergence measures it"
        )  # fmt: skip
    if "limits" in error:
        extremes += f"\naccuracy: {accuracy_sentence(error['limits'])}"
    coarse, impact, ring = (summary.get(key) for key in ("coarse_dt_s", "impact_dt_s", "ring_down_dt_s"))
    notes = []
    if ring:  # the record's rows leave the contact mode to finer steps around the flat
        notes.append(f"the record's rows; {ring * 1e3:.4g} ms around the flat's passages")
    elif coarse:
        notes.append("automatic, around the flat's passages")
    if coarse:
        notes.append(f"{coarse * 1e3:.4g} ms elsewhere")
    if impact:
        notes.append(f"{impact * 1e3:.4g} ms over the impacts")
    if summary.get("turn_dt_s"):
        notes.append(f"{summary['turn_dt_s'] * 1e3:.4g} ms where the wheel's path turns")
    note = "; ".join(notes) or None
    steps = (
        summary["steps"]
        if not (coarse or impact)
        else f"{summary['time_steps_taken']} time steps over {summary['steps']} record rows"
    )
    out = [scenario_line(scenario, summary["dt_s"], steps, dt_note=note), wheels, "", extremes]
    intervals = summary["contact_loss_intervals"]
    if intervals:
        rows = [
            [
                str(i["wheel"]),
                f"{i['t_start_s']:.5f}",
                f"{i['t_end_s']:.5f}",
                number(i["t_end_s"] - i["t_start_s"], 1e3),
                number(i["min_force_N"], 1e-3, 1),
            ]
            for i in intervals[:MAX_INTERVALS_SHOWN]
        ]
        more = len(intervals) - MAX_INTERVALS_SHOWN
        title = f"loss of contact (P < 0) in {len(intervals)} interval(s)" + (
            f", the first {MAX_INTERVALS_SHOWN} shown" if more > 0 else ""
        )
        header = ["wheel", "start [s]", "end [s]", "duration [ms]", "min force [kN]"]
        out += ["", format_table(header, rows, title=title)]
        if scenario.run.model == 1:
            out.append("(Model 1's contact spring also pulls: P < 0 means the wheel would have left the rail)")
    return "\n".join(out)


def static_text(summary: dict, scenario: Scenario) -> str:
    """`vti static`: wheel table, then weights (the total includes the track's own) and extremes."""
    wheels = format_table(
        ["wheel", "1", "2", "3", "4"],
        [
            ["position [m]", *[number(v) for v in summary["x_wheels_m"]]],
            ["contact force [kN]", *[number(v, 1e-3) for v in summary["contact_force_N"]]],
            ["rail displacement [mm]", *[number(v, 1e3, 4) for v in summary["rail_displacement_under_wheels_m"]]],
        ],
    )
    weights = format_table(
        ["quantity", "value"],
        [
            ["sum of the wheel loads [kN]", number(sum(summary["contact_force_N"]), 1e-3)],
            ["vehicle weight [kN]", number(summary["vehicle_weight_N"], 1e-3)],
            ["track's own weight: rail, sleepers, ballast [kN]", number(summary["track_weight_N"], 1e-3)],
            ["total weight, vehicle + track [kN]", number(summary["total_weight_N"], 1e-3)],
            ["ground reaction [kN]", number(summary["ground_reaction_N"], 1e-3)],
            ["most downward rail displacement [mm]", number(summary["rail_displacement_min_m"], 1e3, 4)],
            ["most downward sleeper displacement [mm]", number(summary["sleeper_displacement_min_m"], 1e3, 4)],
        ],
    )
    return "\n".join([scenario_line(scenario, static_at_m=summary["x_car_m"]), wheels, "", weights])


def compare_text(out: dict, explanations: dict[str, str], reference_name: str, computed_name: str) -> str:
    """`vti compare`: which model is the reference, the scores raw and of the dynamic part, what each means."""
    raw, dynamic = out["metrics"], out["dynamic_metrics"]
    fmt = lambda v: "n/a" if v is None else f"{v:.4f}"
    rows = []
    for name, values in raw.items():
        if name.startswith("contact_force_dynamic"):
            continue
        dyn = dynamic.get(name, {})
        rows.append(
            [name]
            + [fmt(values[k]) for k in ("sg_magnitude", "sg_phase", "sg_combined", "nrms")]
            + [fmt(dyn.get("sg_combined")), fmt(dyn.get("nrms"))]
        )
    skip = out.get("skip_s") or 0.0
    span = f"over t >= {skip:g} s" if skip else "over the whole record (start-up transient included; see --skip-s)"
    head = f"{computed_name} scored against the reference {reference_name}, {span}"
    table = format_table(["output", "M", "P", "C", "nrms", "C dynamic", "nrms dynamic"], rows)
    notes = [f"  {key:<12s} {text}" for key, text in explanations.items()]
    notes.append(
        "  dynamic      the same scores of each signal minus its value at t = 0 (the static start): "
        "a constant offset between the models raises the raw score, not this one"
    )
    walls = format_table(
        ["run", "wall time [s]"], [[k.replace("_", " "), number(v)] for k, v in out["wall_time_s"].items()]
    )
    return "\n".join([head, table, "", "metrics (c = " + computed_name + ", m = the reference):", *notes, "", walls])

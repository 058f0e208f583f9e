"""Solver speed on the default pass: 40 m at 36 km/h (4 s simulated), 1 mm flat on wheel 1.

Prints one table row per (preset, model): k, degrees of freedom, record rows and the time steps
taken (long steps and substeps counted), the median wall
time of N runs (result assembly included, numba compilation excluded by a warm-up run; the rows'
runs taken in turn, so their ratios see the same machine), and
simulated seconds per wall second; then Model 2's cost relative to Model 1 on the same scenario.
Rows: each preset with Models 1, 2 and Hertz, each on its own automatic steps (the accuracy the
targets are met at), and Model 2 on Model 1's record step throughout (the per-step cost; on the
converged preset that run is not accurate: 14 % low on the peak at 36 km/h), the converged preset
with a soft spot and a transition (a heterogeneous track, the twisted foundation route), the same
with a hanging sleeper (1 mm gap), the uniform one on an under-ballast mat, and Hertz
on the explorer's default at 36 and 120 km/h. Targets: paper ≤ 50 ms; converged ≤ 300 ms; Model 2
and Hertz ≤ 1.5 × Model 1; a heterogeneous track ≤ 1.5 × the uniform one; Hertz default ≤ 0.5 s.

    python benchmarks/solver_bench.py [--runs 5] [--presets paper,converged]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # "one core": BLAS inside the kernel stays single-threaded
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402

from vti.model import build_system, preset, simulate  # noqa: E402
from vti.model.track import HangingSleeper, Zone  # noqa: E402


def time_rows(scenarios, runs: int) -> list[tuple[float, object]]:
    """(median wall, last result) of each scenario, its runs taken in turn with the others' (round
    robin), so that a ratio between two rows sees the same drift of this shared machine."""
    walls = [[] for _ in scenarios]
    results = [simulate(scenario) for scenario in scenarios]  # warm-up: numba cache load, page faults
    for _ in range(runs):
        for i, scenario in enumerate(scenarios):
            start = time.perf_counter()
            results[i] = simulate(scenario)
            walls[i].append(time.perf_counter() - start)
    return [(statistics.median(w), result) for w, result in zip(walls, results)]


def machine_reference_us(repeats: int = 2000) -> float:
    """Median time of one fixed (302×302)·(302×5) product [µs]: this shared machine's speed drifts
    by tens of per cent, so a table is only comparable with another next to this figure."""
    import numpy as np

    rng = np.random.default_rng(0)
    a, b = rng.random((302, 302)), rng.random((302, 5))
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        walls.append(time.perf_counter() - start)
    return statistics.median(walls) * 1e6


ZONES = (Zone(40.0, 46.0, {"subgrade_factor": 0.3}), Zone(60.0, 75.0, {"subgrade_factor": 4.0}, ramp_m=3.0))
HANGING = (HangingSleeper(50.0, 1.0),)  # every wheel passes over it during the 40 m
UBM = {"foundation.under_ballast_mat_stiffness_N_m": 30e6, "foundation.under_ballast_mat_damping_N_s_m": 23.87e3}


def scenarios(presets):
    """(label, preset, scenario) rows of the table."""
    base = {"flat.depth_mm": 1.0, "flat.wheel": 1, "run.speed_kmh": 36.0, "run.travel_m": 40.0}
    rows = []
    for name in presets:
        one = preset(name, {**base, "run.model": 1})
        dt = simulate(one).dt_s
        rows += [(name, "1", one), (name, "2", one.with_overrides({"run.model": 2})),
                 (name, "2 on 1's steps", one.with_overrides({"run.model": 2, "run.dt_s": dt})),
                 (name, "hertz", one.with_overrides({"run.model": "hertz"}))]  # fmt: skip
        if name == "converged":
            rows.append((name, "1 + zones", dataclasses.replace(one, zones=ZONES)))
            rows.append((name, "1 + zones + hang", dataclasses.replace(one, zones=ZONES, hanging_sleepers=HANGING)))
            rows.append((name, "1 + ubm", one.with_overrides(UBM)))
            rows.append((name, "hertz 120 km/h", one.with_overrides({"run.model": "hertz", "run.speed_kmh": 120})))
    return rows


def main(runs: int = 5, presets: tuple[str, ...] = ("paper", "converged")) -> list[dict]:
    reference_before = machine_reference_us()
    rows = []
    table = scenarios(presets)
    for (name, model, scenario), (wall, result) in zip(table, time_rows([row[2] for row in table], runs)):
        dofs = build_system(scenario).n_dofs - (4 if model.startswith("2") else 0)
        rows.append({"preset": name, "model": model, "k": scenario.rail.n_harmonics, "dofs": dofs,
                     "rows": result.steps, "steps": result.info.get("time_steps_taken", result.steps), "dt_s": result.dt_s, "median_wall_s": wall,
                     "sim_per_wall": result.t_s[-1] / wall})  # fmt: skip
    print(f"{'preset':10s} {'model':>15s} {'k':>4s} {'DOFs':>5s} {'rows':>6s} {'steps':>6s} {'median wall [ms]':>17s} "
          f"{'sim s / wall s':>15s}")  # fmt: skip
    for r in rows:
        print(f"{r['preset']:10s} {r['model']:>15s} {r['k']:4d} {r['dofs']:5d} {r['rows']:6d} {r['steps']:6d} "
              f"{r['median_wall_s'] * 1e3:17.1f} {r['sim_per_wall']:15.1f}")  # fmt: skip
    wall = {(r["preset"], r["model"]): r["median_wall_s"] for r in rows}
    for name in presets:
        one = wall[(name, "1")]
        on_ones = wall[(name, "2 on 1's steps")] / one
        print(f"{name}: Model 2 / Model 1 = {wall[(name, '2')] / one:.2f} (on Model 1's steps {on_ones:.2f}), "
              f"Hertz / Model 1 = {wall[(name, 'hertz')] / one:.2f}")  # fmt: skip
    if ("converged", "1 + zones") in wall:
        uniform = wall[("converged", "1")]
        for label in ("1 + zones", "1 + zones + hang", "1 + ubm"):
            print(f"converged: {label} / uniform (Model 1) = {wall[('converged', label)] / uniform:.2f}")
    print(
        f"machine reference, (302×302)·(302×5) product: {reference_before:.1f} µs before, "
        f"{machine_reference_us():.1f} µs after"
    )
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--presets", default="paper,converged")
    args = parser.parse_args()
    main(args.runs, tuple(args.presets.split(",")))

"""Two-rate stepping against the same run without long steps (a script, not a test).

For each Hertz (or Model 2) run of the table (converged preset, 40 m of travel) the automatic, two-rate run
(model/step_schedule.py) is compared with the run on the same fine and impact steps everywhere but
without long steps (`integrate(long_steps=False)`): the peak and minimum contact force (the
integration's, Result.contact_force_peak_N) and the largest difference of the whole force history, in % of
the static wheel load P0, and the largest difference of the force into the subgrade, in % of its
peak. Prints a markdown table.

    python benchmarks/two_rate_accuracy.py [--model hertz|2]
"""

from __future__ import annotations

import argparse
import dataclasses
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from vti.model import integrate, preset, simulate  # noqa: E402
from vti.model.track import Zone  # noqa: E402

UBM = {"foundation.under_ballast_mat_stiffness_N_m": 30e6, "foundation.under_ballast_mat_damping_N_s_m": 23.87e3}


def cases(model="hertz"):
    base = preset("converged", {"flat.depth_mm": 1.0, "run.travel_m": 40.0, "run.model": model, "run.speed_kmh": 36})
    if model == 2:  # the rigid contact takes neither a sharp flat nor a rough rail's long steps
        for v in (10, 36, 60, 120):
            yield f"{v} km/h, 1 mm flat", base.with_overrides({"run.speed_kmh": v})
        return
    for v in (10, 36, 120, 200):
        yield f"{v} km/h, 1 mm flat", base.with_overrides({"run.speed_kmh": v})
    yield "100 km/h, 3 mm flat", base.with_overrides({"run.speed_kmh": 100, "flat.depth_mm": 3})
    yield (
        "60 km/h, 2 mm haversine flat",
        base.with_overrides({"run.speed_kmh": 60, "flat.depth_mm": 2, "flat.shape": "haversine"}),
    )
    yield "100 km/h, FRA class 6 roughness", base.with_overrides({"run.speed_kmh": 100, "roughness.profile": "fra6"})
    yield "36 km/h, soft spot", dataclasses.replace(base, zones=(Zone(40.0, 46.0, {"subgrade_factor": 0.3}),))
    yield "36 km/h, under-ballast mat", base.with_overrides(UBM)


def row(label: str, scenario) -> str:
    two_rate = simulate(scenario)
    fine = integrate(scenario, long_steps=False)
    p0 = float(np.mean(two_rate.static_contact_force_N))
    f, f_ref = two_rate.contact_force_N, fine.contact_force_N
    peak = two_rate.contact_force_peak_N().max() - fine.contact_force_peak_N().max()
    low = two_rate.contact_force_lowest_N().min() - fine.contact_force_lowest_N().min()
    g, g_ref = two_rate.subgrade_force_N, fine.subgrade_force_N
    taken = two_rate.info.get("time_steps_taken", two_rate.steps)
    return (
        f"| {label} | {taken} / {two_rate.steps} | {peak / p0 * 100:+.3f} | "
        f"{low / p0 * 100:+.3f} | {np.abs(f - f_ref).max() / p0 * 100:.3f} | "
        f"{np.abs(g - g_ref).max() / np.abs(g_ref).max() * 100:.3f} |"
    )


def main(model="hertz") -> None:
    law = "Hertz" if model == "hertz" else f"Model {model}"
    print(
        f"| run ({law}, converged, 40 m) | steps taken / record rows | Δ peak [% P0] | Δ min [% P0] | "
        "max Δ force history [% P0] | max Δ subgrade force [% of its peak] |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for label, scenario in cases(model):
        print(row(label, scenario), flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default="hertz", choices=("hertz", "2"), help="the contact law (default hertz)")
    args = parser.parse_args()
    main("hertz" if args.model == "hertz" else 2)

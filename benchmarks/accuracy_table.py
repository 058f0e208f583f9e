"""How far the defaults are from the converged answer: peak and minimum contact force, over speeds and laws.

For each (law, speed) the converged preset's default run (its automatic steps: fine, long and the
impact's substeps; k = 300) over the flat's first impacts (1 mm flat, 5 m of travel) is compared
with a run whose every step is 4 times shorter (`integrate(refine=4)`) and with one at 2k. The
differences are relative to the static wheel load, the measure of the accuracy target (0.5 %); the
peak and minimum are the integration's own (`Result.contact_force_peak_N`), not the record's
samples. Extra rows: deeper flats and a rough rail.

    python benchmarks/accuracy_table.py [--speeds 5,10,36,100,200] [--models 1,2,hertz] [--no-extra]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

from vti.model import integrate, preset  # noqa: E402

EXTRA = (
    ("hertz", 100.0, {"flat.depth_mm": 3.0}),
    ("hertz", 60.0, {"flat.depth_mm": 2.0, "flat.shape": "sharp"}),
    ("hertz", 100.0, {"flat.depth_mm": 0.0, "roughness.profile": "fra4", "run.travel_m": 10.0}),
    ("hertz", 100.0, {"roughness.profile": "fra4"}),
    (1, 100.0, {"flat.depth_mm": 0.0, "roughness.profile": "fra4", "run.travel_m": 10.0}),
)


def extremes(result):
    return result.contact_force_peak_N().max(), result.contact_force_lowest_N().min()


def row(model, speed_kmh: float, overrides=None) -> dict:
    base = preset(
        "converged",
        {
            "run.model": model,
            "run.speed_kmh": speed_kmh,
            "run.travel_m": 5.0,
            "flat.depth_mm": 1.0,
            **(overrides or {}),
        },
    )
    default = integrate(base)
    peak, low = extremes(default)
    static = default.static_contact_force_N.mean()
    out = {"model": model, "speed_kmh": speed_kmh, "dt_s": default.dt_s, "peak_N": peak, "min_N": low}
    for name, run in (
        ("dt/4", lambda: integrate(base, refine=4)),
        ("2k", lambda: integrate(base.with_overrides({"rail.n_harmonics": 2 * base.rail.n_harmonics}))),
    ):
        p, m = extremes(run())
        out[name] = ((p - peak) / static, (m - low) / static)
    return out


def main(speeds, models, extra: bool) -> None:
    print(f"{'law':>6s} {'V [km/h]':>8s} {'case':>22s} {'dt [ms]':>8s} {'peak [kN]':>10s} {'min [kN]':>9s} "
          f"{'steps/4: Δpeak, Δmin [%]':>26s} {'2k: Δpeak, Δmin [%]':>22s}")  # fmt: skip
    cases = [(m, v, {}) for m in models for v in speeds] + (list(EXTRA) if extra else [])
    for model, speed, overrides in cases:
        r = row(model, speed, overrides)
        case = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in overrides.items()) or "1 mm flat"
        cells = [f"{100 * r[name][0]:+6.2f}, {100 * r[name][1]:+6.2f}" for name in ("dt/4", "2k")]
        print(f"{model!s:>6s} {speed:8.0f} {case[:22]:>22s} {r['dt_s'] * 1e3:8.3f} {r['peak_N'] / 1e3:10.1f} "
              f"{r['min_N'] / 1e3:9.1f} {cells[0]:>26s} {cells[1]:>22s}", flush=True)  # fmt: skip


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--speeds", default="5,10,36,100,200")
    parser.add_argument("--models", default="1,2,hertz")
    parser.add_argument("--no-extra", action="store_true")
    args = parser.parse_args()
    models = [int(m) if m.isdigit() else m for m in args.models.split(",")]
    main([float(v) for v in args.speeds.split(",")], models, not args.no_extra)

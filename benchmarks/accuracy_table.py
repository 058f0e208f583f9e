"""How far the defaults are from the converged answer: peak and minimum contact force, over speeds and laws.

For each (law, speed) the converged preset's default run (its automatic dt, k = 150) over the flat's
first impacts (1 mm flat, 5 m of travel) is compared with a refined run at dt/4 and with one at
k = 300 (the default dt). The differences are relative to the static wheel load, the measure of
the accuracy target (0.5 %); the refined-dt and refined-k columns are each a lower bound on the
error of the default in that direction.

    python benchmarks/accuracy_table.py [--speeds 5,10,36,100,200] [--models 1,2,hertz]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

from vti.model import preset, simulate  # noqa: E402


def extremes(result):
    return result.contact_force_N.max(), result.contact_force_N.min(), result.static_contact_force_N.mean()


def row(model, speed_kmh: float) -> dict:
    base = preset(
        "converged", {"run.model": model, "run.speed_kmh": speed_kmh, "run.travel_m": 5.0, "flat.depth_mm": 1.0}
    )
    default = simulate(base)
    peak, low, static = extremes(default)
    out = {"model": model, "speed_kmh": speed_kmh, "dt_s": default.dt_s, "peak_N": peak, "min_N": low}
    for name, overrides in (
        ("dt/4", {"run.dt_s": default.dt_s / 4}),
        ("k=300", {"run.dt_s": default.dt_s, "rail.n_harmonics": 300}),
    ):
        p, m, _ = extremes(simulate(base.with_overrides(overrides)))
        out[name] = ((p - peak) / static, (m - low) / static)
    return out


def main(speeds, models) -> None:
    print(f"{'law':>6s} {'V [km/h]':>8s} {'dt [ms]':>8s} {'peak [kN]':>10s} {'min [kN]':>9s} "
          f"{'dt/4: Δpeak, Δmin [%]':>24s} {'k=300: Δpeak, Δmin [%]':>24s}")  # fmt: skip
    for model in models:
        for speed in speeds:
            r = row(model, speed)
            cells = [f"{100 * r[name][0]:+6.2f}, {100 * r[name][1]:+6.2f}" for name in ("dt/4", "k=300")]
            print(f"{model!s:>6s} {speed:8.0f} {r['dt_s'] * 1e3:8.3f} {r['peak_N'] / 1e3:10.1f} {r['min_N'] / 1e3:9.1f} "
                  f"{cells[0]:>24s} {cells[1]:>24s}", flush=True)  # fmt: skip


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--speeds", default="5,10,36,100,200")
    parser.add_argument("--models", default="1,2,hertz")
    args = parser.parse_args()
    models = [int(m) if m.isdigit() else m for m in args.models.split(",")]
    main([float(v) for v in args.speeds.split(",")], models)

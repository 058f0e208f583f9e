"""Model 1 against Model 2 on one scenario, and the slow pass against the static shape (paper Figs. 2, 3).

Two checks of the paper, kept apart from plotting (`vti/charts.py` draws them):

- `compare_models`: both models on the same scenario and time base, each output scored with
  Model 2 (rigid contact) as the reference m (docs/model.md, comparison metric): Sprague & Geers
  M, P, C and the normalized RMS difference. Contact forces are scored raw and without their
  static load, because the shared static load hides most of the difference.
- `slow_vs_static`: one pass at 1 km/h, the rail shape sampled when the leading wheel passes
  given positions, against the static shape with the vehicle at rest at the same place.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .metrics import compare_signals, dynamic_part
from .parameters import Scenario
from .result import VEHICLE_DOFS, Result
from .simulate import simulate
from .static import static_solution
from .timestep import uniform_time_step

REFERENCE_MODEL = 2
_VEHICLE_OUTPUTS = ("theta_b2", "y_c", "theta_c", "y_b1", "y_b2")
_WHEEL_GROUPS = ("contact_force", "contact_force_dynamic", "rail_under")
OUTPUT_NAMES = _VEHICLE_OUTPUTS + tuple(f"{g}_w{i}" for g in _WHEEL_GROUPS for i in range(1, 5))
METRIC_NAMES = ("sg_magnitude", "sg_phase", "sg_combined", "nrms")


def output_signals(result: Result) -> dict[str, np.ndarray]:
    """Every compared output of one run by name (SI units: m, rad, N), each of shape (n_t,)."""
    signals = {name: result.vehicle[:, VEHICLE_DOFS.index(name)] for name in _VEHICLE_OUTPUTS}
    for w in range(4):
        force = result.contact_force_N[:, w]
        signals[f"contact_force_w{w + 1}"] = force
        signals[f"contact_force_dynamic_w{w + 1}"] = dynamic_part(force, result.static_contact_force_N[w])
        signals[f"rail_under_w{w + 1}"] = result.rail_under_wheels_m[:, w]
    return {name: signals[name] for name in OUTPUT_NAMES}


def compare_results(computed: Result, reference: Result, skip_s: float = 0.0) -> dict[str, dict[str, float]]:
    """{output: {sg_magnitude, sg_phase, sg_combined, nrms}} of `computed` against `reference`.

    `skip_s` leaves out the first seconds: both runs start from the static state, which is not
    an equilibrium of the moving system, and the start-up transient that follows (largest at
    high speed) can dominate the whole-record metrics. An output whose metric is undefined
    (a signal that is identically zero) gets NaN rather than aborting the whole comparison.
    """
    if not np.array_equal(computed.t_s, reference.t_s):
        raise ValueError(
            f"the two runs do not share a time base ({len(computed.t_s)} vs "
            f"{len(reference.t_s)} samples, dt {computed.dt_s:.4g} vs {reference.dt_s:.4g} s)"
        )
    keep = computed.t_s >= skip_s
    if keep.sum() < 2:
        raise ParameterError(
            f"skip_s = {skip_s!r} is invalid: expected less than the run's duration "
            f"{computed.t_s[-1]:.4g} s minus one step"
        )
    t = computed.t_s[keep]
    c_all, m_all = output_signals(computed), output_signals(reference)
    metrics = {}
    for name in OUTPUT_NAMES:
        try:
            metrics[name] = compare_signals(t, c_all[name][keep], m_all[name][keep])
        except ParameterError:
            metrics[name] = dict.fromkeys(METRIC_NAMES, math.nan)
    return metrics


MODEL_LABELS = {1: "Model 1", 2: "Model 2", "hertz": "Hertz"}


def model_key(model) -> str:
    """The JSON name of a model: model_1, model_2, model_hertz."""
    return f"model_{model}"


def reference_of(models) -> object:
    """The reference a comparison scores against: Model 2 when it runs, else Hertz, else the first."""
    for candidate in (REFERENCE_MODEL, "hertz"):
        if candidate in models:
            return candidate
    return models[0]


@dataclass(frozen=True)
class Comparison:
    """Several contact models on one scenario and time base; `metrics_by_model[model][output][metric]`
    scores each model against `reference`; `metrics` is the first compared model's (Model 1 against
    Model 2 by default)."""

    scenario: Scenario
    runs: dict  # model (1, 2, "hertz") → Result
    reference: object
    metrics_by_model: dict
    wall_time_s: dict[str, float]
    skip_s: float = 0.0  # metrics cover t >= skip_s

    @property
    def metrics(self) -> dict[str, dict[str, float]]:
        return next(iter(self.metrics_by_model.values()))

    @property
    def compared(self) -> list:
        """The models scored against the reference, in the order given."""
        return [m for m in self.runs if m != self.reference]

    @property
    def model_1(self) -> Result:
        return self.runs[1]

    @property
    def model_2(self) -> Result:
        return self.runs[2]

    @property
    def results(self) -> dict[str, Result]:
        """The runs keyed by display label, the form the chart builders take."""
        return {MODEL_LABELS[m]: r for m, r in self.runs.items()}

    def to_json_dict(self) -> dict:
        """What `vti compare --json` prints; NaN metrics become null so that the output is valid JSON."""

        def clean(metrics):
            return {
                out: {k: (None if math.isnan(v) else float(v)) for k, v in values.items()}
                for out, values in metrics.items()
            }

        return {
            "metrics": clean(self.metrics),
            "metrics_by_model": {model_key(m): clean(v) for m, v in self.metrics_by_model.items()},
            "models": [model_key(m) for m in self.runs],
            "wall_time_s": dict(self.wall_time_s),
            "reference": model_key(self.reference),
            "skip_s": self.skip_s,
            "scenario": self.scenario.to_dict(),
            "speed_kmh": self.scenario.run.speed_kmh,
        }


_warmed_up: set = set()


def _warm_up(scenario: Scenario, dt_s: float, models) -> None:
    """Run each model for two steps, once per process, so that loading the compiled kernels
    (~0.2 s on first use) is not charged to whichever model happens to run first."""
    if scenario.run.speed_m_s <= 0:
        return
    short = scenario.with_overrides({"run.travel_m": 2 * dt_s * scenario.run.speed_m_s})
    for model in [m for m in models if m not in _warmed_up]:
        simulate(short.with_overrides({"run.model": model}))
        _warmed_up.add(model)


def compared_scenarios(scenario: Scenario, models=(1, 2)) -> dict:
    """{model: scenario} with one shared time step: the scenario's `run.dt_s` if given, else the
    smallest of the models' automatic steps (each resolves its own contact mode)."""
    per_model = {model: scenario.with_overrides({"run.model": model}) for model in models}
    dt = scenario.run.dt_s or min(uniform_time_step(s) for s in per_model.values())
    return {model: s.with_overrides({"run.dt_s": dt}) for model, s in per_model.items()}


def compare_models(scenario: Scenario, skip_s: float = 0.0, warm_up: bool = True, models=(1, 2)) -> Comparison:
    """Run each of `models` on `scenario` (its `run.model` is ignored) on one time base and score
    every other model against the reference (`reference_of`) over t ≥ `skip_s` (`compare_results`)."""
    models = list(dict.fromkeys(models))
    if len(models) < 2:
        raise ParameterError(f"models = {models!r} is invalid: expected at least two different contact models")
    per_model = compared_scenarios(scenario, models)
    dt = next(iter(per_model.values())).run.dt_s
    if warm_up:
        _warm_up(per_model[models[0]], dt, models)
    runs = {model: simulate(s) for model, s in per_model.items()}
    reference = reference_of(models)
    metrics = {m: compare_results(runs[m], runs[reference], skip_s) for m in models if m != reference}
    return Comparison(
        scenario=scenario,
        runs=runs,
        reference=reference,
        metrics_by_model=metrics,
        skip_s=float(skip_s),
        wall_time_s={model_key(m): float(r.wall_time_s) for m, r in runs.items()},
    )


# ---------------------------------------------------------------------------------------- Figure 2
@dataclass(frozen=True)
class SlowVsStatic:
    """Rail shapes y_r(x) [m] of a slow pass and of the static solution at the same vehicle positions.

    ``x_m`` (n_x,); ``positions_m`` (n_p,) the leading-wheel positions asked for; ``x_car_m``
    (n_p,) the car-body centre at each sample; ``slow_m``, ``static_m`` (n_p, n_x);
    ``relative_difference`` (n_p,) max|slow − static| / max|static| per position.
    """

    scenario: Scenario
    x_m: np.ndarray
    positions_m: np.ndarray
    x_car_m: np.ndarray
    slow_m: np.ndarray
    static_m: np.ndarray
    relative_difference: np.ndarray
    wall_time_s: float

    @property
    def max_relative_difference(self) -> float:
        return float(self.relative_difference.max())


def slow_vs_static(
    scenario: Scenario,
    wheel_positions_m=(30.0, 45.0, 60.0),
    speed_kmh: float = 1.0,
    model: int = 1,
    lead_m: float = 1.0,
    n_x: int = 901,
) -> SlowVsStatic:
    """The paper's Figure 2: rail shape at `speed_kmh` as wheel 1 passes each position vs the static shape.

    One pass starts `lead_m` before the first position (the static start is not an equilibrium
    of the moving system, so its small transient is left to decay) and ends at the last one.
    The wheel flat and the roughness are removed, because the static solution has none.
    Cost: the automatic dt follows the contact mode, ~0.93 ms, so 35 m at 1 km/h is ~135 000
    steps: ~1 s with k = 10 (paper preset), several seconds and ~1.1 GB of history with k = 300.
    """
    positions = np.sort(np.asarray(wheel_positions_m, dtype=float))
    lead_offset = max(scenario.vehicle.wheel_offsets_m)  # w1 relative to the car-body centre
    x_car_targets = positions - lead_offset
    x0 = x_car_targets[0] - lead_m
    slow = scenario.with_overrides(
        {
            "run.speed_kmh": speed_kmh,
            "run.model": model,
            "flat.depth_m": 0.0,
            "roughness.profile": "none",
            "run.start_position_m": x0,
            "run.travel_m": float(x_car_targets[-1] - x0) + 1e-6,
        }
    )
    result = simulate(slow)
    start = time.perf_counter()
    x = np.linspace(0.0, slow.rail.length_m, n_x)
    x_car_run = result.x_wheels_m[:, 0] - lead_offset
    indices = [int(np.argmin(np.abs(x_car_run - target))) for target in x_car_targets]
    slow_shapes = np.array([result.rail_deflection(x, i) for i in indices])
    static_shapes = np.array([static_solution(slow, x_car_run[i], model=model).rail_deflection(x) for i in indices])
    scale = np.abs(static_shapes).max(axis=1)
    rel = np.abs(slow_shapes - static_shapes).max(axis=1) / scale
    return SlowVsStatic(
        scenario=slow,
        x_m=x,
        positions_m=positions,
        x_car_m=x_car_run[indices],
        slow_m=slow_shapes,
        static_m=static_shapes,
        relative_difference=rel,
        wall_time_s=result.wall_time_s + time.perf_counter() - start,
    )

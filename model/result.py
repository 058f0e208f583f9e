"""One run's outputs: histories, summary, `.npz` save/load (parameters as JSON inside), CSV export."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .contact_laws import HERTZ, contact_law
from .convergence import a_priori_error
from .errors import ParameterError
from .parameters import Scenario
from .rail_basis import rail_basis
from .result_file import ResultFileError, atomic_write, check_result_file, load_json_member

VEHICLE_DOFS = ("y_c", "theta_c", "y_b1", "theta_b1", "y_b2", "theta_b2", "y_w1", "y_w2", "y_w3", "y_w4")

# Arrays stored in the .npz; the names are a contract with users' scripts.
_ARRAYS = (
    "t_s",
    "x_wheels_m",
    "contact_force_N",
    "rail_under_wheels_m",
    "vehicle",
    "rail_coords",
    "sleeper_m",
    "ballast_m",
    "subgrade_force_N",
    "x_sleepers_m",
    "irregularity_m",
    "static_contact_force_N",
)
# absent from files of older versions
_OPTIONAL_ARRAYS = ("hanging_support_force_N", "contact_force_step_max_N", "contact_force_step_min_N")
# Shape of each array: t time samples, z rail coordinates, n sleepers (checked before loading).
_SHAPES = {
    "t_s": "t",
    "x_wheels_m": "t,4",
    "contact_force_N": "t,4",
    "rail_under_wheels_m": "t,4",
    "vehicle": "t,10",
    "rail_coords": "t,z",
    "sleeper_m": "t,n",
    "ballast_m": "t,n",
    "subgrade_force_N": "t,n",
    "x_sleepers_m": "n",
    "irregularity_m": "t,4",
    "static_contact_force_N": "4",
    "hanging_support_force_N": "t,h",
    "contact_force_step_max_N": "t,4",
    "contact_force_step_min_N": "t,4",
}


def result_path(path) -> Path:
    """Where `Result.save(path)` writes: `path`, with ``.npz`` appended unless it ends so."""
    path = Path(path)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def _zero_crossing(t: np.ndarray, force: np.ndarray, i: int) -> float:
    """Time where `force` crosses zero between samples i and i + 1 (linear interpolation)."""
    f0, f1 = force[i], force[i + 1]
    return float(t[i] + (t[i + 1] - t[i]) * (f0 / (f0 - f1))) if f0 != f1 else float(t[i])


def _scenario_and_info(path, data) -> tuple[Scenario, dict]:
    """The scenario and run info stored as JSON in a result file, refused clearly if they are not valid."""
    problem = f"FILE = {str(path)!r} is invalid: expected a result written by `vti run --out`"
    try:
        params = json.loads(load_json_member(path, data, "params_json"))
        info = json.loads(load_json_member(path, data, "info_json")) if "info_json" in data else {}
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{problem} (its parameters are not valid JSON: {exc})") from None
    if not isinstance(params, dict) or not isinstance(info, dict):
        raise ResultFileError(f"{problem} (its parameters are not a JSON object)")
    for key in ("dt_s", "steps", "wall_time_s"):
        if key in info and (isinstance(info[key], bool) or not isinstance(info[key], int | float)):
            raise ResultFileError(f"{problem} (info_json {key} = {info[key]!r} is not a number)")
    try:
        return Scenario.from_dict(params), info
    except ParameterError as exc:
        raise ResultFileError(f"{problem} (its parameters are refused: {exc})") from None
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise ResultFileError(f"{problem} (its parameters do not describe a scenario: {exc})") from None


_SCAN_STRIDE = 16  # rail_displacement_min_m: every this many rows are scanned along the whole rail
_SCAN_MARGIN = 0.03  # ... and, row by row, those within this fraction of the lowest value found


@dataclass
class Result:
    """Histories of one run, time along axis 0.

    Shapes (n_t time samples, N sleepers, n_z = 2 + 2k rail coordinates):
    ``t_s`` (n_t,); ``x_wheels_m``, ``contact_force_N`` (compression positive),
    ``rail_under_wheels_m``, ``irregularity_m`` (n_t, 4), wheels 1..4; ``vehicle`` (n_t, 10) in
    `VEHICLE_DOFS` order [m, rad]; ``rail_coords`` (n_t, n_z); ``sleeper_m``, ``ballast_m``,
    ``subgrade_force_N`` (n_t, N; force each ballast block sends into the subgrade, downward
    push positive); ``x_sleepers_m`` (N,); ``static_contact_force_N`` (4,) at the start position;
    ``hanging_support_force_N`` (n_t, n_h): each hanging sleeper's support force (upward on it).
    ``contact_force_step_max_N``, ``contact_force_step_min_N`` (n_t, 4): the largest and smallest
    contact force over the time steps that end after the previous sample and by this one. Over an
    impact the run takes several steps per sample (step_schedule.py) and the force peaks between
    samples: these give the peak and the minimum at the integration's resolution.
    Displacements are upward positive from the unloaded, weightless geometry (docs/model.md).
    """

    scenario: Scenario
    t_s: np.ndarray
    x_wheels_m: np.ndarray
    contact_force_N: np.ndarray
    rail_under_wheels_m: np.ndarray
    vehicle: np.ndarray
    rail_coords: np.ndarray
    sleeper_m: np.ndarray
    ballast_m: np.ndarray
    subgrade_force_N: np.ndarray
    x_sleepers_m: np.ndarray
    irregularity_m: np.ndarray
    static_contact_force_N: np.ndarray
    dt_s: float = 0.0
    steps: int = 0
    wall_time_s: float = 0.0
    info: dict = field(default_factory=dict)
    hanging_support_force_N: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (n_t, n_h)
    contact_force_step_max_N: np.ndarray | None = None  # (n_t, 4); None: contact_force_N (older files)
    contact_force_step_min_N: np.ndarray | None = None

    def __post_init__(self):
        if self.contact_force_step_max_N is None:
            self.contact_force_step_max_N = self.contact_force_N
        if self.contact_force_step_min_N is None:
            self.contact_force_step_min_N = self.contact_force_N

    def contact_force_peak_N(self) -> np.ndarray:
        """(4,) each wheel's largest contact force over the run, at the integration's resolution."""
        return self.contact_force_step_max_N.max(axis=0)

    def contact_force_lowest_N(self) -> np.ndarray:
        """(4,) each wheel's smallest contact force over the run, at the integration's resolution."""
        return self.contact_force_step_min_N.min(axis=0)

    # ------------------------------------------------------------------ derived quantities
    def rail_deflection(self, x_m, time_index=None) -> np.ndarray:
        """y_r(x, t) = φ(x)ᵀ z(t) [m]: shape (n_t, len(x)), or (len(x),) for one time index."""
        x = np.atleast_1d(np.asarray(x_m, dtype=float))
        phi = rail_basis(x, self.scenario.rail.length_m, self.scenario.rail.n_harmonics)
        coords = self.rail_coords if time_index is None else self.rail_coords[time_index]
        return coords @ phi.T

    @property
    def contact_loss(self) -> np.ndarray:
        """(n_t, 4) booleans: the wheel has left the rail (Model 1's spring pulls, P < 0; the Hertz
        wheel flies, its compression δ < 0 and P = 0; Model 2's constraint pulls, P < 0)."""
        return self._contact_measure() < 0

    def _contact_measure(self) -> np.ndarray:
        """What changes sign when a wheel leaves the rail: for Hertz its compression δ = y_r + r − y_w
        (P stays 0 in flight; δ crosses zero where the flight starts and ends), else the force."""
        if contact_law(self.scenario.run.model).code != HERTZ:
            return self.contact_force_N
        return self.rail_under_wheels_m + self.irregularity_m - self.vehicle[:, 6:10]

    def contact_loss_intervals(self) -> list[dict]:
        """Each interval of negative contact force: wheel, start and end time [s], duration [s], minimum force [N].

        Start and end are where P crosses zero, interpolated linearly between the samples on
        either side (the record's own ends where it starts or ends in flight), so an interval
        seen at one sample still has start < end and a duration of about one sample spacing.
        """
        t, force, intervals = self.t_s, self.contact_force_N, []
        measure = self._contact_measure()
        for w in range(force.shape[1]):
            lost = (measure[:, w] < 0).astype(np.int8)
            edges = np.flatnonzero(np.diff(np.concatenate([[0], lost, [0]])))
            for start, stop in zip(edges[::2], edges[1::2]):
                t_start = t[start] if start == 0 else _zero_crossing(t, measure[:, w], start - 1)
                t_end = t[stop - 1] if stop == len(t) else _zero_crossing(t, measure[:, w], stop - 1)
                intervals.append(
                    {
                        "wheel": w + 1,
                        "t_start_s": float(t_start),
                        "t_end_s": float(t_end),
                        "duration_s": float(t_end - t_start),
                        "min_force_N": float(force[start:stop, w].min()),
                    }
                )
        return intervals

    def impact_indices(self, threshold_of_static: float = 0.1, separation_s: float = 0.02) -> np.ndarray:
        """Time indices of the impacts: local maxima of the largest dynamic contact force over the
        wheels, (P − P_static)/P_static above `threshold_of_static`, at least `separation_s` apart
        (the strongest kept first), in time order."""
        static = np.where(self.static_contact_force_N > 0, self.static_contact_force_N, np.nan)
        d = np.nan_to_num(np.nanmax((self.contact_force_N - static) / static, axis=1), nan=-np.inf)
        if len(d) < 3:
            return np.zeros(0, dtype=int)
        peaks = np.flatnonzero((d[1:-1] >= d[:-2]) & (d[1:-1] > d[2:]) & (d[1:-1] > threshold_of_static)) + 1
        window = max(1, int(round(separation_s / max(self.dt_s, 1e-12))))
        kept: list[int] = []
        for i in peaks[np.argsort(-d[peaks])]:
            if all(abs(int(i) - k) >= window for k in kept):
                kept.append(int(i))
        return np.array(sorted(kept), dtype=int)

    def contact_loss_time_s(self) -> float:
        """Total time in flight: the length of the union of every wheel's loss intervals [s] (0 if none)."""
        spans = sorted((i["t_start_s"], i["t_end_s"]) for i in self.contact_loss_intervals())
        total, reach = 0.0, -np.inf
        for start, end in spans:
            total += max(0.0, end - max(start, reach))
            reach = max(reach, end)
        return float(total)

    def rail_displacement_min_m(self, n_points_per_bay: int = 4) -> float:
        """Most downward rail displacement anywhere along the rail over the run (on a grid of
        `n_points_per_bay` points per sleeper bay, and under the wheels).

        The whole grid at every row is a large product, so it is evaluated at every
        `_SCAN_STRIDE`-th row and, row by row, wherever the rail under a wheel or a scanned row comes
        within `_SCAN_MARGIN` of the lowest value found: the rows that can hold the minimum."""
        rail = self.scenario.rail
        n_x = int(rail.length_m / self.scenario.foundation.sleeper_spacing_m * n_points_per_bay) + 1
        phi = rail_basis(np.linspace(0.0, rail.length_m, n_x), rail.length_m, rail.n_harmonics)
        under = self.rail_under_wheels_m.min(axis=1) if self.rail_under_wheels_m.size else np.zeros(len(self.t_s))
        scanned = np.arange(0, len(self.t_s), _SCAN_STRIDE)
        low_scanned = (self.rail_coords[scanned] @ phi.T).min(axis=1)
        lowest = min(float(low_scanned.min(initial=np.inf)), float(under.min(initial=np.inf)))
        near = lowest - _SCAN_MARGIN * min(lowest, 0.0)  # within the margin above the lowest (lowest < 0)
        rows = set(np.flatnonzero(under <= near).tolist())
        for i in scanned[low_scanned <= near]:
            rows.update(range(max(0, i - _SCAN_STRIDE + 1), min(len(self.t_s), i + _SCAN_STRIDE)))
        rows = np.array(sorted(rows), dtype=int)
        for chunk in np.array_split(rows, max(1, len(rows) // 2000)):
            if chunk.size:
                lowest = min(lowest, float((self.rail_coords[chunk] @ phi.T).min()))
        return lowest

    def summary(self) -> dict:
        """Peak and minimum contact force per wheel, extremes, contact loss and timing (SI units).

        Displacements are signed, upward positive: ``*_min_m`` is the most downward value.
        ``sleeper_displacement_max_m`` is the largest magnitude |y_s| (kept for older scripts;
        ``sleeper_displacement_min_m`` is the signed, most downward one). ``contact_loss_time_s``
        is the total time in flight (any wheel with P < 0), null when no wheel loses contact. With
        hanging sleepers, ``hanging_support_force_peak_N`` and ``hanging_gap_closed_fraction`` give
        each one's largest support force and the share of the run its gap was closed. ``dt_s`` is
        the record's (and the fine) step; a two-rate run (step_schedule.py) also gives the long step
        it takes away from the flat, ``coarse_dt_s`` (null otherwise), the finer step it takes over
        each impact, ``impact_dt_s`` (null without), the finer one where a rolling wheel's path turns
        over the flat, ``turn_dt_s`` (null without), the step around the flat's passages where the
        record's rows leave the contact mode to it, ``ring_down_dt_s`` (null otherwise), and
        ``time_steps_taken``.
        """
        loss = self.contact_loss_intervals()
        run, flat, roughness = self.scenario.run, self.scenario.flat, self.scenario.roughness
        sleepers = self.sleeper_m if self.sleeper_m.size else np.zeros(1)
        out = {
            "scenario": self.scenario.name,
            "model": run.model,
            "speed_kmh": run.speed_kmh,
            "k": self.scenario.rail.n_harmonics,
            "n_harmonics": self.scenario.rail.n_harmonics,
            "travel_m": run.travel_m if run.speed_m_s > 0 else 0.0,
            "duration_s": float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else 0.0,
            "flat_depth_m": flat.depth_m,
            "flat_wheel": flat.wheel,
            "flat_shape": flat.shape,
            "roughness_profile": roughness.profile,
            "roughness_seed": roughness.seed,
            "contact_force_peak_N": [float(v) for v in self.contact_force_peak_N()],
            "contact_force_min_N": [float(v) for v in self.contact_force_lowest_N()],
            "static_contact_force_N": [float(v) for v in self.static_contact_force_N],
            "rail_displacement_min_m": self.rail_displacement_min_m(),
            "sleeper_displacement_max_m": float(np.abs(sleepers).max()),
            "sleeper_displacement_min_m": float(sleepers.min()),
            "sleeper_displacement_upward_max_m": float(sleepers.max()),
            "subgrade_force_peak_N": float(self.subgrade_force_N.max()) if self.subgrade_force_N.size else 0.0,
            "contact_loss": bool(loss),
            "contact_loss_time_s": self.contact_loss_time_s() if loss else None,
            "contact_loss_intervals": loss,
            "steps": int(self.steps),
            "dt_s": float(self.dt_s),
            "coarse_dt_s": self.info.get("coarse_dt_s"),
            "impact_dt_s": self.info.get("impact_dt_s"),
            "turn_dt_s": self.info.get("turn_dt_s"),
            "ring_down_dt_s": self.info.get("ring_down_dt_s"),
            "time_steps_taken": int(self.info.get("time_steps_taken", self.steps)),
            "estimated_error": self.info.get("estimated_error") or a_priori_error(self),
            "wall_time_s": float(self.wall_time_s),
        }
        if self.scenario.hanging_sleepers:
            supports = self.hanging_support_force_N
            out["hanging_support_force_peak_N"] = [float(v) for v in supports.max(axis=0)]
            out["hanging_gap_closed_fraction"] = [float(v) for v in (supports > 0).mean(axis=0)]
        return out

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> Path:
        """Write a `.npz` holding every history and ``params_json`` (the scenario) and ``info_json``.

        ``.npz`` is appended to a path without it (as numpy does). The write is atomic: a
        temporary file beside the target, renamed over it once complete.
        """
        return atomic_write(result_path(path), self.save_to)

    def save_to(self, file) -> None:
        """Write the `.npz` into an open binary `file` (what `save` does, without choosing the path)."""
        arrays = {name: getattr(self, name) for name in _ARRAYS + _OPTIONAL_ARRAYS}
        info = json.dumps({"dt_s": self.dt_s, "steps": self.steps, "wall_time_s": self.wall_time_s, **self.info})
        np.savez_compressed(file, **arrays, params_json=np.array(self.scenario.to_json()), info_json=np.array(info))

    @classmethod
    def load(cls, path) -> Result:
        """Read a file written by `save`, checked before any array is loaded (`result_file`)."""
        shapes = check_result_file(path, _SHAPES, _ARRAYS)
        with np.load(Path(path), allow_pickle=False) as data:
            scenario, info = _scenario_and_info(path, data)
            n_z, n_sleepers = shapes["rail_coords"][1], shapes["x_sleepers_m"][0]
            if n_z != scenario.rail.n_coords or n_sleepers != round(
                scenario.rail.length_m / scenario.foundation.sleeper_spacing_m
            ):
                raise ResultFileError(
                    f"FILE = {str(path)!r} is invalid: its arrays ({n_z} rail coordinates, {n_sleepers} sleepers) "
                    "do not match its own parameters"
                )
            arrays = {name: data[name] for name in _ARRAYS + _OPTIONAL_ARRAYS if name in data.files}
        dt, steps, wall = info.pop("dt_s", 0.0), info.pop("steps", 0), info.pop("wall_time_s", 0.0)
        return cls(scenario=scenario, dt_s=dt, steps=steps, wall_time_s=wall, info=info, **arrays)

    def to_csv(self) -> str:
        """Time histories as CSV text: time, wheel positions, contact forces, rail under wheels, vehicle DOFs."""
        header = (
            ["t_s"]
            + [f"x_w{i}_m" for i in range(1, 5)]
            + [f"P_w{i}_N" for i in range(1, 5)]
            + [f"y_rail_w{i}_m" for i in range(1, 5)]
            + [f"r_w{i}_m" for i in range(1, 5)]
            + [f"{n}_{'rad' if n.startswith('theta') else 'm'}" for n in VEHICLE_DOFS]
        )
        table = np.column_stack(
            [
                self.t_s,
                self.x_wheels_m,
                self.contact_force_N,
                self.rail_under_wheels_m,
                self.irregularity_m,
                self.vehicle,
            ]
        )
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(header)
        writer.writerows([[f"{v:.9g}" for v in row] for row in table])
        return buffer.getvalue()

"""Vertical irregularities at the four wheel–rail contacts (docs/model.md, "Irregularities").

r_i(t) = r_rail(x_wi(t)) − d_i(s(t)). Here r_rail is positive where the running surface stands
higher (a bump), and d_i >= 0 is the radial loss of wheel i at its contact point (a flat is a
dip). Model 2 differentiates r twice, so every piece returns analytic first and second
derivatives.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import ParameterError, require, require_positive
from .flat_trajectory import rolling_drop
from .parameters import Roughness, WheelFlat, flat_chord_length_m
from .roughness import generate_profile, psd_names

MAX_PLAUSIBLE_RAIL_IRREGULARITY_M = 0.05  # a CSV with larger |r| is probably not in metres
_MIN_SAMPLES = 4  # a not-a-knot cubic spline needs four points


# ---- Wheel flat ------------------------------------------------------------------------------


def _haversine(sigma, depth_m, chord_m, radius_m):
    """d = (D/2)(1 − cos(2πσ/L_f)): a worn, rounded flat, smooth in d and d′."""
    k = 2 * np.pi / chord_m
    half = depth_m / 2
    return half * (1 - np.cos(k * sigma)), half * k * np.sin(k * sigma), half * k**2 * np.cos(k * sigma)


def _sharp(sigma, depth_m, chord_m, radius_m):
    """d = D − (σ − L_f/2)²/(2R − D): the radial gap between the wheel's circle and a fresh flat's chord.

    This is a parabola that is exactly 0 at both edges (σ = 0 and σ = L_f) and D at the middle.
    The textbook form D − (σ − L_f/2)²/(2R) differs by a relative D/(2R) in curvature and would
    leave a step of D²/(2R) at each edge. The slope d′ jumps at the edges: that is the sharp edge.
    """
    denominator = 2 * radius_m - depth_m
    u = sigma - chord_m / 2
    return depth_m - u**2 / denominator, -2 * u / denominator, np.full_like(sigma, -2 / denominator)


_FLAT_SHAPES = {"haversine": _haversine, "sharp": _sharp}


def flat_radial_loss(s_m, flat: WheelFlat, radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radial loss d(s) >= 0 [m] of the flat wheel at its contact point, and dd/ds, d²d/ds².

    s is the wheel's rolled distance [m]. The flat's leading edge reaches the contact point at
    s = s0 (``flat.first_impact_m``) and again every 2πR. With σ = (s − s0) mod 2πR, d is the
    flat's shape (``flat.shape``: "haversine" or "sharp") for 0 <= σ <= L_f = 2·sqrt(2RD − D²),
    and 0 elsewhere and for s < s0. Vectorized over `s_m`. Depth 0 gives all zeros.
    """
    s = np.asarray(s_m, dtype=float)
    if flat.depth_m == 0:
        return np.zeros_like(s), np.zeros_like(s), np.zeros_like(s)
    require_positive("vehicle.wheel_radius_m", radius_m)
    chord_m = flat_chord_length_m(flat.depth_m, radius_m)
    sigma = np.mod(s - flat.first_impact_m, 2 * math.pi * radius_m)
    on_flat = (s >= flat.first_impact_m) & (sigma <= chord_m)
    values = _FLAT_SHAPES[flat.shape](sigma, flat.depth_m, chord_m, radius_m)
    return tuple(np.where(on_flat, v, 0.0) for v in values)


def flat_curvature_jump_1_m(flat: WheelFlat, radius_m: float) -> float:
    """|Δd″| at the radial flat's edges [1/m] (the haversine's (D/2)(2π/L_f)²; 0 without a flat)."""
    if flat.depth_m == 0:
        return 0.0
    return abs(float(flat_radial_loss(np.array([flat.first_impact_m]), flat, radius_m)[2][0]))


def flat_curvature_jumps_s(flat: WheelFlat, radius_m: float, speed_m_s: float, duration_s: float) -> np.ndarray:
    """Times in (0, duration_s] where the radial flat's d″ jumps: its two edges at every passage (the
    haversine's curvature is (D/2)(2π/L_f)² there, 0 off the flat). Sorted; empty without a flat."""
    if flat.depth_m == 0 or speed_m_s <= 0:
        return np.zeros(0)
    chord_m = flat_chord_length_m(flat.depth_m, radius_m)
    circumference = 2 * math.pi * radius_m
    n = int(math.floor((speed_m_s * duration_s - flat.first_impact_m) / circumference)) + 1
    starts = flat.first_impact_m + circumference * np.arange(max(n, 0))
    s = np.sort(np.concatenate([starts, starts + chord_m]))
    t = s / speed_m_s
    return t[(t > 0) & (t <= duration_s)]


# ---- Rail profile ----------------------------------------------------------------------------


def _sample_problem(x: np.ndarray, r: np.ndarray, where: list[str]) -> str | None:
    """What is wrong with samples (x, r), naming sample i as ``where[i]``, or None."""
    if x.ndim != 1 or x.shape != r.shape:
        return f"x and r must be 1-D arrays of equal length (got shapes {x.shape} and {r.shape})"
    if x.size < _MIN_SAMPLES:
        return f"it has {x.size} rows; at least {_MIN_SAMPLES} are needed for a cubic spline"
    bad = np.flatnonzero(~(np.isfinite(x) & np.isfinite(r)))
    if bad.size:
        return f"{where[bad[0]]} has a non-finite value (x = {x[bad[0]]}, r = {r[bad[0]]})"
    step = np.flatnonzero(np.diff(x) <= 0)
    if step.size:
        i = step[0] + 1
        return f"x is not strictly increasing at {where[i]} (x = {x[i]} m after {x[i - 1]} m)"
    return None


class RailProfile:
    """Rail irregularity r(x) [m] (positive up) through samples, with r′ and r″ from a cubic spline.

    Inside [x_m[0], x_m[-1]] a not-a-knot `CubicSpline` interpolates the samples. Outside that
    range r = r′ = r″ = 0, which is a step unless r vanishes at the ends. `rail_profile` builds
    profiles only from samples that cover the whole rail [0, l], so the solver never reads
    outside them.
    """

    def __init__(self, x_m, r_m, source: str = "samples"):
        x, r = np.asarray(x_m, dtype=float), np.asarray(r_m, dtype=float)
        problem = _sample_problem(x, r, [f"sample {i}" for i in range(x.size)])
        if problem:
            raise ParameterError(f"rail profile from {source} is invalid: {problem}")
        self.x_m, self.r_m, self.source = x, r, source
        spline = CubicSpline(x, r)
        self._splines = (spline, spline.derivative(1), spline.derivative(2))

    def __call__(self, x_m, derivative: int = 0) -> np.ndarray:
        """r(x) [m], r′(x) [-] or r″(x) [1/m] (``derivative`` = 0, 1, 2) at any array of x [m]."""
        require(derivative in (0, 1, 2), "derivative", derivative, "0, 1 or 2")
        x = np.asarray(x_m, dtype=float)
        inside = (x >= self.x_m[0]) & (x <= self.x_m[-1])
        return np.where(inside, self._splines[derivative](x), 0.0)

    def covers(self, start_m: float, end_m: float) -> bool:
        return self.x_m[0] <= start_m and self.x_m[-1] >= end_m

    def __repr__(self) -> str:
        return f"RailProfile({self.source}, {self.x_m.size} samples on [{self.x_m[0]:g}, {self.x_m[-1]:g}] m)"


def _csv_error(path: Path, problem: str) -> ParameterError:
    return ParameterError(f"roughness.profile = {str(path)!r} is invalid: {problem}")


def _read_csv(path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Rows x [m], r [m] of a two-column file (comma or whitespace; optional header; '#' comments)."""
    if not path.is_file():
        raise _csv_error(path, "no such file (expected a CSV file of two columns x [m], r [m])")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _csv_error(path, f"the file cannot be read as text ({exc})") from None
    rows, where, first = [], [], True
    for number, line in enumerate(text.splitlines(), start=1):
        content = line.split("#", 1)[0].strip()
        if not content:
            continue
        fields = content.replace(",", " ").split()
        try:
            if len(fields) != 2:
                raise ValueError
            rows.append((float(fields[0]), float(fields[1])))
            where.append(f"line {number}")
        except ValueError:
            if not first:
                raise _csv_error(path, f"line {number} is not two numbers x [m], r [m]: {content[:60]!r}") from None
        first = False
    values = np.array(rows, dtype=float).reshape(-1, 2)
    return values[:, 0], values[:, 1], where


def _csv_profile(path: Path, rail_length_m: float) -> RailProfile:
    x, r, where = _read_csv(path)
    problem = _sample_problem(x, r, where)
    if problem:
        raise _csv_error(path, problem)
    tolerance = 1e-9 * max(1.0, rail_length_m)
    if x[0] > tolerance or x[-1] < rail_length_m - tolerance:
        raise _csv_error(path, f"it covers x = [{x[0]:g}, {x[-1]:g}] m, not the whole rail [0, {rail_length_m:g}] m")
    worst = int(np.argmax(np.abs(r)))
    if abs(r[worst]) > MAX_PLAUSIBLE_RAIL_IRREGULARITY_M:
        raise _csv_error(
            path,
            f"|r| = {abs(r[worst]):g} m at {where[worst]} exceeds "
            f"{MAX_PLAUSIBLE_RAIL_IRREGULARITY_M} m, implausible for a rail (r must be in metres)",
        )
    return RailProfile(x, r, source=str(path))


def rail_profile(roughness: Roughness, rail_length_m: float) -> RailProfile | None:
    """The rail's irregularity for `roughness.profile`, covering [0, rail_length_m].

    The profile is one of: ``"none"`` → None; a stored PSD name (``fra1``..``fra6``,
    ``iso3095``) → a profile generated over the whole rail from ``roughness.seed`` in the band
    [wavelength_min_m, wavelength_max_m]; anything else → the path of a CSV file (x [m], r [m]).
    Names are matched case-insensitively and paths are relative to the working directory.
    A bad name or file raises a `ParameterError` that says what is wrong.
    """
    require_positive("rail.length_m", rail_length_m)
    key, names = roughness.profile.strip().lower(), psd_names()
    if key == "none":
        return None
    if key in names:
        x, r = generate_profile(
            key, roughness.seed, rail_length_m, roughness.wavelength_min_m, roughness.wavelength_max_m
        )
        return RailProfile(
            x,
            r,
            source=f"{key}, seed {roughness.seed}, wavelengths "
            f"{roughness.wavelength_min_m:g}-{roughness.wavelength_max_m:g} m",
        )
    path = Path(roughness.profile).expanduser()
    if not path.exists() and not path.suffix and len(path.parts) == 1:
        raise ParameterError(
            f"roughness.profile = {roughness.profile!r} is invalid: expected 'none', one of "
            f"{names}, or the path of a CSV file of two columns x [m], r [m]"
        )
    return _csv_profile(path, rail_length_m)


# ---- What the solver calls -------------------------------------------------------------------


def _flat_loss(flat: WheelFlat, radius_m: float, s_m, rolling: bool):
    return (rolling_drop if rolling else flat_radial_loss)(s_m, flat, radius_m)


def flat_drop_m(flat: WheelFlat, radius_m: float, speed_m_s: float, t_s, rolling: bool = False) -> np.ndarray:
    """The flat's drop at its wheel at times `t_s` (0 where the flat is not under it)."""
    return _flat_loss(flat, radius_m, speed_m_s * np.asarray(t_s, dtype=float), rolling)[0]


def wheel_irregularities(
    flat: WheelFlat,
    profile: RailProfile | None,
    radius_m: float,
    speed_m_s: float,
    t_s,
    x_wheels_m,
    rolling: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """r_i(t), ṙ_i(t), r̈_i(t) at the four contacts, each of shape (n_t, 4), wheels 1..4.

    r_i = r_rail(x_wi) − d_i(s), ṙ_i = V·(r_rail′(x_wi) − d_i′(s)), r̈_i = V²·(r_rail″(x_wi) − d_i″(s)),
    with s = V·t. Every wheel rolls the same distance from the start of the run, but only
    wheel ``flat.wheel`` carries the flat. `x_wheels_m` has shape (n_t, 4): the wheels'
    positions at times `t_s` (n_t,), which move at V. A single time may pass shape (4,).
    With `rolling` the flat enters as its wheel centre's drop (flat_trajectory.py), not as d(s).
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    x = np.asarray(x_wheels_m, dtype=float)
    if x.shape == (4,) and t.size == 1:
        x = x[None, :]
    if x.shape != (t.size, 4):
        raise ValueError(f"x_wheels_m must have shape (n_t, 4) = ({t.size}, 4), got {x.shape}")
    v = float(speed_m_s)
    if profile is None:
        r, r_dot, r_ddot = (np.zeros_like(x) for _ in range(3))
    else:
        r, r_dot, r_ddot = profile(x), v * profile(x, 1), v**2 * profile(x, 2)
    d, d_1, d_2 = _flat_loss(flat, radius_m, v * t, rolling)
    wheel = flat.wheel - 1
    r[:, wheel] -= d
    r_dot[:, wheel] -= v * d_1
    r_ddot[:, wheel] -= v**2 * d_2
    return r, r_dot, r_ddot

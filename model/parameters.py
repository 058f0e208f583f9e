"""Typed, immutable parameters of a vehicle–track scenario (SI units in every name).

One frozen dataclass per subsystem, validated on construction, so a bad number fails where
it is given, with its name and valid range, and never deep inside the solver. Symbols
follow Table 1 of the paper and `docs/model.md` (whose errata are noted where they apply).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field, fields, replace

from .errors import ParameterError, require, require_in_range, require_non_negative

GRAVITY_M_S2 = 9.81
MODEL_CHOICES = (1, 2, "hertz")  # run.model: 1 contact spring, 2 rigid contact, Hertz (contact_laws.py)
FLAT_TRAJECTORIES = ("auto", "radial", "rolling")
# Wheels stay this far from the rail's ends: the basis ties the end slopes, y'(0) = y'(l), and a real
# track continues there, so loads near an end are not represented (docs/model.md, Rail ends).
RAIL_END_CLEARANCE_M = 4.0


def _finite(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


# Bounds of every dimensional field, by the unit its name ends with (longest suffix first). They are
# wide (several decades around any real vehicle or track) and only keep out numbers that are no
# vehicle or track at all, which would otherwise overflow or fail far from where they were given.
FIELD_BOUNDS = {
    "_kg_m2": (1e-3, 1e9, "kg m²", "a pitch inertia"),
    "_N_m2": (1e3, 1e10, "N m²", "a bending stiffness"),
    "_N_s_m": (0.0, 1e9, "N s/m", "a damping coefficient"),
    "_kg_m": (1.0, 1e4, "kg/m", "a rail mass per length"),
    "_N_m": (1e3, 1e12, "N/m", "a stiffness"),
    "_kg": (1e-3, 1e7, "kg", "a mass"),
    "_m": (1e-3, 1e4, "m", "a length"),
}
WHEEL_RADIUS_BOUNDS_M = (0.1, 2.0)  # rail vehicles' wheels are 0.3–0.6 m
MAX_FLAT_DEPTH_PER_RADIUS = 0.1  # a flat deeper than 10 % of the radius is no longer a wheel
MAX_HARMONICS = 1_000_000
MIN_DT_S = 1e-7  # shorter steps would take millions of steps per metre and lose the step in round-off
MIN_TRAVEL_M = 1e-6


def field_bounds(name: str) -> tuple[float, float, str, str] | None:
    """(lo, hi, unit, what) for a field named with its unit, e.g. ``wheel_mass_kg`` → masses."""
    if name == "wheel_radius_m":
        return (*WHEEL_RADIUS_BOUNDS_M, "m", "a wheel radius")
    for suffix, bounds in FIELD_BOUNDS.items():
        if name.endswith(suffix):
            return bounds
    return None


def _check_bounds(obj, names: tuple[str, ...], low_zero: tuple[str, ...] = ()) -> None:
    """Each named field within `field_bounds` (fields in `low_zero` may also be 0: "none")."""
    group = type(obj).__name__.lower()
    for name in names:
        lo, hi, unit, what = field_bounds(name)
        lo = 0.0 if name in low_zero else lo
        require_in_range(f"{group}.{name}", getattr(obj, name), lo, hi, unit, f"{what} within the supported range")


@dataclass(frozen=True)
class Vehicle:
    """Half freight vehicle: car body, two bogies, four wheels (10 DOF, docs/model.md order)."""

    car_mass_kg: float = 38_800.0  # M_c
    car_pitch_inertia_kg_m2: float = 1.564933e6  # J_c, docs/model.md erratum 3 (Table 1 prints 1,564.933)
    car_to_front_bogie_m: float = 11.875  # l_rc
    car_to_rear_bogie_m: float = 11.875  # l_lc
    secondary_stiffness_N_m: float = 6.11e6  # K_s2
    secondary_damping_N_s_m: float = 90e3  # C_s2
    bogie_mass_kg: float = 1500.0  # M_b (half bogie; erratum 4: not the ballast M_b)
    bogie_pitch_inertia_kg_m2: float = 176.0  # J_b
    bogie_to_front_wheel_m: float = 0.625  # l_b1r = l_b2r
    bogie_to_rear_wheel_m: float = 0.625  # l_b1l = l_b2l
    primary_stiffness_N_m: float = 7.88e6  # K_s1
    primary_damping_N_s_m: float = 52.5e3  # C_s1
    wheel_mass_kg: float = 500.0  # M_w
    wheel_radius_m: float = 0.42  # R
    contact_stiffness_N_m: float = 5 * 7.88e6  # K_w = 5 K_s1 (Model 1)
    hertz_flexibility_m_N23: float | None = None  # G of the Hertz law; None: Zhai's 4.57e-8·R^−0.149

    def __post_init__(self):
        _check_bounds(self, tuple(f.name for f in fields(self) if f.name != "hertz_flexibility_m_N23"))
        if self.hertz_flexibility_m_N23 is not None:
            require(
                _finite(self.hertz_flexibility_m_N23) and 1e-11 <= self.hertz_flexibility_m_N23 <= 1e-6,
                "vehicle.hertz_flexibility_m_N23",
                self.hertz_flexibility_m_N23,
                "G in [1e-11, 1e-6] m/N^(2/3) (Zhai: 5.2e-8 for R = 0.42 m), or None for Zhai's value",
            )

    @property
    def total_mass_kg(self) -> float:
        return self.car_mass_kg + 2 * self.bogie_mass_kg + 4 * self.wheel_mass_kg

    @property
    def wheel_offsets_m(self) -> tuple[float, float, float, float]:
        """x of wheels 1..4 relative to the car-body centre (w1 leads)."""
        front, rear = self.car_to_front_bogie_m, -self.car_to_rear_bogie_m
        return (
            front + self.bogie_to_front_wheel_m,
            front - self.bogie_to_rear_wheel_m,
            rear + self.bogie_to_front_wheel_m,
            rear - self.bogie_to_rear_wheel_m,
        )


@dataclass(frozen=True)
class Rail:
    """Euler–Bernoulli rail of length l in 2 + 2k global interpolation functions."""

    mass_per_length_kg_m: float = 60.64  # m_r = ρA (Table 1; 7900·0.00767 = 60.59)
    bending_stiffness_N_m2: float = 6.62e6  # EI
    length_m: float = 90.0  # l
    n_harmonics: int = 10  # k (Table 1 calls it n)

    def __post_init__(self):
        _check_bounds(self, ("mass_per_length_kg_m", "bending_stiffness_N_m2", "length_m"))
        require(
            isinstance(self.n_harmonics, int)
            and not isinstance(self.n_harmonics, bool)
            and 1 <= self.n_harmonics <= MAX_HARMONICS,
            "rail.n_harmonics (k)",
            self.n_harmonics,
            f"an integer in [1, {MAX_HARMONICS}]",
            bounds=(1, MAX_HARMONICS),
            unit="",
        )

    @property
    def n_coords(self) -> int:
        return 2 + 2 * self.n_harmonics


LAYER_STIFFNESSES = ("under_sleeper_pad_stiffness_N_m", "under_ballast_mat_stiffness_N_m")


@dataclass(frozen=True)
class Foundation:
    """Discrete support under the rail: pads, sleepers, ballast blocks, shear links, subgrade."""

    pad_stiffness_N_m: float = 120e6  # K_p
    pad_damping_N_s_m: float = 75e3  # C_p
    sleeper_mass_kg: float = 118.5  # M_s (half sleeper)
    sleeper_spacing_m: float = 0.6  # l_s
    ballast_stiffness_N_m: float = 182e6  # K_b
    ballast_damping_N_s_m: float = 58.8e3  # C_b
    ballast_mass_kg: float = 739.0  # M_bl (half ballast block; erratum 4)
    subgrade_stiffness_N_m: float = 78.4e6  # K_sg
    subgrade_damping_N_s_m: float = 31.15e3  # C_sg
    shear_stiffness_N_m: float = 147e6  # K_sh
    shear_damping_N_s_m: float = 80e3  # C_sh
    # resilient layers (docs/model.md, Resilient layers): stiffness 0 means no layer
    under_sleeper_pad_stiffness_N_m: float = 0.0  # USP, in series between sleeper and ballast
    under_sleeper_pad_damping_N_s_m: float = 0.0  # its damper, in parallel with the pad's spring
    under_sleeper_pad_mass_kg: float = 3.5  # lumped at the pad's lower face (half sleeper)
    under_ballast_mat_stiffness_N_m: float = 0.0  # UBM, in series between ballast block and subgrade
    under_ballast_mat_damping_N_s_m: float = 0.0  # its damper, in parallel with the mat's spring
    under_ballast_mat_mass_kg: float = 20.0  # lumped at the mat's lower face (half block)

    def __post_init__(self):
        # shear links and resilient layers may be absent (0): the blocks then stand on the subgrade alone
        _check_bounds(self, tuple(f.name for f in fields(self)), low_zero=("shear_stiffness_N_m",) + LAYER_STIFFNESSES)

    @property
    def has_under_sleeper_pads(self) -> bool:
        return self.under_sleeper_pad_stiffness_N_m > 0

    @property
    def has_under_ballast_mat(self) -> bool:
        return self.under_ballast_mat_stiffness_N_m > 0

    def scaled(
        self, pad: float = 1.0, ballast: float = 1.0, subgrade: float = 1.0, shear: float = 1.0, foundation: float = 1.0
    ) -> Foundation:
        """A copy with stiffnesses multiplied by the given factors; `foundation` is the one factor on
        ballast and subgrade together, and multiplies with their own factors."""
        for name, factor in (
            ("pad", pad),
            ("ballast", ballast),
            ("subgrade", subgrade),
            ("shear", shear),
            ("foundation", foundation),
        ):
            require(
                math.isfinite(factor) and 0.01 <= factor <= 100,
                f"{name} stiffness factor",
                factor,
                "a number in [0.01, 100]",
            )
        return replace(
            self,
            pad_stiffness_N_m=self.pad_stiffness_N_m * pad,
            ballast_stiffness_N_m=self.ballast_stiffness_N_m * ballast * foundation,
            subgrade_stiffness_N_m=self.subgrade_stiffness_N_m * subgrade * foundation,
            shear_stiffness_N_m=self.shear_stiffness_N_m * shear,
        )


@dataclass(frozen=True)
class WheelFlat:
    """A flat of radial depth d on one wheel (docs/model.md, Irregularities); depth 0 means none."""

    depth_m: float = 0.0
    wheel: int = 1  # 1..4
    first_impact_m: float = 1.0  # s0: rolled distance at the first impact
    shape: str = "haversine"  # "haversine" | "sharp"
    trajectory: str = "auto"  # "radial": r = −d(s); "rolling": the wheel centre's path; auto: rolling for Hertz

    def __post_init__(self):
        require_non_negative("flat.depth_m", self.depth_m)
        require(self.wheel in (1, 2, 3, 4), "flat.wheel", self.wheel, "one of 1, 2, 3, 4")
        require_non_negative("flat.first_impact_m", self.first_impact_m)
        require(self.shape in ("haversine", "sharp"), "flat.shape", self.shape, "'haversine' or 'sharp'")
        require(
            self.trajectory in FLAT_TRAJECTORIES, "flat.trajectory", self.trajectory, "'auto', 'radial' or 'rolling'"
        )

    def rolling_for(self, model) -> bool:
        """Whether the flat enters as the rolling wheel centre's path for contact model `model`."""
        return self.trajectory == "rolling" or (self.trajectory == "auto" and model == "hertz")


@dataclass(frozen=True)
class Roughness:
    """Rail roughness: `none`, a named PSD (`fra1`..`fra6`, `iso3095`) with a seed, or a CSV file."""

    profile: str = "none"
    seed: int = 0
    wavelength_min_m: float = 0.1  # generated band (PSD profiles)
    wavelength_max_m: float = 30.0

    def __post_init__(self):
        require(
            isinstance(self.profile, str) and self.profile != "",
            "roughness.profile",
            self.profile,
            "'none', fra1..fra6, iso3095 or a path to a CSV file",
        )
        require(
            isinstance(self.seed, int) and 0 <= self.seed < 2**63,
            "roughness.seed",
            self.seed,
            "an integer in [0, 2^63)",
        )
        _check_bounds(self, ("wavelength_min_m", "wavelength_max_m"))
        require(
            self.wavelength_max_m > self.wavelength_min_m,
            "roughness.wavelength_max_m",
            self.wavelength_max_m,
            f"> wavelength_min_m = {self.wavelength_min_m}",
        )


@dataclass(frozen=True)
class Run:
    """How the vehicle moves and how the equations are integrated."""

    speed_m_s: float = 10.0  # V (36 km/h)
    start_position_m: float = 25.0  # x0: car-body centre at t = 0 (docs/model.md)
    travel_m: float = 40.0  # distance the car body covers
    dt_s: float | None = None  # None: chosen automatically
    model: int | str = 1  # 1: contact spring, 2: rigid contact, "hertz": Hertz (MODEL_CHOICES)
    gravity_m_s2: float = GRAVITY_M_S2
    rest_duration_s: float = 1.0  # simulated time of a run at rest (V = 0)

    def __post_init__(self):
        require_in_range("run.speed_m_s", self.speed_m_s, 0.0, 150.0, "m/s", "from rest up to 540 km/h")
        require_in_range("run.start_position_m", self.start_position_m, -1e6, 1e6, "m")
        if self.speed_m_s > 0:
            require_in_range("run.travel_m", self.travel_m, MIN_TRAVEL_M, 1e6, "m", "a distance the car body covers")
        else:
            require_non_negative("run.travel_m", self.travel_m)
        if self.dt_s is not None:
            require_in_range("run.dt_s", self.dt_s, MIN_DT_S, math.inf, "s", "or automatic")
        require(
            self.model in MODEL_CHOICES,
            "run.model",
            self.model,
            "1 (contact spring), 2 (rigid contact) or hertz (nonlinear, unilateral Hertz contact)",
            unit="",
        )
        require_in_range("run.gravity_m_s2", self.gravity_m_s2, 0.0, 100.0, "m/s²")
        require_in_range("run.rest_duration_s", self.rest_duration_s, 1e-3, 1e4, "s", "simulated time at V = 0")

    @property
    def speed_kmh(self) -> float:
        return self.speed_m_s * 3.6

    @property
    def duration_s(self) -> float:
        """Simulated time: the travel at speed V, or `rest_duration_s` for a vehicle at rest."""
        return self.travel_m / self.speed_m_s if self.speed_m_s > 0 else self.rest_duration_s


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs; `with_overrides` changes fields by dotted name."""

    vehicle: Vehicle = field(default_factory=Vehicle)
    rail: Rail = field(default_factory=Rail)
    foundation: Foundation = field(default_factory=Foundation)
    flat: WheelFlat = field(default_factory=WheelFlat)
    roughness: Roughness = field(default_factory=Roughness)
    run: Run = field(default_factory=Run)
    name: str = "custom"
    zones: tuple = ()  # track.Zone: factors on the foundation of the sleepers in [start, end)
    package: str | None = None  # the track-support package applied (None: the preset's own track)
    hanging_sleepers: tuple = ()  # track.HangingSleeper: sleepers whose support acts once a gap has closed

    def __post_init__(self):
        from .track import HangingSleeper, Zone

        object.__setattr__(self, "zones", tuple(self.zones))
        object.__setattr__(self, "hanging_sleepers", tuple(self.hanging_sleepers))
        for hanging in self.hanging_sleepers:
            require(isinstance(hanging, HangingSleeper), "hanging_sleepers", hanging, "track.HangingSleeper objects")
            require(
                0.0 <= hanging.x_m <= self.rail.length_m,
                "--hanging-sleeper X_M",
                hanging.x_m,
                f"a position on the rail [0, {self.rail.length_m:g}] m",
            )
        if self.hanging_sleepers:
            require(
                not self.foundation.has_under_sleeper_pads,
                "--hanging-sleeper",
                ", ".join(f"{h.x_m:g}:{h.gap_mm:g}" for h in self.hanging_sleepers),
                "a track without under-sleeper pads (a hanging sleeper on pads is not modelled)",
            )
        for zone in self.zones:
            require(isinstance(zone, Zone), "zones", zone, "track.Zone objects")
            require(
                zone.start_m < self.rail.length_m and zone.end_m > 0,
                "zone START_M:END_M",
                f"{zone.start_m:g}:{zone.end_m:g}",
                f"a range that overlaps the rail [0, {self.rail.length_m:g}] m",
            )
        n_sleepers = round(self.rail.length_m / self.foundation.sleeper_spacing_m)
        require(
            n_sleepers >= 2,
            "foundation.sleeper_spacing_m",
            self.foundation.sleeper_spacing_m,
            f"at most half the rail length ({self.rail.length_m / 2} m)",
        )
        radius = self.vehicle.wheel_radius_m
        require_in_range(
            "flat.depth_m",
            self.flat.depth_m,
            0.0,
            MAX_FLAT_DEPTH_PER_RADIUS * radius,
            "m",
            f"at most {MAX_FLAT_DEPTH_PER_RADIUS:.0%} of the wheel radius {radius:g} m; real flats are a few mm deep",
        )
        if self.flat.depth_m > 0:
            chord = flat_chord_length_m(self.flat.depth_m, radius)
            limit = 2 * math.pi * radius - chord
            require(
                self.flat.first_impact_m <= limit,
                "flat.first_impact_m",
                self.flat.first_impact_m,
                f"0 <= s0 <= 2πR − L_f = {limit:.4f} m (so that s0 is the first impact)",
            )
        require(
            not (self.run.model == 2 and self.flat.shape == "sharp" and self.flat.depth_m > 0),
            "flat.shape",
            self.flat.shape,
            "'haversine' with run.model = 2: the rigid contact differentiates r twice, and a "
            "sharp edge's slope jump would be an infinite impact force",
        )
        require(
            not (self.run.model == 2 and self.flat.rolling_for(2) and self.flat.depth_m > 0),
            "flat.trajectory",
            self.flat.trajectory,
            "'radial' or 'auto' with run.model = 2: a rolling wheel's centre path has kinks where it "
            "lands on the flat's far side, which a rigid contact would meet with an infinite force",
        )
        offsets = self.vehicle.wheel_offsets_m
        x_start, x_end = self.run.start_position_m, self.run.start_position_m + self.run.travel_m
        lo, hi = min(offsets), max(offsets)
        clear = RAIL_END_CLEARANCE_M
        require(
            hi - lo < self.rail.length_m - 2 * clear,
            "vehicle wheel span (wheel 1 to wheel 4)",
            hi - lo,
            f"a span [m] less than rail.length_m − 2 × {clear:g} m = {self.rail.length_m - 2 * clear:g} m: this vehicle "
            f"does not fit on the rail with {clear:g} m to spare at each end (lengthen the rail or shorten the vehicle)",
        )
        require(
            x_start + lo >= clear and x_start + hi <= self.rail.length_m - clear,
            "run.start_position_m",
            x_start,
            f"[{clear - lo:.3f}, {self.rail.length_m - clear - hi:.3f}] m so that every wheel starts at least "
            f"{clear:g} m from the rail's ends (docs/model.md, Rail ends)",
        )
        require(
            x_end + hi <= self.rail.length_m - clear,
            "run.travel_m",
            self.run.travel_m,
            f"<= {self.rail.length_m - clear - hi - x_start:.3f} m so that the leading wheel stays at least "
            f"{clear:g} m from the rail's far end (docs/model.md, Rail ends)",
        )

    def with_overrides(self, overrides: dict | None = None, **kwargs) -> Scenario:
        """A copy with fields replaced by dotted name, e.g. ``{"run.speed_m_s": 20, "rail.n_harmonics": 150}``.

        A few derived names are accepted too: ``run.speed_kmh``, ``flat.depth_mm``.
        """
        items = dict(overrides or {}, **kwargs)
        parts = {f.name: getattr(self, f.name) for f in fields(self)}
        changes: dict[str, dict] = {}
        for dotted, value in items.items():
            group, _, name = dotted.partition(".")
            if dotted == "run.speed_kmh":
                name, value = "speed_m_s", float(value) / 3.6
            elif dotted == "flat.depth_mm":
                name, value = "depth_m", float(value) / 1000
            if group not in parts or not dataclasses.is_dataclass(parts[group]):
                raise ParameterError(
                    f"unknown parameter group {group!r} in {dotted!r}: expected one of "
                    f"{[g for g in parts if dataclasses.is_dataclass(parts[g])]}"
                )
            known = {f.name: f for f in fields(parts[group])}
            if name not in known:
                raise ParameterError(f"unknown parameter {dotted!r}: {group} has {sorted(known)}")
            changes.setdefault(group, {})[name] = _coerce(dotted, value, known[name].type)
        new_parts = {g: replace(parts[g], **c) for g, c in changes.items()}
        return replace(self, **new_parts)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        groups = {
            "vehicle": Vehicle,
            "rail": Rail,
            "foundation": Foundation,
            "flat": WheelFlat,
            "roughness": Roughness,
            "run": Run,
        }
        from .track import HangingSleeper, Zone

        kwargs = {g: groups[g](**data[g]) for g in groups if g in data}
        zones = tuple(Zone(**z) for z in data.get("zones", ()))
        hanging = tuple(HangingSleeper(**h) for h in data.get("hanging_sleepers", ()))
        return cls(
            name=data.get("name", "custom"),
            zones=zones,
            package=data.get("package"),
            hanging_sleepers=hanging,
            **kwargs,
        )


def flat_chord_length_m(depth_m: float, radius_m: float) -> float:
    """L_f = 2·sqrt(2Rd − d²): chord of a flat of radial depth d on a wheel of radius R."""
    return 2.0 * math.sqrt(max(2 * radius_m * depth_m - depth_m**2, 0.0))


def _coerce(dotted: str, value, annotation: str):
    """Turn CLI strings and numbers into the field's type, with a clear error."""
    kind = str(annotation)
    try:
        if kind == "int":
            if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
                return int(value)
            as_float = float(value)
            if as_float != int(as_float):
                raise ValueError
            return int(as_float)
        if kind == "float":
            return float(value)
        if kind == "float | None":
            return None if value in (None, "auto", "none", "") else float(value)
        if kind == "str":
            return str(value)
        if kind == "int | str":  # run.model: 1, 2 or a name
            text = str(value).strip().lower()
            return int(float(text)) if text.replace(".", "", 1).isdigit() else text
    except (TypeError, ValueError, OverflowError):
        valid = {"int": "a finite integer", "float": "a finite number", "float | None": "a finite number or auto"}
        expected = valid.get(kind, kind)
        raise ParameterError(
            f"{dotted} = {value!r} is invalid: expected {expected}", name=dotted, value=value, valid=expected
        ) from None
    return value

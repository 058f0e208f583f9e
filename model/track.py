"""The track's properties sleeper by sleeper: the uniform `Foundation` with zones applied.

A zone multiplies chosen foundation parameters of the sleepers in [start, end) by factors,
optionally ramping linearly from 1 over `ramp_m` inside each end of the zone (a transition,
e.g. a bridge approach). Zones multiply where they overlap. The shear links between blocks
i and i + 1 take the factor at their midpoint, the two end ties the factor at the rail ends.
Everything downstream (matrices, the stepper) reads these arrays, never the scalars, so a
heterogeneous track is the same code path as a uniform one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .errors import ParameterError, require

# zone factor name → the Foundation field(s) it scales
ZONE_FACTORS = {
    "pad_factor": ("pad_stiffness_N_m",),
    "pad_damping_factor": ("pad_damping_N_s_m",),
    "ballast_factor": ("ballast_stiffness_N_m",),
    "ballast_damping_factor": ("ballast_damping_N_s_m",),
    "subgrade_factor": ("subgrade_stiffness_N_m",),
    "subgrade_damping_factor": ("subgrade_damping_N_s_m",),
    "shear_factor": ("shear_stiffness_N_m",),
    "shear_damping_factor": ("shear_damping_N_s_m",),
    "sleeper_mass_factor": ("sleeper_mass_kg",),
    "ballast_mass_factor": ("ballast_mass_kg",),
    "under_sleeper_pad_factor": ("under_sleeper_pad_stiffness_N_m",),
    "under_sleeper_pad_damping_factor": ("under_sleeper_pad_damping_N_s_m",),
    "under_ballast_mat_factor": ("under_ballast_mat_stiffness_N_m",),
    "under_ballast_mat_damping_factor": ("under_ballast_mat_damping_N_s_m",),
}
FACTOR_RANGE = (0.01, 100.0)


@dataclass(frozen=True)
class Zone:
    """Factors on the foundation parameters of the sleepers with x in [start_m, end_m)."""

    start_m: float
    end_m: float
    factors: dict = field(default_factory=dict)  # name in ZONE_FACTORS → factor [-]
    ramp_m: float = 0.0

    def __post_init__(self):
        require(
            math.isfinite(self.start_m) and math.isfinite(self.end_m) and self.end_m > self.start_m,
            "zone START_M:END_M",
            f"{self.start_m}:{self.end_m}",
            "finite positions with END_M > START_M [m]",
        )
        require(bool(self.factors), "zone factors", self.factors, f"at least one of {sorted(ZONE_FACTORS)}")
        for name, value in self.factors.items():
            require(name in ZONE_FACTORS, "zone factor", name, f"one of {sorted(ZONE_FACTORS)}")
            lo, hi = FACTOR_RANGE
            require(
                isinstance(value, int | float) and math.isfinite(value) and lo <= value <= hi,
                f"zone {name}",
                value,
                f"a number in [{lo:g}, {hi:g}]",
            )
        require(
            math.isfinite(self.ramp_m) and 0 <= self.ramp_m <= (self.end_m - self.start_m) / 2,
            "zone ramp_m",
            self.ramp_m,
            f"0 <= ramp_m <= half the zone length ({(self.end_m - self.start_m) / 2:g} m)",
        )

    def weight(self, x_m: np.ndarray) -> np.ndarray:
        """How much of the zone applies at x: 1 inside, 0 outside, linear over the ramps."""
        x = np.asarray(x_m, dtype=float)
        inside = (x >= self.start_m) & (x < self.end_m)
        if self.ramp_m <= 0:
            return inside.astype(float)
        ramp = np.minimum(x - self.start_m, self.end_m - x) / self.ramp_m
        return np.where(inside, np.clip(ramp, 0.0, 1.0), 0.0)

    def factor_at(self, name: str, x_m: np.ndarray) -> np.ndarray:
        factor = self.factors.get(name)
        if factor is None:
            return np.ones_like(np.asarray(x_m, dtype=float))
        return 1.0 + (factor - 1.0) * self.weight(x_m)

    @classmethod
    def parse(cls, text: str) -> Zone:
        """`START_M:END_M:NAME=VALUE[,NAME=VALUE…]` (the `--zone` option), `ramp_m=R` among the names."""
        head, sep, assignments = text.partition(":")
        end, sep2, assignments = assignments.partition(":")
        if not (sep and sep2 and assignments):
            raise ParameterError(
                f"--zone = {text!r} is invalid: expected START_M:END_M:NAME=VALUE[,NAME=VALUE…], "
                "e.g. 40:46:subgrade_factor=0.3"
            )
        values = {}
        for item in assignments.split(","):
            name, eq, value = item.partition("=")
            try:
                values[name.strip()] = float(value)
            except ValueError:
                raise ParameterError(f"--zone = {text!r} is invalid: {item!r} is not NAME=NUMBER") from None
            if not eq:
                raise ParameterError(f"--zone = {text!r} is invalid: {item!r} is not NAME=NUMBER")
        try:
            start, stop = float(head), float(end)
        except ValueError:
            raise ParameterError(f"--zone = {text!r} is invalid: START_M and END_M must be numbers [m]") from None
        ramp = values.pop("ramp_m", 0.0)
        return cls(start_m=start, end_m=stop, factors=values, ramp_m=ramp)

    def to_dict(self) -> dict:
        return {"start_m": self.start_m, "end_m": self.end_m, "factors": dict(self.factors), "ramp_m": self.ramp_m}


MAX_HANGING_GAP_MM = 20.0


@dataclass(frozen=True)
class HangingSleeper:
    """The sleeper nearest `x_m` hangs `gap_mm` above its ballast: its support (the ballast spring and
    damper) acts only once the gap has closed, and never pulls (docs/model.md, Hanging sleepers)."""

    x_m: float
    gap_mm: float

    def __post_init__(self):
        require(math.isfinite(self.x_m), "--hanging-sleeper X_M", self.x_m, "a finite position [m]")
        require(
            math.isfinite(self.gap_mm) and 0.0 <= self.gap_mm <= MAX_HANGING_GAP_MM,
            "--hanging-sleeper GAP_MM",
            self.gap_mm,
            f"a gap in [0, {MAX_HANGING_GAP_MM:g}] mm",
        )

    @property
    def gap_m(self) -> float:
        return self.gap_mm * 1e-3

    def sleeper_index(self, x_sleepers_m: np.ndarray) -> int:
        return int(np.argmin(np.abs(np.asarray(x_sleepers_m) - self.x_m)))

    @classmethod
    def parse(cls, text: str) -> HangingSleeper:
        """`X_M:GAP_MM` (the `--hanging-sleeper` option)."""
        x, sep, gap = text.partition(":")
        try:
            if not sep:
                raise ValueError
            x_m, gap_mm = float(x), float(gap)
        except ValueError:
            raise ParameterError(
                f"--hanging-sleeper = {text!r} is invalid: expected X_M:GAP_MM, e.g. 45:1.5 (the sleeper nearest "
                "45 m hangs 1.5 mm above the ballast)"
            ) from None
        return cls(x_m=x_m, gap_mm=gap_mm)

    def to_dict(self) -> dict:
        return {"x_m": self.x_m, "gap_mm": self.gap_mm}


@dataclass(frozen=True)
class SleeperProperties:
    """Foundation coefficients per sleeper (N,) and per shear link (N + 1,: block i−1 to i)."""

    x_m: np.ndarray
    pad_stiffness_N_m: np.ndarray
    pad_damping_N_s_m: np.ndarray
    sleeper_mass_kg: np.ndarray
    ballast_stiffness_N_m: np.ndarray
    ballast_damping_N_s_m: np.ndarray
    ballast_mass_kg: np.ndarray
    subgrade_stiffness_N_m: np.ndarray
    subgrade_damping_N_s_m: np.ndarray
    shear_stiffness_N_m: np.ndarray  # (N + 1,): link j joins block j − 1 and block j (−1, N: fixed)
    shear_damping_N_s_m: np.ndarray
    under_sleeper_pad_stiffness_N_m: np.ndarray  # 0 everywhere: no under-sleeper pads
    under_sleeper_pad_damping_N_s_m: np.ndarray
    under_sleeper_pad_mass_kg: np.ndarray
    under_ballast_mat_stiffness_N_m: np.ndarray  # 0 everywhere: no under-ballast mat
    under_ballast_mat_damping_N_s_m: np.ndarray
    under_ballast_mat_mass_kg: np.ndarray

    @property
    def n(self) -> int:
        return len(self.x_m)

    # The properties below are asked for several times per run (the set-up's stages each decide on
    # them), so each is computed once: the arrays are not changed after construction.
    @cached_property
    def has_under_sleeper_pads(self) -> bool:
        return bool(np.any(self.under_sleeper_pad_stiffness_N_m > 0))

    @cached_property
    def has_under_ballast_mat(self) -> bool:
        return bool(np.any(self.under_ballast_mat_stiffness_N_m > 0))

    def is_uniform(self) -> bool:
        """Every sleeper, block and inner link alike (the end ties may differ only with the inner links)."""
        return self._uniform

    def is_mirror_symmetric(self) -> bool:
        """Unchanged by the mirror i ↔ N − 1 − i (and of the links j ↔ N − j)."""
        return self._mirror_symmetric

    @cached_property
    def _uniform(self) -> bool:
        return all(
            np.all(a == a[0]) for a in (getattr(self, name) for name in self.__dataclass_fields__ if name != "x_m")
        )

    @cached_property
    def _mirror_symmetric(self) -> bool:
        return all(
            np.array_equal(a, a[::-1])
            for a in (getattr(self, name) for name in self.__dataclass_fields__ if name != "x_m")
        )


def sleeper_properties(foundation, x_sleepers_m: np.ndarray, length_m: float, zones=()) -> SleeperProperties:
    """The per-sleeper arrays of `foundation` with `zones` applied."""
    x = np.asarray(x_sleepers_m, dtype=float)
    x_links = np.concatenate([[0.0], (x[:-1] + x[1:]) / 2, [length_m]]) if len(x) else x
    values = {}
    for name in SleeperProperties.__dataclass_fields__:
        if name == "x_m":
            continue
        at = x_links if name.startswith("shear") else x
        array = np.full(len(at), float(getattr(foundation, name)))
        for zone in zones:
            for factor_name, fields in ZONE_FACTORS.items():
                if name in fields:
                    array = array * zone.factor_at(factor_name, at)
        values[name] = array
    return SleeperProperties(x_m=x, **values)

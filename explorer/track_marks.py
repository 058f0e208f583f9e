"""What the drawn track shows besides its displacements, and the track's colours (defined here only).

- **Zones** (a soft spot, a transition): a bed under the ballast (the subgrade) is tinted sleeper by
  sleeper by that sleeper's subgrade stiffness over the package's own, as the model computes it
  (`track.sleeper_properties`): sand for softer, steel blue for stiffer, graded in `TINT_LEVELS` steps on
  a log scale up to a factor of `FULL_TINT_FACTOR` (or its inverse), so a ramp shows as a graded tint.
- **A hanging sleeper**: the ballast top under it is where the sleeper would rest on it,
  `min(y_s, y_bl − g)` (docs/model.md, Hanging sleepers: the support acts once y_s − y_bl ≤ −g), so the
  void between sleeper and ballast, `max(0, y_s − y_bl + g)`, is drawn × the exaggeration as a magenta
  block under the sleeper, hidden while the sleeper rests on its ballast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vti.model.track import sleeper_properties

TRACK_COLORS = {"rails": (165, 170, 180), "sleepers": (150, 140, 128), "ballast": (110, 102, 90)}
SOFT_TINT = (226, 184, 80)  # sand: a softer subgrade than the package's
STIFF_TINT = (60, 150, 225)  # steel blue: a stiffer one
VOID_COLOR = (235, 20, 150)  # magenta: the void under a hanging sleeper
FULL_TINT_FACTOR = 4.0  # a factor of 4 (or 1/4) and beyond is tinted fully
TINT_LEVELS = 8  # tint steps on each side of the untinted 1


def subgrade_factors(scenario, x_sleepers_m) -> np.ndarray:
    """Each sleeper's subgrade stiffness over the package's own (1 outside every zone), (N,)."""
    f = scenario.foundation
    props = sleeper_properties(f, x_sleepers_m, scenario.rail.length_m, scenario.zones)
    return props.subgrade_stiffness_N_m / f.subgrade_stiffness_N_m


def tint_levels(factors) -> np.ndarray:
    """Tint level per sleeper (N,) int: 0 untinted, −TINT_LEVELS fully soft … +TINT_LEVELS fully stiff."""
    u = np.log(np.asarray(factors, float)) / math.log(FULL_TINT_FACTOR)
    return np.round(TINT_LEVELS * np.clip(u, -1.0, 1.0)).astype(int)


def tint_color(level: int) -> tuple[int, int, int]:
    """The ballast colour at a tint level (sRGB)."""
    target = SOFT_TINT if level < 0 else STIFF_TINT
    w = min(abs(int(level)), TINT_LEVELS) / TINT_LEVELS
    base = np.asarray(TRACK_COLORS["ballast"], float)
    return tuple(int(v) for v in np.round((1 - w) * base + w * np.asarray(target, float)))


def factor_color(factor: float) -> tuple[int, int, int]:
    """The colour a sleeper with this subgrade factor gets (the legend's bar)."""
    return tint_color(int(tint_levels([factor])[0]))


@dataclass(frozen=True)
class HangingMarks:
    """The hanging sleepers of a result: their sleeper indices (h,) and gaps [m] (h,)."""

    indices: tuple = ()
    gaps_m: tuple = ()

    @classmethod
    def of(cls, result) -> HangingMarks:
        hanging = getattr(result.scenario, "hanging_sleepers", ())
        return cls(
            tuple(h.sleeper_index(result.x_sleepers_m) for h in hanging),
            tuple(h.gap_m for h in hanging),
        )


def ballast_top_m(sleeper_m, block_m, gap_m):
    """Height of the ballast top under a hanging sleeper (same reference as the sleeper bottom's
    displacement): the sleeper bottom once the gap has closed, else the block's displacement − gap."""
    return np.minimum(sleeper_m, np.asarray(block_m) - gap_m)


def void_m(sleeper_m, block_m, gap_m):
    """The open void under a hanging sleeper [m] (0 while it rests on its ballast)."""
    return np.asarray(sleeper_m) - ballast_top_m(sleeper_m, block_m, gap_m)

"""The Run tab's Track folder: the package, a second package to compare with, and what varies along
the track (a soft spot, a transition, a hanging sleeper), and their mapping to the model's objects.

The mapping functions are pure: they read a `controls.ControlValues` and return the model's own
`Zone` and `HangingSleeper` objects, which check their values themselves (a refusal is the model's
`ParameterError`, shown verbatim in the page). Every slider's range is enforced a second time on the
server by `client_values.ClientValueGate` before any of this runs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import lru_cache

import viser

from vti.model import ParameterError, load_preset
from vti.model.errors import require
from vti.model.packages import apply_package, package_names
from vti.model.track import HangingSleeper, Zone

NO_PACKAGE = "none"
SOFT_SPOT_LENGTH_M = 6.0
POSITION_MAX_M = 80.0  # the sliders' reach: the wagon's wheels run over about 12–78 m of the 90 m rail


@lru_cache(maxsize=1)
def package_choices() -> tuple[str, ...]:
    """The packages this version can run (a package needing fields it lacks is left out)."""
    base = load_preset("converged").scenario
    usable = []
    for name in package_names():
        try:
            apply_package(base, name)
        except ParameterError:
            continue
        usable.append(name)
    return tuple(usable)


def soft_spot_zones(values) -> tuple:
    """The soft spot the controls ask for, as a zone (none at x = 0)."""
    if values.soft_spot_x_m <= 0:
        return ()
    half = SOFT_SPOT_LENGTH_M / 2
    return (
        Zone(values.soft_spot_x_m - half, values.soft_spot_x_m + half, {"subgrade_factor": values.soft_spot_factor}),
    )


def transition_zones(values, rail_length_m: float) -> tuple:
    """The transition the controls ask for (none at x = 0): the subgrade factor from its start to the
    rail's end, ramped in linearly over `transition_ramp_m` (a bridge or culvert approach).

    The zone ends one ramp length beyond the rail, so its far ramp (a `Zone` ramps inside both ends)
    lies off the track and only the approach ramp is on it.
    """
    if values.transition_x_m <= 0:
        return ()
    ramp = values.transition_ramp_m
    require(
        ramp <= rail_length_m - values.transition_x_m,
        "Transition ramp [m]",
        ramp,
        f"at most the track beyond the transition's start ({rail_length_m - values.transition_x_m:g} m)",
    )
    factors = {"subgrade_factor": values.transition_factor}
    return (Zone(values.transition_x_m, rail_length_m + ramp, factors, ramp_m=ramp),)


def hanging_sleepers(values) -> tuple:
    """The hanging sleeper the controls ask for (none when its position or its gap is 0)."""
    if values.hanging_sleeper_x_m <= 0 or values.hanging_gap_mm <= 0:
        return ()
    return (HangingSleeper(values.hanging_sleeper_x_m, values.hanging_gap_mm),)


def track_words(values) -> str:
    """The track's variations in a few words ("soft spot at 45 m, …"), or "" for a uniform track."""
    parts = []
    if values.soft_spot_x_m > 0:
        parts.append(f"soft spot at {values.soft_spot_x_m:g} m (subgrade ×{values.soft_spot_factor:g})")
    if values.transition_x_m > 0:
        parts.append(
            f"transition from {values.transition_x_m:g} m (subgrade ×{values.transition_factor:g}, "
            f"ramp {values.transition_ramp_m:g} m)"
        )
    if hanging_sleepers(values):
        parts.append(f"hanging sleeper at {values.hanging_sleeper_x_m:g} m ({values.hanging_gap_mm:g} mm gap)")
    return ", ".join(parts)


class TrackFolder:
    """The Track folder's widgets (`gui_` handles); `read` and `pairs` map them to `ControlValues` fields."""

    def __init__(self, gui: viser.GuiApi, initial):
        with gui.add_folder("Track", expand_by_default=True):
            self.gui_package = gui.add_dropdown(
                "Track package",
                package_choices(),
                initial_value=initial.package,
                hint="Track-support package (assets/packages/, each value with its source).",
            )
            self.gui_versus = gui.add_dropdown(
                "Compare with",
                (NO_PACKAGE, *package_choices()),
                initial_value=initial.versus_package,
                hint="A second package on the same pass: the Ground chart shows both and the insertion loss.",
            )
            self.gui_spot_x = gui.add_slider(
                "Soft spot at [m]",
                min=0.0,
                max=POSITION_MAX_M,
                step=1.0,
                initial_value=initial.soft_spot_x_m,
                hint=f"Centre of a {SOFT_SPOT_LENGTH_M:g} m stretch of softer subgrade (0: none). "
                "The bed under its ballast is tinted in the 3D view.",
            )
            self.gui_spot_factor = gui.add_slider(
                "Soft spot subgrade ×",
                min=0.05,
                max=1.0,
                step=0.05,
                initial_value=initial.soft_spot_factor,
                hint="Subgrade stiffness factor inside the soft spot.",
            )
            self.gui_transition_x = gui.add_slider(
                "Transition at [m]",
                min=0.0,
                max=POSITION_MAX_M,
                step=1.0,
                initial_value=initial.transition_x_m,
                hint="Start of a change of subgrade stiffness that lasts to the rail's end, e.g. a bridge "
                "approach (0: none). The bed under its ballast is tinted, graded over the ramp.",
            )
            self.gui_transition_factor = gui.add_slider(
                "Transition subgrade ×",
                min=0.25,
                max=10.0,
                step=0.25,
                initial_value=initial.transition_factor,
                hint="Subgrade stiffness factor beyond the ramp (4: a stiff bridge or culvert; below 1: softer).",
            )
            self.gui_transition_ramp = gui.add_slider(
                "Transition ramp [m]",
                min=0.0,
                max=20.0,
                step=0.5,
                initial_value=initial.transition_ramp_m,
                hint="Length over which the factor changes linearly from 1 (0: an abrupt step).",
            )
            self.gui_hanging_x = gui.add_slider(
                "Hanging sleeper at [m]",
                min=0.0,
                max=POSITION_MAX_M,
                step=0.5,
                initial_value=initial.hanging_sleeper_x_m,
                hint="The sleeper nearest this position hangs above its ballast (0: none). "
                "The void is drawn in the 3D view at the exaggeration.",
            )
            self.gui_hanging_gap = gui.add_slider(
                "Hanging gap [mm]",
                min=0.0,
                max=5.0,
                step=0.1,
                initial_value=initial.hanging_gap_mm,
                hint="The void under the hanging sleeper: its ballast supports it only once the gap has closed "
                "(0: supported).",
            )
        self.inputs = (
            self.gui_package,
            self.gui_versus,
            self.gui_spot_x,
            self.gui_spot_factor,
            self.gui_transition_x,
            self.gui_transition_factor,
            self.gui_transition_ramp,
            self.gui_hanging_x,
            self.gui_hanging_gap,
        )

    def read(self, read: Callable) -> dict:
        """The folder's `ControlValues` fields; `read(handle)` gives a handle's (possibly proposed) value."""
        return {
            "package": read(self.gui_package),
            "versus_package": read(self.gui_versus),
            "soft_spot_x_m": float(read(self.gui_spot_x)),
            "soft_spot_factor": float(read(self.gui_spot_factor)),
            "transition_x_m": float(read(self.gui_transition_x)),
            "transition_factor": float(read(self.gui_transition_factor)),
            "transition_ramp_m": float(read(self.gui_transition_ramp)),
            "hanging_sleeper_x_m": float(read(self.gui_hanging_x)),
            "hanging_gap_mm": float(read(self.gui_hanging_gap)),
        }

    def pairs(self, values) -> Iterator[tuple]:
        """(handle, value) for setting the folder to `values`."""
        yield self.gui_package, values.package
        yield self.gui_versus, values.versus_package
        yield self.gui_spot_x, values.soft_spot_x_m
        yield self.gui_spot_factor, values.soft_spot_factor
        yield self.gui_transition_x, values.transition_x_m
        yield self.gui_transition_factor, values.transition_factor
        yield self.gui_transition_ramp, values.transition_ramp_m
        yield self.gui_hanging_x, values.hanging_sleeper_x_m
        yield self.gui_hanging_gap, values.hanging_gap_mm

"""One frame of the explorer as data: what a solved run needs per frame, and the frame itself.

`PreparedResult` holds what is computed once per solve (basis matrices at the drawing stations,
display offsets, gap sizes, the exaggeration limit, colour references); `compute_frame` turns a
time index into a `FrameState` (bone heights, poses, arrows, colours, label), pure numpy, so the
playback thread computes frames and viser's event loop only sends them (`scene.TrackScene.apply`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .scene_geometry import deflection_colors, rail_basis_at, track_compressions, track_layout
from .track_marks import HangingMarks, subgrade_factors, tint_levels, void_m
from .track_skins import track_bone_heights
from .vehicle_geometry import (
    CAR_HEIGHT_M,
    VehicleFrame,
    VehicleLayout,
    exaggeration_limit,
    force_arrows,
    force_ratio_colors,
    spring_ends,
    vehicle_display_offsets,
    vehicle_frame,
)

FORCE_M_PER_N = 1.0 / 100e3  # 1 m of arrow per 100 kN
BONE_STEP_M = 0.0025  # drawn bone heights are rounded to 2.5 mm: a bone that moved less sends nothing
LABEL_ABOVE_ROOF_M = 0.15  # the legend's and label's frame sits this far above the highest drawn roof


@dataclass(frozen=True)
class GhostRail:
    """The previous run's rail, drawn faint beside the near rail at the same time (the 3D ghost)."""

    result: object
    phi_stations: np.ndarray  # (n_stations, n_z) of the previous run's rail

    @classmethod
    def build(cls, result, mesh) -> GhostRail:
        return cls(result, rail_basis_at(result, mesh.x_stations_m))

    def heights(self, t_s: float, exaggeration: float) -> np.ndarray | None:
        """Drawn bone heights at time `t_s`, or None when the previous run did not last that long."""
        t = self.result.t_s
        if not t[0] <= t_s <= t[-1]:
            return None
        j = int(np.clip(np.searchsorted(t, t_s), 0, len(t) - 1))
        return np.round(exaggeration * (self.phi_stations @ self.result.rail_coords[j]) / BONE_STEP_M) * BONE_STEP_M


@dataclass
class PreparedResult:
    """A Result plus the per-solve data its frames need (built off the playback thread)."""

    result: object
    label: str
    phi_stations: np.ndarray  # (n_stations, n_z)
    phi_sleepers: np.ndarray  # (N, n_z)
    offsets: np.ndarray  # vehicle display offsets (10,)
    compressions: tuple
    color_min_m: float
    color_max_m: float
    layout: VehicleLayout
    static_force_N: np.ndarray  # (4,) contact force at rest, the reference of the force colours
    exaggeration_limit: float
    car_rise_m: float  # largest rise of the car roof over the run, before × exag (keeps labels above it)
    subgrade_max_N: float  # largest force into the subgrade under any sleeper: the top of the strip's scale
    tint_levels: np.ndarray  # (N,) the ballast tint of each sleeper (track_marks: zones)
    hanging: HangingMarks  # the hanging sleepers' indices and gaps
    ghost: GhostRail | None = field(default=None)  # the previous run's rail, if there was one

    @classmethod
    def build(cls, result, label: str, mesh) -> PreparedResult:
        layout = VehicleLayout.from_vehicle(result.scenario.vehicle)
        offsets = vehicle_display_offsets(result)
        q = np.asarray(result.vehicle, float) + offsets
        rise = float(np.max(q[:, 0] + layout.car_length_m / 2 * np.abs(q[:, 1]), initial=0.0))
        hanging = HangingMarks.of(result)
        return cls(
            result=result,
            label=label,
            phi_stations=rail_basis_at(result, mesh.x_stations_m),
            phi_sleepers=rail_basis_at(result, result.x_sleepers_m),
            offsets=offsets,
            compressions=track_compressions(result, hanging=hanging),
            color_min_m=float(min(result.rail_under_wheels_m.min(), result.sleeper_m.min())),
            color_max_m=0.0,
            layout=layout,
            static_force_N=_static_force_N(result),
            exaggeration_limit=exaggeration_limit(result, layout),
            car_rise_m=max(rise, 0.0),
            subgrade_max_N=float(np.max(np.abs(getattr(result, "subgrade_force_N", 0.0)), initial=1.0)),
            tint_levels=tint_levels(subgrade_factors(result.scenario, result.x_sleepers_m)),
            hanging=hanging,
        )

    def drawn_exaggeration(self, requested: float) -> float:
        return min(float(requested), self.exaggeration_limit)


@dataclass(frozen=True)
class FrameState:
    """Everything one frame draws; applied as a whole, so a browser never sees half of it."""

    index: int
    exaggeration: float
    track_bones: dict  # skin name -> drawn bone heights (B,)
    ground_z: float
    vehicle: VehicleFrame
    spring_bones: np.ndarray  # (24, 3)
    arrows: np.ndarray
    arrow_colors: np.ndarray
    wheel_colors: np.ndarray  # (4, 3)
    label: str
    label_position: tuple
    strip_colors: np.ndarray | None = None  # (N, 3) sRGB when the force strip is shown
    ghost_rail: np.ndarray | None = None  # the previous run's drawn rail bone heights, when shown
    void_bones: np.ndarray | None = None  # (2,) the hanging void's top (sleeper bottom) and bottom, drawn


def exaggeration_text(requested: float, drawn: float) -> str:
    if drawn < requested - 1e-9:
        return f"vertical displacements ×{drawn:.0f} (limited from ×{requested:g}: no body may meet another)"
    return f"vertical displacements ×{drawn:g}"


def compute_frame(
    prepared: PreparedResult,
    i: int,
    exaggeration: float,
    spring_rest,
    t_label: str = "",
    strip: bool = False,
    ghost: bool = False,
) -> FrameState:
    """The drawing of time index `i` (pure: any thread may compute it); `spring_rest`: the spring bones' rest.

    `strip`: colour the force strip; `ghost`: draw the previous run's rail (if any) at the same time.
    """
    r = prepared.result
    i = int(np.clip(i, 0, len(r.t_s) - 1))
    e = prepared.drawn_exaggeration(exaggeration)
    z = r.rail_coords[i]
    layout = track_layout(e, prepared.compressions)
    heights = track_bone_heights(
        e * (prepared.phi_stations @ z),
        e * (prepared.phi_sleepers @ z),
        e * r.sleeper_m[i],
        e * r.ballast_m[i],
        layout,
        track_layout(0.0),
    )
    bones = {name: np.round(h / BONE_STEP_M) * BONE_STEP_M for name, h in heights.items()}
    void_bones = None
    if prepared.hanging.indices:  # the first hanging sleeper's void: exag × its open gap under the sleeper
        j, gap = prepared.hanging.indices[0], prepared.hanging.gaps_m[0]
        open_m = e * float(void_m(r.sleeper_m[i, j], r.ballast_m[i, j], gap))
        top = bones["ballast"][j]
        void_bones = np.array([top, top - np.round(open_m / BONE_STEP_M) * BONE_STEP_M])
    vehicle = vehicle_frame(r, i, e, prepared.layout, prepared.offsets)
    tops, bottoms = spring_ends(vehicle, prepared.layout)
    # spring bones: each end's displacement from its rest place, in the frame that moves with the car
    springs = np.empty((2 * len(tops), 3))
    springs[0::2], springs[1::2] = tops, bottoms
    springs -= spring_rest + [vehicle.x_car_m, 0.0, 0.0]
    arrows, arrow_colors = force_arrows(
        r.x_wheels_m[i], r.contact_force_N[i], r.rail_under_wheels_m[i], e, FORCE_M_PER_N, prepared.static_force_N
    )
    roof_z = prepared.layout.car_z + CAR_HEIGHT_M / 2 + e * prepared.car_rise_m
    x_front_bogie = vehicle.x_car_m + prepared.layout.car_to_front_bogie_m
    text = exaggeration_text(exaggeration, e) + (f" · {t_label}" if t_label else "")
    return FrameState(
        index=i,
        exaggeration=e,
        track_bones=bones,
        ground_z=layout.ground_z,
        vehicle=vehicle,
        spring_bones=np.round(springs / BONE_STEP_M) * BONE_STEP_M,
        arrows=arrows,
        arrow_colors=arrow_colors,
        wheel_colors=force_ratio_colors(r.contact_force_N[i], prepared.static_force_N),
        label=text,
        label_position=(x_front_bogie, 0.0, roof_z + LABEL_ABOVE_ROOF_M),
        strip_colors=strip_colors(r.subgrade_force_N[i], prepared.subgrade_max_N)
        if strip and hasattr(r, "subgrade_force_N")
        else None,
        ghost_rail=prepared.ghost.heights(float(r.t_s[i]), e) if ghost and prepared.ghost is not None else None,
        void_bones=void_bones,
    )


def _static_force_N(result) -> np.ndarray:
    """The wheel loads at rest (the colours' reference): the result's own, or the first sample's."""
    static = getattr(result, "static_contact_force_N", None)
    if static is None or np.size(static) != 4:
        static = result.contact_force_N[0]
    return np.asarray(static, float).reshape(4)


def strip_colors(subgrade_force_N, top_N: float) -> np.ndarray:
    """Colours (N, 3) of the force strip: viridis from 0 (purple) to `top_N` (yellow), pulls as 0."""
    return deflection_colors(np.clip(np.asarray(subgrade_force_N, float), 0.0, None), 0.0, max(top_N, 1.0))

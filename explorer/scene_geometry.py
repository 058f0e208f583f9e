"""Pure geometry of the 3D scene: vertex arrays and poses from a Result and a frame index.

No viser here, so every picture the page draws is unit-testable. World frame (viser, z up):
x along the rail (the model's x), y lateral, z up (the model's y). Every vertical displacement
is drawn multiplied by one exaggeration factor.

Drawing conventions (why the picture is not simply "unloaded geometry + exag × y"):
- Track (rail, pads, sleepers, ballast blocks): absolute displacements from the unloaded
  geometry × exag, so the static deflection basin is visible. The gaps that stand for the
  pad, ballast and subgrade springs are sized from the run's largest compressions × exag
  (`track_layout`), so no body passes through another at any exaggeration.
- Vehicle: each body is drawn at exag × (its displacement from the static start) plus
  exag × the static rail deflection under the wheels. The suspension's static compression
  (~3 cm for the car body) × 200 would otherwise put the car body into the ground; with
  this choice every wheel sits on the drawn rail at t = 0, and later gaps or overlaps
  between wheel and rail are exag × the change of contact compression.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vti.model.rail_basis import rail_basis

GAUGE_HALF_M = 0.7175  # rail centre lines at y = ±1.435/2
RAIL_HEIGHT_M = 0.172
RAIL_STATION_SPACING_M = 0.3
# Flat-bottom (UIC60-like) rail cross-section (y, z) [m], counter-clockwise from the foot's left edge.
RAIL_PROFILE_YZ = np.array(
    [
        (-0.075, 0.0),
        (0.075, 0.0),
        (0.075, 0.012),
        (0.009, 0.030),
        (0.009, 0.120),
        (0.036, 0.135),
        (0.036, RAIL_HEIGHT_M),
        (-0.036, RAIL_HEIGHT_M),
        (-0.036, 0.135),
        (-0.009, 0.120),
        (-0.009, 0.030),
        (-0.075, 0.012),
    ]
)
# Convex pieces of the profile (foot, foot–web, web, web–head, head) for the end caps.
_CAP_TRIANGLES = np.array(
    [(0, 1, 2), (0, 2, 11), (11, 2, 3), (11, 3, 10), (10, 3, 4), (10, 4, 9), (9, 4, 5), (9, 5, 8), (8, 5, 6), (8, 6, 7)]
)
SLEEPER_DIMS_M = (0.26, 2.6, 0.22)  # along x, lateral, height
BLOCK_DIMS_M = (0.56, 3.2, 0.30)
PAD_DIMS_M = (0.2, 0.16)  # along x, lateral (height stretches)
MIN_GAP_M = 0.02
HEAD_PLATE_THICKNESS_M = 0.012


# ---------------------------------------------------------------------------------- rail mesh
@dataclass(frozen=True)
class RailMesh:
    """Both rails swept along x: vertices [rail][station][profile point], faces, station of each vertex."""

    x_stations_m: np.ndarray
    vertices: np.ndarray  # (V, 3) float32, unloaded geometry
    faces: np.ndarray  # (F, 3) uint32
    station_of_vertex: np.ndarray  # (V,) index into x_stations_m


def rail_mesh(
    length_m: float,
    spacing_m: float = RAIL_STATION_SPACING_M,
    rails_y_m=(-GAUGE_HALF_M, GAUGE_HALF_M),
    profile_yz=RAIL_PROFILE_YZ,
) -> RailMesh:
    """Sweep the rail profile along x at stations every ~`spacing_m`, one copy per rail."""
    x = np.linspace(0.0, length_m, int(round(length_m / spacing_m)) + 1)
    n_x, n_p = len(x), len(profile_yz)
    verts, faces = [], []
    for rail_index, y0 in enumerate(rails_y_m):
        base = rail_index * n_x * n_p
        v = np.empty((n_x, n_p, 3))
        v[:, :, 0] = x[:, None]
        v[:, :, 1] = y0 + profile_yz[None, :, 0]
        v[:, :, 2] = profile_yz[None, :, 1]
        verts.append(v.reshape(-1, 3))
        i, j = np.meshgrid(np.arange(n_x - 1), np.arange(n_p), indexing="ij")
        a = base + i * n_p + j  # station i, point j
        b = base + i * n_p + (j + 1) % n_p  # station i, next point
        c, d = a + n_p, b + n_p  # the same at station i + 1
        faces.append(np.stack([a, c, d], -1).reshape(-1, 3))
        faces.append(np.stack([a, d, b], -1).reshape(-1, 3))
        faces.append(base + _CAP_TRIANGLES[:, ::-1])
        faces.append(base + (n_x - 1) * n_p + _CAP_TRIANGLES)
    station = np.tile(np.repeat(np.arange(n_x), n_p), len(rails_y_m))
    return RailMesh(x, np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32), station)


def rail_vertices(mesh: RailMesh, deflection_m: np.ndarray, exaggeration: float) -> np.ndarray:
    """The rail mesh with every vertex raised by exag × y_r at its station (deflection_m per station)."""
    out = mesh.vertices.copy()
    out[:, 2] += (exaggeration * np.asarray(deflection_m, dtype=np.float64))[mesh.station_of_vertex]
    return out


def head_plates(x_stations_m, deflection_m, exaggeration: float, every: int = 1):
    """Thin coloured plates on both rail heads: centres (2n, 3), pitch quaternions (2n, 4), mid deflections (n,).

    One plate spans `every` rail stations and follows the drawn rail's slope there.
    """
    x = np.asarray(x_stations_m, float)[::every]
    y = np.asarray(deflection_m, float)[::every]
    z = RAIL_HEIGHT_M + HEAD_PLATE_THICKNESS_M / 2 + exaggeration * y
    pitch = np.arctan2(np.diff(z), np.diff(x))
    centres = np.column_stack([(x[:-1] + x[1:]) / 2, np.zeros(len(x) - 1), (z[:-1] + z[1:]) / 2])
    # a rotation by −pitch about +y raises the +x end (see vehicle_geometry.rot_y_wxyz)
    wxyz = np.column_stack([np.cos(-pitch / 2), np.zeros_like(pitch), np.sin(-pitch / 2), np.zeros_like(pitch)])
    both = np.concatenate([centres + [0, -GAUGE_HALF_M, 0], centres + [0, GAUGE_HALF_M, 0]])
    return both, np.concatenate([wxyz, wxyz]), (y[:-1] + y[1:]) / 2


def rail_basis_at(result, x_m) -> np.ndarray:
    """φ(x) for the result's rail, so that y_r(x, t_i) = φ(x) @ rail_coords[i] (one matmul per frame)."""
    rail = result.scenario.rail
    return rail_basis(x_m, rail.length_m, rail.n_harmonics)


# ---------------------------------------------------------------------------------- track
@dataclass(frozen=True)
class TrackLayout:
    """Unloaded heights [m] of the drawn track for one exaggeration (see the module docstring)."""

    exaggeration: float
    pad_gap_m: float
    ballast_gap_m: float
    subgrade_gap_m: float

    @property
    def sleeper_top_z(self) -> float:
        return -self.pad_gap_m

    @property
    def sleeper_center_z(self) -> float:
        return self.sleeper_top_z - SLEEPER_DIMS_M[2] / 2

    @property
    def block_center_z(self) -> float:
        return self.sleeper_top_z - SLEEPER_DIMS_M[2] - self.ballast_gap_m - BLOCK_DIMS_M[2] / 2

    @property
    def ground_z(self) -> float:
        return self.block_center_z - BLOCK_DIMS_M[2] / 2 - self.subgrade_gap_m


def track_compressions(result, n_samples: int = 80, hanging=None) -> tuple[float, float, float]:
    """Largest pad, ballast and subgrade compressions [m] over a sample of the run (+15 % margin).

    Under a hanging sleeper (`hanging`: `track_marks.HangingMarks`) the ballast's drawn layer also holds
    the gap, so its compression counts with the gap, over every time step (the gap closes briefly).
    """
    n_t = len(result.t_s)
    idx = np.unique(
        np.concatenate(
            [
                np.linspace(0, n_t - 1, min(n_samples, n_t)).astype(int),
                [int(np.argmax(result.contact_force_N.max(axis=1)))],
            ]
        )
    )
    phi = rail_basis_at(result, result.x_sleepers_m)
    rail = result.rail_coords[idx] @ phi.T
    sleeper, block = result.sleeper_m[idx], result.ballast_m[idx]
    pad = float(np.max(sleeper - rail, initial=0.0))
    ballast = float(np.max(block - sleeper, initial=0.0))
    if hanging is not None and hanging.indices:
        j, gaps = list(hanging.indices), np.asarray(hanging.gaps_m, float)
        closing = result.ballast_m[:, j] - result.sleeper_m[:, j]
        ballast = max(ballast, float(np.max(np.maximum(closing, gaps[None, :]))))
    subgrade = float(np.max(-block, initial=0.0))
    return tuple(1.15 * c for c in (pad, ballast, subgrade))


def track_layout(exaggeration: float, compressions_m=(0.0, 0.0, 0.0)) -> TrackLayout:
    pad, ballast, subgrade = (MIN_GAP_M + exaggeration * max(c, 0.0) for c in compressions_m)
    return TrackLayout(float(exaggeration), pad, ballast, subgrade)


@dataclass(frozen=True)
class TrackFrame:
    """Instance positions (N, 3) and scales of the batched track meshes at one frame."""

    sleeper_positions: np.ndarray
    pad_positions: np.ndarray  # (2N, 3), both rails
    pad_heights: np.ndarray  # (2N,)
    block_positions: np.ndarray
    ballast_positions: np.ndarray  # stretchy layer between sleeper and block
    ballast_heights: np.ndarray
    subgrade_positions: np.ndarray  # stretchy layer between block and ground
    subgrade_heights: np.ndarray


def _column(x, top, bottom):
    height = np.maximum(top - bottom, 0.002)
    return np.column_stack([x, np.zeros_like(x), (top + bottom) / 2]), height


def track_frame(x_sleepers_m, rail_at_sleepers_m, sleeper_m, block_m, layout: TrackLayout) -> TrackFrame:
    """Where each sleeper, pad, ballast block and spring layer is drawn (all displacements × exag)."""
    e, x = layout.exaggeration, np.asarray(x_sleepers_m, dtype=float)
    sleeper_top = layout.sleeper_top_z + e * np.asarray(sleeper_m)
    rail_foot = e * np.asarray(rail_at_sleepers_m)
    block_center = layout.block_center_z + e * np.asarray(block_m)
    sleepers = np.column_stack([x, np.zeros_like(x), sleeper_top - SLEEPER_DIMS_M[2] / 2])
    pad_one, pad_h = _column(x, rail_foot, sleeper_top)
    pads = np.concatenate([pad_one + [0, -GAUGE_HALF_M, 0], pad_one + [0, GAUGE_HALF_M, 0]])
    ballast, ballast_h = _column(x, sleeper_top - SLEEPER_DIMS_M[2], block_center + BLOCK_DIMS_M[2] / 2)
    subgrade, subgrade_h = _column(x, block_center - BLOCK_DIMS_M[2] / 2, np.full_like(x, layout.ground_z))
    blocks = np.column_stack([x, np.zeros_like(x), block_center])
    return TrackFrame(sleepers, pads, np.concatenate([pad_h, pad_h]), blocks, ballast, ballast_h, subgrade, subgrade_h)


# ---------------------------------------------------------------------------------- colours
_VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], float)


def deflection_colors(values_m, vmin_m: float, vmax_m: float) -> np.ndarray:
    """Viridis-like colours (N, 3) uint8: vmin (deepest, purple) … vmax (yellow)."""
    span = max(vmax_m - vmin_m, 1e-12)
    u = np.clip((np.asarray(values_m, float) - vmin_m) / span, 0.0, 1.0) * (len(_VIRIDIS) - 1)
    lo = np.minimum(u.astype(int), len(_VIRIDIS) - 2)
    w = (u - lo)[:, None]
    return ((1 - w) * _VIRIDIS[lo] + w * _VIRIDIS[lo + 1]).round().astype(np.uint8)


def to_instance_colors(srgb) -> np.ndarray:
    """sRGB colours → the values batched meshes expect: viser treats instance colours as linear,
    so an sRGB (96, 90, 80) would otherwise be drawn as a pale grey."""
    c = np.asarray(srgb, dtype=float) / 255.0
    return (255.0 * c**2.2).round().astype(np.uint8)


def color_bar_image(width: int = 720, height: int = 150) -> np.ndarray:
    """The colour scale of the coloured parts (wheels and force arrows: P / P_static) with its ticks, RGB."""
    from .legend import force_legend_image

    return force_legend_image(width, height)[..., :3].copy()


def color_legend_markdown(vmin_m: float = 0.0, vmax_m: float = 0.0, track_marks: bool = False) -> str:
    """What the colours mean, under the colour bar (the deflection range is given for the scale bar;
    `track_marks`: the track has zones or a hanging sleeper, whose tint and void are explained)."""
    text = (
        "Wheels and force arrows are coloured by the contact force relative to the static wheel load: "
        "red = the wheel pulls on the rail (contact loss in reality), pale = unloaded, blue = static, "
        "orange → yellow = 1.5× to 2× static and more (the flash at an impact)."
    )
    if track_marks:
        text += (
            " The bed under the ballast is tinted where a soft spot or a transition changes the subgrade"
            " stiffness (sand: softer, blue: stiffer, graded over a ramp; the Track legend). Magenta under a"
            " hanging sleeper is its void, drawn × the exaggeration: it closes while a wheel presses the"
            " sleeper onto its ballast."
        )
    if vmin_m < vmax_m:
        text += f" Deepest rail or sleeper deflection in this run: {1000 * vmin_m:.2f} mm (drawn × the exaggeration)."
    text += (
        " Every displacement is measured upwards from the unloaded, weightless track, rail and sleepers"
        " alike, so down is negative: before the wagon arrives the track already sits a little low"
        " (about −0.1 mm at the rail) under its own weight, and that is the baseline the wagon's"
        " deflection adds to."
    )
    return text

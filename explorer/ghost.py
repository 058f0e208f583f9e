"""The ghost of the previous run: what it is called in the charts, so that a class can compare.

After each new solve the previous one stays in the contact-force and rail-shape charts as a
faint grey dashed trace (`vti.charts` draws it) and in the 3D scene as a faint rail at the same
time (`frames.GhostRail`); "Show previous run (ghost)" turns both off. Its
label names the settings it was solved with: always speed, flat and contact model, then every
other control that differs from the run now shown ("previous: 36 km/h, 1 mm flat, Hertz,
foundation ×0.3"), so the label alone says what changed.

Memory: a default Hertz pass is a 158 MB `Result`, 91 MB of it sleeper, ballast and subgrade
histories the ghost never draws; `ghost_copy` keeps what the ghost draws (times, contact forces,
rail coordinates in float32), about 35 MB.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .controls import ROUGHNESS_CHOICES, ROUGHNESS_KEYS, ControlValues

_FACTORS = (  # (field, words in the label)
    ("foundation_factor", "foundation"),
    ("pad_factor", "pads"),
    ("ballast_factor", "ballast"),
    ("subgrade_factor", "subgrade"),
    ("shear_factor", "shear"),
)


def _roughness_words(key: str) -> str:
    if key in ROUGHNESS_KEYS:
        return ROUGHNESS_CHOICES[ROUGHNESS_KEYS.index(key)].partition(":")[0]
    return key


def ghost_label(previous: ControlValues, model_label: str, current: ControlValues | None = None) -> str:
    """ "previous: 36 km/h, 1 mm flat, Hertz" and the other settings in which `previous` differs from `current`."""
    flat = f"{previous.flat_depth_mm:g} mm flat" if previous.flat_depth_mm > 0 else "no flat"
    parts = [f"{previous.speed_kmh:g} km/h", flat, model_label]
    other = current or previous
    if previous.flat_depth_mm > 0 and previous.flat_wheel != other.flat_wheel:
        parts[1] += f" on wheel {previous.flat_wheel}"
    for field, words in _FACTORS:
        if getattr(previous, field) != getattr(other, field):
            parts.append(f"{words} ×{getattr(previous, field):g}")
    if (previous.roughness, previous.seed) != (other.roughness, other.seed):
        seed = f" (seed {previous.seed})" if previous.roughness != "none" else ""
        parts.append(f"roughness {_roughness_words(previous.roughness)}{seed}")
    if previous.package != other.package:
        parts.append(f"package {previous.package}")
    if (previous.soft_spot_x_m, previous.soft_spot_factor) != (other.soft_spot_x_m, other.soft_spot_factor):
        spot = (
            "none" if previous.soft_spot_x_m <= 0 else f"at {previous.soft_spot_x_m:g} m ×{previous.soft_spot_factor:g}"
        )
        parts.append(f"soft spot {spot}")
    if previous.preset != other.preset:
        parts.append(f"preset {previous.preset}")
    if previous.n_harmonics != other.n_harmonics:
        parts.append(f"k = {previous.n_harmonics}")
    return "previous: " + ", ".join(parts)


def ghost_copy(result):
    """`result` with only what the ghost draws: the foundation histories emptied (n_t, 0), the rail
    coordinates in float32 (drawing precision); new arrays, so the full result can be freed."""
    n_t = len(result.t_s)
    empty = np.zeros((n_t, 0))
    return dataclasses.replace(
        result,
        rail_coords=np.asarray(result.rail_coords, np.float32),
        sleeper_m=empty,
        ballast_m=empty,
        subgrade_force_N=empty,
    )

"""The path of a flat wheel's centre as it rolls over a flat rail: the flat seen by a stiff contact.

The wheel is a convex profile (the circle of radius R cut by the flat, or worn round over it)
resting on the rail at its lowest point. Turned by φ from the flat's centre, the centre's height
above the rail is the profile's support function h(φ) = max_p p·n(φ) (n: downwards in wheel
axes), so the irregularity the contact sees is r = h − R ≤ 0, i.e. a drop δ = R − h ≥ 0.
For a sharp flat (chord half-angle α, cos α = 1 − d/R) the wheel pivots about the leading corner
and then the trailing one: h = R cos(α − |φ|) for |φ| < α. A rounded (haversine) flat is not
convex in its middle, so the wheel bridges it: h is evaluated numerically as the maximum over the
profile's points, which is that convex hull. A stiff contact must be fed this path, not the
radial loss d(s) (Pieringer, Kropp & Nielsen 2014; docs/model.md, Irregularities).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .parameters import flat_chord_length_m

_PROFILE_POINTS = 4001
_TRAJECTORY_POINTS = 1201


def sharp_drop(phi: np.ndarray, depth_m: float, radius_m: float):
    """(δ, dδ/dφ, d²δ/dφ²) of a sharp flat: δ = R − R cos(α − |φ|) for |φ| < α, else 0."""
    alpha = math.acos(1.0 - depth_m / radius_m)
    p = np.asarray(phi, dtype=float)
    inside = np.abs(p) < alpha
    u = alpha - np.abs(p)
    drop = np.where(inside, radius_m * (1.0 - np.cos(u)), 0.0)
    slope = np.where(inside, radius_m * np.sin(u) * np.sign(p), 0.0)
    curvature = np.where(inside, -radius_m * np.cos(u), 0.0)
    return drop, slope, curvature


@lru_cache(maxsize=32)
def _rounded_drop_table(depth_m: float, radius_m: float):
    """δ(φ) of a haversine flat on a fine grid, from the support function of its sampled profile
    (with its first two derivatives by differences: the path has kinks where the wheel's point of
    support jumps across the hollow, so it is interpolated linearly, never overshooting)."""
    chord = flat_chord_length_m(depth_m, radius_m)
    half = chord / (2 * radius_m)  # the worn arc's half-angle (arc length L_f, as the radial model)
    theta = np.linspace(-half, half, _PROFILE_POINTS)
    sigma = radius_m * theta + chord / 2
    rho = radius_m - 0.5 * depth_m * (1.0 - np.cos(2 * np.pi * sigma / chord))
    reach = 1.5 * half
    phi = np.linspace(-reach, reach, _TRAJECTORY_POINTS)
    worn = np.max(rho[None, :] * np.cos(theta[None, :] - phi[:, None]), axis=1)
    circle = radius_m * np.cos(np.maximum(half - np.abs(phi), 0.0))  # the unworn circle (R beyond the arc)
    support = np.maximum(worn, circle)
    drop = radius_m - support
    slope = np.gradient(drop, phi)
    return phi, drop, slope, np.gradient(slope, phi), reach


def turn_times_s(flat, radius_m: float, speed_m_s: float, duration_s: float) -> np.ndarray:
    """Times in (0, duration_s] when the flat's centre is under its wheel: where the rolling path
    turns from falling to rising, with a kink (the point of support jumps across the hollow, or from
    the leading corner to the trailing one). Empty without a flat or at rest."""
    if flat.depth_m == 0 or speed_m_s <= 0:
        return np.zeros(0)
    centre = flat.first_impact_m + flat_chord_length_m(flat.depth_m, radius_m) / 2
    turn = 2 * math.pi * radius_m
    n = int(math.floor((speed_m_s * duration_s - centre) / turn)) + 1
    t = (centre + turn * np.arange(max(n, 0))) / speed_m_s
    return t[(t > 0) & (t <= duration_s)]


def falling_curvature_max_1_m(flat, radius_m: float) -> float:
    """The largest curvature d²δ/ds² of the path while it falls into the flat [1/m]: what the wheel's
    inertia must follow to keep contact (1/R for a sharp flat, about 1.7 1/m for a 1 mm rounded one)."""
    if flat.depth_m == 0:
        return 0.0
    if flat.shape == "sharp":
        return 1.0 / radius_m
    _, _, _, curvature, _ = _rounded_drop_table(float(flat.depth_m), float(radius_m))
    return float(curvature.max()) / radius_m**2


def rolling_drop(s_m, flat, radius_m: float):
    """(δ, dδ/ds, d²δ/ds²) of the centre's drop at rolled distance s [m] (0 away from the flat).

    The flat's centre meets the rail at s = s0 + L_f/2 (s0 = `flat.first_impact_m`, as for the
    radial loss) and again every 2πR.
    """
    s = np.asarray(s_m, dtype=float)
    zeros = np.zeros_like(s)
    if flat.depth_m == 0:
        return zeros, zeros.copy(), zeros.copy()
    chord = flat_chord_length_m(flat.depth_m, radius_m)
    turn = 2 * math.pi * radius_m
    centre = flat.first_impact_m + chord / 2
    phi = (np.mod(s - centre + turn / 2, turn) - turn / 2) / radius_m
    started = s >= centre - turn / 2  # no flat passage before the first one
    if flat.shape == "sharp":
        drop, d1, d2 = sharp_drop(phi, flat.depth_m, radius_m)
    else:
        grid, *table, reach = _rounded_drop_table(float(flat.depth_m), float(radius_m))
        near = np.abs(phi) < reach
        drop, d1, d2 = (np.where(near, np.interp(phi, grid, values), 0.0) for values in table)
    keep = started.astype(float)
    return drop * keep, d1 * keep / radius_m, d2 * keep / radius_m**2

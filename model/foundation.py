"""Pads, sleepers, ballast blocks, shear links and subgrade under N sleepers, sleeper by sleeper.

Foundation DOFs are ordered ``[y_s1 … y_sN, y_bl1 … y_blN]``, then one node per sleeper for each
resilient layer present (under-sleeper pads, then an under-ballast mat). Ballast block i is tied by shear to
its neighbours; blocks 1 and N to a fixed neighbour outside the model (docs/model.md), so on a
uniform track every block sees 2 K_sh as in eq. (19). Every coefficient comes per sleeper (or per
shear link) from `track.SleeperProperties`, so a heterogeneous track is assembled the same way.
"""

from __future__ import annotations

import numpy as np

from .parameters import Foundation, Rail
from .springs import assemble_elements
from .track import SleeperProperties


def n_sleepers(rail: Rail, foundation: Foundation) -> int:
    return int(round(rail.length_m / foundation.sleeper_spacing_m))


def sleeper_positions(rail: Rail, foundation: Foundation) -> np.ndarray:
    """x_i = (i − 1/2)·l_s, i = 1..N."""
    return (np.arange(n_sleepers(rail, foundation)) + 0.5) * foundation.sleeper_spacing_m


def layer_names(props: SleeperProperties) -> tuple[str, ...]:
    """The resilient layers present, in the order of their nodes after the blocks."""
    return tuple(
        name
        for name, present in (
            ("under_sleeper_pad", props.has_under_sleeper_pads),
            ("under_ballast_mat", props.has_under_ballast_mat),
        )
        if present
    )


def n_foundation_dofs(props: SleeperProperties) -> int:
    return (2 + len(layer_names(props))) * props.n


def foundation_masses(props: SleeperProperties) -> np.ndarray:
    layers = [getattr(props, f"{name}_mass_kg") for name in layer_names(props)]
    return np.concatenate([props.sleeper_mass_kg, props.ballast_mass_kg, *layers])


def chain_elements(props: SleeperProperties) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The elements below the pads as (dofs, weights) of their relative-displacement vectors on
    [y_s, y_bl, layer nodes] (dof −1: the fixed ground or a fixed outside neighbour): ballast
    s_i − b_i, subgrade b_i, shear b_i − b_{i−1} for i = 1..N + 1 with b_0 and b_{N+1} fixed.

    A resilient layer puts a node in series (docs/model.md, Resilient layers): under-sleeper pads
    between sleeper and ballast (s_i − p_i, then the ballast p_i − b_i), an under-ballast mat
    between block and subgrade (b_i − m_i, then the subgrade m_i)."""
    n = props.n
    i = np.arange(n)
    fixed = np.full(1, -1)
    blocks = np.concatenate([fixed, n + i, fixed])  # b_0 … b_{N+1}
    node = {name: (2 + j) * n + i for j, name in enumerate(layer_names(props))}
    ballast_top = node.get("under_sleeper_pad", i)
    subgrade_top = node.get("under_ballast_mat", n + i)
    pair = np.tile([1.0, -1.0], (n, 1))
    elements = {
        "ballast": (np.column_stack([ballast_top, n + i]), pair),
        "subgrade": (np.column_stack([subgrade_top, np.full(n, -1)]), np.tile([1.0, 0.0], (n, 1))),
        "shear": (np.column_stack([blocks[1:], blocks[:-1]]), np.tile([1.0, -1.0], (n + 1, 1))),
    }
    if "under_sleeper_pad" in node:
        elements["under_sleeper_pad"] = (np.column_stack([i, node["under_sleeper_pad"]]), pair)
    if "under_ballast_mat" in node:
        elements["under_ballast_mat"] = (np.column_stack([n + i, node["under_ballast_mat"]]), pair)
    return elements


def _chain_matrix(props: SleeperProperties, quantity: str, unilateral=()) -> np.ndarray:
    """All elements below the pads in one assembly pass, each with its own coefficient
    (`quantity` "stiffness_N_m" or "damping_N_s_m"), but the ballast elements of the sleepers in
    `unilateral` (hanging sleepers: their support is a unilateral force, hanging.py)."""
    elements = chain_elements(props)
    dofs = np.concatenate([dofs for dofs, _ in elements.values()])
    weights = np.concatenate([weights for _, weights in elements.values()])
    parts = []
    for name, (d, _) in elements.items():
        c = np.array(np.broadcast_to(getattr(props, f"{name}_{quantity}"), (len(d),)), dtype=float)
        if name == "ballast":
            c[list(unilateral)] = 0.0
        parts.append(c)
    return assemble_elements(dofs, weights, np.concatenate(parts), n_foundation_dofs(props))


def foundation_stiffness(props: SleeperProperties, unilateral=()) -> np.ndarray:
    """Stiffness of the foundation DOFs below the pads (the pads couple to the rail: see system.py)."""
    return _chain_matrix(props, "stiffness_N_m", unilateral)


def foundation_damping(props: SleeperProperties, unilateral=()) -> np.ndarray:
    return _chain_matrix(props, "damping_N_s_m", unilateral)


def foundation_gravity_load(props: SleeperProperties, gravity_m_s2: float) -> np.ndarray:
    return -foundation_masses(props) * gravity_m_s2


def subgrade_top(foundation_values: np.ndarray, props: SleeperProperties) -> np.ndarray:
    """The (..., N) values at the node the subgrade carries (the blocks, or the under-ballast mat's
    nodes) from (..., n_foundation_dofs) values on [y_s, y_bl, layer nodes]."""
    names = layer_names(props)
    j = 2 + names.index("under_ballast_mat") if "under_ballast_mat" in names else 1
    return foundation_values[..., j * props.n : (j + 1) * props.n]


def ground_reaction_N(top_m: np.ndarray, top_velocity_m_s: np.ndarray, props: SleeperProperties) -> np.ndarray:
    """Force into the ground (downward push positive) from each subgrade spring and damper, given the
    displacement and velocity of the node it carries (`subgrade_top`)."""
    return -(props.subgrade_stiffness_N_m * top_m + props.subgrade_damping_N_s_m * top_velocity_m_s)


def end_shear_reaction_N(ballast_m: np.ndarray, props: SleeperProperties) -> np.ndarray:
    """Static force the two end blocks push into their fixed outside neighbours (downward positive)."""
    k = props.shear_stiffness_N_m
    return -(k[0] * ballast_m[..., 0] + k[-1] * ballast_m[..., -1])

"""Hanging sleepers: a sleeper whose support acts only once a gap under it has closed.

The support of sleeper j is its ballast spring and damper (K_b, C_b, between sleeper j and block j).
For a hanging sleeper it is left out of the assembled matrices (foundation._chain_matrix) and acts
instead as a force pair, up on the sleeper and down on the block,

    P = max(0, −K_b (e + g) − C_b ė),      e = y_s − y_b,

with g the gap (docs/model.md, Hanging sleepers): the support pushes once the sleeper has come
down by g towards its block and never pulls. With g = 0 and the support in compression it is the
supported track's element. The stepper solves P with the contact forces in each step
(step_loop._solve_contacts), the static start by an active set (static.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import require


@dataclass(frozen=True)
class HangingSupports:
    """The unilateral supports of the hanging sleepers (n_h of them; n_h = 0: none)."""

    index: np.ndarray  # (n_h,) sleeper index of each
    gap_m: np.ndarray
    stiffness_N_m: np.ndarray
    damping_N_s_m: np.ndarray

    @property
    def n(self) -> int:
        return len(self.index)

    def vectors(self, n_dofs: int, sleepers_start: int, ballast_start: int) -> np.ndarray:
        """(n_h, n_dofs) rows d with d·q = e = y_s − y_b of each support."""
        d = np.zeros((self.n, n_dofs))
        d[np.arange(self.n), sleepers_start + self.index] = 1.0
        d[np.arange(self.n), ballast_start + self.index] = -1.0
        return d

    def force_N(self, elongation_m, elongation_rate_m_s=0.0) -> np.ndarray:
        """P = max(0, −K_b (e + g) − C_b ė) of each support."""
        push = -self.stiffness_N_m * (np.asarray(elongation_m) + self.gap_m) - self.damping_N_s_m * np.asarray(
            elongation_rate_m_s
        )
        return np.maximum(push, 0.0)

    def closed_terms(self, vectors: np.ndarray, closed: np.ndarray) -> tuple:
        """(ΔK, ΔF) of the closed supports as springs: K_b d dᵀ and the load −K_b g d; (0.0, 0.0) when
        none is closed, so that a track without hanging sleepers makes no n_dofs × n_dofs zeros."""
        if not np.any(closed):
            return 0.0, 0.0
        k = np.where(closed, self.stiffness_N_m, 0.0)
        return (vectors.T * k) @ vectors, -vectors.T @ (k * self.gap_m)


def hanging_supports(hanging_sleepers, props) -> HangingSupports:
    """The supports of `hanging_sleepers` (track.HangingSleeper) on the track `props`."""
    index = np.array([h.sleeper_index(props.x_m) for h in hanging_sleepers], dtype=np.int64)
    require(
        len(set(index.tolist())) == len(index),
        "--hanging-sleeper",
        ", ".join(f"{h.x_m:g}:{h.gap_mm:g}" for h in hanging_sleepers),
        "positions nearest to different sleepers (two options name the same sleeper)",
    )
    return HangingSupports(
        index=index,
        gap_m=np.array([h.gap_m for h in hanging_sleepers], dtype=float),
        stiffness_N_m=props.ballast_stiffness_N_m[index].astype(float),
        damping_N_s_m=props.ballast_damping_N_s_m[index].astype(float),
    )

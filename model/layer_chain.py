"""Resilient layers' nodes in the structured route: each is eliminated exactly into its sleeper and block.

A layer node p (an under-sleeper pad's or an under-ballast mat's lower face, foundation.py) is
coupled to nothing but its own sleeper s and block b. In a Newmark step its row of
S = K + (4/dt²) M + (2/dt) C reads ``S_pp p + S_ps s + S_pb b = r_p``, so

    p = r_p / S_pp − g_s s − g_b b,      g_s = S_ps / S_pp,  g_b = S_pb / S_pp,

and putting it into the sleeper's and block's rows leaves the sleeper–block chain (chain.py)
with ss, sb, bb reduced by S_ps²/S_pp, S_ps S_pb/S_pp, S_pb²/S_pp and the loads r_s − g_s r_p,
r_b − g_b r_p. The node keeps its own state (displacement, Newmark predictors), so the layer's
damping acts in series with its stiffness, not as an equivalent spring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# rows of a layer's per-element coefficients in the stepper (foundation_step.layer_loads)
MASS, C_PP, C_PS, C_PB, G_S, G_B, INV_S_PP, LOAD = range(8)


@dataclass(frozen=True)
class LayerCouplings:
    """Per layer node (L layers × N sleepers): its mass and its K and C entries (pp, ps, pb)."""

    mass: np.ndarray  # (L, N)
    stiffness: np.ndarray  # (L, 3, N): K_pp, K_ps, K_pb
    damping: np.ndarray  # (L, 3, N)

    @property
    def n_layers(self) -> int:
        return self.mass.shape[0]

    def step_matrix(self, dt_s: float) -> np.ndarray:
        """(L, 3, N) S_pp, S_ps, S_pb of the Newmark step matrix for steps of dt."""
        S = self.stiffness + (2.0 / dt_s) * self.damping
        S[:, 0] += (4.0 / dt_s**2) * self.mass
        return S

    def condensed_chain(self, chain_parts, S: np.ndarray) -> list[np.ndarray]:
        """The chain's (ss, sb, bb, off) with every node eliminated (S from `step_matrix`)."""
        ss, sb, bb, off = (np.array(a, dtype=float) for a in chain_parts)
        for pp, ps, pb in S:
            ss -= ps**2 / pp
            sb -= ps * pb / pp
            bb -= pb**2 / pp
        return [ss, sb, bb, off]

    def step_coefficients(self, dt_s: float, gravity_m_s2: float) -> np.ndarray:
        """(L, 8, N) the stepper's rows MASS … LOAD (the node's weight)."""
        S = self.step_matrix(dt_s)
        out = np.empty((self.n_layers, 8, self.mass.shape[1]))
        out[:, LOAD] = -self.mass * gravity_m_s2
        out[:, MASS] = self.mass
        out[:, C_PP], out[:, C_PS], out[:, C_PB] = self.damping[:, 0], self.damping[:, 1], self.damping[:, 2]
        out[:, G_S], out[:, G_B] = S[:, 1] / S[:, 0], S[:, 2] / S[:, 0]
        out[:, INV_S_PP] = 1.0 / S[:, 0]
        return out


def layer_couplings(mass: np.ndarray, K: np.ndarray, C: np.ndarray, n: int) -> LayerCouplings:
    """Extract each layer node's coefficients from the foundation matrices on [y_s, y_bl, nodes],
    checking that a node couples only to its own sleeper and block."""
    n_layers = mass.shape[0] // n - 2
    i = np.arange(n)
    stiffness, damping = np.zeros((n_layers, 3, n)), np.zeros((n_layers, 3, n))
    for layer in range(n_layers):
        node = (2 + layer) * n + i
        for out, X in ((stiffness, K), (damping, C)):
            out[layer] = X[node, node], X[node, i], X[node, n + i]
            in_pattern = np.abs(out[layer]).sum()
            if abs(np.abs(X[node]).sum() - in_pattern) > 1e-12 * max(in_pattern, 1.0):
                raise ValueError("a resilient-layer node couples to more than its own sleeper and block")
    return LayerCouplings(mass=np.asarray(mass[2 * n :]).reshape(n_layers, n), stiffness=stiffness, damping=damping)


def eliminate_nodes(K: np.ndarray, F: np.ndarray, n_nodes: int):
    """For a static solve: K q = F with the trailing `n_nodes` coordinates coupled only to the others
    (a diagonal block), eliminated exactly. Returns (K_reduced, F_reduced, back) with
    back(q_rest) → the full q."""
    m = K.shape[0] - n_nodes
    d = np.diag(K)[m:].copy()
    K_rn = K[:m, m:]
    K_red = K[:m, :m] - (K_rn / d) @ K_rn.T
    F_red = F[:m] - K_rn @ (F[m:] / d)

    def back(q_rest: np.ndarray) -> np.ndarray:
        return np.concatenate([q_rest, (F[m:] - K_rn.T @ q_rest) / d])

    return K_red, F_red, back

"""The condensed rail in sleeper space: H by Woodbury's identity, with the aliasing of the harmonics.

The condensed rail matrix is ``S = D + Φᵀ K_f Φ``: D the rail's own ``K_r + (4/dt²) M_r``, diagonal
but for the row and column of f (an "arrow", solved in O(n)), Φ the basis at the N sleepers and K_f
the foundation as the pads see it (N × N, any track). Woodbury's identity gives

    H = S⁻¹ = D⁻¹ − D⁻¹ Φᵀ Q Φ D⁻¹,    Q = (K_f⁻¹ + Φ D⁻¹ Φᵀ)⁻¹,

so a product with H is one with D⁻¹ and a few with N × N matrices. On sleepers spaced evenly over
the whole rail (x_i = (i − ½) l_s, l = N l_s) the harmonics alias: at the sleepers harmonic n takes
the values of harmonic n ± N, or of N − n, up to sign. So Φ = Φ_base F, F a signed gather of the
rail coordinates (the fold) and Φ_base about N × N, and a product with Φ costs N² whatever k is.
A step then costs the same on any track, uniform or not, and grows with k only through O(n) work;
the dense route (step_loop.RailOps with H whole or split) is cheaper when n = 2 + 2k is small
against N (`cheaper_route`). docs/model.md, "The stepper's structure".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DENSE_H, SLEEPER_SPACE = 0, 1

# a multiply-add on the sleeper-space route costs this many on the dense one (smaller BLAS products,
# the blocks' copies; fitted to where the routes cross over, k ≈ 130–175 for the three laws on the
# default track, benchmarks/README.md)
SLEEPER_SPACE_RELATIVE_COST = 1.7
_FOLD_TOLERANCE = 1e-9  # the folded basis must reproduce Φ within this, relative to its largest value


@dataclass(frozen=True)
class Fold:
    """Φ = Φ_base[:, index] · sign: rail coordinate j takes base column index[j] times sign[j]
    (0 for a function that vanishes at every sleeper)."""

    index: np.ndarray
    sign: np.ndarray
    base: np.ndarray  # (N, m)


def _aliases(n_harmonics: int, n_sleepers: int) -> list[tuple]:
    """(key, sign) of each rail coordinate (order of rail_basis.py) on N sleepers at (i − ½) l, l = N l_s:
    at x_i, harmonic n + N is −(harmonic n), and sin_{N−r} = sin_r, cos_{N−r} = −cos_r."""
    out = [(("one",), 1.0), (("f",), 1.0)]
    for kind in ("sin", "cos"):
        for n in range(1, n_harmonics + 1):
            r, s = n % n_sleepers, (-1.0) ** (n // n_sleepers)
            if r == 0:
                out.append((("one",), s) if kind == "cos" else (None, 0.0))
            elif 2 * r <= n_sleepers:
                out.append(((kind, r), s))
            else:
                out.append(((kind, n_sleepers - r), s if kind == "sin" else -s))
    return out


def fold_columns(Phi: np.ndarray) -> Fold:
    """The fold of Φ by the aliasing of the harmonics at evenly spaced sleepers (`_aliases`), checked
    against Φ itself; where it does not hold (sleepers that do not span the rail evenly) every column
    is its own and the fold is the identity."""
    n_sleepers, n_rail = Phi.shape
    scale = np.abs(Phi).max()
    index, sign = np.zeros(n_rail, dtype=np.int64), np.zeros(n_rail)
    keys: dict = {}
    base = []
    for j, (key, s) in enumerate(_aliases((n_rail - 2) // 2, n_sleepers)):
        if key is None:
            continue
        if key not in keys:
            keys[key] = len(base)
            base.append(s * Phi[:, j])
        index[j], sign[j] = keys[key], s
    base_matrix = np.array(base).T
    if np.abs(base_matrix[:, index] * sign - Phi).max() > _FOLD_TOLERANCE * scale:
        return Fold(index=np.arange(n_rail), sign=np.ones(n_rail), base=np.ascontiguousarray(Phi))
    return Fold(index=index, sign=sign, base=np.ascontiguousarray(base_matrix))


@dataclass(frozen=True)
class Arrow:
    """D⁻¹ for D = diag(d) + the coupling of one coordinate (the hub, f) with the others."""

    inv_d: np.ndarray  # 1/d_i (0 at the hub)
    border: np.ndarray  # D[hub, i] (0 at the hub)
    inv_schur: float  # 1/(d_hub − Σ border²/d)
    hub: int

    @classmethod
    def of(cls, D: np.ndarray, hub: int = 1) -> Arrow:
        border = D[hub].copy()
        border[hub] = 0.0
        rest = D - np.diag(np.diag(D))
        rest[hub, :] = 0.0
        rest[:, hub] = 0.0
        if np.abs(rest).max() > 0.0 or not np.allclose(D[:, hub], D[hub]):
            raise AssertionError("Arrow.of: D couples more than its hub to the other coordinates")
        d = np.diag(D).copy()
        inv_d = 1.0 / d
        inv_d[hub] = 0.0
        return cls(inv_d=inv_d, border=border, inv_schur=1.0 / (d[hub] - np.sum(border**2 * inv_d)), hub=hub)

    def solve(self, x: np.ndarray) -> np.ndarray:
        """D⁻¹ x for x (n,) or (n, c) (numpy; step_kernels.arrow_solve is the loop's)."""
        x = np.asarray(x, dtype=float)
        inv_d = self.inv_d.reshape((-1,) + (1,) * (x.ndim - 1))
        border = self.border.reshape(inv_d.shape)
        y_hub = (x[self.hub] - np.sum(border * inv_d * x, axis=0)) * self.inv_schur
        y = inv_d * (x - border * y_hub)
        y[self.hub] = y_hub
        return y


@dataclass(frozen=True)
class SleeperSpaceRail:
    """H's pieces in the foundation layout's coordinates (T: physical sleepers → layout elements), as
    two diagonal blocks when the track is mirror-symmetric (the even base functions, 1 and the
    cosines, see only the layout's even half, the odd ones only its odd half; W and Q do not couple
    the halves), else as one block and an empty one."""

    arrow: Arrow
    fold: Fold  # base columns ordered block by block
    blocks: np.ndarray  # (2, 4): [base rows start, stop, layout start, stop] per block
    base_T: tuple  # (T Φ_base)ᵀ per block, (rows, layout span)
    W: tuple  # T Φ D⁻¹ Φᵀ Tᵀ per block
    Q: tuple  # T⁺ᵀ Q T⁺ per block
    Phi: np.ndarray  # (N, n) physical
    Q_physical: np.ndarray

    def times_H(self, X: np.ndarray) -> np.ndarray:
        """H X for X (n,) or (n, c), physical sleeper order (numpy; the set-up's and the tests')."""
        DX = self.arrow.solve(X)
        return DX - self.arrow.solve(self.Phi.T @ (self.Q_physical @ (self.Phi @ DX)))


def layout_transforms(layout) -> tuple[np.ndarray, np.ndarray]:
    """(T, T⁺): T (2h, N) maps values at the sleepers to the layout, T⁺ (N, 2h) back, T⁺T = I."""
    n, h = layout.n, layout.h
    T = layout.to_layout(np.eye(n)).reshape(n, 2 * h).T
    T_plus = layout.from_layout(np.eye(2 * h).reshape(2 * h, 2, h)).T
    return T, T_plus


_CROSS_PARITY = 1e-10  # entries coupling the layout's halves below this (relative) are rounding of sin κx


def _parity_split(base_L: np.ndarray, W_L: np.ndarray, Q_L: np.ndarray, h: int):
    """The base columns' order (the first half's before the second's) and the number in the first
    half, or None when some column or W, Q couple the halves."""
    scale = np.abs(base_L).max()
    first = np.abs(base_L[:h]).max(axis=0) > _CROSS_PARITY * scale
    second = np.abs(base_L[h:]).max(axis=0) > _CROSS_PARITY * scale
    if np.any(first & second):
        return None
    for M in (W_L, Q_L):
        if np.abs(M[:h, h:]).max() > _CROSS_PARITY * np.abs(M).max():
            return None
    return np.argsort(second, kind="stable"), int(np.count_nonzero(~second))


def sleeper_space_rail(D: np.ndarray, Phi: np.ndarray, K_f: np.ndarray, layout, fold: Fold) -> SleeperSpaceRail:
    """The sleeper-space pieces of H = (D + Φᵀ K_f Φ)⁻¹ for the foundation `layout`, with `fold` Φ's
    (`fold_columns`)."""
    arrow = Arrow.of(D)
    W = Phi @ arrow.solve(Phi.T)
    W = 0.5 * (W + W.T)
    Q = np.linalg.solve(np.eye(K_f.shape[0]) + K_f @ W, K_f)  # (K_f⁻¹ + W)⁻¹ without inverting K_f
    Q = 0.5 * (Q + Q.T)
    T, T_plus = layout_transforms(layout)
    base_L, W_L, Q_L = T @ fold.base, T @ W @ T.T, T_plus.T @ Q @ T_plus
    m, h = base_L.shape[1], layout.h
    split = _parity_split(base_L, W_L, Q_L, h)
    if split is None:
        order, m0, h0 = np.arange(m), m, 2 * h
    else:
        (order, m0), h0 = split, h
    position = np.argsort(order)
    blocks = np.array([[0, m0, 0, h0], [m0, m, h0, 2 * h]], dtype=np.int64)

    def block(M, rows, cols):
        return np.ascontiguousarray(M[np.ix_(rows, cols)]) if len(rows) and len(cols) else np.zeros((0, 0))

    spans = [(order[b[0] : b[1]], np.arange(b[2], b[3])) for b in blocks]
    return SleeperSpaceRail(
        arrow=arrow,
        fold=Fold(index=position[fold.index], sign=fold.sign, base=fold.base[:, order]),
        blocks=blocks,
        base_T=tuple(block(base_L.T, rows, cols) for rows, cols in spans),
        W=tuple(block(W_L, cols, cols) for _, cols in spans),
        Q=tuple(block(Q_L, cols, cols) for _, cols in spans),
        Phi=Phi,
        Q_physical=Q,
    )


def rail_multiply_adds(
    n_rail: int, n_sleepers: int, n_base: int, symmetric: bool, n_wheels: int, rigid: bool
) -> tuple[float, float]:
    """(dense H, sleeper space): the multiply-adds of one step's rail products on each route, the
    sleeper space's weighted by SLEEPER_SPACE_RELATIVE_COST.

    Dense: H (whole, or its two halves on a symmetric track) times the 1 + n_w right-hand sides, and
    the sleeper maps Φ and Φᵀ. Sleeper space: Φ_base times 1 + n_probes folded columns, W and Q times
    2 + n_w, and Φ_base once more (step_loop.py), each in two halves on a symmetric track."""
    n_probes = 3 * n_wheels if rigid else n_wheels
    columns = 1 + n_wheels
    h_entries = n_rail**2 / 2 if symmetric else n_rail**2
    maps = n_sleepers * n_rail if symmetric else 2 * n_sleepers * n_rail
    dense = columns * h_entries + maps
    halves = 0.5 if symmetric else 1.0  # Φ_base, W and Q split into two diagonal blocks
    products = halves * ((2 + n_probes) * n_sleepers * n_base + (3 + n_wheels) * n_sleepers**2)
    return dense, SLEEPER_SPACE_RELATIVE_COST * (products + 30 * n_rail)


def cheaper_route(n_rail: int, n_sleepers: int, n_base: int, symmetric: bool, n_wheels: int, rigid: bool) -> int:
    """DENSE_H or SLEEPER_SPACE, by `rail_multiply_adds`."""
    dense, sleeper = rail_multiply_adds(n_rail, n_sleepers, n_base, symmetric, n_wheels, rigid)
    return SLEEPER_SPACE if sleeper < dense else DENSE_H

"""The foundation's share of one Newmark step, on its two half chains (foundation_layout.py).

Each step solves the foundation twice with the same factorized chains: first with its own
right-hand side (what it passes through the pads condenses onto the rail), then with the rail's
new position as its load. The two half chains go through each Thomas recurrence in the same loop:
the recurrences are sequential, so two independent ones overlap where one alone would wait. In
the twisted layout the halves meet in one 2×2 system between the sweeps (`middle`).

Every array is flat, (2h,): the first half chain's h elements, then the second's, so that each
loop is a plain vectorizable sweep. A half chain's last coupling is 0, which also keeps the two
chains apart where they meet in the flat layout.

`chain` is the factorized stiffness chain's (m, 1/d, hb = off/d) (chain.factor_parts), `middle`
= (g_a, g_b, w) joins the halves' last blocks, and `damping` the damping chain's (bb, off, [c])
with c its coupling of the halves' last blocks.
`coef` = (1/ss, sb, m_s, m_b, c_ss, c_sb, c_p, k_p,eff, k_sg, c_sg) holds the per-element
coefficients, each a scalar when every element shares it (compiled.coefficient): the uniform
track streams nothing for them, a heterogeneous one streams arrays through the same code.
"""

from __future__ import annotations

import numba

from .compiled import coefficient, kernel
from .foundation_layout import MIRROR


@kernel
def thomas_pair(mult, inv_d, hb, middle, y):
    """Forward and back Thomas sweeps on both half chains at once, in place on y (the sleepers were
    eliminated into y beforehand). Each carried value costs one multiply-add per element: the
    division by the pivots is a pass of its own between the sweeps, where the two halves' last
    blocks are also joined; the back sweep indexes with unsigned integers (a signed index costs a
    negative-index fix-up per access)."""
    h = y.shape[0] // 2
    c0, c1 = 0.0, 0.0
    for i in range(h):  # mult = 0 at each chain's first element
        c0 = y[i] - mult[i] * c0
        c1 = y[h + i] - mult[h + i] * c1
        y[i], y[h + i] = c0, c1
    for k in range(2 * h):
        y[k] *= inv_d[k]
    g_a, g_b, w = middle[0], middle[1], middle[2]
    a, b = y[h - 1], y[2 * h - 1]
    y[h - 1], y[2 * h - 1] = (a - g_a * b) * w, (b - g_b * a) * w
    c0, c1 = 0.0, 0.0
    for t in range(h):  # hb = off/d, 0 at each chain's last element
        i, j = numba.uint64(h - 1 - t), numba.uint64(2 * h - 1 - t)
        c0 = y[i] - hb[i] * c0
        c1 = y[j] - hb[j] * c1
        y[i], y[j] = c0, c1


@kernel
def foundation_load_on_rail(
    chain, middle, damping, coef, load, vh_s, vh_b, ah_s, ah_b, ys_vh, w_s, w_b, pad_v, r_s, pad_load
):
    """First solve: w = S_ff⁻¹ b with b = F + M â + C v̂ − c_p E_s(v̂_rail − v̂_s) from the predictors,
    and the load the pads then put on the rail at each sleeper, c_p (v̂_rail − v̂_s) + k_p,eff w_s.
    `load` is the (sleepers, blocks) pair; pad_v and r_s are scratch."""
    mult, inv_d, hb = chain
    c_bb, c_off, c_mid = damping[0], damping[1], damping[2][0]
    inv_ss, sb, m_s, m_b, c_ss, c_sb, cp, kp_eff = (
        coef[0],
        coef[1],
        coef[2],
        coef[3],
        coef[4],
        coef[5],
        coef[6],
        coef[7],
    )
    f_s, f_b = load
    n = mult.shape[0]
    for k in range(n):
        vs, vb = vh_s[k], vh_b[k]
        pv = ys_vh[k] - vs
        rs = (
            f_s[k]
            + coefficient(m_s, k) * ah_s[k]
            + coefficient(c_ss, k) * vs
            + coefficient(c_sb, k) * vb
            - coefficient(cp, k) * pv
        )
        pad_v[k], r_s[k] = pv, rs
        g = coefficient(sb, k) * coefficient(inv_ss, k)
        w_b[k] = f_b[k] + coefficient(m_b, k) * ah_b[k] + coefficient(c_sb, k) * vs + c_bb[k] * vb - g * rs
    for k in range(n - 1):  # ballast shear damping, block k – block k + 1
        w_b[k] += c_off[k] * vh_b[k + 1]
    for k in range(1, n):
        w_b[k] += c_off[k - 1] * vh_b[k - 1]
    h = n // 2  # the two halves' last blocks (twisted layout; 0 for the mirror one)
    w_b[h - 1] += c_mid * vh_b[n - 1]
    w_b[n - 1] += c_mid * vh_b[h - 1]
    thomas_pair(mult, inv_d, hb, middle, w_b)
    for k in range(n):
        ws = (r_s[k] - coefficient(sb, k) * w_b[k]) * coefficient(inv_ss, k)
        w_s[k] = ws
        pad_load[k] = coefficient(cp, k) * pad_v[k] + coefficient(kp_eff, k) * ws


@kernel
def advance_foundation(chain, middle, coef, ys_new, w_s, w_b, u_s, u_b, vh_s, vh_b, ah_s, ah_b, ys_vh, c4):
    """Second solve, the foundation's answer to the rail at the sleepers ys_new: S_ff⁻¹ k_p,eff E_s ys_new;
    then the new state u = w + answer and its Newmark update in predictor form (step_kernels.advance),
    with the rail-at-sleeper velocity predictor. u_b holds the answer's blocks on the way."""
    mult, inv_d, hb = chain
    inv_ss, sb, kp_eff = coef[0], coef[1], coef[7]
    n = mult.shape[0]
    for k in range(n):
        u_b[k] = -coefficient(kp_eff, k) * coefficient(sb, k) * coefficient(inv_ss, k) * ys_new[k]
    thomas_pair(mult, inv_d, hb, middle, u_b)
    for k in range(n):
        tb = u_b[k]
        us = w_s[k] + (coefficient(kp_eff, k) * ys_new[k] - coefficient(sb, k) * tb) * coefficient(inv_ss, k)
        ub = w_b[k] + tb
        u_s[k], u_b[k] = us, ub
        vs = c4 * us - vh_s[k]
        vb = c4 * ub - vh_b[k]
        vh_s[k], vh_b[k] = vs, vb
        ah_s[k] = c4 * vs - ah_s[k]
        ah_b[k] = c4 * vb - ah_b[k]
        ys_vh[k] = c4 * ys_new[k] - ys_vh[k]


@kernel
def to_physical(x, kind, scale, index, out):
    """One quantity from the layout (2h,) to its N physical values (foundation_layout): for MIRROR
    two sweeps, the second storing in reverse, so both vectorize; for TWISTED a scatter."""
    n, h = out.shape[0], scale.shape[0]
    if kind == MIRROR:
        for i in range(h):
            out[i] = scale[i] * (x[i] + x[h + i])
        for i in range(n // 2):  # unsigned: no negative-index fix-up
            out[numba.uint64(n - 1 - i)] = scale[i] * (x[i] - x[h + i])
        return
    for k in range(x.shape[0]):
        if index[k] >= 0:
            out[index[k]] = x[k]


@kernel
def layer_loads(layers, u_p, vh_p, ah_p, vh_s, vh_b, f_s, f_b, r_p, load_s, load_b):
    """The resilient layers' nodes eliminated into the chain's loads (layer_chain.py): per node
    r_p = F_p + m â_p + C_pp v̂_p + C_ps v̂_s + C_pb v̂_b, and the sleepers' and blocks' loads
    f + C_sp v̂_p − g r_p. `layers` is (L, 8, 2h) with the rows of layer_chain."""
    n = f_s.shape[0]
    for k in range(n):
        load_s[k], load_b[k] = f_s[k], f_b[k]
    for layer in range(layers.shape[0]):
        c = layers[layer]
        for k in range(n):
            vp = vh_p[layer, k]
            r = c[7, k] + c[0, k] * ah_p[layer, k] + c[1, k] * vp + c[2, k] * vh_s[k] + c[3, k] * vh_b[k]
            r_p[layer, k] = r
            load_s[k] += c[2, k] * vp - c[4, k] * r
            load_b[k] += c[3, k] * vp - c[5, k] * r


@kernel
def advance_layers(layers, r_p, u_s, u_b, u_p, vh_p, ah_p, c4):
    """Each node from its sleeper's and block's new positions, p = r_p/S_pp − g_s s − g_b b, and its
    Newmark update in predictor form (as advance_foundation)."""
    for layer in range(layers.shape[0]):
        c = layers[layer]
        for k in range(u_s.shape[0]):
            up = r_p[layer, k] * c[6, k] - c[4, k] * u_s[k] - c[5, k] * u_b[k]
            u_p[layer, k] = up
            vp = c4 * up - vh_p[layer, k]
            vh_p[layer, k] = vp
            ah_p[layer, k] = c4 * vp - ah_p[layer, k]


@kernel
def record_foundation(u_s, u_b, u_top, vh_top, ac, coef, kind, scale, index, force, record):
    """The step's record in physical sleeper order: sleepers, blocks, and the subgrade force
    −(k u + c v) of the node the subgrade carries (v = v̂ − (2/dt) u), N values each; `force` is scratch."""
    n = record.shape[0] // 3
    ksg, csg = coef[8], coef[9]
    for k in range(u_top.shape[0]):
        force[k] = -(coefficient(ksg, k) * u_top[k] + coefficient(csg, k) * (vh_top[k] - ac * u_top[k]))
    to_physical(u_s, kind, scale, index, record[:n])
    to_physical(u_b, kind, scale, index, record[n : 2 * n])
    to_physical(force, kind, scale, index, record[2 * n :])

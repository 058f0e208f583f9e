"""Small compiled kernels of the time loop, each with a plain-numpy twin in tests/test_step_kernels.py.

Products choose BLAS for large operands and plain loops for small ones, where a BLAS call costs
more than the arithmetic. "Columns stored as rows": the loop's right-hand sides [b'_z, φ(x_w)…]
are rows of one array, so every sweep is over contiguous memory.
"""

from __future__ import annotations

import numpy as np

from .compiled import kernel

BLAS_MIN_ENTRIES = 1024


@kernel(allocates=True)
def blas_dot(a, b, out):
    """out = a · b by BLAS: np.dot returns `out`, which needs NRT (compiled.py), so the products that
    take BLAS for large operands call it here rather than np.dot themselves."""
    np.dot(a, b, out)


@kernel
def probes(x, length, k, pos, out, derivatives, work):
    """φ(x_w) of the n_w wheels into rows 0..n_w−1 of out and, with `derivatives`, φ'(x_w), φ''(x_w)
    into rows n_w..2n_w−1, 2n_w..3n_w−1; basis function j (order of rail_basis.py) at column pos[j]
    (the loop's rail order). Sines and cosines by angle recurrence, all wheels' recurrences side by
    side (each is sequential); `work` is (7, n_w)."""
    n_w = x.shape[0]
    kappa1 = 2.0 * np.pi / length
    c1, s1, c, s, f0, f1, f2 = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    for w in range(n_w):
        c1[w], s1[w] = np.cos(kappa1 * x[w]), np.sin(kappa1 * x[w])
        c[w], s[w] = 1.0, 0.0
        f0[w], f1[w], f2[w] = x[w] / length - 0.5, 1.0 / length, 0.0
    for n in range(1, k + 1):
        kap = kappa1 * n
        a = 1.0 / (np.pi * n)
        js, jc = pos[1 + n], pos[1 + k + n]
        for w in range(n_w):
            cw = c[w] * c1[w] - s[w] * s1[w]
            sw = s[w] * c1[w] + c[w] * s1[w]
            c[w], s[w] = cw, sw
            out[w, js], out[w, jc] = sw, cw
            f0[w] += a * sw
            if derivatives:
                out[n_w + w, js], out[n_w + w, jc] = kap * cw, -kap * sw
                out[2 * n_w + w, js], out[2 * n_w + w, jc] = -kap * kap * sw, -kap * kap * cw
                f1[w] += a * kap * cw
                f2[w] -= a * kap * kap * sw
    j0, j1 = pos[0], pos[1]
    for w in range(n_w):
        out[w, j0], out[w, j1] = 1.0, f0[w]
        if derivatives:
            out[n_w + w, j0], out[2 * n_w + w, j0] = 0.0, 0.0
            out[n_w + w, j1], out[2 * n_w + w, j1] = f1[w], f2[w]


@kernel
def matvec(A, x, y):
    """y = A x."""
    if A.shape[0] * A.shape[1] >= 4 * BLAS_MIN_ENTRIES:
        blas_dot(A, x, y)
        return
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        y[i] = acc


@kernel(inline="always")
def _dots(a, X, c, y_out, i):
    """y_out[c..c+3, i] = a · X[c..c+3] (fewer at the end): up to four sums share each load of a, five
    when five are left (the loop's 1 + n_w columns with four wheels, else a pass of four and one of one)."""
    n = a.shape[0]
    left = X.shape[0] - c
    if left == 5:
        x0, x1, x2, x3, x4 = X[c], X[c + 1], X[c + 2], X[c + 3], X[c + 4]
        s0, s1, s2, s3, s4 = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(n):
            aj = a[j]
            s0 += aj * x0[j]
            s1 += aj * x1[j]
            s2 += aj * x2[j]
            s3 += aj * x3[j]
            s4 += aj * x4[j]
        y_out[c, i], y_out[c + 1, i], y_out[c + 2, i], y_out[c + 3, i], y_out[c + 4, i] = s0, s1, s2, s3, s4
        return 5
    if left >= 4:
        x0, x1, x2, x3 = X[c], X[c + 1], X[c + 2], X[c + 3]
        s0, s1, s2, s3 = 0.0, 0.0, 0.0, 0.0
        for j in range(n):
            aj = a[j]
            s0 += aj * x0[j]
            s1 += aj * x1[j]
            s2 += aj * x2[j]
            s3 += aj * x3[j]
        y_out[c, i], y_out[c + 1, i], y_out[c + 2, i], y_out[c + 3, i] = s0, s1, s2, s3
        return 4
    if left >= 2:
        x0, x1 = X[c], X[c + 1]
        s0, s1 = 0.0, 0.0
        for j in range(n):
            aj = a[j]
            s0 += aj * x0[j]
            s1 += aj * x1[j]
        y_out[c, i], y_out[c + 1, i] = s0, s1
        return 2
    x0 = X[c]
    s0 = 0.0
    for j in range(n):
        s0 += a[j] * x0[j]
    y_out[c, i] = s0
    return 1


@kernel
def symmetric_times(A, XT, YT):
    """YT = (A X)ᵀ = XT A for a symmetric A and columns X stored as the rows of XT."""
    if A.shape[0] * A.shape[1] >= BLAS_MIN_ENTRIES:
        blas_dot(XT, A, YT)
        return
    for i in range(A.shape[0]):
        c = 0
        while c < XT.shape[0]:
            c += _dots(A[i], XT, c, YT, i)


@kernel
def row_dots(P, YT, out):
    """out[p, c] = P[p] · YT[c]: every probe against every column."""
    outT = out.T
    for p in range(P.shape[0]):
        c = 0
        while c < YT.shape[0]:
            c += _dots(P[p], YT, c, outT, p)


@kernel
def columns_times(AT, x, y):
    """y = A x with A stored transposed (AT = Aᵀ, contiguous rows): a sum of contiguous axpys,
    four rows of AT per pass over y so that y is loaded and stored a quarter as often."""
    m, n = AT.shape
    if m * n >= 4 * BLAS_MIN_ENTRIES:
        blas_dot(x, AT, y)
        return
    for i in range(n):
        y[i] = 0.0
    j = 0
    while j + 4 <= m:
        x0, x1, x2, x3 = x[j], x[j + 1], x[j + 2], x[j + 3]
        a0, a1, a2, a3 = AT[j], AT[j + 1], AT[j + 2], AT[j + 3]
        for i in range(n):
            y[i] += a0[i] * x0 + a1[i] * x1 + a2[i] * x2 + a3[i] * x3
        j += 4
    while j < m:
        xj, a = x[j], AT[j]
        for i in range(n):
            y[i] += a[i] * xj
        j += 1


@kernel
def rows_dot_add(AT, x, y):
    """y[c] += AT[c] · x: with AT a sleeper map (rail coordinate × sleeper), the generalized rail
    force of the sleeper loads x; four rows per pass share each load of x."""
    m, n = AT.shape
    c = 0
    while c + 4 <= m:
        a0, a1, a2, a3 = AT[c], AT[c + 1], AT[c + 2], AT[c + 3]
        s0, s1, s2, s3 = 0.0, 0.0, 0.0, 0.0
        for i in range(n):
            xi = x[i]
            s0 += a0[i] * xi
            s1 += a1[i] * xi
            s2 += a2[i] * xi
            s3 += a3[i] * xi
        y[c] += s0
        y[c + 1] += s1
        y[c + 2] += s2
        y[c + 3] += s3
        c += 4
    while c < m:
        acc = 0.0
        for i in range(n):
            acc += AT[c, i] * x[i]
        y[c] += acc
        c += 1


@kernel
def rows_times(XT, A, YT):
    """YT = XT A, i.e. Aᵀ times the columns X stored as the rows of XT, for any A (`symmetric_times`
    walks the rows of a symmetric A instead, as its own columns)."""
    if A.shape[0] * A.shape[1] >= BLAS_MIN_ENTRIES:
        blas_dot(XT, A, YT)
        return
    for c in range(XT.shape[0]):
        for j in range(A.shape[1]):
            YT[c, j] = 0.0
        for i in range(A.shape[0]):
            x = XT[c, i]
            for j in range(A.shape[1]):
                YT[c, j] += x * A[i, j]


@kernel
def arrow_solve(inv_d, border, inv_schur, hub, x, y):
    """y = D⁻¹ x for D diagonal but for one coordinate (the hub) coupled to the others:
    D[hub, i] = D[i, hub] = border[i] (sleeper_space.Arrow). Eliminating the others leaves the hub's
    y_h = (x_h − Σ b_i x_i/d_i) / (d_h − Σ b_i²/d_i), then y_i = (x_i − b_i y_h)/d_i."""
    acc = x[hub]
    for i in range(x.shape[0]):
        acc -= border[i] * inv_d[i] * x[i]
    y_hub = acc * inv_schur
    for i in range(x.shape[0]):
        y[i] = inv_d[i] * (x[i] - border[i] * y_hub)
    y[hub] = y_hub


@kernel
def fold_rows(X, index, sign, XF):
    """XF[c] = F X[c]: each rail coordinate j added, times sign[j], to its base column index[j]
    (sleeper_space.Fold)."""
    for c in range(X.shape[0]):
        for i in range(XF.shape[1]):
            XF[c, i] = 0.0
        for j in range(X.shape[1]):
            XF[c, index[j]] += sign[j] * X[c, j]


@kernel
def solve_small(A, b, x):
    """Gaussian elimination with partial pivoting for the per-step contact system; A, b are overwritten."""
    n = b.shape[0]
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(A[i, c]) > abs(A[p, c]):
                p = i
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            b[c], b[p] = b[p], b[c]
        inv = 1.0 / A[c, c]
        for i in range(c + 1, n):
            f = A[i, c] * inv
            if f != 0.0:
                for j in range(c, n):
                    A[i, j] -= f * A[c, j]
                b[i] -= f * b[c]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]


@kernel
def fill_rows(rows, i0, i1):
    """Rows i0+1..i1−1 of `rows` linearly between rows i0 and i1 (a long step's record)."""
    span = i1 - i0
    for i in range(i0 + 1, i1):
        w = (i - i0) / span
        for j in range(rows.shape[1]):
            rows[i, j] = (1.0 - w) * rows[i0, j] + w * rows[i1, j]


@kernel
def advance(u_new, u, vh, ah, c4):
    """Average-acceleration update in predictor form, in place: with v̂ = (2/dt) u + v and
    â = (4/dt²) u + (4/dt) v + a (what the next step's right-hand side needs), the rule
    v_{n+1} = (2/dt)(u_{n+1} − u_n) − v_n, a_{n+1} = (4/dt²)(u_{n+1} − u_n) − (4/dt) v_n − a_n
    becomes v̂_{n+1} = c4 u_{n+1} − v̂_n and â_{n+1} = c4 v̂_{n+1} − â_n with c4 = 4/dt."""
    for i in range(u.shape[0]):
        u[i] = u_new[i]
        vh[i] = c4 * u_new[i] - vh[i]
        ah[i] = c4 * vh[i] - ah[i]


def to_predictors(u, v, a, dt):
    """(u, v, a) → (v̂, â) (see `advance`)."""
    return (2 / dt) * u + v, (4 / dt**2) * u + (4 / dt) * v + a


def from_predictors(u, vh, ah, dt):
    """(u, v̂, â) → (v, a)."""
    v = vh - (2 / dt) * u
    return v, ah - (4 / dt**2) * u - (4 / dt) * v

"""One policy for every compiled kernel: numba flags, and coefficients that are scalars or arrays.

Fast-math without `nnan`, `ninf` and `afn`: the kernels may reassociate and contract, but NaN and Inf
stay what they are, so the stepper's divergence check sees them. Kernels are cached on disk and
release the GIL (the explorer solves in a worker thread).

Kernels are compiled without numba's reference counting (NRT) unless they say they allocate: with it,
every array a kernel receives, takes from a tuple or slices is increfed and decrefed by an atomic
operation wherever numba's pruning of the pairs fails (around early returns, calls, branches), which
in a time step's small sweeps costs as much as the arithmetic. A kernel without it may make views
of the arrays it is given but not create arrays, nor call numpy functions that return one (np.dot
with `out`: step_kernels.blas_dot is the one that does, with NRT).

`coefficient(c, k)` reads element k of a per-element coefficient, or the one value of a uniform
one: a kernel written once compiles to a uniform specialization (scalars, nothing to stream)
and a per-element one (arrays), chosen by the types it is called with.
"""

from __future__ import annotations

import numba
from numba import types
from numba.extending import overload

FASTMATH = frozenset({"nsz", "arcp", "contract", "reassoc"})  # no nnan, ninf (NaN stays visible), no afn


def kernel(function=None, *, allocates: bool = False, **options):
    """`numba.njit` with the project's flags (usable bare or with extra options such as inline);
    `allocates`: the kernel creates arrays, so it needs NRT (see above)."""

    def wrap(f):
        return numba.njit(cache=True, fastmath=set(FASTMATH), nogil=True, _nrt=allocates, **options)(f)

    return wrap(function) if function is not None else wrap


def coefficient(c, k):
    """c[k] for an array, c for a scalar (plain Python; the compiled version is the overload below)."""
    return c if isinstance(c, int | float) else c[k]


@overload(coefficient, inline="always")
def _coefficient(c, k):
    if isinstance(c, types.Array):
        return lambda c, k: c[k]
    return lambda c, k: c

"""Freed memory back to the system after each published solve (glibc's `malloc_trim`; elsewhere nothing).

Why: a solve allocates its result arrays (a default Hertz pass: 158 MB) in the worker thread,
and the charts' JSON strings in viser's threads; the previous ones are freed. glibc keeps freed
chunks below its mmap threshold (which rises to 32 MB after large frees) in each thread's arena
instead of returning them, so the server's resident memory crept up from solve to solve while
Python's own allocations stayed flat (tracemalloc, benchmarks/README.md). `malloc_trim(0)` hands
the free pages of every arena back; it takes milliseconds, once per solve.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import lru_cache


@lru_cache(maxsize=1)
def _malloc_trim():
    name = ctypes.util.find_library("c")
    try:
        trim = ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):  # not glibc (macOS, musl): nothing to trim
        return None
    if trim is not None:
        trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim


def release_freed_memory() -> bool:
    """Return free heap pages to the system; True if this C library can (glibc)."""
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True

"""Compilation of the float-level kernels with numba (a dependency of the package).

``jit(fn)`` returns ``numba.njit(cache=True)(fn)`` when numba imports (and
``NUMBA_DISABLE_JIT`` is not set), else ``fn`` itself: one source, written in the subset of
Python numba compiles (module-level functions of floats, ints, tuples and float64 arrays; no
closures over non-constants, no ``bisect``), run compiled or as plain Python. The compiled
code keeps Python's float results bit for bit: numba compiles without fast-math, so LLVM
neither reassociates nor contracts a * b + c into a fused multiply-add, + - * / and sqrt
are IEEE 754 correctly rounded, and ``math.exp`` becomes a call of the C library's ``exp``,
the function CPython's ``math.exp`` calls (``tests/sc_envs/dynamics/test_leo_rtn_compiled.py``
compares each compiled kernel with its ``py_func``).

``cache=True`` writes the machine code next to the source (``__pycache__``), or, where that
is not writable (a read-only install), in the user's cache directory (``NUMBA_CACHE_DIR``
sets another): the first call in a fresh install compiles (1.5-3 s for the orbit-raise
kernels), later processes load it (numba's start-up, ~0.3 s for the import and ~0.4 s for
the first call, remains). Where no cache directory is writable the kernels are compiled in
each process.

Without numba (not installed, or ``NUMBA_DISABLE_JIT=1``) the results are the same but the
batched OrbitRaise-v0 is a Python loop over its rows: measured at 0.72x ``SyncVectorEnv``
at 256 copies, against 13x compiled (``benchmarks/bench_env_orbit_raise.py``); hence numba
is a dependency, not an extra.

``table(rows)`` holds constant tables (e.g. the atmosphere's layers) in the form each mode
reads fastest: a read-only (k, n) float64 array for compiled kernels (a tuple argument costs
numba's dispatcher ~20 ns per element), a tuple of float tuples for plain Python (array
indexing would return numpy scalars there).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

try:
    import numba
except ImportError:  # numba unavailable (e.g. a Python it does not support yet): plain Python
    numba = None

__all__ = ["ENABLED", "NUMBA_VERSION", "jit", "table"]

#: numba's version if it is installed, else None.
NUMBA_VERSION: str | None = None if numba is None else numba.__version__
#: Whether ``jit`` compiles (numba installed and its JIT not disabled).
ENABLED: bool = numba is not None and not numba.config.DISABLE_JIT


def jit(fn: Callable) -> Callable:
    """``fn`` compiled by ``numba.njit(cache=True)`` if ``ENABLED``, else ``fn`` unchanged;
    without a writable cache directory, compiled on first use in every process."""
    if not ENABLED:
        return fn
    try:
        return numba.njit(cache=True)(fn)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(fn)


def table(rows: Sequence[Sequence[float]]):
    """Rows of floats as a read-only float64 array if ``ENABLED``, else tuples of floats."""
    if ENABLED:
        array = np.array(rows, dtype=np.float64)
        array.flags.writeable = False
        return array
    return tuple(tuple(map(float, row)) for row in rows)

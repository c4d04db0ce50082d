"""Elementwise ``math`` functions on float64 arrays, for batched kernels that must round
as their scalar twins do.

numpy's +, -, *, / and sqrt are IEEE 754 correctly rounded, as Python's float operations
are, so a batched kernel written with them equals its scalar form bit for bit. numpy's
transcendental functions are not the C library's (``np.exp``, ``np.arccos``, ``np.hypot``
and ``np.log`` differ from ``math.exp``, ``math.acos``, ``math.hypot`` and ``math.log`` in
the last bit for some arguments, depending on the CPU's SIMD paths); ``math_map`` applies
the ``math`` function itself to every element.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["math_map"]


def math_map(fn: Callable[..., float], *arrays) -> np.ndarray:
    """``fn`` (a ``math`` function of floats) applied elementwise, as a float64 array.

    Args:
        fn: e.g. ``math.exp`` or ``math.hypot``, taking one float per array.
        *arrays: array-likes of one shape (converted to float64).

    Returns:
        ``fn(a[k], b[k], ...)`` for every index k, in the arrays' shape.
    """
    arrays = [np.asarray(a, dtype=np.float64) for a in arrays]
    first = arrays[0]
    values = map(fn, *(a.tolist() if a.ndim == 1 else a.ravel().tolist() for a in arrays))
    out = np.fromiter(values, np.float64, count=first.size)
    return out if first.ndim == 1 else out.reshape(first.shape)

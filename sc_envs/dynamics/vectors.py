"""3-vector algebra of the attitude and orbit kernels: the cross product and the
cross-product (skew-symmetric) matrix (thesis Sec. 2.2).

Pure functions on float64 arrays, batched over leading axes: a 3-vector has shape (..., 3)
and leading axes broadcast with numpy's rules.

Notation:
    a × b   cross product;  x^×  cross-product matrix, x^× y = x × y
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "skew"]

# Cyclic index permutations for the cross product: (a × b)_i = a_{i+1} b_{i+2} - a_{i+2} b_{i+1}.
_NEXT = np.array([1, 2, 0])
_NEXT2 = np.array([2, 0, 1])


def cross(a, b) -> np.ndarray:
    """Cross product a × b over the last axis, broadcasting leading axes.

    Same result as ``np.cross``, several times cheaper for the small arrays of a single
    state (``np.cross`` validates and moves axes on every call).

    Args:
        a, b: vectors, shape (..., 3) [any units].

    Returns:
        a × b, shape (..., 3) [unit of a times unit of b].
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a[..., _NEXT] * b[..., _NEXT2] - a[..., _NEXT2] * b[..., _NEXT]


def skew(v) -> np.ndarray:
    """Cross-product matrix v^× with v^× y = v × y.

    Args:
        v: vectors, shape (..., 3) [any unit].

    Returns:
        Skew-symmetric matrices, shape (..., 3, 3) [unit of v].
    """
    v = np.asarray(v, dtype=np.float64)
    neg = -v
    # Row-major [[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]], filled in place: a quarter of the
    # time of stacking the rows (~5 µs against ~23 µs at (29, 3); the FOH discretisation
    # calls it ~200 times an SCP iteration), the same bits (negation, no arithmetic).
    out = np.empty((*v.shape[:-1], 9))
    out[..., 0::4] = 0.0
    out[..., 1], out[..., 2] = neg[..., 2], v[..., 1]
    out[..., 3], out[..., 5] = v[..., 2], neg[..., 0]
    out[..., 6], out[..., 7] = neg[..., 1], v[..., 0]
    return out.reshape(*v.shape[:-1], 3, 3)

"""A memory fix for cvxpy's DPP compile of parametrised problems with second-order cones.

The symptom, measured on the pointing problem: K = 200 took 6 GB to compile, K = 601 asked for
26 GiB. The cause (found on the pointing problem) is one sparse product; this module replaces
it by an identical row selection for the duration of a ``with`` block. The engine applies it
around every PTR solve, so any problem module with cones benefits.
"""

from __future__ import annotations

import contextlib

import numpy as np
import scipy.sparse as sp

try:  # cvxpy internals: if they move, the fix degrades to a no-op instead of breaking.
    from cvxpy.reductions.solvers.conic_solvers import conic_solver as _conic_solver

    _PATCHABLE = hasattr(_conic_solver, "as_linear_operator") and hasattr(
        _conic_solver, "LinearOperator")
except ImportError:  # pragma: no cover - depends on the installed cvxpy
    _conic_solver, _PATCHABLE = None, False

__all__ = ["soc_restructure_by_row_permutation"]


@contextlib.contextmanager
def soc_restructure_by_row_permutation():
    """Make cvxpy's DPP compile of parametrised problems with second-order cones affordable.

    cvxpy (1.9) reorders the rows of each SOC block of its parameter tensor by multiplying
    with a 0/1 "spacing" matrix, on the tensor reshaped to (rows, (n_vars+1)(n_params+1));
    scipy's sparse product allocates work arrays of that column count, which is what made
    K = 200 take 6 GB and K = 601 ask for 26 GiB (see the module docstring). The spacing matrix of
    an SOC block is a permutation, so the product is a row selection, O(nnz) in memory.
    Within this context ``as_linear_operator`` turns permutation matrices into that row
    selection (identical result, ``tests/baselines/ocp/test_pointing.py``) and leaves every other
    operator
    alone. Measured at K = 121: compile 34.6 s and 6.7 GB peak without, 0.84 s and 0.16 GB
    with it. It patches a cvxpy module attribute for the duration of the block, so it is
    not thread-safe (the engine's subproblem cache is not either).
    """
    if not _PATCHABLE:
        yield
        return
    original = _conic_solver.as_linear_operator

    def as_linear_operator(linear_op):
        if sp.issparse(linear_op) and not isinstance(linear_op, _conic_solver.LinearOperator):
            m = sp.csr_array(linear_op)
            n = m.shape[0]
            if (m.shape == (n, n) and m.nnz == n and np.all(np.diff(m.indptr) == 1)
                    and np.all(m.data == 1) and np.unique(m.indices).size == n):
                rows = m.indices.copy()
                return _conic_solver.LinearOperator(lambda x: x[rows], m.shape)
        return original(linear_op)

    _conic_solver.as_linear_operator = as_linear_operator
    try:
        yield
    finally:
        _conic_solver.as_linear_operator = original

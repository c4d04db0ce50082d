"""Contracts of the LQR design (B.27), (B.33)-(B.34) that the mutation run found unchecked:
every inconsistent shape and every non-increasing time grid is refused, not only the ones
that numpy itself trips over.
Written against the survivors of results/mutation/REPORT.md, group lqr."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.lqr import discretize_error_dynamics, error_jacobians, riccati_gains
from sc_envs.spacecraft import AgileImager

N, n, m = 3, 4, 2


def _problem():
    rng = np.random.default_rng(7)
    A = np.eye(n) + 0.1 * rng.standard_normal((N, n, n))
    B = rng.standard_normal((N, n, m))
    Q = np.broadcast_to(np.eye(n), (N + 1, n, n)).copy()
    return A, B, Q, np.eye(m)


@pytest.mark.parametrize("which", ["A", "Q", "R"])
def test_riccati_refuses_each_inconsistent_shape_alone(which):
    """One operand at a time is given a wrong shape that numpy would broadcast or index
    without complaint (Q with N nodes instead of N + 1 runs to the end otherwise)."""
    A, B, Q, R = _problem()
    if which == "A":
        A = A[:, :, :1].repeat(n, axis=2)[: N - 1]
    elif which == "Q":
        Q = Q[:N]
    else:
        R = np.eye(1)
    with pytest.raises(ValueError, match="riccati_gains: inconsistent shapes"):
        riccati_gains(A, B, Q, R)


def test_riccati_accepts_the_consistent_shapes():
    gains, P = riccati_gains(*_problem())
    assert gains.shape == (N, m, n) and P.shape == (N + 1, n, n)
    np.testing.assert_array_equal(P[-1], np.eye(n))


@pytest.mark.parametrize("t_s", [[0.0], [0.0, 1.0, 1.0], [0.0, 2.0, 1.0]],
                         ids=["one-node", "repeated", "decreasing"])
def test_discretisation_refuses_node_times_that_are_not_increasing(t_s):
    """(B.27) is discretised over intervals t_k < t_k+1: a single node or a non-increasing
    grid is refused before any integration."""
    k = len(t_s)
    x_ref = np.zeros((k, 11))
    x_ref[:, 3] = 1.0
    with pytest.raises(ValueError, match="t_s must be increasing with >= 2 nodes"):
        discretize_error_dynamics(np.array(t_s), x_ref, np.zeros((k, 4)), AgileImager())


def _two_node_reference(k=3):
    x_ref = np.zeros((k, 11))
    x_ref[:, 3] = 1.0
    return np.arange(float(k)), x_ref, np.zeros((k, 4))


@pytest.mark.parametrize("which", ["states", "inputs"])
def test_discretisation_refuses_a_node_count_mismatch_in_either_array(which):
    t_s, x_ref, u_ref = _two_node_reference()
    if which == "states":
        x_ref = x_ref[:-1]
    else:
        u_ref = u_ref[:-1]
    with pytest.raises(ValueError, match=r"3 times, [23] states and [23] inputs"):
        discretize_error_dynamics(t_s, x_ref, u_ref, AgileImager())


@pytest.mark.parametrize("substeps", [0, 1.5, 2.5])
def test_discretisation_refuses_a_substep_count_that_is_not_a_positive_integer(substeps):
    with pytest.raises(ValueError, match="substeps must be a positive integer"):
        discretize_error_dynamics(*_two_node_reference(), AgileImager(), substeps)


def test_one_substep_is_accepted_and_is_one_rk4_step():
    """substeps = 1 is the smallest valid count (one RK4 step per interval); on a resting
    reference (Â constant, B̂ constant) it differs from 10 substeps only at RK4 truncation."""
    one = discretize_error_dynamics(*_two_node_reference(), AgileImager(), 1)
    ten = discretize_error_dynamics(*_two_node_reference(), AgileImager(), 10)
    for a, b in zip(one, ten):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_error_jacobians_broadcast_over_any_leading_shape():
    """(B.28)-(B.29) for a (2, 3) grid of reference states equal those of each state alone
    (the docstring's shapes (..., n, n), (..., n, n_r))."""
    rng = np.random.default_rng(3)
    x = np.zeros((2, 3, 11))
    q = rng.standard_normal((2, 3, 4))
    x[..., :4] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x[..., 4:] = 0.05 * rng.standard_normal((2, 3, 7))
    u = 0.01 * rng.standard_normal((2, 3, 4))
    A, B = error_jacobians(x, u, AgileImager())
    assert A.shape == (2, 3, 10, 10) and B.shape == (2, 3, 10, 4)
    for i in range(2):
        for j in range(3):
            A_ij, B_ij = error_jacobians(x[i, j], u[i, j], AgileImager())
            # batched products may round differently in the last bit
            np.testing.assert_allclose(A[i, j], A_ij, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(B[i, j], B_ij, rtol=1e-12, atol=1e-15)

"""FOH discretisation (2.105)-(2.113) at its smallest valid sizes, against the closed form
of the double integrator, and its input checks."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.scp.discretization import foh_discretize

A_C = np.array([[0.0, 1.0], [0.0, 0.0]])
B_C = np.array([[0.0], [1.0]])


def _f(x, u):
    return x @ A_C.T + u @ B_C.T


def _jac(x, u):
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    return np.broadcast_to(A_C, (*lead, 2, 2)), np.broadcast_to(B_C, (*lead, 2, 1))


@pytest.mark.parametrize("n_substeps", [1, 3])
def test_one_interval_with_one_substep_is_the_exact_double_integrator(n_substeps):
    """K = 2 nodes (one interval of length T = t_f) and a single RK4 step are valid sizes.

    With u linear in time RK4 is exact here, and the FOH model is (2.107) in closed form:
    Φ = [[1, T], [0, 1]], B⁻ = [T²/3, T/2], B⁺ = [T²/6, T/2], and Σ = ∂x(T)/∂T =
    [v0 + 2T u0/3 + T u1/3, (u0 + u1)/2]; ξ = -Σ T (the dynamics are bilinear in t_f).
    """
    t = 2.0
    x_ref = np.array([[0.3, -0.4], [9.0, 9.0]])  # the last node does not enter the model
    u_ref = np.array([[0.5], [-1.5]])
    model = foh_discretize(_f, _jac, x_ref, u_ref, t, n_substeps=n_substeps)
    v0, u0, u1 = x_ref[0, 1], u_ref[0, 0], u_ref[1, 0]
    np.testing.assert_allclose(model.A, [[[1.0, t], [0.0, 1.0]]], atol=1e-14)
    np.testing.assert_allclose(model.B_minus, [[[t * t / 3.0], [t / 2.0]]], atol=1e-14)
    np.testing.assert_allclose(model.B_plus, [[[t * t / 6.0], [t / 2.0]]], atol=1e-14)
    sigma = [v0 + 2.0 * t * u0 / 3.0 + t * u1 / 3.0, 0.5 * (u0 + u1)]
    np.testing.assert_allclose(model.Sigma, [sigma], atol=1e-14)
    np.testing.assert_allclose(model.xi, -model.Sigma * t, atol=1e-13)
    x_end = model.A[0] @ x_ref[0] + model.B_minus[0] @ u_ref[0] + model.B_plus[0] @ u_ref[1]
    np.testing.assert_allclose(model.x_end[0], x_end, atol=1e-13)


@pytest.mark.parametrize(("x_nodes", "u_nodes", "n_substeps"), [
    (1, 1, 10),    # one node: no interval
    (3, 4, 10),    # inputs on a different number of nodes
    (3, 3, 0),     # no RK4 step
    (3, 3, 2.5),   # not an integer
])
def test_bad_sizes_are_a_value_error(x_nodes, u_nodes, n_substeps):
    with pytest.raises(ValueError, match="foh_discretize"):
        foh_discretize(_f, _jac, np.zeros((x_nodes, 2)), np.zeros((u_nodes, 1)), 1.0,
                       n_substeps=n_substeps)

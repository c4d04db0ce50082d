"""Integrators: RK4 order of accuracy, batching, argument checks, solve_ivp reference."""

import numpy as np
import pytest

from sc_envs.dynamics.integrators import propagate, rk4, rk4_step


def harmonic(x, u):
    """x'' = -x + u as a first-order system; batched over leading axes."""
    return np.stack([x[..., 1], -x[..., 0] + u[..., 0]], axis=-1)


def exact_harmonic(x0, t):
    c, s = np.cos(t), np.sin(t)
    return np.array([c * x0[0] + s * x0[1], -s * x0[0] + c * x0[1]])


def test_rk4_is_fourth_order():
    x0, u = np.array([1.0, 0.5]), np.zeros(1)
    errors = []
    for n in (10, 20, 40):
        x = rk4(harmonic, 2.0, n)(x0, u)
        errors.append(np.linalg.norm(x - exact_harmonic(x0, 2.0)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.15), orders


def test_rk4_batched_equals_single():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(5, 2))
    u = rng.normal(size=(5, 1))
    batched = rk4_step(harmonic, x, u, 0.1)
    single = np.array([rk4_step(harmonic, x[i], u[i], 0.1) for i in range(5)])
    np.testing.assert_array_equal(batched, single)


@pytest.mark.parametrize(("dt", "n"), [(0.0, 1), (-1.0, 1), (1.0, 0), (1.0, 1.5)])
def test_rk4_rejects_bad_arguments(dt, n):
    with pytest.raises(ValueError, match="rk4"):
        rk4(harmonic, dt, n)


def test_propagate_matches_closed_form_with_input():
    x0 = np.array([0.3, -0.2])
    # Constant forcing u = 1 shifts the equilibrium to x = 1.
    sol = propagate(harmonic, x0, (0.0, 10.0), lambda t: np.ones(1), t_eval=np.array([10.0]))
    expected = exact_harmonic(x0 - np.array([1.0, 0.0]), 10.0) + np.array([1.0, 0.0])
    np.testing.assert_allclose(sol.y[:, -1], expected, rtol=0, atol=1e-10)

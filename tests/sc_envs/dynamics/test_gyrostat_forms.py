"""The gyrostat (3.3) in its forms, equal to each other: the scalar form
(``dynamics.gyrostat``: ``gyrostat_rates``, ``control_step``), the batched reference
(``attitude.gyrostat_rhs`` / ``gyrostat_jacobians``) and the vehicle-bound batched form
(``attitude.GyrostatModel``), for the Table 3.1 vehicle, a tilted inertia and a
six-wheel vehicle (the general-n_r paths)."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics import gyrostat
from sc_envs.dynamics.attitude import (
    GyrostatModel,
    gyrostat_jacobians,
    gyrostat_rhs,
    make_gyrostat_rhs,
)
from sc_envs.dynamics.integrators import rk4
from sc_envs.spacecraft import AgileImager

TABLE_3_1 = AgileImager()
TILTED = TABLE_3_1.with_inertia([[8.5, 0.3, -0.2], [0.3, 8.1, 0.4], [-0.2, 0.4, 6.0]])
SIX_WHEELS = AgileImager(actuator_jacobian=np.hstack([np.eye(3), -np.eye(3) + 0.1]))
VEHICLES = pytest.mark.parametrize("vehicle", [TABLE_3_1, TILTED, SIX_WHEELS],
                                   ids=["table_3_1", "tilted", "six_wheels"])


def _states(rng, vehicle, n):
    x = np.hstack([rng.standard_normal((n, 4)), 0.2 * rng.standard_normal((n, 3)),
                   0.5 * rng.uniform(-1, 1, (n, vehicle.n_wheels))])
    x[:, :4] /= np.linalg.norm(x[:, :4], axis=1, keepdims=True)
    u = vehicle.wheel_torque_max_Nm * rng.uniform(-1, 1, (n, vehicle.n_wheels))
    return x, u


def _relative(value, reference):
    return np.max(np.abs(np.asarray(value) - reference)) / np.max(np.abs(reference))


@VEHICLES
def test_batched_forms_agree(vehicle):
    x, u = _states(np.random.default_rng(1), vehicle, 300)
    model = GyrostatModel(vehicle)
    assert (model.nx, model.nu) == (7 + vehicle.n_wheels, vehicle.n_wheels)
    reference = gyrostat_rhs(x, u, vehicle)
    assert _relative(model.rhs(x, u), reference) < 1e-12
    a, b = model.jacobians(x, u)
    a_ref, b_ref = gyrostat_jacobians(x, u, vehicle)
    assert _relative(a, a_ref) < 1e-12 and _relative(b, b_ref) < 1e-12
    # The kinematic rows are one code: equal bit for bit.
    np.testing.assert_array_equal(a[:, :4], a_ref[:, :4])
    np.testing.assert_array_equal(b, b_ref)
    # Leading axes broadcast as in the reference.
    grid = x[:6].reshape(2, 3, -1)
    assert _relative(model.rhs(grid, u[0]), gyrostat_rhs(grid, u[0], vehicle)) < 1e-12
    assert model.jacobians(x[0], u[:5])[0].shape == (5, model.nx, model.nx)


@VEHICLES
def test_scalar_form_equals_the_batched_forms(vehicle):
    x, u = _states(np.random.default_rng(2), vehicle, 50)
    model = GyrostatModel(vehicle)
    reference = gyrostat_rhs(x, u, vehicle)
    for xk, uk, rk in zip(x, u, reference):
        assert _relative(model.rhs_one(xk, uk), rk) < 1e-12
    assert _relative(np.stack([model.rhs_one(xk, uk) for xk, uk in zip(x, u)]),
                     model.rhs(x, u)) < 1e-12


@pytest.mark.parametrize("vehicle", [TABLE_3_1, TILTED], ids=["table_3_1", "tilted"])
@pytest.mark.parametrize("torque_ext", [None, (0.03, -0.02, 0.05)], ids=["free", "external"])
def test_scalar_control_step_is_rk4_of_the_batched_form(vehicle, torque_ext):
    """Away from wheel saturation ``control_step`` is RK4 of ``gyrostat_rhs`` (then the
    quaternion renormalised); its array path equals its float path bit for bit."""
    rng = np.random.default_rng(3)
    c = gyrostat.gyrostat_coefficients(vehicle, 1.0, 3)
    x, u = _states(rng, vehicle, 10)
    x[:, 7:] *= 0.3  # far from rho_max: no clipping within the step
    for xk, uk in zip(x, u):
        expected = rk4(make_gyrostat_rhs(vehicle, torque_ext), 1.0, 3)(xk, uk)
        expected[:4] /= np.linalg.norm(expected[:4])
        got, _ = gyrostat.control_step(xk.tolist(), uk.tolist(), c, torque_ext=torque_ext)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    ext = None if torque_ext is None else [np.full(len(x), t) for t in torque_ext]
    batched, energy = gyrostat.control_step(list(x.T), list(u.T), c, gyrostat.ARRAY_OPS,
                                            torque_ext=ext)
    for i, (xk, uk) in enumerate(zip(x, u)):
        single, energy_i = gyrostat.control_step(xk.tolist(), uk.tolist(), c,
                                                 torque_ext=torque_ext)
        assert np.array_equal(np.array(batched)[:, i], single) and energy[i] == energy_i

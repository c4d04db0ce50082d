"""Orbital-acceleration Jacobians where the batch tests do not look: the default perturbation
set of ``leo_jacobians`` against finite differences of the default ``leo_rhs`` (C.123)-(C.125),
the drag Jacobian (C.76) at low speed, and the thrust Jacobians (C.79)-(C.80) with the mass
and the thrust batched differently, and one state against a batch of inputs."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.orbital import (
    drag_accel,
    drag_accel_jacobians,
    leo_jacobians,
    leo_rhs,
    thrust_accel_jacobians,
)
from sc_envs.spacecraft import LowThrustSmallsat

VEHICLE = LowThrustSmallsat()


def _central_difference(f, y, steps):
    """∂f/∂y, one column per component of y, each from ±steps[j] along it."""
    shifts = np.diag(np.asarray(steps, dtype=np.float64))
    return np.stack([(f(y + d) - f(y - d)) / (2.0 * d[j]) for j, d in enumerate(shifts)], axis=-1)


def _leo_state(altitude_m=253.7e3):
    """A circular-speed state at 42 deg latitude (J2 and drag both matter), 2 % off circular."""
    lat = np.radians(42.0)
    r = (R_EARTH_M + altitude_m) * np.array([np.cos(lat), 0.0, np.sin(lat)])
    speed = 1.02 * np.sqrt(MU_EARTH_M3_S2 / np.linalg.norm(r))
    v = speed * np.array([0.0, 0.8, 0.6])
    return np.concatenate([r, v, [90.0]]), np.array([0.03, -0.02, 0.05])


def test_default_jacobians_are_those_of_the_default_rhs():
    """Without flags both include J2 and drag; A = D_x f, B = D_u f by central differences."""
    x, u = _leo_state()
    a, b = leo_jacobians(x, u, VEHICLE)
    a_fd = _central_difference(lambda y: leo_rhs(y, u, VEHICLE), x, [1.0] * 3 + [0.01] * 3 + [1e-3])
    b_fd = _central_difference(lambda t: leo_rhs(x, t, VEHICLE), u, [1e-5] * 3)
    dr, dv = a[3:6, 0:3], a[3:6, 3:6]
    np.testing.assert_allclose(dr, a_fd[3:6, 0:3], rtol=0, atol=1e-7 * np.abs(dr).max())
    assert np.abs(dv).max() > 0.0
    np.testing.assert_allclose(dv, a_fd[3:6, 3:6], rtol=0, atol=1e-4 * np.abs(dv).max())
    np.testing.assert_allclose(b, b_fd, rtol=0, atol=1e-7 * np.abs(b).max())


@pytest.mark.parametrize("speed", [0.3, 0.9, 30.0])
def test_drag_velocity_jacobian_matches_finite_differences_at_low_speed(speed):
    """(C.76) holds at any speed, not only at orbital speed (the guard is for v = 0 only)."""
    r = np.array([R_EARTH_M + 300.4e3, 0.0, 0.0])
    v = speed * np.array([0.6, -0.48, 0.64])
    m = 90.0
    cd, area = VEHICLE.drag_coefficient, VEHICLE.drag_area_m2
    _, d_v, _ = drag_accel_jacobians(r, v, m, cd, area)
    fd = _central_difference(lambda w: drag_accel(r, w, m, cd, area), v, [1e-4 * speed] * 3)
    np.testing.assert_allclose(d_v, fd, rtol=0, atol=1e-6 * np.abs(d_v).max())


@pytest.mark.parametrize(("m_shape", "t_shape"), [((5,), ()), ((), (5,)), ((2, 1), (4,))])
def test_thrust_jacobians_broadcast_mass_against_thrust(m_shape, t_shape):
    """D_m a_T = -T/m², D_T a_T = I/m (C.79)-(C.80) over the broadcast of both batches."""
    rng = np.random.default_rng(21)
    m = rng.uniform(80.0, 100.0, m_shape)
    thrust = rng.uniform(-0.1, 0.1, (*t_shape, 3))
    lead = np.broadcast_shapes(m_shape, t_shape)
    d_m, d_t = thrust_accel_jacobians(m, thrust)
    assert d_m.shape == (*lead, 3) and d_t.shape == (*lead, 3, 3)
    mb, tb = np.broadcast_to(m, lead), np.broadcast_to(thrust, (*lead, 3))
    np.testing.assert_allclose(d_m, -tb / mb[..., None] ** 2, rtol=1e-15)
    np.testing.assert_allclose(d_t, np.eye(3) / mb[..., None, None], rtol=1e-15)


@pytest.mark.parametrize(("x_lead", "u_lead"), [((), (4,)), ((2, 1), (3,))])
def test_a_state_broadcasts_against_a_batch_of_inputs(x_lead, u_lead):
    """One state (or a column of states) with several thrusts: the per-pair dynamics."""
    x0, u0 = _leo_state()
    rng = np.random.default_rng(22)
    x = np.broadcast_to(x0, (*x_lead, 7)) + np.concatenate(
        [rng.normal(scale=1e3, size=(*x_lead, 3)), np.zeros((*x_lead, 4))], axis=-1)
    u = u0 + rng.uniform(-0.01, 0.01, (*u_lead, 3))
    lead = np.broadcast_shapes(x_lead, u_lead)
    xb, ub = np.broadcast_to(x, (*lead, 7)), np.broadcast_to(u, (*lead, 3))
    rhs = leo_rhs(x, u, VEHICLE)
    a, b = leo_jacobians(x, u, VEHICLE)
    assert rhs.shape == (*lead, 7) and a.shape == (*lead, 7, 7) and b.shape == (*lead, 7, 3)
    for idx in np.ndindex(*lead):
        np.testing.assert_allclose(rhs[idx], leo_rhs(xb[idx], ub[idx], VEHICLE), rtol=1e-13)
        a1, b1 = leo_jacobians(xb[idx], ub[idx], VEHICLE)
        np.testing.assert_allclose(a[idx], a1, rtol=1e-13, atol=1e-25)
        np.testing.assert_allclose(b[idx], b1, rtol=1e-13, atol=1e-25)

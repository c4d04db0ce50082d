"""Solar-sail SRP acceleration (C.145), its Jacobians (C.82)-(C.86) and the heliocentric
dynamics (C.146)-(C.151).

Jacobian error measure: central finite differences with a step per variable proportional
to its scale (2e-6 ||r||, 2e-6 ||v||, 2e-6 rad for the angles); the Jacobians are
multiplied on the right by S = diag(||r|| I3, ||v|| I3, 1, 1) and each output row is
compared as ||(J - J_fd) S||_row / ||J_fd S||_row.
"""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.orbit_elements import elements_to_rv
from sc_envs.dynamics.orbit_geometry import radial_unit, to_rtn
from sc_envs.dynamics.solar_sail import (
    sail_accel,
    sail_accel_jacobians,
    sail_jacobians,
    sail_rhs,
)
from sc_envs.spacecraft import SolarSail

N_STATES = 120
FD_REL_STEP = 2e-6
JAC_RTOL = 1e-6
A_C = 1.0e-3  # characteristic acceleration [m/s^2]
SAIL = SolarSail(characteristic_accel_m_s2=A_C)


def heliocentric_cases():
    """Heliocentric states at 0.8-2.5 AU with cone in (-pi/2, pi/2), clock in [0, 2 pi)."""
    rng = np.random.default_rng(43)
    n = N_STATES
    e = rng.uniform(0.0, 0.06, n)
    a = rng.uniform(0.85, 2.35, n) * AU_M  # r = a (1 +- e) stays within 0.8-2.5 AU
    i = rng.uniform(0.0, np.pi, n)
    r, v = elements_to_rv(a, e, i, *(rng.uniform(0, 2 * np.pi, (3, n))), MU_SUN_M3_S2)
    cone = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, n)
    clock = rng.uniform(0.0, 2.0 * np.pi, n)
    return r, v, cone, clock


@pytest.fixture(scope="module")
def sail_cases():
    return heliocentric_cases()


def _scale(r, v):
    return np.concatenate([np.repeat(np.linalg.norm(r, axis=-1)[:, None], 3, -1),
                           np.repeat(np.linalg.norm(v, axis=-1)[:, None], 3, -1),
                           np.ones((len(r), 2))], axis=-1)


def _central_difference(func, z, scale):
    """J_fd of func(z) (N, m) w.r.t. z (N, k) with per-variable steps, shape (N, m, k)."""
    columns = []
    for j in range(z.shape[-1]):
        dz = np.zeros_like(z)
        dz[:, j] = FD_REL_STEP * scale[:, j]
        columns.append((func(z + dz) - func(z - dz)) / (2.0 * dz[:, j, None]))
    return np.stack(columns, axis=-1)


def _row_rel_error(jac, jac_fd, scale):
    diff = np.linalg.norm((jac - jac_fd) * scale[:, None, :], axis=-1)
    return diff / np.linalg.norm(jac_fd * scale[:, None, :], axis=-1)


def test_accel_jacobians_match_central_difference(sail_cases):
    r, v, cone, clock = sail_cases
    z = np.concatenate([r, v, cone[:, None], clock[:, None]], axis=-1)
    scale = _scale(r, v)

    def accel(z):
        return sail_accel(z[:, :3], z[:, 3:6], z[:, 6], z[:, 7], A_C)

    jac_fd = _central_difference(accel, z, scale)
    d_r, d_v, d_alpha, d_beta = sail_accel_jacobians(r, v, cone, clock, A_C)
    jac = np.concatenate([d_r, d_v, d_alpha[..., None], d_beta[..., None]], axis=-1)
    err = _row_rel_error(jac, jac_fd, scale)
    assert err.max() <= JAC_RTOL, f"max rel error {err.max():.2e}"
    # each block on its own, so a small block cannot hide behind a large one
    for cols in (slice(0, 3), slice(3, 6), slice(6, 7), slice(7, 8)):
        block_err = _row_rel_error(jac[..., cols], jac_fd[..., cols], scale[:, cols])
        assert block_err.max() <= JAC_RTOL


def test_state_space_jacobians_match_central_difference(sail_cases):
    r, v, cone, clock = sail_cases
    x = np.concatenate([r, v], axis=-1)
    u = np.stack([cone, clock], axis=-1)
    scale = _scale(r, v)
    a_mat, b_mat = sail_jacobians(x, u, SAIL)
    a_fd = _central_difference(lambda x_: sail_rhs(x_, u, SAIL), x, scale[:, :6])
    b_fd = _central_difference(lambda u_: sail_rhs(x, u_, SAIL), u, scale[:, 6:])
    np.testing.assert_array_equal(a_mat[:, :3], np.broadcast_to(
        np.hstack([np.zeros((3, 3)), np.eye(3)]), (len(x), 3, 6)))
    np.testing.assert_array_equal(b_mat[:, :3], 0.0)
    assert _row_rel_error(a_mat[:, 3:], a_fd[:, 3:], scale[:, :6]).max() <= JAC_RTOL
    assert _row_rel_error(b_mat[:, 3:], b_fd[:, 3:], scale[:, 6:]).max() <= JAC_RTOL


def test_rhs_is_velocity_and_gravity_plus_srp(sail_cases):
    r, v, cone, clock = sail_cases
    xdot = sail_rhs(np.concatenate([r, v], -1), np.stack([cone, clock], -1), SAIL)
    np.testing.assert_array_equal(xdot[:, :3], v)
    gravity = -MU_SUN_M3_S2 * r / np.linalg.norm(r, axis=-1, keepdims=True) ** 3
    np.testing.assert_allclose(xdot[:, 3:], gravity + sail_accel(r, v, cone, clock, A_C),
                               rtol=1e-13)


@pytest.mark.parametrize("clock", [0.0, 1.0, np.pi, 5.5])
def test_sun_facing_sail_at_1au_gives_characteristic_accel(clock):
    rng = np.random.default_rng(1)
    direction = rng.normal(size=(10, 3))
    r = AU_M * direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    v = rng.normal(size=(10, 3)) * 3e4
    accel = sail_accel(r, v, 0.0, clock, A_C)
    np.testing.assert_allclose(accel, A_C * radial_unit(r), rtol=0, atol=1e-15 * A_C)


def test_magnitude_scales_as_inverse_square_distance(sail_cases):
    r, v, cone, clock = sail_cases
    base = sail_accel(r, v, cone, clock, A_C)
    for factor in (0.5, 1.7, 3.0):
        scaled = sail_accel(factor * r, v, cone, clock, A_C)
        err = np.linalg.norm(scaled - base / factor**2, axis=-1)
        assert np.max(err / np.linalg.norm(base / factor**2, axis=-1)) <= 1e-13


def test_accel_is_along_sail_normal_with_cos2_magnitude(sail_cases):
    """(C.140): a_S = a_c (r_AU/r)^2 cos^2(alpha) n^, n^ from (C.129)."""
    r, v, cone, clock = sail_cases
    accel_rtn = to_rtn(sail_accel(r, v, cone, clock, A_C), r, v)
    normal_rtn = np.stack([np.cos(cone), np.sin(cone) * np.sin(clock),
                           np.sin(cone) * np.cos(clock)], axis=-1)
    scale = A_C * (AU_M / np.linalg.norm(r, axis=-1)) ** 2 * np.cos(cone) ** 2
    np.testing.assert_allclose(accel_rtn, scale[:, None] * normal_rtn, rtol=0,
                               atol=1e-14 * A_C * 1.6)


def test_radial_component_never_negative():
    rng = np.random.default_rng(5)
    n = 2000
    r = rng.normal(size=(n, 3)) * AU_M
    v = rng.normal(size=(n, 3)) * 3e4
    cone = rng.uniform(-np.pi / 2, np.pi / 2, n)
    clock = rng.uniform(0, 2 * np.pi, n)
    radial = np.sum(sail_accel(r, v, cone, clock, A_C) * radial_unit(r), axis=-1)
    expected = A_C * (AU_M / np.linalg.norm(r, axis=-1)) ** 2 * np.cos(cone) ** 3
    assert radial.min() >= -1e-18
    np.testing.assert_allclose(radial, expected, rtol=1e-12, atol=1e-20)


def test_negative_cone_equals_clock_rotated_by_pi(sail_cases):
    r, v, cone, clock = sail_cases
    np.testing.assert_allclose(sail_accel(r, v, -cone, clock, A_C),
                               sail_accel(r, v, cone, clock + np.pi, A_C), rtol=0,
                               atol=1e-15 * A_C * 1.6)


def test_tangential_accel_peaks_at_35_deg_cone():
    """a_T = a_c sin(a) cos^2(a) (beta = pi/2) peaks at tan(a) = 1/sqrt(2), ~35.26 deg, the
    cone angle the thesis reports for raising the semi-major axis (Sec. 4.3)."""
    r = np.array([AU_M, 0.0, 0.0])
    v = np.array([0.0, 29.78e3, 0.0])
    cone = np.linspace(0.0, np.pi / 2, 90_001)  # 1e-3 deg grid
    tangential = to_rtn(sail_accel(r, v, cone, np.pi / 2, A_C), r, v)[:, 1]
    best = np.rad2deg(cone[np.argmax(tangential)])
    optimum = np.arctan(1.0 / np.sqrt(2.0))
    assert abs(best - np.rad2deg(optimum)) <= 1e-3
    assert abs(np.rad2deg(optimum) - 35.26) < 0.01
    np.testing.assert_allclose(tangential.max(), A_C * 2.0 / (3.0 * np.sqrt(3.0)), rtol=1e-9)
    # the analytic cone derivative (C.85) vanishes there and changes sign
    d_alpha = [to_rtn(sail_accel_jacobians(r, v, c, np.pi / 2, A_C)[2], r, v)[1]
               for c in (optimum - 0.01, optimum, optimum + 0.01)]
    assert d_alpha[0] > 0 > d_alpha[2]
    assert abs(d_alpha[1]) <= 1e-14 * A_C


def test_batched_equals_looped(sail_cases):
    r, v, cone, clock = (a[:12] for a in sail_cases)
    x = np.concatenate([r, v], -1).reshape(3, 4, 6)
    u = np.stack([cone, clock], -1).reshape(3, 4, 2)
    batched = (sail_rhs(x, u, SAIL), *sail_jacobians(x, u, SAIL),
               *sail_accel_jacobians(x[..., :3], x[..., 3:], u[..., 0], u[..., 1], A_C))
    for idx in np.ndindex(3, 4):
        looped = (sail_rhs(x[idx], u[idx], SAIL), *sail_jacobians(x[idx], u[idx], SAIL),
                  *sail_accel_jacobians(x[idx][:3], x[idx][3:], u[idx][0], u[idx][1], A_C))
        for b, lo in zip(batched, looped):
            np.testing.assert_allclose(b[idx], lo, rtol=1e-15, atol=0)

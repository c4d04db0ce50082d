"""Gyrostat dynamics: Jacobians vs finite differences, invariants, envelopes, ADCS metrics."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics.attitude import (
    N_OMEGA,
    N_QUAT,
    RHO_START,
    adcs_energy_J,
    adcs_power_W,
    gyrostat_jacobians,
    gyrostat_rhs,
    inertial_angular_momentum,
    make_gyrostat_rhs,
    momentum_envelope_Nms,
    rotational_energy_J,
    split_state,
    state_dim,
    torque_envelope_Nm,
)
from sc_envs.dynamics.integrators import propagate, rk4
from sc_envs.dynamics.quaternion import (
    attitude_error_angle_rad,
    quat_to_rotation_matrix,
    random_quaternion,
)
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
# A full, non-diagonal inertia exercises every term of (B.52) (Table 3.1's J is diagonal).
SKEWED = VEHICLE.with_inertia([[8.5, 0.3, -0.2], [0.3, 7.9, 0.15], [-0.2, 0.15, 6.0]])
N_STATES = 128


def _random_states(rng, n, rate=0.2, momentum=0.8, torque=0.06):
    q = random_quaternion(rng, (n,))
    omega = rng.uniform(-rate, rate, (n, N_OMEGA))
    rho = rng.uniform(-momentum, momentum, (n, VEHICLE.n_wheels))
    u = rng.uniform(-torque, torque, (n, VEHICLE.n_wheels))
    return np.concatenate([q, omega, rho], axis=-1), u


def _central_difference(f, z, step):
    """∂f/∂z for a batch z (n, m) by central differences; returns (n, len(f), m)."""
    cols = []
    for j in range(z.shape[-1]):
        dz = np.zeros(z.shape[-1])
        dz[j] = step
        cols.append((f(z + dz) - f(z - dz)) / (2 * step))
    return np.stack(cols, axis=-1)


def _relative_error(a, a_ref):
    """Per-sample ||A - A_ref||_F / max(||A_ref||_F, 1e-8)."""
    num = np.linalg.norm(a - a_ref, axis=(-2, -1))
    return num / np.maximum(np.linalg.norm(a_ref, axis=(-2, -1)), 1e-8)


@pytest.mark.parametrize("vehicle", [VEHICLE, SKEWED], ids=["table3.1", "full-inertia"])
@pytest.mark.parametrize("with_torque_ext", [False, True])
def test_jacobians_match_central_differences(vehicle, with_torque_ext):
    rng = np.random.default_rng(7 + with_torque_ext)
    x, u = _random_states(rng, N_STATES)
    tau_ext = rng.uniform(-1e-3, 1e-3, (N_STATES, 3)) if with_torque_ext else None
    A, B = gyrostat_jacobians(x, u, vehicle, tau_ext)
    nx = state_dim(vehicle)
    assert A.shape == (N_STATES, nx, nx)
    assert B.shape == (N_STATES, nx, vehicle.n_wheels)
    # f is at most quadratic in (x, u), so central differences are exact up to rounding.
    A_fd = _central_difference(lambda z: gyrostat_rhs(z, u, vehicle, tau_ext), x, 1e-5)
    B_fd = _central_difference(lambda z: gyrostat_rhs(x, z, vehicle, tau_ext), u, 1e-5)
    assert _relative_error(A, A_fd).max() <= 1e-6
    assert _relative_error(B, B_fd).max() <= 1e-6


def test_jacobian_blocks_follow_appendix_b6():
    x, u = _random_states(np.random.default_rng(3), 1)
    x, u = x[0], u[0]
    A, B = gyrostat_jacobians(x, u, VEHICLE)
    wx, wy, wz = x[4:7]
    b50 = 0.5 * np.array([[0, wz, -wy, wx], [-wz, 0, wx, wy], [wy, -wx, 0, wz],
                          [-wx, -wy, -wz, 0]])
    q1, q2, q3, q4 = x[:4]
    b51 = 0.5 * np.array([[q4, -q3, q2], [q3, q4, -q1], [-q2, q1, q4], [-q1, -q2, -q3]])
    np.testing.assert_allclose(A[:4, :4], b50, atol=1e-16)
    np.testing.assert_allclose(A[:4, 4:7], b51, atol=1e-16)
    np.testing.assert_array_equal(A[RHO_START:], 0.0)
    np.testing.assert_array_equal(A[4:7, :4], 0.0)
    j_inv = np.linalg.inv(VEHICLE.inertia_kg_m2)
    np.testing.assert_allclose(B[4:7], -j_inv @ VEHICLE.actuator_jacobian, atol=1e-16)
    np.testing.assert_array_equal(B[RHO_START:], np.eye(4))
    np.testing.assert_array_equal(B[:4], 0.0)


def test_rhs_matches_equations_of_motion():
    rng = np.random.default_rng(11)
    x, u = _random_states(rng, 1)
    x, u = x[0], u[0]
    tau_ext = np.array([1e-3, -2e-3, 5e-4])
    _, w, rho = split_state(x)
    j, a_r = VEHICLE.inertia_kg_m2, VEHICLE.actuator_jacobian
    w_dot = np.linalg.solve(j, -np.cross(w, j @ w + a_r @ rho) - a_r @ u + tau_ext)
    xdot = gyrostat_rhs(x, u, VEHICLE, tau_ext)
    np.testing.assert_allclose(xdot[N_QUAT:RHO_START], w_dot, rtol=1e-13, atol=1e-18)
    np.testing.assert_array_equal(xdot[RHO_START:], u)


def test_batched_equals_loop():
    rng = np.random.default_rng(5)
    x, u = _random_states(rng, 9)
    tau_ext = rng.uniform(-1e-3, 1e-3, (9, 3))
    f = gyrostat_rhs(x, u, SKEWED, tau_ext)
    A, B = gyrostat_jacobians(x, u, SKEWED)
    h = inertial_angular_momentum(x, SKEWED)
    e = rotational_energy_J(x, SKEWED)
    for i in range(9):
        # Equal up to the summation order of the matrix products (entries are O(0.1-1)).
        np.testing.assert_allclose(f[i], gyrostat_rhs(x[i], u[i], SKEWED, tau_ext[i]),
                                   rtol=1e-14, atol=1e-16)
        a_i, b_i = gyrostat_jacobians(x[i], u[i], SKEWED)
        np.testing.assert_allclose(A[i], a_i, rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose(B[i], b_i, rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose(h[i], inertial_angular_momentum(x[i], SKEWED), atol=1e-16)
        np.testing.assert_allclose(e[i], rotational_energy_J(x[i], SKEWED), atol=1e-16)
    # A 2-D batch (nodes x samples) gives the same numbers as the flat batch.
    A2, _ = gyrostat_jacobians(x.reshape(3, 3, -1), u.reshape(3, 3, -1), SKEWED)
    np.testing.assert_array_equal(A2.reshape(A.shape), A)


def _torque_free_initial_state():
    x0 = np.concatenate([
        [0.1, -0.3, 0.2, 0.927], [0.05, -0.12, 0.18], [0.4, -0.25, 0.6, -0.7],
    ])
    x0[:4] /= np.linalg.norm(x0[:4])
    return x0


def _relative_drift(values):
    ref = values[0]
    scale = np.linalg.norm(ref)
    return np.max(np.linalg.norm(values - ref, axis=-1) if values.ndim > 1
                  else np.abs(values - ref)) / scale


def test_torque_free_gyrostat_conserves_momentum_energy_and_norm():
    # u = 0, τ_ext = 0: ρ_r is constant and J ω̇ = -ω × h, so h_I = R(q) h and
    # E = 1/2 ω^T J ω are first integrals (see rotational_energy_J).
    x0 = _torque_free_initial_state()
    f = make_gyrostat_rhs(SKEWED)
    zero_u = np.zeros(SKEWED.n_wheels)
    sol = propagate(f, x0, (0.0, 1000.0), lambda t: zero_u, t_eval=np.linspace(0, 1000, 201),
                    rtol=1e-12, atol=1e-12)
    states = sol.y.T
    assert _relative_drift(inertial_angular_momentum(states, SKEWED)) < 1e-9
    assert _relative_drift(rotational_energy_J(states, SKEWED)) < 1e-9
    np.testing.assert_allclose(np.linalg.norm(states[:, :4], axis=-1), 1.0, atol=1e-9)
    np.testing.assert_array_equal(states[:, RHO_START:],
                                  np.broadcast_to(x0[RHO_START:], states[:, RHO_START:].shape))
    # The attitude does move, so the checks above are not trivial.
    assert attitude_error_angle_rad(states[0, :4], states[:, :4]).max() > 1.0


def test_rotor_torques_are_internal_and_external_torque_drives_momentum():
    rng = np.random.default_rng(2)
    x, u = _random_states(rng, 32)
    tau_ext = rng.uniform(-1e-2, 1e-2, (32, 3))
    dt = 1e-4
    for ext in (None, tau_ext):
        xdot = gyrostat_rhs(x, u, VEHICLE, ext)
        h_rate = (inertial_angular_momentum(x + dt * xdot, VEHICLE)
                  - inertial_angular_momentum(x - dt * xdot, VEHICLE)) / (2 * dt)
        # dh_I/dt = R(q) τ_ext: the wheels only redistribute momentum inside the body.
        expected = 0.0 if ext is None else np.einsum(
            "nij,nj->ni", quat_to_rotation_matrix(x[:, :4]), ext)
        # central difference, O(dt²): measured 6.9e-11
        np.testing.assert_allclose(h_rate, expected, atol=3e-10)


@pytest.mark.parametrize("n_substeps, bound_rad", [(1, 5e-4), (4, 1.5e-6)])
def test_rk4_control_step_accuracy(n_substeps, bound_rad):
    # 1 s control steps, RK4 sub-steps, 600 s torque-free motion vs a tight solve_ivp.
    # Measured (Table 3.1 vehicle, |ω| = 0.22 rad/s, wheels at 0.25-0.7 N m s), max over
    # the 600 steps of the attitude error angle / |‖q‖ - 1| / relative drift of h_I:
    #   1 sub-step   2.6e-4 rad / 7.8e-6 / 2.5e-5
    #   2 sub-steps  1.4e-5 rad / 2.5e-7 / 7.2e-7
    #   4 sub-steps  7.7e-7 rad / 7.7e-9 / 2.9e-8
    #  10 sub-steps  1.8e-8 rad / 8.2e-11 / 7.5e-10
    # The bounds below are about twice the measured values (fourth-order convergence).
    x0 = _torque_free_initial_state()
    f = make_gyrostat_rhs(VEHICLE)
    zero_u = np.zeros(VEHICLE.n_wheels)
    t = np.arange(0.0, 601.0)
    ref = propagate(f, x0, (0.0, 600.0), lambda _: zero_u, t_eval=t, rtol=1e-12,
                    atol=1e-12).y.T
    step = rk4(f, 1.0, n_substeps)
    x = x0.copy()
    worst = 0.0
    for k in range(1, len(t)):
        x = step(x, zero_u)
        worst = max(worst, attitude_error_angle_rad(ref[k, :4], x[:4]))
    assert worst < bound_rad


def test_torque_envelope_of_table_3_1_vehicle():
    # (B.24): τ_max ||A_r^T d||_1 = 0.06 * 4 * 0.68 about x, y and 0.06 * 4 * 0.26 about z.
    axes = np.eye(3)
    np.testing.assert_allclose(torque_envelope_Nm(VEHICLE, axes), [0.1632, 0.1632, 0.0624],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(momentum_envelope_Nms(VEHICLE, axes),
                               [0.8 * 2.72, 0.8 * 2.72, 0.8 * 1.04], rtol=0, atol=1e-12)
    # Scale-free in d, and equal to the value of the LP (B.20) at the vertex (B.23).
    d = np.array([0.3, -1.2, 0.5])
    tau_star = VEHICLE.wheel_torque_max_Nm * np.sign(VEHICLE.actuator_jacobian.T @ d)
    np.testing.assert_allclose(torque_envelope_Nm(VEHICLE, 7 * d),
                               (VEHICLE.actuator_jacobian @ tau_star) @ d / np.linalg.norm(d),
                               rtol=1e-14)
    with pytest.raises(ValueError):
        torque_envelope_Nm(VEHICLE, [0.0, 0.0, 0.0])


def test_torque_envelope_bounds_every_feasible_torque():
    rng = np.random.default_rng(9)
    d = rng.standard_normal((500, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    tau_r = rng.uniform(-0.06, 0.06, (500, 4))
    achieved = np.sum((tau_r @ VEHICLE.actuator_jacobian.T) * d, axis=-1)
    assert np.all(achieved <= torque_envelope_Nm(VEHICLE, d) + 1e-15)


def test_adcs_power_and_energy():
    j_r = VEHICLE.rotor_inertia_kg_m2
    rho = np.array([0.5, -0.2, 0.0, 0.8])
    tau = np.array([0.06, 0.06, -0.03, -0.01])
    # |0.03| + |-0.012| + 0 + |-0.008| = 0.05 N m^2 s / 0.01 kg m^2 = 5 W.
    np.testing.assert_allclose(adcs_power_W(rho, tau, j_r), 5.0, rtol=1e-14)
    # Constant torque τ from ρ0 = -0.3: ρ(t) = ρ0 + τ t crosses zero at t0 = 5 s, so
    # E = τ/J_r ∫|ρ| dt = (τ/J_r)(|ρ0| t0 / 2 + τ (T - t0)^2 / 2) over T = 10 s.
    t = np.linspace(0.0, 10.0, 20001)
    rho_t = (-0.3 + 0.06 * t)[:, None]
    tau_t = np.full_like(rho_t, 0.06)
    exact = 0.06 / j_r * (0.3 * 5.0 / 2 + 0.06 * 25.0 / 2)
    np.testing.assert_allclose(adcs_energy_J(t, rho_t, tau_t, j_r), exact, rtol=1e-7)
    # Batched over leading axes (two trajectories at once).
    both = adcs_energy_J(t, np.stack([rho_t, 2 * rho_t]), np.stack([tau_t, tau_t]), j_r)
    np.testing.assert_allclose(both, [exact, 2 * exact], rtol=1e-7)
    with pytest.raises(ValueError):
        adcs_power_W(rho, tau, 0.0)
    with pytest.raises(ValueError):
        adcs_energy_J(t[::-1], rho_t, tau_t, j_r)

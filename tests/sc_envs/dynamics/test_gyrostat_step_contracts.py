"""Gyrostat contracts the random-batch tests do not reach: broadcasting of a shared state
or input through the Jacobians (B.48)-(B.54), wheel saturation and the exact ADCS energy
(B.38)-(B.39) of the scalar control step, the momentum envelope (B.24), repeated sample
times in (B.39), A_r v in components and the rotational energy in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics import gyrostat
from sc_envs.dynamics.attitude import (
    GyrostatModel,
    adcs_energy_J,
    gyrostat_jacobians,
    gyrostat_rhs,
    inertial_angular_momentum,
    momentum_envelope_Nms,
    rotational_energy_J,
    torque_envelope_Nm,
)
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
NX, NU = 7 + VEHICLE.n_wheels, VEHICLE.n_wheels


def _state(rng, shape=()):
    x = np.concatenate([rng.standard_normal((*shape, 4)), 0.1 * rng.standard_normal((*shape, 3)),
                        0.3 * rng.uniform(-1, 1, (*shape, NU))], axis=-1)
    x[..., :4] /= np.linalg.norm(x[..., :4], axis=-1, keepdims=True)
    return x


@pytest.mark.parametrize(("x_shape", "u_shape"), [((), ()), ((2, 3), ()), ((), (5,)),
                                                  ((2, 1), (3,))])
def test_jacobians_and_rhs_broadcast_a_shared_state_or_input(x_shape, u_shape):
    rng = np.random.default_rng(11)
    x = _state(rng, x_shape)
    u = VEHICLE.wheel_torque_max_Nm * rng.uniform(-1, 1, (*u_shape, NU))
    lead = np.broadcast_shapes(x_shape, u_shape)
    xb, ub = np.broadcast_to(x, (*lead, NX)), np.broadcast_to(u, (*lead, NU))
    model = GyrostatModel(VEHICLE)
    for a, b in (gyrostat_jacobians(x, u, VEHICLE), model.jacobians(x, u)):
        assert a.shape == (*lead, NX, NX) and b.shape == (*lead, NX, NU)
        for idx in np.ndindex(*lead):
            a1, b1 = gyrostat_jacobians(xb[idx], ub[idx], VEHICLE)
            np.testing.assert_allclose(a[idx], a1, rtol=0, atol=1e-12)
            np.testing.assert_allclose(b[idx], b1, rtol=0, atol=1e-12)
    rhs = model.rhs(x, u)
    assert rhs.shape == (*lead, NX)
    np.testing.assert_allclose(rhs, gyrostat_rhs(xb, ub, VEHICLE), rtol=0, atol=1e-12)


def _step(rho0, torque, dt=0.5, n_substeps=5):
    c = gyrostat.gyrostat_coefficients(VEHICLE, dt, n_substeps)
    q = np.array([0.1, -0.2, 0.3, 0.9])
    state = [*(q / np.linalg.norm(q)).tolist(), 0.02, -0.01, 0.015, *rho0]
    out, energy = gyrostat.control_step(state, torque, c)
    return np.array(state), np.array(out), energy


def test_a_saturated_wheel_stops_at_rho_max_and_momentum_is_kept():
    """|ρ_r| <= ρ_max: a wheel driven past it ends the step exactly there, either sign, and
    the wheels only exchange momentum with the body (H = R(q)(Jω + A_r ρ_r) is constant)."""
    rho_max, tau_max = VEHICLE.wheel_momentum_max_Nms, VEHICLE.wheel_torque_max_Nm
    rho0 = [rho_max - 1e-3, -rho_max + 1e-3, 0.1, -0.1]
    torque = [tau_max, -tau_max, 0.5 * tau_max, 0.0]
    before, after, _ = _step(rho0, torque)
    assert after[7] == rho_max and after[8] == -rho_max
    np.testing.assert_allclose(after[9:], [0.1 + 0.25 * tau_max, -0.1], rtol=0, atol=1e-15)
    h0, h1 = inertial_angular_momentum(before, VEHICLE), inertial_angular_momentum(after, VEHICLE)
    np.testing.assert_allclose(h1, h0, rtol=0, atol=1e-10 * np.linalg.norm(h0))


@pytest.mark.parametrize(("rho0", "torque"), [
    ([0.2, -0.3, 0.05, 0.0], [0.02, 0.01, -0.03, 0.025]),   # three keep their sign
    ([0.004, -0.006, 0.2, -0.2], [-0.02, 0.02, -0.01, 0.01]),  # two cross zero
])
def test_step_energy_is_the_total_variation_of_wheel_energy(rho0, torque):
    """(B.38)-(B.39) with τ held: Σ |ρ1² - ρ0²| / 2J_r, or (ρ0² + ρ1²) / 2J_r across zero."""
    _, after, energy = _step(rho0, torque)
    r0, r1 = np.array(rho0), after[7:]
    np.testing.assert_allclose(r1, r0 + 0.5 * np.array(torque), rtol=0, atol=1e-15)
    e0, e1 = r0**2, r1**2
    per_wheel = np.where(r0 * r1 >= 0, np.abs(e1 - e0), e0 + e1)
    expected = per_wheel.sum() / (2.0 * VEHICLE.rotor_inertia_kg_m2)
    np.testing.assert_allclose(energy, expected, rtol=1e-13)


def test_idle_wheels_at_rest_cost_no_energy():
    """ρ = 0 held with τ = 0 (a wheel ending the step at exactly zero momentum) costs 0 J."""
    before, after, energy = _step([0.0, 0.0, 0.1, -0.1], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(after[7:], before[7:])
    assert energy == 0.0


@pytest.mark.parametrize("shape", [(), (4,), (2, 3)])
def test_momentum_envelope_is_the_torque_envelope_scaled_by_rho_max_over_tau_max(shape):
    """Both are ||A_r^T d||_1 times the wheel limit (B.24), for any batch of directions."""
    d = np.random.default_rng(12).standard_normal((*shape, 3))
    momentum = momentum_envelope_Nms(VEHICLE, d)
    torque = torque_envelope_Nm(VEHICLE, d)
    assert momentum.shape == torque.shape == shape
    ratio = VEHICLE.wheel_momentum_max_Nms / VEHICLE.wheel_torque_max_Nm
    np.testing.assert_allclose(momentum, ratio * torque, rtol=1e-14)


def test_adcs_energy_accepts_repeated_sample_times():
    """t is non-decreasing (B.39): a repeated sample adds a zero-length interval, nothing."""
    t = np.linspace(0.0, 4.0, 9)
    rho = (0.1 + 0.02 * t)[:, None] * np.ones(NU)
    tau = np.full_like(rho, 0.02)
    j_r = VEHICLE.rotor_inertia_kg_m2
    base = adcs_energy_J(t, rho, tau, j_r)
    rep = np.r_[0:5, 4:9]
    np.testing.assert_allclose(adcs_energy_J(t[rep], rho[rep], tau[rep], j_r), base, rtol=1e-15)


def test_actuate_is_the_actuator_matrix_times_the_wheel_vector():
    """A_r v in components, for a general 3 x 4 A_r (no symmetry of Table 3.1 to hide in)."""
    rng = np.random.default_rng(13)
    a, v = rng.standard_normal((3, 4)), rng.standard_normal(4)
    np.testing.assert_allclose(gyrostat.actuate(tuple(a.ravel()), tuple(v)), a @ v,
                               rtol=0, atol=1e-14)


def test_rotational_energy_about_a_principal_axis_is_half_j_omega_squared():
    """E = 1/2 ω^T J ω: 1/2 J_ii ω² about a principal axis, and the sum over axes."""
    tilted = VEHICLE.with_inertia([[8.5, 0.3, -0.2], [0.3, 8.1, 0.4], [-0.2, 0.4, 6.0]])
    for vehicle in (VEHICLE, tilted):
        inertia = np.asarray(vehicle.inertia_kg_m2)
        eig, axes = np.linalg.eigh(inertia)
        x = np.zeros((3, 7 + vehicle.n_wheels))
        x[:, 3] = 1.0
        x[:, 4:7] = 0.05 * axes.T
        np.testing.assert_allclose(rotational_energy_J(x, vehicle), 0.5 * eig * 0.05**2,
                                   rtol=1e-13)

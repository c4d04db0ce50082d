"""The TVLQR law (B.33) within the wheel limits (B.36)-(B.37) at a saturated wheel, and the
choices of ``vehicle_with_inertia`` (its nominal default, a matrix), and the error state (B.25)
over a 2-D batch."""

from __future__ import annotations

import numpy as np

from baselines.control.lqr import (
    TVLQRGains,
    TVLQRWeights,
    compose_error_state,
    error_state,
    tvlqr_torque,
    vehicle_with_inertia,
)
from sc_envs.dynamics.quaternion import QUAT_IDENTITY
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()


def _zero_gains(n_r: int) -> TVLQRGains:
    """A tracker with K_k = 0 on one interval: τ = τ̄_k, then the wheel limits."""
    n = 6 + n_r
    return TVLQRGains(t_s=np.array([0.0, 1.0]), gains=np.zeros((1, n_r, n)),
                      cost_to_go=np.zeros((2, n, n)), state_transition=np.eye(n)[None],
                      input_matrix=np.zeros((1, n, n_r)), observation_mask=np.ones(2, bool),
                      weights=TVLQRWeights())


def test_tvlqr_torque_gives_no_torque_that_pushes_a_saturated_wheel_further():
    """A wheel at +ρ_max (-ρ_max) delivers no positive (negative) torque; it can unload."""
    rho_max, tau_max = VEHICLE.wheel_momentum_max_Nms, VEHICLE.wheel_torque_max_Nm
    x = np.concatenate([QUAT_IDENTITY, np.zeros(3), [rho_max, -rho_max, rho_max, 0.0]])
    u_ref = np.array([0.5, -0.5, -0.5, 2.0]) * tau_max
    tau = tvlqr_torque(0, x, x, u_ref, _zero_gains(VEHICLE.n_wheels), VEHICLE)
    np.testing.assert_array_equal(tau, [0.0, 0.0, -0.5 * tau_max, tau_max])


def test_vehicle_with_inertia_defaults_to_the_nominal_vehicle_and_takes_a_matrix():
    assert vehicle_with_inertia(VEHICLE) is VEHICLE
    assert vehicle_with_inertia(VEHICLE, "nominal") is VEHICLE
    inertia = np.diag([9.0, 8.0, 7.0])
    np.testing.assert_array_equal(vehicle_with_inertia(VEHICLE, inertia).inertia_kg_m2, inertia)


def test_error_state_and_its_inverse_broadcast_over_a_2d_batch():
    """δx of (B.25) and q = q̄ ⊗ exp(φ) for a (2, 3) batch against one reference."""
    rng = np.random.default_rng(41)
    x_ref = np.concatenate([QUAT_IDENTITY, 0.01 * np.ones(3), 0.1 * np.ones(VEHICLE.n_wheels)])
    dx = 0.05 * rng.standard_normal((2, 3, 6 + VEHICLE.n_wheels))
    x = compose_error_state(x_ref, dx)
    assert x.shape == (2, 3, 7 + VEHICLE.n_wheels)
    back = error_state(x, x_ref)
    assert back.shape == dx.shape
    np.testing.assert_allclose(back, dx, rtol=0, atol=1e-13)

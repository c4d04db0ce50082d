"""Tests of the TVLQR attitude tracker (App. B.4) and the tracking simulator (Sec. 3.3)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from baselines.control.lqr import (
    THESIS_MISMATCH_INERTIA_KG_M2,
    TVLQRWeights,
    compose_error_state,
    design_tvlqr,
    discretize_error_dynamics,
    error_jacobians,
    error_state,
    limit_wheel_torque,
    riccati_gains,
    thesis_mismatch_inertia,
    tvlqr_torque,
    vehicle_with_inertia,
)
from baselines.control.tracking import simulate_tracking, tracking_metrics
from sc_envs.dynamics.attitude import make_gyrostat_rhs
from sc_envs.dynamics.integrators import propagate
from sc_envs.dynamics.quaternion import attitude_error_angle_rad, axis_angle_to_quat
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
DURATION_S = 300.0
# Sinusoidal wheel torques, zero at t = 0 so the momenta stay within 0.48 N m s (< 0.8).
TORQUE_AMPLITUDE_NM = np.array([0.010, -0.008, 0.009, 0.006])
TORQUE_PERIOD_S = np.array([150.0, 110.0, 90.0, 130.0])


def _foh(t_s, u_ref, k):
    return lambda t: u_ref[k] + (t - t_s[k]) / (t_s[k + 1] - t_s[k]) * (u_ref[k + 1] - u_ref[k])


def _propagate_interval(x, t_s, u_ref, k, du=None):
    """Exact (DOP853, rtol 1e-12) propagation over [t_k, t_k+1] under FOH ū (+ constant δu)."""
    foh = _foh(t_s, u_ref, k)
    u_of_t = foh if du is None else (lambda t: foh(t) + du)
    sol = propagate(make_gyrostat_rhs(VEHICLE), x, (t_s[k], t_s[k + 1]), u_of_t,
                    rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


@pytest.fixture(scope="module")
def reference():
    """A dynamically exact agile reference: ~180 deg of attitude change, |ω| <= 0.073 rad/s."""
    t_s = np.arange(0.0, DURATION_S + 0.5, 1.0)
    u_ref = TORQUE_AMPLITUDE_NM * np.sin(2 * np.pi * t_s[:, None] / TORQUE_PERIOD_S)
    x_ref = np.empty((t_s.size, 11))
    x_ref[0] = [0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]
    for k in range(t_s.size - 1):
        x_ref[k + 1] = _propagate_interval(x_ref[k], t_s, u_ref, k)
    return t_s, x_ref, u_ref


@pytest.fixture(scope="module")
def gains(reference):
    return design_tvlqr(*reference, VEHICLE)


@pytest.fixture(scope="module")
def simulations(reference, gains):
    """Open loop and LQR on the nominal and on the thesis' mismatched (3.33) vehicle."""
    truth = vehicle_with_inertia(VEHICLE, "thesis-mismatch")
    return {(inertia, loop): simulate_tracking(*reference, vehicle, law)
            for inertia, vehicle in (("nominal", VEHICLE), ("mismatch", truth))
            for loop, law in (("open", None), ("lqr", gains))}


def test_reference_is_agile_and_feasible(reference):
    _, x_ref, u_ref = reference
    assert np.abs(x_ref[:, 7:]).max() < VEHICLE.wheel_momentum_max_Nms
    assert np.abs(u_ref).max() < VEHICLE.wheel_torque_max_Nm
    assert np.degrees(attitude_error_angle_rad(x_ref[0, :4], x_ref[:, :4]).max()) > 90


@pytest.mark.parametrize("loop", ["open", "lqr"])
def test_nominal_tracking_reproduces_reference(reference, simulations, loop):
    """Without mismatch, open and closed loop follow the exact reference to integration error.

    Measured (open / LQR): |x - x̄| 1.5e-12 / 9.5e-13, q_e^max 1.9e-12 / 1.3e-12, ω_e^max
    1.9e-16 / 1.4e-13 rad/s, feedback torque 0 / 4.6e-14 N m. These are rounding-level sums
    over 300 steps, so the bounds leave a factor of ~5-10 for another CPU's last bits.
    """
    _, x_ref, u_ref = reference
    sim = simulations["nominal", loop]
    assert np.abs(sim["x"] - x_ref).max() < 1e-11
    assert sim["q_err_max"] < 1e-11 and sim["omega_err_max"] < 1e-12
    assert np.abs(sim["u_feedback"]).max() < 5e-13
    assert np.allclose(sim["u"][:-1], u_ref[:-1], rtol=0, atol=5e-13)


def test_thesis_mismatch_lqr_beats_open_loop(simulations):
    """With the inertia J~ of (3.33), LQR cuts q_e^max by >= 5x (the thesis' acceptance).

    Measured on this 300 s reference: open loop q_e^max 0.6454, q_e^avg 0.3395,
    ω_e^max 0.0314 rad/s; LQR 0.004348, 0.001951, 0.000912 rad/s (energy 103 J -> 193 J),
    a ratio of 148. Fixed-step simulations: pinned at rel 1e-3, far above last-bit effects.
    """
    open_loop, lqr = simulations["mismatch", "open"], simulations["mismatch", "lqr"]
    assert open_loop["q_err_max"] == pytest.approx(0.6454, rel=1e-3)
    assert open_loop["q_err_avg"] == pytest.approx(0.3395, rel=1e-3)
    assert lqr["q_err_max"] == pytest.approx(0.004348, rel=1e-3)
    assert lqr["q_err_avg"] == pytest.approx(0.001951, rel=1e-3)
    assert lqr["omega_err_max"] == pytest.approx(0.0009116, rel=1e-3)
    assert open_loop["q_err_max"] >= 5 * lqr["q_err_max"]
    for key in ("q_err_avg", "omega_err_max", "omega_err_avg"):
        assert lqr[key] < open_loop[key]
    assert np.abs(lqr["u"]).max() <= VEHICLE.wheel_torque_max_Nm
    # Same feedforward, so the open-loop energy is the nominal reference's energy.
    nominal = simulations["nominal", "open"]
    assert open_loop["energy_J"] == pytest.approx(nominal["energy_J"], rel=1e-12)
    assert open_loop["energy_J"] == pytest.approx(103.36, rel=1e-4)
    assert lqr["energy_J"] == pytest.approx(192.76, rel=1e-3)


def test_initial_attitude_error_decays_in_closed_loop_only(reference):
    """A 2 deg initial attitude error persists in open loop and decays under LQR."""
    t_s, x_ref, u_ref = reference
    error_rad = np.radians(2.0)
    x0 = compose_error_state(x_ref[0], np.r_[error_rad * np.array([1, -2, 2]) / 3, np.zeros(7)])
    horizon = slice(0, 121)
    t_h, x_h, u_h = t_s[horizon], x_ref[horizon], u_ref[horizon]
    angles = {}
    for name, law in (("open", None), ("lqr", design_tvlqr(t_h, x_h, u_h, VEHICLE))):
        sim = simulate_tracking(t_h, x_h, u_h, VEHICLE, law, x0=x0, substeps=5)
        angles[name] = attitude_error_angle_rad(x_h[:, :4], sim["x"][:, :4])
        assert np.abs(sim["u"]).max() <= VEHICLE.wheel_torque_max_Nm
    assert angles["open"][0] == pytest.approx(error_rad, rel=1e-12)
    # Open loop: the body history is the reference's, so q = p ⊗ q̄ and the error angle stays
    # (measured: within 9.5e-10 of it). LQR: measured 1.7e-10 of it after 60 s and 6.8e-12
    # at 120 s; the bounds leave a factor of ~6-10 (the last is 2e-13 rad, near rounding).
    assert np.allclose(angles["open"], error_rad, rtol=5e-9, atol=0)
    assert angles["lqr"][60:].max() < 1e-9 * error_rad
    assert angles["lqr"][-1] < 5e-11 * error_rad


def test_simulator_external_torque_matches_exact_propagation(reference):
    """Open loop with a constant external torque equals a DOP853 solution of (3.3)."""
    t_s, x_ref, u_ref = reference
    torque_ext = np.array([2e-4, -1e-4, 3e-4])
    nodes = slice(0, 31)
    sim = simulate_tracking(t_s[nodes], x_ref[nodes], u_ref[nodes], VEHICLE,
                            torque_ext=lambda t: torque_ext)
    x = x_ref[0]
    for k in range(30):
        sol = propagate(make_gyrostat_rhs(VEHICLE, torque_ext), x, (t_s[k], t_s[k + 1]),
                        _foh(t_s, u_ref, k), rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
    assert np.abs(sim["x"][-1] - x).max() < 5e-12  # measured 7.7e-13
    # the disturbance does move the body off the reference: measured 0.012442
    assert sim["q_err_max"] == pytest.approx(0.012442, rel=1e-4)


def test_simulator_stops_wheels_at_momentum_limit():
    """A wheel driven outward stops at ρ_max (to within one RK4 stage of torque)."""
    rho_max = VEHICLE.wheel_momentum_max_Nms
    t_s = np.arange(0.0, 11.0)
    x_ref = np.tile(np.r_[0, 0, 0, 1, 0, 0, 0, rho_max - 0.02, 0, 0, 0], (11, 1))
    u_ref = np.tile([0.05, 0.0, 0.0, 0.0], (11, 1))
    sim = simulate_tracking(t_s, x_ref, u_ref, VEHICLE, substeps=10)
    rho_1 = sim["x"][:, 7]
    assert rho_1.max() <= rho_max + 0.05 * 0.1
    assert rho_1[-1] >= rho_max
    assert sim["u"][-1, 0] == 0.0


# RK4 at 20 substeps against expm, measured: 8.7e-15, 2.7e-13 and 6.6e-11 (global error
# ~h^4); the bounds are ~1.5-6x those (the smallest is rounding).
@pytest.mark.parametrize("dt, atol", [(0.5, 5e-14), (1.0, 1e-12), (3.0, 1e-10)])
def test_zoh_discretisation_matches_expm_for_lti_reference(dt, atol):
    """Steady spin about z with wheel momentum along z: Â, B̂ are constant (an equilibrium)."""
    spin, wheel = 0.05, 0.2
    x_ref = np.tile(np.r_[0, 0, 0, 1, 0, 0, spin, np.full(4, wheel)], (4, 1))
    u_ref = np.zeros((4, 4))
    t_s = np.array([0.0, dt, 2 * dt, 2.5 * dt])  # non-uniform last interval
    A_d, B_d = discretize_error_dynamics(t_s, x_ref, u_ref, VEHICLE, substeps=20)
    A_hat, B_hat = error_jacobians(x_ref[0], u_ref[0], VEHICLE)
    assert np.abs(A_hat[3:6, 3:6]).max() > 1e-3  # gyroscopic coupling present
    for k, h in enumerate(np.diff(t_s)):
        block = np.zeros((14, 14))
        block[:10, :10], block[:10, 10:] = A_hat, B_hat
        exact = scipy.linalg.expm(block * h)
        assert np.allclose(A_d[k], exact[:10, :10], rtol=0, atol=atol)
        assert np.allclose(B_d[k], exact[:10, 10:], rtol=0, atol=atol)


def test_error_jacobians_match_thesis_blocks():
    """Â, B̂ equal (B.28)-(B.29) written out with J, A_r, ω̄, ρ̄ (independent assembly)."""
    rng = np.random.default_rng(3)
    x = np.r_[axis_angle_to_quat([1, 2, 3], 0.7), 0.05 * rng.standard_normal(3),
              0.3 * rng.standard_normal(4)]
    J, A_r = VEHICLE.inertia_kg_m2, VEHICLE.actuator_jacobian
    w, rho = x[4:7], x[7:]

    def cross_matrix(v):
        return -np.cross(np.eye(3), v).T  # column j: v × e_j

    J_inv = np.linalg.inv(J)
    expected_A = np.zeros((10, 10))
    expected_A[:3, :3] = -cross_matrix(w)
    expected_A[:3, 3:6] = np.eye(3)
    expected_A[3:6, 3:6] = -J_inv @ (cross_matrix(w) @ J - cross_matrix(J @ w + A_r @ rho))
    expected_A[3:6, 6:] = -J_inv @ cross_matrix(w) @ A_r
    expected_B = np.vstack([np.zeros((3, 4)), -J_inv @ A_r, np.eye(4)])
    A_hat, B_hat = error_jacobians(x, np.zeros(4), VEHICLE)
    assert np.allclose(A_hat, expected_A, rtol=0, atol=1e-15)
    assert np.allclose(B_hat, expected_B, rtol=0, atol=1e-15)


def test_linear_model_is_second_order_accurate(reference):
    """One interval: ‖δx_nl - (A_k δx + B_k δu)‖ = O(ε²) for perturbations of size ε."""
    t_s, x_ref, u_ref = reference
    k = 150
    A_d, B_d = discretize_error_dynamics(t_s[k:k + 2], x_ref[k:k + 2], u_ref[k:k + 2], VEHICLE)
    x_end = _propagate_interval(x_ref[k], t_s, u_ref, k)
    direction_x = np.r_[0.6, -0.3, 0.5, 0.01, -0.02, 0.015, 0.1, -0.2, 0.05, 0.15]
    direction_u = np.array([0.01, -0.02, 0.005, 0.015])
    residuals = []
    for eps in (1e-2, 1e-3):
        dx, du = eps * direction_x, eps * direction_u
        x_pert_end = _propagate_interval(compose_error_state(x_ref[k], dx), t_s, u_ref, k, du)
        dx_nonlinear = error_state(x_pert_end, x_end)
        residuals.append(np.linalg.norm(dx_nonlinear - (A_d[0] @ dx + B_d[0] @ du)))
        # measured 6.2e-5 and 6.2e-6 of |δx|, i.e. 0.0062 ε: bound 0.02 ε
        assert residuals[-1] < 0.02 * eps * np.linalg.norm(dx_nonlinear)
    # measured 99.987: the O(ε³) term shifts it by ~ε; rel 1e-3 leaves a factor of 7
    assert residuals[0] / residuals[1] == pytest.approx(100.0, rel=1e-3)


def _random_lti(seed, n=5, m=2):
    rng = np.random.default_rng(seed)
    A = np.eye(n) + 0.3 * rng.standard_normal((n, n))  # generally unstable
    B = rng.standard_normal((n, m))
    L = rng.standard_normal((n, n))
    return A, B, L @ L.T + 0.1 * np.eye(n), np.diag(rng.uniform(0.5, 2.0, m))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_riccati_converges_to_dare(seed):
    A, B, Q, R = _random_lti(seed)
    horizon = 400
    gains, P = riccati_gains(np.tile(A, (horizon, 1, 1)), np.tile(B, (horizon, 1, 1)),
                             np.tile(Q, (horizon + 1, 1, 1)), R)
    P_inf = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K_inf = np.linalg.solve(R + B.T @ P_inf @ B, B.T @ P_inf @ A)
    # measured: at most 6.1e-14 of max|P| and 3.0e-14 of max|K| (seed 2), rounding after 400
    # steps; 5e-13 leaves a factor of 8
    assert np.allclose(P[0], P_inf, rtol=5e-13, atol=5e-13 * np.abs(P_inf).max())
    assert np.allclose(gains[0], K_inf, rtol=5e-13, atol=5e-13 * np.abs(K_inf).max())


@pytest.mark.parametrize("seed", [0, 4])
def test_riccati_cost_to_go_is_the_optimal_cost(seed):
    """For time-varying weights, the closed-loop cost (B.30) from δx_0 equals δx_0^T P_0 δx_0,
    and no perturbed input sequence does better."""
    rng = np.random.default_rng(seed)
    n, m, horizon = 4, 2, 12
    A_d = np.eye(n) + 0.2 * rng.standard_normal((horizon, n, n))
    B_d = rng.standard_normal((horizon, n, m))
    Q_nodes = np.array([np.diag(rng.uniform(0.1, 3.0, n)) for _ in range(horizon + 1)])
    R = np.diag([1.0, 0.5])
    gains, P = riccati_gains(A_d, B_d, Q_nodes, R)

    def cost(x0, inputs):
        x, total = x0, 0.0
        for k in range(horizon):
            total += x @ Q_nodes[k] @ x + inputs[k] @ R @ inputs[k]
            x = A_d[k] @ x + B_d[k] @ inputs[k]
        return total + x @ Q_nodes[-1] @ x

    x0 = rng.standard_normal(n)
    x, inputs = x0, []
    for k in range(horizon):
        inputs.append(-gains[k] @ x)
        x = A_d[k] @ x + B_d[k] @ inputs[-1]
    inputs = np.array(inputs)
    assert cost(x0, inputs) == pytest.approx(x0 @ P[0] @ x0, rel=1e-12)
    for _ in range(5):
        assert cost(x0, inputs + 1e-3 * rng.standard_normal(inputs.shape)) > cost(x0, inputs)


def test_observation_weight_reduces_error_at_observation_nodes(reference):
    """Raising α in (B.32) cannot increase the optimal weighted error at the nodes in 𝕂."""
    t_s, x_ref, u_ref = reference
    mask = np.zeros(61, dtype=bool)
    mask[[10, 25, 40, 60]] = True
    dx0 = np.r_[0.02, -0.01, 0.015, np.zeros(7)]
    observed_cost = []
    for alpha in (1.0, 10.0, 100.0):
        law = design_tvlqr(t_s[:61], x_ref[:61], u_ref[:61], VEHICLE,
                           TVLQRWeights(observation_weight_scale=alpha), mask)
        Q = law.weights.state_weight(4)
        dx, total = dx0, 0.0
        for k in range(60):
            dx = (law.state_transition[k] - law.input_matrix[k] @ law.gains[k]) @ dx
            total += dx @ Q @ dx if mask[k + 1] else 0.0
        observed_cost.append(total)
    assert observed_cost[0] > observed_cost[1] > observed_cost[2]
    assert np.all(law.observation_mask == mask)


def test_tvlqr_torque_sign_and_limits(reference, gains):
    _, x_ref, u_ref = reference
    k = 100
    dx = np.r_[1e-4, 0, 0, np.zeros(7)]
    x = compose_error_state(x_ref[k], dx)
    tau = tvlqr_torque(k, x, x_ref[k], u_ref[k], gains, VEHICLE)
    assert np.allclose(tau, u_ref[k] - gains.gains[k] @ error_state(x, x_ref[k]), atol=1e-15)
    # The feedback opposes the error: the body-torque it produces, -A_r δτ, points along -φ.
    body_torque = -VEHICLE.actuator_jacobian @ (tau - u_ref[k])
    assert body_torque[0] < 0
    large = tvlqr_torque(k, compose_error_state(x_ref[k], 100 * np.r_[0.01, 0.02, 0.0,
                                                                      np.zeros(7)]),
                         x_ref[k], u_ref[k], gains, VEHICLE)
    assert np.abs(large).max() == pytest.approx(VEHICLE.wheel_torque_max_Nm)


def test_limit_wheel_torque():
    rho_max, tau_max = VEHICLE.wheel_momentum_max_Nms, VEHICLE.wheel_torque_max_Nm
    tau = np.array([0.1, -0.1, 0.03, -0.03])
    rho = np.array([0.0, 0.0, rho_max, rho_max])
    assert np.allclose(limit_wheel_torque(tau, rho, VEHICLE), [tau_max, -tau_max, 0.0, -0.03])
    assert np.allclose(limit_wheel_torque(-tau, -rho, VEHICLE), [-tau_max, tau_max, 0.0, 0.03])


def test_error_state_round_trip():
    rng = np.random.default_rng(7)
    x_ref = np.concatenate([axis_angle_to_quat(rng.standard_normal((6, 3)), rng.uniform(0, 3, 6)),
                            rng.standard_normal((6, 7))], axis=1)
    dx = np.concatenate([rng.uniform(-1, 1, (6, 3)), rng.standard_normal((6, 7))], axis=1)
    assert np.allclose(error_state(compose_error_state(x_ref, dx), x_ref), dx, atol=1e-13)
    assert np.allclose(error_state(x_ref, x_ref), 0.0, atol=1e-15)


def test_tracking_metrics_hand_example():
    x_ref = np.zeros((3, 11))
    x_ref[:, 3] = 1.0
    x = x_ref.copy()
    x[1, :4] = [np.sin(0.1), 0.0, 0.0, np.cos(0.1)]  # 0.2 rad about x
    x[2, :4] = [0.0, 0.0, -np.sin(0.2), -np.cos(0.2)]  # -q of 0.4 rad about z: same attitude
    x[1, 4:7] = [0.03, 0.04, 0.0]
    x[2, 4:7] = [0.0, 0.0, 0.1]
    err1 = np.hypot(np.sin(0.1), 1 - np.cos(0.1))
    err2 = np.hypot(np.sin(0.2), 1 - np.cos(0.2))
    metrics = tracking_metrics(x, x_ref)
    assert metrics["q_err_max"] == pytest.approx(err2, rel=1e-14)
    assert metrics["q_err_avg"] == pytest.approx((err1 + err2) / 3, rel=1e-14)
    assert metrics["omega_err_max"] == pytest.approx(0.1, rel=1e-14)
    assert metrics["omega_err_avg"] == pytest.approx(0.15 / 3, rel=1e-14)
    masked = tracking_metrics(x, x_ref, np.array([False, True, False]))
    assert masked == pytest.approx({"q_err_max": err1, "q_err_avg": err1,
                                    "omega_err_max": 0.05, "omega_err_avg": 0.05}, rel=1e-14)
    with pytest.raises(ValueError, match="mask"):
        tracking_metrics(x, x_ref, np.zeros(3, dtype=bool))


def test_thesis_mismatch_inertia_and_vehicle_selection():
    expected = [[15.0, -1.0, 2.0], [-1.0, 7.0, -3.0], [2.0, -3.0, 9.0]]  # (3.33)
    assert np.array_equal(thesis_mismatch_inertia(), expected)
    assert not THESIS_MISMATCH_INERTIA_KG_M2.flags.writeable
    truth = vehicle_with_inertia(VEHICLE, "thesis-mismatch")
    assert np.array_equal(truth.inertia_kg_m2, expected)
    assert truth.wheel_torque_max_Nm == VEHICLE.wheel_torque_max_Nm
    assert vehicle_with_inertia(VEHICLE, "nominal") is VEHICLE
    with pytest.raises(ValueError, match="inertia"):
        vehicle_with_inertia(VEHICLE, "heavy")


@pytest.mark.parametrize("field,value", [("attitude_error_scale_rad", 0.0),
                                         ("wheel_torque_scale_Nm", -1.0),
                                         ("observation_weight_scale", 0.5)])
def test_weights_validation(field, value):
    with pytest.raises(ValueError, match=field):
        TVLQRWeights(**{field: value})

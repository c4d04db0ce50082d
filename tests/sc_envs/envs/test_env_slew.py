"""Tests of ``sc_envs/Slew-v0``: its options and infos, physics of the core, the batched env.
The contract every registered env keeps (API checkers, seeding, pickling, bad actions, the
vector env against SyncVectorEnv) is ``tests/test_env_contract.py``; option and action
boundaries shared with the other envs are ``test_env_boundaries.py``."""

from __future__ import annotations

import dataclasses
import itertools
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.dynamics import gyrostat as gyrostat_core
from sc_envs.dynamics.attitude import (
    adcs_energy_J,
    gyrostat_rhs,
    inertial_angular_momentum,
    make_gyrostat_rhs,
)
from sc_envs.dynamics.integrators import propagate, rk4
from sc_envs.dynamics.quaternion import axis_angle_to_quat, quat_canonical
from sc_envs.envs.slew import core
from sc_envs.envs.slew.params import SlewParams
from sc_envs.envs.slew.vector import SlewVectorEnv
from sc_envs.spacecraft import AgileImager

ENV_ID = "sc_envs/Slew-v0"
VEHICLE = AgileImager()
TAU_MAX = VEHICLE.wheel_torque_max_Nm
RHO_MAX = VEHICLE.wheel_momentum_max_Nms


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


def pd_action(obs: np.ndarray, rate_scale: np.ndarray, kp: float = 0.4, kd: float = 2.3):
    """PD on the error quaternion with pseudo-inverse wheel torques: the body torque
    -A_r τ_r should be -kp q_e,v - kd ω, so τ_r = A_r^+ (kp q_e,v + kd ω)."""
    q_ev = obs[:3].astype(np.float64)
    omega = obs[4:7].astype(np.float64) * rate_scale
    tau = np.linalg.pinv(VEHICLE.actuator_jacobian) @ (kp * q_ev + kd * omega)
    action = tau / TAU_MAX
    return (action / max(1.0, np.abs(action).max())).astype(np.float32)


# ---- options and infos ------------------------------------------------------------

def test_random_actions_run_the_whole_episode_and_the_seed_draws_the_target(make_env,
                                                                            rollout):
    steps = rollout(make_env(ENV_ID), 7)
    assert len(steps) == 241 and steps[-1].truncated and not steps[-1].terminated
    other = rollout(make_env(ENV_ID), 8, n_steps=0)
    assert steps[0].info["target_angle_deg"] != other[0].info["target_angle_deg"]


def test_reference_problem_pickles():
    env = make()
    env.reset(seed=1)
    problem = pickle.loads(pickle.dumps(env.unwrapped.reference_problem()))
    np.testing.assert_array_equal(problem.initial_state, np.r_[0, 0, 0, 1.0, np.zeros(7)])


def test_reset_options_fix_target_and_reference_problem():
    env = make()
    _, info = env.reset(seed=0, options={"axis": [0, 2.0, 0], "angle_deg": 45.0})
    problem = env.unwrapped.reference_problem()
    np.testing.assert_allclose(problem.target_quaternion,
                               axis_angle_to_quat([0, 1, 0], math.radians(45)), atol=1e-15)
    assert problem.target_angle_rad == pytest.approx(math.radians(45), abs=1e-15)
    assert info["attitude_error_deg"] == pytest.approx(45.0, abs=1e-12)
    assert problem.control_step_s == 0.5 and env.spec.max_episode_steps == 240
    np.testing.assert_array_equal(env.unwrapped.physical_state(), problem.initial_state)
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.control_step_s = 1.0
    with pytest.raises(ValueError):
        problem.target_quaternion[0] = 1.0


# ---- physics ------------------------------------------------------------------------

def test_pd_controller_reaches_the_goal_of_a_30_degree_slew():
    env = make(target_axis=[1.0, 1.0, 0.5], target_angle_deg=30.0)
    obs, _ = env.reset(seed=0)
    rate_scale = env.unwrapped.reference_problem().rate_obs_scale_rad_s
    total = 0.0
    for _ in range(240):
        obs, reward, terminated, truncated, info = env.step(pd_action(obs, rate_scale))
        total += reward
        if terminated or truncated:
            break
    assert terminated and not truncated and info["is_success"]
    assert info["attitude_error_deg"] <= 0.1 and info["rate_norm_rad_s"] <= 1e-3
    assert 10.0 < info["final_time_s"] < 120.0
    # The return is the documented objective -(t_f + w_E E).
    assert total == pytest.approx(-(info["final_time_s"] + 0.01 * info["energy_J"]), rel=1e-12)


def test_bang_bang_about_x_matches_the_double_integrator_optimum():
    """About a principal axis the slew is a double integrator (thesis Table 3.4: T = 14.4371
    θ^0.5 s about x). With the wheel pattern [1, -1, -1, 1] the body torque is ±τ_max
    Σ|A_r,x| = 0.1632 N m about x; θ = τ (T/2)^2 / J_x makes T/2 = 7.5 s a whole number of
    steps, so bang-bang ends exactly at rest on the target."""
    torque = TAU_MAX * np.abs(VEHICLE.actuator_jacobian[0]).sum()
    half_time = 7.5
    angle = torque * half_time**2 / VEHICLE.inertia_kg_m2[0, 0]
    env = make(target_axis=[1, 0, 0], target_angle_deg=math.degrees(angle))
    env.reset(seed=0)
    pattern = np.array([1, -1, -1, 1], dtype=np.float32)
    for k in range(30):
        *_, terminated, truncated, info = env.step(pattern if k < 15 else -pattern)
        assert terminated == (k == 29) and not truncated
    assert info["is_success"] and info["final_time_s"] == 2 * half_time
    assert info["attitude_error_deg"] < 1e-6 and info["rate_norm_rad_s"] < 1e-15
    assert info["final_time_s"] == pytest.approx(14.4371 * math.sqrt(angle), rel=1e-3)
    # Each wheel spins up to 0.45 N m s and back: E = 4 (2 × 0.45^2) / (2 J_r) = 81 J.
    assert info["energy_J"] == pytest.approx(81.0, rel=1e-12)


def test_saturated_wheel_cannot_gain_momentum():
    env = make(target_axis=[0, 0, 1], target_angle_deg=10.0)
    env.reset(seed=0)
    rho_history = []
    for _ in range(40):  # 20 s at +τ_max asks for 1.2 N m s > ρ_max on wheel 1
        obs, *_, info = env.step(np.array([1, 0, 0, 0], dtype=np.float32))
        x = env.unwrapped.physical_state()
        rho_history.append(x[7])
        # Wheel torques are internal: the total angular momentum stays zero.
        assert np.abs(inertial_angular_momentum(x, VEHICLE)).max() < 1e-14
    rho_history = np.array(rho_history)
    assert rho_history.max() == RHO_MAX and np.all(np.diff(rho_history) >= 0)
    first = int(np.argmax(rho_history == RHO_MAX))
    assert first == 26  # 0.8 / (0.06 × 0.5) = 26.7 steps
    assert np.all(rho_history[first:] == RHO_MAX)
    assert info["wheel_saturation"].tolist() == [True, False, False, False]
    assert obs[7] == 1.0 and info["wheel_momentum_margin_Nms"] == 0.0
    env.step(np.array([-1, 0, 0, 0], dtype=np.float32))  # braking is allowed
    assert env.unwrapped.physical_state()[7] == pytest.approx(RHO_MAX - 0.03, abs=1e-15)


def test_rk4_episode_matches_solve_ivp():
    """Bang-coast-bang about body x near the 0.245 rad/s rate limit, with a random part on
    all wheels: the worst case found for the RK4 step (about 9e-8 in the quaternion)."""
    env = make(target_axis=[0, 0, 1], target_angle_deg=1.0)
    env.reset(seed=0)
    rng = np.random.default_rng(5)
    direction = np.linalg.pinv(VEHICLE.actuator_jacobian) @ np.array([-1.0, 0.0, 0.0])
    direction /= np.abs(direction).max()
    f = make_gyrostat_rhs(VEHICLE)
    x_ref = env.unwrapped.physical_state()
    max_quat_error = max_rate_error = max_rate = 0.0
    for k in range(240):
        bang = 1.0 if k < 25 else -1.0 if k >= 215 else 0.0
        action = np.clip(0.97 * bang * direction + 0.03 * rng.uniform(-1, 1, 4), -1, 1)
        action = action.astype(np.float32)
        *_, info = env.step(action)
        assert not info["wheel_saturation"].any()
        torque = TAU_MAX * action.astype(np.float64)
        x_ref = propagate(f, x_ref, (0.0, 0.5), lambda t, u=torque: u,
                          rtol=1e-12, atol=1e-14).y[:, -1]
        x = env.unwrapped.physical_state()
        max_quat_error = max(max_quat_error,
                             np.abs(quat_canonical(x[:4]) - quat_canonical(x_ref[:4])).max())
        max_rate_error = max(max_rate_error, np.abs(x[4:] - x_ref[4:]).max())
        max_rate = max(max_rate, np.abs(x[4:7]).max())
    assert max_rate > 0.2  # the test really ran near the rate limit
    assert max_quat_error <= 1e-6
    assert max_rate_error <= 1e-12


TILTED_VEHICLE = VEHICLE.with_inertia([[8.5, 0.3, -0.2], [0.3, 8.1, 0.4], [-0.2, 0.4, 6.0]])


@pytest.mark.parametrize("vehicle", [VEHICLE, TILTED_VEHICLE], ids=["table_3_1", "tilted"])
def test_fast_kernel_equals_gyrostat_rhs(vehicle):
    rng = np.random.default_rng(11)
    c = SlewParams(vehicle=vehicle).coefficients
    for _ in range(20):
        x = np.r_[rng.standard_normal(4), 0.2 * rng.standard_normal(3),
                  0.3 * rng.uniform(-1, 1, 4)]
        x[:4] /= np.linalg.norm(x[:4])
        u = TAU_MAX * rng.uniform(-1, 1, 4)
        hw = vehicle.actuator_jacobian @ x[7:]
        tb = vehicle.actuator_jacobian @ u
        rates = gyrostat_core.gyrostat_rates(x[:7], x[:7], 0.0, hw, tb, c.inertia, c.inertia_inv)
        np.testing.assert_allclose(rates, gyrostat_rhs(x, u, vehicle)[:7], rtol=1e-12,
                                   atol=1e-15)
        expected = rk4(make_gyrostat_rhs(vehicle), 0.5, 2)(x, u)
        expected[:4] /= np.linalg.norm(expected[:4])
        got, _ = core.control_step(x.tolist(), u.tolist(), c)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    # The array path is the same arithmetic: identical to the float path.
    xs = rng.standard_normal((5, 11)) * 0.1
    us = TAU_MAX * rng.uniform(-1, 1, (5, 4))
    batched, energy = core.control_step(list(xs.T), list(us.T), c, core.ARRAY_OPS)
    for i in range(5):
        single, energy_i = core.control_step(xs[i].tolist(), us[i].tolist(), c)
        assert np.array_equal(np.array(batched)[:, i], single) and energy[i] == energy_i


@pytest.mark.parametrize("vehicle", [VEHICLE, TILTED_VEHICLE], ids=["table_3_1", "tilted"])
def test_shared_kernel_with_external_torque_equals_gyrostat_rhs(vehicle):
    """``gyrostat_core`` with τ_ext (2.71): rates and a 3-sub-step 1 s control step equal
    ``gyrostat_rhs`` and its RK4 with ``torque_ext``; the array path equals the float path."""
    rng = np.random.default_rng(12)
    c = gyrostat_core.gyrostat_coefficients(vehicle, 1.0, 3)
    for _ in range(20):
        x = np.r_[rng.standard_normal(4), 0.2 * rng.standard_normal(3),
                  0.3 * rng.uniform(-1, 1, 4)]
        x[:4] /= np.linalg.norm(x[:4])
        u = TAU_MAX * rng.uniform(-1, 1, 4)
        torque_ext = 0.05 * rng.standard_normal(3)  # comparable to A_r τ_r
        hw = vehicle.actuator_jacobian @ x[7:]
        tb = vehicle.actuator_jacobian @ u - torque_ext
        rates = gyrostat_core.gyrostat_rates(x[:7], x[:7], 0.0, hw, tb, c.inertia,
                                             c.inertia_inv)
        expected_rates = gyrostat_rhs(x, u, vehicle, torque_ext)[:7]
        np.testing.assert_allclose(rates, expected_rates, rtol=1e-12, atol=1e-15)
        expected = rk4(make_gyrostat_rhs(vehicle, torque_ext), 1.0, 3)(x, u)
        expected[:4] /= np.linalg.norm(expected[:4])
        got, _ = gyrostat_core.control_step(x.tolist(), u.tolist(), c,
                                            torque_ext=torque_ext.tolist())
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
        torque_free, _ = gyrostat_core.control_step(x.tolist(), u.tolist(), c)
        assert np.abs(np.subtract(got, torque_free)).max() > 1e-5  # τ_ext was felt
    xs = rng.standard_normal((5, 11)) * 0.1
    us = TAU_MAX * rng.uniform(-1, 1, (5, 4))
    ds = 0.05 * rng.standard_normal((5, 3))
    batched, energy = gyrostat_core.control_step(list(xs.T), list(us.T), c,
                                                 gyrostat_core.ARRAY_OPS,
                                                 torque_ext=list(ds.T))
    for i in range(5):
        single, energy_i = gyrostat_core.control_step(xs[i].tolist(), us[i].tolist(), c,
                                                      torque_ext=ds[i].tolist())
        assert np.array_equal(np.array(batched)[:, i], single) and energy[i] == energy_i
    # Zero external torque is the torque-free step bit for bit.
    x, u = xs[0].tolist(), us[0].tolist()
    assert (gyrostat_core.control_step(x, u, c, torque_ext=[0.0, 0.0, 0.0])
            == gyrostat_core.control_step(x, u, c))


@pytest.mark.parametrize("rho0, torque", [
    (0.3, 0.05), (-0.01, 0.06), (0.79, 0.06), (-0.795, -0.04), (0.8, 0.06), (0.8, -0.06),
])
def test_step_energy_is_the_integral_of_adcs_power(rho0, torque):
    """Exact energy of (B.38)-(B.39) vs the trapezoid rule on a dense sampling of the
    piecewise-linear wheel momentum (including zero crossings and saturation)."""
    p = SlewParams()
    c = p.coefficients
    state = [0, 0, 0, 1.0, 0, 0, 0, rho0, 0.0, 0.0, 0.0]
    _, energy = core.control_step(state, [torque, 0.0, 0.0, 0.0], c)
    knots = [rho0]
    for _ in range(p.n_substeps):
        knots.append(min(max(knots[-1] + c.substep_s * torque, -RHO_MAX), RHO_MAX))
    samples_per_substep = 20001
    t = np.linspace(0.0, c.substep_s, samples_per_substep)
    total = 0.0
    for r0, r1 in itertools.pairwise(knots):
        rho = r0 + (r1 - r0) * t / c.substep_s
        tau = np.full_like(t, (r1 - r0) / c.substep_s)
        total += adcs_energy_J(t, rho[:, None], tau[:, None], VEHICLE.rotor_inertia_kg_m2)
    assert energy == pytest.approx(total, rel=1e-7, abs=1e-12)


def test_observations_stay_within_bounds(rollout):
    env = make()
    space = env.observation_space
    for seed in range(3):
        for obs, *_ in rollout(env, seed):
            assert obs in space
    # Hold the maximum body torque about x: the wheels saturate at the rate bound.
    env.reset(seed=0)
    for _ in range(40):
        obs, *_ = env.step(np.array([-1, 1, 1, -1], dtype=np.float32))
        assert obs in space
    assert np.abs(obs[4]) > 0.99 and np.all(np.abs(obs[7:]) == 1.0)


# ---- batched environment ------------------------------------------------------------

def test_vector_env_equals_single_envs_step_for_step_through_successes():
    """Small targets and loose tolerances: random actions reach the goal, so autoresets
    after termination are exercised as well as after truncation (the contract test's)."""
    n, horizon = 4, 9
    sync, vec = (gym.make_vec(ENV_ID, num_envs=n, vectorization_mode=mode,
                              max_episode_steps=horizon, max_target_angle_deg=2.0,
                              attitude_tol_deg=1.5, rate_tol_rad_s=5e-3)
                 for mode in ("sync", "vector_entry_point"))
    assert isinstance(vec, SlewVectorEnv) and vec.max_episode_steps == horizon
    obs_s, info_s = sync.reset(seed=42)
    obs_v, info_v = vec.reset(seed=42)
    assert obs_s.tobytes() == obs_v.tobytes() and info_s.keys() == info_v.keys()
    rng = np.random.default_rng(0)
    n_done = n_success = 0
    for _ in range(40):
        actions = rng.uniform(-1.1, 1.1, (n, 4)).astype(np.float32) * 0.2
        out_s, out_v = sync.step(actions), vec.step(actions)
        for a, b in zip(out_s[:4], out_v[:4]):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        for key, value in out_s[4].items():
            assert value.dtype == out_v[4][key].dtype, key
            if key == "attitude_error_deg":  # math.atan2 and np.arctan2 may differ by an ulp
                np.testing.assert_allclose(out_v[4][key], value, rtol=1e-14, atol=1e-14)
            else:
                assert np.array_equal(out_v[4][key], value), key
        n_done += int(np.sum(out_s[2] | out_s[3]))
        n_success += int(np.sum(out_s[2]))
    assert n_done > n and n_success > 0  # autoresets of both kinds were exercised
    assert vec.observation_space.contains(out_v[0])

"""Tests of ``sc_envs/MultiTargetPointing-v0``: options and infos, objective (3.14) and
metrics, physics of the step, and the batched env. The contract every registered env keeps
is ``tests/test_env_contract.py``; option and action boundaries shared with the other envs
are ``test_env_boundaries.py``."""

from __future__ import annotations

import math
import pickle
import re

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.dynamics.attitude import gyrostat_rhs
from sc_envs.envs.multi_target_pointing import core
from sc_envs.envs.multi_target_pointing import env as mtp
from sc_envs.envs.multi_target_pointing import params as mtp_params
from sc_envs.envs.multi_target_pointing.vector import MultiTargetPointingVectorEnv
from sc_envs.envs.multi_target_pointing.vector_v1 import MultiTargetPointingV1VectorEnv
from sc_envs.envs.slew import core as slew_core
from sc_envs.envs.slew.vector import SlewVectorEnv
from sc_envs.spacecraft import AgileImager

ENV_ID = "sc_envs/MultiTargetPointing-v0"
VEHICLE = AgileImager()
TAU_MAX = VEHICLE.wheel_torque_max_Nm
RHO_MAX = VEHICLE.wheel_momentum_max_Nms
PINV_ACTUATOR = np.linalg.pinv(VEHICLE.actuator_jacobian)
EPISODE_STEPS = 600


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


def pd_action(obs: np.ndarray, rate_scale: np.ndarray, kp: float = 4.0, kd: float = 8.0):
    """PD on the error quaternion to the upcoming target, no feedforward: the body torque
    -A_r τ_r should be -kp q_e,v - kd ω, so τ_r = A_r^+ (kp q_e,v + kd ω), scaled into the
    box along its direction."""
    q_ev = obs[:3].astype(np.float64)
    omega = obs[6:9].astype(np.float64) * rate_scale
    action = PINV_ACTUATOR @ (kp * q_ev + kd * omega) / TAU_MAX
    return (action / max(1.0, np.abs(action).max())).astype(np.float32)


def run_episode(env, policy, seed=0, options=None):
    """Full episode; returns (states at the nodes (601, 11), applied u (600, 4), rewards,
    last info)."""
    obs, info = env.reset(seed=seed, options=options)
    states, torques, rewards = [env.unwrapped.physical_state()], [], []
    while True:
        action = policy(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        states.append(env.unwrapped.physical_state())
        torques.append(TAU_MAX * np.clip(np.asarray(action, np.float64), -1.0, 1.0))
        rewards.append(reward)
        if terminated or truncated:
            return np.array(states), np.array(torques), np.array(rewards), info


# ---- options and infos ----------------------------------------------------------------

RANDOMISED = {"inertia_mismatch": 0.3, "disturbance_torque_random_Nm": 2e-4,
              "initial_attitude_error_deg": 30.0}


def test_randomised_options_are_drawn_from_the_seed(make_env, rollout):
    first, again = (rollout(make_env(ENV_ID, **RANDOMISED), 7, n_steps=150) for _ in range(2))
    assert pickle.dumps(first) == pickle.dumps(again)
    other = rollout(make_env(ENV_ID, **RANDOMISED), 8, n_steps=1)
    assert other[0].obs.tobytes() != first[0].obs.tobytes()
    assert other[1].obs.tobytes() != first[1].obs.tobytes()


@pytest.mark.parametrize("env_name, factory", [
    ("Slew-v0", lambda **o: gym.make("sc_envs/Slew-v0", **o)),
    ("Slew-v0", lambda **o: SlewVectorEnv(2, **o)),
    ("MultiTargetPointing-v0", make),
    ("MultiTargetPointing-v0", lambda **o: MultiTargetPointingVectorEnv(2, **o)),
])
@pytest.mark.parametrize("option, value", [
    ("n_substeps", 0), ("n_substeps", True), ("vehicle", "AgileImager"),
])
def test_shared_validators_name_the_env_they_validate(env_name, factory, option, value):
    """Both envs validate these options with the same ``gyrostat_core`` code; each message
    names its own env."""
    with pytest.raises(ValueError, match=rf"^{re.escape(env_name)}: option '{option}' must be"):
        factory(**{option: value})


def test_reference_problem_pickles():
    env = make()
    _, info = env.reset(seed=1)
    problem = pickle.loads(pickle.dumps(env.unwrapped.reference_problem()))
    assert problem.node_targets.q_mask.sum() == info["targets_total"]


def test_reference_problem_is_the_nominal_model_of_the_episode():
    env = make(inertia_mismatch="thesis", initial_attitude_error_deg=5.0)
    env.reset(seed=2)
    problem = env.unwrapped.reference_problem()
    np.testing.assert_array_equal(problem.vehicle.inertia_kg_m2, np.diag([8.5, 8.5, 6.0]))
    np.testing.assert_array_equal(problem.initial_state, env.unwrapped.physical_state())
    np.testing.assert_array_equal(problem.node_times_s, np.arange(601.0))
    assert problem.schedule.n_observations == problem.node_targets.q_mask.sum() == 198
    np.testing.assert_array_equal(np.flatnonzero(problem.node_targets.q_mask),
                                  problem.schedule.nodes)
    assert (problem.gamma, problem.rho, problem.gamma_on) == (1e5, 1.0, "attitude")
    assert problem.objective_scale == 1e5 and problem.torque_unit_Nm == 110.0
    nadir = core.default_task().initial_quaternion
    angle = 2 * math.acos(min(1.0, abs(float(problem.initial_state[:4] @ nadir))))
    assert math.degrees(angle) == pytest.approx(5.0, abs=1e-9)
    with pytest.raises(ValueError):
        problem.initial_state[0] = 1.0


def test_random_task_is_seeded_and_differs_from_the_default():
    env = mtp.MultiTargetPointingEnv()
    _, info_default = env.reset(seed=0)
    default_targets = env.reference_problem().node_targets
    _, info_a = env.reset(seed=5, options={"task": "random"})
    targets_a = env.reference_problem().node_targets
    _, info_b = env.reset(seed=5, options={"task": "random"})
    np.testing.assert_array_equal(env.reference_problem().node_targets.q_desired,
                                  targets_a.q_desired)
    assert info_a["targets_total"] == info_b["targets_total"]
    assert (info_a["targets_total"] != info_default["targets_total"]
            or not np.array_equal(targets_a.q_mask, default_targets.q_mask))


def assert_same_task(task, expected):
    assert task.scenario.geometry == expected.scenario.geometry
    np.testing.assert_array_equal(task.schedule.nodes, expected.schedule.nodes)
    np.testing.assert_array_equal(task.schedule.attitude_matrix,
                                  expected.schedule.attitude_matrix)
    np.testing.assert_array_equal(task.initial_quaternion, expected.initial_quaternion)
    for name in ("q_desired", "q_mask", "omega_desired", "omega_mask"):
        np.testing.assert_array_equal(getattr(task.node_targets, name),
                                      getattr(expected.node_targets, name))


@pytest.mark.parametrize("seed", [0, 7])
def test_seeded_random_task_is_the_task_the_random_mode_draws(seed):
    """``seeded_random_task(S)`` is what ``reset(seed=S)`` draws with task="random" (the
    constructor option or the reset option, with other randomised options drawn after it)
    and what sub-environment i of the vector env draws after ``reset(seed=S - i)``."""
    expected = core.seeded_random_task(seed)
    env = make(task="random", initial_attitude_error_deg=20.0, inertia_mismatch=0.2,
               disturbance_torque_random_Nm=1e-4)
    env.reset(seed=seed)
    assert_same_task(env.unwrapped._task, expected)
    problem = env.unwrapped.reference_problem()
    np.testing.assert_array_equal(problem.schedule.nodes, expected.schedule.nodes)
    other = mtp.MultiTargetPointingEnv()
    other.reset(seed=seed, options={"task": "random"})
    assert_same_task(other._task, expected)
    vec = MultiTargetPointingVectorEnv(2, task="random")
    vec.reset(seed=seed - 1 if seed else seed)
    assert_same_task(vec._tasks[1 if seed else 0], expected)
    # a pure function of the seed: unaffected by the draws made since
    assert_same_task(core.seeded_random_task(seed), expected)
    assert expected.schedule.n_observations > 0
    assert not np.array_equal(expected.node_targets.q_mask,
                              core.seeded_random_task(seed + 1).node_targets.q_mask)


@pytest.mark.parametrize("seed", [-1, None, 1.5, "3", True])
def test_seeded_random_task_refuses_a_seed_that_is_not_a_non_negative_integer(seed):
    with pytest.raises(ValueError, match="seed"):
        core.seeded_random_task(seed)


# ---- objective and metrics ------------------------------------------------------------

@pytest.mark.parametrize("options", [
    {}, {"gamma_on": "rate"}, {"gamma": 10.0, "rho": 1e7}, {"initial_attitude_error_deg": 40.0},
])
def test_return_equals_objective_3_14_of_the_rollout(options):
    env = make(**options)
    rng = np.random.default_rng(4)
    scale = env.unwrapped.params.rate_bound_rad_s

    def noisy_pd(obs):
        return np.clip(pd_action(obs, scale) + rng.normal(0.0, 0.3, 4), -1.2, 1.2)

    states, torques, rewards, info = run_episode(env, noisy_pd, seed=4)
    problem = env.unwrapped.reference_problem()
    objective = core.objective_3_14(problem.node_times_s, states, torques,
                                    problem.node_targets, problem.gamma, problem.rho,
                                    gamma_on=problem.gamma_on,
                                    torque_unit_Nm=problem.torque_unit_Nm)
    assert objective.effort > 0 and objective.attitude > 0 and objective.rate > 0
    assert -rewards.sum() * problem.objective_scale == pytest.approx(objective.total, rel=1e-9)
    assert info["objective"] == pytest.approx(objective.total, rel=1e-9)


def test_objective_trapezoid_of_a_first_order_hold_input():
    targets = core.default_task().node_targets
    t = np.arange(601.0)
    x = np.zeros((601, 11))
    x[:, 3] = 1.0
    u = np.zeros((601, 4))
    u[:, 0] = 110.0 * np.linspace(0.0, 1.0, 601)  # τ̄ = t / t_f on wheel 1
    effort = core.objective_3_14(t, x, u, targets, rho=2.0).effort
    exact = 2.0 * 600.0 / 3.0  # ρ ∫ (t/t_f)² dt
    assert effort == pytest.approx(exact, rel=1e-5)  # trapezoid error (3.24): t_f/(6 (K-1)^2)


def test_tracking_controller_beats_holding_still():
    env = make()
    scale = env.unwrapped.params.rate_bound_rad_s
    _, _, pd_rewards, pd = run_episode(env, lambda obs: pd_action(obs, scale))
    _, _, still_rewards, still = run_episode(env, lambda obs: np.zeros(4, np.float32))
    for info in (pd, still):
        assert info["time_s"] == 600.0 and info["targets_passed"] == info["targets_total"]
    # Holding the nadir attitude misses every target of a pass seen up to 62 deg off nadir.
    assert still["targets_hit"] == 0 and still["q_e_avg"] > 0.2 and still["energy_J"] == 0.0
    assert pd["q_e_avg"] < 0.05 * still["q_e_avg"]
    assert pd["targets_hit"] >= 0.5 * pd["targets_total"]
    assert pd["is_success"] == (pd["targets_hit"] == pd["targets_total"])
    assert pd["energy_J"] > 0 and pd["omega_e_max_rad_s"] < 0.256
    assert pd_rewards.sum() > still_rewards.sum()
    # The literal reading of (3.14) (γ on the rate term) prefers holding still.
    literal = make(gamma_on="rate")
    _, _, pd_literal, _ = run_episode(literal, lambda obs: pd_action(obs, scale))
    _, _, still_literal, _ = run_episode(literal, lambda obs: np.zeros(4, np.float32))
    assert still_literal.sum() > pd_literal.sum()


def test_metrics_are_final_only_at_the_window_end():
    env = make()
    env.reset(seed=0)
    for step in range(1, EPISODE_STEPS + 1):
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert not terminated and truncated == (step == EPISODE_STEPS)
        if step < EPISODE_STEPS:
            assert not info["is_success"]
    assert info["targets_passed"] == info["targets_total"] == 198


# ---- physics --------------------------------------------------------------------------

def test_saturated_wheel_cannot_gain_momentum():
    env = make()
    env.reset(seed=0)
    push = np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32)
    for _ in range(14):  # 0.06 N m for 14 s would be 0.84 N m s > ρ_max
        *_, info = env.step(push)
    rho = env.unwrapped.physical_state()[7:]
    assert rho[0] == RHO_MAX and info["wheel_saturation"][0]
    assert info["wheel_momentum_margin_Nms"] == 0.0
    *_, info = env.step(push)
    assert env.unwrapped.physical_state()[7] == RHO_MAX and info["power_W"] == 0.0
    env.step(-push)
    assert env.unwrapped.physical_state()[7] == pytest.approx(RHO_MAX - TAU_MAX, abs=1e-15)


def _slew_blocks() -> np.ndarray:
    """600 actions of bang-coast-bang blocks (12 s, 4 s, 12 s, 12 s) along five wheel
    patterns: rates up to 0.23 rad/s, wheel momenta up to 0.72 < ρ_max N m s."""
    patterns = [[-1, 1, 1, -1], [-1, -1, 1, 1], [1, 1, 1, 1], [1, 0, -1, 0], [0.3, -1, 0.5, 1]]
    actions = []
    for i in range(15):
        d = np.array(patterns[i % 5], dtype=np.float32)
        actions += [d] * 12 + [0 * d] * 4 + [-d] * 12 + [0 * d] * 12
    return np.array(actions[:EPISODE_STEPS])


@pytest.mark.parametrize("disturbance", [None, (2e-4, -1e-4, 3e-4)])
def test_rk4_episode_matches_solve_ivp(disturbance):
    env = make(disturbance_torque_Nm=disturbance)
    env.reset(seed=0)
    actions = _slew_blocks()
    x_ref = env.unwrapped.physical_state()
    worst_q = peak_rate = 0.0
    for action in actions:
        env.step(action)
        u = TAU_MAX * action.astype(np.float64)
        sol = solve_ivp(lambda _t, x, u=u: gyrostat_rhs(x, u, VEHICLE, disturbance),
                        (0.0, 1.0), x_ref, method="DOP853", rtol=1e-12, atol=1e-13)
        x_ref = sol.y[:, -1]
        x = env.unwrapped.physical_state()
        assert np.abs(x[7:]).max() < RHO_MAX  # no saturation: the reference is exact
        worst_q = max(worst_q, float(np.abs(x[:4] - x_ref[:4]).max()))
        peak_rate = max(peak_rate, float(np.abs(x_ref[4:7]).max()))
    assert peak_rate > 0.2  # near the 0.256 rad/s limit of the wheels
    assert worst_q <= 1e-6  # measured: 4.8e-8 without, 2.6e-7 with the disturbance


def test_disturbed_step_equals_the_slew_core_at_zero_torque():
    c = mtp_params.make_params().coefficients()
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    state = [*(q / np.linalg.norm(q)).tolist(), *rng.uniform(-0.1, 0.1, 3).tolist(),
             0.79, -0.8, 0.3, -0.1]
    torque = [0.06, 0.05, -0.06, 0.01]
    assert (core.control_step(state, torque, c, (0.0, 0.0, 0.0))
            == slew_core.control_step(state, torque, c))


@pytest.mark.parametrize("disturbance, policy", [(None, "random"), ([1e-2, 0, 0], "zero")])
def test_observations_stay_within_bounds(disturbance, policy):
    env = make(disturbance_torque_Nm=disturbance)
    space = env.observation_space
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    peak_rate_obs = 0.0
    for _ in range(EPISODE_STEPS):
        action = rng.uniform(-1, 1, 4) if policy == "random" else np.zeros(4)
        obs, *_ = env.step(action.astype(np.float32))
        assert space.contains(obs)
        peak_rate_obs = max(peak_rate_obs, float(np.abs(obs[6:9]).max()))
    if disturbance is not None:
        # About the principal axis x: ω_x = τ t / J_xx = 0.71 rad/s > ω_bound,x at t_f.
        assert peak_rate_obs == 1.0


# ---- batched env ----------------------------------------------------------------------

@pytest.mark.parametrize("options, n_steps, version", [
    ({}, 40, "v0"),
    (RANDOMISED, 605, "v0"),
    ({"task": "random", "inertia_mismatch": "thesis",
      "disturbance_torque_Nm": [1e-4, 0.0, 2e-5]}, 20, "v0"),
    # v1 ends each episode at its task's last target window, before 600 steps.
    ({**RANDOMISED, "observed_targets": 2}, 605, "v1"),
])
def test_vector_env_equals_single_envs_step_for_step(options, n_steps, version):
    n, seed = 3, 11
    vector_env = {"v0": MultiTargetPointingVectorEnv, "v1": MultiTargetPointingV1VectorEnv}
    vec = vector_env[version](n, **options)
    singles = [gym.make(f"sc_envs/MultiTargetPointing-{version}", **options) for _ in range(n)]
    obs_v, info_v = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert obs.tobytes() == obs_v[i].tobytes()
        assert info["objective"] == info_v["objective"][i]
    done, resets = [False] * n, 0
    rng = np.random.default_rng(0)
    for _ in range(n_steps):
        actions = rng.uniform(-1.2, 1.2, (n, 4)).astype(np.float32)
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: the reset observation, reward 0
                (obs, info), reward, terminated, truncated = env.reset(), 0.0, False, False
                resets += 1
            else:
                obs, reward, terminated, truncated, info = env.step(actions[i])
            done[i] = terminated or truncated
            assert obs.tobytes() == obs_v[i].tobytes()
            assert (reward, terminated, truncated) == (rew_v[i], term_v[i], trunc_v[i])
            for key, value in info.items():
                if key == "pointing_error_deg":  # math.asin vs np.arcsin: an ulp at most
                    assert info_v[key][i] == pytest.approx(value, rel=1e-14, abs=1e-12)
                else:
                    np.testing.assert_array_equal(info_v[key][i], value, err_msg=key)
    assert resets == (n if n_steps > EPISODE_STEPS else 0)

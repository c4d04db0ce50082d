"""Reference policies: registry contract, control-law properties, and closed-loop acceptance
on Slew-v0 and OrbitRaise-v0 (few seeds; the SCP orbit raise is marked slow)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sc_envs
from baselines.policies import available_policies, make_policy, resolve_env_id
from baselines.policies.heuristics import (
    EigenaxisPD,
    eigenaxis_rate_limit_rad_s,
    eigenaxis_wheel_torque,
)
from baselines.policies.scp import SlewSCPPolicy, foh_integral, foh_step_average
from sc_envs.spacecraft import AgileImager

SLEW, ORBIT = "sc_envs/Slew-v0", "sc_envs/OrbitRaise-v0"
VEHICLE = AgileImager()


def rollout(env, policy, seed, options=None):
    """Run one episode; returns (final info, number of steps, terminated)."""
    obs, _ = env.reset(seed=seed, options=options)
    policy.reset(env, seed=seed)
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        steps += 1
        if terminated or truncated:
            return info, steps, terminated


# ---- registry --------------------------------------------------------------------------

def test_registry_lists_the_applicable_policies_per_env():
    assert set(available_policies(SLEW)) >= {"scp-openloop", "scp-lqr", "eigenaxis-pd",
                                             "random", "zero", "sb3:PATH"}
    assert "tangential-thrust" in available_policies(ORBIT)
    assert "eigenaxis-pd" not in available_policies(ORBIT)
    assert resolve_env_id("Slew-v0") == SLEW


def test_pointing_and_phasing_policies_follow_their_envs():
    from baselines.policies import env_available

    assert env_available("sc_envs/MultiTargetPointing-v0")
    pointing = available_policies("sc_envs/MultiTargetPointing-v0")
    assert {"scp-lqr", "scp-openloop", "eigenaxis-pd", "zero", "sb3:PATH"} <= set(pointing)
    assert set(available_policies("areostationary_phasing_v0")) == {"passivity", "random",
                                                                    "zero", "sb3:PATH"}
    with pytest.raises(ValueError, match="no model file"):  # shared policy: a model path
        make_policy("sb3:no-such-model.zip", "areostationary_phasing_v0")


def test_env_ids_are_the_registry_s():
    from baselines.policies import env_available

    for env_id in sc_envs.env_ids():
        assert resolve_env_id(env_id) == env_id
        assert resolve_env_id(env_id.split("/")[-1]) == env_id
        assert env_available(env_id)
        assert len(available_policies(env_id)) > 1  # a reference policy besides sb3:PATH
    with pytest.raises(ValueError) as err:
        resolve_env_id("sc_envs/Slwe-v0")
    assert str(err.value) == sc_envs.registry.unknown_env_message("sc_envs/Slwe-v0")
    assert "did you mean sc_envs/Slew-v0" in str(err.value)


def test_predict_only_policy_gives_a_model_the_policy_protocol():
    from baselines.policy import Policy, PredictOnlyPolicy

    class Model:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.asarray(observation) * 2, (state, episode_start, deterministic)

    policy = PredictOnlyPolicy(Model())
    assert isinstance(policy, Policy) and policy.reset(None, seed=3) is None
    action, state = policy.predict([1.0], state="s", deterministic=False)
    assert action.tolist() == [2.0] and state == ("s", None, False)
    with pytest.raises(TypeError, match="no predict method"):
        PredictOnlyPolicy(object())


@pytest.mark.parametrize("name, env_id, fragment", [
    ("no-such-policy", SLEW, "unknown policy"),
    ("tangential-thrust", SLEW, "does not apply"),
    ("eigenaxis-pd", "Nope-v0", "unknown env"),
    ("sb3:/nonexistent/model.zip", SLEW, "no model file"),
])
def test_make_policy_rejects_bad_requests_with_one_line(name, env_id, fragment):
    with pytest.raises(ValueError, match=fragment) as err:
        make_policy(name, env_id)
    assert "\n" not in str(err.value)


def test_make_policy_rejects_unknown_keyword_arguments():
    with pytest.raises(ValueError, match="bad keyword"):
        make_policy("eigenaxis-pd", SLEW, gain=3.0)
    with pytest.raises(ValueError, match="damping"):
        make_policy("eigenaxis-pd", SLEW, damping=-1.0)


# ---- FOH replay ------------------------------------------------------------------------

def test_foh_integral_matches_fine_quadrature_and_vanishes_beyond_the_plan():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.2, 1.0, 12)) - 0.2
    u = rng.normal(size=(12, 3))
    fine = np.union1d(np.linspace(t[0], t[-1], 20_001), t)  # exact for piecewise linear
    u_fine = np.stack([np.interp(fine, t, u[:, i]) for i in range(3)], axis=1)
    expected = np.sum(0.5 * (u_fine[1:] + u_fine[:-1]) * np.diff(fine)[:, None], axis=0)
    np.testing.assert_allclose(foh_integral(t, u, t[-1]), expected, rtol=1e-8, atol=1e-10)
    # A step straddling t_f averages only the part inside the plan.
    start = t[-1] - 0.25
    inside = foh_integral(t, u, t[-1]) - foh_integral(t, u, start)
    np.testing.assert_allclose(foh_step_average(t, u, start, 1.0), inside / 1.0, rtol=1e-12)
    np.testing.assert_array_equal(foh_step_average(t, u, t[-1] + 1.0, 0.5), np.zeros(3))


# ---- eigenaxis law ---------------------------------------------------------------------

def body_torque(tau_r):
    """Torque the wheels apply to the body, -A_r τ_r ((3.3)) [N m]."""
    return -VEHICLE.actuator_jacobian @ tau_r


def test_eigenaxis_small_error_law_has_gains_two_wn2_j_and_two_zeta_wn_j():
    wn, zeta = 0.25, 0.7
    q_v, omega = np.array([1e-4, -2e-4, 5e-5]), np.array([2e-5, 1e-5, -3e-5])
    tau = eigenaxis_wheel_torque(q_v, omega, np.zeros(4), VEHICLE, wn, zeta, 1.0,
                                 gyroscopic=False)
    J = VEHICLE.inertia_kg_m2
    np.testing.assert_allclose(body_torque(tau), -2 * wn**2 * J @ q_v - 2 * zeta * wn * J @ omega,
                               rtol=1e-12, atol=1e-15)


def test_eigenaxis_saturation_scales_the_torque_vector_and_keeps_its_direction():
    q_v, omega, rho = np.array([0.5, -0.3, 0.2]), np.zeros(3), np.zeros(4)
    tau = eigenaxis_wheel_torque(q_v, omega, rho, VEHICLE, 0.25, 1.0, 10.0, gyroscopic=False)
    assert np.max(np.abs(tau)) == pytest.approx(VEHICLE.wheel_torque_max_Nm, rel=1e-12)
    torque = body_torque(tau)
    cosine = torque @ (-VEHICLE.inertia_kg_m2 @ q_v) / (
        np.linalg.norm(torque) * np.linalg.norm(VEHICLE.inertia_kg_m2 @ q_v))
    assert cosine == pytest.approx(1.0, abs=1e-12)


def test_rate_limit_keeps_wheel_momenta_within_the_stated_fraction():
    limit = eigenaxis_rate_limit_rad_s(VEHICLE, fraction=0.8)
    spread = np.linalg.pinv(VEHICLE.actuator_jacobian) @ VEHICLE.inertia_kg_m2
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(2000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    rho = -(spread @ (limit * directions).T).T
    peak = np.abs(rho).max()
    assert peak <= 0.8 * VEHICLE.wheel_momentum_max_Nms * (1 + 1e-12)
    assert peak >= 0.79 * VEHICLE.wheel_momentum_max_Nms  # the bound is tight


@pytest.mark.parametrize("seed", [0, 1])  # 3.0 and 170.8 deg
def test_eigenaxis_pd_completes_slews_within_tolerance(seed):
    env = gym.make(SLEW)
    info, _, terminated = rollout(env, EigenaxisPD(), seed)
    assert terminated and info["is_success"]
    assert info["attitude_error_deg"] <= 0.1 and info["rate_norm_rad_s"] <= 1e-3
    assert info["final_time_s"] < 120.0


def test_eigenaxis_pd_tracks_the_upcoming_pointing_targets():
    from baselines.policies.heuristics import ZeroPolicy
    from sc_envs.envs.multi_target_pointing import env as pointing

    def final_info(policy):
        env = gym.wrappers.TimeLimit(pointing.MultiTargetPointingEnv(), 600)
        return rollout(env, policy, 0)[0]

    pd, zero = final_info(EigenaxisPD()), final_info(ZeroPolicy())
    assert pd["targets_passed"] == zero["targets_passed"] == pd["targets_total"]
    # measured: mean pointing error 0.015 against 0.49 at rest, 53 of 198 targets hit
    assert pd["q_e_avg"] < 0.05 * zero["q_e_avg"]
    assert pd["targets_hit"] >= 0.2 * pd["targets_total"] and zero["targets_hit"] == 0


# ---- SCP on Slew -----------------------------------------------------------------------

@pytest.mark.parametrize("track, seed", [(True, 0), (True, 1), (False, 2)])
def test_scp_policy_reaches_the_slew_goal_near_the_minimum_time(track, seed):
    env = gym.make(SLEW)
    policy = SlewSCPPolicy(track=track)
    info, _, terminated = rollout(env, policy, seed)
    t_f = policy.episode_info["plan_final_time_s"]
    assert policy.episode_info["planning_status"] == "converged"
    assert terminated and info["is_success"]
    # acceptance: within 3 % of the SCP minimum time plus one control step
    assert info["final_time_s"] <= 1.03 * t_f + 0.5
    assert info["final_time_s"] >= t_f - 0.5  # cannot beat the minimum time


def test_scp_planning_failure_is_recorded_and_falls_back(monkeypatch):
    import baselines.ocp.slew.solve as slew

    def broken(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(slew, "solve_min_time_slew", broken)
    env = gym.make(SLEW)
    obs, _ = env.reset(seed=3)
    zero = SlewSCPPolicy(track=True)
    zero.reset(env, 3)
    assert zero.episode_info["planning_status"] == "error"
    assert "solver exploded" in zero.episode_info["planning_message"]
    np.testing.assert_array_equal(zero.predict(obs)[0], np.zeros(4, dtype=np.float32))
    heuristic = SlewSCPPolicy(fallback="heuristic")
    heuristic.reset(env, 3)
    reference = EigenaxisPD()
    reference.reset(env, 3)
    np.testing.assert_array_equal(heuristic.predict(obs)[0], reference.predict(obs)[0])


# ---- orbit raise -----------------------------------------------------------------------

def test_tangential_thrust_raises_the_orbit_near_the_edelbaum_time():
    env = gym.make(ORBIT)
    _, info0 = env.reset(seed=0)
    info, _, terminated = rollout(env, make_policy("tangential-thrust", ORBIT), 0)
    assert terminated and info["is_success"] and info["termination"] == "success"
    assert info0["goal_time_lower_bound_h"] <= info["final_time_h"]
    assert info["final_time_h"] <= 1.05 * info0["time_lower_bound_h"]


@pytest.mark.slow
def test_scp_tracked_orbit_raise_succeeds_within_five_percent_of_its_plan():
    # A 500 -> 550 km raise (7.3 h, K = 112): the default 250 -> 550 km plan takes ~2 min.
    env = gym.make(ORBIT, initial_altitude_km=500.0, target_altitude_km=550.0)
    policy = make_policy("scp-lqr", ORBIT)
    info, _, terminated = rollout(env, policy, 0)
    plan_h = policy.episode_info["plan_final_time_s"] / 3600.0
    assert terminated and info["is_success"]
    assert math.isfinite(plan_h)
    assert abs(info["final_time_h"] - plan_h) <= 0.05 * plan_h


# ---- random and zero -------------------------------------------------------------------

@pytest.mark.parametrize("env_id", [SLEW, ORBIT])
def test_random_is_seeded_by_reset_and_zero_is_zero(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)

    def actions(seed):
        policy = make_policy("random", env_id)
        policy.reset(env, seed=seed)
        return np.stack([policy.predict(obs)[0] for _ in range(5)])

    np.testing.assert_array_equal(actions(7), actions(7))
    assert not np.array_equal(actions(7), actions(8))
    assert env.action_space.contains(actions(7)[0])
    zero = make_policy("zero", env_id)
    zero.reset(env)
    action = zero.predict(obs)[0]
    assert action.dtype == np.float32 and not action.any()
    assert action.shape == env.action_space.shape


# ---- stable-baselines3 -----------------------------------------------------------------

def test_sb3_policy_detects_the_algorithm_and_applies_vecnormalize(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")  # optional: the `train` extra
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from baselines.policies.sb3 import detect_algorithm

    venv = VecNormalize(DummyVecEnv([lambda: gym.make(SLEW)]), norm_reward=False)
    model = sb3.PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                    policy_kwargs={"net_arch": [8]}, device="cpu")
    model.learn(total_timesteps=32)
    model.save(tmp_path / "model.zip")
    venv.save(tmp_path / "vecnormalize.pkl")
    assert detect_algorithm(tmp_path / "model.zip") == "PPO"
    policy = make_policy(f"sb3:{tmp_path}", SLEW)
    env = gym.make(SLEW)
    obs, _ = env.reset(seed=4)
    expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(policy.predict(obs)[0], expected, rtol=0, atol=0)
    assert not np.allclose(venv.normalize_obs(obs), obs)  # the statistics did matter

    sac = sb3.SAC("MlpPolicy", gym.make(SLEW), learning_starts=0, buffer_size=64, seed=0,
                  policy_kwargs={"net_arch": [8]}, device="cpu")
    (tmp_path / "sac").mkdir()  # no vecnormalize.pkl beside this one
    sac.save(tmp_path / "sac" / "model.zip")
    assert detect_algorithm(tmp_path / "sac" / "model.zip") == "SAC"
    sac_policy = make_policy(f"sb3:{tmp_path / 'sac' / 'model.zip'}", SLEW)
    np.testing.assert_allclose(sac_policy.predict(obs)[0], sac.predict(obs, deterministic=True)[0])


def test_scp_lqr_lands_near_the_unmargined_minimum_time_on_a_momentum_limited_slew():
    # Slew-v0 seed 9: 140 deg about a non-principal axis, wheels at their momentum bound.
    # The acceptance compares with the SCP minimum time at the vehicle's true bound, not
    # with the policy's own (2 % margined) plan.
    from baselines.ocp.slew.solve import solve_min_time_slew

    env = gym.make(SLEW)
    policy = SlewSCPPolicy(track=True)
    info, _, terminated = rollout(env, policy, 9)
    problem = env.unwrapped.reference_problem()
    minimum = solve_min_time_slew(problem.target_axis, math.degrees(problem.target_angle_rad))
    assert minimum.converged
    assert terminated and info["is_success"]
    assert info["final_time_s"] <= 1.03 * minimum.final_time_s + 0.5


@pytest.fixture(scope="module")
def pointing_episodes():
    """scp-openloop with the nominal inertia; scp-openloop and scp-lqr with J~ (3.33)."""
    env_id = "sc_envs/MultiTargetPointing-v0"
    runs = {}
    for label, policy_name, kwargs in (("nominal", "scp-openloop", {}),
                                       ("mismatch-open", "scp-openloop",
                                        {"inertia_mismatch": "thesis"}),
                                       ("mismatch-lqr", "scp-lqr",
                                        {"inertia_mismatch": "thesis"})):
        env = gym.make(env_id, **kwargs)
        runs[label] = rollout(env, make_policy(policy_name, env_id), 0)[0]
    return runs


@pytest.mark.slow
def test_scp_openloop_hits_the_pointing_schedule_with_the_nominal_inertia(pointing_episodes):
    info = pointing_episodes["nominal"]
    assert info["targets_hit"] >= 0.95 * info["targets_total"]


@pytest.mark.slow
def test_scp_lqr_cuts_the_pointing_error_under_the_thesis_inertia_mismatch(pointing_episodes):
    # acceptance: q_e^max of scp-lqr at least 5x lower than scp-openloop's with J~ (3.33)
    open_loop, lqr = pointing_episodes["mismatch-open"], pointing_episodes["mismatch-lqr"]
    assert lqr["q_e_max"] * 5.0 <= open_loop["q_e_max"]

"""Tests of areostationary_phasing_v0 (thesis Ch. 6) and its core: the AEC face, spaces and
links, episode ends and metrics, physics. The contract every registered env keeps
(``parallel_api_test`` and ``parallel_seed_test`` on the default env, bad actions, metrics)
is ``tests/test_env_contract.py``."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, state_test

from sc_envs import areostationary_phasing_v0
from sc_envs.constants import (
    MU_DEIMOS_M3_S2,
    MU_PHOBOS_M3_S2,
    R_AREOSTATIONARY_M,
    R_DEIMOS_ORBIT_M,
    R_PHOBOS_ORBIT_M,
    SOL_S,
)
from sc_envs.dynamics.integrators import propagate
from sc_envs.dynamics.planar import areostationary_state, moon_perturbation_accel, planar_rhs
from sc_envs.envs.areostationary_phasing.core import (
    OBS_HAS_AHEAD,
    OBS_HAS_BEHIND,
    OBS_SPACING_AHEAD,
    OBS_SPACING_BEHIND,
    AreostationaryParams,
    local_observations,
    moon_specific_force,
    propagate_step,
    sample_initial_conditions,
    spacing_errors,
    step_rewards,
)


def _short_env(**kwargs):
    kwargs.setdefault("episode_sols", 0.5)
    return areostationary_phasing_v0.parallel_env(**kwargs)


def _zero_actions(env):
    return {a: np.zeros(2, dtype=np.float32) for a in env.agents}


def test_parallel_api_through_episode_end_of_the_shortest_chain():
    env = _short_env(n_satellites=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=env.params.n_steps + 20)


def test_aec_api_and_state_test():
    api_test(areostationary_phasing_v0.env(episode_sols=0.05), num_cycles=20)
    state_test(areostationary_phasing_v0.env(episode_sols=0.05),
               areostationary_phasing_v0.parallel_env(episode_sols=0.05), num_cycles=10)


def test_same_seed_same_rollout_bit_for_bit_and_seeds_differ():
    def rollout(seed):
        env = _short_env()
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(123)
        trace = [np.stack(list(obs.values()))]
        for _ in range(30):
            actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
            obs, rew, _, _, _ = env.step(actions)
            trace.append(np.stack(list(obs.values())))
            trace.append(np.array(list(rew.values())))
        return trace, env.state()

    first, state_1 = rollout(7)
    second, state_2 = rollout(7)
    other, _ = rollout(8)
    assert all(np.array_equal(a, b) for a, b in zip(first, second))
    assert np.array_equal(state_1, state_2)
    assert not np.array_equal(first[0], other[0])


def test_spaces_observations_and_state_contract():
    env = _short_env()
    obs, infos = env.reset(seed=0)
    assert set(obs) == set(infos) == set(env.possible_agents)
    for agent in env.agents:
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) == env.action_space(agent)
        space = env.observation_space(agent)
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
        assert obs[agent].dtype == np.float32 and space.contains(obs[agent])
    new_obs, *_ = env.step(_zero_actions(env))
    assert all(new_obs[a] is not obs[a] for a in env.agents)
    state = env.state()
    assert state.dtype == np.float32 and env.state_space.contains(state)
    # chain ends have one link (6.9): the leader has no link ahead, the last none behind
    first, last = obs[env.possible_agents[0]], obs[env.possible_agents[-1]]
    assert first[OBS_HAS_AHEAD] == 0 and first[OBS_SPACING_AHEAD] == 0
    assert last[OBS_HAS_BEHIND] == 0 and last[OBS_SPACING_BEHIND] == 0
    assert np.all(np.stack(list(obs.values()))[1:-1, [OBS_HAS_AHEAD, OBS_HAS_BEHIND]] == 1)


def test_local_observation_links_match_incidence_matrix():
    params = AreostationaryParams(n_satellites=6)
    states, _ = sample_initial_conditions(params, np.random.default_rng(3))
    states[:, 3] = np.random.default_rng(4).uniform(0, 2 * np.pi, 6)
    obs = local_observations(params, states, 0.0)
    incidence = params.incidence_matrix()
    err = spacing_errors(params, states)
    np.testing.assert_allclose(err, incidence.T @ states[:, 3] - 2 * np.pi / 6, atol=1e-15)
    # satellite i sees exactly the links l with D_il != 0
    for i in range(6):
        seen = {l for l in range(5) if incidence[i, l] != 0}
        expected = set()
        if obs[i, OBS_HAS_AHEAD]:
            expected.add(i - 1)
            assert obs[i, OBS_SPACING_AHEAD] == err[i - 1]
        if obs[i, OBS_HAS_BEHIND]:
            expected.add(i)
            assert obs[i, OBS_SPACING_BEHIND] == err[i]
        assert seen == expected


def test_initial_conditions_follow_section_6_5_uniform_bounds():
    params = AreostationaryParams()
    rng = np.random.default_rng(0)
    draws = np.stack([sample_initial_conditions(params, rng)[0] for _ in range(200)])
    centre = np.array([20_428.0e3, 0.0, 7.0879e-5, 0.0])
    half = np.array([0.1e3, 1e-8, 0.0100e-5, 5e-3])
    scaled = (draws - centre) / half
    assert np.all(np.abs(scaled) <= 1.0)
    assert np.all(scaled.min(axis=(0, 1)) < -0.99) and np.all(scaled.max(axis=(0, 1)) > 0.99)
    _, phases = sample_initial_conditions(params, rng)
    assert np.all((phases >= 0) & (phases < 2 * np.pi))
    fixed = AreostationaryParams(theta0_phobos_rad=0.5, theta0_deimos_rad=1.5)
    assert sample_initial_conditions(fixed, rng)[1].tolist() == [0.5, 1.5]


def test_invalid_actions_raise_and_out_of_bounds_are_clipped_and_counted():
    env = _short_env(n_satellites=3)
    env.reset(seed=0)
    actions = _zero_actions(env)
    actions["satellite_1"] = np.array([0.0, np.nan], dtype=np.float32)
    with pytest.raises(ValueError, match=r"areostationary_phasing_v0.*satellite_1.*tangential"):
        env.step(actions)
    with pytest.raises(ValueError, match="missing"):
        env.step({"satellite_0": np.zeros(2)})
    actions["satellite_1"] = np.array([3.0, -0.5])
    _, _, _, _, infos = env.step(actions)
    assert infos["satellite_1"]["action_clipped"] and infos["satellite_1"]["n_actions_clipped"] == 1
    assert not infos["satellite_0"]["action_clipped"]
    np.testing.assert_allclose(infos["satellite_1"]["thrust_N"], [0.1, -0.05])


def test_episode_end_truncates_all_agents_and_reports_metrics():
    env = _short_env(n_satellites=4, episode_sols=0.02)
    env.reset(seed=1)
    steps = 0
    while env.agents:
        _, _, terms, truncs, infos = env.step(
            {a: np.array([0.5, -1.0], dtype=np.float32) for a in env.agents})
        steps += 1
        assert not any(terms.values())
    assert steps == env.params.n_steps == math.ceil(0.02 * SOL_S / 600.0)
    assert not infos["satellite_0"]["satellite_lost"]
    assert all(truncs.values()) and env.agents == []
    info = infos["satellite_2"]
    np.testing.assert_allclose(info["max_thrust_N"], [0.05, 0.1])
    assert info["delta_v_m_s"] == pytest.approx(0.15 * steps * 600.0 / 100.0)
    assert info["time_to_tolerance_sols"] is None and info["is_success"] is False
    assert info["final_spacing_err_deg_max"] == pytest.approx(90.0, abs=0.25)  # 89.93 measured
    with pytest.raises(RuntimeError):
        env.step({})


def test_success_metrics_at_equal_spacing_and_reward_formula():
    n = 5
    env = _short_env(n_satellites=n, moons=False, episode_sols=0.05)
    theta = -np.arange(n) * 2 * np.pi / n
    env.reset(seed=0, options={"states": areostationary_state(theta)})
    while env.agents:
        _, rewards, _, _, infos = env.step(_zero_actions(env))
    assert infos["satellite_0"]["is_success"] is True
    assert infos["satellite_0"]["time_to_tolerance_sols"] == 0.0
    assert max(abs(r) for r in rewards.values()) < 1e-9
    params = env.params
    err = np.array([0.1, -0.2, 0.0, 0.3])
    thrust = np.array([[0.1, 0.0]] * n)
    reward = step_rewards(params, err, thrust)
    dv_cost = 0.01 * 0.1 * 600.0 / 100.0
    assert reward[0] == pytest.approx(-0.1 * 600 / SOL_S - dv_cost)
    assert reward[1] == pytest.approx(-0.15 * 600 / SOL_S - dv_cost)
    assert reward[4] == pytest.approx(-0.3 * 600 / SOL_S - dv_cost)


def test_a_satellite_leaving_the_radius_band_terminates_all_with_the_remaining_cost():
    n = 4
    env = _short_env(n_satellites=n, moons=False, episode_sols=1.0, radius_band_m=50.0e3)
    theta = -np.arange(n) * 2 * np.pi / n
    states = areostationary_state(theta)
    states[2, 0] += 49.99e3  # just inside the band, climbing out by full radial thrust
    states[2, 1] = 2.0
    env.reset(seed=0, options={"states": states})
    steps, lost_at = 0, None
    while env.agents:
        actions = _zero_actions(env)
        actions["satellite_2"] = np.array([1.0, 0.0], dtype=np.float32)
        _, rewards, terms, truncs, infos = env.step(actions)
        steps += 1
        if any(terms.values()):
            lost_at = steps
    assert lost_at == steps < env.params.n_steps and env.agents == []
    assert all(terms.values()) and not any(truncs.values())
    assert all(info["satellite_lost"] and info["is_success"] is False for info in infos.values())
    # the cost of the remaining time at (at least) 2 pi rad per sol, plus the last step's own
    remaining_sols = (env.params.n_steps - steps) * 600.0 / SOL_S
    assert rewards["satellite_0"] <= -2 * math.pi * remaining_sols
    assert rewards["satellite_0"] == pytest.approx(-2 * math.pi * remaining_sols, rel=1e-3)


def test_moon_force_at_deimos_conjunction_matches_point_mass_value():
    params = AreostationaryParams(n_satellites=2)
    # satellite 0 in conjunction with Deimos and Phobos opposite; satellite 1 at 90 deg
    states = areostationary_state(np.array([0.0, np.pi / 2]))
    force = moon_specific_force(params, states, 0.0, np.array([np.pi, 0.0]))
    deimos = MU_DEIMOS_M3_S2 / (R_DEIMOS_ORBIT_M - R_AREOSTATIONARY_M) ** 2
    phobos = MU_PHOBOS_M3_S2 / (R_PHOBOS_ORBIT_M + R_AREOSTATIONARY_M) ** 2
    assert force[0, 0] == pytest.approx(deimos - phobos, rel=1e-12)
    assert abs(force[0, 1]) < 1e-20
    assert np.linalg.norm(force[1]) < deimos


@pytest.mark.parametrize("moons", [False, True])
def test_rk4_control_step_matches_solve_ivp_over_one_sol(moons):
    """RK4 at h = 600 s with held thrust: < 1 m and < 1e-7 rad after one sol."""
    params = AreostationaryParams(n_satellites=2, moons=moons, moon_force_per_stage=True)
    x0 = np.array([[20_428.0e3, 0.5, 7.0879e-5, 0.1], [20_438.0e3, -0.2, 7.0890e-5, -0.5]])
    thrust = np.array([[0.05, -0.03], [-0.1, 0.1]])
    phases = np.array([0.3, 0.2])
    x = x0
    n_steps = round(SOL_S / 600.0)
    for k in range(n_steps):
        x = propagate_step(params, x, thrust, k * 600.0, phases)

    def rhs(y, time_s):
        states = y.reshape(2, 4)
        accel = moon_specific_force(params, states, time_s[0], phases) if moons else None
        return planar_rhs(states, thrust, mass_kg=100.0, accel_pert=accel).ravel()

    # the time enters the moon force, so it is passed as the "input" of propagate
    sol = propagate(rhs, x0.ravel(), (0.0, n_steps * 600.0), lambda t: np.array([t]),
                    rtol=1e-12, atol=1e-12)
    reference = sol.y[:, -1].reshape(2, 4)
    assert np.abs(x[:, 0] - reference[:, 0]).max() < 1.0
    assert np.abs(x[:, 3] - reference[:, 3]).max() < 1e-7


def test_held_moon_force_is_close_to_per_stage_evaluation():
    base = dict(n_satellites=3, theta0_phobos_rad=1.0, theta0_deimos_rad=0.05)
    held = AreostationaryParams(**base)
    staged = AreostationaryParams(**base, moon_force_per_stage=True)
    free = AreostationaryParams(**base, moons=False)
    x0 = areostationary_state(np.array([0.0, -0.6, -1.2]))
    phases = np.array([1.0, 0.05])
    x_held, x_staged, x_free = x0, x0, x0
    zero = np.zeros((3, 2))
    for k in range(2 * 148):
        t = k * 600.0
        x_held = propagate_step(held, x_held, zero, t, phases)
        x_staged = propagate_step(staged, x_staged, zero, t, phases)
        x_free = propagate_step(free, x_free, zero, t, phases)
    moon_effect = np.abs(x_staged[:, 0] - x_free[:, 0]).max()
    assert moon_effect > 1.0  # the moons move the satellites by metres in two sols
    assert np.abs(x_held[:, 0] - x_staged[:, 0]).max() < 0.05 * moon_effect


def test_render_rgb_array_draws_a_polar_view():
    env = _short_env(render_mode="rgb_array", n_satellites=3)
    env.reset(seed=0)
    image = env.render()
    assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
    red = (image[..., 0] > 150) & (image[..., 1] < 80) & (image[..., 2] < 80)
    assert red.sum() > 100  # Mars
    assert areostationary_phasing_v0.parallel_env().render() is None


def test_invalid_params_raise_naming_the_field():
    with pytest.raises(ValueError, match="n_satellites"):
        AreostationaryParams(n_satellites=1)
    with pytest.raises(ValueError, match="control_step_s"):
        AreostationaryParams(control_step_s=0.0)
    with pytest.raises(ValueError, match="render_mode"):
        areostationary_phasing_v0.parallel_env(render_mode="human")


def _reference_propagate_step(params, states, thrust, t_s, phases):
    """The step on the batched reference kernels: planar_rhs + moon_perturbation_accel."""
    h = params.control_step_s / params.n_substeps

    def force(x, t):
        if not params.moons:
            return None
        return moon_perturbation_accel(x[:, 0], x[:, 3], t, theta0_phobos_rad=phases[0],
                                       theta0_deimos_rad=phases[1], mu=params.mu_m3_s2)

    held = force(states, t_s)

    def rhs(x, t):
        tau = thrust(x, t) if callable(thrust) else thrust
        pert = force(x, t) if params.moon_force_per_stage else held
        return planar_rhs(x, tau, mass_kg=params.mass_kg, mu=params.mu_m3_s2, accel_pert=pert)

    x, t = states, t_s
    for _ in range(params.n_substeps):
        k1 = rhs(x, t)
        k2 = rhs(x + (0.5 * h) * k1, t + 0.5 * h)
        k3 = rhs(x + (0.5 * h) * k2, t + 0.5 * h)
        k4 = rhs(x + h * k3, t + h)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        t = t + h
    return x


@pytest.mark.parametrize("options", [
    {}, {"moons": False}, {"moon_force_per_stage": True}, {"n_substeps": 3},
    {"n_satellites": 2, "moon_force_per_stage": True, "n_substeps": 2},
    {"n_satellites": 30},  # above SCALAR_MAX_SATELLITES: the numpy column path
])
@pytest.mark.parametrize("law", [False, True])
def test_fused_step_equals_reference_kernels_over_a_sol(options, law):
    """The fused plant (planar_chain: float loop for short chains with held thrust and moon
    force, numpy columns otherwise) reproduces the batched kernels to round-off, with the
    thrust held or evaluated per stage, over 144 steps of 600 s."""
    params = AreostationaryParams(**options)
    rng = np.random.default_rng(11)
    states, phases = sample_initial_conditions(params, rng)
    n = params.n_satellites
    gain = rng.uniform(-1.0, 1.0, (n, 4)) * np.array([1e-5, 1e-2, 1e2, 1e-2])

    def feedback(x, t):  # a smooth state- and time-dependent thrust [N]
        return np.tanh((x - states) * gain)[:, :2] * 0.1 * math.cos(t / 5e4)

    x_fused = x_ref = states
    for k in range(144):
        t = k * 600.0
        thrust = feedback if law else feedback(x_ref, t)
        x_fused = propagate_step(params, x_fused, thrust, t, phases)
        x_ref = _reference_propagate_step(params, x_ref, thrust, t, phases)
        assert x_fused.shape == (n, 4) and x_fused.flags.c_contiguous
    scale = np.array([R_AREOSTATIONARY_M, 1.0, 1e-4, 1.0])
    assert np.abs((x_fused - x_ref) / scale).max() < 1e-12


def test_fused_moon_specific_force_equals_batched_kernel():
    params = AreostationaryParams()
    states, phases = sample_initial_conditions(params, np.random.default_rng(5))
    states[:, 3] = np.random.default_rng(6).uniform(0, 2 * np.pi, 10)
    reference = moon_perturbation_accel(states[:, 0], states[:, 3], 4321.0,
                                        theta0_phobos_rad=phases[0],
                                        theta0_deimos_rad=phases[1])
    force = moon_specific_force(params, states, 4321.0, phases)
    assert np.abs(force - reference).max() <= 1e-13 * np.abs(reference).max()


def test_env_rollout_equals_reference_plant_and_bookkeeping():
    """The env's states, observations and rewards follow the reference plant to round-off,
    and its delta-v and peak-thrust metrics the per-step definitions."""
    env = _short_env(n_satellites=6, episode_sols=0.2)
    obs, _ = env.reset(seed=3)
    params = env.params
    x_ref, phases = env.unwrapped._states.copy(), env.unwrapped._moon_phases
    rng = np.random.default_rng(9)
    delta_v, peak = np.zeros(6), np.zeros((6, 2))
    for k in range(env.params.n_steps):
        actions = {a: rng.uniform(-1.3, 1.3, 2).astype(np.float32) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        thrust = np.clip(np.array([actions[a] for a in env.possible_agents], dtype=np.float64),
                         -1.0, 1.0) * params.thrust_max_N
        x_ref = _reference_propagate_step(params, x_ref, thrust, k * 600.0, phases)
        delta_v += np.abs(thrust).sum(axis=1) * 600.0 / params.mass_kg
        peak = np.maximum(peak, np.abs(thrust))
        t = (k + 1) * 600.0
        expected_obs = local_observations(params, x_ref, t).astype(np.float32)
        err = spacing_errors(params, x_ref)
        np.testing.assert_allclose(np.stack(list(obs.values())), expected_obs, rtol=1e-6,
                                   atol=1e-6)
        np.testing.assert_allclose(list(rewards.values()), step_rewards(params, err, thrust),
                                   rtol=1e-9)
        for i, a in enumerate(env.possible_agents):
            np.testing.assert_array_equal(infos[a]["thrust_N"], thrust[i])
            assert infos[a]["action_clipped"] == bool(np.any(np.abs(actions[a]) > 1.0))
    np.testing.assert_allclose(env.unwrapped._states, x_ref, rtol=1e-13)
    for i, a in enumerate(env.possible_agents):
        assert infos[a]["delta_v_m_s"] == pytest.approx(delta_v[i], rel=1e-12)
        np.testing.assert_array_equal(infos[a]["max_thrust_N"], peak[i])


def test_observations_given_spacing_errors_and_fresh_per_agent_arrays():
    params = AreostationaryParams(n_satellites=5)
    states, _ = sample_initial_conditions(params, np.random.default_rng(2))
    err = spacing_errors(params, states)
    np.testing.assert_array_equal(local_observations(params, states, 60.0, spacing_err_rad=err),
                                  local_observations(params, states, 60.0))
    env = _short_env(n_satellites=4)
    obs, _ = env.reset(seed=0)
    obs[env.agents[0]][:] = 99.0  # a caller writing into one agent's array touches no other
    assert all(np.all(obs[a] != 99.0) for a in env.agents[1:])
    assert np.all(env.reset(seed=0)[0][env.agents[0]] != 99.0)

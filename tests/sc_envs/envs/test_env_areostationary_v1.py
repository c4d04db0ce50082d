"""areostationary_phasing_v1: the gated reward against hand-computed values (the spacing score
is zero outside the radius/eccentricity gate), the dead-zone cubic thrust map (zero action,
zero thrust; its inverse), the eccentricity against a Kepler orbit, the observation and
state entries it adds, and v0 left as it was."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import sc_envs
from sc_envs import areostationary_phasing_v0, areostationary_phasing_v1
from sc_envs.constants import SOL_S
from sc_envs.envs.areostationary_phasing.core import (
    OBS_DIM,
    OBS_ECCENTRICITY,
    OBS_IN_GATE,
    AreostationaryParams,
    spacing_errors,
    state_dim,
)
from sc_envs.envs.areostationary_phasing.gated import (
    V1_OPTIONS,
    action_from_thrust,
    eccentricities,
    gated_lost_cost,
    gated_step_rewards,
    in_gate,
    thrust_from_action,
)

V1 = AreostationaryParams(n_satellites=3, **V1_OPTIONS)


def _circular(params: AreostationaryParams, dr_m=(0.0, 0.0, 0.0), theta=(0.0, 2.0, 4.0)):
    """States on circular orbits of radius r_d + dr (e = 0) at the given angles."""
    states = np.zeros((len(dr_m), 4))
    states[:, 0] = params.radius_desired_m + np.asarray(dr_m)
    states[:, 2] = np.sqrt(params.mu_m3_s2 / states[:, 0] ** 3)
    states[:, 3] = theta
    return states


def test_v1_is_registered_and_passes_the_parallel_api_test():
    assert sc_envs.ENVS["areostationary_phasing_v1"].multi_agent
    parallel_api_test(areostationary_phasing_v1.parallel_env(n_satellites=3, episode_sols=0.5),
                      num_cycles=100)


def test_v0_keeps_its_spaces_and_options():
    env0 = areostationary_phasing_v0.parallel_env(n_satellites=3)
    assert env0.observation_space("satellite_0").shape == (OBS_DIM,)
    assert env0.state_space.shape == (state_dim(env0.params),) == (5 * 3 + 2 + 5,)
    assert env0.params.thrust_dead_zone == 0.0 and not env0.params.gated_reward
    env1 = areostationary_phasing_v1.parallel_env(n_satellites=3)
    assert env1.observation_space("satellite_0").shape == (OBS_DIM + 2,)
    assert env1.state_space.shape == (5 * 3 + 2 + 5 + 3,)
    assert env1.metadata["name"] == "areostationary_phasing_v1"


def test_thrust_map_dead_zone_cube_and_inverse():
    tau = V1.thrust_max_N
    action = np.array([0.0, 0.05, -0.1, 0.55, -1.0, 1.0])
    expected = np.array([0.0, 0.0, 0.0, 0.125 * tau, -tau, tau])  # ((0.55 - 0.1)/0.9)^3 = 1/8
    np.testing.assert_allclose(thrust_from_action(V1, action), expected, rtol=1e-12, atol=0)
    thrust = np.array([0.0, 1e-6, -0.0125, 0.05, 0.2, -0.3])
    back = thrust_from_action(V1, action_from_thrust(V1, thrust))
    np.testing.assert_allclose(back, np.clip(thrust, -tau, tau), rtol=1e-12, atol=1e-18)
    assert action_from_thrust(V1, np.array([1e-6]))[0] == pytest.approx(0.1 + 0.9 * 1e-5 ** (1 / 3))
    v0 = AreostationaryParams(n_satellites=3)
    np.testing.assert_array_equal(thrust_from_action(v0, action), action * v0.thrust_max_N)
    np.testing.assert_array_equal(action_from_thrust(v0, thrust), np.clip(thrust / tau, -1, 1))


@pytest.mark.parametrize("action", [0.0, 0.09, -0.0999])
def test_zero_and_dead_zone_actions_apply_zero_thrust(action):
    env = areostationary_phasing_v1.parallel_env(n_satellites=3, episode_sols=0.5)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({a: np.full(2, action, np.float32) for a in env.agents})
    for agent in env.possible_agents:
        np.testing.assert_array_equal(infos[agent]["thrust_N"], [0.0, 0.0])


def test_eccentricity_of_a_kepler_orbit():
    e, semi_latus = 0.02, V1.radius_desired_m
    f = np.array([0.0, 1.0, 2.5])  # true anomalies
    mu = V1.mu_m3_s2
    radius = semi_latus / (1.0 + e * np.cos(f))
    states = np.zeros((3, 4))
    states[:, 0] = radius
    states[:, 1] = math.sqrt(mu / semi_latus) * e * np.sin(f)  # radial speed
    states[:, 2] = math.sqrt(mu * semi_latus) / radius**2  # ω = h / r^2
    np.testing.assert_allclose(eccentricities(V1, states), e, rtol=1e-9)
    np.testing.assert_allclose(eccentricities(V1, _circular(V1)), 0.0, atol=1e-12)


def test_gated_reward_against_hand_computed_values():
    # satellite 0 inside the gate (10 km high, circular), 1 outside it (60 km > 50 km),
    # 2 inside; link angles 2 rad each, θ_d = 2π/3
    states = _circular(V1, dr_m=(10e3, 60e3, 0.0), theta=(4.0, 2.0, 0.0))
    err = spacing_errors(V1, states)
    np.testing.assert_allclose(err, 2.0 - 2.0 * math.pi / 3.0)
    assert in_gate(V1, states).tolist() == [True, False, True]
    thrust = np.array([[0.01, -0.02], [0.0, 0.0], [0.0, 0.05]])
    rewards = gated_step_rewards(V1, states, err, thrust)
    h_sol = V1.control_step_s / SOL_S
    score = 1.0 - abs(2.0 - 2.0 * math.pi / 3.0) / (2.0 * math.pi / 3.0)
    dv = lambda t: (abs(t[0]) + abs(t[1])) * 600.0 / 100.0  # noqa: E731  Δv [m/s]
    expected = [
        h_sol * (score - 0.1 * (10.0 / 50.0)) - 0.01 * dv(thrust[0]),
        h_sol * (0.0 - 0.1 * (60.0 / 50.0)) - 0.01 * dv(thrust[1]),  # no spacing score outside
        h_sol * (score - 0.0) - 0.01 * dv(thrust[2]),
    ]
    np.testing.assert_allclose(rewards, expected, rtol=1e-9, atol=1e-15)


def test_spacing_score_is_zero_outside_the_gate_whatever_the_spacing():
    perfect = _circular(V1, theta=(4.0 * math.pi / 3.0, 2.0 * math.pi / 3.0, 0.0))
    err = spacing_errors(V1, perfect)
    np.testing.assert_allclose(err, 0.0, atol=1e-12)
    zero = np.zeros((3, 2))
    h_sol = V1.control_step_s / SOL_S
    np.testing.assert_allclose(gated_step_rewards(V1, perfect, err, zero), h_sol, rtol=1e-12)
    eccentric = perfect.copy()
    eccentric[1, 2] *= 1.01  # ω 1 % fast at r_d: e = 1.01^2 - 1 > 0.01, outside the gate
    ecc = eccentricities(V1, eccentric)[1]
    assert ecc == pytest.approx(1.01**2 - 1.0, rel=1e-9) and ecc > V1.gate_eccentricity
    rewards = gated_step_rewards(V1, eccentric, err, zero)
    assert rewards[1] == pytest.approx(-h_sol * 0.1 * ecc / 0.01, rel=1e-9)
    assert rewards[0] == rewards[2] == pytest.approx(h_sol)


def test_lost_satellite_costs_the_largest_orbit_rate_for_the_rest_of_the_episode():
    params = AreostationaryParams(n_satellites=3, episode_sols=10.0, **V1_OPTIONS)
    t_s = 4.0 * SOL_S
    remaining = (params.episode_duration_s - t_s) / SOL_S
    np.testing.assert_allclose(gated_lost_cost(params, t_s), -0.1 * 80.0 * remaining)


def test_observation_and_state_carry_eccentricity_and_gate():
    env = areostationary_phasing_v1.parallel_env(n_satellites=3, episode_sols=0.5)
    states = _circular(env.params, dr_m=(10e3, 60e3, 0.0))
    states[2, 2] *= 1.001  # e = 2.0e-3
    observations, _ = env.reset(seed=0, options={"states": states})
    ecc = eccentricities(env.params, states)
    for i, agent in enumerate(env.possible_agents):
        assert observations[agent][OBS_ECCENTRICITY] == pytest.approx(ecc[i] / 0.01, rel=1e-6)
        assert observations[agent][OBS_IN_GATE] == (0.0 if i == 1 else 1.0)
        assert env.observation_space(agent).contains(observations[agent])
    np.testing.assert_allclose(env.state()[-3:], ecc / 0.01, rtol=1e-6, atol=1e-9)
    _, _, _, _, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    assert [infos[a]["in_gate"] for a in env.possible_agents] == [True, False, True]


@pytest.mark.parametrize(("name", "value"), [("thrust_dead_zone", 1.0),
                                             ("thrust_exponent", 0.5),
                                             ("gate_radius_m", 0.0),
                                             ("gated_reward", 1)])
def test_bad_v1_options_name_the_field(name, value):
    with pytest.raises(ValueError, match=name):
        areostationary_phasing_v1.parallel_env(**{name: value})

"""Training-only reward shaping: potential-based identities, unchanged dynamics, and the
``env_wrapper`` hyperparameter key (training envs wrapped, eval env not)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sc_envs  # noqa: F401  (registers the ids)
from baselines.policies import make_policy
from training.envs import make_monitored_vec_env
from training.hyperparameters import HyperparamsError, parse_env_wrappers, resolve_hyperparams
from training.wrappers import (
    SLEW_MODEL_A_S_PER_SQRT_RAD,
    PointingErrorShaping,
    SlewTimeToGoShaping,
    slew_time_to_go_s,
)

A = SLEW_MODEL_A_S_PER_SQRT_RAD


ALPHA = 4.0 / A**2  # [rad/s^2]


def _about_x(theta, rate_x, rate_y=0.0):
    return [math.sin(theta / 2), 0.0, 0.0], math.cos(theta / 2), [rate_x, rate_y, 0.0]


@pytest.mark.parametrize("theta, rate_x, rate_y, expected", [
    (0.0, 0.0, 0.0, 0.0),
    (1.0, 0.0, 0.0, A),                                   # Table 3.4 model from rest
    (0.25, 0.0, 0.0, 0.5 * A),
    (0.3, -math.sqrt(2 * ALPHA * 0.3), 0.0, math.sqrt(2 * ALPHA * 0.3) / ALPHA),  # just brake
    (0.0, 0.0, 0.01, 0.01 / ALPHA),                      # null a rate across the axis
    (0.5, 0.02, 0.0, (0.02 + 2 * math.sqrt(ALPHA * 0.5 + 0.0002)) / ALPHA),  # moving away
])
def test_time_to_go_closed_form_cases(theta, rate_x, rate_y, expected):
    assert slew_time_to_go_s(*_about_x(theta, rate_x, rate_y)) == pytest.approx(
        expected, rel=1e-9, abs=1e-12)


def test_time_to_go_falls_at_one_second_per_second_along_the_optimal_manoeuvre():
    theta0, t_total = 1.2, A * math.sqrt(1.2)  # bang-bang from rest: switch at t_total / 2
    for t in np.linspace(0.0, t_total, 23)[:-1]:
        if t <= t_total / 2:
            theta, rate = theta0 - 0.5 * ALPHA * t * t, -ALPHA * t
        else:
            tau = t_total - t
            theta, rate = 0.5 * ALPHA * tau * tau, -ALPHA * tau
        # On the switching curve the square root amplifies rounding to ~1e-8 s.
        assert slew_time_to_go_s(*_about_x(theta, rate)) == pytest.approx(t_total - t,
                                                                            rel=1e-7, abs=1e-7)


def _rollout(env, policy=None, seed=3, steps=240):
    observation, info = env.reset(seed=seed)
    if policy is not None:
        policy.reset(env=env.unwrapped, seed=seed)
    observations, rewards, infos = [observation], [], [info]
    for _ in range(steps):
        action = (np.zeros(env.action_space.shape, np.float32) if policy is None
                  else policy.predict(observation, deterministic=True)[0])
        observation, reward, terminated, truncated, info = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), infos, terminated


RATE_BOUND = (0.256, 0.256, 0.104 / 0.75)  # Slew-v0's rate scales [rad/s]


def _potential(observation):
    rate = [float(observation[4 + i]) * RATE_BOUND[i] for i in range(3)]
    return -slew_time_to_go_s(observation[:3], observation[3], rate)


def test_undiscounted_shaping_telescopes_on_a_truncated_episode():
    kwargs = {"target_axis": (0.0, 0.0, 1.0), "target_angle_deg": 40.0}
    raw = _rollout(gym.make("sc_envs/Slew-v0", **kwargs))
    shaped = _rollout(SlewTimeToGoShaping(gym.make("sc_envs/Slew-v0", **kwargs), gamma=1.0))
    np.testing.assert_array_equal(shaped[0], raw[0])  # observations untouched
    assert not shaped[3] and len(shaped[1]) == 240
    phi_0, phi_T = _potential(raw[0][0]), _potential(raw[0][-1])
    assert phi_0 == pytest.approx(-A * math.sqrt(math.radians(40.0)), rel=1e-6)
    assert shaped[1].sum() == pytest.approx(raw[1].sum() + phi_T - phi_0, rel=1e-12)


def test_undiscounted_shaped_return_of_a_success_is_return_minus_initial_potential():
    kwargs = {"target_axis": (1.0, 0.0, 0.0), "target_angle_deg": 30.0}
    raw = _rollout(gym.make("sc_envs/Slew-v0", **kwargs),
                   make_policy("eigenaxis-pd", "sc_envs/Slew-v0"))
    shaped = _rollout(SlewTimeToGoShaping(gym.make("sc_envs/Slew-v0", **kwargs), gamma=1.0),
                      make_policy("eigenaxis-pd", "sc_envs/Slew-v0"))
    assert raw[3] and shaped[3], "eigenaxis-pd reaches the goal"
    assert shaped[1].sum() == pytest.approx(raw[1].sum() - _potential(raw[0][0]), rel=1e-12)


def test_discounted_shaping_pays_gamma_phi_next_minus_phi():
    kwargs = {"target_axis": (0.0, 1.0, 0.0), "target_angle_deg": 90.0}
    raw = _rollout(gym.make("sc_envs/Slew-v0", **kwargs), steps=5)
    shaped = _rollout(SlewTimeToGoShaping(gym.make("sc_envs/Slew-v0", **kwargs), gamma=0.9),
                      steps=5)
    phi = [_potential(observation) for observation in raw[0]]
    expected = raw[1] + 0.9 * np.array(phi[1:]) - np.array(phi[:-1])
    np.testing.assert_allclose(shaped[1], expected, rtol=1e-12)


@pytest.mark.parametrize("kwargs, match", [({"gamma": 0.0}, "gamma"), ({"gamma": 1.5}, "gamma"),
                                           ({"a_s_per_sqrt_rad": -1.0}, "a_s_per_sqrt_rad")])
def test_wrapper_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SlewTimeToGoShaping(gym.make("sc_envs/Slew-v0"), **kwargs)


def test_env_wrapper_entry_forms_and_gamma_default():
    name = "training.wrappers.SlewTimeToGoShaping"
    assert parse_env_wrappers(None) == ()
    assert parse_env_wrappers(name, 0.97) == ((SlewTimeToGoShaping, {"gamma": 0.97}),)
    assert parse_env_wrappers([{name: {"gamma": 1.0}}], 0.97) == (
        (SlewTimeToGoShaping, {"gamma": 1.0}),)
    hp = resolve_hyperparams({"gamma": 0.95, "env_wrapper": name}, "ppo")
    assert hp.env_wrappers == ((SlewTimeToGoShaping, {"gamma": 0.95}),)
    assert "env_wrapper" not in hp.algo_kwargs


@pytest.mark.parametrize("value, match", [
    ("SlewTimeToGoShaping", "module.Class"),
    ("training.wrappers.NoSuchWrapper", "cannot be imported"),
    ("training.wrappers.slew_time_to_go_s", "not a gymnasium.Wrapper"),
    ({"training.wrappers.SlewTimeToGoShaping": {"gama": 0.9}}, "no argument 'gama'"),
    ([1], "dotted class name"),
])
def test_bad_env_wrapper_entries_name_the_problem(value, match):
    with pytest.raises(HyperparamsError, match=match):
        parse_env_wrappers(value)


def test_wrapped_training_env_shapes_while_monitor_logs_the_env_return():
    wrappers = parse_env_wrappers("training.wrappers.SlewTimeToGoShaping", 1.0)
    kwargs = {"target_axis": [0.0, 0.0, 1.0], "target_angle_deg": 20.0}
    venv = make_monitored_vec_env("sc_envs/Slew-v0", 1, 5, kwargs, multi_agent=False,
                                  wrappers=wrappers)
    phi_0 = _potential(venv.reset()[0])
    shaped_total = 0.0
    for _ in range(240):
        _, reward, done, infos = venv.step(np.full((1, 4), 0.05, np.float32))
        shaped_total += float(reward[0])
        if done[0]:
            break
    episode = infos[0]["episode"]
    assert episode["l"] == 240 and episode["r"] < -120.0  # the env's own return
    phi_T = _potential(infos[0]["terminal_observation"])
    assert abs(phi_T - phi_0) > 1.0
    assert shaped_total == pytest.approx(episode["r"] + phi_T - phi_0, rel=1e-6)
    with pytest.raises(ValueError, match="multi-agent"):
        make_monitored_vec_env("areostationary_phasing_v0", 1, 0, {}, multi_agent=True,
                               wrappers=wrappers)


def test_pointing_shaping_telescopes_with_the_upcoming_target_error():
    raw = _rollout(gym.make("sc_envs/MultiTargetPointing-v0"), steps=600)
    shaped = _rollout(PointingErrorShaping(gym.make("sc_envs/MultiTargetPointing-v0"),
                                           gamma=1.0, weight=2.0), steps=600)
    np.testing.assert_array_equal(shaped[0], raw[0])

    def phi(info):
        return -2.0 * 2.0 * math.sin(math.radians(info["pointing_error_deg"]) / 4.0)

    assert abs(phi(raw[2][-1]) - phi(raw[2][0])) > 0.1  # the targets move past a still body
    assert shaped[1].sum() == pytest.approx(raw[1].sum() + phi(raw[2][-1]) - phi(raw[2][0]),
                                            rel=1e-12)
    with pytest.raises(ValueError, match="weight"):
        PointingErrorShaping(gym.make("sc_envs/MultiTargetPointing-v0"), weight=0.0)

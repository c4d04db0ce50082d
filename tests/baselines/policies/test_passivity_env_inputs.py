"""Boundary validation of the Ch. 6 PettingZoo env ``areostationary_phasing_v0``: constructor
options, reset options and actions give either finite observations, state and rewards, or a
``ValueError`` naming what was wrong (never ZeroDivisionError, FloatingPointError or
AttributeError). Property-based (hypothesis) plus the cases the robustness issue lists."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sc_envs import areostationary_phasing_v0
from sc_envs.dynamics.planar import areostationary_state
from sc_envs.spacecraft import AreostationarySmallsat

SETTINGS = settings(max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
JUNK = st.one_of(st.none(), st.text(max_size=3), st.booleans(), st.just([1.0, 2.0]),
                 st.just(1j), ANY_FLOAT)


def _number(low, high):
    """Mostly in [low, high], sometimes anything (negative, zero, NaN, inf, junk types)."""
    return st.one_of(st.floats(low, high), st.floats(low, high), JUNK)


OPTION_STRATEGIES = {
    "n_satellites": st.one_of(st.integers(2, 12), st.integers(-3, 1), JUNK),
    "control_step_s": _number(1.0, 5000.0),
    "n_substeps": st.one_of(st.integers(1, 3), st.integers(-1, 0), JUNK),
    "episode_sols": _number(1e-3, 400.0),
    "moons": st.one_of(st.booleans(), JUNK),
    "moon_force_per_stage": st.one_of(st.booleans(), JUNK),
    "theta0_phobos_rad": st.one_of(st.none(), _number(-10.0, 10.0)),
    "theta0_deimos_rad": st.one_of(st.none(), _number(-10.0, 10.0)),
    "r0_mean_m": _number(1.5e7, 2.6e7),
    "r0_halfwidth_m": _number(0.0, 3e6),
    "v0_mean_m_s": _number(-2e4, 2e4),
    "omega0_mean_rad_s": _number(-2e-3, 2e-3),
    "theta0_halfwidth_rad": _number(0.0, 10.0),
    "radius_band_m": _number(1e3, 3e7),
    "delta_v_weight_per_m_s": _number(0.0, 1e7),
    "state_bound": _number(1e-3, 1e40),
    "rate_scale_rad_s": _number(1e-12, 1.0),
    "mu_m3_s2": _number(1e10, 1e17),
    "radius_desired_m": _number(1e6, 1e8),
    "vehicle": st.one_of(
        st.builds(AreostationarySmallsat, mass_kg=st.floats(1e-3, 1e4),
                  thrust_max_per_axis_N=st.floats(1e-6, 1e3)),
        JUNK),
    "no_such_option": st.integers(0, 3),
}


@st.composite
def constructor_options(draw):
    names = draw(st.lists(st.sampled_from(sorted(OPTION_STRATEGIES)), max_size=4, unique=True))
    options = {name: draw(OPTION_STRATEGIES[name]) for name in names}
    options.setdefault("episode_sols", 0.05)
    options.setdefault("n_satellites", 4)
    return options


def _assert_finite_rollout(env, rng, n_steps=3, actions_scale=1.5):
    obs, _ = env.reset(seed=int(rng.integers(0, 2**31)))
    _assert_finite(env, obs)
    for _ in range(n_steps):
        if not env.agents:
            break
        actions = {a: rng.uniform(-actions_scale, actions_scale, 2) for a in env.agents}
        obs, rewards, *_ = env.step(actions)
        _assert_finite(env, obs)
        assert all(math.isfinite(r) for r in rewards.values())


def _assert_finite(env, obs):
    for agent, value in obs.items():
        assert value.dtype == np.float32 and np.isfinite(value).all(), agent
        assert env.observation_space(agent).contains(value)
    state = env.state()
    assert np.isfinite(state).all() and env.state_space.contains(state)


@SETTINGS
@given(options=constructor_options(), seed=st.integers(0, 2**16))
def test_constructor_options_give_finite_rollouts_or_a_named_value_error(options, seed):
    try:
        env = areostationary_phasing_v0.parallel_env(**options)
    except ValueError as exc:
        assert any(name in str(exc) for name in options), (options, str(exc))
        event("refused")
        return
    event("accepted")
    _assert_finite_rollout(env, np.random.default_rng(seed))


def _base_states(n):
    return areostationary_state(-np.arange(n) * 2 * np.pi / n)


VALID_STATES = st.builds(
    lambda scale, seed: _base_states(3) + scale
    * np.random.default_rng(seed).standard_normal((3, 4)) * [1e5, 10.0, 1e-6, 1.0],
    st.sampled_from([0.0, 1e-3, 1.0, 5.0]), st.integers(0, 99))
RESET_VALUES = st.one_of(
    VALID_STATES, VALID_STATES,
    st.builds(lambda a, b: np.array([a, b]), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    JUNK,
    st.builds(lambda scale, seed: _base_states(3) + scale
              * np.random.default_rng(seed).standard_normal((3, 4)) * [1e5, 10.0, 1e-4, 1.0],
              st.sampled_from([30.0, 1e6]), st.integers(0, 99)),
    st.lists(ANY_FLOAT, min_size=0, max_size=4),
    st.builds(np.array, st.lists(st.lists(ANY_FLOAT, min_size=4, max_size=4), min_size=3,
                                 max_size=3)),
    st.builds(lambda a, b: np.array([a, b]), st.floats(-1e7, 1e7), ANY_FLOAT),
)


@SETTINGS
@given(options=st.dictionaries(st.sampled_from(["states", "states", "moon_phases_rad",
                                                "moon_phases_rad", "bogus", "seed",
                                                "options"]), RESET_VALUES, max_size=2),
       seed=st.one_of(st.none(), st.integers(-2, 2**31), st.just(1.5), st.just("0")))
def test_reset_options_give_finite_rollouts_or_a_named_value_error(options, seed):
    env = areostationary_phasing_v0.parallel_env(n_satellites=3, episode_sols=0.05)
    try:
        obs, _ = env.reset(seed=seed, options=options)
    except ValueError as exc:
        assert any(f"'{name}'" in str(exc) for name in [*options, "seed"]) or \
            "seed" in str(exc), (options, seed, str(exc))
        event("refused")
        return
    event("accepted")
    assert "bogus" not in options
    _assert_finite(env, obs)
    rng = np.random.default_rng(0)
    for _ in range(3):
        if not env.agents:
            break
        obs, rewards, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
        _assert_finite(env, obs)
        assert all(math.isfinite(r) for r in rewards.values())


VALID_ACTION = st.one_of(
    st.builds(lambda a, b: np.array([a, b]), st.floats(-1e300, 1e300), st.floats(-2.0, 2.0)),
    st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2))
ACTION_VALUES = st.one_of(
    VALID_ACTION, VALID_ACTION, VALID_ACTION, VALID_ACTION,
    st.builds(lambda a, b: np.array([a, b]), ANY_FLOAT, ANY_FLOAT),
    st.builds(lambda a, b: np.array([a, b], dtype=np.float32), st.floats(-1e3, 1e3, width=32),
              st.floats(-1e3, 1e3, width=32)),
    st.lists(ANY_FLOAT, min_size=0, max_size=3),
    st.builds(np.zeros, st.sampled_from([(), (1,), (3,), (2, 1), (1, 2)])),
    JUNK,
)


@SETTINGS
@given(values=st.lists(ACTION_VALUES, min_size=3, max_size=3),
       container=st.sampled_from(["dict"] * 4 + ["dict-missing", "dict-extra", "list"]))
def test_actions_give_finite_steps_or_a_named_value_error(values, container):
    env = areostationary_phasing_v0.parallel_env(n_satellites=3, episode_sols=0.05)
    env.reset(seed=0)
    actions = dict(zip(env.agents, values))
    if container == "dict-missing":
        actions.pop(env.agents[0])
    elif container == "dict-extra":
        actions["satellite_99"] = np.zeros(2)
    elif container == "list":
        actions = list(actions.values())
    try:
        obs, rewards, *_ = env.step(actions)
    except ValueError as exc:
        text = str(exc)
        assert "satellite_" in text or "actions must be a dict" in text, text
        event("refused")
        return
    event("accepted")
    assert container == "dict"
    _assert_finite(env, obs)
    assert all(math.isfinite(r) for r in rewards.values())


@pytest.mark.parametrize("options, named", [
    ({"bogus": 1}, "bogus"),
    ({"states": np.zeros((3, 4))}, "options['states'][0, 0]"),
    ({"states": np.full((3, 4), np.nan)}, "options['states']"),
    ({"states": [[1.0, 2.0]]}, "options['states']"),
    ({"moon_phases_rad": [np.nan, 0.0]}, "options['moon_phases_rad']"),
    ({"moon_phases_rad": [1.0, 2.0, 3.0]}, "options['moon_phases_rad']"),
])
def test_listed_bad_reset_options_are_named(options, named):
    env = areostationary_phasing_v0.parallel_env(n_satellites=3, episode_sols=0.05)
    with pytest.raises(ValueError) as info:
        env.reset(seed=0, options=options)
    assert named in str(info.value)


def test_listed_bad_actions_and_options_are_named():
    env = areostationary_phasing_v0.parallel_env(n_satellites=3, episode_sols=0.05)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions must be a dict"):
        env.step([np.zeros(2)] * 3)
    with pytest.raises(ValueError, match=r"satellite_1 must have shape \(2,\)"):
        env.step({"satellite_0": np.zeros(2), "satellite_1": np.zeros(3),
                  "satellite_2": np.zeros(2)})
    with pytest.raises(ValueError, match="satellite_0 must be real numbers"):
        env.step({a: np.array([1j, 0.0]) for a in env.agents})
    # a list per agent is an array-like of two numbers: accepted
    _, rewards, *_ = env.step({a: [0.1, -0.2] for a in env.agents})
    assert all(math.isfinite(r) for r in rewards.values())
    with pytest.raises(ValueError, match="no_such"):
        areostationary_phasing_v0.parallel_env(no_such=1)
    with pytest.raises(ValueError, match="moons must be a bool"):
        areostationary_phasing_v0.parallel_env(moons="no")
    with pytest.raises(ValueError, match="control_step_s"):
        areostationary_phasing_v0.parallel_env(control_step_s=1e5)
    with pytest.raises(ValueError, match="radius_band_m"):
        areostationary_phasing_v0.parallel_env(radius_band_m=4e6)  # would reach Deimos

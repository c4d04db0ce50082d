"""Fixtures shared by the env tests: made envs closed after the test, seeded rollouts, the
API checkers.

- ``make_env(env_id, **kwargs)``: ``sc_envs.make``; every env made is closed at teardown
  (a rendering env holds a matplotlib figure).
- ``rollout(env, seed, n_steps=None)``: a Gymnasium env stepped with actions sampled from
  its action space seeded with ``seed`` after ``reset(seed=seed)``; ``n_steps=None`` runs to
  the end of the episode, a larger ``n_steps`` resets (unseeded) and goes on. Returns the
  ``Step`` tuples, the reset as step 0 (reward 0). Two rollouts are the same bit for bit iff
  ``pickle.dumps`` of them is.
- ``check_api(env_id, **kwargs)``: Gymnasium's ``check_env`` on the unwrapped env, then
  SB3's on the registered one when stable-baselines3 is importable; both must pass without
  a warning (but Gymnasium's notice, on making an id, that a newer version of it is
  registered: ``superseded_notice``).
"""

from __future__ import annotations

import importlib.util
import warnings
from typing import Any, NamedTuple

import pytest

import sc_envs

#: Stop a rollout that has not ended by then (an env without a step limit).
MAX_ROLLOUT_STEPS = 5000


class Step(NamedTuple):
    obs: Any
    reward: float
    terminated: bool
    truncated: bool
    info: dict


@pytest.fixture
def make_env():
    made = []

    def make(env_id: str, **kwargs: Any):
        env = sc_envs.make(env_id, **kwargs)
        made.append(env)
        return env

    yield make
    for env in made:
        env.close()


def run_rollout(env, seed: int, n_steps: int | None = None) -> list[Step]:
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    steps = [Step(obs, 0.0, False, False, info)]
    for _ in range(MAX_ROLLOUT_STEPS if n_steps is None else n_steps):
        step = Step(*env.step(env.action_space.sample()))
        steps.append(step)
        if step.terminated or step.truncated:
            if n_steps is None:
                break
            env.reset()
    return steps


@pytest.fixture(scope="session")
def rollout():
    return run_rollout


def superseded_notice(message: str, env_id: str) -> bool:
    """Whether ``message`` is Gymnasium's notice that ``env_id`` has a newer registered
    version (``gymnasium.make`` of OrbitRaise-v0 beside OrbitRaise-v1), exactly as it words
    it; v0 stays registered by Gymnasium's versioning practice, so the notice is expected."""
    from gymnasium.envs.registration import find_highest_version, parse_env_id

    namespace, name, version = parse_env_id(env_id)
    latest = find_highest_version(namespace, name)
    return (version is not None and latest is not None and latest > version
            and f"The environment {env_id} is out of date. You should consider upgrading to "
                f"version `v{latest}`." in message)


def run_api_checkers(env_id: str, **kwargs: Any) -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = sc_envs.make(env_id, **kwargs)
        check_env(env.unwrapped)
        env.close()
        if importlib.util.find_spec("stable_baselines3") is not None:
            from stable_baselines3.common.env_checker import check_env as sb3_check_env

            env = sc_envs.make(env_id, **kwargs)
            sb3_check_env(env, warn=True)
            env.close()
    assert [str(w.message) for w in caught
            if not superseded_notice(str(w.message), env_id)] == []


@pytest.fixture(scope="session")
def check_api():
    return run_api_checkers

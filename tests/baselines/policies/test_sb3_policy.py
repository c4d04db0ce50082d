"""``sb3:PATH`` loads a saved model of any SB3 algorithm by SB3's own loader, the algorithm
read from the file, and normalizes observations with the saved VecNormalize statistics."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")  # optional: the `train` extra

from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

import sc_envs  # noqa: E402, F401  (registers the ids)
from baselines.common.errors import UsageError  # noqa: E402
from baselines.evaluation.evaluate import evaluate  # noqa: E402
from baselines.policies import make_policy  # noqa: E402
from baselines.policies.sb3 import detect_algorithm  # noqa: E402

SLEW = "sc_envs/Slew-v0"
OFF_POLICY = {"buffer_size": 64, "learning_starts": 0}


def _new(algorithm: str, env, **kwargs):
    """A tiny model of ``algorithm`` (a class of ``sb3``, or of the module ``kwargs["of"]``)."""
    module = kwargs.pop("of", sb3)
    return getattr(module, algorithm)("MlpPolicy", env, policy_kwargs={"net_arch": [8]},
                                      device="cpu", seed=0, **kwargs)


def _save(model, directory):
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / "model.zip")
    return directory / "model.zip"


def _actions(predict, env_id: str, steps: int = 5) -> np.ndarray:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=3)
    actions = []
    for _ in range(steps):
        action = predict(obs)
        actions.append(action)
        obs, *_ = env.step(action)
    return np.stack(actions)


@pytest.mark.parametrize("algorithm, kwargs", [("A2C", {"n_steps": 8}),
                                               ("DDPG", OFF_POLICY)])
def test_a2c_and_ddpg_models_evaluate_through_make_policy(algorithm, kwargs, tmp_path):
    model = _new(algorithm, gym.make(SLEW), **kwargs)
    model.learn(total_timesteps=16)
    path = _save(model, tmp_path / algorithm)
    policy = make_policy(f"sb3:{path}", SLEW)
    assert policy.algorithm == algorithm
    assert type(policy.model) is getattr(sb3, algorithm)
    expected = _actions(lambda obs: model.predict(obs, deterministic=True)[0], SLEW)
    np.testing.assert_array_equal(_actions(lambda obs: policy.predict(obs)[0], SLEW), expected)
    result = evaluate(SLEW, f"sb3:{path}", 1, 0, tmp_path / f"eval-{algorithm}")
    assert result.rows[0]["termination"] != "error"


def test_vecnormalize_statistics_are_applied_by_sb3s_normalize_obs(tmp_path):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(SLEW)]), norm_reward=False)
    model = _new("A2C", venv, n_steps=8)
    model.learn(total_timesteps=64)
    _save(model, tmp_path)
    venv.save(tmp_path / "vecnormalize.pkl")
    policy = make_policy(f"sb3:{tmp_path}", SLEW)
    obs, _ = gym.make(SLEW).reset(seed=5)
    normalized = venv.normalize_obs(obs)
    assert not np.allclose(normalized, obs)  # the statistics matter
    np.testing.assert_array_equal(policy.normalize_observation(obs), normalized)
    np.testing.assert_array_equal(policy.predict(obs)[0],
                                  model.predict(normalized, deterministic=True)[0])


# (algorithm, env id, constructor arguments); DQN needs a discrete action space.
EVERY_ALGORITHM = [
    ("A2C", SLEW, {}), ("PPO", SLEW, {}), ("SAC", SLEW, OFF_POLICY),
    ("TD3", SLEW, OFF_POLICY), ("DDPG", SLEW, OFF_POLICY),
    ("DQN", "CartPole-v1", OFF_POLICY),
]


@pytest.mark.parametrize("algorithm, env_id, kwargs", EVERY_ALGORITHM,
                         ids=[a for a, _, _ in EVERY_ALGORITHM])
def test_the_algorithm_is_read_from_the_saved_file(algorithm, env_id, kwargs, tmp_path):
    model = _new(algorithm, gym.make(env_id), **kwargs)
    assert detect_algorithm(_save(model, tmp_path)) == algorithm


def test_td3_with_the_arguments_ddpg_fixes_reads_as_ddpg(tmp_path):
    # DDPG is TD3 with policy_delay=1, target_policy_noise=0.1, target_noise_clip=0.
    ddpg_like = _new("TD3", gym.make(SLEW), policy_delay=1, target_policy_noise=0.1,
                     target_noise_clip=0.0, **OFF_POLICY)
    assert detect_algorithm(_save(ddpg_like, tmp_path / "like")) == "DDPG"
    tuned = _new("DDPG", gym.make(SLEW), gamma=0.9, tau=0.01, **OFF_POLICY)
    assert detect_algorithm(_save(tuned, tmp_path / "tuned")) == "DDPG"
    other = _new("TD3", gym.make(SLEW), policy_delay=1, **OFF_POLICY)
    assert detect_algorithm(_save(other, tmp_path / "other")) == "TD3"


def test_a_file_that_is_no_model_or_no_statistics_is_refused_in_one_line(tmp_path):
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(UsageError, match="is not a stable-baselines3 model"):
        make_policy(f"sb3:{tmp_path}", SLEW)
    model = _new("A2C", gym.make(SLEW), n_steps=8)
    _save(model, tmp_path / "a2c")
    with (tmp_path / "a2c" / "vecnormalize.pkl").open("wb") as stream:
        pickle.dump({"obs_rms": None}, stream)
    with pytest.raises(UsageError, match=r"vecnormalize.pkl' holds a dict, not VecNormalize "
                                         r"statistics"):
        make_policy(f"sb3:{tmp_path / 'a2c'}", SLEW)


def test_sb3_contrib_models_load_when_it_is_installed(tmp_path):
    contrib = pytest.importorskip("sb3_contrib")  # in the `train` extra
    for algorithm, kwargs in (("TRPO", {"n_steps": 64, "batch_size": 64}),
                              ("TQC", OFF_POLICY)):
        model = _new(algorithm, gym.make(SLEW), of=contrib, **kwargs)
        path = _save(model, tmp_path / algorithm)
        policy = make_policy(f"sb3:{path}", SLEW)
        assert policy.algorithm == algorithm
        expected = _actions(lambda obs, m=model: m.predict(obs, deterministic=True)[0], SLEW)
        np.testing.assert_array_equal(_actions(lambda obs, p=policy: p.predict(obs)[0], SLEW),
                                      expected)

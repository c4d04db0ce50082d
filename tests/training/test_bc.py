"""Behaviour cloning of a demonstration dataset (``training.bc``): a cloned Slew-v0 agent,
configured as ``training/hyperparams/ppo.yml`` trains it, beats the untrained one before
and after a tiny fine-tuning budget; the losses fall; the learner's rewards are replayed
through the training's shaping; models and datasets that do not fit are refused."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")
pytest.importorskip("minari")  # optional: the `offline` extra

import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from baselines.common.errors import UsageError
from baselines.demos import load_demonstrations, record_demonstrations
from baselines.evaluation.evaluate import make_env
from training.bc import (
    BC_LOG_STD,
    check_pretrain_dataset,
    discounted_returns,
    learner_rewards,
    pretrain_from_dataset,
)
from training.envs import make_monitored_vec_env
from training.hyperparameters import default_hyperparams_path, load_entry, resolve_hyperparams
from training.wrappers import SlewTimeToGoShaping

SLEW = "sc_envs/Slew-v0"
DATASET = "sc_envs/slew-eigenaxis-pd-v0"
EVAL_SEEDS = range(100, 108)  # not among the dataset's seeds 0-15


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """16 eigenaxis-pd episodes of Slew-v0 (seeds 0-15, 1288 steps)."""
    path = tmp_path_factory.mktemp("datasets")
    record_demonstrations(SLEW, "eigenaxis-pd", 16, 0, DATASET, data_path=path, progress=False)
    return path


def _slew_model(seed: int = 0):
    """PPO on Slew-v0 as the training script builds it from ppo.yml (2 envs, not 8)."""
    raw, _ = load_entry(default_hyperparams_path("ppo"), SLEW)
    hp = resolve_hyperparams(raw, "ppo")
    venv = make_monitored_vec_env(SLEW, 2, seed, {}, multi_agent=False,
                                  wrappers=hp.env_wrappers)
    venv = VecNormalize(venv, **hp.normalize_kwargs)
    return PPO(hp.policy, venv, seed=seed, device="cpu", **hp.algo_kwargs), hp


def _evaluate(model) -> list[tuple[float, bool]]:
    """(return, success) of deterministic episodes on the evaluation seeds, observations
    normalised as the model sees them."""
    normalize = model.get_vec_normalize_env().normalize_obs
    out = []
    for seed in EVAL_SEEDS:
        env = make_env(SLEW)
        observation, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(normalize(observation), deterministic=True)
            observation, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            done = terminated or truncated
        out.append((total, bool(info["is_success"])))
    return out


def test_cloned_agent_beats_the_untrained_one_before_and_after_fine_tuning(root):
    torch.set_num_threads(1)
    untrained = _evaluate(_slew_model()[0])
    model, hp = _slew_model()
    stats = pretrain_from_dataset(model, DATASET, data_path=root, seed=0,
                                  env_wrappers=hp.env_wrappers, env_id=SLEW)
    assert stats["n_transitions"] == load_demonstrations(DATASET, root).total_steps == 1288
    assert stats["bc_loss"]["final"] < stats["bc_loss"]["initial"] - 5.0
    assert stats["value_loss"]["final"] < 0.1 * stats["value_loss"]["initial"]
    assert stats["bc_action_rmse"] < 0.05  # actions in [-1, 1]
    assert stats["normalization"] == "frozen" and not model.get_vec_normalize_env().training
    assert stats["rewards"] == "replayed" and stats["gamma"] == 0.99
    assert np.allclose(model.policy.log_std.detach().numpy(), BC_LOG_STD)
    cloned = _evaluate(model)
    model.learn(2048)  # the tiny budget: one PPO update (8 x 256 steps in ppo.yml)
    tuned = _evaluate(model)
    # The untrained policy never meets the 0.1 deg goal: 240 steps at -0.5 each.
    assert not any(success for _, success in untrained)
    base = sum(r for r, _ in untrained)
    for rows in (cloned, tuned):  # 5 of 8 successes each when measured
        assert sum(success for _, success in rows) >= 2
        assert sum(r for r, _ in rows) > base + 100.0


def test_learner_rewards_replay_the_training_shaping(root):
    dataset = load_demonstrations(DATASET, root)
    episodes = list(dataset.iterate_episodes())[:3]
    plain = learner_rewards(dataset, episodes)
    for rewards, episode in zip(plain, episodes):
        np.testing.assert_array_equal(rewards, episode.rewards)
    shaped = learner_rewards(dataset, episodes, ((SlewTimeToGoShaping, {"gamma": 1.0}),))
    potential = SlewTimeToGoShaping(make_env(SLEW), gamma=1.0).potential
    for rewards, episode in zip(shaped, episodes):
        # γ = 1 and Φ := 0 at the goal: the shaping terms sum to -Φ(s_0).
        assert episode.terminations[-1]
        expected = math.fsum(episode.rewards) - potential(episode.observations[0], {})
        assert math.isclose(math.fsum(rewards), expected, rel_tol=1e-9)
        assert not np.array_equal(rewards, episode.rewards)


class _Shifted(gym.ObservationWrapper):
    def observation(self, observation):
        return observation + np.float32(0.5)


def test_a_replay_that_differs_from_the_recording_is_refused(root):
    dataset = load_demonstrations(DATASET, root)
    with pytest.raises(ValueError, match="does not replay: observation 0"):
        learner_rewards(dataset, list(dataset.iterate_episodes())[:1], ((_Shifted, {}),))


def test_discounted_returns():
    np.testing.assert_allclose(discounted_returns([1.0, 1.0, 1.0], 0.5), [1.75, 1.5, 1.0])
    assert discounted_returns([], 0.9).shape == (0,)


def test_models_and_datasets_that_do_not_fit_are_refused(root):
    orbit = PPO("MlpPolicy", DummyVecEnv([lambda: make_env("sc_envs/OrbitRaise-v0")]),
                n_steps=64, batch_size=64, device="cpu")
    with pytest.raises(ValueError, match=r"has (observation|action)s of shape"):
        pretrain_from_dataset(orbit, DATASET, data_path=root)
    slew = PPO("MlpPolicy", DummyVecEnv([lambda: make_env(SLEW)]), n_steps=64, batch_size=64,
               device="cpu")
    with pytest.raises(ValueError, match="recorded on sc_envs/Slew-v0, not"):
        pretrain_from_dataset(slew, DATASET, data_path=root, env_id="sc_envs/Other-v0")
    with pytest.raises(ValueError, match="epochs must be an integer >= 1"):
        pretrain_from_dataset(slew, DATASET, data_path=root, epochs=0)
    with pytest.raises(UsageError, match="no dataset 'sc_envs/none-v0'"):
        pretrain_from_dataset(slew, "sc_envs/none-v0", data_path=root)
    sac = SAC("MlpPolicy", DummyVecEnv([lambda: make_env(SLEW)]), buffer_size=100,
              device="cpu")
    with pytest.raises(ValueError, match="on-policy actor-critic"):
        pretrain_from_dataset(sac, DATASET, data_path=root)


def test_the_run_check_names_the_dataset_and_refuses_another_env(root):
    record = check_pretrain_dataset(DATASET, SLEW, data_path=root)
    assert record["dataset_id"] == DATASET and record["episodes"] == 16
    assert record["policy"]["name"] == "eigenaxis-pd" and record["seeds"] == list(range(16))
    assert record["path"] == str(root / DATASET) and record["total_steps"] == 1288
    with pytest.raises(UsageError, match="recorded on sc_envs/Slew-v0, not sc_envs/Orbit"):
        check_pretrain_dataset(DATASET, "sc_envs/OrbitRaise-v0", data_path=root)
    with pytest.raises(UsageError, match="recorded with env kwargs"):
        check_pretrain_dataset(DATASET, SLEW, data_path=root, env_kwargs={"max_angle_deg": 9})
    with pytest.raises(UsageError, match="no dataset"):
        check_pretrain_dataset("sc_envs/other-v0", SLEW, data_path=root)

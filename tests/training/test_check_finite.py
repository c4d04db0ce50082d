"""``training.callbacks.check_finite``, the end-of-run divergence check: it names a
non-finite policy parameter or normalization statistic, and accepts a VecNormalize that
normalizes rewards only (it has no observation statistics)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from baselines.common.errors import ComputationFailed
from training.callbacks import check_finite


def _model(**normalize) -> PPO:
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), **normalize)
    return PPO("MlpPolicy", venv, n_steps=64, batch_size=64, device="cpu", seed=0)


def test_reward_only_normalization_passes_and_non_finite_statistics_are_named():
    check_finite(_model(norm_obs=False))  # used to raise AttributeError: no obs_rms
    model = _model(norm_obs=False)
    model.get_vec_normalize_env().ret_rms.var = np.array(np.nan)
    with pytest.raises(ComputationFailed, match="return normalization"):
        check_finite(model)
    model = _model()
    model.get_vec_normalize_env().obs_rms.mean[0] = np.inf
    with pytest.raises(ComputationFailed, match="observation normalization"):
        check_finite(model)


def test_a_non_finite_policy_parameter_is_named():
    model = _model()
    with torch.no_grad():
        next(model.policy.parameters())[0] = float("nan")
    with pytest.raises(ComputationFailed, match="policy parameter"):
        check_finite(model)

"""MAPPO (training.mappo) and the multi-agent residual: tiny runs through
``python -m training.train --algo mappo`` that evaluate with ``sb3:PATH``; the centralised
critic reads the state and the actor does not; an untrained residual agent is the passivity
law, episode for episode, in evaluation and in the training adapter."""

from __future__ import annotations

from pathlib import Path
from unittest import mock

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")

import torch
from stable_baselines3 import PPO

from baselines.evaluation import evaluate as evaluation
from baselines.policies.passivity import PassivityTeam
from baselines.policies.residual_multiagent import ResidualPassivityController
from baselines.policies.sb3 import SB3Policy, detect_algorithm
from sc_envs import areostationary_phasing_v1
from training import train
from training.hyperparameters import load_entry, resolve_hyperparams
from training.mappo import MAPPO, MAPPOPolicy
from training.multiagent import ParallelEnvVecEnv

ENV = "areostationary_phasing_v1"
SMALL = {"n_satellites": 3, "episode_sols": 0.5}  # 74 steps of 600 s
TINY = """{env}:
  n_envs: 1
  policy: MlpPolicy
  normalize: false
  {residual}
  n_steps: 128
  batch_size: 128
  n_epochs: 2
  gamma: 0.99
  policy_kwargs: "dict(net_arch=dict(pi=[16], vf=[16]), log_std_init=-1.0)"
"""


def _hyperparams(tmp_path: Path, residual: bool) -> Path:
    path = tmp_path / ("residual.yml" if residual else "mappo.yml")
    path.write_text(TINY.format(env=ENV, residual="residual_on: passivity" if residual else ""))
    return path


def _train(tmp_path: Path, residual: bool, steps: int = 1536) -> Path:
    out = tmp_path / ("residual" if residual else "scratch")
    argv = ["--env", ENV, "--algo", "mappo", "--hyperparams",
            str(_hyperparams(tmp_path, residual)), "--timesteps", str(steps), "--seed", "0",
            "--out", str(out), "--env-kwargs", '{"n_satellites": 3, "episode_sols": 0.5}',
            "--eval-freq", "768", "--eval-episodes", "1", "--checkpoint-freq", "768",
            "--no-progress"]
    assert train.main(argv) == 0
    return out


def _rows(result) -> list[dict]:
    skip = ("policy", "policy_reset_s", "policy_predict_s_per_step",
            "policy_compute_s_per_step", "episode_wall_s")
    return [{k: v for k, v in row.items() if k not in skip} for row in result.rows]


def test_mappo_trains_resumes_and_evaluates_per_agent(tmp_path):
    out = _train(tmp_path, residual=False)
    assert detect_algorithm(out / "model.zip") == "PPO"  # what sb3:PATH loads it as
    policy = SB3Policy(str(out))
    env = areostationary_phasing_v1.parallel_env(**SMALL)
    policy.check_spaces(env.observation_space("satellite_0"), env.action_space("satellite_0"))
    result = evaluation.evaluate(ENV, f"sb3:{out / 'model.zip'}", 1, 0, tmp_path / "eval",
                                 env_kwargs=SMALL, progress=False)
    assert result.summary["status"] == "ok" and result.summary["n_errors"] == 0
    assert (out / "evaluations.npz").is_file()
    # resume from the checkpoint (the saved local observation space is put back to local +
    # state) to a larger budget
    argv = ["--env", ENV, "--algo", "mappo", "--timesteps", "2304", "--out", str(out),
            "--resume", "--eval-freq", "0", "--no-progress"]
    assert train.main(argv) == 0
    assert PPO.load(out / "model.zip").num_timesteps == 2304


def _policy(local_dim: int = 10, state_dim: int = 23, zero: bool = False) -> MAPPOPolicy:
    from gymnasium import spaces

    space = spaces.Box(-1e4, 1e4, (local_dim + state_dim,), np.float32)
    return MAPPOPolicy(space, spaces.Box(-1.0, 1.0, (2,), np.float32), lambda _: 3e-4,
                       local_dim=local_dim, state_dim=state_dim, zero_init_action=zero,
                       net_arch=dict(pi=[16], vf=[16]))


def test_the_critic_reads_the_state_and_the_actor_does_not():
    torch.manual_seed(0)
    policy = _policy()
    obs = torch.as_tensor(np.random.default_rng(0).normal(size=(4, 33)), dtype=torch.float32)
    perturbed = obs.clone()
    perturbed[:, 10:] += 1.0  # the state part only
    with torch.no_grad():
        values, values_perturbed = policy.predict_values(obs), policy.predict_values(perturbed)
        mean = policy.get_distribution(obs).distribution.mean
        mean_perturbed = policy.get_distribution(perturbed).distribution.mean
    assert torch.all(torch.abs(values - values_perturbed) > 1e-6)
    torch.testing.assert_close(mean, mean_perturbed, rtol=0, atol=0)
    local_changed = obs.clone()
    local_changed[:, :10] += 1.0
    with torch.no_grad():
        assert not torch.equal(policy.get_distribution(local_changed).distribution.mean, mean)
        with pytest.raises(ValueError, match="global state"):
            policy.predict_values(obs[:, :10])


def test_zero_init_action_gives_a_zero_mean():
    policy = _policy(zero=True)
    obs = torch.as_tensor(np.random.default_rng(1).normal(size=(5, 33)), dtype=torch.float32)
    with torch.no_grad():
        assert torch.count_nonzero(policy.get_distribution(obs).distribution.mean) == 0


def _untrained_residual(tmp_path: Path) -> Path:
    raw, _ = load_entry(_hyperparams(tmp_path, residual=True), ENV)
    hp = resolve_hyperparams(raw, "mappo")
    venv = ParallelEnvVecEnv([lambda: areostationary_phasing_v1.parallel_env(**SMALL)],
                             global_state=True, residual_on="passivity")
    model = MAPPO(hp.policy, venv, seed=0, **hp.algo_kwargs)
    assert model.policy.zero_init_action  # set from the adapter's residual_on
    path = tmp_path / "untrained.zip"
    model.save(path)
    return path


def test_untrained_residual_agent_is_the_passivity_law_episode_for_episode(tmp_path):
    path = _untrained_residual(tmp_path)

    def make_policy(name, env_id, **kwargs):
        return ResidualPassivityController(SB3Policy(str(path)))

    with mock.patch.object(evaluation, "make_policy", make_policy):
        residual = evaluation.evaluate(ENV, "residual", 2, 0, tmp_path / "residual",
                                       env_kwargs=SMALL, progress=False)
    passivity = evaluation.evaluate(ENV, "passivity", 2, 0, tmp_path / "passivity",
                                    env_kwargs=SMALL, progress=False)
    assert _rows(residual) == _rows(passivity)
    assert passivity.rows[0]["delta_v_m_s"] > 0  # the law does act


def test_residual_adapter_with_zero_corrections_flies_the_passivity_law():
    venv = ParallelEnvVecEnv([lambda: areostationary_phasing_v1.parallel_env(**SMALL)],
                             global_state=True, residual_on="passivity")
    venv.seed(3)
    venv.reset()
    env = areostationary_phasing_v1.parallel_env(**SMALL)
    observations, _ = env.reset(seed=3)
    team = PassivityTeam()
    team.reset(env)
    for _ in range(20):
        obs, rewards, _, _ = venv.step(np.zeros((3, 2), np.float32))
        actions, _ = team.predict(observations)
        observations, expected, _, _, _ = env.step(actions)
        np.testing.assert_array_equal(rewards, np.float32(list(expected.values())))
        np.testing.assert_array_equal(obs[:, :10], np.array(list(observations.values())))
        np.testing.assert_array_equal(obs[:, 10:], np.tile(env.state(), (3, 1)))


def test_residual_training_run_learns_without_error(tmp_path):
    out = _train(tmp_path, residual=True, steps=768)
    policy = ResidualPassivityController(SB3Policy(str(out)))
    env = areostationary_phasing_v1.parallel_env(**SMALL)
    observations, _ = env.reset(seed=0)
    policy.reset(env)
    action, _ = policy.predict(observations["satellite_1"])
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)


def test_adapter_refuses_an_unknown_residual_reference():
    with pytest.raises(ValueError, match="residual_on"):
        ParallelEnvVecEnv([lambda: areostationary_phasing_v1.parallel_env(**SMALL)],
                          residual_on="scp-lqr")


def test_mappo_on_a_single_agent_env_is_a_usage_error(tmp_path, capsys):
    argv = ["--env", "Pendulum-v1", "--algo", "mappo", "--timesteps", "64",
            "--out", str(tmp_path / "run"), "--eval-freq", "0", "--no-progress"]
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    assert exit_info.value.code == 2
    assert "MAPPO needs the multi-agent adapter" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_residual_on_passivity_flag_records_and_sb3_path_reapplies_the_law(tmp_path):
    """``--residual-on passivity`` on the multi-agent env (no ``residual_on`` key in the
    entry): the run records the reference and its fixed bound, the saved model carries it,
    and ``sb3:PATH`` flies an untrained one exactly as ``--policy passivity``."""
    import yaml

    from baselines.policies.registry import make_policy

    out = tmp_path / "flag"
    argv = ["--env", ENV, "--algo", "mappo", "--hyperparams",
            str(_hyperparams(tmp_path, residual=False)), "--timesteps", "256", "--seed", "0",
            "--out", str(out), "--env-kwargs", '{"n_satellites": 3, "episode_sols": 0.5}',
            "--eval-freq", "0", "--no-progress", "--residual-on", "passivity"]
    assert train.main(argv) == 0
    record = {"base_policy": "passivity", "scale": 0.2}
    assert yaml.safe_load((out / "config.yml").read_text())["residual"] == record
    assert isinstance(make_policy(f"sb3:{out / 'model.zip'}", ENV), ResidualPassivityController)

    path = _untrained_residual(tmp_path)
    model = MAPPO.load(path, device="cpu")
    model.residual = record
    model.save(path)
    residual = evaluation.evaluate(ENV, f"sb3:{path}", 2, 0, tmp_path / "residual",
                                   env_kwargs=SMALL, progress=False)
    passivity = evaluation.evaluate(ENV, "passivity", 2, 0, tmp_path / "passivity",
                                    env_kwargs=SMALL, progress=False)
    assert _rows(residual) == _rows(passivity)


@pytest.mark.parametrize(("flags", "message"), [
    (("--residual-on", "zero"), "on the multi-agent env areostationary_phasing_v1 the "
                                "reference is one of passivity, not 'zero'"),
    (("--residual-on", "passivity", "--residual-scale", "0.5"),
     "--residual-scale: on the multi-agent env areostationary_phasing_v1 the correction is "
     "fixed at 0.2"),
])
def test_bad_multi_agent_residual_flags_exit_2(tmp_path, capsys, flags, message):
    argv = ["--env", ENV, "--algo", "mappo", "--hyperparams",
            str(_hyperparams(tmp_path, residual=False)), "--timesteps", "256",
            "--out", str(tmp_path / "run"), "--no-progress", *flags]
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err

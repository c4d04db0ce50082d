"""A run killed after a checkpoint and resumed ends with the weights of the uninterrupted run
(bit for bit: same machine, one torch thread, same --timesteps), and the env states the
checkpoints carry restore exactly, for every kind of VecEnv the training script builds."""

from __future__ import annotations

import os
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")  # optional: the `train` extra

import torch
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from training import callbacks, resume_state, train
from training.envs import make_monitored_vec_env

REPO = Path(__file__).resolve().parents[2]
ALGOS = {"ppo": PPO, "sac": SAC, "td3": TD3}
# Tiny nets and budgets. PPO: VecNormalize with reward normalization (its running returns
# must survive), a linear learning-rate schedule (its progress must), 2 envs, gSDE sampled
# once per rollout (the exploration matrices drawn before the checkpoint must be the ones
# used after it). SAC: VecNormalize, automatic entropy coefficient, a learning-rate
# schedule. TD3: Ornstein-Uhlenbeck noise on 2 envs (per-env processes SB3 resets).
TABLES = {
    "ppo": {"n_envs": 2, "policy": "MlpPolicy", "normalize": True, "n_steps": 64,
            "batch_size": 32, "n_epochs": 2, "learning_rate": "lin_1e-3", "use_sde": True,
            "policy_kwargs": "dict(net_arch=[16, 16])"},
    "sac": {"n_envs": 1, "policy": "MlpPolicy", "normalize": True, "buffer_size": 10_000,
            "learning_starts": 50, "batch_size": 32, "train_freq": 1, "gradient_steps": 1,
            "learning_rate": "lin_1e-3", "policy_kwargs": "dict(net_arch=[16, 16])"},
    "td3": {"n_envs": 2, "policy": "MlpPolicy", "normalize": False, "buffer_size": 10_000,
            "learning_starts": 50, "batch_size": 32, "train_freq": 1, "gradient_steps": 1,
            "noise_type": "ornstein-uhlenbeck", "noise_std": 0.3,
            "policy_kwargs": "dict(net_arch=[16, 16])"},
}
# (total steps, checkpoint every, killed once past this step): the kill comes mid-rollout
# after the first checkpoints and after an evaluation the resumed run must redo.
BUDGETS = {"ppo": (768, 256, 300), "sac": (400, 100, 237), "td3": (400, 100, 237)}
# Runs train.main with a hook that SIGKILLs the process once a checkpoint exists and
# num_timesteps has passed KILL_AT (argv[1]).
KILLER = """
import os, signal, sys
from training import callbacks, train
kill_at = int(sys.argv[1])
original = callbacks.AtomicCheckpointCallback._on_step
def _on_step(self):
    if self.saved and self.model.num_timesteps >= kill_at:
        os.kill(os.getpid(), signal.SIGKILL)
    return original(self)
callbacks.AtomicCheckpointCallback._on_step = _on_step
sys.exit(train.main(sys.argv[2:]))
"""


class _Killed(BaseException):
    """Stands for the process dying: not an Exception, so nothing records or cleans up."""


def _argv(algo: str, out: Path, hyperparams: Path, *extra: str) -> list[str]:
    total, checkpoint_freq, _ = BUDGETS[algo]
    return ["--env", "Pendulum-v1", "--algo", algo, "--timesteps", str(total), "--seed", "3",
            "--out", str(out), "--hyperparams", str(hyperparams), "--no-progress",
            "--eval-freq", "100", "--eval-episodes", "1",
            "--checkpoint-freq", str(checkpoint_freq), *extra]


def _hyperparams(tmp_path: Path, algo: str) -> Path:
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"default": TABLES[algo]}), encoding="utf-8")
    return path


def _scramble_global_rngs() -> None:
    """What a fresh process would have instead of the killed run's streams."""
    torch.manual_seed(987_654)
    np.random.seed(987_654)  # noqa: NPY002
    random.seed(987_654)


def _assert_same_run(algo: str, a: Path, b: Path) -> None:
    cls = ALGOS[algo]
    first, second = cls.load(a / "model.zip", device="cpu"), cls.load(b / "model.zip",
                                                                       device="cpu")
    assert first.num_timesteps == second.num_timesteps == BUDGETS[algo][0]
    params_a, params_b = first.policy.state_dict(), second.policy.state_dict()
    assert params_a.keys() == params_b.keys()
    differing = {k: float((params_a[k] - params_b[k]).abs().max())
                 for k in params_a if not torch.equal(params_a[k], params_b[k])}
    assert differing == {}, f"max |difference| per tensor: {differing}"
    curve_a, curve_b = np.load(a / "evaluations.npz"), np.load(b / "evaluations.npz")
    assert curve_a["timesteps"].tolist() == list(range(100, BUDGETS[algo][0] + 1, 100))
    assert np.array_equal(curve_a["timesteps"], curve_b["timesteps"])
    assert np.array_equal(curve_a["results"], curve_b["results"])
    if (a / "vecnormalize.pkl").exists():
        env = DummyVecEnv([lambda: __import__("gymnasium").make("Pendulum-v1")])
        stats_a = VecNormalize.load(str(a / "vecnormalize.pkl"), env)
        stats_b = VecNormalize.load(str(b / "vecnormalize.pkl"), env)
        assert np.array_equal(stats_a.obs_rms.var, stats_b.obs_rms.var)
        assert np.array_equal(stats_a.ret_rms.var, stats_b.ret_rms.var)


def _resumed_from(out: Path) -> int:
    runs = yaml.safe_load((out / "config.yml").read_text())["runs"]
    assert [r["status"] for r in runs] == ["running", "done"]  # the first run was killed
    return runs[-1]["start_timesteps"]


def test_ppo_killed_by_sigkill_resumes_to_the_uninterrupted_weights(tmp_path):
    hyperparams = _hyperparams(tmp_path, "ppo")
    assert train.main(_argv("ppo", tmp_path / "a", hyperparams)) == 0
    killed = subprocess.run([sys.executable, "-c", KILLER, str(BUDGETS["ppo"][2]),
                             *_argv("ppo", tmp_path / "b", hyperparams)],
                            cwd=REPO, capture_output=True, text=True, timeout=120,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    assert killed.returncode == -9, killed.stderr
    assert not (tmp_path / "b" / "model.zip").exists()
    assert train.main(_argv("ppo", tmp_path / "b", hyperparams, "--resume")) == 0
    assert _resumed_from(tmp_path / "b") == 256  # a rollout boundary (2 envs x 64 steps)
    _assert_same_run("ppo", tmp_path / "a", tmp_path / "b")


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_run_killed_after_a_checkpoint_resumes_to_the_same_weights(
        algo, tmp_path, monkeypatch):
    hyperparams = _hyperparams(tmp_path, algo)
    assert train.main(_argv(algo, tmp_path / "a", hyperparams)) == 0

    kill_at = BUDGETS[algo][2]
    original = callbacks.AtomicCheckpointCallback._on_step

    def dying_on_step(self):
        if self.saved and self.model.num_timesteps >= kill_at:
            raise _Killed
        return original(self)

    with monkeypatch.context() as patch:
        patch.setattr(callbacks.AtomicCheckpointCallback, "_on_step", dying_on_step)
        with pytest.raises(_Killed):
            train.main(_argv(algo, tmp_path / "b", hyperparams))
    _scramble_global_rngs()
    assert train.main(_argv(algo, tmp_path / "b", hyperparams, "--resume")) == 0
    assert _resumed_from(tmp_path / "b") == 200
    _assert_same_run(algo, tmp_path / "a", tmp_path / "b")


# --- env states -----------------------------------------------------------------------------
def _roll(venv, actions):
    """Observations and rewards of ``venv`` under ``actions`` (steps x envs x dim)."""
    out = []
    for action in actions:
        observation, reward, done, _ = venv.step(action)
        out.append((observation.copy(), reward.copy(), done.copy()))
    return out


@pytest.mark.parametrize("kind", ["dummy", "subproc", "multi-agent"])
def test_env_state_moves_into_a_fresh_vec_env(kind):
    """Capture the envs mid-episode, load the state into envs made with another seed: both
    continue identically, across an episode end (auto-reset from the env's own RNG). For
    SubprocVecEnv (whose workers take seconds to start) the state goes back into the same
    envs after they have run on."""
    if kind == "multi-agent":
        env_id, kwargs, multi = "areostationary_phasing_v0", {"n_satellites": 3,
                                                              "episode_sols": 0.05}, True
    else:
        env_id, kwargs, multi = "Pendulum-v1", {"max_episode_steps": 30}, False
    vec_env = "subproc" if kind == "subproc" else "dummy"

    def make(seed):
        return make_monitored_vec_env(env_id, 2, seed, kwargs, multi_agent=multi,
                                      vec_env=vec_env, resumable=True)

    source = make(1)
    target = source if kind == "subproc" else make(50)
    try:
        source.reset()
        target.reset()
        rng = np.random.default_rng(0)
        shape = (source.num_envs, *source.action_space.shape)
        _roll(source, rng.uniform(-1, 1, (7, *shape)).astype(np.float32))
        state = resume_state.capture_venv(source)
        actions = rng.uniform(-1, 1, (40, *shape)).astype(np.float32)
        expected = _roll(source, actions)
        resume_state.restore_venv(target, state)
        got = _roll(target, actions)
        assert any(done.any() for _, _, done in expected)  # an episode ended and reset
        for (obs_a, rew_a, done_a), (obs_b, rew_b, done_b) in zip(expected, got):
            assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
            assert np.array_equal(done_a, done_b)
    finally:
        source.close()
        target.close()


def test_state_refuses_envs_of_another_layout():
    one, two = (make_monitored_vec_env("Pendulum-v1", n, 0, {}, multi_agent=False,
                                       resumable=True) for n in (1, 2))
    one.reset()
    with pytest.raises(ValueError, match="differ from the saved ones"):
        resume_state.restore_venv(two, resume_state.capture_venv(one))
    plain = make_monitored_vec_env("Pendulum-v1", 1, 0, {}, multi_agent=False)
    with pytest.raises(ValueError, match="ResumableEnv"):
        resume_state.capture_venv(plain)


def test_checkpoint_without_training_state_still_resumes_with_a_warning(tmp_path, capsys):
    """Checkpoints written before the state file existed: resumed with the envs reset and
    fresh seeds, and a warning that the result will differ from an uninterrupted run."""
    hyperparams = _hyperparams(tmp_path, "ppo")
    out = tmp_path / "run"
    argv = [*_argv("ppo", out, hyperparams), "--timesteps", "256", "--eval-freq", "0",
            "--checkpoint-freq", "128"]
    assert train.main(argv) == 0
    for state in (out / "checkpoints").glob("rl_model_state_*_steps.pkl"):
        state.unlink()
    capsys.readouterr()
    assert train.main([*argv, "--timesteps", "384", "--resume"]) == 0
    err = capsys.readouterr().err
    assert "has no training-state file" in err and err.count("\n") == 1
    assert PPO.load(out / "model.zip", device="cpu").num_timesteps == 384

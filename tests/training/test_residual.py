"""Residual agents (``training.train --residual-on``): the untrained agent is its reference
bit for bit, for every training algorithm; the correction is bounded; every sub-env of a
VecEnv has its own reference; a planning reference replans per episode (a repeated task
reuses the plan it already made); bad flags are one line and exit 2; the spec is recorded
and kept on resume."""

from __future__ import annotations

import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")

import torch
from stable_baselines3 import PPO

import baselines.ocp.slew.solve as slew_solve
import sc_envs
from baselines.policies import make_policy
from baselines.policies.residual import ResidualPolicy, ResidualSpec
from baselines.policies.sb3 import SB3Policy
from training import callbacks, envs, train
from training.residual import ResidualAction

SLEW = "sc_envs/Slew-v0"
POINTING = "sc_envs/MultiTargetPointing-v0"
ORBIT = "sc_envs/OrbitRaise-v0"
TINY = {
    "ppo": {"n_envs": 1, "policy": "MlpPolicy", "normalize": True, "n_steps": 64,
            "batch_size": 32, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[16])"},
    "sac": {"n_envs": 1, "policy": "MlpPolicy", "normalize": False, "buffer_size": 1000,
            "learning_starts": 32, "batch_size": 16, "policy_kwargs": "dict(net_arch=[16])"},
    "td3": {"n_envs": 1, "policy": "MlpPolicy", "normalize": False, "buffer_size": 1000,
            "learning_starts": 32, "batch_size": 16, "noise_type": "normal", "noise_std": 0.1,
            "policy_kwargs": "dict(net_arch=[16])"},
}
PREFIX = "python -m training.train: error: "


def _argv(tmp_path: Path, env_id: str, algo: str, *extra: str, out: str = "run") -> list[str]:
    hyperparams = tmp_path / f"{algo}.yml"
    hyperparams.write_text(yaml.safe_dump({"default": TINY[algo]}), encoding="utf-8")
    return ["--env", env_id, "--algo", algo, "--timesteps", "64", "--seed", "0",
            "--out", str(tmp_path / out), "--hyperparams", str(hyperparams), "--no-progress",
            "--eval-freq", "0", *extra]


def _plan(argv: list[str]):
    return train.prepare(train.build_parser().parse_args(argv), argv)


def _untrained_model(tmp_path: Path, env_id: str, algo: str, base: str) -> Path:
    """An untrained residual model of the training script's making, saved as a run saves
    it (model.zip, and vecnormalize.pkl if the entry normalizes)."""
    plan = _plan(_argv(tmp_path, env_id, algo, "--residual-on", base))
    venv = envs.make_training_env(plan)
    model = envs.new_model(plan, venv)
    out = tmp_path / "untrained"
    out.mkdir()
    model.save(out / "model.zip")
    if model.get_vec_normalize_env() is not None:
        model.get_vec_normalize_env().save(str(out / "vecnormalize.pkl"))
    venv.close()
    return out / "model.zip"


def _fly(policy, env_id: str, seed: int, **env_kwargs):
    """(actions as bytes, final info as pickle bytes) of one deterministic episode."""
    env = sc_envs.make(env_id, **env_kwargs)
    observation, _ = env.reset(seed=seed)
    policy.reset(env, seed=seed)
    actions = []
    while True:
        action, _ = policy.predict(observation, deterministic=True)
        actions.append(np.asarray(action).tobytes())
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            env.close()
            return actions, pickle.dumps(info)


@pytest.mark.parametrize(("env_id", "algo", "base"), [
    (SLEW, "ppo", "eigenaxis-pd"), (SLEW, "sac", "eigenaxis-pd"), (SLEW, "td3", "eigenaxis-pd"),
    (SLEW, "ppo", "scp-lqr"), (ORBIT, "ppo", "tangential-thrust"),
    (POINTING, "ppo", "eigenaxis-pd")])
def test_an_untrained_residual_agent_flies_its_reference_bit_for_bit(env_id, algo, base,
                                                                      tmp_path):
    path = _untrained_model(tmp_path, env_id, algo, base)
    agent = make_policy(f"sb3:{path}", env_id)
    assert isinstance(agent, ResidualPolicy)
    assert agent.spec == ResidualSpec(base, 0.25)
    actions, final_info = _fly(agent, env_id, 1)
    reference_actions, reference_info = _fly(make_policy(base, env_id), env_id, 1)
    assert actions == reference_actions  # same bytes, every step
    assert final_info == reference_info  # same metrics, bit for bit
    assert agent.episode_info["residual_on"] == base


def test_the_correction_is_bounded_and_clipped(tmp_path):
    """Whatever the agent outputs, the env gets clip(reference + S clip(c, -1, 1), -1, 1)."""

    class Record(gym.Wrapper):
        def step(self, action):
            self.last = np.array(action)
            return self.env.step(action)

    scale = 0.1
    env = ResidualAction(Record(gym.make(SLEW)), SLEW, "eigenaxis-pd", scale)
    reference = make_policy("eigenaxis-pd", SLEW)
    observation, _ = env.reset(seed=4)
    reference.reset(env, seed=4)
    rng = np.random.default_rng(0)
    for _ in range(40):
        correction = rng.normal(0.0, 30.0, 4).astype(np.float32)  # mostly far beyond +-1
        wanted, _ = reference.predict(observation)
        observation, *_ = env.step(correction)
        flown = env.env.last
        assert flown.dtype == np.float32 and np.all(np.abs(flown) <= 1.0)
        assert np.all(np.abs(flown.astype(np.float64) - wanted) <= scale + 1e-6)
        expected = np.clip(wanted + scale * np.clip(correction, -1, 1), -1, 1)
        np.testing.assert_allclose(flown, expected, rtol=0, atol=1e-6)


def test_every_sub_env_flies_its_own_reference(tmp_path):
    plan = _plan(_argv(tmp_path, SLEW, "ppo", "--residual-on", "eigenaxis-pd", "--n-envs", "2"))
    venv = envs.make_training_env(plan)
    observations = venv.reset()
    singles = []
    for k in range(2):  # env k is seeded seed + k
        env = gym.make(SLEW)
        observation, _ = env.reset(seed=k)
        policy = make_policy("eigenaxis-pd", SLEW)
        policy.reset(env, seed=k)
        singles.append((env, policy, observation))
    for _ in range(30):
        for k, (env, policy, observation) in enumerate(singles):
            assert observations[k].tobytes() == observation.tobytes()
            new, *_ = env.step(policy.predict(observation)[0])
            singles[k] = (env, policy, new)
        observations, *_ = venv.step(np.zeros((2, 4), dtype=np.float32))
    assert observations[0].tobytes() != observations[1].tobytes()
    venv.close()


def test_a_planning_reference_replans_per_episode_and_reuses_a_repeated_task(monkeypatch):
    solves = []
    solve = slew_solve.solve_min_time_slew

    def counted(*args, **kwargs):
        solves.append(args)
        return solve(*args, **kwargs)

    monkeypatch.setattr(slew_solve, "solve_min_time_slew", counted)
    env = ResidualAction(gym.make(SLEW), SLEW, "scp-openloop", 0.25)
    episodes = []
    for seed in (0, 1, 0):
        env.reset(seed=seed)
        actions, done = [], False
        while not done:
            actions.append(env.base.predict(None)[0].tobytes())  # open loop: no observation
            *_, terminated, truncated, _ = env.step(np.zeros(4, dtype=np.float32))
            done = terminated or truncated
        episodes.append(actions)
        assert env.base.episode_info["planning_status"] == "converged"
    assert len(solves) == 2  # seeds 0 and 1; seed 0 again: the same problem, the same plan
    assert episodes[2] == episodes[0] and episodes[1] != episodes[0]


@pytest.mark.parametrize(("case", "extra", "message"), [
    ("unknown name", (SLEW, "--residual-on", "bogus"),
     "--residual-on: unknown policy 'bogus' for sc_envs/Slew-v0; valid for sc_envs/Slew-v0: "
     "eigenaxis-pd, random, scp-lqr, scp-openloop, zero"),
    ("no such policy on the env", (ORBIT, "--residual-on", "eigenaxis-pd"),
     "--residual-on: unknown policy 'eigenaxis-pd' for sc_envs/OrbitRaise-v0; valid for "
     "sc_envs/OrbitRaise-v0: random, scp-lqr, scp-openloop, tangential-thrust, zero"),
    ("a trained model", (SLEW, "--residual-on", "sb3:model.zip"),
     "--residual-on: takes a reference policy, not a trained model"),
    ("not a registry env", ("Pendulum-v1", "--residual-on", "zero"),
     "--residual-on needs an env of the sc-envs registry"),
    ("multi-agent, not the law", ("areostationary_phasing_v0", "--residual-on", "zero"),
     "--residual-on: on the multi-agent env areostationary_phasing_v0 the reference is one "
     "of passivity, not 'zero'"),
    ("scale alone", (SLEW, "--residual-scale", "0.1"),
     "--residual-scale needs --residual-on POLICY"),
    ("scale zero", (SLEW, "--residual-on", "zero", "--residual-scale", "0"),
     "argument --residual-scale: expected a number in (0, 1], got '0'"),
    ("scale above one", (SLEW, "--residual-on", "zero", "--residual-scale", "1.5"),
     "argument --residual-scale: expected a number in (0, 1], got '1.5'"),
])
def test_bad_residual_flags_exit_2_with_one_line(case, extra, message, tmp_path, capsys):
    env_id, *flags = extra
    with pytest.raises(SystemExit) as exit_info:
        train.main(_argv(tmp_path, env_id, "ppo", *flags))
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and message in err
    assert not (tmp_path / "run").exists()


def test_the_run_records_the_reference_and_resume_keeps_it(tmp_path, capsys):
    argv = _argv(tmp_path, SLEW, "ppo", "--residual-on", "eigenaxis-pd", "--residual-scale",
                 "0.2")
    assert train.main(argv) == 0
    out = tmp_path / "run"
    record = {"base_policy": "eigenaxis-pd", "scale": 0.2}
    assert yaml.safe_load((out / "config.yml").read_text())["residual"] == record
    assert PPO.load(out / "model.zip", device="cpu").residual == record
    checkpoint = next((out / "checkpoints").glob("rl_model_*_steps.zip"))
    assert SB3Policy(str(checkpoint)).residual == ResidualSpec("eigenaxis-pd", 0.2)

    resume = [*_argv(tmp_path, SLEW, "ppo"), "--timesteps", "128", "--resume"]
    assert _plan(resume).residual == ResidualSpec("eigenaxis-pd", 0.2)
    for flags in (("--residual-on", "zero"), ("--residual-scale", "0.25")):
        with pytest.raises(SystemExit):
            train.main([*resume, *flags])
        assert "--resume: the run was started with --residual-on eigenaxis-pd " \
               "--residual-scale 0.2" in capsys.readouterr().err

    plain = _argv(tmp_path, SLEW, "ppo", out="plain")
    assert train.main(plain) == 0
    assert yaml.safe_load((tmp_path / "plain" / "config.yml").read_text())["residual"] is None
    assert isinstance(make_policy(f"sb3:{tmp_path / 'plain'}", SLEW), SB3Policy)
    with pytest.raises(SystemExit):
        train.main([*plain, "--timesteps", "128", "--resume", "--residual-on", "zero"])
    assert "--resume: the run was started with no --residual-on" in capsys.readouterr().err


class _Killed(BaseException):
    """Stands for the process dying: not an Exception, so nothing records or cleans up."""


def test_a_residual_run_killed_after_a_checkpoint_resumes_to_the_same_weights(tmp_path,
                                                                             monkeypatch):
    """The reference's state (its plan and place in it) is part of the env state that
    the checkpoint carries: the resumed run flies the same actions and ends with the
    uninterrupted run's weights."""
    table = {**TINY["ppo"], "n_envs": 2}
    (tmp_path / "ppo.yml").write_text(yaml.safe_dump({"default": table}), encoding="utf-8")

    def argv(out: str, *extra: str) -> list[str]:
        return ["--env", SLEW, "--algo", "ppo", "--timesteps", "384", "--seed", "0",
                "--out", str(tmp_path / out), "--hyperparams", str(tmp_path / "ppo.yml"),
                "--no-progress", "--eval-freq", "0", "--checkpoint-freq", "128",
                "--residual-on", "scp-openloop", *extra]

    assert train.main(argv("a")) == 0
    original = callbacks.AtomicCheckpointCallback._on_step

    def dying_on_step(self):
        if self.saved and self.model.num_timesteps >= 200:
            raise _Killed
        return original(self)

    with monkeypatch.context() as patch:
        patch.setattr(callbacks.AtomicCheckpointCallback, "_on_step", dying_on_step)
        with pytest.raises(_Killed):
            train.main(argv("b"))
    assert train.main(argv("b", "--resume")) == 0
    runs = yaml.safe_load((tmp_path / "b" / "config.yml").read_text())["runs"]
    assert [r["start_timesteps"] for r in runs] == [0, 128]
    first = PPO.load(tmp_path / "a" / "model.zip", device="cpu").policy.state_dict()
    second = PPO.load(tmp_path / "b" / "model.zip", device="cpu").policy.state_dict()
    assert all(torch.equal(first[k], second[k]) for k in first)
    assert not torch.equal(first["action_net.weight"], torch.zeros_like(first["action_net.weight"]))

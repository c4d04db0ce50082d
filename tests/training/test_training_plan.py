"""The run plan: made from the command line only by ``training.train.prepare``, frozen,
checked on construction; the env ids the training script reads off the sc-envs registry."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import pytest
import yaml

from baselines.common.errors import UsageError
from sc_envs import registry
from training import arguments, env_ids, train
from training.plan import EVAL_SEED_OFFSET, RunPlan

TINY_PPO = {"n_envs": 1, "policy": "MlpPolicy", "n_steps": 64, "batch_size": 32,
            "n_epochs": 1, "policy_kwargs": "dict(net_arch=[8])"}


def _plan(tmp_path: Path, *extra: str) -> RunPlan:
    hyperparams = tmp_path / "ppo.yml"
    hyperparams.write_text(yaml.safe_dump({"default": TINY_PPO}))
    argv = ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "1e3", "--out",
            str(tmp_path / "out"), "--hyperparams", str(hyperparams), "--device", "cpu", *extra]
    return train.prepare(train.build_parser().parse_args(argv), argv)


def test_the_plan_holds_every_setting_as_a_field_and_no_namespace(tmp_path):
    plan = _plan(tmp_path, "--eval-freq", "128", "--eval-episodes", "2", "--no-progress",
                 "--checkpoint-freq", "256", "--seed", "4")
    assert (plan.total_timesteps, plan.seed, plan.eval_freq, plan.eval_episodes,
            plan.checkpoint_freq, plan.progress, plan.vec_env, plan.requested_device,
            plan.device, plan.torch_threads, plan.verbose) == (
        1000, 4, 128, 2, 256, False, "dummy", "cpu", "cpu", 1, 0)
    assert plan.checkpoint_dir == tmp_path / "out" / "checkpoints"
    assert not any(isinstance(getattr(plan, f.name), argparse.Namespace)
                   for f in dataclasses.fields(plan))
    assert isinstance(plan.argv, tuple) and plan.argv[:2] == ("--env", "Pendulum-v1")
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.seed = 5  # type: ignore[misc]
    assert EVAL_SEED_OFFSET == 10_000


@pytest.mark.parametrize("change, message", [
    ({"algo": "a2c"}, "algo must be one of ppo, sac, td3"),
    ({"vec_env": "threads"}, "vec_env must be one of dummy, subproc"),
    ({"multi_agent": True, "vec_env": "subproc"}, "--vec-env subproc is not available"),
    ({"total_timesteps": 0}, "total_timesteps must be an integer in [1, "),
    ({"seed": -1}, "seed must be an integer in [0, 2147483647]"),
    ({"eval_freq": 1.5}, "eval_freq must be an integer"),
    ({"eval_episodes": 0}, "eval_episodes must be an integer in [1, inf]"),
    ({"checkpoint_freq": True}, "checkpoint_freq must be an integer"),
    ({"torch_threads": 0}, "torch_threads must be an integer"),
    ({"verbose": 3}, "verbose must be an integer in [0, 2]"),
    ({"resume_state": {"point": "rollout_start"}}, "needs the checkpoint it belongs to"),
])
def test_an_invalid_plan_cannot_be_made(change, message, tmp_path):
    with pytest.raises(UsageError, match=message.replace("[", r"\[").replace("(", r"\(")):
        dataclasses.replace(_plan(tmp_path), **change)


def test_a_checkpoint_beyond_the_budget_is_refused(tmp_path):
    from baselines.common.checkpoints import Checkpoint

    plan = _plan(tmp_path)
    with pytest.raises(UsageError, match="checkpoint is at 2000 steps, beyond --timesteps 1000"):
        dataclasses.replace(plan, checkpoint=Checkpoint.at(plan.checkpoint_dir, 2000))


def test_env_ids_come_from_the_sc_envs_registry():
    assert all(env_ids.is_multi_agent(i) for i in registry.env_ids("pettingzoo"))
    assert not any(env_ids.is_multi_agent(i) for i in registry.env_ids("gymnasium"))
    assert not env_ids.is_multi_agent("Pendulum-v1")
    for env_id in [*registry.ENVS, "Pendulum-v1"]:
        assert env_ids.unknown_env_message(env_id) is None
    message = env_ids.unknown_env_message("sc_envs/Slwe-v0")
    assert message.startswith(registry.unknown_env_message("sc_envs/Slwe-v0"))
    assert message.endswith("(or any registered Gymnasium id)")
    for multi in registry.env_ids("pettingzoo"):
        env = env_ids.make_parallel_env(multi)
        assert type(env) is type(registry.make(multi))
    with pytest.raises(ValueError, match="not a multi-agent env"):
        env_ids.make_parallel_env("sc_envs/Slew-v0")


@pytest.mark.parametrize("text, value", [("64", 64), ("1e3", 1000), ("2.5e1", 25),
                                         (str(2**53), 2**53)])
def test_step_counts_parse_integers_in_any_notation(text, value):
    assert arguments.step_count(1)(text) == value


@pytest.mark.parametrize("text, message", [
    ("2.5", "expected an integer, got '2.5'"), ("inf", "expected an integer, got 'inf'"),
    ("x", "expected an integer, got 'x'"), ("0", "expected an integer in [1, 2**53], got '0'"),
    (str(2**53 + 1), "in [1, 2**53]")])
def test_bad_step_counts_are_one_line(text, message):
    with pytest.raises(argparse.ArgumentTypeError) as error:
        arguments.step_count(1)(text)
    assert message in str(error.value)


@pytest.mark.parametrize("text", ["-1", "1.5", str(2**31), "seven"])
def test_bad_seeds_name_the_seed_and_its_range(text):
    with pytest.raises(argparse.ArgumentTypeError,
                       match=rf"expected an integer seed in \[0, 2147483647\], got '{text}'"):
        arguments.seed(text)
    assert arguments.seed("0") == 0 and arguments.seed(str(2**31 - 1)) == 2**31 - 1

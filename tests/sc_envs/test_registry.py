"""The env registry (``sc_envs.registry``): what an entry must say, one entry per id, lookups
that name close matches, and adding an env with one ``register_env`` call, which the contract
test (``tests/test_env_contract.py``) then covers with no other edit."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import gymnasium as gym
import pytest
from pettingzoo import ParallelEnv

import sc_envs
from sc_envs import EnvEntry, MainMetric, TrajectoryPlot, env_entry, env_ids, register_env
from tests import test_env_contract as contract
from tests.sc_envs import toy_env_plugin as toy

ROOT = Path(__file__).resolve().parents[2]
SLEW = "sc_envs/Slew-v0"


def test_every_entry_is_made_by_sc_envs_make_and_listed_by_kind():
    assert env_ids() == tuple(sc_envs.ENVS)
    assert set(env_ids("gymnasium")) | set(env_ids("pettingzoo")) == set(sc_envs.ENVS)
    for env_id in env_ids("gymnasium"):
        env = sc_envs.make(env_id)
        assert isinstance(env.unwrapped, gym.Env) and env.spec.id == env_id in gym.registry
        assert env.spec.max_episode_steps == env_entry(env_id).max_episode_steps
        env.close()
    for env_id in env_ids("pettingzoo"):
        assert isinstance(sc_envs.make(env_id), ParallelEnv) and env_entry(env_id).multi_agent


def test_registering_an_entry_again_is_a_no_op_and_another_under_its_id_an_error():
    entry = env_entry(SLEW)
    assert register_env(entry) is entry and len(sc_envs.ENVS) == len(env_ids())
    with pytest.raises(ValueError, match="registered already"):
        register_env(dataclasses.replace(entry, summary="another slew"))
    assert env_entry(SLEW) is entry
    with pytest.raises(TypeError):
        sc_envs.ENVS["sc_envs/Other-v0"] = entry  # read-only: entries come in by register_env


def test_unknown_ids_raise_naming_close_matches():
    with pytest.raises(KeyError, match=r"unknown env id 'sc_envs/Slew-v1'.*did you mean "
                                       r"sc_envs/Slew-v0"):
        env_entry("sc_envs/Slew-v1")
    with pytest.raises(KeyError, match="unknown env id"):
        sc_envs.make("Nope-v0")


@pytest.mark.parametrize("change, fragment", [
    ({"kind": "gym"}, "kind must be"),
    ({"entry_point": "sc_envs.envs.slew.env.SlewEnv"}, "entry_point must be 'module:attribute'"),
    ({"vector_entry_point": "a:b:c"}, "vector_entry_point must be"),
    ({"kind": "pettingzoo"}, "takes no vector_entry_point or max_episode_steps"),
])
def test_malformed_entries_are_refused_naming_the_field(change, fragment):
    with pytest.raises(ValueError, match=fragment):
        dataclasses.replace(env_entry(SLEW), **change)


def test_main_metric_picks_the_best_finite_value_and_the_plot_spec_keeps_set_keys():
    lower = MainMetric("final_time_s", lower_is_better=True)
    values = {"a": 3.0, "b": float("nan"), "c": 2.0}
    assert lower.best(values) == "c" and MainMetric("r", False).best(values) == "a"
    assert lower.best({"a": float("inf")}) is None
    assert TrajectoryPlot(y="e").as_dict() == {"y": "e"}
    assert TrajectoryPlot("e", "t", "time", log_y=True).as_dict() == {
        "y": "e", "x": "t", "x_label": "time", "log_y": True}


def test_the_toy_env_of_the_next_test_is_registered_in_its_subprocess_only():
    assert isinstance(toy.ENTRY, EnvEntry)
    assert toy.ENTRY.id not in sc_envs.ENVS and toy.ENTRY.id not in gym.registry


def test_a_registry_entry_is_all_the_contract_test_needs_to_cover_a_new_env(tmp_path):
    """The contract test, run unchanged with the toy env registered by a pytest plugin,
    collects a case of every clause that applies to it, and each passes."""
    report = tmp_path / "contract.xml"
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "tests.sc_envs.toy_env_plugin",
         "-p", "no:cacheprovider", "-o", "addopts=", "-q", "-k", "DoubleIntegrator",
         f"--junitxml={report}", "tests/test_env_contract.py"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    outcomes = {}
    for case in ET.parse(report).iter("testcase"):
        failed = [child.tag for child in case if child.tag != "system-out"]
        outcomes[case.get("name")] = failed[0] if failed else "passed"
    assert outcomes and all(toy.ENTRY.id in name for name in outcomes)
    assert set(outcomes.values()) == {"passed"}, outcomes
    clauses = {name.split("[", 1)[0] for name in outcomes}
    assert clauses == set(contract.applicable_tests(toy.ENTRY))
    assert {"test_api_checkers_pass_without_warnings", "test_main_metric_is_in_the_final_info",
            "test_same_seed_same_episode_other_seed_other_rollout"} <= clauses

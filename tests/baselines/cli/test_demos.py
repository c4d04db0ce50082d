"""``sc-baselines demos``: the dataset Minari reads back, the recorded actions are the policy's,
usage errors (exit 2, one line, nothing written) and failed rollouts (exit 1, nothing left)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

pytest.importorskip("minari")

import minari

from baselines.cli.main import main
from baselines.demos import load_demonstrations, minari_root
from baselines.evaluation.evaluate import make_env
from baselines.policies import heuristics, make_policy

SLEW = "sc_envs/Slew-v0"
DATASET = "sc_envs/slew-eigenaxis-pd-v0"


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _demos(root, *more, dataset=DATASET, episodes="3", seed="5"):
    return ["demos", "--env", SLEW, "--policy", "eigenaxis-pd", "--episodes", episodes,
            "--seed", seed, "--out", dataset, "--data-path", str(root), *more]


def _tree(root) -> list[str]:
    """Every file and directory under ``root``, relative, sorted."""
    return sorted(os.path.relpath(os.path.join(d, n), root)
                  for d, dirs, files in os.walk(root) for n in (*dirs, *files))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 3-episode eigenaxis-pd dataset of Slew-v0 (seeds 5, 6, 7) and its JSON summary."""
    root = tmp_path_factory.mktemp("datasets")
    code = main(_demos(root, "--json"))
    assert code == 0
    return root


def test_dataset_reads_back_with_the_env_spaces_episodes_and_metadata(recorded):
    with minari_root(recorded):
        dataset = minari.load_dataset(DATASET)
    env = make_env(SLEW)
    assert dataset.observation_space == env.observation_space
    assert dataset.action_space == env.action_space
    assert dataset.total_episodes == 3
    episodes = list(dataset.iterate_episodes())
    assert dataset.total_steps == sum(len(e.actions) for e in episodes)
    for episode in episodes:
        assert len(episode.observations) == len(episode.actions) + 1
        assert episode.terminations[-1] or episode.truncations[-1]
    meta = dataset.storage.metadata
    assert meta["algorithm_name"] == "eigenaxis-pd"
    ours = meta["sc_envs"]
    assert ours["env"] == SLEW and ours["policy"]["name"] == "eigenaxis-pd"
    assert ours["policy"]["version"] == ours["versions"]["sc-envs"]
    assert ours["seeds"] == [5, 6, 7] == [e["seed"] for e in ours["episodes"]]
    assert [int(m["seed"]) for m in dataset.storage.get_episode_metadata([0, 1, 2])] == [5, 6, 7]
    # eigenaxis-pd meets the 0.1 deg goal on every Slew-v0 seed it was measured on
    assert all(e["success"] and e["termination"] == "terminated" for e in ours["episodes"])
    recovered = dataset.recover_environment()
    assert recovered.spec.id == SLEW and recovered.observation_space == env.observation_space


def test_recorded_actions_are_the_policys_and_replay_to_the_same_observations(recorded):
    dataset = load_demonstrations(DATASET, recorded)
    episode = next(e for e in dataset.iterate_episodes() if e.id == 1)
    env = dataset.recover_environment()
    policy = make_policy("eigenaxis-pd", SLEW)
    observation, _ = env.reset(seed=6)
    policy.reset(env, seed=6)
    for t, action in enumerate(episode.actions):
        np.testing.assert_array_equal(observation, episode.observations[t])
        np.testing.assert_array_equal(policy.predict(observation)[0], action)
        observation, reward, terminated, _, _ = env.step(action)
        assert reward == episode.rewards[t]
    np.testing.assert_array_equal(observation, episode.observations[-1])
    assert terminated


def test_json_summary_and_default_root_from_the_environment(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "env-root"))
    argv = [a for a in _demos("unused", "--json", episodes="2") if a not in
            ("--data-path", "unused")]
    code, out, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    summary = json.loads(out)
    assert summary["status"] == "ok" and summary["episodes"] == 2
    assert summary["seeds"] == [5, 6] and summary["success_rate"] == 1.0
    assert summary["path"] == str(tmp_path / "env-root" / DATASET)
    assert summary["size_bytes"] == sum(p.stat().st_size for p in
                                        (tmp_path / "env-root" / DATASET).rglob("*")
                                        if p.is_file())
    assert minari.load_dataset(DATASET).total_episodes == 2


@pytest.mark.parametrize("where", ["flag", "environment"])
def test_a_relative_root_records_and_reads_back(where, tmp_path, capsys, monkeypatch):
    # Minari joins a relative root to paths it has rooted already (DIR/.../DIR/...): the
    # command hands it the root made absolute, from the flag or MINARI_DATASETS_PATH.
    monkeypatch.chdir(tmp_path)
    argv = _demos("rel/root", episodes="2")
    if where == "environment":
        monkeypatch.setenv("MINARI_DATASETS_PATH", "rel/root")
        argv = argv[:-2]
    code, _, err = _run(argv, capsys)
    assert (code, err) == (0, "")
    assert load_demonstrations(DATASET, "rel/root" if where == "flag" else None
                               ).total_episodes == 2
    assert (tmp_path / "rel" / "root" / DATASET / "data" / "main_data.hdf5").is_file()


def test_force_replaces_an_existing_dataset(tmp_path, capsys):
    assert _run(_demos(tmp_path, episodes="1"), capsys)[0] == 0
    code, out, err = _run(_demos(tmp_path, "--force", episodes="2", seed="0"), capsys)
    assert code == 0 and err == "" and out.count("\n") == 1
    dataset = load_demonstrations(DATASET, tmp_path)
    assert dataset.total_episodes == 2 and dataset.storage.metadata["sc_envs"]["seeds"] == [0, 1]
    assert not [p for p in _tree(tmp_path) if p.startswith(".")]  # no staging left


@pytest.mark.parametrize("argv,message", [
    (_demos("{root}", dataset="slew-eigenaxis-pd"), "not a Minari dataset id"),
    (_demos("{root}", dataset="sc_envs/slew v0"), "not a Minari dataset id"),
    (_demos("{root}", dataset="sc_envs/.hidden-v0"), "not a Minari dataset id"),
    (_demos("{root}", episodes="0"), "--episodes"),
    (["demos", "--env", SLEW, "--policy", "nope", "--out", DATASET, "--data-path", "{root}"],
     "unknown policy 'nope'"),
    (["demos", "--env", SLEW, "--policy", "tangential-thrust", "--out", DATASET,
      "--data-path", "{root}"], "does not apply"),
    (["demos", "--env", "Nope-v0", "--policy", "zero", "--out", DATASET, "--data-path",
      "{root}"], "unknown env id"),
    (["demos", "--env", "areostationary_phasing_v0", "--policy", "passivity", "--out",
      DATASET, "--data-path", "{root}"], "single-agent envs only"),
    (_demos("{root}", "--env-kwargs", '{"wobble": 1}'), "--env-kwargs"),
    (_demos("{root}", "--policy-kwargs", "[1]"), "--policy-kwargs"),
    (_demos("{root}/file"), "is a file"),
])
def test_usage_errors_exit_2_with_one_line_and_write_nothing(argv, message, tmp_path, capsys):
    root = tmp_path / "root"
    root.mkdir()
    (root / "file").write_text("not a directory")
    code, out, err = _run([a.replace("{root}", str(root)) for a in argv], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err, err
    assert _tree(root) == ["file"]


def test_an_existing_dataset_is_refused_without_force_and_kept(recorded, capsys):
    before = _tree(recorded)
    code, out, err = _run(_demos(recorded, episodes="1"), capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "exists" in err and "--force" in err
    assert _tree(recorded) == before


def test_a_policy_failing_mid_episode_exits_1_and_leaves_nothing(tmp_path, capsys,
                                                                  monkeypatch):
    predict = heuristics.EigenaxisPD.predict
    calls = []

    def failing(self, observation, *args, **kwargs):
        calls.append(1)
        if len(calls) > 150:  # in the second episode (the first of seed 5 has < 150 steps)
            raise RuntimeError("wheel driver fault")
        return predict(self, observation, *args, **kwargs)

    monkeypatch.setattr(heuristics.EigenaxisPD, "predict", failing)
    root = tmp_path / "new-root"
    code, out, err = _run(_demos(root), capsys)
    assert code == 1 and out == "" and err.count("\n") == 1
    assert "seed 6" in err and "RuntimeError: wheel driver fault" in err
    assert not root.exists()


def test_a_failed_rollout_keeps_the_dataset_force_would_replace(recorded, capsys,
                                                                monkeypatch):
    before = {p: (recorded / p).stat().st_mtime_ns for p in _tree(recorded)}
    monkeypatch.setattr(heuristics.EigenaxisPD, "predict",
                        lambda self, *a, **k: (np.full(4, np.nan, np.float32), None))
    code, out, err = _run(_demos(recorded, "--force"), capsys)
    assert out == ""
    assert code == 1 and "non-finite action" in err and err.count("\n") == 1
    assert {p: (recorded / p).stat().st_mtime_ns for p in _tree(recorded)} == before


def test_a_failed_plan_exits_1_with_a_json_status_and_no_dataset(tmp_path, capsys):
    # A 10-node plan of a 47 h transfer fails: the policy would fly its zero fallback.
    code, out, err = _run(["demos", "--env", "sc_envs/OrbitRaise-v0", "--policy",
                           "scp-openloop", "--policy-kwargs",
                           '{"accept_unconverged": false, "planner_kwargs": {"nodes": 10}}',
                           "--episodes", "2", "--out", "sc_envs/orbit-raise-scp-v0",
                           "--data-path", str(tmp_path), "--json"], capsys)
    assert code == 1 and err.count("\n") == 1 and "the plan failed" in err
    record = json.loads(out)
    assert record["status"] == "failed" and "seed 0" in record["message"]
    assert _tree(tmp_path) == []


def test_a_saved_sb3_model_records_on_its_env_and_is_refused_on_another(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    for env_id in (SLEW, "sc_envs/OrbitRaise-v0"):
        (tmp_path / env_id.split("/")[1]).mkdir()
        PPO("MlpPolicy", make_env(env_id), n_steps=64, batch_size=64, seed=0,
            device="cpu").save(tmp_path / env_id.split("/")[1] / "model.zip")
    code, out, err = _run(["demos", "--env", SLEW, "--policy", f"sb3:{tmp_path / 'Slew-v0'}",
                           "--episodes", "1", "--out", "sc_envs/slew-untrained-ppo-v0",
                           "--data-path", str(tmp_path / "root"), "--json"], capsys)
    assert code == 0 and err == ""
    assert json.loads(out)["total_steps"] == 240  # the untrained agent never meets the goal
    code, out, err = _run(["demos", "--env", SLEW, "--policy",
                           f"sb3:{tmp_path / 'OrbitRaise-v0'}", "--out",
                           "sc_envs/slew-other-v0", "--data-path", str(tmp_path / "root")],
                          capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and "another env" in err
    assert _tree(tmp_path / "root" / "sc_envs") == ["namespace_metadata.json",
                                                   "slew-untrained-ppo-v0",
                                                   "slew-untrained-ppo-v0/data",
                                                   "slew-untrained-ppo-v0/data/main_data.hdf5",
                                                   "slew-untrained-ppo-v0/data/metadata.json"]

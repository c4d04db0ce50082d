"""``sc-baselines evaluate``: output files and their contents, determinism across --jobs,
error handling, and the per-agent loop of the multi-agent env."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pytest

from baselines.evaluate import (
    TIMING_COLUMNS,
    add_evaluate_arguments,
    evaluate,
    run_episode,
    run_evaluate_command,
)

SLEW = "sc_envs/Slew-v0"


def read_rows(path):
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def without_timing(rows):
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]


def test_jobs_do_not_change_the_episodes_apart_from_timing(tmp_path):
    for jobs in (1, 2):
        evaluate(SLEW, "random", 3, 5, tmp_path / f"jobs{jobs}", jobs=jobs)
    one, two = (read_rows(tmp_path / f"jobs{j}" / "episodes.csv") for j in (1, 2))
    assert list(one[0]) == list(two[0])  # same columns in the same order
    assert without_timing(one) == without_timing(two)
    assert [r["seed"] for r in one] == ["5", "6", "7"]
    assert len({r["return"] for r in one}) == 3  # seeds give different episodes


def test_outputs_are_complete_and_consistent(tmp_path):
    out = tmp_path / "run"
    result = evaluate(SLEW, "eigenaxis-pd", 2, 0, out, env_kwargs={"max_target_angle_deg": 30.0})
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "episodes.csv",
                                                      "summary.json", "trajectory.csv"]
    rows = read_rows(out / "episodes.csv")
    config = json.loads((out / "config.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    assert config["seeds"] == [0, 1] and config["env_kwargs"] == {"max_target_angle_deg": 30.0}
    assert "git_revision" in config and config["versions"]["numpy"] == np.__version__
    for row in rows:
        assert row["termination"] == "terminated" and row["success"] == "True"
        # the env's episode metrics from the final info, and the return they imply
        assert float(row["final_time_s"]) == pytest.approx(0.5 * int(row["length"]))
        assert float(row["return"]) == pytest.approx(
            -(float(row["final_time_s"]) + 0.01 * float(row["energy_J"])), rel=1e-9)
        assert float(row["target_angle_deg"]) <= 30.0
    returns = [float(r["return"]) for r in rows]
    stats = summary["metrics"]["return"]
    assert stats["mean"] == pytest.approx(np.mean(returns), rel=1e-12)
    assert stats["std"] == pytest.approx(np.std(returns, ddof=1), rel=1e-12)
    assert (stats["min"], stats["max"]) == (min(returns), max(returns))
    assert summary["success_rate"] == 1.0 and summary["n_errors"] == 0
    assert summary == result.summary
    trajectory = read_rows(out / "trajectory.csv")
    assert len(trajectory) == int(rows[0]["length"])  # first episode, every step
    assert float(trajectory[-1]["attitude_error_deg"]) <= 0.1


@pytest.mark.parametrize("kwargs, fragment", [
    ({"env_id": "Nope-v0"}, "unknown env"),
    ({"policy_name": "nope"}, "unknown policy"),
    ({"policy_name": "tangential-thrust"}, "does not apply"),
    ({"episodes": 0}, "--episodes"),
    ({"jobs": 0}, "--jobs"),
    ({"env_kwargs": {"wobble": 1}}, "--env-kwargs"),
    ({"policy_kwargs": {"wobble": 1}}, "bad keyword"),
])
def test_user_errors_raise_one_line_value_errors_and_write_nothing(tmp_path, kwargs, fragment):
    args = {"env_id": SLEW, "policy_name": "zero", "episodes": 1, "seed": 0,
            "out_dir": tmp_path / "out", **kwargs}
    with pytest.raises(ValueError, match=fragment) as err:
        evaluate(**args)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flag, text, fragment", [
    ("--env-kwargs", "{bad", "invalid JSON"), ("--policy-kwargs", "[1, 2]", "JSON object")])
def test_cli_rejects_bad_json(tmp_path, flag, text, fragment):
    parser = argparse.ArgumentParser()
    add_evaluate_arguments(parser)
    args = parser.parse_args(["--env", SLEW, "--policy", "zero", "--out", str(tmp_path),
                              flag, text])
    with pytest.raises(ValueError, match=fragment):
        run_evaluate_command(args)


def test_cli_runs_and_reports(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_evaluate_arguments(parser)
    args = parser.parse_args(["--env", "Slew-v0", "--policy", "zero", "--episodes", "1",
                              "--seed", "3", "--out", str(tmp_path / "o"),
                              "--env-kwargs", '{"target_angle_deg": 10}'])
    assert run_evaluate_command(args) == 0
    assert "success rate 0.00" in capsys.readouterr().out
    row = read_rows(tmp_path / "o" / "episodes.csv")[0]
    assert row["termination"] == "truncated" and row["length"] == "240"
    assert float(row["return"]) == -120.0


def test_an_episode_error_is_recorded_and_the_evaluation_goes_on(tmp_path, monkeypatch):
    from baselines.policies import heuristics

    calls = {"n": 0}
    original = heuristics.ZeroPolicy.predict

    def flaky(self, observation, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise FloatingPointError("boom")
        return original(self, observation, *args, **kwargs)

    monkeypatch.setattr(heuristics.ZeroPolicy, "predict", flaky)
    result = evaluate(SLEW, "zero", 2, 0, tmp_path)
    first, second = result.rows
    assert first["termination"] == "error" and "FloatingPointError: boom" in first["error"]
    assert first["length"] == 2
    assert second["termination"] == "truncated" and second["length"] == 240
    assert result.summary["n_errors"] == 1


def test_multi_agent_episode_uses_one_policy_per_agent():
    pytest.importorskip("sc_envs.areostationary_phasing_v0")
    from baselines.passivity import PassivityTeam
    from sc_envs import areostationary_phasing_v0

    kwargs = {"n_satellites": 4, "episode_sols": 0.05}
    row, trajectory = run_episode("areostationary_phasing_v0", "passivity", 2, kwargs,
                                  record_trajectory=True)
    # The team controller is the same law vectorised: the team return must agree.
    env = areostationary_phasing_v0.parallel_env(**kwargs)
    observations, _ = env.reset(seed=2)
    team = PassivityTeam()
    team.reset(env)
    total, steps = 0.0, 0
    while env.agents:
        actions, _ = team.predict(observations)
        observations, rewards, _, _, infos = env.step(actions)
        total += sum(rewards.values())
        steps += 1
    assert row["termination"] == "truncated" and row["length"] == steps
    assert row["return"] == pytest.approx(total, rel=1e-12)
    last = infos["satellite_0"]
    assert row["final_spacing_err_deg_max"] == pytest.approx(last["final_spacing_err_deg_max"])
    assert row["delta_v_m_s_max"] == pytest.approx(
        max(i["delta_v_m_s"] for i in infos.values()))
    assert len(trajectory) == steps

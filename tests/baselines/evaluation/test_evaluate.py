"""``sc-baselines evaluate``: output files and their contents, determinism across --jobs,
error handling (refused before any episode runs), failed plans counted and made fatal by
``--strict``, and the per-agent loop of the multi-agent env."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pytest

from baselines.cli.evaluate import add_evaluate_arguments, run_evaluate_command
from baselines.cli.main import main
from baselines.common.errors import UsageError
from baselines.evaluation.evaluate import TIMING_COLUMNS, evaluate, run_episode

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
    ({"env_id": "Nope-v0"}, "unknown env id 'Nope-v0'; known: sc_envs/Slew-v0"),
    ({"policy_name": "nope"}, "unknown policy 'nope'; valid for sc_envs/Slew-v0: eigenaxis-pd"),
    ({"policy_name": "tangential-thrust"}, "does not apply"),
    ({"policy_name": "sb3:"}, "needs a model path"),
    ({"episodes": 0}, "--episodes"),
    ({"episodes": 2.5}, "--episodes"),
    ({"seed": -1}, "--seed"),
    ({"seed": 2**63 - 1, "episodes": 2}, "past the largest seed"),
    ({"jobs": 0}, "--jobs"),
    ({"episodes": 10**12}, "needs about 8 PB of memory"),
    ({"jobs": 100_000, "episodes": 100_000}, "with --jobs 100000 needs about"),
    ({"env_kwargs": {"wobble": 1}}, "--env-kwargs"),
    ({"env_kwargs": {"control_step_s": 0.0}}, "--env-kwargs for sc_envs/Slew-v0"),
    ({"env_kwargs": [1]}, "expected a mapping"),
    ({"policy_kwargs": {"wobble": 1}}, "bad keyword"),
    ({"policy_name": "eigenaxis-pd", "policy_kwargs": {"damping": -1.0}}, "damping"),
])
def test_user_errors_are_usage_errors_before_anything_is_written(tmp_path, kwargs, fragment):
    args = {"env_id": SLEW, "policy_name": "zero", "episodes": 1, "seed": 0,
            "out_dir": tmp_path / "out", **kwargs}
    with pytest.raises(UsageError, match=fragment.replace("(", r"\(")) as err:
        evaluate(**args)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


def test_out_must_be_a_new_or_empty_directory_or_forced(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(UsageError, match="is a file"):
        evaluate(SLEW, "zero", 1, 0, tmp_path / "file")
    with pytest.raises(UsageError, match=r"lies under .* which is a file"):
        evaluate(SLEW, "zero", 1, 0, tmp_path / "file" / "run")
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(UsageError, match=r"holding other files \(notes.txt\)"):
        evaluate(SLEW, "zero", 1, 0, other, overwrite=True)
    assert (other / "notes.txt").read_text() == "mine"
    run = tmp_path / "run"
    evaluate(SLEW, "zero", 1, 0, run)
    before = (run / "summary.json").read_text()
    with pytest.raises(UsageError, match="holds an evaluation already; pass --force"):
        evaluate(SLEW, "zero", 1, 1, run)
    assert (run / "summary.json").read_text() == before  # untouched
    (run / "summary.json").unlink()  # as left by an interrupted evaluation
    with pytest.raises(UsageError, match="holds an incomplete evaluation"):
        evaluate(SLEW, "zero", 1, 1, run)
    result = evaluate(SLEW, "zero", 1, 1, run, overwrite=True)
    assert [r["seed"] for r in read_rows(run / "episodes.csv")] == ["1"]
    assert json.loads((run / "summary.json").read_text()) == result.summary


@pytest.mark.parametrize("flag, text, fragment", [
    ("--env-kwargs", "{bad", "invalid JSON"), ("--policy-kwargs", "[1, 2]", "JSON object"),
    ("--env-kwargs", '{"target_angle_deg": NaN}', "NaN is not a JSON number"),
    ("--policy-kwargs", '{"natural_frequency_rad_s": Infinity}', "Infinity is not")])
def test_cli_rejects_bad_json(tmp_path, flag, text, fragment):
    parser = argparse.ArgumentParser()
    add_evaluate_arguments(parser)
    args = parser.parse_args(["--env", SLEW, "--policy", "zero", "--out", str(tmp_path),
                              flag, text])
    with pytest.raises(UsageError, match=fragment):
        run_evaluate_command(args)
    assert not any(tmp_path.iterdir())


def test_cli_runs_and_reports(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_evaluate_arguments(parser)
    args = parser.parse_args(["--env", "Slew-v0", "--policy", "zero", "--episodes", "1",
                              "--seed", "3", "--out", str(tmp_path / "o"),
                              "--env-kwargs", '{"target_angle_deg": 10}'])
    assert run_evaluate_command(args) == 0
    assert capsys.readouterr().out == ("zero on sc_envs/Slew-v0: 1 episodes, success rate 0.00, "
                                       f"return -120 ± 0, errors 0 -> {tmp_path / 'o'}\n")
    row = read_rows(tmp_path / "o" / "episodes.csv")[0]
    assert row["termination"] == "truncated" and row["length"] == "240"
    assert float(row["return"]) == -120.0


def test_an_episode_error_is_recorded_and_the_evaluation_goes_on(tmp_path, monkeypatch,
                                                                  capsys):
    from baselines.policies import heuristics

    calls = {"n": 0}
    original = heuristics.ZeroPolicy.predict

    def flaky(self, observation, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise FloatingPointError("boom")
        return original(self, observation, *args, **kwargs)

    monkeypatch.setattr(heuristics.ZeroPolicy, "predict", flaky)
    result = evaluate(SLEW, "zero", 2, 0, tmp_path / "run")
    first, second = result.rows
    assert first["termination"] == "error" and "FloatingPointError: boom" in first["error"]
    assert first["length"] == 2
    assert second["termination"] == "truncated" and second["length"] == 240
    summary = result.summary
    assert summary["n_errors"] == 1 and summary["status"] == "errors"
    assert summary["message"] == ("1 of 2 episodes errored (first: seed 0: FloatingPointError: "
                                  "boom)")
    # The command line writes the results and exits 1 with the reason on one stderr line.
    calls["n"] = 0
    code = main(["evaluate", "--env", SLEW, "--policy", "zero", "--episodes", "2",
                 "--out", str(tmp_path / "cli")])
    out, err = capsys.readouterr()
    assert code == 1 and out == ("zero on sc_envs/Slew-v0: 2 episodes, success rate 0.00, "
                                 f"return -60.5 ± 84, errors 1 -> {tmp_path / 'cli'}\n")
    assert err == (f"sc-baselines: error: evaluate: {summary['message']} -> "
                   f"{tmp_path / 'cli'}\n")
    assert json.loads((tmp_path / "cli" / "summary.json").read_text())["n_errors"] == 1


def test_multi_agent_episode_uses_one_policy_per_agent():
    from baselines.policies.passivity import PassivityTeam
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


class _FailedSolve:
    """What a planner returns when its convex solver fails (``SCPResult``-like)."""

    def __init__(self, status="solver_error",
                 message="iteration 1: CLARABEL: Solver 'CLARABEL' failed"):
        self.scp = type("SCP", (), {"status": status, "message": message, "converged": False,
                                    "x": None, "t": None, "u": None})()
        self.final_time_s = float("nan")


def test_a_failed_plan_is_counted_and_strict_makes_it_exit_1(tmp_path, monkeypatch, capsys):
    """The pointing planner failing: the policy flies zero torque, the summary says so."""
    import baselines.ocp.pointing.solve as pointing

    monkeypatch.setattr(pointing, "solve_pointing", lambda **kwargs: _FailedSolve())
    argv = ["evaluate", "--env", "MultiTargetPointing-v0", "--policy", "scp-lqr",
            "--episodes", "1"]
    assert main([*argv, "--out", str(tmp_path / "lenient")]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out == ("scp-lqr on sc_envs/MultiTargetPointing-v0: 1 episodes, success rate 0.00, "
                   "return -97.74 ± 0, errors 0, failed plans 1 (solver_error: 1) -> "
                   f"{tmp_path / 'lenient'}\n")
    summary = json.loads((tmp_path / "lenient" / "summary.json").read_text())
    assert (summary["n_errors"], summary["n_failed_plans"]) == (0, 1)
    assert summary["failed_plan_statuses"] == {"solver_error": 1}
    assert summary["status"] == "failed_plans"
    assert "(fallback: zero)" in summary["message"]
    (row,) = read_rows(tmp_path / "lenient" / "episodes.csv")
    assert (row["plan_failed"], row["planning_status"]) == ("True", "solver_error")
    assert row["termination"] != "error" and int(row["targets_hit"]) == 0  # zero torque
    assert main([*argv, "--out", str(tmp_path / "strict"), "--strict"]) == 1
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("sc-baselines: error: evaluate: 1 of 1 "
                                                    "plans failed (solver_error: 1; first: "
                                                    "seed 0: iteration 1: CLARABEL")
    assert json.loads((tmp_path / "strict" / "config.json").read_text())["strict"] is True


@pytest.mark.parametrize("status, usable, policy_kwargs, failed", [
    ("max_iterations", True, {}, False),  # the pointing policy flies an unconverged plan...
    ("max_iterations", True, {"accept_unconverged": False}, True),  # ... unless told not to
    ("infeasible", False, {}, True),
])
def test_plan_failure_follows_the_policy(tmp_path, monkeypatch, status, usable, policy_kwargs,
                                         failed):
    import baselines.ocp.pointing.solve as pointing

    def solve(**kwargs):
        result = _FailedSolve(status, f"subproblem {status}")
        if usable:  # a plan holding the initial state
            k = kwargs["nodes"]
            result.scp.x = np.tile(np.asarray(kwargs["x_initial"]), (k, 1))
            result.scp.t = np.linspace(0.0, kwargs["t_f_s"], k)
            result.scp.u = np.zeros((k, kwargs["vehicle"].n_wheels))
        return result

    monkeypatch.setattr(pointing, "solve_pointing", solve)
    result = evaluate("MultiTargetPointing-v0", "scp-openloop", 1, 0, tmp_path / "run",
                      policy_kwargs=policy_kwargs)
    assert result.rows[0]["plan_failed"] is failed
    assert result.summary["n_failed_plans"] == int(failed)
    assert result.summary["planning_statuses"] == {status: 1}
    assert result.summary["status"] == ("failed_plans" if failed else "ok")


def test_non_planning_policies_have_no_plan_record(tmp_path):
    result = evaluate(SLEW, "zero", 1, 0, tmp_path / "run")
    assert "plan_failed" not in result.rows[0]
    assert (result.summary["n_failed_plans"], result.summary["planning_statuses"]) == (0, {})
    assert result.summary["status"] == "ok"


def test_a_model_of_another_env_or_device_is_refused_up_front(tmp_path):
    pytest.importorskip("stable_baselines3")  # optional: the `train` extra
    import gymnasium as gym
    from stable_baselines3 import PPO

    import sc_envs  # noqa: F401

    model = PPO("MlpPolicy", gym.make(SLEW), n_steps=64, batch_size=32,
                policy_kwargs={"net_arch": [8]}, device="cpu")
    (tmp_path / "slew").mkdir()
    model.save(tmp_path / "slew" / "model.zip")
    policy = f"sb3:{tmp_path / 'slew' / 'model.zip'}"
    result = evaluate(SLEW, policy, 1, 0, tmp_path / "ok")  # its own env: runs
    assert result.rows[0]["termination"] != "error"
    with pytest.raises(UsageError, match=r"takes actions of shape \(4,\), the env's are "
                                         r"\(3,\) \(a model of another env\?\)"):
        evaluate("OrbitRaise-v0", policy, 1, 0, tmp_path / "other")
    with pytest.raises(UsageError, match="device 'warp-drive' is not a torch device"):
        evaluate(SLEW, policy, 1, 0, tmp_path / "device",
                 policy_kwargs={"device": "warp-drive"})
    (tmp_path / "slew" / "vecnormalize.pkl").write_bytes(b"not a pickle")
    with pytest.raises(UsageError, match=r"vecnormalize.pkl' does not unpickle"):
        evaluate(SLEW, policy, 1, 0, tmp_path / "pickle")
    assert not any((tmp_path / name).exists() for name in ("other", "device", "pickle"))

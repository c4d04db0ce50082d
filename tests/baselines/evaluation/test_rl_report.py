"""``sc-baselines report``: tables checked against the evaluation CSVs, steps-to-90 % against
a synthetic learning curve, grouping of training seeds, plots, and one-line input errors.

The "agent" is a real evaluation (``eigenaxis-pd`` with softer gains, two gain settings
standing for two training seeds) relabelled ``sb3:<dir>/model.zip`` beside a training
``config.yml`` and a synthetic ``evaluations.npz``: the report reads only these files.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import shlex
import shutil

import numpy as np
import pytest
import yaml
from scipy.stats import trim_mean

import sc_envs
from baselines.cli.main import main as cli_main
from baselines.cli.report import add_report_arguments, run_report_command
from baselines.common.errors import UsageError
from baselines.evaluation.comparison import (
    group_policies,
    load_eval_runs,
    load_training_runs,
    main_metric,
    steps_to_threshold,
    threshold_90,
    trajectory_spec,
)
from baselines.evaluation.evaluate import evaluate
from baselines.evaluation.report import write_reports

ENV = "sc_envs/Slew-v0"
STEPS = np.array([1000.0, 2000.0, 3000.0, 4000.0, 5000.0])
# Eval-return offsets from the 90 % threshold: seed 0 first reaches it at 4000 steps, seed 1
# never, their mean at 5000.
OFFSETS = {0: [-50.0, -30.0, -10.0, 1.0, 5.0], 1: [-50.0, -40.0, -20.0, -3.0, -1.0]}


def _rows(path):
    with (path / "episodes.csv").open(newline="") as stream:
        return list(csv.DictReader(stream))


def _relabel(run_dir, policy):
    config = json.loads((run_dir / "config.json").read_text())
    config.update(policy=policy, policy_kwargs={})
    (run_dir / "config.json").write_text(json.dumps(config))
    rows = _rows(run_dir)
    for row in rows:
        row["policy"] = policy
    with (run_dir / "episodes.csv").open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    base = tmp_path_factory.mktemp("report")
    evaluate(ENV, "zero", 2, 0, base / "zero", progress=False)
    evaluate(ENV, "eigenaxis-pd", 2, 0, base / "pd", progress=False)
    reference_return = np.mean([float(r["return"]) for r in _rows(base / "pd")])
    threshold = threshold_90(reference_return)
    for seed, frequency in ((0, 0.15), (1, 0.18)):
        train = base / "train" / f"ppo_{seed}"
        train.mkdir(parents=True)
        (train / "config.yml").write_text(yaml.safe_dump({"env": ENV, "algo": "ppo",
                                                          "seed": seed}))
        curve = threshold + np.array(OFFSETS[seed])
        np.savez(train / "evaluations.npz", timesteps=STEPS.astype(int),
                 results=curve[:, None] + np.array([-1.0, 0.0, 1.0]),
                 ep_lengths=np.full((5, 3), 100))
        run = base / "agent" / f"seed{seed}"
        evaluate(ENV, "eigenaxis-pd", 2, 0, run, progress=False,
                 policy_kwargs={"natural_frequency_rad_s": frequency})
        _relabel(run, f"sb3:{train / 'model.zip'}")
    out = base / "out"
    paths = write_reports([base / "zero", base / "pd", base / "agent"], out,
                          [base / "train"], n_resamples=500, seed=3)
    return base, out, paths, threshold


def _table_row(text, policy):
    line = next(line for line in text.splitlines() if line.startswith(f"| `{policy}` |"))
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_one_report_per_env_with_plots(report):
    _, out, paths, _ = report
    assert paths == [out / "Slew-v0.md"]
    for name in ("Slew-v0_final_time_s.png", "Slew-v0_learning_curves.png",
                 "Slew-v0_trajectory.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in paths[0].read_text()
    assert not list(out.glob(".*"))  # no temporary file left


def test_policy_table_matches_csvs(report):
    base, out, _, _ = report
    text = (out / "Slew-v0.md").read_text()
    pd_rows = _rows(base / "pd")
    agent_rows = _rows(base / "agent" / "seed0") + _rows(base / "agent" / "seed1")
    pd = _table_row(text, "eigenaxis-pd")
    zero = _table_row(text, "zero")
    agent = _table_row(text, "sb3:ppo")
    assert (pd[1], zero[1], agent[1]) == ("reference", "baseline", "agent")
    # Units: the agent's two training seeds; a reference's episode seeds.
    assert (pd[2], agent[2]) == ("2 / 2", "2 / 4")
    assert (pd[3], zero[3], agent[3]) == ("1.00", "0.00", "1.00")
    returns = np.array([float(r["return"]) for r in pd_rows])
    assert pd[4] == f"{returns.mean():.4g} ± {returns.std(ddof=1):.2g}"
    assert zero[4] == "-120"  # identical episodes: no spread shown
    pd_time = trim_mean([float(r["final_time_s"]) for r in pd_rows], 0.25)
    agent_time = trim_mean([float(r["final_time_s"]) for r in agent_rows], 0.25)
    assert pd[6].split(" [")[0] == f"{pd_time:.4g}"
    assert agent[6].split(" [")[0] == f"{agent_time:.4g}"
    assert zero[6] == "–"  # no successful episode
    assert agent[7] == f"{agent_time / pd_time:.3g}" and pd[7] == "1"
    assert agent_time > pd_time  # softer gains: slower slews
    low, high = map(float, re.findall(r"\[(.+), (.+)\]", agent[6])[0])
    assert low <= agent_time <= high


def test_episode_metrics_table(report):
    base, out, _, _ = report
    text = (out / "Slew-v0.md").read_text()
    energy = np.array([float(r["energy_J"]) for r in _rows(base / "pd")])
    line = next(line for line in text.splitlines() if line.startswith("| `energy_J` |"))
    assert f"{energy.mean():.4g} ± {energy.std(ddof=1):.2g}" in line
    assert "| `policy_compute_s_per_step` |" not in text  # timing is in the policy table


def test_steps_to_90_percent(report):
    _, out, _, threshold = report
    text = (out / "Slew-v0.md").read_text()
    assert f"= {threshold:.4g}" in text
    row = _table_row(text.split("## Learning curves")[1], "sb3:ppo")
    assert row[3] == "0: 4000, 1: –"
    assert row[4] == "1/2"
    assert row[5] == "5000"


@pytest.mark.parametrize(("reference", "expected"), [(-100.0, -110.0), (50.0, 45.0),
                                                     (0.0, 0.0)])
def test_threshold_definition(reference, expected):
    assert threshold_90(reference) == pytest.approx(expected)


def test_main_metric_and_trajectory_plot_are_the_registry_s():
    for env_id, entry in sc_envs.ENVS.items():
        assert main_metric(env_id) is entry.main_metric
        assert trajectory_spec(env_id) == entry.trajectory.as_dict()
    slew = main_metric("sc_envs/Slew-v0")
    assert (slew.column, slew.lower_is_better, slew.successful_only) == ("final_time_s", True,
                                                                         True)
    assert slew.best({"a": 3.0, "b": float("nan"), "c": 2.0}) == "c"
    assert trajectory_spec("sc_envs/Slew-v0") == {"y": "attitude_error_deg",
                                                  "x": "final_time_s",
                                                  "x_label": "elapsed time [s]", "log_y": True}
    # An env the registry does not know (a run of another sc_envs version): the return.
    other = main_metric("sc_envs/Other-v9")
    assert (other.column, other.lower_is_better, other.successful_only) == ("return", False,
                                                                            False)
    assert trajectory_spec("sc_envs/Other-v9") == {"y": "reward"}


def test_steps_to_threshold_first_crossing():
    assert steps_to_threshold([1, 2, 3, 4], [0.0, 2.0, 1.0, 3.0], 1.5) == 2.0
    assert steps_to_threshold([1, 2], [0.0, 1.0], 1.5) is None


def test_report_is_reproducible(report, tmp_path):
    base, out, _, _ = report
    write_reports([base / "zero", base / "pd", base / "agent"], tmp_path, [base / "train"],
                  n_resamples=500, seed=3)
    assert (tmp_path / "Slew-v0.md").read_text() == (out / "Slew-v0.md").read_text()


def test_input_errors_are_one_line_and_write_nothing(report, tmp_path):
    base, _, _, _ = report
    out = tmp_path / "out"
    incomplete = tmp_path / "incomplete"
    shutil.copytree(base / "pd", incomplete)
    (incomplete / "summary.json").unlink()
    elsewhere = shutil.copytree(base / "train" / "ppo_0", tmp_path / "elsewhere")
    (elsewhere / "config.yml").write_text(yaml.safe_dump({"env": "sc_envs/OrbitRaise-v0",
                                                          "algo": "ppo", "seed": 0}))
    cases = [([tmp_path / "missing"], [], "not a directory"),
             ([base / "pd"], [elsewhere], "which no --runs directory evaluates"),
             ([base / "train" / "ppo_0"], [], "pass it with --training-runs"),
             ([incomplete], [], "incomplete evaluation"),
             ([base / "pd", base / "pd"], [base / "pd"], "pass it with --runs"),
             ([base / "pd", shutil.copytree(base / "pd", tmp_path / "dup")], [],
              "appears twice")]
    moved = shutil.copytree(base / "agent" / "seed0", tmp_path / "moved")
    shutil.copytree(elsewhere, tmp_path / "elsewhere_model")
    _relabel(moved, f"sb3:{tmp_path / 'elsewhere_model' / 'model.zip'}")
    cases.append(([moved], [], "was trained on sc_envs/OrbitRaise-v0"))
    for runs, trainings, message in cases:
        with pytest.raises(UsageError, match=message) as info:
            write_reports(runs, out, trainings, n_resamples=10)
        assert "\n" not in str(info.value)
        assert not out.exists()


@pytest.mark.parametrize("kwargs, message", [
    ({"n_resamples": 0}, "--resamples must be an integer >= 1"),
    ({"n_resamples": 10**12}, r"--resamples 1000000000000 needs about .* of memory"),
    ({"seed": -1}, "--bootstrap-seed must be an integer >= 0"),
])
def test_bad_bootstrap_settings_are_refused_before_writing(report, tmp_path, kwargs, message):
    base, _, _, _ = report
    with pytest.raises(UsageError, match=message):
        write_reports([base / "pd"], tmp_path / "out", **kwargs)
    assert not (tmp_path / "out").exists()


def test_report_out_that_is_a_file_is_refused(report, tmp_path):
    base, _, _, _ = report
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file", tmp_path / "file" / "below"):
        with pytest.raises(UsageError, match=r"--out: .*file"):
            write_reports([base / "pd"], out, n_resamples=10)


def test_env_kwargs_variants_get_separate_reports(report, tmp_path):
    base, _, _, _ = report
    variant = shutil.copytree(base / "pd", tmp_path / "variant")
    config = json.loads((variant / "config.json").read_text())
    config["env_kwargs"] = {"max_rate": 1}
    (variant / "config.json").write_text(json.dumps(config))
    paths = write_reports([base / "pd", variant], tmp_path / "out", n_resamples=10)
    assert [p.name for p in paths] == ["Slew-v0.md", "Slew-v0-max_rate=1.md"]
    assert "Env kwargs: `{\"max_rate\": 1}`" in paths[1].read_text()


def test_cli_arguments(report, tmp_path, capsys):
    base, _, _, _ = report
    parser = argparse.ArgumentParser()
    add_report_arguments(parser)
    args = parser.parse_args(["--runs", str(base / "pd"), str(base / "zero"), "--out",
                              str(tmp_path), "--resamples", "50", "--bootstrap-seed", "1"])
    assert run_report_command(args) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "Slew-v0.md")
    assert "(50 resamples, seed 1)" in (tmp_path / "Slew-v0.md").read_text()
    with pytest.raises(ValueError, match="--resamples"):
        write_reports([base / "pd"], tmp_path, n_resamples=0)


def test_agent_named_from_training_config_or_directory(report, tmp_path, monkeypatch):
    base, _, _, _ = report
    monkeypatch.chdir(tmp_path)  # a relative sb3 path resolves from the evaluation's ancestors
    relative = shutil.copytree(base / "agent" / "seed0", base / "agent_relative" / "seed0")
    _relabel(relative, "sb3:train/ppo_1/model.zip")
    by_pattern = shutil.copytree(base / "agent" / "seed1", tmp_path / "pattern")
    _relabel(by_pattern, f"sb3:{tmp_path / 'runs' / 'slew_sac-seed7' / 'model.zip'}")
    groups = group_policies(load_eval_runs([relative, by_pattern]))
    [(task, found)] = groups.items()
    assert task == (ENV, "{}")
    assert [(g.name, g.kind, list(g.units)) for g in found] == [
        ("sb3:ppo", "agent", ["seed 1"]), ("sb3:slew_sac", "agent", ["seed 7"])]


def test_commands_section_rebuilds_each_evaluation(report, tmp_path):
    base, out, _, _ = report
    text = (out / "Slew-v0.md").read_text().split("## Commands", 1)[1]
    lines = [line for line in text.splitlines() if line.startswith("sc-baselines evaluate")]
    assert len(lines) == 4  # zero, pd, two agent seeds
    (train_dir,) = [p for p in (base / "train").iterdir() if p.name == "ppo_0"]
    assert f"# {train_dir}: no command.txt" in text
    # The rebuilt line for the zero policy, run again, reproduces its episodes.
    words = shlex.split(next(line for line in lines if "--policy zero" in line))
    words[words.index("--out") + 1] = str(tmp_path / "again")
    assert cli_main(words[1:]) == 0
    timings = {"policy_reset_s", "policy_predict_s_per_step", "policy_compute_s_per_step",
               "episode_wall_s"}

    def physics(rows):  # wall-clock timings differ from run to run
        return [{k: v for k, v in r.items() if k not in timings} for r in rows]
    assert physics(_rows(tmp_path / "again")) == physics(_rows(base / "zero"))
    # Env and policy kwargs are part of the line.
    tuned = shutil.copytree(base / "pd", tmp_path / "tuned")
    config = json.loads((tuned / "config.json").read_text())
    config.update(env_kwargs={"max_rate": 1}, policy_kwargs={"natural_frequency_rad_s": 0.15})
    (tuned / "config.json").write_text(json.dumps(config))
    paths = write_reports([tuned], tmp_path / "out", n_resamples=10)
    assert ("--env-kwargs '{\"max_rate\": 1}' --policy-kwargs "
            "'{\"natural_frequency_rad_s\": 0.15}'") in paths[0].read_text()


def test_report_command_is_quoted(report, tmp_path, monkeypatch):
    base, _, _, _ = report
    monkeypatch.chdir(base)
    parser = argparse.ArgumentParser()
    add_report_arguments(parser)
    args = parser.parse_args(["--runs", "pd", "--training-runs", "train", "--out",
                              str(tmp_path), "--resamples", "20"])
    run_report_command(args)
    assert ("sc-baselines report --runs pd --training-runs train --out "
            f"{tmp_path} --resamples 20") in (tmp_path / "Slew-v0.md").read_text()


@pytest.mark.parametrize("env_kwargs, n_agents", [({}, 10), ({"n_satellites": 4}, 4)])
def test_multi_agent_learning_curve_is_the_team_return(tmp_path, env_kwargs, n_agents):
    # SB3's eval callback records one return per agent; evaluate reports the team's sum.
    run = tmp_path / "areo"
    run.mkdir()
    (run / "config.yml").write_text(yaml.safe_dump({
        "env": "areostationary_phasing_v0", "algo": "ppo", "seed": 0, "multi_agent": True,
        "env_kwargs": env_kwargs, "eval_env_kwargs": env_kwargs}))
    per_agent = np.array([[-3.0] * n_agents, [-1.0] * (n_agents - 1) + [-2.0]])
    np.savez(run / "evaluations.npz", timesteps=np.array([100, 200]), results=per_agent,
             ep_lengths=np.ones_like(per_agent))
    (loaded,) = load_training_runs([run])
    np.testing.assert_allclose(loaded.mean_return, [-3.0 * n_agents, -1.0 * n_agents - 1.0])


def test_failed_plans_are_named_under_the_policy_table(report, tmp_path):
    base, _, _, _ = report
    failed = shutil.copytree(base / "pd", tmp_path / "failed")
    rows = _rows(failed)
    for row, flag in zip(rows, ("True", "False")):
        row["plan_failed"] = flag
    with (failed / "episodes.csv").open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (path,) = write_reports([failed], tmp_path / "out", n_resamples=10)
    text = path.read_text()
    assert "Failed plans (the policy flew its fallback" in text
    assert "`eigenaxis-pd` 1 of 2 episodes" in text
    assert "| `plan_failed` |" not in text  # not an episode metric

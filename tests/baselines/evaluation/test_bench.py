"""``sc-baselines bench``: a tiny quick suite end to end (report files and contents), resume,
unavailable policies, suite validation before any work (exit 2 naming the item), failing
evaluations (exit 1 naming the runs), and the packaged default suite; training items
(validation, plan expansion, a tiny PPO training evaluated end to end, resume)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
from dataclasses import replace

import pytest

import sc_envs
from baselines.cli.main import main
from baselines.common.errors import UsageError
from baselines.evaluation.bench import load_suite, plan_runs
from baselines.evaluation.training_items import TrainingRun, training_state
from baselines.policies import registry

TINY_SUITE = """
name: tiny
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 3
    env_kwargs: {max_target_angle_deg: 60.0}
    metrics: [final_time_s, energy_J]
    main_metric: final_time_s
    trajectory: {x: final_time_s, y: attitude_error_deg, log_y: true}
    quick: {episodes: 2}
    policies:
      - zero
      - eigenaxis-pd
      - {name: random, quick: false}
      - scp-lqr
"""
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _scp_lqr_unavailable_on_slew(monkeypatch):
    """Make ``scp-lqr`` on Slew-v0 need a module that is not installed, as a planner still
    being written does, so that the tiny suite has an unavailable policy."""
    key = ("scp-lqr", "sc_envs/Slew-v0")
    monkeypatch.setitem(registry._FACTORIES, key,
                        replace(registry._FACTORIES[key], requires=("no_such_planner_module",)))


def bench(tmp_path, *flags):
    """``sc-baselines bench`` on ``tmp_path/suite.yaml`` (the tiny suite unless written)
    into ``tmp_path/out``: (exit code, output directory)."""
    suite = tmp_path / "suite.yaml"
    if not suite.exists():
        suite.write_text(TINY_SUITE)
    code = main(["bench", "--suite", str(suite), "--out", str(tmp_path / "out"), *flags])
    return code, tmp_path / "out"


def statuses(out):
    record = json.loads((out / "bench.json").read_text())
    return {r["policy"]: r["status"] for e in record["entries"] for r in e["runs"]}


def test_quick_bench_writes_the_report_tables_and_plots(tmp_path):
    code, out = bench(tmp_path, "--quick")
    assert code == 0
    assert statuses(out) == {"zero": "ran", "eigenaxis-pd": "ran",
                             "scp-lqr": "unavailable"}  # random is not quick
    report = (out / "REPORT.md").read_text()
    assert "## sc_envs/Slew-v0" in report
    assert "| policy | episodes | success | return | final_time_s | energy_J |" in report
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in report.splitlines() if line.startswith("| `")}
    assert rows["`zero`"][:4] == ["2", "0.00", "-120", "120"]  # never reaches the target
    assert rows["`eigenaxis-pd`"][:2] == ["2", "1.00"]
    assert float(rows["`eigenaxis-pd`"][3].split(" ± ")[0]) < 120.0
    assert "`scp-lqr`: unavailable (planner or policy module missing)" in report
    assert "| failed plans | errors |" in report
    for name in ("Slew-v0_final_time_s.png", "Slew-v0_trajectory.png"):
        assert f"]({name})" in report
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
    summary = json.loads((out / "Slew-v0" / "eigenaxis-pd" / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["success_rate"] == 1.0
    assert "load_average_1_5_15_min" in json.loads((out / "bench.json").read_text())


def test_resume_skips_complete_runs_and_reruns_changed_ones(tmp_path):
    bench(tmp_path, "--quick")
    csv_path = tmp_path / "out" / "Slew-v0" / "zero" / "episodes.csv"
    before = csv_path.stat().st_mtime_ns
    (tmp_path / "out" / "Slew-v0" / "eigenaxis-pd" / "summary.json").unlink()  # incomplete
    code, out = bench(tmp_path, "--quick", "--resume")
    assert code == 0
    assert statuses(out) == {"zero": "resumed", "eigenaxis-pd": "ran",
                             "scp-lqr": "unavailable"}
    assert csv_path.stat().st_mtime_ns == before
    # A different episode count is a different run: not skipped.
    _, out = bench(tmp_path, "--resume")
    assert statuses(out)["zero"] == "ran" and statuses(out)["random"] == "ran"


ENTRY = "entries:\n  - {env: sc_envs/Slew-v0, %s}\n"


@pytest.mark.parametrize("text, fragment", [
    ("entries: [", "invalid YAML"),
    ("name: x\n", "entries"),
    ("entries: []\n", "'entries' is empty"),
    ("colour: red\nentries:\n  - {env: Slew-v0, policies: [zero]}\n", "unknown keys ['colour']"),
    ("seed: -1\nentries:\n  - {env: Slew-v0, policies: [zero]}\n", "'seed' must be"),
    (ENTRY % "policies: [zero], colour: red", "entry 0 (sc_envs/Slew-v0) has unknown keys"),
    ("entries:\n  - {env: Nope-v0, policies: [zero]}\n", "entry 0: unknown env id 'Nope-v0'"),
    ("entries:\n  - {env: [1], policies: [zero]}\n", "unknown env id [1]"),
    ("entries:\n  - {env: Slew-v0, policies: [zero]}\n  - {env: Slew-v0, policies: [zero]}\n",
     "label"),
    (ENTRY % "policies: [nope]", "unknown policy 'nope'; valid for sc_envs/Slew-v0:"),
    (ENTRY % "policies: [tangential-thrust]", "'tangential-thrust' does not apply"),
    (ENTRY % "policies: ['sb3:']", "needs a model path"),
    (ENTRY % "policies: []", "'policies' must be a non-empty list"),
    (ENTRY % "policies: zero", "'policies' must be a non-empty list"),
    (ENTRY % "policies: [3]", "a policy item must be a name or a mapping"),
    (ENTRY % "policies: [{kwargs: {}}]", "needs a 'name'"),
    (ENTRY % "policies: [{name: zero, colour: red}]", "policy item 'zero' has unknown keys"),
    (ENTRY % "policies: [{name: zero, kwargs: [1]}]", "'kwargs' must be a mapping"),
    (ENTRY % "policies: [{name: zero, episodes: 0}]", "'episodes' must be an integer >= 1"),
    (ENTRY % "policies: [{name: zero, quick: 2}]", "'quick' must be true or false"),
    (ENTRY % "episodes: 2.5, policies: [zero]", "'episodes' must be an integer >= 1, got 2.5"),
    (ENTRY % "episodes: true, policies: [zero]", "'episodes' must be an integer >= 1"),
    (ENTRY % "seed: x, policies: [zero]", "'seed' must be an integer >= 0"),
    (ENTRY % "label: a/b, policies: [zero]", "'label' must be a name"),
    (ENTRY % "env_kwargs: [1], policies: [zero]", "'env_kwargs' must be a mapping"),
    (ENTRY % "metrics: final_time_s, policies: [zero]", "'metrics' must be a list"),
    (ENTRY % "main_metric: [a], policies: [zero]", "'main_metric' must be a name"),
    (ENTRY % "trajectory: {y: a, z: b}, policies: [zero]", "'trajectory' has unknown keys"),
    (ENTRY % "trajectory: {log_y: 1}, policies: [zero]", "'trajectory.log_y' must be true"),
    (ENTRY % "quick: {episodes: 0}, policies: [zero]", "'quick.episodes' must be"),
    (ENTRY % "quick: {seeds: [1]}, policies: [zero]", "'quick' has unknown keys"),
    (ENTRY % "env_kwargs: {target_angle_deg: .nan}, policies: [zero]",
     "suite.entries[0].env_kwargs.target_angle_deg is not a finite number"),
    # checked by building the env and the policies, still before any work
    (ENTRY % "env_kwargs: {wobble: 1}, policies: [zero]", "unknown option(s) ['wobble']"),
    (ENTRY % "quick: {env_kwargs: {control_step_s: 0}}, policies: [zero]", "control_step_s"),
    (ENTRY % "policies: [{name: eigenaxis-pd, kwargs: {gain: 3}}]", "bad keyword arguments"),
    (ENTRY % "policies: ['sb3:missing/model.zip']", "no model file"),
])
def test_bad_suites_exit_2_naming_the_item_before_any_work(tmp_path, capsys, text, fragment):
    (tmp_path / "suite.yaml").write_text(text)
    code, out = bench(tmp_path, "--quick")
    _, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("sc-baselines: error: bench: --suite")
    assert fragment in err
    assert not out.exists()


def test_suite_errors_are_usage_errors_for_python_callers(tmp_path):
    (tmp_path / "suite.yaml").write_text(ENTRY % "policies: [nope]")
    with pytest.raises(UsageError, match="unknown policy 'nope'"):
        load_suite(tmp_path / "suite.yaml")
    with pytest.raises(UsageError, match="cannot read"):
        load_suite(tmp_path / "missing.yaml")
    with pytest.raises(UsageError, match="cannot read"):
        load_suite(tmp_path)  # a directory
    (tmp_path / "latin1.yaml").write_bytes(b"name: caf\xe9\n")
    with pytest.raises(UsageError, match="not UTF-8"):
        load_suite(tmp_path / "latin1.yaml")


@pytest.mark.parametrize("flags, fragment", [
    ((), "holds an earlier bench; pass --resume to continue it, --force"),
    (("--resume", "--force"), "--resume and --force exclude each other"),
])
def test_an_existing_bench_is_resumed_or_forced_not_overwritten(tmp_path, capsys, flags,
                                                                 fragment):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "bench.json").write_text("{}")
    code, _ = bench(tmp_path, "--quick", *flags)
    assert code == 2 and fragment in capsys.readouterr().err
    assert (tmp_path / "out" / "bench.json").read_text() == "{}"


@pytest.mark.parametrize("out, fragment", [("file", "is a file"),
                                           ("file/below", "which is a file")])
def test_bench_out_that_is_or_lies_under_a_file_is_refused(tmp_path, capsys, out, fragment):
    (tmp_path / "file").write_text("x")
    (tmp_path / "suite.yaml").write_text(TINY_SUITE)
    code = main(["bench", "--suite", str(tmp_path / "suite.yaml"), "--out",
                 str(tmp_path / out)])
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and err.count("\n") == 1


def test_failing_evaluations_exit_1_naming_the_runs(tmp_path, capsys, monkeypatch):
    from baselines.policies import heuristics

    def broken(self, observation, *args, **kwargs):
        raise FloatingPointError("boom")

    monkeypatch.setattr(heuristics.ZeroPolicy, "predict", broken)
    code, out = bench(tmp_path, "--quick")
    stdout, err = capsys.readouterr()
    assert code == 1
    assert err.count("\n") == 1
    assert "1 of 3 runs failed: Slew-v0/zero had 2 errored episode(s)" in err
    summary = re.compile(r"bench: 2 ran, 0 resumed, 1 unavailable, 0 failed in \d+\.\d s; "
                         r"2 errored episode\(s\), 0 failed plan\(s\) -> "
                         + re.escape(str(out / "REPORT.md")))
    assert summary.fullmatch(stdout.splitlines()[-1]), stdout
    record = json.loads((out / "bench.json").read_text())  # written all the same
    zero = next(r for e in record["entries"] for r in e["runs"] if r["policy"] == "zero")
    assert (zero["status"], zero["n_errors"]) == ("ran", 2)
    assert "FloatingPointError: boom" in zero["message"]
    assert (out / "REPORT.md").is_file()
    # Resumed, the errored run still fails the bench.
    monkeypatch.undo()
    code, _ = bench(tmp_path, "--quick", "--resume")
    assert code == 1 and "Slew-v0/zero had 2 errored" in capsys.readouterr().err


def test_default_suite_covers_every_env_and_quick_is_smaller():
    suite = load_suite()
    full, quick = plan_runs(suite), plan_runs(suite, quick=True)
    assert {e.env for e in full} == set(sc_envs.env_ids())
    assert len({e.label for e in full}) == len(full)
    n_full = sum(r.episodes for e in full for r in e.runs if r.status != "unavailable")
    n_quick = sum(r.episodes for e in quick for r in e.runs if r.status != "unavailable")
    assert 0 < n_quick < n_full
    slew = {r.policy for r in full[0].runs}
    assert {"scp-lqr", "scp-openloop", "eigenaxis-pd", "zero", "random"} <= slew
    phasing = quick[-1]
    assert all(r.env_kwargs.get("episode_sols") == 20.0 for r in phasing.runs)


def test_report_settings_default_to_the_registry_and_a_suite_may_override_them():
    slew, phasing = plan_runs({"entries": [
        {"env": "Slew-v0", "policies": ["zero"]},
        {"env": "areostationary_phasing_v0", "main_metric": "final_spacing_err_deg_max",
         "trajectory": {"y": "reward"}, "policies": ["zero"]}]})
    registered = sc_envs.ENVS["sc_envs/Slew-v0"]
    assert slew.main_metric == registered.main_metric.column == "final_time_s"
    assert slew.trajectory == registered.trajectory.as_dict()
    assert (phasing.main_metric, phasing.trajectory) == ("final_spacing_err_deg_max",
                                                         {"y": "reward"})


def test_the_shipped_suite_resolves_the_report_settings_of_every_entry():
    # What bench.json records per entry (the registry's unless the suite overrides it).
    settings = {e.label: (e.main_metric, e.trajectory) for e in plan_runs(load_suite(),
                                                                          quick=True)}
    pointing = ("q_e_avg", {"y": "pointing_error_deg", "x": "time_s", "log_y": True})
    assert settings == {
        "Slew-v0": ("final_time_s", {"y": "attitude_error_deg", "x": "final_time_s",
                                     "x_label": "elapsed time [s]", "log_y": True}),
        "OrbitRaise-v0": ("final_time_h", {"y": "a_error_km", "x": "time_h"}),
        "OrbitRaise-v1": ("final_time_h", {"y": "a_error_km", "x": "time_h"}),
        "MultiTargetPointing-v0": pointing,
        "MultiTargetPointing-v0-mismatch": pointing,
        "MultiTargetPointing-v1": pointing,
        "MultiTargetPointing-v1-mismatch": pointing,
        "areostationary_phasing_v0": ("final_spacing_err_deg_max",
                                      {"y": "spacing_error_rad_absmax", "log_y": True}),
        "areostationary_phasing_v1": ("final_spacing_err_deg_max",
                                      {"y": "spacing_error_rad_absmax", "log_y": True}),
    }


# ----------------------------------------------------------------------------- training items
TINY_HYPERPARAMS = """
sc_envs/Slew-v0:
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  n_steps: 128
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16])"
"""
BAD_HYPERPARAMS = "sc_envs/Slew-v0: {n_envs: 1, n_steps: 128, colour: red}\n"


def training_suite(items: str) -> str:
    return f"""
name: tiny-train
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 1
    metrics: [final_time_s]
    main_metric: final_time_s
    policies:
      - zero
{items}"""


GOOD_ITEM = "      - {{train: ppo, timesteps: {steps}, seeds: {seeds}, hyperparams: hp.yml, " \
            "eval_freq: 0}}\n"


def plan_of(tmp_path, text, quick=False):
    (tmp_path / "suite.yaml").write_text(text)
    (tmp_path / "hp.yml").write_text(TINY_HYPERPARAMS)
    return plan_runs(load_suite(tmp_path / "suite.yaml"), quick=quick)


def trained(entry):
    return [run for run in entry.runs if run.training is not None]


@pytest.mark.parametrize("item, fragment", [
    ("{train: ppo, timesteps: 100, colour: red}", "unknown keys ['colour']"),
    ("{train: a2c, timesteps: 100}", "'train' must be one of ppo, sac, td3"),
    ("{train: ppo}", "'timesteps' must be a positive integer, got None"),
    ("{train: ppo, timesteps: 0}", "'timesteps' must be a positive integer, got 0"),
    ("{train: ppo, timesteps: true}", "'timesteps' must be a positive integer, got True"),
    ("{train: ppo, timesteps: 1e5}", "'timesteps' must be a positive integer"),
    ("{train: ppo, timesteps: 100, seeds: []}", "'seeds' must be a non-empty list"),
    ("{train: ppo, timesteps: 100, seeds: [1, 1]}", "distinct integers"),
    ("{train: ppo, timesteps: 100, seeds: 3}", "'seeds' must be"),
    ("{train: ppo, timesteps: 100, eval_freq: -1}", "'eval_freq' must be an integer >= 0"),
    ("{train: ppo, timesteps: 100, episodes: 0}", "'episodes' must be an integer >= 1"),
    ("{train: ppo, timesteps: 100, env_kwargs: [1]}", "'env_kwargs' must be a mapping"),
    ("{train: ppo, timesteps: 100, label: a/b}", "'label' must be a name"),
    ("{train: ppo, timesteps: 100, hyperparams: missing.yml}", "missing.yml' not found"),
    ("{train: ppo, timesteps: 100, quick: {episodes: 1}}", "'quick' has unknown keys"),
    ("{train: ppo, timesteps: 100, quick: {timesteps: -1}}", "'quick.timesteps' must be"),
    ("{train: ppo, timesteps: 100, quick: {seeds: [-1]}}", "(quick): 'seeds' must be"),
    ("{train: ppo, timesteps: 100, quick: 3}", "'quick' must be a mapping or false"),
])
def test_bad_training_items_raise_one_line_errors_naming_entry_and_key(tmp_path, item,
                                                                        fragment):
    (tmp_path / "suite.yaml").write_text(training_suite(f"      - {item}\n"))
    with pytest.raises(UsageError) as err:
        load_suite(tmp_path / "suite.yaml")
    message = str(err.value)
    assert fragment in message and "\n" not in message
    assert message.startswith("--suite: entry 0 (sc_envs/Slew-v0) training item")


def test_training_items_sharing_a_directory_are_refused(tmp_path):
    items = "      - {train: ppo, timesteps: 100}\n      - {train: ppo, timesteps: 200}\n"
    with pytest.raises(UsageError, match=r"sharing the directories .*ppo-seed0.*'label's"):
        plan_of(tmp_path, training_suite(items))
    items += "      - {train: PPO, timesteps: 300, label: long}\n"
    entry = plan_of(tmp_path, training_suite(items.split("\n", 1)[1]))[0]  # second + third
    assert [r.subdir for r in trained(entry)] == ["Slew-v0/ppo-seed0", "Slew-v0/long-seed0"]
    assert [r.training.algo for r in trained(entry)] == ["ppo", "ppo"]


def test_training_plan_expands_seeds_and_applies_quick_overrides(tmp_path):
    items = ("      - {train: ppo, timesteps: 5000, seeds: [3, 4], hyperparams: hp.yml,\n"
             "         quick: {timesteps: 256, seeds: [4], eval_freq: 0}}\n"
             "      - {train: sac, timesteps: 700, episodes: 2, quick: false,\n"
             "         env_kwargs: {max_target_angle_deg: 30.0}}\n")
    text = training_suite(items).replace("    episodes: 1\n", "    episodes: 5\n"
                                         "    env_kwargs: {max_target_angle_deg: 90.0}\n"
                                         "    quick: {episodes: 1, env_kwargs: "
                                         "{max_target_angle_deg: 45.0}}\n")
    full = trained(plan_of(tmp_path, text)[0])
    assert [(r.name, r.group, r.subdir, r.episodes, r.seed) for r in full] == [
        ("ppo-seed3", "ppo", "Slew-v0/ppo-seed3", 5, 0),  # evaluated on the entry's seeds
        ("ppo-seed4", "ppo", "Slew-v0/ppo-seed4", 5, 0),
        ("sac-seed0", "sac", "Slew-v0/sac-seed0", 2, 0)]
    ppo, _, sac = (r.training for r in full)
    assert (ppo.timesteps, ppo.seed, ppo.eval_freq, ppo.subdir) == (
        5000, 3, None, "Slew-v0/train-ppo-seed3")
    assert ppo.hyperparams == str(tmp_path / "hp.yml")  # relative to the suite file
    assert sac.hyperparams.endswith("training/hyperparams/sac.yml")
    assert ppo.env_kwargs == {"max_target_angle_deg": 90.0}  # default: the entry's
    assert sac.env_kwargs == {"max_target_angle_deg": 30.0}
    assert full[0].policy == "sb3:Slew-v0/train-ppo-seed3/model.zip"
    quick = trained(plan_of(tmp_path, text, quick=True)[0])
    assert [(r.name, r.episodes, r.training.timesteps, r.training.eval_freq,
             r.training.env_kwargs) for r in quick] == [
        ("ppo-seed4", 1, 256, 0, {"max_target_angle_deg": 45.0})]  # sac: quick: false


def test_default_suite_trains_ppo_on_slew_three_seeds_and_one_quick(tmp_path):
    full, quick = plan_runs(load_suite()), plan_runs(load_suite(), quick=True)
    budgets = [(r.training.algo, r.training.timesteps, r.training.seed) for r in trained(full[0])]
    assert budgets == [("ppo", 300_000, 0), ("ppo", 300_000, 1), ("ppo", 300_000, 2)]
    assert [(r.training.timesteps, r.training.seed) for r in trained(quick[0])] == [(2048, 0)]
    assert not any(trained(e) for e in full[1:])


def test_training_items_are_unavailable_without_the_training_package(tmp_path, monkeypatch):
    text = training_suite(GOOD_ITEM.format(steps=256, seeds=[0]))
    text += ("  - env: areostationary_phasing_v0\n    episodes: 1\n    policies:\n"
             "      - {train: ppo, timesteps: 256}\n")
    assert [trained(e)[0].status for e in plan_of(tmp_path, text)] == ["pending", "pending"]
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "training" else real_find_spec(name, *a))
    for entry in plan_of(tmp_path, text):
        (run,) = trained(entry)
        assert (run.status, run.training.status) == ("unavailable", "unavailable")
        assert "training package is not installed" in run.message


@pytest.fixture(scope="module")
def trained_bench(tmp_path_factory):
    """One bench of two PPO seeds (256 steps each) and one training that fails."""
    tmp_path = tmp_path_factory.mktemp("trained")
    (tmp_path / "hp.yml").write_text(TINY_HYPERPARAMS)
    (tmp_path / "bad.yml").write_text(BAD_HYPERPARAMS)
    (tmp_path / "suite.yaml").write_text(training_suite(
        GOOD_ITEM.format(steps=256, seeds=[0, 1])
        + "      - {train: ppo, label: bad, timesteps: 256, hyperparams: bad.yml}\n"))
    code, out = bench(tmp_path)
    return tmp_path, code, out, json.loads((out / "bench.json").read_text())


def test_trained_agents_are_evaluated_and_recorded(trained_bench):
    _, code, out, record = trained_bench
    assert code == 1  # the bad training fails; the others go on
    runs = {r["name"] or r["policy"]: r for r in record["entries"][0]["runs"]}
    for seed in (0, 1):
        run, train_dir = runs[f"ppo-seed{seed}"], out / "Slew-v0" / f"train-ppo-seed{seed}"
        assert run["status"] == "ran"
        assert run["policy"] == f"sb3:{train_dir / 'model.zip'}"
        training = run["training"]
        assert (training["status"], training["seed"], training["timesteps"]) == ("ran", seed, 256)
        assert training["num_timesteps"] == 256 and training["start_timesteps"] == 0
        assert training["wall_s"] > 0 and training["steps_per_s"] > 0
        for name in ("model.zip", "vecnormalize.pkl", "config.yml", "bench_train.log"):
            assert (train_dir / name).is_file(), name
        assert not (train_dir / "evaluations.npz").exists()  # eval_freq: 0
        summary = json.loads((out / "Slew-v0" / f"ppo-seed{seed}" / "summary.json").read_text())
        assert summary["episodes"] == 1
        config = json.loads((out / "Slew-v0" / f"ppo-seed{seed}" / "config.json").read_text())
        assert config["policy"] == run["policy"] and config["seed"] == 0
    bad = runs["bad-seed0"]
    assert bad["status"] == "failed" and bad["training"]["status"] == "failed"
    assert "exited with status 2" in bad["message"] and "colour" in bad["message"]
    assert record["training_wall_s"] > 0
    report = (out / "REPORT.md").read_text()
    assert "| `ppo-seed0` | 1 |" in report and "| `ppo-seed1` | 1 |" in report
    assert "| **ppo** (2 seeds) | 2 |" in report
    assert "- `ppo-seed1`: PPO, budget 256 steps, seed 1: 256 steps in" in report
    assert "- `bad-seed0`: failed (training failed: training.train exited" in report


def test_training_state_keeps_continues_or_restarts(trained_bench):
    tmp_path, _, out, record = trained_bench
    run = next(r for r in record["entries"][0]["runs"] if r["name"] == "ppo-seed0")
    spec = TrainingRun(**{k: v for k, v in run["training"].items()
                          if k in ("env", "algo", "timesteps", "seed", "hyperparams",
                                   "env_kwargs", "eval_freq", "eval_episodes", "subdir")})
    train_dir = out / spec.subdir
    assert training_state(spec, train_dir) == "done"
    assert training_state(replace(spec, timesteps=512), train_dir) == "continue"
    assert training_state(replace(spec, timesteps=128), train_dir) == "fresh"  # checkpoint 256
    assert training_state(replace(spec, seed=5), train_dir) == "fresh"
    assert training_state(replace(spec, env_kwargs={"max_target_angle_deg": 9.0}),
                          train_dir) == "fresh"
    changed = tmp_path / "hp_changed.yml"
    changed.write_text(TINY_HYPERPARAMS.replace("n_epochs: 1", "n_epochs: 2"))
    assert training_state(replace(spec, hyperparams=str(changed)), train_dir) == "fresh"
    assert training_state(spec, tmp_path / "nowhere") == "fresh"
    interrupted = tmp_path / "interrupted"  # killed before its final model.zip
    shutil.copytree(train_dir, interrupted)
    (interrupted / "model.zip").unlink()
    assert training_state(spec, interrupted) == "continue"
    shutil.rmtree(interrupted / "checkpoints")
    assert training_state(spec, interrupted) == "fresh"


def test_resume_keeps_finished_trainings_and_continues_longer_ones(trained_bench):
    tmp_path, _, out, _ = trained_bench
    models = [out / "Slew-v0" / f"train-ppo-seed{s}" / "model.zip" for s in (0, 1)]
    mtimes = [m.stat().st_mtime_ns for m in models]
    (tmp_path / "suite.yaml").write_text(training_suite(GOOD_ITEM.format(steps=256,
                                                                         seeds=[0, 1])))
    code, _ = bench(tmp_path, "--resume")
    record = json.loads((out / "bench.json").read_text())
    runs = {r["name"]: r for r in record["entries"][0]["runs"] if r["name"]}
    assert code == 0
    assert [(runs[f"ppo-seed{s}"]["status"], runs[f"ppo-seed{s}"]["training"]["status"])
            for s in (0, 1)] == [("resumed", "resumed")] * 2
    assert [m.stat().st_mtime_ns for m in models] == mtimes  # not retrained
    # A larger budget continues from the 256-step checkpoint and re-evaluates the new model.
    (tmp_path / "suite.yaml").write_text(training_suite(GOOD_ITEM.format(steps=512, seeds=[1])))
    code, _ = bench(tmp_path, "--resume")
    run = json.loads((out / "bench.json").read_text())["entries"][0]["runs"][1]
    assert code == 0 and run["status"] == "ran"
    training = run["training"]
    assert (training["status"], training["start_timesteps"], training["num_timesteps"]) == (
        "continued", 256, 512)
    log = (out / "Slew-v0" / "train-ppo-seed1" / "bench_train.log").read_text()
    commands = [line for line in log.splitlines() if line.startswith("$ ")]
    assert len(commands) == 2  # both attempts logged
    assert "--resume" not in commands[0] and commands[1].endswith("--resume")
    assert models[0].stat().st_mtime_ns == mtimes[0]

"""``python -m training.tune`` without a search: the zoo's spaces turned into entries the
training loads, the records (tables, best entry), the search algorithm and scheduler built
(Optuna TPE through Ray Tune, ASHA that stops a poor trial), the usage errors (one line, exit
2, nothing written) and the light import of the CLI module."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("optuna")  # optional: the `ray` extra
pytest.importorskip("ray")

import optuna

from baselines.common.errors import UsageError
from training import train, tune
from training.hyperparameters import (
    default_hyperparams_path,
    load_entry,
    parse_policy_kwargs,
    resolve_hyperparams,
)
from training.tune_records import BEST_NAME, best_row, read_search, write_best, write_tables
from training.tune_space import SPACES, entry_from_params, format_policy_kwargs

REPO = Path(__file__).resolve().parents[2]
PREFIX = "python -m training.tune: error: "


def _points(algo: str, n: int, seed: int = 3) -> list[dict]:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    points = []
    for _ in range(n):
        trial = study.ask()
        SPACES[algo](trial)
        points.append(dict(trial.params))
    return points


@pytest.mark.parametrize("algo", sorted(SPACES))
def test_sampled_entries_resolve_for_the_training(algo):
    base, _ = load_entry(default_hyperparams_path(algo), "sc_envs/Slew-v0")
    for params in _points(algo, 20):
        entry = entry_from_params(algo, params, base, 20_000)
        resolved = resolve_hyperparams(entry, algo)
        assert entry["n_timesteps"] == resolved.n_timesteps == 20_000
        assert resolved.n_envs == base["n_envs"]
        kwargs = resolved.algo_kwargs
        if algo == "ppo":
            assert kwargs["gamma"] == pytest.approx(1 - params["one_minus_gamma"])
            assert kwargs["gae_lambda"] == pytest.approx(1 - params["one_minus_gae_lambda"])
            assert kwargs["n_steps"] == params["n_steps"]
            assert resolved.env_wrappers == resolve_hyperparams(base, algo).env_wrappers
            policy = kwargs["policy_kwargs"]
            assert policy["log_std_init"] == -0.5  # kept from the Slew entry
            assert policy["activation_fn"].__name__ == {"tanh": "Tanh",
                                                        "relu": "ReLU"}[params["activation_fn"]]
            assert isinstance(kwargs["learning_rate"], float)  # the zoo's constant rate
        else:
            assert kwargs["gradient_steps"] == kwargs["train_freq"] == params["train_freq"]
            assert kwargs["gamma"] == params["gamma"]
        if algo == "td3":
            assert resolved.noise_type == params["noise_type"]
        if algo == "sac":
            assert kwargs["policy_kwargs"]["log_std_init"] == params["log_std_init"]


def test_policy_kwargs_round_trip():
    text = ("dict(net_arch=dict(pi=[128, 128], vf=[64]), activation_fn=nn.Tanh, "
            "log_std_init=-0.5, optimizer_class=th.optim.Adam, ortho_init=False)")
    parsed = parse_policy_kwargs(text)
    assert format_policy_kwargs(parsed) == text
    assert parse_policy_kwargs(format_policy_kwargs(parsed)) == parsed


def _row(trial_id, status, final, steps):
    return {"trial_id": trial_id, "status": status, "stopped_early": status == "stopped",
            "timesteps": steps, "evaluations": 2, "final_eval_return": final,
            "best_eval_return": final, "wall_s": 1.5, "params": _points("ppo", 1)[0]}


def test_best_is_among_trials_trained_to_the_budget(tmp_path):
    rows = [_row("a", "done", -50.0, 2048), _row("b", "stopped", -10.0, 1000),
            _row("c", "done", -20.0, 2048), _row("d", "error", None, None)]
    assert best_row(rows)["trial_id"] == "c"
    assert best_row([rows[1], rows[3]])["trial_id"] == "b"
    assert best_row([rows[3]]) is None
    write_tables(tmp_path, rows, "title")
    lines = (tmp_path / "trials.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("trial_id,status,stopped_early")
    assert "`c` (best)" in (tmp_path / "trials.md").read_text()


def test_best_entry_loads_in_the_training(tmp_path):
    settings = {"env": "sc_envs/Slew-v0", "algo": "ppo", "trials": 4, "timesteps": 4096,
                "seed": 7}
    base, _ = load_entry(default_hyperparams_path("ppo"), settings["env"])
    row = _row("c", "done", -20.0, 4096)
    entry = write_best(tmp_path, settings, base, row)
    raw, key = load_entry(tmp_path / BEST_NAME, settings["env"])
    assert key == settings["env"] and raw == entry
    argv = ["--env", settings["env"], "--algo", "ppo", "--hyperparams",
            str(tmp_path / BEST_NAME), "--out", str(tmp_path / "run")]
    plan = train.prepare(train.build_parser().parse_args(argv), argv)
    assert plan.total_timesteps == 4096  # the searched budget is the entry's n_timesteps
    assert plan.hyperparams.algo_kwargs["n_steps"] == row["params"]["n_steps"]
    assert plan.hyperparams.algo_kwargs["gamma"] == pytest.approx(
        1 - row["params"]["one_minus_gamma"])


def test_search_algorithm_and_scheduler_are_optuna_tpe_and_asha(tmp_path):
    from ray.tune.experiment import Trial
    from ray.tune.schedulers import ASHAScheduler, TrialScheduler
    from ray.tune.search.optuna import OptunaSearch

    from training.tune_run import describe, make_scheduler, make_searcher

    searcher = make_searcher("ppo", 0, 4)
    assert isinstance(searcher, OptunaSearch)
    config = searcher.suggest("t0")
    assert set(config) == set(_points("ppo", 1)[0])
    assert make_searcher("ppo", 0, 4).suggest("t0") == config  # seeded
    state = tmp_path / "asha_state.pkl"
    scheduler = make_scheduler(2000, 2, state)
    assert isinstance(scheduler, ASHAScheduler)
    record = describe("ppo", 0, 4, 2000, 2)
    assert record["search_algorithm"]["class"] == "ray.tune.search.optuna.OptunaSearch"
    assert record["search_algorithm"]["sampler"] == "optuna.samplers.TPESampler"
    assert record["scheduler"]["class"] == "ray.tune.schedulers.ASHAScheduler"
    assert record["scheduler"]["rungs"] == [1000, 2000]
    good, poor = (Trial("__fake", trial_id=name, stub=True) for name in ("good", "poor"))
    for trial in (good, poor):
        scheduler.on_trial_add(None, trial)
    assert scheduler.on_trial_result(None, good, {"timesteps": 1000, "eval_return": -1.0}) \
        == TrialScheduler.CONTINUE
    assert scheduler.on_trial_result(None, poor, {"timesteps": 1000, "eval_return": -9.0}) \
        == TrialScheduler.STOP
    # A restored experiment unpickles the scheduler as built; it reads its rungs back (cutoff
    # -5, the median of -1 and -9).
    fresh = make_scheduler(2000, 2, state)
    late = Trial("__fake", trial_id="late", stub=True)
    fresh.on_trial_add(None, late)
    assert fresh.on_trial_result(None, late, {"timesteps": 1000, "eval_return": -6.0}) \
        == TrialScheduler.STOP
    without = make_scheduler(2000, 2, tmp_path / "none.pkl")  # no saved rungs: no cutoff
    without.on_trial_add(None, late)
    assert without.on_trial_result(None, late, {"timesteps": 1000, "eval_return": -6.0}) \
        == TrialScheduler.CONTINUE


def _usage_error(capsys, argv) -> str:
    with pytest.raises(SystemExit) as exc:
        tune.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(PREFIX) and err.count("\n") == 1, err
    return err


def _args(out: Path, *extra: str) -> list[str]:
    return ["--env", "Pendulum-v1", "--algo", "ppo", "--trials", "2", "--timesteps", "1000",
            "--out", str(out), *extra]


@pytest.mark.parametrize(("extra", "message"), [
    (("--env", "NoSuchEnv-v0"), "NoSuchEnv-v0"),
    (("--trials", "0"), "--trials"),
    (("--algo", "a2c"), "--algo"),
    (("--address", "auto"), "--address needs --backend ray"),
    (("--backend", "ray", "--address", "127.0.0.1:1"), "no Ray cluster reachable"),
    (("--evaluations", "5000"), "--evaluations 5000 is more than --timesteps"),
    (("--cpus", "2", "--cpus-per-trial", "3"), "--cpus-per-trial 3"),
    (("--resume",), "no search to resume"),
])
def test_usage_errors_before_any_work(tmp_path, capsys, extra, message):
    out = tmp_path / "search"
    argv = _args(out)
    if extra[0] in ("--env", "--trials", "--algo"):
        argv[argv.index(extra[0]) + 1] = extra[1]
    else:
        argv += list(extra)
    assert message in _usage_error(capsys, argv)
    assert not out.exists()


def test_resume_needs_the_same_flags_and_an_unfinished_search(tmp_path, capsys):
    out = tmp_path / "search"
    (out / "ray").mkdir(parents=True)
    (out / "ray" / "experiment_state-x.json").write_text("{}")
    settings = {"env": "Pendulum-v1", "algo": "ppo", "trials": 2, "timesteps": 1000,
                "seed": 0, "evaluations": 4, "eval_episodes": 5, "n_envs": None,
                "hyperparams": str(default_hyperparams_path("ppo"))}
    (out / "search.json").write_text(json.dumps({"status": "running", "settings": settings}))
    assert "already holds a search" in _usage_error(capsys, _args(out))
    argv = _args(out, "--resume")
    argv[argv.index("--trials") + 1] = "3"
    assert "--trials 2, not 3" in _usage_error(capsys, argv)
    (out / "search.json").write_text(json.dumps({"status": "done", "settings": settings}))
    assert "is complete" in _usage_error(capsys, _args(out, "--resume"))
    assert read_search(out)["status"] == "done"


def test_the_cli_module_does_not_import_ray():
    code = ("import sys, training.tune; "
            "print(sorted(m for m in ('ray', 'optuna', 'torch') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, check=True)
    assert done.stdout.strip() == "[]"


def test_trial_command_is_the_training_scripts(tmp_path):
    from training.tune_trial import trial_argv

    setup = {"env": "Pendulum-v1", "algo": "ppo", "timesteps": 1000, "seed": 3,
             "evaluations": 4, "eval_episodes": 2, "torch_threads": 1}
    argv = trial_argv(setup, tmp_path, "resume")
    args = train.build_parser().parse_args(argv)
    assert (args.eval_freq, args.checkpoint_freq, args.seed, args.resume) == (250, 250, 3, True)
    assert args.hyperparams == tmp_path / "hyperparams.yml"


def _experiment(path: Path, trials: int, counter: int) -> Path:
    import pickle

    path.mkdir(parents=True, exist_ok=True)
    (path / "experiment_state-t.json").write_text(json.dumps(
        {"trial_data": [[{}, {"last_result_time": "-Infinity"}]] * trials}))
    (path / "search_gen_state-t.json").write_bytes(pickle.dumps({"counter": counter}))
    (path / "searcher-state-t.pkl").write_bytes(pickle.dumps({"study": list(range(50))}))
    (path / "tuner.pkl").write_bytes(pickle.dumps({"tuner": 1}))
    return path


def test_a_damaged_experiment_state_is_put_back_from_the_copy(tmp_path, capsys):
    from training.tune_state import COPY_DIR, repair_state, snapshot_state

    experiment = _experiment(tmp_path / "ray", trials=2, counter=3)
    assert not snapshot_state(experiment)  # the generator is a trial ahead: not one save
    assert not (tmp_path / COPY_DIR).exists()
    with pytest.raises(UsageError, match="no usable copy"):
        repair_state(experiment)
    _experiment(experiment, trials=3, counter=3)
    assert snapshot_state(experiment)
    assert not repair_state(experiment)  # readable: left alone
    whole = (experiment / "searcher-state-t.pkl").read_bytes()
    (experiment / "searcher-state-t.pkl").write_bytes(whole[:len(whole) // 2])  # cut short
    assert repair_state(experiment)
    assert (experiment / "searcher-state-t.pkl").read_bytes() == whole
    assert "restored the copy" in capsys.readouterr().out

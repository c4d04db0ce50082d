"""A tiny search of ``python -m training.tune`` on a local 2-CPU Ray (3 trials of PPO on
Pendulum-v1, 1000 steps each): its driver killed (SIGKILL, by PID) once a trial has finished,
then restarted with ``--resume``. The search ends with its 3 trials, the finished ones not
trained again; the records hold Optuna's TPE and ASHA, the table is consistent with ASHA's
stops, and the best entry is the best trial's and loads in the training."""

from __future__ import annotations

import csv
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("ray")  # optional: the `ray` extra
pytest.importorskip("optuna")

from baselines.common.jsonio import loads
from training import train
from training.hyperparameters import load_entry

REPO = Path(__file__).resolve().parents[2]
TRIALS, TIMESTEPS = 3, 1000


def _search(out: Path) -> dict | None:
    try:
        return loads((out / "search.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _finished(out: Path) -> list[str]:
    record = _search(out) or {}
    return [row["trial_id"] for row in record.get("trials", []) if row["status"] == "done"]


def test_killed_search_resumes_without_rerunning_finished_trials(tmp_path):
    out = tmp_path / "search"
    argv = [sys.executable, "-m", "training.tune", "--env", "Pendulum-v1", "--algo", "ppo",
            "--trials", str(TRIALS), "--timesteps", str(TIMESTEPS), "--n-envs", "1",
            "--evaluations", "2", "--eval-episodes", "1", "--cpus", "2", "--seed", "0",
            "--out", str(out)]
    with open(tmp_path / "first.log", "w") as log:
        driver = subprocess.Popen(argv, cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 300
        while not _finished(out) and driver.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        driver.kill()  # SIGKILL of the driver, by its PID
        driver.wait()
    before = set(_finished(out))
    assert before, (tmp_path / "first.log").read_text()[-2000:]
    commands = {trial: (out / "trials" / trial / "command.txt").read_text()
                for trial in before}
    assert _search(out)["status"] == "running"

    resumed = subprocess.run([*argv, "--resume"], cwd=REPO, capture_output=True, text=True,
                             timeout=400)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    record = _search(out)
    assert record["status"] == "done" and len(record["runs"]) == 2
    rows = {row["trial_id"]: row for row in record["trials"]}
    assert len(rows) == TRIALS == len(record["trials"])
    assert sorted(p.name for p in (out / "trials").iterdir()) == sorted(rows)
    for trial in before:  # finished before the kill: not trained again
        assert rows[trial]["status"] == "done"
        assert (out / "trials" / trial / "command.txt").read_text() == commands[trial]
        assert commands[trial].count("\n") == 1

    for row in rows.values():
        assert row["status"] in ("done", "stopped")
        if row["stopped_early"]:  # ASHA stopped it at its first rung
            assert row["status"] == "stopped" and row["timesteps"] < TIMESTEPS
            assert row["evaluations"] == 1
        else:
            assert row["timesteps"] >= TIMESTEPS and row["evaluations"] == 2
    with open(out / "trials.csv", newline="") as handle:
        assert sorted(r["trial_id"] for r in csv.DictReader(handle)) == sorted(rows)
    assert record["search_algorithm"]["class"] == "ray.tune.search.optuna.OptunaSearch"
    assert record["search_algorithm"]["sampler"] == "optuna.samplers.TPESampler"
    assert record["scheduler"]["class"] == "ray.tune.schedulers.ASHAScheduler"
    assert record["scheduler"]["rungs"] == [500, 1000]
    assert record["backend"] == {"name": "local", "address": None, "nodes": 1, "cpus": 2}
    assert record["runs"][-1]["versions"]["ray"] and record["seeds"]["training"] == 0

    best = record["best"]
    done = [row for row in rows.values() if row["status"] == "done"]
    assert best["final_eval_return"] == max(row["final_eval_return"] for row in done)
    raw, key = load_entry(out / "best.yml", "Pendulum-v1")
    assert key == "Pendulum-v1" and raw == best["entry"]
    trial_entry, _ = load_entry(out / "trials" / best["trial_id"] / "hyperparams.yml",
                                "Pendulum-v1")
    assert raw == trial_entry  # the entry the best trial trained with
    run_argv = ["--env", "Pendulum-v1", "--algo", "ppo", "--hyperparams",
                str(out / "best.yml"), "--out", str(tmp_path / "retrain")]
    plan = train.prepare(train.build_parser().parse_args(run_argv), run_argv)
    assert plan.total_timesteps == TIMESTEPS and plan.raw_hyperparams == raw

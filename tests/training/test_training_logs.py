"""What a training run reports: SB3's CSV progress log and TensorBoard events
(``--tensorboard-log`` or the ``tensorboard_log`` hyperparameter), the note when the step
count is rounded up to whole rollouts, progress lines off a terminal, no SB3 temp dir, and a
described ``--help``. Tiny budgets and networks keep it fast."""

from __future__ import annotations

import argparse
import csv
import importlib.util
import io
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from training import train
from training.logs import ProgressLineCallback, rounded_total, rounding_notice

REPO = Path(__file__).resolve().parents[2]
# 2 envs x 64 steps a rollout: a budget of 200 steps ends at 256.
TINY_PPO = {"default": {"n_envs": 2, "policy": "MlpPolicy", "normalize": False,
                        "n_steps": 64, "batch_size": 64, "n_epochs": 1,
                        "policy_kwargs": "dict(net_arch=[8])"}}


def _hyperparams(path: Path, **extra) -> Path:
    entry = {"default": {**TINY_PPO["default"], **extra}}
    path.write_text(yaml.safe_dump(entry), encoding="utf-8")
    return path


def _argv(out: Path, hyperparams: Path, *extra: str) -> list[str]:
    return ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "200", "--seed", "0",
            "--out", str(out), "--hyperparams", str(hyperparams), "--eval-freq", "0", *extra]


def _event_files(directory: Path) -> list[Path]:
    return sorted(directory.rglob("events.out.tfevents.*"))


def _scalar_tags(event_file: Path) -> set[str]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(event_file))
    accumulator.Reload()
    return set(accumulator.Tags()["scalars"])


@pytest.mark.skipif(importlib.util.find_spec("tensorboard") is None,
                    reason="tensorboard is not installed (the train extra has it)")
def test_tensorboard_log_writes_events_and_the_run_leaves_no_temp_dir(tmp_path):
    temp = tmp_path / "tmp"
    temp.mkdir()
    out, board = tmp_path / "run", tmp_path / "tb"
    hyperparams = _hyperparams(tmp_path / "ppo.yml")
    env = {**os.environ, "TMPDIR": str(temp), "PYTHONPATH": str(REPO)}
    env.pop("SB3_LOGDIR", None)
    completed = subprocess.run(
        [sys.executable, "-m", "training.train", *_argv(out, hyperparams, "--tensorboard-log",
                                                        str(board), "--progress-interval",
                                                        "0.001")],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert completed.stderr == ""
    lines = completed.stdout.splitlines()
    assert lines[0] == ("note: --timesteps 200 is not a whole number of rollouts of n_steps "
                        "64 x 2 envs from step 0; training runs to 256 steps")
    progress = [line for line in lines if line.startswith("progress: ")]
    assert progress and progress[-1].startswith("progress: 256/256 steps (100.0 %)")
    assert lines[-1].startswith("PPO on Pendulum-v1: 256 steps")

    events = _event_files(board)
    assert events and all(path.parent == board / "run" for path in events)
    tags = set().union(*(_scalar_tags(path) for path in events))
    assert {"time/fps", "train/loss", "train/value_loss"} <= tags
    with (out / "progress.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [int(row["time/total_timesteps"]) for row in rows] == [128, 256]
    assert not [p.name for p in temp.iterdir() if p.name.startswith("SB3-")]


@pytest.mark.skipif(importlib.util.find_spec("tensorboard") is None,
                    reason="tensorboard is not installed (the train extra has it)")
def test_tensorboard_log_hyperparameter_key_works(tmp_path, capsys):
    board = tmp_path / "from_yaml"
    hyperparams = _hyperparams(tmp_path / "ppo.yml", tensorboard_log=str(board))
    assert train.main(_argv(tmp_path / "run", hyperparams, "--no-progress")) == 0
    capsys.readouterr()
    assert _event_files(board / "run")
    config = yaml.safe_load((tmp_path / "run" / "config.yml").read_text())
    assert config["hyperparams"]["tensorboard_log"] == str(board)  # the entry as read


@pytest.mark.parametrize("where", ["flag", "key"])
def test_without_tensorboard_the_request_is_refused_in_one_line(where, tmp_path, capsys,
                                                                monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "tensorboard" else real(name, *a))
    board = tmp_path / "tb"
    if where == "flag":
        argv = _argv(tmp_path / "run", _hyperparams(tmp_path / "ppo.yml"),
                     "--tensorboard-log", str(board))
    else:
        argv = _argv(tmp_path / "run", _hyperparams(tmp_path / "ppo.yml",
                                                    tensorboard_log=str(board)))
    with pytest.raises(SystemExit) as stop:
        train.main(argv)
    captured = capsys.readouterr()
    assert stop.value.code == 2 and captured.out == ""
    assert captured.err.count("\n") == 1 and "tensorboard package" in captured.err
    assert ("--tensorboard-log" if where == "flag" else "tensorboard_log") in captured.err
    assert not (tmp_path / "run").exists() and not board.exists()


def _ppo(n_steps: int, n_envs: int):
    return SimpleNamespace(n_envs=n_envs, n_steps=n_steps)


def _off_policy(frequency: int, unit: str, n_envs: int):
    return SimpleNamespace(n_envs=n_envs, train_freq=SimpleNamespace(
        frequency=frequency, unit=SimpleNamespace(value=unit)))


@pytest.mark.parametrize("model, start, total, final", [
    (_ppo(1024, 6), 0, 5000, 6144),      # 5000 steps in rollouts of 6144
    (_ppo(2048, 10), 0, 5000, 20480),
    (_ppo(64, 2), 0, 256, 256),           # a whole number: no rounding
    (_ppo(64, 2), 128, 200, 256),         # resumed at a rollout boundary
    (_ppo(64, 2), 256, 256, 256),         # nothing left to do
    (_off_policy(1, "step", 4), 0, 10, 12),
    (_off_policy(5, "step", 1), 0, 12, 15),
])
def test_rounded_total_is_where_sb3_stops(model, start, total, final):
    assert rounded_total(model, start, total) == final
    notice = rounding_notice(model, start, total)
    assert (notice is None) == (final == total or final <= start)
    if notice is not None:
        assert f"--timesteps {total}" in notice and f"runs to {final} steps" in notice
        assert "\n" not in notice


def test_progress_line_reports_steps_rate_and_time_left():
    stream = io.StringIO()
    callback = ProgressLineCallback(1000, interval_s=0.0, stream=stream)
    callback.model = SimpleNamespace(num_timesteps=0)
    callback._on_training_start()
    callback.model.num_timesteps = 250
    callback._on_step()
    callback.model.num_timesteps = 1000
    callback._on_training_end()
    first, last = stream.getvalue().splitlines()
    assert first.startswith("progress: 250/1000 steps (25.0 %), ") and " left" in first
    assert last.startswith("progress: 1000/1000 steps (100.0 %), ") and " left" not in last


def test_progress_lines_are_spaced_by_the_interval():
    stream = io.StringIO()
    callback = ProgressLineCallback(100, interval_s=3600.0, stream=stream)
    callback.model = SimpleNamespace(num_timesteps=0)
    callback._on_training_start()
    for steps in range(1, 100):
        callback.model.num_timesteps = steps
        callback._on_step()
    assert stream.getvalue() == ""  # an hour has not passed


def test_every_flag_of_train_is_described():
    parser = train.build_parser()
    for action in parser._actions:
        assert action.help and action.help != argparse.SUPPRESS, action.option_strings
    text = parser.format_help()
    for flag in ("--algo", "--eval-episodes", "--verbose", "--tensorboard-log",
                 "--progress-interval"):
        assert flag in text
    assert "{'" not in text and "%(" not in text

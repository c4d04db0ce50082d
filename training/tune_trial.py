"""One trial of ``training.tune``: a training run of ``training.train`` with the trial's
hyperparameters, its evaluations reported to Ray Tune as they are written.

The trial writes its entry to ``<out>/trials/<trial id>/hyperparams.yml`` and runs
``training.train.main`` on it in that directory (same envs, wrappers, normalisation, seeds,
evaluation and checkpoints as ``python -m training.train``), in a thread of the Ray worker;
the worker's own thread watches ``evaluations.npz`` (written atomically after every
evaluation) and reports each new evaluation with ``ray.tune.report``. When the scheduler
stops the trial, Ray ends the worker process and the training with it.

A trial that Ray Tune starts again after the search was killed finds its directory: a run
that ended (``config.yml`` says ``done``) is not trained again, its evaluations are reported
from the file; a run with a checkpoint continues from it (``--resume``); a run killed before
its first checkpoint starts over (``--overwrite``).

Reported metrics: ``eval_return`` (mean return of the latest evaluation),
``best_eval_return``, ``timesteps`` (the step count of that evaluation), ``evaluations``,
``finished`` (True only in the last report, sent once the training ended, with
``timesteps_done``, the step count it ended at), ``wall_s`` (the trial's wall time over all
its starts) and ``status``. The search's evaluations are the first ``evaluations`` of the
run, due every ``timesteps / evaluations`` steps; SB3 trains in whole rollouts, so a run may
end (and evaluate again) past the budget: those later evaluations are not reported, so that
every trial is compared at the same step counts.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from baselines.common.checkpoints import CHECKPOINT_DIR, checkpoints_in
from baselines.common.jsonio import loads, write_json
from training.run_files import read_config
from training.tune_space import entry_from_params

__all__ = ["HYPERPARAMS_NAME", "POLL_S", "TRIALS_DIR", "TrialFailed", "read_curve",
           "run_trial", "trial_argv", "trial_dir"]

#: Trial run directories, under ``--out``.
TRIALS_DIR = "trials"
HYPERPARAMS_NAME = "hyperparams.yml"
_WALL_NAME = "wall.json"
#: Seconds between two looks at ``evaluations.npz``.
POLL_S = 0.5


class TrialFailed(RuntimeError):
    """The trial's training run ended with an error (its one-line reason)."""


def trial_dir(out: str | Path, trial_id: str) -> Path:
    return Path(out) / TRIALS_DIR / trial_id


def read_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(step counts, mean eval return) of every evaluation written so far."""
    path = run_dir / "evaluations.npz"
    if not path.is_file():
        return np.zeros(0, dtype=int), np.zeros(0)
    with np.load(path) as data:
        return np.asarray(data["timesteps"]), np.asarray(data["results"]).mean(axis=1)


def _run_state(run_dir: Path) -> str:
    """``new``, ``done``, ``resume`` (a checkpoint to continue from) or ``restart``."""
    try:
        config = read_config(run_dir)
    except (OSError, ValueError, yaml.YAMLError):
        config = None
    if not isinstance(config, dict):
        return "new"
    runs = config.get("runs") or [{}]
    if runs[-1].get("status") == "done":
        return "done"
    return "resume" if checkpoints_in(run_dir / CHECKPOINT_DIR) else "restart"


def trial_argv(setup: dict[str, Any], run_dir: Path, state: str) -> list[str]:
    """The ``training.train`` command line of the trial (``state`` from a look at its run
    directory: ``new``, ``resume`` or ``restart``)."""
    eval_freq = setup["timesteps"] // setup["evaluations"]
    argv = ["--env", setup["env"], "--algo", setup["algo"],
            "--timesteps", str(setup["timesteps"]), "--seed", str(setup["seed"]),
            "--out", str(run_dir), "--hyperparams", str(run_dir / HYPERPARAMS_NAME),
            "--eval-freq", str(eval_freq), "--eval-episodes", str(setup["eval_episodes"]),
            "--checkpoint-freq", str(eval_freq), "--device", "cpu",
            "--torch-threads", str(setup["torch_threads"]), "--no-progress"]
    return argv + {"new": [], "resume": ["--resume"], "restart": ["--overwrite"]}[state]


def _train(argv: list[str], outcome: dict[str, Any]) -> None:
    from training import train

    try:
        outcome["code"] = train.main(argv)
    except SystemExit as exc:  # a usage error: argparse exits with 2
        outcome["code"] = exc.code if isinstance(exc.code, int) else 2
    except BaseException as exc:  # the thread must say how it ended
        outcome["code"], outcome["error"] = 1, f"{type(exc).__name__}: {exc}"


def _failure(run_dir: Path, outcome: dict[str, Any]) -> str:
    try:
        record = (read_config(run_dir) or {}).get("runs", [{}])[-1]
    except (OSError, ValueError, yaml.YAMLError):
        record = {}
    reason = outcome.get("error") or record.get("message") or "see the trial's log"
    return f"training.train exited with {outcome['code']}: {reason}"


def _previous_wall(run_dir: Path) -> float:
    try:
        return float(loads((run_dir / _WALL_NAME).read_text(encoding="utf-8"))["wall_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0.0


def run_trial(config: dict[str, Any], setup: dict[str, Any]) -> None:
    """The Ray Tune function trainable (``tune.with_parameters(run_trial, setup=...)``):
    ``config`` is the sampled point, ``setup`` the search's fixed settings (``env``,
    ``algo``, ``timesteps``, ``seed``, ``evaluations``, ``eval_episodes``,
    ``torch_threads``, ``base_entry``, ``out``)."""
    from ray import tune

    started = time.monotonic()
    run_dir = trial_dir(setup["out"], tune.get_context().get_trial_id())
    run_dir.mkdir(parents=True, exist_ok=True)
    earlier = _previous_wall(run_dir)
    entry = entry_from_params(setup["algo"], config, setup["base_entry"], setup["timesteps"])
    hyperparams = run_dir / HYPERPARAMS_NAME
    if not hyperparams.is_file():
        from baselines.common.jsonio import atomic_write

        atomic_write(hyperparams, yaml.safe_dump({setup["env"]: entry}, sort_keys=False))
    state = _run_state(run_dir)
    outcome: dict[str, Any] = {"code": 0}
    worker = None
    if state != "done":
        worker = threading.Thread(target=_train, args=(trial_argv(setup, run_dir, state),
                                                       outcome), daemon=True)
        worker.start()

    # The first `evaluations` evaluations are the search's (the training may go on past the
    # budget to finish its last rollout); the last of them is reported once training ended.
    wanted, reported = setup["evaluations"], 0
    while True:
        ended = worker is None or not worker.is_alive()
        steps, returns = read_curve(run_dir)
        available = min(len(steps), wanted) if ended else min(len(steps), wanted - 1)
        for index in range(reported, available):
            wall = earlier + time.monotonic() - started
            write_json(run_dir / _WALL_NAME, {"wall_s": wall})
            last = ended and index == available - 1
            metrics = _metrics(steps, returns, index, wall, "done" if last else "running")
            if last:
                metrics.update(finished=True, timesteps_done=_steps_done(run_dir, steps))
            tune.report(metrics)
        reported = max(reported, available)
        if ended:
            break
        worker.join(timeout=POLL_S)
    if outcome["code"] != 0:
        raise TrialFailed(_failure(run_dir, outcome))
    if reported == 0:
        raise TrialFailed("training ended without an evaluation")


def _steps_done(run_dir: Path, steps: np.ndarray) -> int:
    """The step count the training ended at (whole rollouts: at or above the budget)."""
    record = ((read_config(run_dir) or {}).get("runs") or [{}])[-1]
    return int(record.get("end_timesteps", steps[-1]))


def _metrics(steps: np.ndarray, returns: np.ndarray, index: int, wall: float,
             status: str) -> dict[str, Any]:
    return {"eval_return": float(returns[index]),
            "best_eval_return": float(np.max(returns[:index + 1])),
            "timesteps": int(steps[index]), "evaluations": index + 1, "finished": False,
            "wall_s": round(float(wall), 3), "status": status}

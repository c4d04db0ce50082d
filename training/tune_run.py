"""The Ray Tune side of ``training.tune``: the search algorithm, the scheduler, the trials'
resources, the callback that keeps the records, and the ``Tuner`` (new or restored).

Imports Ray and Optuna (the ``ray`` extra); ``training.tune`` imports this module only once
its flags are checked.

- Search algorithm: ``ray.tune.search.optuna.OptunaSearch`` on Optuna's TPE sampler
  (``TPESampler(n_startup_trials, seed, multivariate=True)``, the sampler rl-baselines3-zoo
  optimises with), over the define-by-run space of ``training.tune_space``.
- Scheduler: ``ray.tune.schedulers.ASHAScheduler`` (``ResumableASHA``, which keeps its
  rungs across a restore) on ``eval_return`` (max), with time in
  env steps (``timesteps``): ``max_t`` the budget, ``grace_period`` the first
  ``max(1, evaluations // 3)`` evaluations (the zoo's pruner warm-up), ``reduction_factor``
  2 (of the trials reaching a rung, those below the median of the rung so far stop).
- Each trial asks for ``cpus_per_trial`` CPUs (``tune.with_resources``); Ray runs as many at
  once as the cluster's CPUs allow.
- The experiment (``<out>/ray``) is checkpointed by Ray Tune with the searcher's state (at
  most every ``TUNE_GLOBAL_CHECKPOINT_S`` seconds, 1 unless set), copied aside whenever it
  is consistent (``training.tune_state``), and the scheduler keeps its own
  (``<out>/asha_state.pkl``), so ``Tuner.restore`` continues a killed search without
  rerunning finished trials.
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path
from typing import Any

import optuna
from ray import tune
from ray.tune.schedulers import ASHAScheduler
from ray.tune.search.optuna import OptunaSearch

from baselines.common.jsonio import atomic_path
from training.tune_records import best_row, read_search, write_best, write_search, write_tables
from training.tune_space import SPACES
from training.tune_state import repair_state, snapshot_state
from training.tune_trial import run_trial

__all__ = ["ASHA_STATE", "EXPERIMENT_NAME", "METRIC", "MODE", "REDUCTION_FACTOR",
           "RecordsCallback", "ResumableASHA", "describe", "grace_period", "make_scheduler",
           "make_searcher", "rows_of", "run_search", "startup_trials"]

EXPERIMENT_NAME = "ray"
#: The scheduler's state, under ``--out``.
ASHA_STATE = "asha_state.pkl"
METRIC, MODE = "eval_return", "max"
REDUCTION_FACTOR = 2


def startup_trials(trials: int) -> int:
    """Random trials before TPE models the results: a third of the trials, 1 to 10 (the
    zoo's default is 10)."""
    return max(1, min(10, trials // 3))


def make_searcher(algo: str, seed: int, trials: int) -> OptunaSearch:
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(n_startup_trials=startup_trials(trials), seed=seed,
                                         multivariate=True)
    return OptunaSearch(space=SPACES[algo], metric=METRIC, mode=MODE, sampler=sampler)


def grace_period(timesteps: int, evaluations: int) -> int:
    return (timesteps // evaluations) * max(1, evaluations // 3)


class ResumableASHA(ASHAScheduler):
    """Ray Tune's ASHA, its rungs kept in ``state_path`` after every decision (its own
    ``save``, written atomically) and read back by the copy a restored experiment unpickles:
    Ray Tune saves the searcher's state with the experiment but not the scheduler's, and a
    fresh ASHA would compare the trials after a restore with none of those before it."""

    def __init__(self, *, state_path: str, **kwargs) -> None:
        super().__init__(**kwargs)
        self.state_path = str(state_path)
        self._loaded = False

    def _load_once(self) -> None:
        if not self._loaded:
            self._loaded = True
            if os.path.isfile(self.state_path):
                self.restore(self.state_path)

    def _save(self) -> None:
        with atomic_path(self.state_path) as tmp:
            self.save(str(tmp))

    def on_trial_add(self, tune_controller, trial) -> None:
        self._load_once()
        super().on_trial_add(tune_controller, trial)

    def on_trial_result(self, tune_controller, trial, result) -> str:
        self._load_once()
        decision = super().on_trial_result(tune_controller, trial, result)
        self._save()
        return decision

    def on_trial_complete(self, tune_controller, trial, result) -> None:
        self._load_once()
        super().on_trial_complete(tune_controller, trial, result)
        self._save()


def make_scheduler(timesteps: int, evaluations: int, state_path: str | Path) -> ResumableASHA:
    return ResumableASHA(time_attr="timesteps", metric=METRIC, mode=MODE, max_t=timesteps,
                         grace_period=grace_period(timesteps, evaluations),
                         reduction_factor=REDUCTION_FACTOR, state_path=str(state_path))


def describe(algo: str, seed: int, trials: int, timesteps: int,
             evaluations: int) -> dict[str, Any]:
    """What ``make_searcher`` and ``make_scheduler`` build for these settings: the objects'
    classes and the arguments they are built with (search.json's record)."""
    searcher = make_searcher(algo, seed, trials)
    grace = grace_period(timesteps, evaluations)
    return {
        "search_algorithm": {
            "class": _public_name(searcher, "ray.tune.search.optuna"),
            "sampler": "optuna.samplers.TPESampler",
            "n_startup_trials": startup_trials(trials), "multivariate": True, "seed": seed,
            "metric": METRIC, "mode": MODE,
            "space": f"training.tune_space.{SPACES[algo].__name__} (rl-baselines3-zoo's "
                     f"sample_{algo}_params)"},
        "scheduler": {
            "class": "ray.tune.schedulers.ASHAScheduler",
            "as": f"{ResumableASHA.__module__}.{ResumableASHA.__qualname__} (its rungs kept "
                  f"in {ASHA_STATE})", "time_attr": "timesteps",
            "metric": METRIC, "mode": MODE, "max_t": timesteps,
            "grace_period": grace, "reduction_factor": REDUCTION_FACTOR,
            "rungs": [int(grace * REDUCTION_FACTOR ** k) for k in range(32)
                      if grace * REDUCTION_FACTOR ** k <= timesteps]},
    }


def _public_name(obj: object, package: str) -> str:
    """``package.Class`` for an object of a class that ``package`` exports."""
    return f"{package}.{type(obj).__qualname__}"


def _row(trial) -> dict[str, Any]:
    result = trial.last_result or {}
    finished = bool(result.get("finished"))
    status = {"TERMINATED": "done" if finished else "stopped", "ERROR": "error"}.get(
        trial.status, trial.status.lower())
    evaluated = "eval_return" in result
    return {"trial_id": trial.trial_id, "status": status,
            "stopped_early": trial.status == "TERMINATED" and not finished,
            "timesteps": result.get("timesteps_done", result.get("timesteps")),
            "evaluations": result.get("evaluations"),
            "final_eval_return": result.get("eval_return") if evaluated else None,
            "best_eval_return": result.get("best_eval_return") if evaluated else None,
            "wall_s": result.get("wall_s"), "params": dict(trial.config)}


def rows_of(trials) -> list[dict[str, Any]]:
    return sorted((_row(trial) for trial in trials), key=lambda row: row["trial_id"])


class RecordsCallback(tune.Callback):
    """Prints a line per reported evaluation; rewrites the tables, ``best.yml`` and the
    trials of ``search.json`` whenever a trial ends and at the end of the experiment, and
    keeps a copy of Ray Tune's experiment state (``training.tune_state``). Ray Tune saves
    the callback with the experiment and a restored search uses the saved one, so it keeps
    no state: the search directory is the trials' (moved with the experiment)."""

    def __init__(self, base_entry: dict[str, Any]) -> None:
        self.base_entry = base_entry

    def update(self, trials) -> None:
        if not trials:
            return
        out = Path(trials[0].path).parents[1]
        rows = rows_of(trials)
        record = read_search(out)
        settings = record["settings"]
        write_tables(out, rows, f"{settings['algo'].upper()} on {settings['env']}: "
                     f"{settings['trials']} trials x {settings['timesteps']} steps")
        best = best_row(rows)
        record.update(trials=rows, best=None if best is None else {
            "trial_id": best["trial_id"], "final_eval_return": best["final_eval_return"],
            "entry": write_best(out, settings, self.base_entry, best)})
        write_search(out, record)

    def on_trial_result(self, iteration, trials, trial, result, **info) -> None:
        snapshot_state(Path(trial.path).parent)
        print(f"trial {trial.trial_id}: {result.get('timesteps')} steps, eval return "
              f"{result.get('eval_return'):.5g}" + (" (finished)" if result.get("finished")
                                                    else ""), flush=True)

    def on_trial_complete(self, iteration, trials, trial, **info) -> None:
        snapshot_state(Path(trial.path).parent)
        self.update(trials)

    def on_trial_error(self, iteration, trials, trial, **info) -> None:
        print(f"trial {trial.trial_id}: failed (its log: {trial.local_path})",
              file=sys.stderr, flush=True)
        self.update(trials)

    def on_experiment_end(self, trials, **info) -> None:
        self.update(trials)


def run_search(setup: dict[str, Any], *, resume: bool, cpus_per_trial: float) -> int:
    """Run (or, with ``resume``, continue) the search whose ``search.json`` is written in
    ``setup["out"]``; returns the number of trials that ended in an error."""
    os.environ.setdefault("TUNE_GLOBAL_CHECKPOINT_S", "1")
    out = Path(setup["out"])
    trainable = tune.with_resources(tune.with_parameters(run_trial, setup=setup),
                                    {"cpu": cpus_per_trial})
    path = out / EXPERIMENT_NAME
    if resume:
        repair_state(path)  # Ray Tune would start afresh from a damaged state
        tuner = tune.Tuner.restore(str(path), trainable=trainable, resume_unfinished=True)
    else:
        settings = read_search(out)["settings"]
        tuner = tune.Tuner(
            trainable,
            tune_config=tune.TuneConfig(
                search_alg=make_searcher(settings["algo"], settings["seed"],
                                         settings["trials"]),
                scheduler=make_scheduler(settings["timesteps"], settings["evaluations"],
                                         out.resolve() / ASHA_STATE),
                num_samples=settings["trials"], reuse_actors=False),
            run_config=tune.RunConfig(
                name=EXPERIMENT_NAME, storage_path=str(out.resolve()),
                callbacks=[RecordsCallback(setup["base_entry"])], verbose=0,
                log_to_file=True, failure_config=tune.FailureConfig(max_failures=0)))
    grid = tuner.fit()
    return len(grid.errors)

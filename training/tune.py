"""Hyperparameter search on Ray Tune: Optuna's TPE over rl-baselines3-zoo's search space,
poor trials stopped early by ASHA, every trial a ``training.train`` run.

Usage::

    python -m training.tune --env sc_envs/Slew-v0 --algo ppo --trials 4 --timesteps 20000 \\
        --out runs/tune_slew                          # a local Ray with this machine's CPUs
    python -m training.tune ... --backend ray --address auto     # a running Ray cluster
    python -m training.tune ... --out runs/tune_slew --resume    # continue a killed search

Each trial trains with ``training.train`` (``training.tune_trial``): the env's entry of
``training/hyperparams/<algo>.yml`` (or ``--hyperparams``) with the sampled keys replacing
its own (``training.tune_space``: the zoo's PPO, SAC and TD3 spaces), seed ``--seed`` for
every trial (the same episodes for all candidates), ``--evaluations`` evaluations of
``--eval-episodes`` episodes on the eval env seeded ``seed + 10000``, and a checkpoint at
every evaluation. The metric is ``eval_return``, the mean return of the latest evaluation:
deterministic actions on the same fixed-seed episodes for every trial, on the env's own
reward (shaping wrappers apply to the training envs only), and the value rl-baselines3-zoo's
pruner sees. ASHA compares trials on it at its rungs; the best trial is the one with the
highest final value among those that trained to the budget (``training.tune_records``).

``--backend local`` (the default) starts Ray on this machine with ``--cpus`` CPUs (default:
all the process may use): Ray Tune needs Ray to schedule trials, so "local" means a private
Ray instance, stopped at the end. ``--backend ray --address ADDR`` connects to a running
cluster (``ray start --head``; ``auto``, ``host:port`` or ``ray://host:port``), as
``sc-baselines`` does (``baselines.common.backend``); every node needs this package, and
the trials' run directories are written on the node that runs them (use a shared ``--out``
for trials to resume from their checkpoints on another node). Each trial asks for
``--cpus-per-trial`` CPUs.

Written in ``--out``: ``search.json``, ``trials.csv``, ``trials.md``, ``best.yml``
(``training.tune_records``), ``trials/<id>/`` (each trial's training run), ``ray/`` (Ray
Tune's experiment state), ``ray_state_copy/`` (its last consistent copy,
``training.tune_state``) and ``asha_state.pkl`` (the scheduler's rungs). ``--resume``
continues the search in ``--out`` with the same flags (``Tuner.restore``): finished trials
are kept, the searcher and scheduler states restored, an unfinished trial continues from its
training checkpoint.

Exit status: 0 done; 2 usage error, one line before any work; 1 the search failed (no trial
trained to an evaluation), one line, status ``failed`` in search.json; 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from baselines.common import provenance
from baselines.common.argtypes import int_at_least, positive_float
from baselines.common.backend import BackendChoice, add_backend_arguments, backend_choice
from baselines.common.checkpoints import TRAINING_ALGORITHMS
from baselines.common.errors import EXIT_FAILED, UsageError, one_line
from baselines.common.preflight import check_output_dir
from training import arguments
from training.env_ids import unknown_env_message
from training.hyperparameters import (
    HyperparamsError,
    default_hyperparams_path,
    load_entry,
    resolve_hyperparams,
)
from training.plan import EVAL_SEED_OFFSET
from training.tune_records import read_search, write_search
from training.tune_space import SPACES

__all__ = ["SETTINGS", "build_parser", "main", "prepare"]

PROG = "python -m training.tune"
#: The flags a ``--resume`` must repeat unchanged.
SETTINGS = ("env", "algo", "trials", "timesteps", "seed", "evaluations", "eval_episodes",
            "n_envs", "hyperparams")


def build_parser() -> argparse.ArgumentParser:
    """The flags; a bad one is one line on stderr and exit 2."""
    parser = argparse.ArgumentParser(
        prog=PROG, description="Hyperparameter search on Ray Tune (Optuna TPE, ASHA early "
        "stopping) over training.train runs. Exit codes: 0 done, 1 search failed, 2 usage "
        "error, 130 interrupted.")

    def one_line_error(message: str):
        parser.exit(2, f"{PROG}: error: {' '.join(message.split())}\n")

    parser.error = one_line_error
    parser.add_argument("--algo", required=True, choices=TRAINING_ALGORITHMS,
                        help="the SB3 algorithm (its rl-baselines3-zoo search space)")
    parser.add_argument("--env", required=True, help="env id, e.g. sc_envs/Slew-v0")
    parser.add_argument("--trials", required=True, type=int_at_least(1), metavar="N",
                        help="number of trials (sampled hyperparameter sets)")
    parser.add_argument("--timesteps", required=True, type=arguments.step_count(1),
                        metavar="T", help="env steps per trial, e.g. 2e4")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="the search directory")
    parser.add_argument("--resume", action="store_true",
                        help="continue the search in --out (same flags)")
    add_backend_arguments(parser, "trial")
    parser.add_argument("--cpus", type=int_at_least(1), default=None, metavar="C",
                        help="CPUs of the local Ray (default: all this process may use)")
    parser.add_argument("--cpus-per-trial", type=positive_float, default=1.0, metavar="C",
                        help="CPUs each trial asks for (default 1)")
    parser.add_argument("--seed", type=arguments.seed, default=0, metavar="S",
                        help="training seed of every trial and the sampler's seed (default 0)")
    parser.add_argument("--evaluations", type=int_at_least(1), default=4, metavar="K",
                        help="evaluations per trial, every T/K steps (default 4)")
    parser.add_argument("--eval-episodes", type=int_at_least(1), default=5, metavar="E",
                        help="episodes per evaluation (default 5)")
    parser.add_argument("--n-envs", type=int_at_least(1), default=None, metavar="N",
                        help="parallel envs of each trial (default: the entry's n_envs)")
    parser.add_argument("--hyperparams", type=Path, default=None, metavar="FILE.yml",
                        help="file of the base entry (default training/hyperparams/<algo>.yml)")
    return parser


def _cpus_available() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def prepare(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any], BackendChoice]:
    """(settings, base entry, backend) from checked flags; ``UsageError`` otherwise. Reads
    files only."""
    message = unknown_env_message(args.env)
    if message is not None:
        raise UsageError(message)
    if args.algo not in SPACES:
        raise UsageError(f"--algo {args.algo}: no search space; choose from "
                         f"{', '.join(SPACES)}")
    if args.timesteps // args.evaluations < 1:
        raise UsageError(f"--evaluations {args.evaluations} is more than --timesteps "
                         f"{args.timesteps}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address needs --backend ray")
    if args.backend == "ray" and args.address is not None and args.cpus is not None:
        raise UsageError("--cpus sizes the local Ray; a cluster (--address) has its own")
    cpus = args.cpus or _cpus_available()
    if args.address is None and args.cpus_per_trial > cpus:
        raise UsageError(f"--cpus-per-trial {args.cpus_per_trial:g} is more than the "
                         f"{cpus} CPUs of the local Ray")
    check_output_dir(args.out, "--out")
    path = args.hyperparams or default_hyperparams_path(args.algo)
    try:
        base, key = load_entry(path, args.env)
        if args.n_envs is not None:
            base["n_envs"] = args.n_envs
        resolve_hyperparams(base, args.algo)
    except HyperparamsError as exc:
        raise UsageError(str(exc)) from None
    settings = {"env": args.env, "algo": args.algo, "trials": args.trials,
                "timesteps": args.timesteps, "seed": args.seed,
                "evaluations": args.evaluations, "eval_episodes": args.eval_episodes,
                "n_envs": args.n_envs, "hyperparams": str(path), "hyperparams_key": key,
                "cpus_per_trial": args.cpus_per_trial, "cpus": None if args.address else cpus}
    _check_out(args, settings)
    choice = backend_choice("ray", args.address)  # Ray installed; a cluster reachable
    return settings, base, choice


def _check_out(args: argparse.Namespace, settings: dict[str, Any]) -> None:
    """A new search needs an --out without one; --resume one with an unfinished search
    started with the same flags."""
    try:
        record = read_search(args.out)
    except (OSError, ValueError) as exc:
        raise UsageError(f"--out {args.out}: {one_line(exc)}") from None
    experiment = args.out / "ray"
    if not args.resume:
        if record is not None or experiment.exists():
            raise UsageError(f"--out {args.out} already holds a search; pass --resume to "
                             f"continue it or choose another --out")
        return
    if record is None or not any(experiment.glob("experiment_state-*.json")):
        raise UsageError(f"--resume: no search to resume in {args.out} (no search.json or "
                         f"no Ray Tune experiment state); start it without --resume")
    if record.get("status") == "done":
        raise UsageError(f"--resume: the search in {args.out} is complete (nothing to "
                         f"resume); choose another --out for a new search")
    for name in SETTINGS:
        if record["settings"].get(name) != settings[name]:
            raise UsageError(f"--resume: the search in {args.out} was started with "
                             f"--{name.replace('_', '-')} {record['settings'].get(name)}, "
                             f"not {settings[name]}")


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _start_record(args, argv, settings, backend: dict[str, Any]) -> None:
    """Write search.json's new record (or add this restart's run to the saved one)."""
    from training.tune_run import describe

    run = {"started_utc": _now(), "command": shlex.join(["python", "-m", "training.tune",
                                                         *argv]),
           "backend": backend, "versions": provenance.versions(
               (*provenance.RESULT_DISTRIBUTIONS, "ray", "optuna")),
           "git_revision": provenance.git_revision(), "status": "running"}
    if args.resume:
        record = read_search(args.out)
        record["runs"].append(run)
    else:
        record = {"status": "running", "settings": settings,
                  **describe(settings["algo"], settings["seed"], settings["trials"],
                             settings["timesteps"], settings["evaluations"]),
                  "metric": {"name": "eval_return", "mode": "max",
                             "definition": "mean return of the latest evaluation "
                             f"({settings['eval_episodes']} episodes, deterministic actions, "
                             f"eval env seeded seed + {EVAL_SEED_OFFSET}, no shaping)"},
                  "seeds": {"training": settings["seed"],
                            "evaluation": settings["seed"] + EVAL_SEED_OFFSET,
                            "sampler": settings["seed"]},
                  "backend": backend, "runs": [run], "trials": [], "best": None}
    record.update(status="running", backend=backend)
    args.out.mkdir(parents=True, exist_ok=True)
    write_search(args.out, record)


def _finish_record(out: Path, status: str, started: float, errors: int) -> dict[str, Any]:
    record = read_search(out)
    record["status"] = status
    record["runs"][-1].update(status=status, ended_utc=_now(), trial_errors=errors,
                              wall_s=round(time.monotonic() - started, 3))
    trial_wall = sum(row["wall_s"] or 0.0 for row in record["trials"])
    record["cost"] = {  # the trials' wall time over all starts, and the CPUs it held
        "search_wall_s": round(sum(run.get("wall_s", 0.0) for run in record["runs"]), 3),
        "trials_wall_s": round(trial_wall, 3),
        "trial_cpu_s_reserved": round(trial_wall * record["settings"]["cpus_per_trial"], 3)}
    write_search(out, record)
    return record


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        settings, base, choice = prepare(args)
    except UsageError as exc:
        parser.error(str(exc))
    from baselines.common.backend import open_backend

    started = time.monotonic()
    setup = {**{k: settings[k] for k in ("env", "algo", "timesteps", "seed", "evaluations",
                                         "eval_episodes")},
             "torch_threads": max(1, int(args.cpus_per_trial)), "base_entry": base,
             "out": str(args.out.resolve())}
    try:
        with open_backend(choice, settings["cpus"] or 1) as runner:
            backend = runner.info()
            if args.address is None:
                backend.update(name="local", address=None)
            _start_record(args, argv, settings, backend)
            from training.tune_run import run_search

            errors = run_search(setup, resume=args.resume, cpus_per_trial=args.cpus_per_trial)
    except UsageError as exc:
        parser.error(str(exc))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; --resume continues the search in {args.out}",
              file=sys.stderr)
        return 130
    record = read_search(args.out)
    status = "done" if record.get("best") is not None else "failed"
    record = _finish_record(args.out, status, started, errors)
    if status == "failed":
        print(f"{PROG}: failed: no trial reached an evaluation ({errors} trial errors); see "
              f"{args.out / 'trials.md'}", file=sys.stderr)
        return EXIT_FAILED
    best = record["best"]
    print(f"best of {len(record['trials'])} trials: {best['trial_id']}, final eval return "
          f"{best['final_eval_return']:.5g}; entry in {args.out / 'best.yml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

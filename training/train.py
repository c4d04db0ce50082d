"""Train a stable-baselines3 agent on an env made with ``gymnasium.make``.

Usage::

    python -m training.train --env sc_envs/Slew-v0 --algo ppo --timesteps 1000000 \\
        --seed 0 --out runs/slew_ppo_0
    python -m training.train --env sc_envs/Slew-v0 --algo ppo --timesteps 2000000 \\
        --seed 0 --out runs/slew_ppo_0 --resume        # continue to 2e6 steps in total

``--env`` is any registered Gymnasium id (``import sc_envs`` registers ours) or a multi-agent
id of ``training.env_ids.MULTI_AGENT_ENVS`` (``areostationary_phasing_v0``), trained with
parameter sharing: one policy for all agents, timesteps counted in agent-steps.
Hyperparameters come from ``training/hyperparams/<algo>.yml`` (``--hyperparams`` to use
another file), keyed by env id with a ``default`` entry; ``--n-envs`` overrides ``n_envs``
and ``--timesteps`` overrides ``n_timesteps``.

Files written in ``--out`` (text files and models atomically, via a temporary file):
``config.yml`` (arguments, hyperparameter entry, resolved values, one record per (re)start),
``command.txt`` (one command line per (re)start), ``versions.json``, ``model.zip`` and
``vecnormalize.pkl`` (final), ``evaluations.npz``, ``best_model.zip`` and
``best_vecnormalize.pkl`` (EvalCallback on an env seeded ``seed + 10000``), and
``checkpoints/`` (model, VecNormalize statistics, replay buffer; see ``training.callbacks``).

``--resume`` continues the run in ``--out`` from its newest complete checkpoint, with the step
counter, VecNormalize statistics and replay buffer restored, until ``--timesteps`` in total;
the run's saved configuration is reused (conflicting ``--hyperparams``, ``--n-envs``,
``--env-kwargs`` or ``--seed`` are refused). Usage errors print one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from training.hyperparameters import (
    ALGORITHMS,
    Hyperparams,
    HyperparamsError,
    default_hyperparams_path,
    load_entry,
    resolve_hyperparams,
)
from training.run_files import (
    append_command,
    read_config,
    run_record,
    write_config,
    write_versions,
)

__all__ = ["EVAL_SEED_OFFSET", "RunPlan", "RunResult", "build_parser", "main", "prepare", "run"]

#: The evaluation env is seeded ``seed + EVAL_SEED_OFFSET`` (never a training seed).
EVAL_SEED_OFFSET = 10_000
CHECKPOINT_DIR = "checkpoints"
_CONFIG_KEYS = {"env", "algo", "seed", "env_kwargs", "total_timesteps", "hyperparams",
                "hyperparams_key", "hyperparams_file"}


class UsageError(Exception):
    """A mistake in the command line or its inputs; reported in one line, exit status 2."""


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _json_object(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc.msg}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="python -m training.train",
                            description="Train an SB3 agent on an env made with gymnasium.make.")
    parser.add_argument("--env", required=True, help="env id, e.g. sc_envs/Slew-v0")
    parser.add_argument("--algo", required=True, choices=ALGORITHMS)
    parser.add_argument("--timesteps", type=_positive_int, default=None,
                        help="total env steps (default: the entry's n_timesteps)")
    parser.add_argument("--seed", type=_non_negative_int, default=None,
                        help="random seed (default 0)")
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--hyperparams", type=Path, default=None,
                        help="YAML file (default training/hyperparams/<algo>.yml)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out from its latest checkpoint")
    parser.add_argument("--n-envs", type=_positive_int, default=None,
                        help="parallel envs (default: the entry's n_envs)")
    parser.add_argument("--vec-env", choices=("dummy", "subproc"), default="dummy",
                        help="DummyVecEnv (default) or SubprocVecEnv")
    parser.add_argument("--eval-freq", type=_non_negative_int, default=10_000,
                        help="evaluate every F env steps (0: no evaluation)")
    parser.add_argument("--eval-episodes", type=_positive_int, default=5)
    parser.add_argument("--checkpoint-freq", type=_positive_int, default=50_000,
                        help="checkpoint every C env steps")
    parser.add_argument("--env-kwargs", type=_json_object, default=None,
                        help='JSON object of env arguments, e.g. \'{"n_satellites": 4}\'')
    parser.add_argument("--eval-env-kwargs", type=_json_object, default=None,
                        help="JSON object of the eval env's arguments (default: --env-kwargs)")
    parser.add_argument("--device", default="auto", help="torch device (default auto)")
    parser.add_argument("--torch-threads", type=_positive_int, default=1,
                        help="torch CPU threads (small MLPs run fastest on one)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--verbose", type=int, default=0, choices=(0, 1, 2))
    return parser


@dataclass
class RunPlan:
    """Everything a run needs, validated."""

    env_id: str
    algo: str
    multi_agent: bool
    total_timesteps: int
    seed: int
    out_dir: Path
    env_kwargs: dict[str, Any]
    eval_env_kwargs: dict[str, Any]
    hyperparams_file: str
    hyperparams_key: str
    raw_hyperparams: dict[str, Any]
    hyperparams: Hyperparams
    args: argparse.Namespace
    argv: list[str]
    previous_config: dict[str, Any] | None = None
    checkpoint: Any = None  # training.callbacks.Checkpoint when resuming


@dataclass(frozen=True)
class RunResult:
    """``start_timesteps``: the step count training started from (the checkpoint's when
    resuming); ``num_timesteps``: the final count."""

    model_path: Path
    start_timesteps: int
    num_timesteps: int


def prepare(args: argparse.Namespace, argv: list[str]) -> RunPlan:
    """Validate the arguments and resolve the configuration; raises UsageError."""
    from training.env_ids import MULTI_AGENT_ENVS, unknown_env_message

    message = unknown_env_message(args.env)
    if message is not None:
        raise UsageError(message)
    multi_agent = args.env in MULTI_AGENT_ENVS
    if multi_agent and args.vec_env == "subproc":
        raise UsageError("--vec-env subproc is not available for multi-agent envs")
    previous = _previous_run(args)
    try:
        raw, key, path = _hyperparams_entry(args, previous)
        hyperparams = resolve_hyperparams(raw, args.algo)
    except HyperparamsError as exc:
        raise UsageError(str(exc)) from None

    seed = 0 if args.seed is None else args.seed
    env_kwargs = dict(args.env_kwargs or {})
    if previous is not None:
        if args.seed is not None and args.seed != previous["seed"]:
            raise UsageError(f"--resume: the run in {args.out} has --seed {previous['seed']}")
        if args.env_kwargs is not None and env_kwargs != previous["env_kwargs"]:
            raise UsageError(f"--resume: the run in {args.out} has --env-kwargs "
                             f"{json.dumps(previous['env_kwargs'])}")
        seed, env_kwargs = previous["seed"], dict(previous["env_kwargs"])
    eval_env_kwargs = env_kwargs if args.eval_env_kwargs is None else dict(args.eval_env_kwargs)
    if previous is not None:
        saved = previous.get("eval_env_kwargs", previous["env_kwargs"])
        if args.eval_env_kwargs is not None and eval_env_kwargs != saved:
            raise UsageError(f"--resume: the run in {args.out} has --eval-env-kwargs "
                             f"{json.dumps(saved)}")
        eval_env_kwargs = dict(saved)
    total = args.timesteps or (previous or {}).get("total_timesteps") or hyperparams.n_timesteps
    if total is None:
        raise UsageError(f"no --timesteps given and entry {key!r} has no n_timesteps")

    plan = RunPlan(env_id=args.env, algo=args.algo, multi_agent=multi_agent,
                   total_timesteps=int(total), seed=seed, out_dir=args.out,
                   env_kwargs=env_kwargs, eval_env_kwargs=eval_env_kwargs,
                   hyperparams_file=str(path), hyperparams_key=key,
                   raw_hyperparams=raw, hyperparams=hyperparams, args=args, argv=argv,
                   previous_config=previous)
    if args.resume:
        from training.callbacks import latest_checkpoint

        plan.checkpoint = latest_checkpoint(
            args.out / CHECKPOINT_DIR, needs_vecnormalize=hyperparams.normalize_kwargs is not None,
            needs_replay_buffer=args.algo != "ppo")
        if plan.checkpoint is None:
            raise UsageError(f"--resume: no complete checkpoint in {args.out / CHECKPOINT_DIR}")
        if plan.checkpoint.num_timesteps > plan.total_timesteps:
            raise UsageError(f"--resume: the checkpoint is at {plan.checkpoint.num_timesteps} "
                             f"steps, beyond --timesteps {plan.total_timesteps}")
    return plan


def _previous_run(args: argparse.Namespace) -> dict[str, Any] | None:
    """The saved config of the run to resume (None for a new run, whose --out must not hold
    one already)."""
    out_dir = args.out
    if not args.resume:
        if (out_dir / "config.yml").exists() or any((out_dir / CHECKPOINT_DIR).glob("*.zip")):
            raise UsageError(f"{out_dir} already holds a run; pass --resume to continue it or "
                             f"choose another --out")
        return None
    previous = read_config(out_dir)
    if previous is None:
        raise UsageError(f"--resume: no run in {out_dir} (config.yml missing)")
    missing = sorted(_CONFIG_KEYS - set(previous if isinstance(previous, dict) else ()))
    if missing:
        raise UsageError(f"--resume: {out_dir / 'config.yml'} is not a training config "
                         f"(missing {', '.join(missing)})")
    for name, value in (("env", args.env), ("algo", args.algo)):
        if previous[name] != value:
            raise UsageError(f"--resume: the run in {out_dir} has --{name} {previous[name]}, "
                             f"not {value}")
    return previous


def _hyperparams_entry(args: argparse.Namespace,
                       previous: dict[str, Any] | None) -> tuple[dict[str, Any], str, str]:
    """(entry, key, file): from --hyperparams or the default file for a new run (with
    --n-envs applied), from the saved config when resuming."""
    if previous is None or args.hyperparams is not None:
        path = args.hyperparams or default_hyperparams_path(args.algo)
        raw, key = load_entry(path, args.env)
        if args.n_envs is not None:
            raw["n_envs"] = args.n_envs
        if previous is None:
            return raw, key, str(path)
        if _without_n_envs(raw) != _without_n_envs(previous["hyperparams"]):
            raise UsageError(f"--resume: --hyperparams {args.hyperparams} differs from the "
                             f"entry the run in {args.out} was started with")
    raw = dict(previous["hyperparams"])
    if args.n_envs is not None and args.n_envs != raw.get("n_envs", 1):
        raise UsageError(f"--resume: the run in {args.out} uses {raw.get('n_envs', 1)} envs, "
                         f"not {args.n_envs}")
    return raw, previous["hyperparams_key"], previous["hyperparams_file"]


def _without_n_envs(entry: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in entry.items() if key != "n_envs"}


def run(plan: RunPlan) -> RunResult:
    """Build the envs and the model (or load the checkpoint), train, save. Configuration
    problems found while building (bad env kwargs, an algorithm that cannot handle the env's
    spaces) raise UsageError before any file is written."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList

    from training import envs
    from training.callbacks import (
        AtomicCheckpointCallback,
        SaveVecNormalizeCallback,
        SeededEvalCallback,
        TqdmProgressCallback,
        atomic_save,
        restore_eval_history,
    )

    args, out_dir = plan.args, plan.out_dir
    torch.set_num_threads(args.torch_threads)
    try:
        venv = envs.make_training_env(plan)
        eval_venv = envs.make_eval_env(plan) if args.eval_freq > 0 else None
        if plan.checkpoint is None:
            model = envs.new_model(plan, venv)
        else:
            model = envs.load_checkpoint(plan.checkpoint, plan, venv)
    except (TypeError, ValueError, AssertionError, KeyError) as exc:
        raise UsageError(f"cannot set up {plan.algo.upper()} on {plan.env_id}: "
                         f"{' '.join(str(exc).split())}") from None
    start = model.num_timesteps

    out_dir.mkdir(parents=True, exist_ok=True)
    write_versions(out_dir)
    append_command(out_dir, plan.argv)
    write_config(out_dir, plan, run_record(plan, start))

    callbacks = [AtomicCheckpointCallback(save_freq=args.checkpoint_freq,
                                          save_path=str(out_dir / CHECKPOINT_DIR))]
    if eval_venv is not None:
        eval_episodes = args.eval_episodes * envs.agents_per_copy(eval_venv)
        evaluation = SeededEvalCallback(
            eval_venv, eval_freq_steps=args.eval_freq, eval_seed=plan.seed + EVAL_SEED_OFFSET,
            n_eval_episodes=eval_episodes, log_path=str(out_dir),
            best_model_save_path=str(out_dir), deterministic=True, verbose=args.verbose,
            callback_on_new_best=SaveVecNormalizeCallback(out_dir / "best_vecnormalize.pkl"))
        if plan.checkpoint is not None:
            restore_eval_history(evaluation, out_dir / "evaluations.npz", start)
        callbacks.append(evaluation)
    if not args.no_progress and sys.stdout.isatty() and sys.stderr.isatty():
        callbacks.append(TqdmProgressCallback())

    remaining = plan.total_timesteps - start
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                    reset_num_timesteps=plan.checkpoint is None, progress_bar=False)
    model_path = out_dir / "model.zip"
    atomic_save(model_path, model.save)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        atomic_save(out_dir / "vecnormalize.pkl", vec_normalize.save)
    venv.close()
    if eval_venv is not None:
        eval_venv.close()
    return RunResult(model_path=model_path, start_timesteps=start,
                     num_timesteps=model.num_timesteps)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = run(prepare(args, argv))
    except UsageError as exc:
        parser.error(str(exc))
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted; --resume continues from the last checkpoint in "
              f"{args.out / CHECKPOINT_DIR}", file=sys.stderr)
        return 130
    print(f"{args.algo.upper()} on {args.env}: {result.num_timesteps} steps "
          f"(started at {result.start_timesteps}); model {result.model_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Train a stable-baselines3 agent on an env made with ``gymnasium.make``.

Usage::

    python -m training.train --env sc_envs/Slew-v0 --algo ppo --timesteps 1000000 \\
        --seed 0 --out runs/slew_ppo_0
    python -m training.train --env sc_envs/Slew-v0 --algo ppo --timesteps 1000000 \\
        --seed 0 --out runs/slew_ppo_0 --resume        # continue a killed run

    python -m training.train --env sc_envs/Slew-v0 --algo ppo --residual-on eigenaxis-pd \\
        --timesteps 200000 --seed 0 --out runs/slew_residual_0   # reference + correction

``--env`` is an env id of the sc-envs registry (``sc_envs.registry.ENVS``) or any other
registered Gymnasium id; a multi-agent (PettingZoo) id of the registry
(``areostationary_phasing_v0``) is trained with parameter sharing: one policy for all agents,
timesteps counted in agent-steps.
Hyperparameters come from ``training/hyperparams/<algo>.yml`` (``--hyperparams`` to use
another file), keyed by env id with a ``default`` entry; ``--n-envs`` overrides ``n_envs``
and ``--timesteps`` overrides ``n_timesteps``.

Files written in ``--out`` (text files and models atomically, via a temporary file):
``config.yml`` (written first: arguments, hyperparameter entry, resolved values, one record
per (re)start with the torch device actually used and how it ended), ``command.txt`` (one
command line per (re)start), ``versions.json``, ``model.zip`` and ``vecnormalize.pkl``
(final), ``evaluations.npz``, ``best_model.zip`` and ``best_vecnormalize.pkl`` (EvalCallback
on an env seeded ``seed + 10000``), and ``checkpoints/`` (model, VecNormalize statistics,
replay buffer and training state; see ``baselines.common.checkpoints``), and SB3's progress
log ``progress.csv`` (``training.logs``; with ``--tensorboard-log DIR`` also TensorBoard
events in ``DIR/<name of --out>``, as the ``tensorboard_log`` hyperparameter key does).

SB3 trains in whole rollouts (PPO: ``n_steps`` x envs): a ``--timesteps`` that is not a
multiple ends above it, and a one-line note says where before training starts. On a
terminal a progress bar shows the steps; otherwise (a batch job's log) a progress line is
printed every ``--progress-interval`` seconds.

``--resume`` continues the run in ``--out`` from its newest complete checkpoint until
``--timesteps`` in total; the run's saved configuration is reused (conflicting
``--hyperparams``, ``--n-envs``, ``--env-kwargs`` or ``--seed`` are refused). The checkpoint's
training state (random streams, env states, noise; ``training.resume_state``) is restored,
so a run killed after a checkpoint and resumed with the same ``--timesteps`` ends with the
same weights as the uninterrupted run on the same machine and thread count.

``--overwrite`` starts the run in ``--out`` over (e.g. one that crashed before its first
checkpoint, which cannot be resumed): it deletes the files of the previous run, and only in
a directory whose ``config.yml`` marks it as a training run (``training.run_files``). The
name is the one output-directory flags usually have in ML tools (``overwrite_output_dir``);
rl-baselines3-zoo has none because it numbers its run directories.

``--device``: ``auto`` (CUDA if available, else CPU), ``cpu``, ``cuda``, ``cuda:N`` or
``mps``. Naming a device this machine does not have is a usage error, not a silent run on
the CPU; config.yml records the device the model was actually put on.

Exit status (``baselines.common.errors``): 0 done; 2 usage error (a bad flag, hyperparameter
file or output directory), one line on stderr before any work starts; 1 training failed
(diverged, env error), one line on stderr, the reason also in config.yml; 130 interrupted.

``--residual-on POLICY [--residual-scale S]`` trains a residual agent (single-agent envs of
the registry): the env action is the reference POLICY's (any name ``sc-baselines`` knows
for the env) plus S times the agent's action, clipped to the action bounds, and the
network's action output starts at zero, so the untrained agent flies the reference
(``training.residual``, ``baselines.policies.residual``). config.yml and every saved model
record the reference and S; ``sc-baselines evaluate --policy sb3:DIR/model.zip`` re-applies
them.

``--pretrain-bc DATASET_ID [--pretrain-data-path DIR]`` starts a plain PPO/A2C/TRPO agent
from a Minari dataset of reference rollouts (``sc-baselines demos``): its policy is cloned
on the dataset, its critic warmed up on the dataset's returns, its log-std set small, its
VecNormalize statistics started from the dataset and frozen (``training.bc``), then RL
fine-tunes it. The dataset must have been recorded on the run's env with its env kwargs;
config.yml records it (id, policy, episodes, seeds) and the cloning's losses.

This module reads the command line into a ``training.plan.RunPlan`` (``prepare``); the run
itself is ``training.runner``'s.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from baselines.common.argtypes import int_at_least, positive_float
from baselines.common.checkpoints import (
    CHECKPOINT_DIR,
    MODEL_FILE,
    TRAINING_ALGORITHMS,
    checkpoints_in,
)
from baselines.common.errors import EXIT_FAILED, ComputationFailed, UsageError, one_line
from baselines.common.jsonio import dumps
from baselines.common.preflight import check_output_dir
from baselines.policies.residual import DEFAULT_RESIDUAL_SCALE
from training import arguments
from training.env_ids import is_multi_agent, unknown_env_message
from training.hyperparameters import (
    Hyperparams,
    HyperparamsError,
    default_hyperparams_path,
    load_entry,
    resolve_hyperparams,
)
from training.plan import VEC_ENVS, RunPlan, RunResult, newest_checkpoint
from training.run_files import CONFIG_KEYS, is_run_config, read_config

__all__ = ["build_parser", "main", "prepare", "run"]

PROG = "python -m training.train"


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog=PROG, description="Train a stable-baselines3 agent on an env "
                            "made with gymnasium.make (or a multi-agent env of the registry, "
                            "with parameter sharing). Exit codes: 0 done, 1 training failed, "
                            "2 usage error, 130 interrupted.")
    parser.add_argument("--env", required=True, help="env id, e.g. sc_envs/Slew-v0")
    parser.add_argument("--algo", required=True, choices=TRAINING_ALGORITHMS,
                        help="the SB3 algorithm: " + ", ".join(TRAINING_ALGORITHMS))
    parser.add_argument("--timesteps", type=arguments.step_count(1), default=None,
                        metavar="N", help="total env steps, e.g. 1e6 (default: the entry's "
                        "n_timesteps); rounded up to whole rollouts, with a note")
    parser.add_argument("--seed", type=arguments.seed, default=None, metavar="S",
                        help=f"random seed in [0, {arguments.MAX_SEED}] (default 0)")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="the run directory (config, models, checkpoints, logs)")
    parser.add_argument("--tensorboard-log", type=Path, default=None, metavar="DIR",
                        help="also write TensorBoard events into DIR/<name of --out> (needs "
                        "the tensorboard package, in the train extra)")
    parser.add_argument("--hyperparams", type=Path, default=None, metavar="FILE.yml",
                        help="YAML file (default training/hyperparams/<algo>.yml)")
    restart = parser.add_mutually_exclusive_group()
    restart.add_argument("--resume", action="store_true",
                         help="continue the run in --out from its latest checkpoint")
    restart.add_argument("--overwrite", action="store_true",
                         help="delete the run in --out (only a training run's files) and "
                              "start over")
    parser.add_argument("--n-envs", type=int_at_least(1), default=None, metavar="N",
                        help="parallel envs (default: the entry's n_envs)")
    parser.add_argument("--vec-env", choices=VEC_ENVS, default="dummy",
                        help="DummyVecEnv (default) or SubprocVecEnv")
    parser.add_argument("--eval-freq", type=arguments.step_count(0), default=10_000,
                        metavar="F", help="evaluate every F env steps (default 10000; 0: no "
                        "evaluation)")
    parser.add_argument("--eval-episodes", type=int_at_least(1), default=5, metavar="E",
                        help="episodes per evaluation (per agent, multi-agent; default 5)")
    parser.add_argument("--checkpoint-freq", type=arguments.step_count(1), default=50_000,
                        metavar="C", help="checkpoint every C env steps (default 50000)")
    parser.add_argument("--env-kwargs", type=arguments.json_object, default=None,
                        metavar="JSON",
                        help='JSON object of env arguments, e.g. \'{"n_satellites": 4}\'')
    parser.add_argument("--eval-env-kwargs", type=arguments.json_object, default=None,
                        metavar="JSON",
                        help="JSON object of the eval env's arguments (default: --env-kwargs)")
    parser.add_argument("--device", default="auto",
                        help="torch device: auto (default), cpu, cuda, cuda:N or mps")
    parser.add_argument("--torch-threads", type=int_at_least(1), default=1, metavar="N",
                        help="torch CPU threads (small MLPs run fastest on one)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar and no progress lines")
    parser.add_argument("--progress-interval", type=positive_float, default=60.0,
                        metavar="S", help="seconds between progress lines when stdout is not "
                        "a terminal (default 60)")
    parser.add_argument("--verbose", type=int, default=0, choices=(0, 1, 2),
                        help="SB3's verbosity: 0 quiet (default), 1 its progress table on "
                        "stdout and evaluation results, 2 debug messages")
    _add_agent_start_flags(parser)
    return parser


def _add_agent_start_flags(parser: argparse.ArgumentParser) -> None:
    """Flags that say what the agent starts from (a plain network by default)."""
    parser.add_argument("--residual-on", default=None, metavar="POLICY",
                        help="train a residual agent: the env action is POLICY's (a reference "
                        "policy of the env, e.g. eigenaxis-pd, scp-lqr) plus the agent's "
                        "correction, which starts at zero (training.residual)")
    parser.add_argument("--residual-scale", type=arguments.residual_scale, default=None,
                        metavar="S", help="bound of the correction in half-ranges of the action "
                        f"box, in (0, 1] (default {DEFAULT_RESIDUAL_SCALE}); with --residual-on")
    parser.add_argument("--pretrain-bc", default=None, metavar="DATASET_ID",
                        help="start the agent from a Minari dataset of reference rollouts "
                        "(sc-baselines demos): behaviour cloning, critic warm-up, then RL "
                        "(training.bc; PPO, A2C, TRPO)")
    parser.add_argument("--pretrain-data-path", type=Path, default=None, metavar="DIR",
                        help="the datasets' root for --pretrain-bc (default: Minari's, "
                        "MINARI_DATASETS_PATH or ~/.minari/datasets)")


def prepare(args: argparse.Namespace, argv: list[str]) -> RunPlan:
    """The plan of the run the arguments ask for: arguments validated, configuration
    resolved (the saved one when resuming), checkpoint found; raises UsageError. Reads
    files only (torch is imported for the device check, SB3 to read a training state)."""
    message = unknown_env_message(args.env)
    if message is not None:
        raise UsageError(message)
    check_output_dir(args.out, "--out")
    device = arguments.resolve_device(args.device)
    arguments.torch_threads(args.torch_threads)
    previous, overwrite = _previous_run(args)
    if previous is None:
        residual = arguments.residual_spec(args.env, args.residual_on, args.residual_scale,
                                           multi_agent=is_multi_agent(args.env))
    else:
        residual = arguments.resumed_residual_spec(previous.get("residual"), args.residual_on,
                                                   args.residual_scale)
    pretrain_bc = _pretrain_record(args, previous, residual)
    try:
        raw, key, path = _hyperparams_entry(args, previous)
        hyperparams = resolve_hyperparams(raw, args.algo)
    except HyperparamsError as exc:
        raise UsageError(str(exc)) from None

    tensorboard_log = _tensorboard_log(args.tensorboard_log, hyperparams)
    seed = 0 if args.seed is None else args.seed
    env_kwargs = dict(args.env_kwargs or {})
    if previous is not None:
        if args.seed is not None and args.seed != previous["seed"]:
            raise UsageError(f"--resume: the run in {args.out} has --seed {previous['seed']}")
        if args.env_kwargs is not None and env_kwargs != previous["env_kwargs"]:
            raise UsageError(f"--resume: the run in {args.out} has --env-kwargs "
                             f"{dumps(previous['env_kwargs'])}")
        seed, env_kwargs = previous["seed"], dict(previous["env_kwargs"])
    eval_env_kwargs = env_kwargs if args.eval_env_kwargs is None else dict(args.eval_env_kwargs)
    if previous is not None:
        saved = previous.get("eval_env_kwargs", previous["env_kwargs"])
        if args.eval_env_kwargs is not None and eval_env_kwargs != saved:
            raise UsageError(f"--resume: the run in {args.out} has --eval-env-kwargs "
                             f"{dumps(saved)}")
        eval_env_kwargs = dict(saved)
    total = args.timesteps or (previous or {}).get("total_timesteps") or hyperparams.n_timesteps
    if total is None:
        raise UsageError(f"no --timesteps given and entry {key!r} has no n_timesteps")
    checkpoint, resume_state = _resume_point(args.out, hyperparams, args.algo) \
        if args.resume else (None, None)

    return RunPlan(env_id=args.env, algo=args.algo, multi_agent=is_multi_agent(args.env),
                   total_timesteps=int(total), seed=seed, out_dir=args.out,
                   env_kwargs=env_kwargs, eval_env_kwargs=eval_env_kwargs,
                   hyperparams_file=str(path), hyperparams_key=key,
                   raw_hyperparams=raw, hyperparams=hyperparams, argv=tuple(argv),
                   vec_env=args.vec_env, eval_freq=args.eval_freq,
                   eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq,
                   requested_device=args.device, device=device,
                   torch_threads=args.torch_threads, progress=not args.no_progress,
                   verbose=args.verbose, previous_config=previous, checkpoint=checkpoint,
                   resume_state=resume_state, overwrite=overwrite,
                   tensorboard_log=tensorboard_log, progress_interval_s=args.progress_interval,
                   residual=residual, pretrain_bc=pretrain_bc)


def _pretrain_record(args: argparse.Namespace, previous: dict[str, Any] | None,
                     residual) -> dict[str, Any] | None:
    """What ``--pretrain-bc`` starts the run from: for a new run, the dataset's record
    (``training.bc.check_pretrain_dataset``: it loads, it was recorded on this env with these
    env kwargs); on resume, the recorded one (the cloning is not redone). UsageError for an
    algorithm that cannot be cloned into, a multi-agent env, a residual agent, or a resume
    that names another dataset."""
    if previous is not None:
        record = previous.get("pretrain_bc")
        recorded = None if record is None else record["dataset_id"]
        if args.pretrain_bc is not None and args.pretrain_bc != recorded:
            raise UsageError(f"--resume: the run in {args.out} was started "
                             f"{'from ' + recorded if recorded else 'without --pretrain-bc'}")
        return record
    if args.pretrain_bc is None:
        if args.pretrain_data_path is not None:
            raise UsageError("--pretrain-data-path needs --pretrain-bc DATASET_ID")
        return None
    from training.bc import BC_ALGORITHMS, check_pretrain_dataset
    if args.algo not in BC_ALGORITHMS:
        raise UsageError(f"--pretrain-bc clones into an on-policy actor-critic "
                         f"({', '.join(BC_ALGORITHMS)}), not {args.algo}")
    if is_multi_agent(args.env) or residual is not None:
        raise UsageError(f"--pretrain-bc is for a plain agent on a single-agent env, not "
                         f"{'a residual agent' if residual is not None else args.env}")
    record = check_pretrain_dataset(args.pretrain_bc, args.env,
                                    data_path=args.pretrain_data_path,
                                    env_kwargs=dict(args.env_kwargs or {}))
    root = args.pretrain_data_path
    # As given (relative to the run's working directory when relative), so that a committed
    # record names no machine's checkout.
    return {**record, "data_path": None if root is None else str(root)}


def _tensorboard_log(flag: Path | None, hyperparams: Hyperparams) -> Path | None:
    """The TensorBoard directory: ``--tensorboard-log``, else the entry's ``tensorboard_log``
    key (taken out of the algorithm's arguments: the script sets SB3's logger itself);
    ``UsageError`` if it is not a usable directory or tensorboard is not installed."""
    key = hyperparams.algo_kwargs.pop("tensorboard_log", None)
    if flag is None and key is None:
        return None
    name = "--tensorboard-log" if flag is not None else "hyperparameter tensorboard_log"
    if flag is None and not isinstance(key, str):
        raise UsageError(f"{name} must be a directory name, got {key!r}")
    path = Path(flag if flag is not None else key)
    check_output_dir(path, name)
    arguments.check_tensorboard(name)
    return path


def _resume_point(out: Path, hyperparams: Hyperparams, algo: str):
    """(the checkpoint to resume from, its training state or None)."""
    from training.resume_state import read_state  # imports SB3

    checkpoint = newest_checkpoint(out, hyperparams, algo)
    if checkpoint is None:
        raise UsageError(f"--resume: the run in {out} has no complete checkpoint in "
                         f"{out / CHECKPOINT_DIR} (it stopped before the first one); pass "
                         f"--overwrite instead of --resume to start it over")
    if not checkpoint.state_path.is_file():
        return checkpoint, None
    try:
        return checkpoint, read_state(checkpoint.state_path)
    except ValueError as exc:
        raise UsageError(f"--resume: {exc}") from None


def _read_config(out_dir: Path) -> tuple[bool, Any]:
    """(config.yml exists, its content or None if unreadable)."""
    if not (out_dir / "config.yml").exists():
        return False, None
    try:
        return True, read_config(out_dir)
    except Exception:  # any unreadable file is "not a training config"
        return True, None


def _previous_run(args: argparse.Namespace) -> tuple[dict[str, Any] | None, bool]:
    """(the saved config of the run to resume or None for a new run, whether the run in
    --out is to be cleared first). Refuses an --out that holds a run unless --resume or
    --overwrite says what to do with it."""
    out_dir = args.out
    exists, config = _read_config(out_dir)
    if not args.resume:
        if exists and not is_run_config(config):
            raise UsageError(f"--out {out_dir}: its config.yml is not a training run's; "
                             f"choose another --out")
        if exists and args.overwrite:
            return None, True
        checkpoints = checkpoints_in(out_dir / CHECKPOINT_DIR)
        if exists and checkpoints:
            raise UsageError(f"{out_dir} already holds a run with checkpoints; pass --resume "
                             f"to continue it, --overwrite to start it over, or choose "
                             f"another --out")
        if exists:
            raise UsageError(f"{out_dir} holds a run that stopped before its first "
                             f"checkpoint (nothing to resume); pass --overwrite to start it "
                             f"over, or choose another --out")
        if checkpoints or (out_dir / MODEL_FILE).exists():
            raise UsageError(f"{out_dir} holds a model or checkpoints but no config.yml; "
                             f"--overwrite clears only a directory whose config.yml marks it "
                             f"as a training run: remove them or choose another --out")
        return None, False
    if not exists:
        raise UsageError(f"--resume: no run in {out_dir} (config.yml missing); start it "
                         f"without --resume")
    missing = sorted(CONFIG_KEYS - set(config if isinstance(config, dict) else ()))
    if missing:
        raise UsageError(f"--resume: {out_dir / 'config.yml'} is not a training config "
                         f"(missing {', '.join(missing)})")
    for name, value in (("env", args.env), ("algo", args.algo)):
        if config[name] != value:
            raise UsageError(f"--resume: the run in {out_dir} has --{name} {config[name]}, "
                             f"not {value}")
    return config, False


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
    """Build the envs and the model (or load the checkpoint), train, save
    (``training.runner.run_plan``). Configuration problems found while building raise
    UsageError before any file is written; a failure while training raises
    ComputationFailed."""
    from training.runner import run_plan  # imports torch and SB3

    return run_plan(plan)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = run(prepare(args, argv))
    except UsageError as exc:
        parser.error(str(exc))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; --resume continues from the last checkpoint in "
              f"{args.out / CHECKPOINT_DIR}", file=sys.stderr)
        return 130
    except ComputationFailed as exc:
        print(f"{PROG}: failed: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except Exception as exc:  # the contract: one line, never a traceback
        print(f"{PROG}: failed: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{args.algo.upper()} on {args.env}: {result.num_timesteps} steps "
          f"(started at {result.start_timesteps}); model {result.model_path}")
    return 0


def _one_line(exc: BaseException) -> str:
    return one_line(exc) or type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())

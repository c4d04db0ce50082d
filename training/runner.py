"""One training run of a validated ``training.plan.RunPlan``: build the envs and the model
(or load the checkpoint), check the memory the sample buffer needs, write the run files,
train with the checkpoint and evaluation callbacks, save.

Errors are sorted by when they happen: a configuration that cannot be built (bad env
kwargs, an algorithm that cannot handle the env's spaces, a buffer larger than the memory)
raises ``UsageError`` before any file is written; anything that goes wrong while training
(divergence, an env error) raises ``ComputationFailed`` with the step count reached, is
recorded in config.yml, and names the checkpoint a ``--resume`` would continue from.

While it trains the run reports through ``training.logs``: SB3's logger (CSV progress log,
TensorBoard events if asked) set on the model, a note when the step count will be rounded
up to whole rollouts, and a progress bar on a terminal or progress lines in a log file.
"""

from __future__ import annotations

import dataclasses
import sys

import torch
from stable_baselines3.common.callbacks import CallbackList

from baselines.common.checkpoints import MODEL_FILE, VECNORMALIZE_FILE
from baselines.common.errors import ComputationFailed, UsageError, one_line
from baselines.common.preflight import check_memory
from training import envs, logs
from training.callbacks import (
    AtomicCheckpointCallback,
    SaveVecNormalizeCallback,
    SeededEvalCallback,
    TqdmProgressCallback,
    atomic_save,
    check_finite,
    restore_eval_history,
)
from training.plan import EVAL_SEED_OFFSET, RunPlan, RunResult, newest_checkpoint
from training.run_files import (
    append_command,
    clear_run,
    finish_run,
    run_record,
    write_config,
    write_versions,
)

__all__ = ["run_plan"]

_SETUP_ERRORS = (TypeError, ValueError, AssertionError, KeyError)


def _close(*venvs) -> None:
    for venv in venvs:
        if venv is not None:
            venv.close()


def _build(plan: RunPlan):
    """(training venv, eval venv or None, model); UsageError for a configuration that
    cannot be built."""
    venv = eval_venv = None
    try:
        venv = envs.make_training_env(plan)
        copies = 2 if plan.checkpoint is not None and plan.algo != "ppo" else 1
        check_memory(copies * envs.buffer_bytes(plan, venv),
                     f"the {'rollout' if plan.algo == 'ppo' else 'replay'} buffer of "
                     f"{plan.algo.upper()} ({venv.num_envs} envs)")
        if plan.eval_freq > 0:
            eval_venv = envs.make_eval_env(plan)
        if plan.checkpoint is None:
            model = envs.new_model(plan, venv)
        else:
            model = envs.load_checkpoint(plan.checkpoint, plan, venv)
    except UsageError:
        _close(venv, eval_venv)
        raise
    except _SETUP_ERRORS as exc:
        _close(venv, eval_venv)
        raise UsageError(f"cannot set up {plan.algo.upper()} on {plan.env_id}: "
                         f"{one_line(exc)}") from None
    except BaseException:
        _close(venv, eval_venv)
        raise
    return venv, eval_venv, model


def _pretrain(plan: RunPlan, model) -> RunPlan:
    """A new ``--pretrain-bc`` run: clone its dataset into ``model`` (``training.bc``) and
    return the plan with the cloning's stats in its record. A resumed one: its VecNormalize
    statistics stay frozen if the cloning froze them (``load_checkpoint`` sets training
    mode), or the resumed part would undo the clone's input scaling."""
    record = plan.pretrain_bc
    if record is None:
        return plan
    if plan.checkpoint is not None:
        vec_normalize = model.get_vec_normalize_env()
        if vec_normalize is not None and (record.get("stats") or {}).get(
                "normalization") == "frozen":
            vec_normalize.training = False
        return plan
    from training.bc import pretrain_from_dataset
    try:
        stats = pretrain_from_dataset(
            model, record["dataset_id"], seed=plan.seed, data_path=record.get("data_path"),
            env_wrappers=plan.hyperparams.env_wrappers, env_id=plan.env_id)
    except ValueError as exc:
        raise UsageError(f"--pretrain-bc {record['dataset_id']}: {one_line(exc)}") from None
    return dataclasses.replace(plan, pretrain_bc={**record, "stats": stats})


def _callbacks(plan: RunPlan, model, eval_venv):
    out_dir = plan.out_dir
    companions = []
    if eval_venv is not None:
        eval_episodes = plan.eval_episodes * envs.agents_per_copy(eval_venv)
        evaluation = SeededEvalCallback(
            eval_venv, eval_freq_steps=plan.eval_freq, eval_seed=plan.seed + EVAL_SEED_OFFSET,
            n_eval_episodes=eval_episodes, log_path=str(out_dir),
            best_model_save_path=str(out_dir), deterministic=True, verbose=plan.verbose,
            callback_on_new_best=SaveVecNormalizeCallback(out_dir / "best_vecnormalize.pkl"))
        if plan.checkpoint is not None:
            restore_eval_history(evaluation, out_dir / "evaluations.npz", model.num_timesteps)
        companions.append(evaluation)
    if plan.progress and sys.stdout.isatty() and sys.stderr.isatty():
        companions.append(TqdmProgressCallback())
    elif plan.progress and not sys.stdout.isatty():
        total = logs.rounded_total(model, model.num_timesteps, plan.total_timesteps)
        companions.append(logs.ProgressLineCallback(total, plan.progress_interval_s))
    checkpoints = AtomicCheckpointCallback(save_freq=plan.checkpoint_freq,
                                           save_path=str(plan.checkpoint_dir),
                                           resume_state=plan.resume_state,
                                           companions=companions)
    return [checkpoints, *companions]


def _resume_hint(plan: RunPlan) -> str:
    checkpoint = newest_checkpoint(plan.out_dir, plan.hyperparams, plan.algo)
    if checkpoint is None:
        return "no checkpoint was written; --overwrite starts the run over"
    return f"--resume continues from the checkpoint at {checkpoint.num_timesteps} steps"


def run_plan(plan: RunPlan) -> RunResult:
    """Train ``plan`` to its ``total_timesteps``; see the module docstring for errors."""
    torch.set_num_threads(plan.torch_threads)
    venv, eval_venv, model = _build(plan)
    try:
        plan = _pretrain(plan, model)
    except BaseException:
        _close(venv, eval_venv)
        raise
    out_dir = plan.out_dir
    start = model.num_timesteps
    if plan.checkpoint is not None and plan.resume_state is None:
        print(f"warning: {plan.checkpoint.model_path} has no training-state file (an older "
              f"checkpoint): the envs restart their episodes and the random streams are "
              f"reseeded, so the result will differ from an uninterrupted run",
              file=sys.stderr)
    try:
        if plan.overwrite:
            removed = clear_run(out_dir)
            print(f"--overwrite: deleted the previous run in {out_dir} ({len(removed)} files)")
        out_dir.mkdir(parents=True, exist_ok=True)
        write_config(out_dir, plan, run_record(plan, start, str(model.device)))
        write_versions(out_dir)
        append_command(out_dir, plan.argv, new_run=plan.checkpoint is None)
        # SB3's logger, set before learn: without it SB3 makes its own (and an empty
        # SB3-<timestamp> directory in the temporary directory).
        model.set_logger(logs.run_logger(out_dir, start, plan.tensorboard_log, plan.verbose))
        callbacks = _callbacks(plan, model, eval_venv)
    except BaseException:
        _close(venv, eval_venv)
        raise
    notice = logs.rounding_notice(model, start, plan.total_timesteps)
    if notice is not None:
        print(notice, flush=True)

    try:
        remaining = plan.total_timesteps - start
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                        reset_num_timesteps=plan.checkpoint is None, progress_bar=False)
        check_finite(model)
        model_path = out_dir / MODEL_FILE
        atomic_save(model_path, model.save)
        vec_normalize = model.get_vec_normalize_env()
        if vec_normalize is not None:
            atomic_save(out_dir / VECNORMALIZE_FILE, vec_normalize.save)
    except KeyboardInterrupt:
        finish_run(out_dir, "interrupted", model.num_timesteps)
        raise
    except Exception as exc:  # reported as one line, exit status 1
        reason = one_line(exc) or type(exc).__name__
        if not isinstance(exc, ComputationFailed):
            reason = f"training failed at {model.num_timesteps} steps: " \
                     f"{type(exc).__name__}: {reason}"
        message = f"{reason}; {_resume_hint(plan)}"
        finish_run(out_dir, "failed", model.num_timesteps, message)
        raise ComputationFailed(message) from exc
    finally:
        _close(venv, eval_venv)
        model.logger.close()
    finish_run(out_dir, "done", model.num_timesteps)
    return RunResult(model_path=model_path, start_timesteps=start,
                     num_timesteps=model.num_timesteps)

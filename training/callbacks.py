"""Callbacks of the training script: checkpoints that survive a killed run, evaluation on a
step schedule with fixed seeds, and a tqdm progress bar.

A checkpoint at N env steps is a set of files in ``checkpoints/`` named by
``baselines.common.checkpoints``: the model, its VecNormalize statistics (when normalizing)
and replay buffer (off-policy algorithms) under SB3's CheckpointCallback names, plus the rest
of the training state (random streams, env states..., ``training.resume_state``). Every file
is written to a temporary name and renamed, the model last, so a model file on disk means
its companions are complete: a run killed at any moment resumes from the newest complete
checkpoint. A checkpoint is never written from a model whose parameters (or normalization
statistics) are no longer finite: training stops with ``ComputationFailed`` instead, and the
previous checkpoint stays the newest.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from tqdm import tqdm

from baselines.common.checkpoints import CHECKPOINT_PREFIX, Checkpoint
from baselines.common.errors import ComputationFailed
from baselines.common.jsonio import atomic_path
from training import resume_state

__all__ = [
    "AtomicCheckpointCallback",
    "SaveVecNormalizeCallback",
    "SeededEvalCallback",
    "TqdmProgressCallback",
    "atomic_save",
    "check_finite",
    "restore_eval_history",
]


def atomic_save(path: str | Path, save: Callable[[str], None]) -> None:
    """Call ``save(temporary_path)`` then rename the result to ``path`` (same directory, so
    the rename is atomic); on any failure the temporary file is removed
    (``baselines.common.jsonio.atomic_path``)."""
    with atomic_path(path) as tmp:
        save(str(tmp))


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's CheckpointCallback (same file names, VecNormalize statistics and replay buffer
    included), with these changes:

    - ``save_freq`` counts env steps (``num_timesteps``), not callback calls, so the schedule
      is the same for any number of envs and survives a resume;
    - the checkpoint is taken at the start of the next rollout, after the policy update that
      used the samples up to that step (and, for off-policy algorithms, once the step's
      transition is in the replay buffer), so the saved state is consistent; for PPO this is
      a rollout boundary;
    - the training state of ``training.resume_state`` is saved with it, and a resumed run
      gives that state back as ``resume_state``: it is re-applied at the point of the loop
      where it was captured, so the resumed run continues as the uninterrupted one would;
    - files are written atomically, the model last; a final checkpoint is written at the end
      of training; non-finite parameters raise ``ComputationFailed`` instead of a save.

    Args:
        save_freq: checkpoint every ``save_freq`` env steps, > 0.
        save_path: the checkpoint directory.
        resume_state: the state read from the checkpoint being resumed, or None.
        companions: the other callbacks of the run, whose counters go into the state.
    """

    def __init__(self, save_freq: int, save_path: str, *, resume_state: dict | None = None,
                 companions=()) -> None:
        super().__init__(save_freq=save_freq, save_path=save_path, name_prefix=CHECKPOINT_PREFIX,
                         save_replay_buffer=True, save_vecnormalize=True)
        self._next_due: int | None = None
        self._pending = resume_state
        self.companions = tuple(companions)
        self.saved: list[int] = []

    def _on_training_start(self) -> None:
        self._next_due = self._following(self.model.num_timesteps)
        if self._pending is not None and self._pending["point"] == "training_end":
            self._restore()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self._pending is not None:  # the first rollout start of a resumed run
            self._restore()
            return
        if self._next_due is not None and self.model.num_timesteps >= self._next_due:
            self.save_now()
            self._next_due = self._following(self.model.num_timesteps)

    def _on_training_end(self) -> None:
        if not self.saved or self.saved[-1] != self.model.num_timesteps:
            self.save_now(point="training_end")

    def _restore(self) -> None:
        resume_state.restore(self.model, self._pending, (self, *self.companions))
        self._pending = None

    def _following(self, num_timesteps: int) -> int:
        """The first multiple of ``save_freq`` above ``num_timesteps``."""
        return (num_timesteps // self.save_freq + 1) * self.save_freq

    def save_now(self, point: str = "rollout_start") -> Checkpoint:
        """Write the checkpoint at the model's current ``num_timesteps``, its training state
        captured at ``point`` (see ``training.resume_state.POINTS``)."""
        num_timesteps = self.model.num_timesteps
        check_finite(self.model)
        checkpoint = Checkpoint.at(self.save_path, num_timesteps)
        state = resume_state.capture(self.model, point, (self, *self.companions))
        atomic_save(checkpoint.state_path, lambda path: resume_state.write_state(path, state))
        if getattr(self.model, "replay_buffer", None) is not None:
            atomic_save(checkpoint.replay_buffer_path, self.model.save_replay_buffer)
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            atomic_save(checkpoint.vecnormalize_path, vec_normalize.save)
        atomic_save(checkpoint.model_path, self.model.save)
        self.saved.append(num_timesteps)
        if self.verbose >= 1:
            print(f"checkpoint at {num_timesteps} steps: {checkpoint.model_path}")
        return checkpoint


def check_finite(model) -> None:
    """Raise ``ComputationFailed`` if a policy parameter or a VecNormalize statistic of
    ``model`` is NaN or infinite (training has diverged)."""
    for name, parameter in model.policy.named_parameters():
        if not bool(torch.isfinite(parameter).all()):
            raise ComputationFailed(f"training diverged: policy parameter {name} is not "
                                    f"finite at {model.num_timesteps} steps")
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        obs_rms = getattr(vec_normalize, "obs_rms", None)  # absent with norm_obs=False
        statistics = [] if obs_rms is None else [("observation", rms) for rms in (
            obs_rms.values() if isinstance(obs_rms, dict) else [obs_rms])]
        for label, rms in [*statistics, ("return", vec_normalize.ret_rms)]:
            if not (np.all(np.isfinite(rms.mean)) and np.all(np.isfinite(rms.var))):
                raise ComputationFailed(f"training diverged: the {label} normalization "
                                        f"statistics are not finite at "
                                        f"{model.num_timesteps} steps")


class SeededEvalCallback(EvalCallback):
    """SB3's EvalCallback (evaluations.npz, best_model.zip), run every ``eval_freq_steps``
    env steps (a schedule that does not depend on the number of envs and survives a resume),
    with the eval env re-seeded to ``eval_seed`` before each evaluation so that every point of
    the learning curve is measured on the same episodes."""

    def __init__(self, eval_env, *, eval_freq_steps: int, eval_seed: int, **kwargs) -> None:
        super().__init__(eval_env, eval_freq=1, **kwargs)
        self.eval_freq_steps = eval_freq_steps
        self.eval_seed = eval_seed
        self._next_due: int | None = None

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._next_due = self._following(self.model.num_timesteps)

    def _on_step(self) -> bool:
        if self._next_due is None or self.model.num_timesteps < self._next_due:
            return True
        self._next_due = self._following(self.model.num_timesteps)
        self.eval_env.seed(self.eval_seed)
        if self.log_path is None:
            return super()._on_step()
        # EvalCallback writes evaluations.npz in place; write it beside and rename instead.
        final = self.log_path
        directory, name = os.path.split(final)
        self.log_path = os.path.join(directory, f".{name}.{os.getpid()}.tmp")
        try:
            continue_training = super()._on_step()
        finally:
            self.log_path, written = final, self.log_path + ".npz"
        if os.path.exists(written):
            os.replace(written, final + ".npz")
        return continue_training

    def _following(self, num_timesteps: int) -> int:
        return (num_timesteps // self.eval_freq_steps + 1) * self.eval_freq_steps


class SaveVecNormalizeCallback(BaseCallback):
    """Given to EvalCallback as ``callback_on_new_best``: saves the VecNormalize statistics
    that go with ``best_model.zip``."""

    def __init__(self, path: str | Path) -> None:
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            atomic_save(self.path, vec_normalize.save)
        return True


class TqdmProgressCallback(BaseCallback):
    """A tqdm progress bar over the total step count (SB3's own bar needs ``rich``)."""

    def __init__(self) -> None:
        super().__init__()
        self._bar: tqdm | None = None

    def _on_training_start(self) -> None:
        total = int(self.locals["total_timesteps"])
        self._bar = tqdm(total=total, initial=self.model.num_timesteps, unit="step",
                         dynamic_ncols=True, file=sys.stderr)

    def _on_step(self) -> bool:
        if self._bar is not None:
            self._bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def restore_eval_history(callback: EvalCallback, npz_path: str | Path,
                         up_to_timesteps: int) -> int:
    """Reload the learning curve of a resumed run into ``callback`` so that evaluations.npz
    keeps growing instead of restarting. Evaluations after the checkpoint (``up_to_timesteps``)
    belong to the part of the run that is being redone and are dropped. A curve measured with
    another number of episodes is moved to ``evaluations_until_<steps>.npz`` instead. Returns
    the number of evaluations kept."""
    npz_path = Path(npz_path)
    if not npz_path.is_file():
        return 0
    with np.load(npz_path) as data:
        curve = {key: data[key] for key in data.files}
    if curve["results"].ndim != 2 or curve["results"].shape[1] != callback.n_eval_episodes:
        # Measured with another number of episodes: keep the old curve aside, start anew.
        os.replace(npz_path, npz_path.with_name(f"evaluations_until_{up_to_timesteps}.npz"))
        return 0
    keep = curve["timesteps"] <= up_to_timesteps
    callback.evaluations_timesteps = curve["timesteps"][keep].tolist()
    callback.evaluations_results = curve["results"][keep].tolist()
    callback.evaluations_length = curve["ep_lengths"][keep].tolist()
    if "successes" in curve:
        callback.evaluations_successes = curve["successes"][keep].tolist()
    if callback.evaluations_results:
        means = [float(np.mean(r)) for r in callback.evaluations_results]
        callback.best_mean_reward = max(means)
        callback.last_mean_reward = means[-1]
    return len(callback.evaluations_timesteps)

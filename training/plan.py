"""What one training run is: the ``RunPlan`` that ``training.train`` makes from its command
line and ``training.runner`` / ``training.envs`` carry out, and the ``RunResult`` it ends
with.

The plan is frozen and checks itself on construction: whatever reaches the runner is a
valid run (the command line's own checks, with their flag names in the messages, come
first in ``training.train``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from baselines.common.checkpoints import (
    CHECKPOINT_DIR,
    TRAINING_ALGORITHMS,
    Checkpoint,
    latest_checkpoint,
)
from baselines.common.errors import UsageError
from baselines.policies.residual import ResidualSpec
from baselines.policies.residual_multiagent import RESIDUAL_BASES
from training.arguments import MAX_SEED, MAX_STEPS
from training.hyperparameters import Hyperparams

__all__ = ["EVAL_SEED_OFFSET", "VEC_ENVS", "RunPlan", "RunResult", "newest_checkpoint"]

#: The evaluation env is seeded ``seed + EVAL_SEED_OFFSET`` (never a training seed).
EVAL_SEED_OFFSET = 10_000
#: ``--vec-env``: SB3's DummyVecEnv (in this process) or SubprocVecEnv (one per env).
VEC_ENVS = ("dummy", "subproc")


@dataclass(frozen=True)
class RunPlan:
    """Everything a run needs, validated (``UsageError`` naming the field otherwise).

    Attributes:
        env_id, algo: the env id (``multi_agent``: a PettingZoo id of the registry) and the
            algorithm (one of ``TRAINING_ALGORITHMS``).
        total_timesteps: the step count to train to [env steps; agent-steps multi-agent].
        seed: training envs are seeded ``seed, seed + 1, ...``, the eval env
            ``seed + EVAL_SEED_OFFSET``.
        out_dir: the run directory.
        env_kwargs, eval_env_kwargs: arguments of the training and of the eval envs.
        hyperparams_file, hyperparams_key, raw_hyperparams: where the hyperparameter entry
            comes from and the entry as read (written to config.yml, reused on resume);
            ``hyperparams``: its resolved form.
        argv: the command line (for command.txt).
        vec_env: one of ``VEC_ENVS``.
        eval_freq, eval_episodes: evaluate every ``eval_freq`` env steps (0: never) on
            ``eval_episodes`` episodes (per agent, multi-agent).
        checkpoint_freq: checkpoint every ``checkpoint_freq`` env steps.
        requested_device: ``--device`` as given; ``device``: the torch device the model is
            put on.
        torch_threads: torch CPU threads.
        progress: show a progress bar (when stdout and stderr are terminals).
        verbose: SB3's verbosity, 0, 1 or 2.
        previous_config: the saved config.yml of the run being resumed, or None.
        checkpoint: the checkpoint to resume from (None: a new run); ``resume_state``: its
            training state (None for a new run or a checkpoint written without one).
        overwrite: clear the previous run in ``out_dir`` before writing.
        tensorboard_log: the directory of the TensorBoard events (``training.logs``), or
            None for none; the CSV progress log is always written.
        progress_interval_s: seconds between progress lines when stdout is not a terminal.
        residual: the reference and scale of a residual agent (``training.residual``), or
            None for a plain one (on a multi-agent env: the passivity law, corrected per agent
            by ``training.multiagent``).
        pretrain_bc: the dataset record of an agent started by behaviour cloning
            (``training.bc.check_pretrain_dataset``; after the cloning, with its ``stats``),
            or None.
    """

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
    argv: tuple[str, ...]
    vec_env: str
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int
    requested_device: str
    device: str
    torch_threads: int
    progress: bool
    verbose: int
    previous_config: dict[str, Any] | None = None
    checkpoint: Checkpoint | None = None
    resume_state: dict[str, Any] | None = None
    overwrite: bool = False
    tensorboard_log: Path | None = None
    progress_interval_s: float = 60.0
    residual: ResidualSpec | None = None
    pretrain_bc: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.algo not in TRAINING_ALGORITHMS:
            raise UsageError(f"algo must be one of {', '.join(TRAINING_ALGORITHMS)}, "
                             f"got {self.algo!r}")
        if self.vec_env not in VEC_ENVS:
            raise UsageError(f"vec_env must be one of {', '.join(VEC_ENVS)}, "
                             f"got {self.vec_env!r}")
        if self.multi_agent and self.vec_env == "subproc":
            raise UsageError("--vec-env subproc is not available for multi-agent envs")
        for name, low, high in (("total_timesteps", 1, MAX_STEPS), ("seed", 0, MAX_SEED),
                                ("eval_freq", 0, MAX_STEPS), ("eval_episodes", 1, None),
                                ("checkpoint_freq", 1, MAX_STEPS), ("torch_threads", 1, None),
                                ("verbose", 0, 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low \
                    or (high is not None and value > high):
                raise UsageError(f"{name} must be an integer in [{low}, {high or 'inf'}], "
                                 f"got {value!r}")
        if not (isinstance(self.progress_interval_s, (int, float))
                and math.isfinite(self.progress_interval_s) and self.progress_interval_s > 0):
            raise UsageError(f"progress_interval_s must be a positive number of seconds, "
                             f"got {self.progress_interval_s!r}")
        if self.residual is not None and (
                not isinstance(self.residual, ResidualSpec)
                or (self.multi_agent and self.residual.base_policy not in RESIDUAL_BASES)):
            raise UsageError(f"residual must be a ResidualSpec (on a multi-agent run, of "
                             f"{', '.join(RESIDUAL_BASES)}), got {self.residual!r}")
        if self.checkpoint is None and self.resume_state is not None:
            raise UsageError("a training state needs the checkpoint it belongs to")
        if self.checkpoint is not None and self.checkpoint.num_timesteps > self.total_timesteps:
            raise UsageError(f"--resume: the checkpoint is at {self.checkpoint.num_timesteps} "
                             f"steps, beyond --timesteps {self.total_timesteps}")

    @property
    def checkpoint_dir(self) -> Path:
        return self.out_dir / CHECKPOINT_DIR


@dataclass(frozen=True)
class RunResult:
    """``start_timesteps``: the step count training started from (the checkpoint's when
    resuming); ``num_timesteps``: the final count."""

    model_path: Path
    start_timesteps: int
    num_timesteps: int


def newest_checkpoint(out_dir: Path, hyperparams: Hyperparams, algo: str) -> Checkpoint | None:
    """The newest complete checkpoint of the run in ``out_dir``: with VecNormalize
    statistics if the entry normalizes, with a replay buffer for off-policy algorithms."""
    return latest_checkpoint(out_dir / CHECKPOINT_DIR,
                             needs_vecnormalize=hyperparams.normalize_kwargs is not None,
                             needs_replay_buffer=algo not in ("ppo", "mappo"))

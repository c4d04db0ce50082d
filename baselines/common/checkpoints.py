"""What a training run's files are called, read by the training script and by the code
that evaluates or resumes its runs, and the names of the algorithms they may hold.

A run directory holds the final ``model.zip`` (with ``vecnormalize.pkl`` beside it when the
observations are normalized) and, under ``checkpoints/``, one checkpoint per N env steps:
``rl_model_N_steps.zip`` (the model, SB3's CheckpointCallback name),
``rl_model_vecnormalize_N_steps.pkl`` (VecNormalize statistics, when normalizing),
``rl_model_replay_buffer_N_steps.pkl`` (off-policy algorithms) and
``rl_model_state_N_steps.pkl`` (the rest of the training state, ``training.resume_state``).
Every file is written to a temporary name beside it (``.<name>.<random>.tmp``,
``baselines.common.jsonio.atomic_path``) and renamed, the model last: a model file on disk
means its companions are complete.

Pure naming: nothing here imports stable-baselines3.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "CHECKPOINT_DIR",
    "CHECKPOINT_PREFIX",
    "MODEL_FILE",
    "SB3_ALGORITHMS",
    "SB3_CONTRIB_ALGORITHMS",
    "TRAINING_ALGORITHMS",
    "VECNORMALIZE_FILE",
    "Checkpoint",
    "checkpoint_steps",
    "checkpoints_in",
    "is_checkpoint_file",
    "latest_checkpoint",
]

#: The algorithms ``python -m training.train --algo`` trains (and a bench training item's
#: ``train:`` names).
TRAINING_ALGORITHMS = ("ppo", "sac", "td3", "mappo")
#: The algorithm classes of stable-baselines3, and of sb3-contrib (used when installed):
#: every one a saved model may hold (``baselines.policies.sb3``).
SB3_ALGORITHMS = ("A2C", "DDPG", "DQN", "PPO", "SAC", "TD3")
SB3_CONTRIB_ALGORITHMS = ("ARS", "CrossQ", "MaskablePPO", "QRDQN", "RecurrentPPO", "TQC",
                          "TRPO")

#: The final model of a run and its VecNormalize statistics.
MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
#: The checkpoint directory of a run, and SB3's CheckpointCallback prefix of its files.
CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_PREFIX = "rl_model"
_COMPANIONS = ("vecnormalize", "replay_buffer", "state")
_MODEL_NAME = re.compile(rf"^{CHECKPOINT_PREFIX}_(\d+)_steps\.zip$")
_ANY_FILE = re.compile(rf"^\.?{CHECKPOINT_PREFIX}_(?:(?:{'|'.join(_COMPANIONS)})_)?\d+"
                       rf"_steps\.(?:zip|pkl)(?:\.[^/]*\.tmp)?$")


@dataclass(frozen=True)
class Checkpoint:
    """The files of one checkpoint; ``num_timesteps`` is the env-step count it was taken at."""

    num_timesteps: int
    model_path: Path
    vecnormalize_path: Path
    replay_buffer_path: Path
    state_path: Path

    @classmethod
    def at(cls, directory: str | Path, num_timesteps: int) -> Checkpoint:
        """The checkpoint at ``num_timesteps`` in ``directory`` (its files may not exist)."""
        directory = Path(directory)
        stem = f"{num_timesteps}_steps"
        return cls(num_timesteps=num_timesteps,
                   model_path=directory / f"{CHECKPOINT_PREFIX}_{stem}.zip",
                   vecnormalize_path=directory / f"{CHECKPOINT_PREFIX}_vecnormalize_{stem}.pkl",
                   replay_buffer_path=directory / f"{CHECKPOINT_PREFIX}_replay_buffer_{stem}.pkl",
                   state_path=directory / f"{CHECKPOINT_PREFIX}_state_{stem}.pkl")


def checkpoint_steps(name: str) -> int | None:
    """N of a checkpoint model file name ``rl_model_N_steps.zip``, else None."""
    match = _MODEL_NAME.match(name)
    return None if match is None else int(match.group(1))


def is_checkpoint_file(name: str) -> bool:
    """Whether ``name`` is one of a checkpoint's files, or a temporary file of one."""
    return _ANY_FILE.match(name) is not None


def checkpoints_in(directory: str | Path) -> list[Checkpoint]:
    """The checkpoints whose model file is in ``directory``, fewest steps first (none if
    there is no such directory); their companion files may be missing."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    steps = (checkpoint_steps(entry.name) for entry in directory.iterdir())
    return [Checkpoint.at(directory, n) for n in sorted(n for n in steps if n is not None)]


def latest_checkpoint(directory: str | Path, *, needs_vecnormalize: bool,
                      needs_replay_buffer: bool) -> Checkpoint | None:
    """The checkpoint with the most steps whose files are all present, or None."""
    complete = [c for c in checkpoints_in(directory)
                if (c.vecnormalize_path.is_file() or not needs_vecnormalize)
                and (c.replay_buffer_path.is_file() or not needs_replay_buffer)]
    return complete[-1] if complete else None

"""The text files a training run writes beside its model: ``config.yml``, ``command.txt`` and
``versions.json``, each written to a temporary file and renamed; what a run directory holds,
and how ``--overwrite`` clears one.

``config.yml`` is written first and marks the directory as a training run of ours:
``clear_run`` deletes only in a directory whose ``config.yml`` has the keys below, and only
the files the training script writes (anything else there is left alone).
"""

from __future__ import annotations

import platform
import re
import shlex
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from baselines.common import provenance
from baselines.common.checkpoints import (
    CHECKPOINT_DIR,
    MODEL_FILE,
    VECNORMALIZE_FILE,
    is_checkpoint_file,
)
from baselines.common.jsonio import atomic_write, write_json

if TYPE_CHECKING:
    from training.plan import RunPlan

__all__ = ["CONFIG_KEYS", "append_command", "atomic_write_text", "clear_run", "finish_run",
           "is_run_config", "read_config", "run_record", "versions", "write_config",
           "write_versions"]

CONFIG_NAME = "config.yml"
COMMAND_NAME = "command.txt"
VERSIONS_NAME = "versions.json"
#: Keys every config.yml of ours has (the marker of a run directory).
CONFIG_KEYS = frozenset({"env", "algo", "seed", "env_kwargs", "total_timesteps", "hyperparams",
                         "hyperparams_key", "hyperparams_file"})
_TOP_NAMES = (CONFIG_NAME, COMMAND_NAME, VERSIONS_NAME, MODEL_FILE, VECNORMALIZE_FILE,
              "best_model.zip", "best_vecnormalize.pkl", "evaluations.npz")
_TOP_FILE = re.compile(rf"^(?:{'|'.join(map(re.escape, _TOP_NAMES))}|evaluations_until_\d+\.npz)$")
_TOP_TEMPORARY = re.compile(rf"^\.(?:{'|'.join(map(re.escape, _TOP_NAMES))}|evaluations)\."
                            rf"[^/]*\.tmp(?:\.npz)?$")
_DISTRIBUTIONS = {"torch": "torch", "stable_baselines3": "stable-baselines3",
                  "gymnasium": "gymnasium", "numpy": "numpy", "pettingzoo": "pettingzoo",
                  "sc_envs": "sc-envs"}


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it to ``path``."""
    atomic_write(path, text)


def versions() -> dict[str, str]:
    """Python, package (``"not installed"`` for a missing one) and platform versions."""
    return {**provenance.versions(_DISTRIBUTIONS, missing="not installed"),
            "platform": platform.platform()}


def write_versions(out_dir: Path) -> None:
    write_json(out_dir / VERSIONS_NAME, versions())


def append_command(out_dir: Path, argv: list[str], *, new_run: bool = False) -> None:
    """Add this invocation's command line to ``command.txt`` (one line per (re)start; a
    new run starts the file afresh)."""
    path = out_dir / COMMAND_NAME
    previous = "" if new_run or not path.is_file() else path.read_text(encoding="utf-8")
    line = shlex.join(["python", "-m", "training.train", *argv])
    atomic_write_text(path, previous + line + "\n")


def read_config(out_dir: Path) -> dict[str, Any] | None:
    """The saved ``config.yml`` of a run, or None if there is none."""
    path = out_dir / CONFIG_NAME
    if not path.is_file():
        return None
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def is_run_config(config: Any) -> bool:
    """Whether ``config`` (a parsed config.yml) is a training run's."""
    return isinstance(config, dict) and CONFIG_KEYS <= config.keys()


def clear_run(out_dir: Path) -> list[Path]:
    """Delete the training run in ``out_dir`` (for ``--overwrite``): only if its config.yml
    marks it as one of ours (ValueError otherwise, nothing deleted), and only the files the
    training script writes, config.yml last. Returns the deleted paths."""
    try:
        config = read_config(out_dir)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        config = None
    if not is_run_config(config):
        raise ValueError(f"{out_dir} has no training config.yml; not deleting anything there")
    checkpoints = out_dir / CHECKPOINT_DIR
    doomed = [p for p in sorted(checkpoints.iterdir()) if p.is_file()
              and is_checkpoint_file(p.name)] if checkpoints.is_dir() else []
    doomed += [p for p in sorted(out_dir.iterdir()) if p.is_file() and p.name != CONFIG_NAME
               and (_TOP_FILE.match(p.name) or _TOP_TEMPORARY.match(p.name))]
    for path in [*doomed, out_dir / CONFIG_NAME]:
        path.unlink()
    if checkpoints.is_dir() and not any(checkpoints.iterdir()):
        checkpoints.rmdir()
    return [*doomed, out_dir / CONFIG_NAME]


def run_record(plan: RunPlan, start_timesteps: int, device: str) -> dict[str, Any]:
    """What one (re)start of the run did: when, from which step and checkpoint, to what
    total, on which torch device (the one the model actually uses), and how it ended
    (``status`` ``running`` until ``finish_run``: a record that stays ``running`` after its
    process is gone is a run that was killed)."""
    checkpoint = plan.checkpoint
    return {
        "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "start_timesteps": int(start_timesteps),
        "target_timesteps": plan.total_timesteps,
        "resumed_from": None if checkpoint is None else str(checkpoint.model_path),
        "device": device,
        "status": "running",
        "versions": versions(),
    }


def finish_run(out_dir: Path, status: str, num_timesteps: int, message: str | None = None
               ) -> None:
    """Record how the latest (re)start ended in config.yml: ``status`` (``done`` or
    ``failed``), the step count reached and, for a failure, the one-line reason."""
    config = read_config(out_dir)
    record = config["runs"][-1]
    record.update(status=status, end_timesteps=int(num_timesteps),
                  ended_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"))
    if message is not None:
        record["message"] = message
    atomic_write_text(out_dir / CONFIG_NAME, yaml.safe_dump(config, sort_keys=False))


def write_config(out_dir: Path, plan: RunPlan, record: dict[str, Any]) -> None:
    """Write ``config.yml``: arguments, the hyperparameter entry as read (reused on resume),
    ``residual`` (a residual agent's reference and scale, or null), ``pretrain_bc`` (the
    dataset a cloned agent started from and the cloning's stats, or null), the entry's resolved
    form (for reading), and the list of (re)starts."""
    hp = plan.hyperparams
    runs = [*(plan.previous_config or {}).get("runs", []), record]
    config = {
        "env": plan.env_id,
        "algo": plan.algo,
        "multi_agent": plan.multi_agent,
        "seed": plan.seed,
        "total_timesteps": plan.total_timesteps,
        "env_kwargs": plan.env_kwargs,
        "eval_env_kwargs": plan.eval_env_kwargs,
        "hyperparams_file": plan.hyperparams_file,
        "hyperparams_key": plan.hyperparams_key,
        "hyperparams": plan.raw_hyperparams,
        "residual": None if plan.residual is None else plan.residual.as_record(),
        "pretrain_bc": plan.pretrain_bc,
        "resolved": _plain({
            "policy": hp.policy,
            "n_envs": hp.n_envs,
            "algo_kwargs": hp.algo_kwargs,
            "normalize": hp.normalize_kwargs,
            "noise": None if hp.noise_type is None else {"type": hp.noise_type,
                                                         "std": hp.noise_std},
            "env_wrapper": [[f"{cls.__module__}.{cls.__qualname__}", kwargs]
                            for cls, kwargs in hp.env_wrappers],
        }),
        "args": {
            "eval_freq": plan.eval_freq,
            "eval_episodes": plan.eval_episodes,
            "checkpoint_freq": plan.checkpoint_freq,
            "vec_env": plan.vec_env,
            "device": plan.requested_device,  # runs[*].device: the one used
            "torch_threads": plan.torch_threads,
        },
        "runs": runs,
    }
    atomic_write_text(out_dir / CONFIG_NAME, yaml.safe_dump(config, sort_keys=False))


def _plain(value: Any) -> Any:
    """YAML-safe form: classes as dotted names, schedules and other objects as ``repr``."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return repr(value)

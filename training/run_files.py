"""The text files a training run writes beside its model: ``config.yml``, ``command.txt`` and
``versions.json``, each written to a temporary file and renamed."""

from __future__ import annotations

import json
import os
import platform
import shlex
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

if TYPE_CHECKING:
    from training.train import RunPlan

__all__ = ["append_command", "atomic_write_text", "read_config", "run_record", "versions",
           "write_config", "write_versions"]

CONFIG_NAME = "config.yml"
COMMAND_NAME = "command.txt"
VERSIONS_NAME = "versions.json"
_DISTRIBUTIONS = {"torch": "torch", "stable_baselines3": "stable-baselines3",
                  "gymnasium": "gymnasium", "numpy": "numpy", "pettingzoo": "pettingzoo",
                  "sc_envs": "sc-envs"}


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it to ``path``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def versions() -> dict[str, str]:
    """Python and package versions (``"not installed"`` for a missing one)."""
    out = {"python": platform.python_version()}
    for key, distribution in _DISTRIBUTIONS.items():
        try:
            out[key] = metadata.version(distribution)
        except metadata.PackageNotFoundError:
            out[key] = "not installed"
    out["platform"] = platform.platform()
    return out


def write_versions(out_dir: Path) -> None:
    atomic_write_text(out_dir / VERSIONS_NAME, json.dumps(versions(), indent=2) + "\n")


def append_command(out_dir: Path, argv: list[str]) -> None:
    """Add this invocation's command line to ``command.txt`` (one line per (re)start)."""
    path = out_dir / COMMAND_NAME
    previous = path.read_text(encoding="utf-8") if path.is_file() else ""
    line = shlex.join(["python", "-m", "training.train", *argv])
    atomic_write_text(path, previous + line + "\n")


def read_config(out_dir: Path) -> dict[str, Any] | None:
    """The saved ``config.yml`` of a run, or None if there is none."""
    path = out_dir / CONFIG_NAME
    if not path.is_file():
        return None
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def run_record(plan: RunPlan, start_timesteps: int) -> dict[str, Any]:
    """What one (re)start of the run did: when, from which step and checkpoint, to what total."""
    checkpoint = plan.checkpoint
    return {
        "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "start_timesteps": int(start_timesteps),
        "target_timesteps": plan.total_timesteps,
        "resumed_from": None if checkpoint is None else str(checkpoint.model_path),
        "versions": versions(),
    }


def write_config(out_dir: Path, plan: RunPlan, record: dict[str, Any]) -> None:
    """Write ``config.yml``: arguments, the hyperparameter entry as read (reused on resume),
    its resolved form (for reading), and the list of (re)starts."""
    args = plan.args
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
            "eval_freq": args.eval_freq,
            "eval_episodes": args.eval_episodes,
            "checkpoint_freq": args.checkpoint_freq,
            "vec_env": args.vec_env,
            "device": args.device,
            "torch_threads": args.torch_threads,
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

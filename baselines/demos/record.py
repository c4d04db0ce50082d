"""``sc-baselines demos``: reference rollouts recorded as a Minari dataset.

    sc-baselines demos --env ID --policy NAME --episodes N --seed S --out DATASET_ID
                       [--data-path DIR] [--env-kwargs JSON] [--policy-kwargs JSON] [--force]

Episode i is run as ``sc-baselines evaluate`` runs it: ``env.reset(seed=S + i)``, a fresh
policy of the registry (``baselines.policies.make_policy``) reset with ``(env, S + i)``,
then ``predict(observation, deterministic=True)`` until the episode ends. Each step's
observation, the action the policy returned (what the env was given), the reward and the
termination/truncation flags go into Minari's own ``EpisodeBuffer``, one per episode with
its seed, and ``minari.create_dataset_from_buffers`` writes the dataset (its HDF5 layout and
metadata are Minari's). Minari's ``DataCollector`` wrapper does the same buffering, but
builds the buffers with ``jax.tree_util`` (``minari[create]``, a JAX install for a list
append); building them here keeps the ``offline`` extra at ``minari[hdf5]``.

The dataset's Minari metadata hold the env spec (``dataset.recover_environment()`` makes the
env again, with its keyword arguments), its spaces, ``algorithm_name`` (the policy name), and
``sc_envs``: ``{"env", "env_kwargs", "policy": {"name", "kwargs", "package", "version",
"git_revision"}, "seed", "seeds", "episodes": [{"seed", "return", "length", "success",
"termination"}], "versions", "command"}`` (``baselines.common.provenance``).

Nothing is half-written: the dataset is made in a hidden staging directory inside the
datasets root (``.sc-envs-demos-<random>``, which Minari's listings skip), moved to its place
by one rename when every episode has run (``--force`` moves an existing dataset of the id
aside first and deletes it after), and the staging directory is deleted whatever happens.

A policy that raises, returns a non-finite action, or flies its fallback because its plan
failed (``baselines.policies.planning_failure``: the data would not be that policy's) stops
the recording with ``DemosFailed`` (exit 1) naming the seed, and nothing is written. Every
check of the request comes first (``check_demos_request``, ``UsageError``, exit 2).
"""

from __future__ import annotations

import contextlib
import math
import os
import secrets
import shutil
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import sc_envs
from baselines.common.errors import ComputationFailed, UsageError, one_line
from baselines.common.preflight import check_memory, check_output_dir
from baselines.common.provenance import git_revision, versions
from baselines.demos.datasets import (
    check_dataset_id,
    datasets_root,
    minari_root,
    require_minari,
)
from baselines.evaluation.evaluate import MAX_SEED, is_multi_agent, make_env
from baselines.policies import make_policy, planning_failure, resolve_env_id

__all__ = ["STAGING_PREFIX", "DemosFailed", "DemosRequest", "DemosResult",
           "check_demos_request", "record_demonstrations"]

#: Name prefix of the staging directories inside the datasets root.
STAGING_PREFIX = ".sc-envs-demos-"
#: Memory per recorded step while the episodes are buffered: an observation and an action
#: array (~100 B of numpy overhead each, plus data), a reward and two flags, with margin
#: [bytes].
STEP_BYTES = 600


class DemosFailed(ComputationFailed):
    """A rollout failed (the policy raised, gave a non-finite action, or its plan failed)."""


@dataclass(frozen=True)
class DemosRequest:
    """A checked request: canonical env id, root, the dataset's final directory."""

    env_id: str
    policy: str
    episodes: int
    seed: int
    dataset_id: str
    root: Path
    target: Path
    overwrite: bool
    env_kwargs: dict
    policy_kwargs: dict


@dataclass(frozen=True)
class DemosResult:
    """What was written: the dataset id and directory, its episodes (one dict each: seed,
    return, length, success, termination), step count, size on disk [bytes], wall time [s]."""

    dataset_id: str
    path: Path
    env_id: str
    policy: str
    episodes: list
    total_steps: int
    size_bytes: int
    wall_s: float

    def summary(self) -> dict:
        """The ``--json`` record."""
        n = len(self.episodes)
        returns = [e["return"] for e in self.episodes]
        return {"status": "ok", "dataset_id": self.dataset_id, "path": str(self.path),
                "env": self.env_id, "policy": self.policy, "episodes": n,
                "seeds": [e["seed"] for e in self.episodes], "total_steps": self.total_steps,
                "success_rate": sum(e["success"] for e in self.episodes) / n,
                "return_mean": float(np.mean(returns)), "size_bytes": self.size_bytes,
                "wall_s": self.wall_s}


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def check_demos_request(env_id: str, policy_name: str, episodes: int, seed: int,
                        dataset_id: str, *, data_path=None, overwrite: bool = False,
                        env_kwargs: dict | None = None, policy_kwargs: dict | None = None
                        ) -> DemosRequest:
    """Every check before the first episode (``UsageError``, one line): minari installed, a
    single-agent env of the registry, a policy of it (built once), env keyword arguments
    (the env built and reset with the first seed), episodes >= 1, the seed range, a valid
    dataset id, a usable datasets root, no dataset of that id there unless ``overwrite``,
    and the memory the buffered episodes take."""
    require_minari()
    env_id = resolve_env_id(env_id)
    if is_multi_agent(env_id):
        raise UsageError(f"--env {env_id}: demonstrations are recorded for single-agent envs "
                         "only (a Minari dataset holds one agent's steps)")
    if not _is_int(episodes) or episodes < 1:
        raise UsageError(f"--episodes must be an integer >= 1, got {episodes!r}")
    if not _is_int(seed) or not 0 <= seed <= MAX_SEED - episodes + 1:
        raise UsageError(f"--seed must be an integer in [0, 2**63 - 1] with seed + episodes "
                         f"- 1 <= 2**63 - 1, got {seed!r}")
    check_dataset_id(dataset_id)
    root = check_output_dir(datasets_root(data_path), "--data-path")
    target = root / dataset_id
    if target.exists() and not overwrite:
        raise UsageError(f"--out: dataset {dataset_id!r} exists in {str(root)!r}; pass --force "
                         "to replace it")
    if target.exists() and not (target / "data").is_dir():
        raise UsageError(f"--out: {str(target)!r} is not a Minari dataset (no data/); it is "
                         "left alone, choose another id")
    for name, value in (("--env-kwargs", env_kwargs), ("--policy-kwargs", policy_kwargs)):
        if not isinstance(value or {}, dict):
            raise UsageError(f"{name}: expected a mapping, got {type(value).__name__}")
    policy = make_policy(policy_name, env_id, **(policy_kwargs or {}))
    env = make_env(env_id, env_kwargs)
    try:
        env.reset(seed=int(seed))
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--env-kwargs for {env_id}: {one_line(exc)}") from None
    finally:
        env.close()
    steps = getattr(env.spec, "max_episode_steps", None)
    try:  # a trained model (sb3:PATH) of another env
        getattr(policy, "check_spaces", lambda *_: None)(env.observation_space,
                                                         env.action_space)
    except ValueError as exc:
        raise UsageError(f"--policy {policy_name}: {one_line(exc)}") from None
    check_memory(episodes * (steps or 1000) * STEP_BYTES, f"--episodes {episodes}")
    return DemosRequest(env_id, policy_name, int(episodes), int(seed), dataset_id, root,
                        target, bool(overwrite), dict(env_kwargs or {}),
                        dict(policy_kwargs or {}))


def _rollout(request: DemosRequest, env, seed: int):
    """One episode as a Minari ``EpisodeBuffer`` and its row; ``DemosFailed`` if the policy
    fails."""
    from minari.data_collector.episode_buffer import EpisodeBuffer

    where = f"{request.policy} on {request.env_id}, seed {seed}"
    observations, actions, rewards, terminations, truncations = [], [], [], [], []
    info: dict = {}
    try:
        observation, _ = env.reset(seed=seed)
        observations.append(observation)
        policy = make_policy(request.policy, request.env_id, **request.policy_kwargs)
        policy.reset(env, seed=seed)
        failed = planning_failure(policy)
        if failed is not None:
            message = getattr(policy, "episode_info", {}).get("planning_message", "")
            raise DemosFailed(f"{where}: the plan failed ({failed}: {one_line(message)}); "
                              "its fallback's actions are not demonstrations of it")
        while True:
            action = np.asarray(policy.predict(observation, deterministic=True)[0])
            if action.dtype.kind == "f" and not np.all(np.isfinite(action)):
                raise DemosFailed(f"{where}: non-finite action at step {len(actions)}")
            observation, reward, terminated, truncated, info = env.step(action)
            observations.append(observation)
            actions.append(action.astype(env.action_space.dtype, copy=False))
            rewards.append(float(reward))
            terminations.append(bool(terminated))
            truncations.append(bool(truncated))
            if terminated or truncated:
                break
    except DemosFailed:
        raise
    except Exception as exc:
        raise DemosFailed(f"{where}: step {len(actions)}: {type(exc).__name__}: "
                          f"{one_line(exc)}") from exc
    row = {"seed": seed, "return": math.fsum(rewards), "length": len(actions),
           "success": bool(info.get("is_success", False)),
           "termination": "terminated" if terminations[-1] else "truncated"}
    buffer = EpisodeBuffer(id=seed - request.seed, seed=seed, observations=observations,
                           actions=actions, rewards=rewards, terminations=terminations,
                           truncations=truncations, infos={})
    return buffer, row


def _metadata(request: DemosRequest, rows: list, argv) -> dict:
    from sc_envs import __version__

    return {"env": request.env_id, "env_kwargs": request.env_kwargs,
            "policy": {"name": request.policy, "kwargs": request.policy_kwargs,
                       "package": "sc-envs", "version": __version__,
                       "git_revision": git_revision()},
            "seed": request.seed, "seeds": [r["seed"] for r in rows], "episodes": rows,
            "versions": versions(), "command": list(argv) if argv is not None else None}


def _write(request: DemosRequest, staging: Path, env, buffers: list, rows: list, argv):
    """Create the dataset in ``staging`` with Minari's API, then move it to its place."""
    minari = require_minari()
    description = (f"{len(rows)} episodes of the reference policy {request.policy!r} on "
                   f"{request.env_id} (sc-envs), seeds {rows[0]['seed']}..{rows[-1]['seed']}")
    with minari_root(staging), warnings.catch_warnings():
        # Minari warns for every metadata field left unset (author, permalink, ...).
        warnings.simplefilter("ignore", UserWarning)
        dataset = minari.create_dataset_from_buffers(
            request.dataset_id, buffers, env=env, algorithm_name=request.policy,
            author="sc-envs", description=description,
            requirements=[f"sc-envs=={sc_envs.__version__}"])
        dataset.storage.update_metadata({"sc_envs": _metadata(request, rows, argv)})
    namespace = check_dataset_id(request.dataset_id)[0]
    from minari.namespace import create_namespace, list_local_namespaces

    with minari_root(request.root):
        if namespace is not None and namespace not in list_local_namespaces():
            create_namespace(namespace)
    if request.target.exists():  # --force (checked before the work): deleted with staging
        os.replace(request.target, staging / "replaced")
    request.target.parent.mkdir(parents=True, exist_ok=True)
    os.replace(staging / request.dataset_id, request.target)


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def record_demonstrations(env_id: str, policy_name: str, episodes: int, seed: int,
                          dataset_id: str, *, data_path=None, overwrite: bool = False,
                          env_kwargs: dict | None = None, policy_kwargs: dict | None = None,
                          progress: bool | None = None, argv=None) -> DemosResult:
    """Record ``episodes`` episodes (seeds ``seed`` ... ``seed + episodes - 1``) of the
    policy as the Minari dataset ``dataset_id`` under the datasets root (``data_path``, else
    Minari's: ``MINARI_DATASETS_PATH`` or ``~/.minari/datasets``); see the module docstring.

    ``progress``: show a bar over the episodes on stderr (default: when stderr is a
    terminal). ``argv``: the command line, kept in the metadata.

    Raises:
        UsageError: a bad request (``check_demos_request``), before any episode runs.
        DemosFailed: a failed rollout; nothing is written.
    """
    request = check_demos_request(env_id, policy_name, episodes, seed, dataset_id,
                                  data_path=data_path, overwrite=overwrite,
                                  env_kwargs=env_kwargs, policy_kwargs=policy_kwargs)
    from tqdm import tqdm

    start = time.perf_counter()
    new_root = not request.root.exists()
    request.root.mkdir(parents=True, exist_ok=True)
    staging = request.root / f"{STAGING_PREFIX}{secrets.token_hex(6)}"
    staging.mkdir()
    env = make_env(request.env_id, request.env_kwargs)
    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=request.episodes, desc=f"{policy_name} on {request.env_id}", unit="ep",
               disable=not show, leave=False)
    buffers, rows = [], []
    try:
        for i in range(request.episodes):
            buffer, row = _rollout(request, env, request.seed + i)
            buffers.append(buffer)
            rows.append(row)
            bar.update()
        bar.close()
        _write(request, staging, env, buffers, rows, argv)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if new_root:  # a root made for this dataset goes with it
            with contextlib.suppress(OSError):
                request.root.rmdir()
        raise
    finally:
        bar.close()
        env.close()
        shutil.rmtree(staging, ignore_errors=True)
    return DemosResult(request.dataset_id, request.target, request.env_id, policy_name, rows,
                       sum(r["length"] for r in rows), _size(request.target),
                       time.perf_counter() - start)

"""``sc-baselines evaluate``: run a policy on an env over seeded episodes and write the results.

    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR
                          [--jobs J] [--env-kwargs JSON] [--policy-kwargs JSON]

Episode i uses seed S + i for ``env.reset(seed=...)`` and the policy's ``reset``; each
episode gets a fresh env and a fresh policy, so an episode's row depends only on its seed and
``--jobs J`` (a process pool) changes nothing but the timing columns. DIR receives, each
written to a temporary name and then renamed:

- ``config.json``: resolved arguments, seeds, package versions, git revision (or null);
- ``episodes.csv``: one row per episode (``FIXED_COLUMNS``, then the env's final-step
  ``info`` scalars, nested keys joined by ".", a key clashing with a fixed column prefixed
  ``env_``, then the policy's planning record);
- ``trajectory.csv``: the per-step scalar ``info`` of the first episode (plots), every
  step, or every k-th (and the last) when the episode limit exceeds 2000 steps;
- ``summary.json`` (last, so its presence marks a complete evaluation): mean, std (ddof=1;
  0 for one episode), min, max and count of every numeric column over the episodes with
  finite values, the success rate and the number of errored episodes.

An episode whose policy or env raises is recorded with termination "error" and its message;
the evaluation goes on. For the multi-agent ``areostationary_phasing_v0`` each agent gets its
own policy instance acting on its own observation; the return is the team's (sum over
agents), success requires every agent's ``is_success``, a final-info scalar that differs
between agents is reported as its mean (``key``) and maximum (``key_max``), and a numeric
array entry as its largest magnitude over agents and components (``key_absmax``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from importlib import metadata
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from baselines.policies import (
    MULTI_AGENT_ENV_IDS,
    make_policy,
    policy_episode_info,
    resolve_env_id,
)

__all__ = [
    "FIXED_COLUMNS",
    "TIMING_COLUMNS",
    "AgentView",
    "add_evaluate_arguments",
    "evaluate",
    "make_env",
    "parse_json_object",
    "run_episode",
    "run_evaluate_command",
    "write_atomic",
]

FIXED_COLUMNS = ("env", "policy", "seed", "return", "length", "success", "termination",
                 "error", "policy_reset_s", "policy_predict_s_per_step",
                 "policy_compute_s_per_step", "episode_wall_s")
#: Columns that measure wall time (they differ between runs; everything else must not).
TIMING_COLUMNS = ("policy_reset_s", "policy_predict_s_per_step", "policy_compute_s_per_step",
                  "episode_wall_s", "planning_s")
_TRAJECTORY_MAX_ROWS = 2000
_VERSIONED = ("sc-envs", "numpy", "scipy", "gymnasium", "pettingzoo", "cvxpy", "qoco",
              "clarabel", "stable-baselines3", "torch")


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same directory + rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as stream:
            stream.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def parse_json_object(text: str | None, flag: str) -> dict:
    """A JSON object from a flag value ('' or None: {}); ValueError naming the flag."""
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{flag}: invalid JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(value, dict):
        raise ValueError(f"{flag}: expected a JSON object, got {type(value).__name__}")
    return value


def make_env(env_id: str, env_kwargs: dict | None = None):
    """The env for a canonical id: ``gym.make`` (Gymnasium) or ``parallel_env`` (PettingZoo).

    Raises:
        ValueError: an id not registered (yet) or bad env keyword arguments (one line).
    """
    env_kwargs = env_kwargs or {}
    if env_id in MULTI_AGENT_ENV_IDS:
        from sc_envs import areostationary_phasing_v0

        make = areostationary_phasing_v0.parallel_env
    else:
        import gymnasium as gym

        import sc_envs  # noqa: F401  (registers the ids)

        if env_id not in gym.registry:
            raise ValueError(f"env {env_id} is not registered by this sc_envs version")

        def make(**kwargs):
            return gym.make(env_id, **kwargs)
    try:
        return make(**env_kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--env-kwargs for {env_id}: {' '.join(str(exc).split())}") from None


class AgentView:
    """One agent's view of a PettingZoo env for a per-agent policy's ``reset``:
    ``action_space``, ``observation_space`` and ``unwrapped`` (the env itself)."""

    def __init__(self, env: Any, agent: str) -> None:
        self.agent = agent
        self.unwrapped = env.unwrapped
        self.action_space = env.action_space(agent)
        self.observation_space = env.observation_space(agent)


def _scalar(value: Any):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str) or value is None:
        return value
    if isinstance(value, np.ndarray) and value.size == 1:
        return _scalar(value.reshape(()).item())
    return _SKIP


_SKIP = object()


def flatten_info(info: dict, prefix: str = "") -> dict:
    """Scalar entries of an info dict; nested dicts flattened with "."; arrays dropped."""
    out = {}
    for key, value in info.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_info(value, f"{name}."))
            continue
        value = _scalar(value)
        if value is not _SKIP:
            out[name] = value
    return out


def _merge_agent_infos(infos: dict) -> dict:
    flats = [flatten_info(i) for i in infos.values()]
    merged: dict = {}
    for key in sorted(set().union(*flats)) if flats else ():
        values = [f[key] for f in flats if key in f]
        if all(v == values[0] for v in values):
            merged[key] = values[0]
        elif all(isinstance(v, (int, float)) for v in values):
            merged[key] = float(np.mean(values))
            merged[f"{key}_max"] = float(np.max(values))
    arrays: dict = {}
    for info in infos.values():
        for key, value in info.items():
            if isinstance(value, np.ndarray) and value.size > 1 and value.dtype.kind in "fi":
                arrays.setdefault(key, []).append(np.abs(value).max())
    for key, peaks in arrays.items():
        merged[f"{key}_absmax"] = float(max(peaks))
    merged["is_success"] = all(bool(i.get("is_success", False)) for i in infos.values())
    return merged


def _agent_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def run_episode(env_id: str, policy_name: str, seed: int, env_kwargs: dict | None = None,
                policy_kwargs: dict | None = None, record_trajectory: bool = False):
    """One episode; returns (row dict, trajectory rows or None). Never raises for a
    failure inside the episode: it becomes termination "error"."""
    env = make_env(env_id, env_kwargs)
    multi = env_id in MULTI_AGENT_ENV_IDS
    row = {"env": env_id, "policy": policy_name, "seed": seed, "return": 0.0, "length": 0,
           "success": False, "termination": "error", "error": ""}
    trajectory = [] if record_trajectory else None
    spec = getattr(env, "spec", None)
    max_steps = getattr(env, "max_cycles", None) or getattr(spec, "max_episode_steps", None)
    stride = math.ceil(max_steps / _TRAJECTORY_MAX_ROWS) if max_steps else 1
    reset_s = predict_s = 0.0
    final_info: dict = {}
    policies: dict = {}
    start = time.perf_counter()
    try:
        if multi:
            observations, _ = env.reset(seed=seed)
            tic = time.perf_counter()
            for i, agent in enumerate(env.possible_agents):
                policies[agent] = make_policy(policy_name, env_id, **(policy_kwargs or {}))
                policies[agent].reset(AgentView(env, agent), seed=_agent_seed(seed, i))
            reset_s = time.perf_counter() - tic
        else:
            observation, _ = env.reset(seed=seed)
            policy = make_policy(policy_name, env_id, **(policy_kwargs or {}))
            policies["agent"] = policy
            tic = time.perf_counter()
            policy.reset(env, seed=seed)
            reset_s = time.perf_counter() - tic
        while True:
            tic = time.perf_counter()
            if multi:
                actions = {a: policies[a].predict(observations[a], deterministic=True)[0]
                           for a in env.agents}
            else:
                action = policy.predict(observation, deterministic=True)[0]
            predict_s += time.perf_counter() - tic
            if multi:
                observations, rewards, terms, truncs, infos = env.step(actions)
                reward = float(sum(rewards.values()))
                terminated, truncated = all(terms.values()), all(truncs.values())
                done = not env.agents
            else:
                observation, reward, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            row["return"] += float(reward)
            row["length"] += 1
            record = trajectory is not None and (row["length"] % stride == 0 or done)
            if record or done:  # flattening costs: only when needed
                step_info = _merge_agent_infos(infos) if multi else flatten_info(info)
            if record:
                trajectory.append({"step": row["length"], "reward": float(reward), **step_info})
            if done:
                final_info = step_info
                row["termination"] = "terminated" if terminated and not truncated \
                    else "truncated"
                break
    except Exception as exc:  # recorded, the evaluation goes on
        row["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    finally:
        env.close()
    steps = max(row["length"], 1)
    row.update(success=bool(final_info.get("is_success", False)), policy_reset_s=reset_s,
               policy_predict_s_per_step=predict_s / steps,
               policy_compute_s_per_step=(reset_s + predict_s) / steps,
               episode_wall_s=time.perf_counter() - start)
    for key, value in final_info.items():
        row[f"env_{key}" if key in FIXED_COLUMNS else key] = value
    planning = policy_episode_info(next(iter(policies.values()))) if policies else {}
    for key, value in planning.items():
        row[key] = _scalar(value) if _scalar(value) is not _SKIP else str(value)
    return row, trajectory


def _episode_task(args: tuple):
    return run_episode(*args)


def _csv_text(rows: list[dict], leading: tuple[str, ...] = FIXED_COLUMNS) -> str:
    columns = list(leading)
    for row in rows:
        columns += [k for k in row if k not in columns]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k, "")) for k in columns})
    return buffer.getvalue()


def _subsample(rows: list[dict]) -> list[dict]:
    stride = max(1, math.ceil(len(rows) / _TRAJECTORY_MAX_ROWS))
    picked = rows[::stride]
    if rows and picked[-1] is not rows[-1]:
        picked.append(rows[-1])
    return picked


def summarize(rows: list[dict]) -> dict:
    """Statistics of every numeric column (bools count as 0/1) over finite values."""
    metrics = {}
    columns = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    for column in columns:
        values = [row[column] for row in rows if column in row]
        if not values or not all(isinstance(v, (int, float, bool)) for v in values):
            continue
        arr = np.array([float(v) for v in values])
        arr = arr[np.isfinite(arr)]
        if column == "seed" or arr.size == 0:
            continue
        metrics[column] = {"mean": float(arr.mean()),
                           "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0,
                           "min": float(arr.min()), "max": float(arr.max()),
                           "count": int(arr.size)}
    n = len(rows)
    return {"episodes": n,
            "success_rate": float(np.mean([bool(r["success"]) for r in rows])) if n else 0.0,
            "n_errors": sum(r["termination"] == "error" for r in rows), "metrics": metrics}


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_revision() -> str | None:
    """``git rev-parse HEAD`` of the source tree, or None (no git, not a checkout)."""
    try:
        done = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                              capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


@dataclass
class EvaluationResult:
    """What ``evaluate`` wrote: the rows, the summary and the output directory."""

    rows: list[dict]
    summary: dict
    out_dir: Path


def evaluate(env_id: str, policy_name: str, episodes: int, seed: int, out_dir, *,
             jobs: int = 1, env_kwargs: dict | None = None, policy_kwargs: dict | None = None,
             progress: bool | None = None, extra_config: dict | None = None
             ) -> EvaluationResult:
    """Run and record ``episodes`` episodes (seeds ``seed`` ... ``seed + episodes - 1``).

    Raises:
        ValueError: unknown env or policy, policy not applicable, bad kwargs, episodes < 1,
            jobs < 1 (one line each).
    """
    env_id = resolve_env_id(env_id)
    if int(episodes) != episodes or episodes < 1:
        raise ValueError(f"--episodes must be an integer >= 1, got {episodes!r}")
    if int(jobs) != jobs or jobs < 1:
        raise ValueError(f"--jobs must be an integer >= 1, got {jobs!r}")
    env_kwargs, policy_kwargs = dict(env_kwargs or {}), dict(policy_kwargs or {})
    make_policy(policy_name, env_id, **policy_kwargs)  # validate name and kwargs up front
    make_env(env_id, env_kwargs).close()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").unlink(missing_ok=True)  # incomplete until rewritten
    seeds = [int(seed) + i for i in range(int(episodes))]
    config = {"command": "evaluate", "env": env_id, "policy": policy_name,
              "episodes": int(episodes), "seed": int(seed), "seeds": seeds, "jobs": int(jobs),
              "env_kwargs": env_kwargs, "policy_kwargs": policy_kwargs,
              "versions": _versions(), "git_revision": git_revision(),
              "platform": platform.platform(), "cpu_count": os.cpu_count(),
              "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              **(extra_config or {})}
    write_atomic(out_dir / "config.json", json.dumps(config, indent=2) + "\n")
    tasks = [(env_id, policy_name, s, env_kwargs, policy_kwargs, i == 0)
             for i, s in enumerate(seeds)]
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=len(tasks), desc=f"{policy_name} on {env_id}", unit="ep",
               disable=not show, leave=False)
    results = []
    try:
        if jobs == 1:
            for task in tasks:
                results.append(_episode_task(task))
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)),
                                     mp_context=get_context("spawn")) as pool:
                for result in pool.map(_episode_task, tasks):
                    results.append(result)
                    bar.update()
    finally:
        bar.close()
    rows = [row for row, _ in results]
    trajectory = results[0][1] or []
    write_atomic(out_dir / "episodes.csv", _csv_text(rows))
    trajectory_text = _csv_text(_subsample(trajectory), ("step",)) if trajectory else "step\n"
    write_atomic(out_dir / "trajectory.csv", trajectory_text)
    summary = {"env": env_id, "policy": policy_name, **summarize(rows)}
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    return EvaluationResult(rows, summary, out_dir)


# ----------------------------------------------------------------------------- CLI
def add_evaluate_arguments(parser) -> None:
    """Flags of ``sc-baselines evaluate`` (validated in ``run_evaluate_command``)."""
    parser.add_argument("--env", required=True, metavar="ID",
                        help="environment id, e.g. sc_envs/Slew-v0 or areostationary_phasing_v0")
    parser.add_argument("--policy", required=True, metavar="NAME",
                        help="policy name (scp-openloop, scp-lqr, eigenaxis-pd, ..., sb3:PATH)")
    parser.add_argument("--episodes", type=int, default=10, metavar="N",
                        help="number of episodes (default 10)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="first seed; episodes use S..S+N-1 (default 0)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--jobs", type=int, default=1, metavar="J",
                        help="worker processes (default 1)")
    parser.add_argument("--env-kwargs", default="", metavar="JSON",
                        help="JSON object of env keyword arguments")
    parser.add_argument("--policy-kwargs", default="", metavar="JSON",
                        help="JSON object of policy keyword arguments")


def run_evaluate_command(args) -> int:
    """Run ``evaluate`` from parsed flags; prints a one-line summary. User errors raise
    ``ValueError``. Exit code 0 if no episode errored, else 1."""
    result = evaluate(args.env, args.policy, args.episodes, args.seed, args.out,
                      jobs=args.jobs,
                      env_kwargs=parse_json_object(args.env_kwargs, "--env-kwargs"),
                      policy_kwargs=parse_json_object(args.policy_kwargs, "--policy-kwargs"))
    s = result.summary
    ret = s["metrics"].get("return", {})
    print(f"{s['policy']} on {s['env']}: {s['episodes']} episodes, success rate "
          f"{s['success_rate']:.2f}, return {ret.get('mean', float('nan')):.4g} "
          f"± {ret.get('std', float('nan')):.2g}, errors {s['n_errors']} -> {result.out_dir}")
    return 0 if s["n_errors"] == 0 else 1

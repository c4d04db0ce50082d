"""``sc-baselines evaluate``: run a policy on an env over seeded episodes and write the results.

    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR
                          [--jobs J] [--env-kwargs JSON] [--policy-kwargs JSON] [--strict]
                          [--force | --resume] [--backend local|ray] [--address ADDR]

Episode i uses seed S + i for ``env.reset(seed=...)`` and the policy's ``reset``; each
episode gets a fresh env and a fresh policy, so an episode's row depends only on its seed and
``--jobs J`` (a process pool) or ``--backend ray`` (one Ray task per episode,
``baselines.common.backend``) change nothing but the timing columns. DIR receives, each
written to a temporary name and then renamed:

- ``config.json``: resolved arguments, seeds, package versions, git revision (or null), and
  ``backend`` (``{"name", "address", "nodes", "cpus"}``: where the episodes ran);
- ``episodes.csv``: one row per episode (``FIXED_COLUMNS``, then the env's final-step
  ``info`` scalars, nested keys joined by ".", a key clashing with a fixed column prefixed
  ``env_``, then the policy's planning record and, for a planning policy, ``plan_failed``);
- ``trajectory.csv``: the per-step scalar ``info`` of the first episode (plots), every
  step, or every k-th (and the last) when the episode limit exceeds 2000 steps;
- ``summary.json`` (last, so its presence marks a complete evaluation; strict JSON): see
  ``baselines.evaluation.records.summarize``, with the number of failed plans.

Everything is checked before the first episode runs (``check_request``): the env and policy
names (the error lists the valid ones), the env and policy keyword arguments (the env is
built and reset with the first seed, the policy built), the seed range, the output directory
(not a file, not under a file, and not holding another evaluation unless ``overwrite``), and
the memory the rows and worker processes will take. These are ``UsageError``s.

An episode whose policy or env raises is recorded with termination "error" and its message;
the evaluation goes on. A plan that failed (the policy flies its fallback) is recorded in
``plan_failed`` and counted in the summary. For the multi-agent ``areostationary_phasing_v0``
each agent gets its own policy instance acting on its own observation; the return is the
team's (sum over agents), success requires every agent's ``is_success``, a final-info scalar
that differs between agents is reported as its mean (``key``) and maximum (``key_max``), and
a numeric array entry as its largest magnitude over agents and components (``key_absmax``).
The command line (exit codes, ``--strict``) is in ``baselines.cli.evaluate``.

``resume``: each episode done is journalled (``records.EpisodeJournal``) before the next is
taken, so a killed evaluation continues from the episodes on disk, with the files of an
uninterrupted run (up to the timing columns). ``config.json`` must hold the same settings
(``records.RESUME_KEYS`` and the extra ones), else ``UsageError``; ``jobs`` and the backend
may differ, each resume listed in ``config.json`` (``resumed``). A complete evaluation is
returned as it is (its rows as text cells), an empty directory evaluated from the start.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import numbers
import os
import platform
import sys
import time
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

import sc_envs
from baselines.common.backend import BackendChoice, local_info, open_backend
from baselines.common.errors import UsageError, one_line
from baselines.common.jsonio import atomic_write, loads, write_json
from baselines.common.preflight import check_memory, check_output_dir
from baselines.common.provenance import git_revision, versions
from baselines.evaluation.records import (
    FIXED_COLUMNS,
    JOURNAL_FILE,
    SKIP,
    TIMING_COLUMNS,
    TRAJECTORY_MAX_ROWS,
    EpisodeJournal,
    csv_text,
    flatten_info,
    merge_agent_infos,
    read_rows,
    resume_state,
    scalar,
    subsample,
    summarize,
)
from baselines.policies import (
    make_policy,
    planning_failure,
    policy_episode_info,
    resolve_env_id,
)
from sc_envs.registry import unknown_env_message

__all__ = [
    "EVALUATION_FILES",
    "FIXED_COLUMNS",
    "MAX_SEED",
    "TIMING_COLUMNS",
    "AgentView",
    "EvaluationResult",
    "check_evaluation_dir",
    "check_request",
    "evaluate",
    "is_multi_agent",
    "make_env",
    "run_episode",
]

#: Largest episode seed: seeds are stored as 64-bit integers by the CSV readers downstream.
MAX_SEED = 2**63 - 1
#: Files of an evaluation directory (``summary.json`` last).
EVALUATION_FILES = ("config.json", "episodes.csv", "trajectory.csv", "summary.json")
#: Memory per episode kept until the end: its row (~7 kB measured for Slew-v0 with a
#: planning policy, 26 columns), its task and its CSV line, with margin [bytes].
EPISODE_BYTES = 8e3
#: Memory of one worker process (spawned: it imports numpy, cvxpy, the envs; ~110 MB
#: measured, ~290 MB with torch for an sb3 policy), with margin for a planner's solve [bytes].
WORKER_BYTES = 4e8


def is_multi_agent(env_id: str) -> bool:
    """Whether the registered ``env_id`` is a PettingZoo (multi-agent) env."""
    return sc_envs.ENVS[env_id].multi_agent


def make_env(env_id: str, env_kwargs: dict | None = None):
    """The env of a registered id, made by ``sc_envs.make`` (``gym.make`` for a Gymnasium
    id, the ``parallel_env`` factory for a PettingZoo one).

    Raises:
        UsageError: an id not registered or bad env keyword arguments (one line).
    """
    env_kwargs = {} if env_kwargs is None else env_kwargs
    if not isinstance(env_kwargs, dict):
        raise UsageError(f"--env-kwargs for {env_id}: expected a mapping, got "
                         f"{type(env_kwargs).__name__}")
    unknown = unknown_env_message(env_id)
    if unknown is not None:
        raise UsageError(unknown)
    try:
        return sc_envs.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--env-kwargs for {env_id}: {one_line(exc)}") from None


class AgentView:
    """One agent's view of a PettingZoo env for a per-agent policy's ``reset``:
    ``action_space``, ``observation_space`` and ``unwrapped`` (the env itself)."""

    def __init__(self, env: Any, agent: str) -> None:
        self.agent = agent
        self.unwrapped = env.unwrapped
        self.action_space = env.action_space(agent)
        self.observation_space = env.observation_space(agent)


def _agent_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def _planning_columns(policies: dict) -> dict:
    """The first agent's planning record, and ``plan_failed`` (any agent's plan failed)."""
    if not policies:
        return {}
    out = {}
    for key, raw in policy_episode_info(next(iter(policies.values()))).items():
        value = scalar(raw)
        out[key] = one_line(raw) if value is SKIP or isinstance(value, str) else value
    failures = [planning_failure(p) for p in policies.values()]
    if "planning_status" in out or any(f is not None for f in failures):
        out["plan_failed"] = any(f is not None for f in failures)
    return out


def run_episode(env_id: str, policy_name: str, seed: int, env_kwargs: dict | None = None,
                policy_kwargs: dict | None = None, record_trajectory: bool = False):
    """One episode; returns (row dict, trajectory rows or None). Never raises for a
    failure inside the episode: it becomes termination "error"."""
    env = make_env(env_id, env_kwargs)
    multi = is_multi_agent(env_id)
    row = {"env": env_id, "policy": policy_name, "seed": seed, "return": 0.0, "length": 0,
           "success": False, "termination": "error", "error": ""}
    trajectory = [] if record_trajectory else None
    spec = getattr(env, "spec", None)
    max_steps = getattr(env, "max_cycles", None) or getattr(spec, "max_episode_steps", None)
    stride = math.ceil(max_steps / TRAJECTORY_MAX_ROWS) if max_steps else 1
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
                step_info = merge_agent_infos(infos) if multi else flatten_info(info)
            if record:
                trajectory.append({"step": row["length"], "reward": float(reward), **step_info})
            if done:
                final_info = step_info
                row["termination"] = "terminated" if terminated and not truncated \
                    else "truncated"
                break
    except Exception as exc:  # recorded, the evaluation goes on
        row["error"] = f"{type(exc).__name__}: {one_line(exc)}"
    finally:
        env.close()
    steps = max(row["length"], 1)
    row.update(success=bool(final_info.get("is_success", False)), policy_reset_s=reset_s,
               policy_predict_s_per_step=predict_s / steps,
               policy_compute_s_per_step=(reset_s + predict_s) / steps,
               episode_wall_s=time.perf_counter() - start)
    for key, value in final_info.items():
        row[f"env_{key}" if key in FIXED_COLUMNS else key] = value
    row.update(_planning_columns(policies))
    return row, trajectory


def _episode_task(args: tuple):
    return run_episode(*args)


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_evaluation_dir(out_dir, overwrite: bool = False, flag: str = "--out",
                         resume: bool = False) -> Path:
    """``out_dir`` usable for an evaluation: new, empty, or (with ``overwrite`` or
    ``resume``) holding only an earlier evaluation's files. Raises ``UsageError`` otherwise."""
    if overwrite and resume:
        raise UsageError("--resume and --force exclude each other")
    out_dir = check_output_dir(out_dir, flag)
    if not out_dir.is_dir():
        return out_dir
    names = sorted(p.name for p in out_dir.iterdir() if not p.name.startswith("."))
    others = [n for n in names if n not in EVALUATION_FILES]
    if others:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        raise UsageError(f"{flag}: {str(out_dir)!r} is a directory holding other files "
                         f"({shown}); give a new or empty directory")
    if names and not (overwrite or resume):
        what = "an evaluation" if "summary.json" in names else \
            "an incomplete evaluation (--resume continues it)"
        raise UsageError(f"{flag}: {str(out_dir)!r} holds {what} already; pass --force to "
                         "replace it")
    return out_dir


def check_request(env_id: str, policy_name: str, episodes: int, seed: int, out_dir, *,
                  jobs: int = 1, env_kwargs: dict | None = None,
                  policy_kwargs: dict | None = None, overwrite: bool = False,
                  resume: bool = False) -> tuple[str, Path]:
    """Check an evaluation request before any episode runs (see the module docstring).

    Returns:
        (canonical env id, output directory).

    Raises:
        UsageError: one line naming what was wrong.
    """
    env_id = resolve_env_id(env_id)
    if not _is_int(episodes) or episodes < 1:
        raise UsageError(f"--episodes must be an integer >= 1, got {episodes!r}")
    if not _is_int(seed) or not 0 <= seed <= MAX_SEED:
        raise UsageError(f"--seed must be an integer in [0, 2**63 - 1], got {seed!r}")
    if seed + episodes - 1 > MAX_SEED:
        raise UsageError(f"--seed {seed} with --episodes {episodes} runs past the largest "
                         f"seed 2**63 - 1")
    if not _is_int(jobs) or jobs < 1:
        raise UsageError(f"--jobs must be an integer >= 1, got {jobs!r}")
    workers = min(jobs, episodes) if jobs > 1 else 0
    check_memory(episodes * EPISODE_BYTES + workers * WORKER_BYTES,
                 f"--episodes {episodes}" + (f" with --jobs {jobs}" if workers else ""))
    out_dir = check_evaluation_dir(out_dir, overwrite, resume=resume)
    if not isinstance(policy_kwargs or {}, dict):
        raise UsageError(f"--policy-kwargs: expected a mapping, got "
                         f"{type(policy_kwargs).__name__}")
    policy = make_policy(policy_name, env_id, **(policy_kwargs or {}))
    env = make_env(env_id, env_kwargs)
    try:
        env.reset(seed=int(seed))
        check_spaces = getattr(policy, "check_spaces", None)
        if check_spaces is not None:  # e.g. a trained model of another env
            agent = env.possible_agents[0] if is_multi_agent(env_id) else None
            spaces = (env.observation_space(agent), env.action_space(agent)) if agent \
                else (env.observation_space, env.action_space)
            try:
                check_spaces(*spaces)
            except ValueError as exc:
                raise UsageError(f"--policy {policy_name}: {one_line(exc)}") from None
    except UsageError:
        raise
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--env-kwargs for {env_id}: {one_line(exc)}") from None
    finally:
        env.close()
    return env_id, out_dir


def _ordered_map(pool: ProcessPoolExecutor, tasks, window: int):
    """``pool.map`` with at most ``window`` tasks submitted at a time (memory stays bounded
    for any number of tasks), results in task order."""
    tasks = iter(tasks)
    pending = deque(pool.submit(_episode_task, t) for t in itertools.islice(tasks, window))
    while pending:
        result = pending.popleft().result()
        for task in itertools.islice(tasks, 1):
            pending.append(pool.submit(_episode_task, task))
        yield result


@dataclass
class EvaluationResult:
    """What ``evaluate`` wrote: the rows, the summary and the output directory."""

    rows: list[dict]
    summary: dict
    out_dir: Path


def _episode_results(tasks, jobs: int, episodes: int, runner):
    """The episodes' (row, trajectory) in task order: in this process (``jobs`` 1), a
    spawned process pool, or one Ray task each (``runner``)."""
    if runner is not None:
        yield from runner.imap(run_episode, tasks)
    elif jobs == 1 or episodes == 0:
        yield from map(_episode_task, tasks)
    else:
        workers = min(jobs, episodes)
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            try:
                yield from _ordered_map(pool, tasks, 2 * workers)
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise


def evaluate(env_id: str, policy_name: str, episodes: int, seed: int, out_dir, *,
             jobs: int = 1, env_kwargs: dict | None = None, policy_kwargs: dict | None = None,
             progress: bool | None = None, extra_config: dict | None = None,
             overwrite: bool = False, backend: BackendChoice | None = None,
             resume: bool = False) -> EvaluationResult:
    """Run and record ``episodes`` episodes (seeds ``seed`` ... ``seed + episodes - 1``).

    ``overwrite``: replace an earlier evaluation in ``out_dir`` (default: refuse).
    ``resume``: continue the evaluation in ``out_dir`` (see the module docstring).
    ``backend``: a ``baselines.common.backend.BackendChoice`` (None: the local pool of
    ``jobs``; ray: one task per episode, a local Ray having ``jobs`` CPUs).

    Raises:
        UsageError: anything ``check_request`` refuses, or a ``resume`` of another
            evaluation, before any episode runs.
    """
    env_id, out_dir = check_request(env_id, policy_name, episodes, seed, out_dir, jobs=jobs,
                                    env_kwargs=env_kwargs, policy_kwargs=policy_kwargs,
                                    overwrite=overwrite, resume=resume)
    env_kwargs, policy_kwargs = dict(env_kwargs or {}), dict(policy_kwargs or {})
    resumed: tuple = (None, [], 0)
    if resume:
        wanted = {"env": env_id, "policy": policy_name, "episodes": int(episodes),
                  "seed": int(seed), "env_kwargs": env_kwargs, "policy_kwargs": policy_kwargs,
                  **(extra_config or {})}
        resumed = resume_state(out_dir, wanted)
        if resumed[0] is not None and (out_dir / "summary.json").is_file():
            summary = loads((out_dir / "summary.json").read_text())
            return EvaluationResult(read_rows(out_dir / "episodes.csv"), summary, out_dir)
    with open_backend(backend, jobs) as runner:
        return _run(env_id, policy_name, int(episodes), int(seed), out_dir, jobs, env_kwargs,
                    policy_kwargs, progress, extra_config, runner, resumed)


def _run(env_id, policy_name, episodes, seed, out_dir, jobs, env_kwargs, policy_kwargs,
         progress, extra_config, runner, resumed) -> EvaluationResult:
    previous, results, keep = resumed
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").unlink(missing_ok=True)  # incomplete until rewritten
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    backend = runner.info() if runner else local_info(min(jobs, episodes))
    if previous is None:
        config = {"command": "evaluate", "env": env_id, "policy": policy_name,
                  "episodes": episodes, "seed": seed,
                  "seeds": list(range(seed, seed + episodes)), "jobs": int(jobs),
                  "env_kwargs": env_kwargs, "policy_kwargs": policy_kwargs,
                  "versions": versions(), "git_revision": git_revision(),
                  "platform": platform.platform(), "cpu_count": os.cpu_count(),
                  "started_utc": started, "backend": backend, **(extra_config or {})}
    else:
        config = {**previous, "resumed": [*previous.get("resumed", []), {
            "started_utc": started, "from_episode": len(results), "jobs": int(jobs),
            "backend": backend, "git_revision": git_revision()}]}
    write_json(out_dir / "config.json", config)
    tasks = ((env_id, policy_name, seed + i, env_kwargs, policy_kwargs, i == 0)
             for i in range(len(results), episodes))
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=episodes, initial=len(results), desc=f"{policy_name} on {env_id}",
               unit="ep", disable=not show, leave=False)
    journal = EpisodeJournal(out_dir / JOURNAL_FILE, keep)
    try:
        with contextlib.closing(_episode_results(tasks, jobs, episodes - len(results),
                                                 runner)) as stream:
            for result in stream:
                journal.append(len(results), *result)
                results.append(result)
                bar.update()
    finally:
        bar.close()
        journal.close()
    rows = [row for row, _ in results]
    trajectory = results[0][1] or []
    atomic_write(out_dir / "episodes.csv", csv_text(rows))
    trajectory_text = csv_text(subsample(trajectory), ("step",)) if trajectory else "step\n"
    atomic_write(out_dir / "trajectory.csv", trajectory_text)
    summary = {"env": env_id, "policy": policy_name, **summarize(rows)}
    write_json(out_dir / "summary.json", summary)
    (out_dir / JOURNAL_FILE).unlink(missing_ok=True)
    return EvaluationResult(rows, summary, out_dir)

"""The benchmark: a suite of environments and policies, evaluated and reported
(``sc-baselines bench``, whose flags and summary line are ``baselines.cli.bench``).

The suite (default: ``baselines/evaluation/bench_suite.yml``, shipped with the package; its
header documents the format) lists environments, each with policies, episodes and the
metrics to report; an entry's main metric and trajectory plot default to the env registry's
(``sc_envs.registry``). Every (env, policy) pair is one ``baselines.evaluation.evaluate.evaluate``
run into ``DIR/<env>/<policy>/``; then ``baselines.evaluation.bench_report`` writes
``DIR/REPORT.md`` and the PNG plots, and ``DIR/bench.json`` records the resolved runs, their
wall times and the machine load.

``resume`` skips a run whose directory holds a complete evaluation (``summary.json``,
written last) made with the same env, policy, seeds and keyword arguments, and continues an
interrupted one from the episodes it wrote (``evaluate``'s ``resume``). A DIR that is not
empty is refused unless resumed or ``force``d (run everything again over it). ``quick``
applies each entry's ``quick`` overrides and drops policies marked ``quick: false``. A
policy whose planner or env module is not installed yet is listed as unavailable, not run.

Before any training or evaluation the suite is checked (``baselines.evaluation.suite``):
an unknown env, an unknown policy or one that does not apply to its env, an unknown key, a
value of the wrong type, a bad env or policy keyword argument, an unusable DIR: a
``UsageError`` naming the entry. Then every run is made, failed ones recorded as such; the
report is written in every case.

A policy item ``{train: ppo, timesteps: N, seeds: [...]}`` trains an agent per seed (a
``python -m training.train`` subprocess) and evaluates it as ``sb3:<model.zip>``, the same
way as every other policy; see ``baselines.evaluation.training_items``.

With a Ray backend (``baselines.common.backend``: ``--backend ray [--address A]``) one
connection serves the whole bench: each episode is a Ray task and each training run a Ray
task asking for its CPU; DIR is then made absolute and must be on a filesystem every node
sees (the trainings write their models there, the evaluations read them).
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from baselines.common.backend import BackendChoice, local_info, open_backend
from baselines.common.errors import UsageError, one_line
from baselines.common.jsonio import write_json
from baselines.common.preflight import check_memory, check_output_dir
from baselines.common.provenance import git_revision
from baselines.evaluation.evaluate import EPISODE_BYTES, WORKER_BYTES, evaluate
from baselines.evaluation.suite import check_runs, load_suite, validate_suite
from baselines.evaluation.training_items import (
    TrainingRun,
    expand_training_item,
    train_all,
    training_unavailable,
)
from baselines.policies import available_policies, env_available, resolve_env_id
from sc_envs.registry import ENVS

__all__ = ["BenchEntry", "BenchRun", "check_bench_dir", "load_suite", "plan_runs", "run_bench"]


@dataclass
class BenchRun:
    """One (env, policy) evaluation of the suite and what became of it. A trained agent's
    run has ``name`` (its report row, e.g. "ppo-seed0"), ``group`` (its training item, whose
    seeds the report also aggregates) and ``training`` (the run that made its model).
    ``n_errors`` and ``n_failed_plans`` are its evaluation's (``summary.json``)."""

    env: str
    policy: str
    episodes: int
    seed: int
    env_kwargs: dict
    policy_kwargs: dict
    subdir: str
    status: str = "pending"  # ran | resumed | unavailable | failed
    message: str = ""
    wall_s: float = 0.0
    name: str = ""
    group: str = ""
    training: TrainingRun | None = None
    n_errors: int = 0
    n_failed_plans: int = 0


@dataclass
class BenchEntry:
    """An environment of the suite (``label`` names its directory and report section; default
    the env name) with its report settings and runs: ``main_metric`` (a final-info column)
    and ``trajectory`` (a ``TrajectoryPlot.as_dict()``-shaped plot spec) are the suite
    entry's, else the env registry's."""

    env: str
    label: str
    env_kwargs: dict
    metrics: list
    main_metric: str
    trajectory: dict
    seed: int = 0
    runs: list = field(default_factory=list)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def plan_runs(suite: dict, quick: bool = False) -> list[BenchEntry]:
    """Expand the suite (checked again: it may not come from ``load_suite``) into entries of
    ``BenchRun``s (unavailable ones marked).

    Raises:
        UsageError: a malformed suite, or entries or runs that would share a directory.
    """
    suite = validate_suite(suite, None)
    base_seed = int(suite.get("seed", 0))
    entries = []
    for raw in suite["entries"]:
        env_id = resolve_env_id(str(raw["env"]))
        overrides = dict(raw.get("quick") or {}) if quick else {}
        env_kwargs = dict(raw.get("env_kwargs") or {})
        env_kwargs.update(overrides.get("env_kwargs") or {})
        episodes = int(overrides.get("episodes", raw.get("episodes", 3)))
        label = _slug(str(raw.get("label", env_id.split("/")[-1])))
        registered = ENVS[env_id]
        entry = BenchEntry(env_id, label, env_kwargs, list(raw.get("metrics") or []),
                           str(raw.get("main_metric", registered.main_metric.column)),
                           dict(raw["trajectory"] if "trajectory" in raw
                                else registered.trajectory.as_dict()),
                           int(raw.get("seed", base_seed)))
        applicable = set(available_policies(env_id))
        reason = ("planner or policy module missing" if env_available(env_id)
                  else "env not registered yet")
        for item in raw["policies"]:
            item = {"name": item} if isinstance(item, str) else dict(item)
            n = episodes if quick else int(item.get("episodes", episodes))
            if "train" in item:
                entry.runs += _trained_runs(item, entry, n, int(raw.get("seed", base_seed)),
                                            applicable, quick)
                continue
            if quick and item.get("quick", True) is False:
                continue
            name = str(item["name"])
            run = BenchRun(env_id, name, n, int(raw.get("seed", base_seed)), env_kwargs,
                           dict(item.get("kwargs") or {}),
                           f"{label}/{_slug(name)}")
            listed = "sb3:PATH" if name.startswith("sb3:") else name
            if listed not in applicable:
                run.status, run.message = "unavailable", reason
            entry.runs.append(run)
        subdirs = [r.subdir for r in entry.runs]
        clashing = sorted({d for d in subdirs if subdirs.count(d) > 1})
        if clashing:
            raise UsageError(f"--suite: entry {label} lists runs sharing the directories "
                             f"{clashing}; give training items distinct 'label's")
        entries.append(entry)
    labels = [e.label for e in entries]
    duplicated = sorted({lab for lab in labels if labels.count(lab) > 1})
    if duplicated:
        raise UsageError(f"--suite: entries share the label(s) {duplicated}; give each a "
                         f"distinct 'label'")
    return entries


def _trained_runs(item: dict, entry: BenchEntry, episodes: int, seed: int, applicable: set,
                  quick: bool) -> list[BenchRun]:
    """The evaluation runs of a training item, one per training seed (each evaluated on the
    entry's seeds, like every policy). The policy path is relative to the bench directory
    until ``run_bench`` knows it."""
    name, trainings = expand_training_item(item, entry.env, entry.label, entry.env_kwargs,
                                           quick)
    reason = training_unavailable(entry.env, applicable)
    runs = []
    for training in trainings:
        run = BenchRun(entry.env, f"sb3:{training.subdir}/model.zip", episodes, seed,
                       entry.env_kwargs, {}, f"{entry.label}/{name}-seed{training.seed}",
                       name=f"{name}-seed{training.seed}", group=name, training=training)
        if reason:
            run.status = training.status = "unavailable"
            run.message = training.message = reason
        runs.append(run)
    return runs


def _complete_summary(run_dir: Path, run: BenchRun) -> dict | None:
    """The ``summary.json`` of a complete evaluation of ``run`` in ``run_dir`` (same env,
    policy, seeds and keyword arguments), else None."""
    try:
        config = json.loads((run_dir / "config.json").read_text())
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(config, dict) or not isinstance(summary, dict):
        return None
    same = all(config.get(k) == v for k, v in (
        ("env", run.env), ("policy", run.policy), ("episodes", run.episodes),
        ("seed", run.seed), ("env_kwargs", run.env_kwargs),
        ("policy_kwargs", run.policy_kwargs)))
    return summary if same else None


def _evaluate(run: BenchRun, run_dir: Path, resume: bool, **kwargs) -> dict:
    """The summary of ``run``'s evaluation into ``run_dir``: continued from the episodes on
    disk if ``resume`` and they were made with the same settings, else made afresh."""
    if resume:
        try:
            return evaluate(run.env, run.policy, run.episodes, run.seed, run_dir, resume=True,
                            **kwargs).summary
        except UsageError:  # another evaluation is there: replaced below
            pass
    return evaluate(run.env, run.policy, run.episodes, run.seed, run_dir, overwrite=True,
                    **kwargs).summary


def _load_average() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def check_bench_dir(out_dir, resume: bool = False, force: bool = False) -> Path:
    """``out_dir`` usable by a bench: a new or empty directory, or one to resume (``resume``)
    or to run again over (``force``). Raises ``UsageError`` otherwise."""
    if resume and force:
        raise UsageError("--resume and --force exclude each other")
    out_dir = check_output_dir(out_dir, "--out")
    if out_dir.is_dir() and not (resume or force):
        names = sorted(p.name for p in out_dir.iterdir() if not p.name.startswith("."))
        if names:
            what = "an earlier bench" if "bench.json" in names else \
                f"other files ({', '.join(names[:3])}{', ...' if len(names) > 3 else ''})"
            raise UsageError(f"--out: {str(out_dir)!r} holds {what}; pass --resume to "
                             "continue it, --force to run again over it, or give a new "
                             "directory")
    return out_dir


def _check_memory(entries: list[BenchEntry], jobs: int) -> None:
    """The largest evaluation (its rows are kept in memory) with ``jobs`` worker processes
    (evaluation workers; the trainings' subprocesses are not estimated)."""
    runs = [r for e in entries for r in e.runs if r.status != "unavailable"]
    if not runs:
        return
    biggest = max(runs, key=lambda r: r.episodes)
    workers = jobs if jobs > 1 else 0
    check_memory(biggest.episodes * EPISODE_BYTES + workers * WORKER_BYTES,
                 f"the suite's largest evaluation ({biggest.subdir}, {biggest.episodes} "
                 f"episodes) with --jobs {jobs}")


def run_bench(suite: dict, out_dir: str | Path, *, quick: bool = False, resume: bool = False,
              jobs: int = 1, progress: bool | None = None, suite_path: str | None = None,
              force: bool = False, backend: BackendChoice | None = None) -> dict:
    """Check the suite and ``out_dir``, evaluate every run of the suite into ``out_dir`` and
    write the report (``backend``: see the module docstring; None: local).

    Returns:
        The ``bench.json`` record (runs with status, wall time and their evaluations' error
        and failed-plan counts, load, totals).

    Raises:
        UsageError: a bad suite, ``out_dir`` or ``jobs``, before any work.
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise UsageError(f"--jobs must be an integer >= 1, got {jobs!r}")
    entries = plan_runs(suite, quick)
    out_dir = check_bench_dir(out_dir, resume, force)
    check_runs(entries, lambda entry: entry.seed)
    _check_memory(entries, jobs)
    with open_backend(backend, jobs) as runner:
        if runner is not None:
            out_dir = out_dir.resolve()
        return _run_bench(entries, out_dir, runner, backend, quick=quick, resume=resume,
                          jobs=jobs, progress=progress, suite=suite, suite_path=suite_path)


def _run_bench(entries, out_dir: Path, runner, backend, *, quick, resume, jobs, progress,
               suite, suite_path) -> dict:
    from tqdm import tqdm

    from baselines.evaluation.bench_report import write_report

    out_dir.mkdir(parents=True, exist_ok=True)
    load_before = _load_average()
    started_utc = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    start = time.perf_counter()
    runs = [run for entry in entries for run in entry.runs]
    show = sys.stderr.isatty() if progress is None else progress
    trainings = [run.training for run in runs if run.training is not None]
    for run in runs:
        if run.training is not None:
            run.policy = f"sb3:{out_dir / run.training.subdir / 'model.zip'}"
    tic = time.perf_counter()
    train_all(trainings, out_dir, resume=resume, jobs=jobs, progress=show, runner=runner)
    training_wall_s = time.perf_counter() - tic
    bar = tqdm(runs, desc="bench", unit="run", disable=not show)
    for run in bar:
        bar.set_postfix_str(run.subdir)
        if run.status == "unavailable":
            continue
        if run.training is not None and run.training.status == "failed":
            run.status, run.message = "failed", f"training failed: {run.training.message}"
            continue
        run_dir = out_dir / run.subdir
        new_model = run.training is not None and run.training.status in ("ran", "continued")
        summary = _complete_summary(run_dir, run) if resume and not new_model else None
        tic = time.perf_counter()
        if summary is not None:
            run.status = "resumed"
        else:
            try:
                summary = _evaluate(run, run_dir, resume and not new_model, jobs=jobs,
                                    env_kwargs=run.env_kwargs, policy_kwargs=run.policy_kwargs,
                                    progress=show, backend=backend)
                run.status = "ran"
            except Exception as exc:  # e.g. a trained model that does not load: go on
                run.status = "failed"
                run.message = f"{type(exc).__name__}: {one_line(exc)}"
            run.wall_s = time.perf_counter() - tic
        if summary is not None:
            run.n_errors = int(summary.get("n_errors", 0))
            run.n_failed_plans = int(summary.get("n_failed_plans", 0))
            if summary.get("status") not in (None, "ok"):
                run.message = str(summary.get("message", ""))
    bar.close()
    record = {
        "suite": suite.get("name", suite_path or "custom"), "suite_file": suite_path,
        "quick": quick, "jobs": jobs, "git_revision": git_revision(),
        "backend": runner.info() if runner is not None else local_info(jobs),
        "started_utc": started_utc,
        "wall_s": time.perf_counter() - start, "training_wall_s": training_wall_s,
        "load_average_1_5_15_min": {"before": load_before, "after": _load_average()},
        "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "entries": [{**{k: v for k, v in asdict(e).items() if k != "runs"},
                     "runs": [asdict(r) for r in e.runs]} for e in entries],
    }
    write_json(out_dir / "bench.json", record)
    write_report(out_dir, record)
    return record

"""``sc-baselines bench``: the benchmark suite, evaluated and reported.

    sc-baselines bench [--suite FILE.yaml] [--quick] [--out DIR] [--resume] [--jobs J]

The suite (default: ``baselines/bench_suite.yml``, shipped with the package; its header
documents the format) lists environments, each with policies, episodes and the metrics to
report. Every (env, policy) pair is one ``baselines.evaluate.evaluate`` run into
``DIR/<env>/<policy>/``; then ``baselines.report`` writes ``DIR/REPORT.md`` and the PNG
plots, and ``DIR/bench.json`` records the resolved runs, their wall times and the machine
load. DIR defaults to ``results/bench/<UTC timestamp>``.

``--resume`` skips a run whose directory holds a complete evaluation (``summary.json``,
written last) made with the same env, policy, seeds and keyword arguments; without
``--out`` it resumes the most recent directory under ``results/bench``. ``--quick`` applies
each entry's ``quick`` overrides and drops policies marked ``quick: false``. A policy that
does not apply yet (planner or env module missing) is listed as unavailable, not run.

A policy item ``{train: ppo, timesteps: N, seeds: [...]}`` trains an agent per seed (a
``python -m training.train`` subprocess) and evaluates it as ``sb3:<model.zip>``, the same
way as every other policy; see ``baselines.bench_training``.
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

from baselines.bench_training import (
    TrainingRun,
    expand_training_item,
    train_all,
    training_unavailable,
    validate_training_item,
)
from baselines.evaluate import evaluate, git_revision, write_atomic
from baselines.policies import available_policies, env_available, resolve_env_id

__all__ = ["BenchRun", "add_bench_arguments", "load_suite", "plan_runs", "run_bench",
           "run_bench_command"]

DEFAULT_RESULTS_DIR = Path("results") / "bench"
_ENTRY_KEYS = {"env", "label", "episodes", "seed", "env_kwargs", "metrics", "main_metric",
               "trajectory", "quick", "policies"}
_POLICY_KEYS = {"name", "kwargs", "episodes", "quick"}


@dataclass
class BenchRun:
    """One (env, policy) evaluation of the suite and what became of it. A trained agent's
    run has ``name`` (its report row, e.g. "ppo-seed0"), ``group`` (its training item, whose
    seeds the report also aggregates) and ``training`` (the run that made its model)."""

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


@dataclass
class BenchEntry:
    """An environment of the suite (``label`` names its directory and report section; default
    the env name) with its report settings and runs."""

    env: str
    label: str
    env_kwargs: dict
    metrics: list
    main_metric: str
    trajectory: dict
    runs: list = field(default_factory=list)


def load_suite(path: str | Path | None = None) -> dict:
    """The suite as a dict: ``path`` (YAML) or the packaged default.

    Raises:
        ValueError: unreadable file, invalid YAML, or a malformed suite (one line).
    """
    import yaml

    try:
        if path is None:
            text = resources.files("baselines").joinpath("bench_suite.yml").read_text()
        else:
            text = Path(path).read_text()
        suite = yaml.safe_load(text)
    except OSError as exc:
        raise ValueError(f"--suite: cannot read {str(path)!r}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"--suite: invalid YAML in {str(path)!r}: "
                         f"{' '.join(str(exc).split())}") from None
    if not isinstance(suite, dict) or not isinstance(suite.get("entries"), list):
        raise ValueError("--suite: expected a mapping with a list 'entries'")
    suite_dir = Path(path).parent if path is not None else Path(__file__).parent
    for i, entry in enumerate(suite["entries"]):
        if not isinstance(entry, dict) or "env" not in entry or "policies" not in entry:
            raise ValueError(f"--suite: entry {i} needs 'env' and 'policies'")
        unknown = sorted(set(entry) - _ENTRY_KEYS)
        if unknown:
            raise ValueError(f"--suite: entry {i} ({entry['env']}) has unknown keys {unknown}")
        if not isinstance(entry["policies"], list):
            raise ValueError(f"--suite: entry {i} ({entry['env']}): 'policies' must be a list")
        for j, policy in enumerate(entry["policies"]):
            if isinstance(policy, dict) and "train" in policy:
                entry["policies"][j] = validate_training_item(
                    policy, f"--suite: entry {i} ({entry['env']})", suite_dir)
            elif isinstance(policy, dict) and (set(policy) - _POLICY_KEYS
                                               or "name" not in policy):
                raise ValueError(f"--suite: entry {i} has a bad policy item {policy!r}")
    return suite


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def plan_runs(suite: dict, quick: bool = False) -> list[BenchEntry]:
    """Expand the suite into entries of ``BenchRun``s (unavailable ones marked)."""
    base_seed = int(suite.get("seed", 0))
    entries = []
    for raw in suite["entries"]:
        env_id = resolve_env_id(str(raw["env"]))
        overrides = dict(raw.get("quick") or {}) if quick else {}
        env_kwargs = dict(raw.get("env_kwargs") or {})
        env_kwargs.update(overrides.get("env_kwargs") or {})
        episodes = int(overrides.get("episodes", raw.get("episodes", 3)))
        label = _slug(str(raw.get("label", env_id.split("/")[-1])))
        entry = BenchEntry(env_id, label, env_kwargs, list(raw.get("metrics") or []),
                           str(raw.get("main_metric", "return")),
                           dict(raw.get("trajectory") or {}))
        applicable = set(available_policies(env_id))
        reason = ("planner or policy module missing" if env_available(env_id)
                  else "env not registered yet")
        for item in raw["policies"]:
            item = {"name": item} if isinstance(item, str) else dict(item)
            n = episodes if quick else int(item.get("episodes", episodes))
            if "train" in item:  # validated again: the suite may not come from load_suite
                item = validate_training_item(item, f"--suite: entry {label}", None)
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
            raise ValueError(f"--suite: entry {label} lists runs sharing the directories "
                             f"{clashing}; give training items distinct 'label's")
        entries.append(entry)
    labels = [e.label for e in entries]
    duplicated = sorted({lab for lab in labels if labels.count(lab) > 1})
    if duplicated:
        raise ValueError(f"--suite: entries share the label(s) {duplicated}; give each a "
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


def _is_complete(run_dir: Path, run: BenchRun) -> bool:
    try:
        config = json.loads((run_dir / "config.json").read_text())
        json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return all(config.get(k) == v for k, v in (
        ("env", run.env), ("policy", run.policy), ("episodes", run.episodes),
        ("seed", run.seed), ("env_kwargs", run.env_kwargs),
        ("policy_kwargs", run.policy_kwargs)))


def _latest_bench_dir() -> Path | None:
    if not DEFAULT_RESULTS_DIR.is_dir():
        return None
    dirs = sorted(p for p in DEFAULT_RESULTS_DIR.iterdir() if p.is_dir())
    return dirs[-1] if dirs else None


def _load_average() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def run_bench(suite: dict, out_dir: str | Path, *, quick: bool = False, resume: bool = False,
              jobs: int = 1, progress: bool | None = None, suite_path: str | None = None
              ) -> dict:
    """Evaluate every run of the suite into ``out_dir`` and write the report.

    Returns:
        The ``bench.json`` record (runs with status and wall time, load, totals).
    """
    from tqdm import tqdm

    from baselines.report import write_report

    entries = plan_runs(suite, quick)
    out_dir = Path(out_dir)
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
    train_all(trainings, out_dir, resume=resume, jobs=jobs, progress=show)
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
        if resume and not new_model and _is_complete(run_dir, run):
            run.status = "resumed"
            continue
        tic = time.perf_counter()
        try:
            evaluate(run.env, run.policy, run.episodes, run.seed, run_dir, jobs=jobs,
                     env_kwargs=run.env_kwargs, policy_kwargs=run.policy_kwargs,
                     progress=show)
            run.status = "ran"
        except Exception as exc:  # e.g. a bad kwarg in the suite, a broken policy: go on
            run.status = "failed"
            run.message = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        run.wall_s = time.perf_counter() - tic
    bar.close()
    record = {
        "suite": suite.get("name", suite_path or "custom"), "suite_file": suite_path,
        "quick": quick, "jobs": jobs, "git_revision": git_revision(),
        "started_utc": started_utc,
        "wall_s": time.perf_counter() - start, "training_wall_s": training_wall_s,
        "load_average_1_5_15_min": {"before": load_before, "after": _load_average()},
        "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "entries": [{**{k: v for k, v in asdict(e).items() if k != "runs"},
                     "runs": [asdict(r) for r in e.runs]} for e in entries],
    }
    write_atomic(out_dir / "bench.json", json.dumps(record, indent=2) + "\n")
    write_report(out_dir, record)
    return record


# ----------------------------------------------------------------------------- CLI
def add_bench_arguments(parser) -> None:
    """Flags of ``sc-baselines bench``."""
    parser.add_argument("--suite", default=None, metavar="FILE.yaml",
                        help="suite file (default: the packaged bench_suite.yml)")
    parser.add_argument("--quick", action="store_true",
                        help="fewer episodes and cheaper policies (the suite's quick settings)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default results/bench/<UTC timestamp>)")
    parser.add_argument("--resume", action="store_true",
                        help="skip runs whose complete output exists (default DIR: the latest)")
    parser.add_argument("--jobs", type=int, default=1, metavar="J",
                        help="worker processes per evaluation, and trainings run at once "
                             "(default 1)")


def run_bench_command(args) -> int:
    """Run ``bench`` from parsed flags; 0 if every available run ran without errors, else 1.
    User errors raise ``ValueError``."""
    if args.jobs < 1:
        raise ValueError(f"--jobs must be an integer >= 1, got {args.jobs}")
    suite = load_suite(args.suite)
    out = Path(args.out) if args.out else None
    if out is None and args.resume:
        out = _latest_bench_dir()
    if out is None:
        out = DEFAULT_RESULTS_DIR / time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    record = run_bench(suite, out, quick=args.quick, resume=args.resume, jobs=args.jobs,
                       suite_path=args.suite)
    runs = [r for e in record["entries"] for r in e["runs"]]
    counts = {s: sum(r["status"] == s for r in runs) for s in ("ran", "resumed", "unavailable",
                                                               "failed")}
    trainings = [r["training"] for r in runs if r["training"] is not None]
    trained = ""
    if trainings:
        done = {s: sum(t["status"] == s for t in trainings) for s in ("ran", "continued",
                                                                      "resumed", "failed")}
        trained = (f" ({len(trainings)} training(s): {done['ran']} ran, {done['continued']} "
                   f"continued, {done['resumed']} kept, {done['failed']} failed, "
                   f"{record['training_wall_s']:.1f} s)")
    print(f"bench: {counts['ran']} ran, {counts['resumed']} resumed, "
          f"{counts['unavailable']} unavailable, {counts['failed']} failed in "
          f"{record['wall_s']:.1f} s{trained} -> {out / 'REPORT.md'}")
    return 0 if counts["failed"] == 0 else 1

"""Inputs of ``sc-baselines report``: evaluation and training runs, read, checked and grouped.

An evaluation run is a directory written by ``baselines.evaluation.evaluate`` (``config.json``,
``episodes.csv``, ``summary.json``); a training run one written by ``training.train``
(``config.yml``, ``evaluations.npz``). A directory holding neither is searched (recursively)
for them, so a whole ``bench`` output can be passed at once.

Policies are grouped, per task (env id and env kwargs: one report each, see
``task_slugs``), into ``PolicyGroup``s whose *units* are the stratification units of the
bootstrap (``baselines.evaluation.stats``):

- an ``sb3:PATH`` agent is named ``sb3:<algo>`` from the ``config.yml`` beside its model
  (``sb3:<algo>/<model file>`` for a model other than ``model.zip``); its units are the
  training seeds (runs of one seed on several evaluation dirs are merged). Without a
  ``config.yml`` the model directory's name minus a trailing ``_<seed>``/``-seed<seed>``
  names the agent and gives the seed. A reference-assisted agent says what it started
  from (its ``config.yml``'s ``residual`` / ``pretrain_bc`` record): ``sb3:<algo> residual
  on <policy>``, ``sb3:<algo> BC from <dataset> then <ALGO>``. All runs of one such name on
  one task are one agent (and one learning curve), whatever their hyperparameters: report
  separate experiments separately. ``random`` is stochastic, but seeded by the episode seed
  like the others;
- any other policy (with its ``--policy-kwargs``, if any) is deterministic given the episode
  seed: each episode is its own unit. ``zero`` and ``random`` are "baseline" policies, the
  others "reference" policies (the best of which the agents are compared to).

The main metric of each environment (``main_metric``: which column, which direction is
better, whether only successful episodes count) and the channel its first-episode plot shows
(``trajectory_spec``) are the env registry's (``sc_envs.registry``).

A learning curve is in the same units as ``evaluate``'s return: for a multi-agent run
(``multi_agent: true`` in its ``config.yml``), where SB3's eval callback records one return
per agent and episode, the curve is the team's return (per-agent mean times the number of
agents of the eval env), which is what ``evaluate`` reports for the reference policies.
"""

from __future__ import annotations

import csv
import json
import math
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from baselines.common.errors import UsageError, one_line
from baselines.common.jsonio import dumps
from baselines.evaluation.evaluate import FIXED_COLUMNS, TIMING_COLUMNS, make_env
from baselines.evaluation.records import to_float
from sc_envs.registry import ENVS, MainMetric

__all__ = [
    "EvalRun",
    "PolicyGroup",
    "TrainingRun",
    "group_policies",
    "load_eval_runs",
    "load_training_runs",
    "main_metric",
    "numeric_columns",
    "steps_to_threshold",
    "task_slugs",
    "threshold_90",
    "trajectory_spec",
]

BASELINE_POLICIES = ("zero", "random")
_REQUIRED_COLUMNS = ("env", "policy", "seed", "return", "success")
SB3_PREFIX = "sb3:"
#: The main metric of an env the registry does not know: the return, higher better.
_DEFAULT_MAIN = MainMetric("return", lower_is_better=False, successful_only=False)


def main_metric(env_id: str) -> MainMetric:
    """The env's main metric (the registry's; the return, higher better, for an env it does
    not know)."""
    entry = ENVS.get(env_id)
    return _DEFAULT_MAIN if entry is None else entry.main_metric


def trajectory_spec(env_id: str) -> dict:
    """The first-episode plot of the env (``trajectory.csv`` columns; the registry's
    ``TrajectoryPlot.as_dict()``; the reward against the step for an env it does not know)."""
    entry = ENVS.get(env_id)
    return {"y": "reward"} if entry is None else entry.trajectory.as_dict()


@dataclass
class EvalRun:
    """One evaluation directory: its config and episode rows (CSV text cells)."""

    path: Path
    env: str
    policy: str
    env_kwargs: dict
    policy_kwargs: dict
    rows: list


@dataclass
class PolicyGroup:
    """A policy on one env: ``units`` maps a unit label to its episode rows."""

    name: str
    kind: str  # "agent" | "reference" | "baseline"
    runs: list = field(default_factory=list)
    units: dict = field(default_factory=dict)

    @property
    def rows(self) -> list:
        return [row for rows in self.units.values() for row in rows]

    def unit_values(self, column: str, successful_only: bool = False) -> list[np.ndarray]:
        """Per unit, the finite values of ``column`` (only successful episodes if asked)."""
        out = []
        for rows in self.units.values():
            kept = [r for r in rows if not successful_only or r.get("success") == "True"]
            values = np.array([to_float(r.get(column)) for r in kept], dtype=float)
            out.append(values[np.isfinite(values)])
        return out


@dataclass
class TrainingRun:
    """One training directory: agent name, env, seed and its eval learning curve."""

    path: Path
    env: str
    agent: str
    seed: int | None
    env_kwargs: dict
    timesteps: np.ndarray      # env steps (agent-steps, multi-agent) at each evaluation
    mean_return: np.ndarray    # mean eval-episode return (the team's, multi-agent)


def _expand(dirs, marker: str, flag: str, other_marker: str, other_flag: str) -> list[Path]:
    found: list[Path] = []
    for text in dirs:
        path = Path(text)
        if not path.is_dir():
            raise UsageError(f"{flag}: {text}: not a directory")
        if (path / marker).is_file():
            found.append(path)
            continue
        try:
            nested = sorted(p.parent for p in path.rglob(marker))
        except OSError as exc:
            raise UsageError(f"{flag}: {text}: cannot search it ({exc.strerror or exc})") \
                from None
        if not nested and (path / other_marker).is_file():
            raise UsageError(f"{flag}: {text} holds {other_marker}, not {marker}; "
                             f"pass it with {other_flag}")
        if not nested:
            raise UsageError(f"{flag}: {text}: no {marker} in it or below it")
        found += nested
    unique = list(dict.fromkeys(p.resolve() for p in found))
    return unique


def _read_json(path: Path) -> dict:
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise UsageError(f"{path}: unreadable ({type(exc).__name__})") from None
    if not isinstance(value, dict):
        raise UsageError(f"{path}: not a JSON object")
    return value


def load_eval_runs(dirs) -> list[EvalRun]:
    """Read the evaluation runs in (or under) ``dirs``.

    Raises:
        UsageError: a missing directory, a training directory, an incomplete or unreadable
            evaluation, or rows naming another env or policy than the config (one line).
    """
    runs = []
    for path in _expand(dirs, "episodes.csv", "--runs", "evaluations.npz", "--training-runs"):
        if not (path / "summary.json").is_file():
            raise UsageError(f"--runs: {path}: incomplete evaluation (no summary.json)")
        config = _read_json(path / "config.json")
        if config.get("command") != "evaluate" or "env" not in config:
            raise UsageError(f"--runs: {path}/config.json is not an evaluate config")
        try:
            with (path / "episodes.csv").open(newline="", encoding="utf-8") as stream:
                rows = list(csv.DictReader(stream))
        except (OSError, csv.Error, UnicodeDecodeError) as exc:
            raise UsageError(f"--runs: {path}/episodes.csv unreadable "
                             f"({type(exc).__name__}: {one_line(exc)})") from None
        if not rows:
            raise UsageError(f"--runs: {path}/episodes.csv has no episode")
        missing = [c for c in _REQUIRED_COLUMNS if c not in rows[0]]
        if missing:
            raise UsageError(f"--runs: {path}/episodes.csv lacks the column(s) "
                             f"{', '.join(missing)}")
        for row in rows:
            if (row.get("env"), row.get("policy")) != (config["env"], config["policy"]):
                raise UsageError(f"--runs: {path}: episodes.csv rows of "
                                 f"{row.get('policy')} on {row.get('env')} but config.json "
                                 f"says {config['policy']} on {config['env']}")
        runs.append(EvalRun(path, config["env"], config["policy"],
                            config.get("env_kwargs") or {}, config.get("policy_kwargs") or {},
                            rows))
    return runs


def _read_training_config(directory: Path) -> dict | None:
    path = directory / "config.yml"
    if not path.is_file():
        return None
    import yaml

    try:
        config = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise UsageError(f"{path}: unreadable ({type(exc).__name__})") from None
    return config if isinstance(config, dict) else None


def _model_location(run: EvalRun) -> Path:
    """The model path of an ``sb3:PATH`` run: PATH as given (relative to the working
    directory) if it exists, else, for a relative PATH, the first existing one relative to
    the evaluation directory or one of its ancestors (evaluate does not record its working
    directory), else PATH unchanged."""
    model = Path(run.policy[len(SB3_PREFIX):]).expanduser()
    if model.exists() or model.is_absolute():
        return model
    for base in (run.path, *run.path.parents):
        if (base / model).exists():
            return base / model
    return model


def _agent_name(config: dict, suffix: str = "") -> str:
    """``sb3:<algo><suffix>``, with the reference or dataset a reference-assisted agent
    started from (the module docstring)."""
    name = f"sb3:{config['algo']}{suffix}"
    residual, bc = config.get("residual"), config.get("pretrain_bc")
    if isinstance(residual, dict) and residual.get("base_policy"):
        return f"{name} residual on {residual['base_policy']}"
    if isinstance(bc, dict) and bc.get("dataset_id"):
        return f"{name} BC from {bc['dataset_id']} then {str(config['algo']).upper()}"
    return name


def _sb3_identity(run: EvalRun) -> tuple[str, str]:
    """(agent name, unit label) of an ``sb3:PATH`` evaluation."""
    model = _model_location(run)
    model_dir = model if model.is_dir() or not model.suffix else model.parent
    model_file = "model.zip" if model_dir == model else model.name
    suffix = "" if model_file in ("model.zip", "model") else f"/{Path(model_file).stem}"
    config = _read_training_config(model_dir)
    if config and config.get("algo"):
        env = config.get("env") or config.get("env_id")
        if env and env != run.env:
            raise UsageError(f"--runs: {run.path}: model {model} was trained on {env}, "
                             f"evaluated on {run.env}")
        seed = config.get("seed")
        return _agent_name(config, suffix), f"seed {seed}" if seed is not None else \
            str(model_dir)
    match = re.fullmatch(r"(.+?)[_-](?:seed)?(\d+)", model_dir.name)
    if match:
        return f"sb3:{match.group(1)}{suffix}", f"seed {int(match.group(2))}"
    return f"sb3:{model_dir.name}{suffix}", str(model_dir)


def group_policies(runs: list[EvalRun]) -> dict[tuple[str, str], list[PolicyGroup]]:
    """Per task, (env id, env kwargs as sorted JSON), the policy groups in first-seen order.

    Raises:
        UsageError: an episode seed of a unit present twice (the same evaluation passed
            twice, e.g. under two directory names).
    """
    groups: dict[tuple[str, str], dict[str, PolicyGroup]] = {}
    for run in runs:
        if run.policy.startswith(SB3_PREFIX):
            name, unit = _sb3_identity(run)
            kind = "agent"
        else:
            name = run.policy + (f" {dumps(run.policy_kwargs, sort_keys=True)}"
                                 if run.policy_kwargs else "")
            kind = "baseline" if run.policy in BASELINE_POLICIES else "reference"
            unit = None
        task = (run.env, dumps(run.env_kwargs, sort_keys=True))
        group = groups.setdefault(task, {}).setdefault(name, PolicyGroup(name, kind))
        group.runs.append(run)
        for row in run.rows:
            label = unit if unit is not None else f"episode seed {row['seed']}"
            rows = group.units.setdefault(label, [])
            if any(r["seed"] == row["seed"] for r in rows):
                raise UsageError(f"--runs: {name} on {run.env}: episode seed {row['seed']} "
                                 f"({label}) appears twice (again in {run.path})")
            rows.append(row)
    return {task: list(by_name.values()) for task, by_name in groups.items()}


def task_slugs(tasks) -> dict[tuple[str, str], str]:
    """File-name stem per task: the env name after its namespace ("Slew-v0"), with the env
    kwargs appended ("MultiTargetPointing-v0-inertia_mismatch=thesis") only when the same
    env appears with other kwargs and these are not the defaults ({})."""
    tasks = list(tasks)
    slugs = {}
    for env, kwargs in tasks:
        stem = env.split("/")[-1]
        if kwargs != "{}" and sum(t[0] == env for t in tasks) > 1:
            parts = "-".join(f"{k}={v}" for k, v in json.loads(kwargs).items())
            stem += "-" + re.sub(r"[^A-Za-z0-9_.=-]+", "_", parts)
        slugs[(env, kwargs)] = stem
    return slugs


def numeric_columns(groups: list[PolicyGroup]) -> list[str]:
    """Episode-metric columns with a number in some row: env metrics and planning figures
    (fixed, timing, success and plan_failed columns excluded), in first-seen order."""
    skip = {*FIXED_COLUMNS, *TIMING_COLUMNS, "is_success", "env_termination", "plan_failed"}
    columns: dict[str, bool] = {}
    for group in groups:
        for row in group.rows:
            for key, text in row.items():
                if key in skip or key is None:
                    continue
                numeric = text in ("", None) or math.isfinite(to_float(text)) \
                    or text.lower() in ("nan", "inf", "-inf")
                columns[key] = columns.get(key, True) and numeric
    return [k for k, ok in columns.items() if ok and any(
        math.isfinite(to_float(r.get(k))) for g in groups for r in g.rows)]


def load_training_runs(dirs) -> list[TrainingRun]:
    """Read the training runs in (or under) ``dirs``.

    Raises:
        UsageError: a missing directory, an evaluation directory, a run without
            ``config.yml`` (algo, env) or with an unreadable ``evaluations.npz`` (one line).
    """
    out: list[TrainingRun] = []
    for path in _expand(dirs, "evaluations.npz", "--training-runs", "episodes.csv", "--runs"):
        config = _read_training_config(path)
        env = (config or {}).get("env") or (config or {}).get("env_id")
        if not config or not config.get("algo") or not env:
            raise UsageError(f"--training-runs: {path}: no config.yml with algo and env")
        try:
            with np.load(path / "evaluations.npz") as data:
                timesteps = np.asarray(data["timesteps"], dtype=float).ravel()
                results = np.asarray(data["results"], dtype=float)
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise UsageError(f"--training-runs: {path}/evaluations.npz unreadable "
                             f"({type(exc).__name__}: {one_line(exc)})") from None
        if results.ndim == 1:
            results = results[:, None]
        if results.shape[0] != timesteps.size or timesteps.size == 0:
            raise UsageError(f"--training-runs: {path}/evaluations.npz: {timesteps.size} "
                             f"timesteps for {results.shape[0]} result rows")
        order = np.argsort(timesteps, kind="stable")
        agent = _agent_name(config)
        twin = next((t for t in out if (t.env, t.agent, t.seed, t.env_kwargs) == (
            env, agent, config.get("seed"), config.get("env_kwargs") or {})), None)
        if twin is not None:
            raise UsageError(f"--training-runs: {path} and {twin.path}: the same agent, env "
                             f"and seed {twin.seed} twice")
        mean_return = results.mean(axis=1) * _agents_per_episode(path, config, env)
        out.append(TrainingRun(path, env, agent, config.get("seed"),
                               config.get("env_kwargs") or {},
                               timesteps[order], mean_return[order]))
    return out


def _agents_per_episode(path: Path, config: dict, env: str) -> int:
    """Agents whose returns sum to the team's: 1 for a single-agent run."""
    if not config.get("multi_agent"):
        return 1
    kwargs = config.get("eval_env_kwargs", config.get("env_kwargs")) or {}
    try:
        return len(make_env(env, kwargs).possible_agents)
    except ValueError as exc:
        raise UsageError(f"--training-runs: {path}: {exc}") from None


def threshold_90(reference_return: float) -> float:
    """The return an agent must reach to be "within 90 % of the reference":
    ``ref - 0.1 |ref|`` (0.9 ref for a positive ref, 1.1 ref for a negative one: a return
    10 % of the reference's magnitude worse than it)."""
    return reference_return - 0.1 * abs(reference_return)


def steps_to_threshold(timesteps, values, threshold: float) -> float | None:
    """The first ``timesteps`` entry whose ``values`` entry is >= ``threshold``, or None."""
    reached = np.nonzero(np.asarray(values, dtype=float) >= threshold)[0]
    return float(np.asarray(timesteps, dtype=float)[reached[0]]) if reached.size else None

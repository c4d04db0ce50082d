"""The benchmark suite file, read and checked before any work (``sc-baselines bench``).

``load_suite`` reads the YAML and checks its shape: the keys of the suite, of each entry
and of each policy item, the type and range of every value, the env id of each entry and
every policy name against the env (an unknown env or policy, or one that does not apply to
the env, is an error naming the entry and listing the valid names). ``check_runs`` then
builds every entry's env with its keyword arguments (and resets it with the entry's seed)
and every policy with its own, so that a bad keyword argument is refused before the first
training or evaluation starts. Every refusal is a ``UsageError`` whose one-line message
starts with ``--suite: entry I (ENV)``.

A policy whose planner or env module is not installed yet is not an error: the bench lists
it as unavailable (see ``baselines.evaluation.bench``).
"""

from __future__ import annotations

import math
import re
from importlib import resources
from pathlib import Path
from typing import Any

from baselines.common.errors import UsageError, one_line
from baselines.evaluation.training_items import validate_training_item
from baselines.policies import check_policy_name, resolve_env_id

__all__ = ["ENTRY_KEYS", "POLICY_KEYS", "SUITE_KEYS", "check_runs", "load_suite",
           "validate_suite"]

SUITE_KEYS = {"name", "seed", "entries"}
ENTRY_KEYS = {"env", "label", "episodes", "seed", "env_kwargs", "metrics", "main_metric",
              "trajectory", "quick", "policies"}
POLICY_KEYS = {"name", "kwargs", "episodes", "quick"}
_TRAJECTORY_KEYS = {"x", "y", "log_y", "x_label"}
_QUICK_KEYS = {"episodes", "env_kwargs"}
_LABEL = re.compile(r"[A-Za-z0-9_.-]+")


def _is_int(value: Any, minimum: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


def _non_finite(value: Any, path: str) -> str | None:
    """The path of the first NaN or infinite number in ``value``, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return path
    if isinstance(value, dict):
        return next((p for k, v in value.items() if (p := _non_finite(v, f"{path}.{k}"))),
                    None)
    if isinstance(value, list):
        return next((p for i, v in enumerate(value) if (p := _non_finite(v, f"{path}[{i}]"))),
                    None)
    return None


def _check_keys(mapping: dict, allowed: set, where: str) -> None:
    unknown = sorted(map(str, set(mapping) - allowed))
    if unknown:
        raise UsageError(f"{where} has unknown keys {unknown}; allowed: {sorted(allowed)}")


def _check_mapping(value: Any, where: str) -> None:
    if not isinstance(value, dict):
        raise UsageError(f"{where} must be a mapping, got {value!r}")


def _check_entry_fields(entry: dict, where: str) -> None:
    for key in ("episodes",):
        if key in entry and not _is_int(entry[key], 1):
            raise UsageError(f"{where}: {key!r} must be an integer >= 1, got {entry[key]!r}")
    if "seed" in entry and not _is_int(entry["seed"], 0):
        raise UsageError(f"{where}: 'seed' must be an integer >= 0, got {entry['seed']!r}")
    if "label" in entry and not (isinstance(entry["label"], str)
                                 and _LABEL.fullmatch(entry["label"])):
        raise UsageError(f"{where}: 'label' must be a name of letters, digits, '_', '.', '-', "
                         f"got {entry['label']!r}")
    if "env_kwargs" in entry:
        _check_mapping(entry["env_kwargs"], f"{where}: 'env_kwargs'")
    if "metrics" in entry and not (isinstance(entry["metrics"], list)
                                   and all(isinstance(m, str) for m in entry["metrics"])):
        raise UsageError(f"{where}: 'metrics' must be a list of names, got {entry['metrics']!r}")
    if "main_metric" in entry and not isinstance(entry["main_metric"], str):
        raise UsageError(f"{where}: 'main_metric' must be a name, got {entry['main_metric']!r}")
    if "trajectory" in entry:
        trajectory = entry["trajectory"]
        _check_mapping(trajectory, f"{where}: 'trajectory'")
        _check_keys(trajectory, _TRAJECTORY_KEYS, f"{where}: 'trajectory'")
        for key in ("x", "y", "x_label"):
            if key in trajectory and not isinstance(trajectory[key], str):
                raise UsageError(f"{where}: 'trajectory.{key}' must be a name, got "
                                 f"{trajectory[key]!r}")
        if "log_y" in trajectory and not isinstance(trajectory["log_y"], bool):
            raise UsageError(f"{where}: 'trajectory.log_y' must be true or false, got "
                             f"{trajectory['log_y']!r}")
    if "quick" in entry:
        quick = entry["quick"]
        _check_mapping(quick, f"{where}: 'quick'")
        _check_keys(quick, _QUICK_KEYS, f"{where}: 'quick'")
        if "episodes" in quick and not _is_int(quick["episodes"], 1):
            raise UsageError(f"{where}: 'quick.episodes' must be an integer >= 1, got "
                             f"{quick['episodes']!r}")
        if "env_kwargs" in quick:
            _check_mapping(quick["env_kwargs"], f"{where}: 'quick.env_kwargs'")


def _check_policy_item(item: Any, env_id: str, where: str) -> None:
    if isinstance(item, str):
        name = item
    elif isinstance(item, dict):
        _check_keys(item, POLICY_KEYS, f"{where}: policy item {item.get('name')!r}")
        if not isinstance(item.get("name"), str):
            raise UsageError(f"{where}: policy item {item!r} needs a 'name'")
        name = item["name"]
        here = f"{where}: policy {name!r}"
        if "kwargs" in item:
            _check_mapping(item["kwargs"], f"{here}: 'kwargs'")
        if "episodes" in item and not _is_int(item["episodes"], 1):
            raise UsageError(f"{here}: 'episodes' must be an integer >= 1, got "
                             f"{item['episodes']!r}")
        if "quick" in item and not isinstance(item["quick"], bool):
            raise UsageError(f"{here}: 'quick' must be true or false, got {item['quick']!r}")
    else:
        raise UsageError(f"{where}: a policy item must be a name or a mapping, got {item!r}")
    try:
        check_policy_name(name, env_id)
    except UsageError as exc:
        raise UsageError(f"{where}: {exc}") from None


def validate_suite(suite: Any, suite_dir: Path | None) -> dict:
    """``suite`` checked (see the module docstring), training items normalised by
    ``validate_training_item`` (relative ``hyperparams`` against ``suite_dir``).

    Raises:
        UsageError: one line naming the entry and the key.
    """
    if not isinstance(suite, dict) or not isinstance(suite.get("entries"), list):
        raise UsageError("--suite: expected a mapping with a list 'entries'")
    _check_keys(suite, SUITE_KEYS, "--suite")
    if not suite["entries"]:
        raise UsageError("--suite: 'entries' is empty")
    if "name" in suite and not isinstance(suite["name"], (str, int)):
        raise UsageError(f"--suite: 'name' must be a name, got {suite['name']!r}")
    if "seed" in suite and not _is_int(suite["seed"], 0):
        raise UsageError(f"--suite: 'seed' must be an integer >= 0, got {suite['seed']!r}")
    bad = _non_finite(suite, "suite")
    if bad:
        raise UsageError(f"--suite: {bad} is not a finite number")
    for i, entry in enumerate(suite["entries"]):
        if not isinstance(entry, dict) or "env" not in entry or "policies" not in entry:
            raise UsageError(f"--suite: entry {i} needs 'env' and 'policies'")
        try:
            env_id = resolve_env_id(entry["env"])
        except UsageError as exc:
            raise UsageError(f"--suite: entry {i}: {exc}") from None
        where = f"--suite: entry {i} ({entry['env']})"
        _check_keys(entry, ENTRY_KEYS, where)
        _check_entry_fields(entry, where)
        if not isinstance(entry["policies"], list) or not entry["policies"]:
            raise UsageError(f"{where}: 'policies' must be a non-empty list")
        for j, policy in enumerate(entry["policies"]):
            if isinstance(policy, dict) and "train" in policy:
                entry["policies"][j] = validate_training_item(policy, where, suite_dir)
            else:
                _check_policy_item(policy, env_id, where)
    return suite


def load_suite(path: str | Path | None = None) -> dict:
    """The suite as a dict: ``path`` (YAML) or the packaged default, checked.

    Raises:
        UsageError: unreadable file, invalid YAML, or a malformed suite (one line).
    """
    import yaml

    try:
        if path is None:
            text = resources.files("baselines.evaluation").joinpath("bench_suite.yml").read_text()
        else:
            text = Path(path).read_text(encoding="utf-8")
        suite = yaml.safe_load(text)
    except OSError as exc:
        raise UsageError(f"--suite: cannot read {str(path)!r}: "
                         f"{exc.strerror or one_line(exc)}") from None
    except UnicodeDecodeError:
        raise UsageError(f"--suite: {str(path)!r} is not UTF-8 text") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"--suite: invalid YAML in {str(path)!r}: {one_line(exc)}") from None
    suite_dir = Path(path).parent if path is not None else Path(__file__).parent
    return validate_suite(suite, suite_dir)


def check_runs(entries: list, seed_of) -> None:
    """Build each entry's env (reset with its seed) and each runnable policy with its
    keyword arguments; ``seed_of(entry)`` gives the seed. Trained agents (their model does
    not exist yet) and unavailable runs are skipped.

    Raises:
        UsageError: ``--suite: entry LABEL (ENV): ...`` naming the bad keyword argument.
    """
    from baselines.evaluation.evaluate import make_env
    from baselines.policies import make_policy

    for entry in entries:
        where = f"--suite: entry {entry.label} ({entry.env})"
        try:
            env = make_env(entry.env, entry.env_kwargs)
            try:
                env.reset(seed=seed_of(entry))
            finally:
                env.close()
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{where}: {one_line(exc)}") from None
        for run in entry.runs:
            if run.training is not None or run.status == "unavailable":
                continue
            try:
                make_policy(run.policy, run.env, **run.policy_kwargs)
            except UsageError as exc:
                raise UsageError(f"{where}: {exc}") from None

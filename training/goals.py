"""The goal of a runs-table row (``goal:`` in results/rl/runs.yml) and whether its agent
meets it, for ``results/rl/summary.json`` (``training.summary``).

A goal is a mapping of any of

* ``max_ratio``: the agent's ``ratio_to_best_reference`` (oriented, > 1 worse) at most this;
* ``min_success_rate``: the share of its episodes that succeed, at least this (in [0, 1]);
* ``min_mean`` / ``max_mean``: ``{column: bound}``, the mean over its episodes of an
  ``episodes.csv`` column (e.g. ``targets_hit``; a True / False column counts 1 / 0, so
  ``max_mean: {satellite_lost: 0.34}`` is "at most a third of the episodes lose one") at
  least / at most the bound.

``check_goal`` returns the goal with ``met`` (true only if every clause holds; false for an
agent not evaluated yet) and ``missed``, one line per clause that does not hold with the
measured figure, so a missed goal is said where the numbers are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from baselines.common.errors import UsageError

__all__ = ["GOAL_KEYS", "check_goal", "parse_goal"]

GOAL_KEYS = ("max_ratio", "min_success_rate", "min_mean", "max_mean")


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UsageError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def parse_goal(raw, where: str) -> dict | None:
    """The checked goal of a row (None if it has none); UsageError naming the row and key."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping) or not raw:
        raise UsageError(f"{where}: 'goal' must be a non-empty mapping of "
                         f"{', '.join(GOAL_KEYS)}, got {raw!r}")
    unknown = sorted(set(raw) - set(GOAL_KEYS))
    if unknown:
        raise UsageError(f"{where}: goal: unknown key(s) {', '.join(map(repr, unknown))} "
                         f"(known: {', '.join(GOAL_KEYS)})")
    goal: dict = {}
    if "max_ratio" in raw:
        goal["max_ratio"] = _number(raw["max_ratio"], f"{where}: goal: 'max_ratio'")
        if goal["max_ratio"] <= 0:
            raise UsageError(f"{where}: goal: 'max_ratio' must be > 0, got {raw['max_ratio']!r}")
    if "min_success_rate" in raw:
        rate = _number(raw["min_success_rate"], f"{where}: goal: 'min_success_rate'")
        if not 0.0 <= rate <= 1.0:
            raise UsageError(f"{where}: goal: 'min_success_rate' must be in [0, 1], got "
                             f"{raw['min_success_rate']!r}")
        goal["min_success_rate"] = rate
    for key in ("min_mean", "max_mean"):
        if key in raw:
            bounds = raw[key]
            if not isinstance(bounds, Mapping) or not bounds:
                raise UsageError(f"{where}: goal: {key!r} must be a non-empty mapping of "
                                 f"episode columns to numbers, got {bounds!r}")
            goal[key] = {str(column): _number(bound, f"{where}: goal: {key}: {column!r}")
                         for column, bound in bounds.items()}
    return goal


def _column_mean(rows: list[dict], column: str) -> float | None:
    """Mean of a column over the rows with a finite value (True / False count as 1 / 0)."""
    values = []
    for row in rows:
        text = row.get(column, "")
        try:
            value = {"True": 1.0, "False": 0.0}[text] if text in ("True", "False") \
                else float(text)
        except ValueError:
            continue
        if math.isfinite(value):
            values.append(value)
    return sum(values) / len(values) if values else None


def check_goal(goal: dict | None, agent: dict, rows: list[dict] | None) -> dict | None:
    """``goal`` with ``met`` and ``missed`` for a summary ``agent`` entry (its ``ratio`` and
    ``success_rate``) and its evaluated episode rows (None: not evaluated)."""
    if goal is None:
        return None
    if rows is None:
        return {**goal, "met": False, "missed": ["not evaluated"]}
    missed = []
    ratio = agent.get("ratio_to_best_reference")
    if "max_ratio" in goal and (ratio is None or ratio > goal["max_ratio"]):
        shown = "none" if ratio is None else f"{ratio:.3g}"
        missed.append(f"ratio {shown} > {goal['max_ratio']:g}")
    rate = agent.get("success_rate")
    if "min_success_rate" in goal and (rate is None or rate < goal["min_success_rate"]):
        successes = round((rate or 0.0) * len(rows))
        missed.append(f"success rate {successes} / {len(rows)} < {goal['min_success_rate']:g}")
    for key, worse in (("min_mean", float.__lt__), ("max_mean", float.__gt__)):
        for column, bound in goal.get(key, {}).items():
            mean = _column_mean(rows, column)
            if mean is None or worse(mean, bound):
                sign = "<" if key == "min_mean" else ">"
                shown = "none" if mean is None else f"{mean:.4g}"
                missed.append(f"mean {column} {shown} {sign} {bound:g}")
    return {**goal, "met": not missed, "missed": missed}

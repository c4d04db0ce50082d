"""A runs-table row's goal (``training.goals``): checked before any work, and judged in the
summary with the measured figure of every clause that is not met."""

from __future__ import annotations

import math

import pytest

from baselines.common.errors import UsageError
from training.goals import check_goal, parse_goal

WHERE = "runs table: row Slew-v0"


@pytest.mark.parametrize("raw, message", [
    ({}, "'goal' must be a non-empty mapping"),
    ([1.6], "'goal' must be a non-empty mapping"),
    ({"max_ratio": 1.6, "ratio": 2}, "unknown key(s) 'ratio'"),
    ({"max_ratio": True}, "'max_ratio' must be a finite number, got True"),
    ({"max_ratio": math.nan}, "'max_ratio' must be a finite number"),
    ({"max_ratio": 0}, "'max_ratio' must be > 0"),
    ({"min_success_rate": 1.5}, "'min_success_rate' must be in [0, 1]"),
    ({"min_mean": 190}, "'min_mean' must be a non-empty mapping of episode columns"),
    ({"max_mean": {"satellite_lost": "a third"}}, "max_mean: 'satellite_lost' must be a "
                                                  "finite number"),
])
def test_bad_goals_are_refused_naming_the_row_and_key(raw, message):
    with pytest.raises(UsageError) as error:
        parse_goal(raw, WHERE)
    assert str(error.value).startswith(WHERE + ": ") and message in str(error.value)


def test_no_goal_is_none_and_numbers_become_floats():
    assert parse_goal(None, WHERE) is None and check_goal(None, {}, []) is None
    assert parse_goal({"max_ratio": 2, "min_mean": {"targets_hit": 190}}, WHERE) == {
        "max_ratio": 2.0, "min_mean": {"targets_hit": 190.0}}


def rows(**columns) -> list[dict]:
    n = len(next(iter(columns.values())))
    return [{name: str(values[i]) for name, values in columns.items()} for i in range(n)]


def test_a_goal_met_and_one_missed_with_the_measured_figures():
    goal = parse_goal({"max_ratio": 1.6, "min_success_rate": 1.0}, WHERE)
    assert check_goal(goal, {"ratio_to_best_reference": 1.6, "success_rate": 1.0},
                      rows(success=[True] * 30)) == {**goal, "met": True, "missed": []}
    judged = check_goal(goal, {"ratio_to_best_reference": 1.99, "success_rate": 29 / 30},
                        rows(success=[True] * 29 + [False]))
    assert judged["met"] is False
    assert judged["missed"] == ["ratio 1.99 > 1.6", "success rate 29 / 30 < 1"]


def test_mean_clauses_read_episode_columns_booleans_as_one_and_zero():
    goal = parse_goal({"min_mean": {"targets_hit": 190},
                       "max_mean": {"satellite_lost": 0.34}}, WHERE)
    met = check_goal(goal, {}, rows(targets_hit=[191, 190, 195],
                                    satellite_lost=[False, True, False]))
    assert met["met"] is True
    missed = check_goal(goal, {}, rows(targets_hit=[181, 183, 185],
                                       satellite_lost=[True, True, False]))
    assert missed["missed"] == ["mean targets_hit 183 < 190", "mean satellite_lost 0.6667 > 0.34"]
    absent = check_goal(goal, {}, rows(other=[1.0]))
    assert absent["missed"] == ["mean targets_hit none < 190", "mean satellite_lost none > 0.34"]


def test_a_ratio_goal_is_missed_without_a_ratio_and_before_any_evaluation():
    goal = parse_goal({"max_ratio": 10}, WHERE)
    assert check_goal(goal, {"ratio_to_best_reference": None}, rows(success=[False]))[
        "missed"] == ["ratio none > 10"]
    assert check_goal(goal, {}, None) == {**goal, "met": False, "missed": ["not evaluated"]}

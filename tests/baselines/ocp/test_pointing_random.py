"""Pointing on any task: the seeded random task of MultiTargetPointing-v0, solved by the
planner and by ``sc-baselines solve pointing --random-task``."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import sc_envs  # noqa: F401  (registers the ids)
from baselines.cli.main import main
from baselines.ocp.pointing.solve import solve_pointing
from baselines.ocp.pointing.task import random_pointing_task


def _strict_json(text: str) -> dict:
    def refuse(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("seed", [0, 7])
def test_random_task_is_the_one_the_env_draws_at_reset(seed):
    env = gym.make("sc_envs/MultiTargetPointing-v0", task="random")
    env.reset(seed=seed)
    reference = env.unwrapped.reference_problem()
    drawn = random_pointing_task(seed)
    np.testing.assert_array_equal(drawn.task.targets.q_mask, reference.node_targets.q_mask)
    mask = reference.node_targets.q_mask
    # Same attitudes (the planner's task sign-aligns consecutive targets: q and -q agree).
    dots = np.abs(np.sum(drawn.task.targets.q_desired[mask]
                         * reference.node_targets.q_desired[mask], axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)
    np.testing.assert_allclose(drawn.task.x_initial, reference.initial_state, atol=1e-15)
    assert drawn.task.t_f_s == pytest.approx(float(reference.node_times_s[-1]))
    env.close()


def test_different_seeds_draw_different_tasks():
    a, b = random_pointing_task(1), random_pointing_task(2)
    assert not np.array_equal(a.task.targets.q_mask, b.task.targets.q_mask)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_random_task_refuses_bad_seeds(seed):
    with pytest.raises(ValueError, match="seed"):
        random_pointing_task(seed)


@pytest.mark.parametrize("initial_rates", ["slerp", "zero"])
def test_first_two_minutes_of_a_random_task_meet_table_3_5_tolerances(initial_rates):
    drawn = random_pointing_task(3)
    task = drawn.task.first_nodes(121)
    assert task.targets.q_mask.any()
    r = solve_pointing(task=task, initial_rates=initial_rates)
    assert r.converged, r.scp.message
    assert r.metrics["q_err_max"] <= 0.01 and r.metrics["q_err_avg"] <= 0.002
    assert r.scp.max_defect <= 1e-3


def test_first_nodes_keeps_the_node_spacing():
    task = random_pointing_task(0).task
    short = task.first_nodes(61)
    assert short.nodes == 61 and short.t_f_s == pytest.approx(60.0)
    np.testing.assert_array_equal(short.targets.q_mask, task.targets.q_mask[:61])
    with pytest.raises(ValueError, match="nodes"):
        task.first_nodes(2)


def test_cli_solves_a_random_task(capsys):
    code = main(["solve", "pointing", "--random-task", "3", "--nodes", "121", "--json"])
    captured = capsys.readouterr()
    record = _strict_json(captured.out)
    assert code == 0, captured.err
    assert record["scenario"] == "random-task 3" and record["converged"]
    assert record["initial_rates"] == "slerp" and record["nodes"] == 121
    assert record["q_err_max"] <= 0.01
    assert record["n_targets"] == int(random_pointing_task(3).task.targets.q_mask[:121].sum())


@pytest.mark.slow
def test_full_random_task_converges():
    r = solve_pointing(task=random_pointing_task(11).task)
    assert r.converged, r.scp.message
    assert r.metrics["q_err_max"] <= 0.01 and r.metrics["q_err_avg"] <= 0.002

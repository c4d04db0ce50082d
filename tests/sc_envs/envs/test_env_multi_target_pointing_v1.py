"""Tests of ``sc_envs/MultiTargetPointing-v1``: the goal-conditioned observation against an
independent computation (scipy rotations, the pass' lines of sight), its bounds, the energy
term against a hand-computed wheel energy, the end at the last target window, v0's reward
and task under v1, and the option errors. The registry contract (API checkers, determinism,
vector equals single, pickling) is ``tests/test_env_contract.py``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.envs.multi_target_pointing import core, goal
from sc_envs.envs.multi_target_pointing.env import MultiTargetPointingEnv
from sc_envs.envs.multi_target_pointing.env_v1 import MultiTargetPointingV1Env
from sc_envs.spacecraft import AgileImager

V0, V1 = "sc_envs/MultiTargetPointing-v0", "sc_envs/MultiTargetPointing-v1"
VEHICLE = AgileImager()
TASK = core.default_task()
NODES = np.asarray(TASK.schedule.nodes)
LAST_NODE = int(NODES[-1])


def sight_in_body(q_body_to_inertial, target: int) -> np.ndarray:
    """Unit line of sight from the satellite to target's ground point at its node, in the
    body frame of ``q``: scipy's rotation (scalar-last) and the pass' positions."""
    node = NODES[target]
    region = TASK.schedule.region[target]
    row, col = TASK.schedule.grid_index[target]
    point = TASK.scenario.points_eci_m(node)[region, row, col]
    sight = point - TASK.scenario.r_eci_m[node]
    sight /= np.linalg.norm(sight)
    return Rotation.from_quat(q_body_to_inertial).inv().apply(sight)


def error_vector(q_body_to_inertial, target: int) -> np.ndarray:
    """q_e,v of q_e = q̄^+ ⊗ q (2.65) from scipy: R(q_e) = R(q̄)^T R(q), sign q_e,s >= 0."""
    q_bar = Rotation.from_matrix(TASK.schedule.attitude_matrix[target])
    q_e = (q_bar.inv() * Rotation.from_quat(q_body_to_inertial)).as_quat()
    return q_e[:3] * (1.0 if q_e[3] >= 0 else -1.0)


def target_blocks(obs: np.ndarray, k: int) -> list[tuple]:
    """(q_e,v, b_B, time, exists) of targets 1..K from the table's layout."""
    blocks = [(obs[0:3], obs[3:6], obs[13], 1.0 - obs[17])]
    for j in range(1, k):
        s = 18 + 8 * (j - 1)
        blocks.append((obs[s:s + 3], obs[s + 3:s + 6], obs[s + 6], obs[s + 7]))
    return blocks


def check_goal_entries(obs, q, node: int, k: int) -> None:
    upcoming = int(np.searchsorted(NODES, node, side="right"))
    for j, (e_v, b, time, exists) in enumerate(target_blocks(obs, k)):
        target = upcoming + j
        if target >= NODES.size:
            assert exists == 0.0 and time == 0.0
            assert not e_v.any() and not b.any()
            continue
        assert exists == 1.0
        np.testing.assert_allclose(b, sight_in_body(q, target), atol=2e-6)
        np.testing.assert_allclose(e_v, error_vector(q, target), atol=2e-6)
        assert time == pytest.approx(min((NODES[target] - node) / 60.0, 1.0), abs=1e-6)
    assert obs[17] == float(upcoming >= NODES.size)


def test_observed_targets_match_an_independent_computation():
    """Random torques turn the body; at every step the K = 3 blocks are the scipy lines of
    sight and error rotations of the next three targets, with their times."""
    env = gym.make(V1, observed_targets=3)
    env.action_space.seed(1)
    obs, _ = env.reset(seed=0)
    node = 0
    while True:
        if node % 7 == 0 or node >= LAST_NODE - 3:
            check_goal_entries(obs, env.unwrapped.physical_state()[:4], node, 3)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        node += 1
        if terminated or truncated:
            break
    check_goal_entries(obs, env.unwrapped.physical_state()[:4], node, 3)


def test_observation_layout_size_and_bounds():
    for k, size in ((1, 18), (4, 42), (32, 266)):
        env = MultiTargetPointingV1Env(observed_targets=k)
        assert env.observation_space.shape == (size,)
        low, high = env.observation_space.low, env.observation_space.high
        assert (high == 1.0).all()
        assert (low[:13] == -1.0).all() and (low[13:18] == 0.0).all()
        for j in range(1, k):
            s = 18 + 8 * (j - 1)
            assert (low[s:s + 6] == -1.0).all() and (low[s + 6:s + 8] == 0.0).all()
    env = gym.make(V1, task="random", initial_attitude_error_deg=90.0)
    env.action_space.seed(2)
    obs, _ = env.reset(seed=3)
    while True:
        assert env.observation_space.contains(obs)
        for _, b, _, exists in target_blocks(obs, 4):  # unit vectors, or 0 when absent
            assert np.linalg.norm(b) == pytest.approx(exists, abs=1e-6)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break


def test_energy_term_is_the_hand_computed_wheel_energy():
    """From rest, wheel 1 at +0.06 N m for 1 s: ρ_1 = 0.06 N m s, E = ρ_1² / (2 J_r); the v1
    reward is v0's minus w_E E (v0 pays no energy)."""
    weight = 2e-3
    v0 = gym.make(V0)
    v1 = gym.make(V1, energy_weight_per_J=weight)
    v0.reset(seed=0)
    v1.reset(seed=0)
    action = np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32)
    _, r0, *_, info0 = v0.step(action)
    _, r1, *_, info1 = v1.step(action)
    energy = 0.06**2 / (2.0 * VEHICLE.rotor_inertia_kg_m2)
    assert info1["energy_J"] == pytest.approx(energy, rel=1e-9)
    assert r1 - r0 == pytest.approx(-weight * energy, rel=1e-6)
    assert info1["objective"] == info0["objective"]


def test_with_zero_energy_weight_v1_pays_v0s_rewards_and_metrics_until_its_end():
    v0 = gym.make(V0, inertia_mismatch="thesis")
    v1 = gym.make(V1, inertia_mismatch="thesis", energy_weight_per_J=0.0)
    rng = np.random.default_rng(4)
    v0.reset(seed=0)
    v1.reset(seed=0)
    for _ in range(LAST_NODE + 1):
        action = rng.uniform(-1.0, 1.0, 4)
        _, r0, term0, trunc0, info0 = v0.step(action)
        _, r1, term1, trunc1, info1 = v1.step(action)
        assert r1 == r0
        np.testing.assert_array_equal(v0.unwrapped.physical_state(),
                                      v1.unwrapped.physical_state())
        for key in ("targets_hit", "q_e_avg", "q_e_max", "energy_J", "objective"):
            assert info1[key] == info0[key]
    assert term1 and not trunc1 and not (term0 or trunc0)


def test_episode_terminates_when_the_last_target_window_closes():
    """Default pass: last observation at 578 s, its rate window closes at 579 s."""
    assert LAST_NODE == 578
    env = gym.make(V1)
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
        steps += 1
    assert (steps, terminated, truncated) == (LAST_NODE + 1, True, False)
    assert info["time_s"] == LAST_NODE + 1.0
    assert info["targets_passed"] == info["targets_total"] == 198
    assert info["is_success"] is False
    with pytest.raises(RuntimeError, match=r"MultiTargetPointing-v1: the episode ended at "
                                           r"t = 579 s \(terminated\); call reset"):
        env.unwrapped.step(np.zeros(4))


@pytest.mark.parametrize("seed", [0, 5])
def test_random_task_ends_at_its_last_rate_or_attitude_node(seed):
    env = MultiTargetPointingV1Env(task="random")
    env.reset(seed=seed)
    targets = env.reference_problem().node_targets
    last = int(np.flatnonzero(targets.q_mask | targets.omega_mask)[-1])
    steps = 0
    while True:
        *_, terminated, truncated, info = env.step(np.zeros(4))
        steps += 1
        if terminated or truncated:
            break
    assert (steps, terminated, truncated) == (last, True, False)
    assert info["targets_passed"] == info["targets_total"]


def test_v0_is_unchanged_by_v1():
    env = MultiTargetPointingEnv()
    obs, _ = env.reset(seed=0)
    assert obs.shape == (18,)
    assert env._energy_weight_per_J == 0.0 and not env._terminates_at_last_target
    steps = 0
    while True:
        obs, _, terminated, truncated, _ = env.step(np.zeros(4))
        steps += 1
        if terminated or truncated:
            break
    assert (steps, terminated, truncated) == (600, False, True)
    # After the last target v0 still shows it (no none-left entry, times 0).
    assert obs[13] == obs[14] == 0.0 and obs[17] == 1.0


@pytest.mark.parametrize(("options", "message"), [
    ({"observed_targets": 0}, r"option 'observed_targets' must be an integer in \[1, 32\], "
                              r"got 0"),
    ({"observed_targets": 33}, r"option 'observed_targets' must be an integer .*, got 33"),
    ({"observed_targets": 2.0}, r"option 'observed_targets' must be an integer .*, got 2.0"),
    ({"observed_targets": True}, r"option 'observed_targets' must be an integer .*, got True"),
    ({"energy_weight_per_J": -1e-3}, r"option 'energy_weight_per_J' must be a weight in "
                                     r"\[0, 1e6\]"),
    ({"energy_weight_per_J": float("nan")}, r"option 'energy_weight_per_J' must be a "),
    ({"energy_weight_per_J": 1e7}, r"option 'energy_weight_per_J' must be a weight"),
    ({"gamma": 0.0}, r"option 'gamma' must be a weight"),
    ({"observed": 3}, r"unknown option\(s\) \['observed'\]"),
])
def test_option_errors_name_v1_and_the_option(options, message):
    with pytest.raises(ValueError, match=r"^MultiTargetPointing-v1: " + message):
        MultiTargetPointingV1Env(**options)


def test_v0_refuses_v1s_options_and_reset_errors_name_v1():
    with pytest.raises(ValueError, match=r"^MultiTargetPointing-v0: unknown option\(s\) "
                                         r"\['observed_targets'\]"):
        MultiTargetPointingEnv(observed_targets=4)
    with pytest.raises(ValueError, match=r"^MultiTargetPointing-v1: option 'task' must be"):
        MultiTargetPointingV1Env().reset(seed=0, options={"task": "hard"})


def test_goal_table_rows_are_the_schedule():
    table = goal.goal_table(TASK, 2)
    assert table.end_node == LAST_NODE + 1 and len(table.rows) == TASK.n_nodes
    row = np.asarray(table.rows[NODES[0]])  # at the first observation: targets 2 and 3 next
    np.testing.assert_array_equal(row[0:4], TASK.schedule.attitude_quat[1])
    np.testing.assert_array_equal(row[4:7], TASK.schedule.attitude_matrix[1][:, 2])
    assert row[7] == (NODES[1] - NODES[0]) / 60.0 and row[8] == 1.0
    assert row[17] == 1.0 and row[18] == 1.0 and row[20] == 1.0 / NODES.size
    assert row[-1] == 0.0
    last = np.asarray(table.rows[LAST_NODE])
    assert (last[8], last[17], last[-1]) == (0.0, 0.0, 1.0)


def test_vector_env_builds_each_random_tasks_goal_table_once(monkeypatch):
    """40 random tasks (more than ``goal_table``'s own cache of 32): one table per task at
    the reset, none rebuilt by a step without an episode end, one per autoreset task."""
    calls = []
    built = goal.goal_table.__wrapped__

    def counting(task, k):
        calls.append(id(task))
        return built(task, k)

    monkeypatch.setattr(goal, "goal_table", counting)
    n = 40
    env = gym.make_vec("sc_envs/MultiTargetPointing-v1", num_envs=n,
                       vectorization_mode="vector_entry_point", task="random")
    env.reset(seed=0)
    assert len(calls) == len(set(calls)) == n
    env.step(np.zeros((n, 4), dtype=np.float32))
    assert len(calls) == n
    env.reset(seed=1, options={"reset_mask": np.arange(n) < 3})
    assert len(calls) == n + 3
    env.close()

"""Natively batched ``MultiTargetPointing-v1``: the v0 batch (``multi_target_pointing.vector``)
with v1's observation (``multi_target_pointing.goal`` on (num_envs,) arrays), energy term
and termination at the last target window; sub-environment i seeded with ``seed + i``
reproduces ``MultiTargetPointingV1Env`` seeded with ``seed + i`` bit for bit, as v0's does.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sc_envs.dynamics.gyrostat import ARRAY_OPS, N_WHEELS
from sc_envs.envs.multi_target_pointing import goal
from sc_envs.envs.multi_target_pointing.params import ENV_NAME_V1, make_v1_params
from sc_envs.envs.multi_target_pointing.vector import MultiTargetPointingVectorEnv

__all__ = ["MultiTargetPointingV1VectorEnv"]


class MultiTargetPointingV1VectorEnv(MultiTargetPointingVectorEnv):
    """``num_envs`` independent ``MultiTargetPointing-v1`` episodes in one numpy batch.

    Arguments, spaces, infos, seeding and reset options as ``MultiTargetPointingVectorEnv``
    (v0), with v1's options (``observed_targets``, ``energy_weight_per_J``) and observation;
    a sub-environment terminates at its task's last target window (autoreset on the next
    step, as Gymnasium's ``NEXT_STEP``).
    """

    env_name = ENV_NAME_V1
    make_params = staticmethod(make_v1_params)
    _terminates_at_last_target = True

    def __init__(self, num_envs: int, max_episode_steps: int = 600, render_mode=None,
                 **options) -> None:
        super().__init__(num_envs, max_episode_steps, render_mode, **options)
        self._energy_weight_per_J = self.params.energy_weight_per_J

    @staticmethod
    def _bytes_per_env(params) -> float:
        """v0's estimate plus, with ``task="random"``, each task's goal rows (601 nodes x
        (9 K + 4) float64, twice: the table and its stack)."""
        rows = 2 * 601 * (goal.TARGET_COLUMNS * params.observed_targets + 4) * 8
        return (MultiTargetPointingVectorEnv._bytes_per_env(params)
                + (rows if params.task == "random" else 0))

    @staticmethod
    def _single_spaces(params):
        low, high = goal.goal_observation_bounds(params.observed_targets)
        return (gym.spaces.Box(-1.0, 1.0, (N_WHEELS,), np.float32),
                gym.spaces.Box(low, high, dtype=np.float32))

    def _goal_of(self, task) -> goal.GoalTable:
        """The ``GoalTable`` of a task in use, built once per task object: ``goal_table``'s
        own cache holds 32, fewer than the random tasks of a large batch."""
        cache = self.__dict__.setdefault("_goal_cache", {})
        entry = cache.get(id(task))
        if entry is None or entry[0] is not task:
            entry = cache[id(task)] = (task, goal.goal_table(task, self.params.observed_targets))
        return entry[1]

    def _task_end_node(self, task) -> int:
        return self._goal_of(task).end_node

    def _refresh_tables(self) -> list:
        tasks = super()._refresh_tables()
        tables = [self._goal_of(t) for t in tasks]
        self._goal_cache = {id(t): (t, table) for t, table in zip(tasks, tables)}  # in use only
        self._goal_table = np.stack([table.table for table in tables])
        return tasks

    def _observation_components(self, node) -> list:
        k = self.params.observed_targets
        rows = list(self._goal_table[self._task_index, node].T)
        return goal.goal_observation_components(self._state, rows, k, self._rate_scale_inv,
                                                self._rho_max_inv, ARRAY_OPS)

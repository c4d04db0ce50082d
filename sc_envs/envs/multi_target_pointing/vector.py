"""Natively batched ``MultiTargetPointing-v0``: ``num_envs`` pointing episodes stepped at once.

The core functions that ``MultiTargetPointingEnv`` runs on floats run here on (num_envs,)
arrays, in the same order, so sub-environment i seeded with ``seed + i`` reproduces the
single env seeded with ``seed + i`` step for step, bit for bit (observations, rewards,
flags and infos; ``pointing_error_deg`` may differ by an ulp between ``math.asin`` and
``np.arcsin``). All sub-environments share the default schedule (one lookup table), or with
``task="random"`` each draws its own at its resets (0.2-0.5 s per new schedule).
Seeding, reset masks, autoreset (Gymnasium's ``NEXT_STEP``, with the constructor's ``task``
and ``initial_attitude_error_deg``), truncation after ``max_episode_steps`` (600 = the
window) and the info masks are those of ``sc_envs.envs._vector``.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np

from sc_envs.dynamics.gyrostat import ARRAY_OPS, N_STATE, N_WHEELS
from sc_envs.envs._vector import VectorEnvBase, clip_unit_batch
from sc_envs.envs.multi_target_pointing import core
from sc_envs.envs.multi_target_pointing.env import observation_space_bounds
from sc_envs.envs.multi_target_pointing.params import (
    CONTROL_STEP_S,
    ENV_NAME,
    RESET_OPTIONS,
    WINDOW_S,
    make_params,
    parse_reset_options,
)
from sc_envs.spacecraft import THESIS_MISMATCH_INERTIA_KG_M2

__all__ = ["MultiTargetPointingVectorEnv"]

_OPS = ARRAY_OPS
# Episode metric accumulators, as in the single env: passed, hits, Σ e_q, max e_q,
# Σ e_ω and max e_ω at the observations, number, Σ and max of e_ω at the rate nodes.
_N_METRICS = 9
#: Control steps of the window (600); the episode ends there.
_WINDOW_STEPS = round(WINDOW_S / CONTROL_STEP_S)
#: Memory per sub-environment, measured (tracemalloc peak over reset and steps: 2.1 KiB),
#: with margin, and per random task (a built schedule holds about 1.1 MB) [bytes].
_BYTES_PER_ENV = 4096
_BYTES_PER_RANDOM_TASK = 1.5e6


class MultiTargetPointingVectorEnv(VectorEnvBase):
    """``num_envs`` independent ``MultiTargetPointing-v0`` episodes in one numpy batch.

    Args:
        num_envs: number of sub-environments, >= 1 (refused if the estimated memory, about
            4 KiB each plus 1.5 MB each with ``task="random"``, exceeds what is available).
        max_episode_steps: truncation length, in [1, 600] (600 = the 10-minute window at
            1 s, where every episode ends).
        render_mode: only None (render one episode with ``MultiTargetPointingEnv``).
        **options: the single env's options (see ``PointingParams``), shared by all.

    Spaces: ``single_action_space`` Box(-1, 1, (4,)) and ``single_observation_space`` as
    in the single env; ``action_space`` and ``observation_space`` are their batches.
    ``infos`` carries the single env's keys as (num_envs, ...) arrays, each with its
    ``_key`` mask (all true). ``reset(options=...)`` accepts the single env's keys ("task",
    "initial_attitude_error_deg", applied to every reset sub-environment) and "reset_mask"
    (a bool array (num_envs,), all true on the first reset); ``seed`` is None, an integer
    s >= 0 (sub-environment i gets s + i) or num_envs such seeds. Actions: a real
    (num_envs, 4) array-like; NaN or inf in a stepping sub-environment raises
    ``ValueError``.
    """

    env_name = ENV_NAME
    reset_option_keys = RESET_OPTIONS
    info_keys = (
        "time_s", "pointing_error_deg", "observed", "observation_error", "rate_norm_rad_s",
        "wheel_momentum_margin_Nms", "power_W", "action_clipped", "action_clipped_total",
        "wheel_saturation", "targets_total", "targets_passed", "targets_hit", "q_e_max",
        "q_e_avg", "omega_e_max_rad_s", "omega_e_avg_rad_s", "omega_e_max_rate_nodes_rad_s",
        "omega_e_avg_rate_nodes_rad_s", "energy_J", "objective", "is_success",
    )
    step_info_dtypes: ClassVar[dict] = {"power_W": np.float64, "action_clipped": np.int64,
                                        "observed": np.bool_, "observation_error": np.float64}
    make_params = staticmethod(make_params)
    #: v1's hooks, as ``MultiTargetPointingEnv``'s (v0: no energy term, truncation at t_f).
    _energy_weight_per_J = 0.0
    _terminates_at_last_target = False

    def __init__(self, num_envs: int, max_episode_steps: int = 600, render_mode=None,
                 **options) -> None:
        super().__init__(num_envs, max_episode_steps, render_mode, options,
                         max_episode_steps_high=_WINDOW_STEPS)
        n, p = self.num_envs, self.params
        w_q, w_w = p.weights
        self._rate_weight = w_w / w_q
        self._effort_weight = (p.rho * CONTROL_STEP_S
                               / (w_q * p.torque_unit_Nm * p.torque_unit_Nm))
        self._rate_scale_inv = tuple((1.0 / p.rate_bound_rad_s).tolist())
        self._rho_max_inv = 1.0 / p.vehicle.wheel_momentum_max_Nms
        if p.inertia_mismatch == "thesis":
            self._coefficients = p.coefficients(
                p.vehicle.with_inertia(THESIS_MISMATCH_INERTIA_KG_M2))
        else:
            self._coefficients = p.coefficients()
        nominal = self._coefficients
        # A random mismatch gives each sub-environment its own J̃: (n,) arrays per entry.
        self._per_env_inertia = isinstance(p.inertia_mismatch, float) and p.inertia_mismatch > 0
        if self._per_env_inertia:
            self._inertia = [np.full(n, v) for v in nominal.inertia]
            self._inertia_inv = [np.full(n, v) for v in nominal.inertia_inv]
        self._disturbance = [np.zeros(n) for _ in range(3)] if p.has_disturbance else None
        self._tasks: list = [None] * n
        self._state = [np.zeros(n) for _ in range(N_STATE)]
        self._node = np.zeros(n, dtype=np.int64)
        self._energy_J = np.zeros(n)
        self._clipped_total = np.zeros(n, dtype=np.int64)
        self._objective = np.zeros(n)
        self._pending = np.zeros(n)
        self._metrics = [np.zeros(n) for _ in range(_N_METRICS)]

    # ---- the hooks of VectorEnvBase --------------------------------------------------

    @staticmethod
    def _bytes_per_env(params) -> float:
        return _BYTES_PER_ENV + (_BYTES_PER_RANDOM_TASK if params.task == "random" else 0)

    @staticmethod
    def _single_spaces(params):
        low, high = observation_space_bounds()
        return (gym.spaces.Box(-1.0, 1.0, (N_WHEELS,), np.float32),
                gym.spaces.Box(low, high, dtype=np.float32))

    def _episode_options(self, options: dict) -> tuple[str, float]:
        return parse_reset_options(options, self.params)

    def _start_episodes(self, indices, episode) -> dict:
        task_name, error_deg = episode
        self._reset_rows(indices, task_name, error_deg)
        observed, obs_error = self._reset_costs(indices)
        return {"observed": observed, "observation_error": obs_error}

    def _advance(self, actions):
        n, p = self.num_envs, self.params
        actions, clipped = clip_unit_batch(actions)
        torque = list((p.vehicle.wheel_torque_max_Nm * actions).T.copy())
        self._state, energy = core.control_step(self._state, torque, self._step_coefficients(),
                                                self._disturbance, _OPS)
        self._node += 1
        self._energy_J += energy
        self._clipped_total += clipped
        t1, t2, t3, t4 = torque
        effort = self._effort_weight * (t1 * t1 + t2 * t2 + t3 * t3 + t4 * t4)
        node_cost, observed, obs_error = self._node_costs(np.ones(n, dtype=bool))
        self._objective += node_cost + effort
        rewards = -(self._pending + node_cost + effort + self._energy_weight_per_J * energy)
        self._pending[:] = 0.0
        ended = self._node >= self._end_node
        terminated = ended & self._terminates_at_last_target
        step_info = {"power_W": energy / CONTROL_STEP_S, "action_clipped": clipped,
                     "observed": observed, "observation_error": obs_error}
        return rewards, terminated, ended & ~terminated, step_info

    # ---- helpers ---------------------------------------------------------------------

    def _step_coefficients(self):
        if not self._per_env_inertia:
            return self._coefficients
        return self._coefficients._replace(inertia=tuple(self._inertia),
                                           inertia_inv=tuple(self._inertia_inv))

    def _reset_rows(self, indices, task_name: str, error_deg: float) -> None:
        """New episodes in the given rows, drawing from each row's generator as the single
        env's ``reset`` does."""
        p = self.params
        for i in indices:
            setup = core.sample_episode(self._env_rngs[i], p, task_name, error_deg)
            self._tasks[i] = setup.task
            for component, value in zip(self._state, setup.initial_state):
                component[i] = value
            if self._per_env_inertia:
                c = self._coefficients if setup.true_inertia_kg_m2 is None else (
                    p.coefficients(p.vehicle.with_inertia(setup.true_inertia_kg_m2)))
                for arrays, values in ((self._inertia, c.inertia),
                                       (self._inertia_inv, c.inertia_inv)):
                    for array, value in zip(arrays, values):
                        array[i] = value
            if self._disturbance is not None:
                for array, value in zip(self._disturbance, setup.disturbance_Nm):
                    array[i] = value
        for counter in (self._node, self._energy_J, self._clipped_total, self._objective,
                        self._pending, *self._metrics):
            counter[indices] = 0
        self._refresh_tables()

    def _refresh_tables(self) -> list:
        """Stack the lookup rows of the distinct tasks in use (returned); ``_task_index``
        maps rows to them."""
        unique: dict[int, int] = {}
        tasks = []
        index = np.empty(self.num_envs, dtype=np.int64)
        for i, task in enumerate(self._tasks):
            if task is None:
                task = core.default_task()
            slot = unique.get(id(task))
            if slot is None:
                slot = unique[id(task)] = len(tasks)
                tasks.append(task)
            index[i] = slot
        n_nodes = {t.n_nodes for t in tasks}
        if len(n_nodes) != 1:
            raise ValueError(f"{self.env_name}: tasks of different lengths {n_nodes}")
        self._n_nodes = n_nodes.pop()
        self._task_index = index
        self._obs_table = np.stack([t.obs_table for t in tasks])
        self._cost_table = np.stack([t.cost_table for t in tasks])
        self._targets_total = np.array([t.n_observations for t in tasks])[index]
        self._end_node = np.array([self._task_end_node(t) for t in tasks])[index]
        return tasks

    def _task_end_node(self, task) -> int:
        """The node where an episode of ``task`` ends: t_f, the window's last."""
        return task.n_nodes - 1

    def _observation_components(self, node) -> list:
        """The observation entries of every row at its node (v1 overrides)."""
        rows = list(self._obs_table[self._task_index, node].T)
        return core.observation_components(self._state, rows, self._rate_scale_inv,
                                           self._rho_max_inv, _OPS)

    def _reset_costs(self, indices):
        """Node-0 terms of freshly reset rows, paid with their first step."""
        rows = np.zeros(self.num_envs, dtype=bool)
        rows[indices] = True
        cost, observed, obs_error = self._node_costs(rows)
        self._pending[indices] = cost[indices]
        self._objective[indices] = cost[indices]
        return observed, obs_error

    def _node_costs(self, rows):
        """Attitude and rate terms (divided by w_q) at each row's node; updates the metrics
        of the selected rows, as ``MultiTargetPointingEnv._node_cost``."""
        node = self._node
        valid = rows & (node < self._n_nodes)
        cost_rows = self._cost_table[self._task_index, np.minimum(node, self._n_nodes - 1)]
        cols = list(cost_rows.T)
        has_q = valid & (cols[0] > 0.0)
        has_w = valid & (cols[5] > 0.0)
        e_w = core.rate_error(self._state, cols[6:9], _OPS)
        e_q = core.pointing_error(self._state, cols[1:5], _OPS)
        cost = np.where(has_w, 0.0 + self._rate_weight * e_w, 0.0)
        cost = np.where(has_q, cost + e_q, cost)
        m = self._metrics
        m[6] = np.where(has_w, m[6] + 1, m[6])
        m[7] = np.where(has_w, m[7] + e_w, m[7])
        m[8] = np.where(has_w, np.maximum(m[8], e_w), m[8])
        hit = e_q <= self.params.hit_tolerance
        m[0] = np.where(has_q, m[0] + 1, m[0])
        m[1] = np.where(has_q & hit, m[1] + 1, m[1])
        m[2] = np.where(has_q, m[2] + e_q, m[2])
        m[3] = np.where(has_q, np.maximum(m[3], e_q), m[3])
        m[4] = np.where(has_q, m[4] + e_w, m[4])
        m[5] = np.where(has_q, np.maximum(m[5], e_w), m[5])
        return cost, has_q, np.where(has_q, e_q, 0.0)

    def _observations_and_infos(self, step_info: dict):
        state = self._state
        node = np.minimum(self._node, self._n_nodes - 1)
        comps = self._observation_components(node)
        rho_max = self.params.vehicle.wheel_momentum_max_Nms
        rho_abs = np.abs(np.stack(state[7:], axis=1))
        w1, w2, w3 = state[4:7]
        m = self._metrics
        passed, n_rate = m[0], m[6]
        sin_half = np.sqrt(comps[0] * comps[0] + comps[1] * comps[1] + comps[2] * comps[2])
        safe_passed, safe_rate = np.maximum(passed, 1.0), np.maximum(n_rate, 1.0)
        at_end = self._node >= self._end_node
        values = {
            "time_s": self._node * CONTROL_STEP_S,
            "pointing_error_deg": np.degrees(2.0 * np.arcsin(np.minimum(sin_half, 1.0))),
            "observed": np.array(step_info["observed"], dtype=bool),
            "observation_error": np.array(step_info["observation_error"], dtype=np.float64),
            "rate_norm_rad_s": np.sqrt(w1 * w1 + w2 * w2 + w3 * w3),
            "wheel_momentum_margin_Nms": rho_max - rho_abs.max(axis=1),
            "power_W": np.array(step_info["power_W"], dtype=np.float64),
            "action_clipped": np.array(step_info["action_clipped"], dtype=np.int64),
            "action_clipped_total": self._clipped_total.copy(),
            "wheel_saturation": rho_abs >= rho_max,
            "targets_total": self._targets_total.copy(),
            "targets_passed": passed.astype(np.int64),
            "targets_hit": m[1].astype(np.int64),
            "q_e_max": m[3].copy(),
            "q_e_avg": np.where(passed > 0, m[2] / safe_passed, 0.0),
            "omega_e_max_rad_s": m[5].copy(),
            "omega_e_avg_rad_s": np.where(passed > 0, m[4] / safe_passed, 0.0),
            "omega_e_max_rate_nodes_rad_s": m[8].copy(),
            "omega_e_avg_rate_nodes_rad_s": np.where(n_rate > 0, m[7] / safe_rate, 0.0),
            "energy_J": self._energy_J.copy(),
            "objective": self._objective * self.params.weights[0],
            "is_success": at_end & (m[1] == self._targets_total),
        }
        return np.stack(comps, axis=1).astype(np.float32), values

"""Natively batched ``Slew-v0``: ``num_envs`` slews stepped at once in numpy.

The same core functions as ``SlewEnv`` run on (num_envs,) arrays instead of floats, in the
same order, so sub-environment i seeded with ``seed + i`` reproduces ``SlewEnv`` seeded with
``seed + i`` step for step, bit for bit (observations, rewards, flags and infos, except that
the attitude error in ``info`` may differ by an ulp between ``math.atan2`` and
``np.arctan2``). Seeding, reset masks, autoreset (Gymnasium's ``NEXT_STEP``), truncation
after ``max_episode_steps`` and the info masks are those of ``sc_envs.envs._vector``.
"""

from __future__ import annotations

import math
from typing import ClassVar

import gymnasium as gym
import numpy as np

from sc_envs.dynamics.quaternion import axis_angle_to_quat
from sc_envs.envs._vector import VectorEnvBase, clip_unit_batch
from sc_envs.envs.slew import core
from sc_envs.envs.slew.env import observation_space_bounds
from sc_envs.envs.slew.params import ENV_NAME, RESET_OPTIONS, make_params, parse_reset_options

__all__ = ["SlewVectorEnv"]

#: Memory per sub-environment, measured (tracemalloc peak over reset and steps: 1.8 KiB),
#: with margin [bytes].
_BYTES_PER_ENV = 4096


class SlewVectorEnv(VectorEnvBase):
    """``num_envs`` independent ``Slew-v0`` episodes in one numpy batch.

    Args:
        num_envs: number of sub-environments, >= 1.
        max_episode_steps: truncation length (240 = 120 s at 0.5 s steps), >= 1.
        render_mode: only None (render one episode with ``SlewEnv``).
        **options: the ``SlewEnv`` options (see ``SlewParams``), shared by all.

    Spaces: ``single_action_space`` Box(-1, 1, (4,)) and ``single_observation_space`` as
    in ``SlewEnv``; ``action_space`` and ``observation_space`` are their batches. ``infos``
    carries the ``SlewEnv`` keys as (num_envs, ...) arrays, each with its ``_key`` mask
    (all true). ``reset(options=...)`` accepts the ``SlewEnv`` keys ("axis", "angle_deg",
    applied to every reset sub-environment) and "reset_mask" (a bool array (num_envs,),
    all true on the first reset); ``seed`` is None, an integer s >= 0 (sub-environment i
    gets s + i) or num_envs such seeds. Actions: a real (num_envs, 4) array-like; NaN or
    inf in a stepping sub-environment raises ``ValueError``. A ``num_envs`` whose estimated
    memory exceeds the available memory is refused.
    """

    env_name = ENV_NAME
    reset_option_keys = RESET_OPTIONS
    info_keys = (
        "attitude_error_deg", "rate_norm_rad_s", "wheel_momentum_margin_Nms", "power_W",
        "action_clipped", "action_clipped_total", "wheel_saturation", "target_angle_deg",
        "final_time_s", "energy_J", "is_success",
    )
    step_info_dtypes: ClassVar[dict] = {"power_W": np.float64, "action_clipped": np.int64,
                                        "is_success": np.bool_}
    make_params = staticmethod(make_params)

    def __init__(self, num_envs: int, max_episode_steps: int = 240, render_mode=None,
                 **options) -> None:
        super().__init__(num_envs, max_episode_steps, render_mode, options)
        n = self.num_envs
        self._state = [np.zeros(n) for _ in range(core.N_STATE)]
        self._elapsed_s = np.zeros(n)
        self._energy_J = np.zeros(n)
        self._clipped_total = np.zeros(n, dtype=np.int64)
        self._target_angle_deg = np.zeros(n)

    @staticmethod
    def _bytes_per_env(params) -> float:
        return _BYTES_PER_ENV

    @staticmethod
    def _single_spaces(params):
        low, high = observation_space_bounds()
        return (gym.spaces.Box(-1.0, 1.0, (core.N_WHEELS,), np.float32),
                gym.spaces.Box(low, high, dtype=np.float32))

    @staticmethod
    def _episode_options(options: dict) -> tuple:
        return parse_reset_options(options)

    def _start_episodes(self, indices, episode) -> dict:
        """Start new episodes in the given rows, drawing from each row's generator as
        ``SlewEnv.reset`` does."""
        axis, angle_deg = episode
        for i in indices:
            axis_i, angle_deg_i = core.sample_target(self._env_rngs[i], self.params, axis,
                                                     angle_deg)
            x0 = core.initial_state(axis_angle_to_quat(axis_i, math.radians(angle_deg_i)))
            for component, value in zip(self._state, x0):
                component[i] = value
            self._target_angle_deg[i] = angle_deg_i
        for counter in (self._elapsed_s, self._energy_J, self._clipped_total):
            counter[indices] = 0
        return {}

    def _advance(self, actions):
        p, c = self.params, self.params.coefficients
        actions, clipped = clip_unit_batch(actions)
        torque = (c.tau_max * actions).T.copy()
        self._state, energy = core.control_step(self._state, list(torque), c, core.ARRAY_OPS)
        self._elapsed_s += p.control_step_s
        self._energy_J += energy
        self._clipped_total += clipped
        rewards = core.step_reward(energy, p.control_step_s, p.energy_weight_s_per_J)
        terminated = core.is_at_goal(self._state, c)
        step_info = {"power_W": energy / p.control_step_s, "action_clipped": clipped,
                     "is_success": terminated}
        return rewards, terminated, None, step_info

    def _observations_and_infos(self, step_info: dict):
        state, c = self._state, self.params.coefficients
        components = core.observation_components(state, c, core.ARRAY_OPS)
        rho_abs = np.abs(np.stack(state[7:], axis=1))
        values = {
            "attitude_error_deg": np.degrees(core.attitude_error_rad(state, core.ARRAY_OPS)),
            "rate_norm_rad_s": core.rate_norm_rad_s(state, core.ARRAY_OPS),
            "wheel_momentum_margin_Nms": c.rho_max - rho_abs.max(axis=1),
            "power_W": np.array(step_info["power_W"], dtype=np.float64),
            "action_clipped": np.array(step_info["action_clipped"], dtype=np.int64),
            "action_clipped_total": self._clipped_total.copy(),
            "wheel_saturation": rho_abs >= c.rho_max,
            "target_angle_deg": self._target_angle_deg.copy(),
            "final_time_s": self._elapsed_s.copy(),
            "energy_J": self._energy_J.copy(),
            "is_success": np.array(step_info["is_success"], dtype=bool),
        }
        return np.stack(components, axis=1).astype(np.float32), values

"""Natively batched ``Slew-v0``: ``num_envs`` slews stepped at once in numpy.

The same core functions as ``SlewEnv`` run on (num_envs,) arrays instead of floats, in the
same order, so sub-environment i seeded with ``seed + i`` reproduces ``SlewEnv`` seeded with
``seed + i`` step for step, bit for bit (observations, rewards, flags and infos, except that
the attitude error in ``info`` may differ by an ulp between ``math.atan2`` and
``np.arctan2``). Autoreset follows Gymnasium 1.x's default,
``AutoresetMode.NEXT_STEP``: the step after a sub-environment terminates or truncates resets
it (its action is ignored) and returns its reset observation with reward 0 and both flags
false. Truncation after ``max_episode_steps`` is done here (vector envs get no TimeLimit).
"""

from __future__ import annotations

import math
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from sc_envs.dynamics.gyrostat import validate_positive_int
from sc_envs.dynamics.quaternion import axis_angle_to_quat
from sc_envs.envs._options import (
    batched_actions,
    check_batch_memory,
    reset_mask,
    reset_options,
    vector_seeds,
)
from sc_envs.envs.slew import core
from sc_envs.envs.slew.env import _RESET_OPTIONS, _parse_reset_options, observation_space_bounds

__all__ = ["SlewVectorEnv"]

#: Memory per sub-environment, measured (tracemalloc peak over reset and steps: 1.8 KiB),
#: with margin [bytes].
_BYTES_PER_ENV = 4096

_INFO_KEYS = (
    "attitude_error_deg", "rate_norm_rad_s", "wheel_momentum_margin_Nms", "power_W",
    "action_clipped", "action_clipped_total", "wheel_saturation", "target_angle_deg",
    "final_time_s", "energy_J", "is_success",
)


class SlewVectorEnv(gym.vector.VectorEnv):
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

    metadata: ClassVar[dict] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, max_episode_steps: int = 240, render_mode=None,
                 **options) -> None:
        self.num_envs = validate_positive_int(core.ENV_NAME, "num_envs", num_envs)
        self.max_episode_steps = validate_positive_int(core.ENV_NAME, "max_episode_steps",
                                                       max_episode_steps)
        check_batch_memory(core.ENV_NAME, self.num_envs, _BYTES_PER_ENV)
        if render_mode is not None:
            raise ValueError(f"Slew-v0: option 'render_mode' of the vector env must be None, "
                             f"got {render_mode!r}")
        self.params = core.make_params(**options)
        self.render_mode = None
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (core.N_WHEELS,), np.float32)
        low, high = observation_space_bounds()
        self.single_observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        n = self.num_envs
        self._env_rngs: list[np.random.Generator | None] = [None] * n
        self._state: list[np.ndarray] | None = None
        self._steps = np.zeros(n, dtype=np.int64)
        self._elapsed_s = np.zeros(n)
        self._energy_J = np.zeros(n)
        self._clipped_total = np.zeros(n, dtype=np.int64)
        self._target_angle_deg = np.zeros(n)
        self._autoreset = np.zeros(n, dtype=bool)

    def reset(self, *, seed=None, options: dict | None = None):
        n = self.num_envs
        seeds = vector_seeds(core.ENV_NAME, seed, n)
        super().reset(seed=seeds[0] if isinstance(seed, (int, np.integer)) else None)
        options = reset_options(core.ENV_NAME, options, (*_RESET_OPTIONS, "reset_mask"))
        mask = reset_mask(core.ENV_NAME, options, n, first_reset=self._state is None)
        axis, angle_deg = _parse_reset_options(options)
        if self._state is None:
            self._state = [np.zeros(n) for _ in range(core.N_STATE)]
        indices = np.flatnonzero(mask)
        for i in indices:
            if seeds[i] is not None or self._env_rngs[i] is None:
                self._env_rngs[i], _ = seeding.np_random(seeds[i])
        self._reset_rows(indices, axis, angle_deg)
        self._autoreset[indices] = False
        zeros = np.zeros(n)
        infos = self._infos(zeros, np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool))
        return self._observations(), infos

    def step(self, actions):
        if self._state is None:
            raise RuntimeError("Slew-v0: call reset() before step()")
        n, c = self.num_envs, self.params.coefficients
        actions = batched_actions(core.ENV_NAME, "SlewVectorEnv.step", actions, n,
                                  core.N_WHEELS)
        stepping = ~self._autoreset
        finite = np.isfinite(actions)
        if not finite[stepping].all():
            env_idx, comp = np.nonzero(~finite & stepping[:, None])
            raise ValueError(f"Slew-v0 (SlewVectorEnv.step): non-finite action components "
                             f"(env, index) {list(zip(env_idx.tolist(), comp.tolist()))}")
        # Ignored actions of resetting sub-environments may be anything; make them harmless.
        actions = np.where(stepping[:, None], actions, 0.0)
        clipped = np.count_nonzero((actions > 1.0) | (actions < -1.0), axis=1)
        torque = (c.tau_max * np.clip(actions, -1.0, 1.0)).T.copy()
        self._state, energy = core.control_step(self._state, list(torque), c, core.ARRAY_OPS)
        self._elapsed_s += self.params.control_step_s
        self._energy_J += energy
        self._clipped_total += clipped
        self._steps += 1
        rewards = core.step_reward(energy, self.params.control_step_s,
                                   self.params.energy_weight_s_per_J)
        terminated = core.is_at_goal(self._state, c)
        truncated = self._steps >= self.max_episode_steps
        power = energy / self.params.control_step_s
        resetting = np.flatnonzero(self._autoreset)
        if resetting.size:
            self._reset_rows(resetting, None, None)
            for array in (rewards, power):
                array[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
            clipped[resetting] = 0
        self._autoreset = terminated | truncated
        infos = self._infos(power, clipped, terminated)
        return self._observations(), rewards, terminated, truncated, infos

    def _reset_rows(self, indices, axis, angle_deg) -> None:
        """Start new episodes in the given rows, drawing from each row's generator as
        ``SlewEnv.reset`` does."""
        for i in indices:
            axis_i, angle_deg_i = core.sample_target(self._env_rngs[i], self.params, axis,
                                                     angle_deg)
            x0 = core.initial_state(axis_angle_to_quat(axis_i, math.radians(angle_deg_i)))
            for component, value in zip(self._state, x0):
                component[i] = value
            self._target_angle_deg[i] = angle_deg_i
        for counter in (self._steps, self._elapsed_s, self._energy_J, self._clipped_total):
            counter[indices] = 0

    def _observations(self) -> np.ndarray:
        components = core.observation_components(self._state, self.params.coefficients,
                                                 core.ARRAY_OPS)
        return np.stack(components, axis=1).astype(np.float32)

    def _infos(self, power_W, clipped, success) -> dict:
        state, rho_max = self._state, self.params.coefficients.rho_max
        rho_abs = np.abs(np.stack(state[7:], axis=1))
        values = {
            "attitude_error_deg": np.degrees(core.attitude_error_rad(state, core.ARRAY_OPS)),
            "rate_norm_rad_s": core.rate_norm_rad_s(state, core.ARRAY_OPS),
            "wheel_momentum_margin_Nms": rho_max - rho_abs.max(axis=1),
            "power_W": np.array(power_W, dtype=np.float64),
            "action_clipped": np.array(clipped, dtype=np.int64),
            "action_clipped_total": self._clipped_total.copy(),
            "wheel_saturation": rho_abs >= rho_max,
            "target_angle_deg": self._target_angle_deg.copy(),
            "final_time_s": self._elapsed_s.copy(),
            "energy_J": self._energy_J.copy(),
            "is_success": np.array(success, dtype=bool),
        }
        infos = {}
        for key in _INFO_KEYS:
            infos[key] = values[key]
            infos[f"_{key}"] = np.ones(self.num_envs, dtype=bool)
        return infos

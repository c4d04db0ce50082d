"""Natively batched ``OrbitRaise-v0``: ``num_envs`` orbit raises stepped at once.

The batched twins of the single env's functions (``orbit_raise.core``'s ``*_batch``,
``potential_h_batch``) do the operations of ``OrbitRaiseEnv.step`` in the same order on
(num_envs,) float64 arrays, with the ``math`` functions (hypot, acos, cos) applied
elementwise, and the RK4 step ``sc_envs.dynamics.leo_rtn.rtn_rk4_batch_stepper`` runs the
single env's step on each row (compiled by numba when installed: ~14x ``SyncVectorEnv`` at
256 copies; without numba a Python loop, about ``SyncVectorEnv``'s speed,
``results/benchmarks/bench_env_orbit_raise.json``), so sub-environment i seeded with
``seed + i`` reproduces ``OrbitRaiseEnv``
seeded with ``seed + i`` step for step, bit for bit: observations, rewards, flags and
infos. The infos are those of ``SyncVectorEnv`` of the single env too: each sub-environment
contributes the keys its own env would return (the reset keys at a reset or autoreset, the
step keys, the episode's final keys when the env itself ends it), the others hold zeros (None
for ``termination``) and a false ``_key`` mask. Seeding, reset masks, autoreset
(Gymnasium's ``NEXT_STEP``), truncation after ``max_episode_steps`` and the action checks
are those of ``sc_envs.envs._vector``; reset options set the task of the sub-environments
they reset, for that episode, as ``OrbitRaiseEnv.reset`` does.
"""

from __future__ import annotations

import math
from typing import ClassVar

import gymnasium as gym
import numpy as np

from sc_envs.envs._options import unknown_options
from sc_envs.envs._vector import VectorEnvBase
from sc_envs.envs.orbit_raise import core
from sc_envs.envs.orbit_raise import options as opts
from sc_envs.envs.orbit_raise.env import EMPTY_TANK_KG, NORM_ROUNDING
from sc_envs.envs.orbit_raise.options import ENV_NAME, RESET_OPTIONS
from sc_envs.envs.orbit_raise.params import potential_h, potential_h_batch

__all__ = ["OrbitRaiseVectorEnv"]

_S_PER_H = 3600.0
#: math.degrees(x) is x * (180 / pi) with this constant.
_RAD_TO_DEG = 180.0 / math.pi
#: Memory per sub-environment, measured (tracemalloc peak over reset and steps at 1024 and
#: 4096 copies: 2.2-2.4 KiB), with margin [bytes].
_BYTES_PER_ENV = 8192
#: What a sub-environment's info holds: nothing (a masked reset left it), its reset info,
#: a step's info, or a step's info with the episode's final keys.
_ABSENT, _RESET, _STEP, _FINAL = range(4)
_SHARED_KEYS = ("altitude_km", "a_error_km", "eccentricity")
_KEYS = {
    _RESET: (*_SHARED_KEYS, "potential_h", "time_lower_bound_h", "goal_time_lower_bound_h",
             "time_limit_h", "time_limit_steps"),
    _STEP: (*_SHARED_KEYS, "inclination_error_deg", "thrust_N", "burn_time_s",
            "propellant_used_kg", "time_h", "action_out_of_bounds", "action_norm_scaled",
            "n_actions_out_of_bounds", "n_actions_norm_scaled", "altitude_band_violation_km",
            "propellant_exhausted"),
}
_KEYS[_FINAL] = (*_KEYS[_STEP], "final_time_h", "propellant_kg", "is_success", "termination")
#: info key -> the kinds of info that hold it.
_KINDS_OF = {key: [kind for kind, keys in _KEYS.items() if key in keys]
             for keys in _KEYS.values() for key in keys}
#: info key -> whether each kind (the index) holds it.
_HELD = {key: np.isin(np.arange(4), kinds) for key, kinds in _KINDS_OF.items()}
#: Per-episode values of each sub-environment's task (reset options may set it).
_TASK_FIELDS = ("target_semi_major_axis_m", "target_inclination_rad", "time_limit_s",
                "failure_cost_h", "time_lower_bound_s", "goal_time_lower_bound_s")


def _params_of(**options):
    """The validated ``OrbitRaiseParams`` of constructor options (as ``OrbitRaiseEnv``)."""
    unknown_options(ENV_NAME, {k: v for k, v in options.items() if k not in opts.OPTIONS},
                    ["render_mode", *opts.OPTIONS])
    return opts.make_params({**opts.OPTIONS, **options})


class OrbitRaiseVectorEnv(VectorEnvBase):
    """``num_envs`` independent ``OrbitRaise-v0`` episodes in one batch.

    Args:
        num_envs: number of sub-environments, >= 1 (refused if the estimated memory, about
            8 KiB each, exceeds what is available).
        max_episode_steps: truncation length (847 = the default task's limit), >= 1; each
            sub-environment also ends at its own task's limit (``info["time_limit_steps"]``).
        render_mode: only None (render one episode with ``OrbitRaiseEnv``).
        **options: the ``OrbitRaiseEnv`` options, shared by all.

    Spaces: ``single_action_space`` Box(-1, 1, (3,)) and ``single_observation_space`` as in
    ``OrbitRaiseEnv``; ``action_space`` and ``observation_space`` are their batches.
    ``reset(options=...)`` accepts the ``OrbitRaiseEnv`` reset options (applied to every
    reset sub-environment, for that episode) and "reset_mask" (a bool array (num_envs,),
    all true on the first reset); ``seed`` is None, an integer s >= 0 (sub-environment i
    gets s + i) or num_envs such seeds. Actions: a real (num_envs, 3) array-like; NaN or
    inf in a stepping sub-environment raises ``ValueError``. ``infos``: as
    ``SyncVectorEnv``'s of the single env (module docstring).
    """

    env_name = ENV_NAME
    reset_option_keys = RESET_OPTIONS
    info_keys = tuple(_KINDS_OF)
    step_info_dtypes: ClassVar[dict] = {}
    make_params = staticmethod(_params_of)

    def __init__(self, num_envs: int, max_episode_steps: int = 847, render_mode=None,
                 **options) -> None:
        self._config = {**opts.OPTIONS, **options}
        super().__init__(num_envs, max_episode_steps, render_mode, options)
        self._config["vehicle"] = self.params.vehicle  # one vehicle (and stepper) for all
        n = self.num_envs
        self._y = np.zeros((2, 3, n))
        self._mass = np.zeros(n)
        self._time = np.zeros(n)
        self._summary = core.OrbitSummary(*(np.zeros(n) for _ in core.OrbitSummary._fields))
        self._potential = np.zeros(n)
        self._task = {name: np.zeros(n) for name in _TASK_FIELDS}
        self._max_steps = np.zeros(n, dtype=np.int64)
        self._counts = {key: np.zeros(n, dtype=np.int64)
                        for key in ("n_actions_out_of_bounds", "n_actions_norm_scaled")}
        self._kind = np.full(n, _ABSENT)
        self._step_values: dict[str, np.ndarray] = {}

    def reset(self, *, seed=None, options: dict | None = None):
        self._kind[:] = _ABSENT  # rows a reset mask leaves out contribute no info
        return super().reset(seed=seed, options=options)

    # ---- the hooks of VectorEnvBase --------------------------------------------------

    @staticmethod
    def _bytes_per_env(params) -> float:
        return _BYTES_PER_ENV

    @staticmethod
    def _single_spaces(params):
        return (gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32),
                gym.spaces.Box(core.OBSERVATION_LOW, core.OBSERVATION_HIGH, dtype=np.float32))

    def _episode_options(self, options: dict):
        config = {**self._config, **options}
        return opts.make_params(config), config["raan_deg"], config["arg_latitude_deg"]

    def _start_episodes(self, indices, episode) -> dict:
        """New episodes in rows ``indices``, drawing from each row's generator as
        ``OrbitRaiseEnv.reset`` does."""
        params, raan_deg, arg_latitude_deg = episode
        task = [getattr(params, name) for name in _TASK_FIELDS]
        for i in indices:
            # Both angles every reset, so the generator advances the same way either way.
            raan, arg_latitude = self._env_rngs[i].uniform(0.0, 2.0 * math.pi, size=2)
            if raan_deg is not None:
                raan = math.radians(raan_deg)
            if arg_latitude_deg is not None:
                arg_latitude = math.radians(arg_latitude_deg)
            state = core.initial_state(params, float(raan), float(arg_latitude))
            summary = core.orbit_summary(state.x)
            self._y[:, :, i] = np.reshape(state.x[:6], (2, 3))
            self._mass[i] = state.x[6]
            for array, value in zip(self._summary, summary):
                array[i] = value
            self._potential[i] = potential_h(summary.a, summary.e, summary.inclination,
                                             state.x[6], params)
            for name, value in zip(_TASK_FIELDS, task):
                self._task[name][i] = value
            self._max_steps[i] = params.max_steps
        self._time[indices] = 0.0
        for counts in self._counts.values():
            counts[indices] = 0
        self._kind[indices] = _RESET
        return {}

    def _advance(self, actions):
        p, task = self.params, self._task
        a = np.ascontiguousarray(actions.T)
        largest = np.maximum(np.maximum(np.abs(a[0]), np.abs(a[1])), np.abs(a[2]))
        out_of_bounds = largest > 1.0
        if out_of_bounds.any():  # into the box first (direction exact), as the single env
            np.divide(a, largest, out=a, where=out_of_bounds)
        norm = core.norm3_batch(*a)
        a *= p.vehicle.thrust_max_N / np.maximum(norm, 1.0)
        scaled = np.where(out_of_bounds, largest * norm, norm) > NORM_ROUNDING
        self._counts["n_actions_out_of_bounds"] += out_of_bounds
        self._counts["n_actions_norm_scaled"] += scaled

        y, mass, burn, alt_min, alt_max = core.transition_batch(self._y, self._mass, a, p)
        time = self._time + p.control_step_s
        summary = core.orbit_summary_batch(y)
        band_violation = np.maximum(np.maximum(p.altitude_min_m - alt_min,
                                               alt_max - p.altitude_max_m), 0.0)
        exhausted = mass - p.dry_mass_kg <= EMPTY_TANK_KG
        target_a, target_i = task["target_semi_major_axis_m"], task["target_inclination_rad"]
        goal = ((np.abs(summary.a - target_a) <= p.semi_major_axis_tol_m)
                & (summary.e <= p.eccentricity_tol)
                & (np.abs(summary.inclination - target_i) <= p.inclination_tol_rad))
        success = goal & (band_violation == 0.0)
        failure = (band_violation > 0.0) | (exhausted & ~success)
        potential = potential_h_batch(summary.a, summary.e, summary.inclination, mass,
                                      target_a, target_i, p.vehicle)
        rewards = core.step_reward_batch(
            self._potential, potential, success=success, failure=failure, time_after_s=time,
            time_limit_s=task["time_limit_s"], failure_cost_h=task["failure_cost_h"],
            params=p)
        terminated = success | failure
        truncated = ~terminated & (np.rint(time / p.control_step_s) >= self._max_steps)
        self._y, self._mass, self._time = y, mass, time
        self._summary, self._potential = summary, potential

        used = p.vehicle.wet_mass_kg - mass
        ended = terminated | truncated
        self._kind[:] = np.where(ended, _FINAL, _STEP)
        self._step_values = {
            "inclination_error_deg": (summary.inclination - target_i) * _RAD_TO_DEG,
            "thrust_N": np.where(burn > 0.0, p.vehicle.thrust_max_N * np.minimum(norm, 1.0),
                                 0.0),
            "burn_time_s": burn,
            "propellant_used_kg": used,
            "time_h": time / _S_PER_H,
            "action_out_of_bounds": out_of_bounds,
            "action_norm_scaled": scaled,
            **{key: counts.copy() for key, counts in self._counts.items()},
            "altitude_band_violation_km": band_violation / 1e3,
            "propellant_exhausted": exhausted,
        }
        if ended.any():
            self._step_values.update(
                final_time_h=time / _S_PER_H, propellant_kg=used, is_success=success,
                termination=np.where(success, "success", np.where(
                    band_violation > 0.0, "altitude_band",
                    np.where(failure, "propellant", "time_limit"))).astype(object))
        return rewards, terminated, truncated, {}

    def _observations_and_infos(self, step_info: dict):
        s, task = self._summary, self._task
        observations = core.observation_batch(
            s, self._mass, self._time, task["target_semi_major_axis_m"],
            task["target_inclination_rad"], task["time_limit_s"], self.params)
        kinds = self._kind
        values = {"altitude_km": s.altitude / 1e3,
                  "a_error_km": (s.a - task["target_semi_major_axis_m"]) / 1e3,
                  "eccentricity": s.e}
        if np.any(kinds == _RESET):
            values.update(
                potential_h=self._potential.copy(),
                time_lower_bound_h=task["time_lower_bound_s"] / _S_PER_H,
                goal_time_lower_bound_h=task["goal_time_lower_bound_s"] / _S_PER_H,
                time_limit_h=task["time_limit_s"] / _S_PER_H,
                time_limit_steps=self._max_steps.copy())
        return observations, {**self._step_values, **values}

    def _infos(self, values: dict) -> dict:
        """The infos ``SyncVectorEnv`` builds from each row's own info (``_add_info``): keys
        in the order rows first give them, zeros (None) and a false mask where a row has
        none."""
        kinds = self._kind
        order = []
        for kind in dict.fromkeys(kinds.tolist()):
            order.extend(key for key in _KEYS.get(kind, ()) if key not in order)
        infos = {}
        for key in order:
            has = _HELD[key][kinds]
            value = values[key]
            if not has.all():
                filled = np.full(self.num_envs, None, dtype=object) if value.dtype == object \
                    else np.zeros(self.num_envs, dtype=value.dtype)
                filled[has] = value[has]
                value = filled
            infos[key], infos[f"_{key}"] = value, has
        return infos

"""The bookkeeping of a natively batched environment, written once: a numpy
``gymnasium.vector.VectorEnv`` base for the ``vector_entry_point`` of a registered env.

``VectorEnvBase`` checks the arguments, seeds one generator per sub-environment as the
single env's ``reset`` would (sub-environment i of ``reset(seed=s)`` gets s + i), applies
``reset_mask``, validates and masks the actions, truncates after ``max_episode_steps``
(vector envs get no TimeLimit), autoresets and builds the ``infos`` with their ``_key``
masks. Autoreset follows Gymnasium 1.x's default, ``AutoresetMode.NEXT_STEP``: the step
after a sub-environment terminates or truncates resets it (its action is ignored) and
returns its reset observation with reward 0, both flags false and the per-step infos of a
fresh episode.

A subclass supplies the env: its parameters and spaces, what a reset option means, how
episodes start in given rows and how all rows advance one step, on (num_envs,) arrays with
the arithmetic of the single env so that sub-environment i reproduces the single env bit
for bit (``SlewVectorEnv``, ``MultiTargetPointingVectorEnv``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from sc_envs.envs._options import (
    batched_actions,
    check_batch_memory,
    fail,
    positive_int,
    reset_mask,
    reset_options,
    vector_seeds,
)

__all__ = ["VectorEnvBase", "clip_unit_batch"]


def clip_unit_batch(actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(actions clipped to [-1, 1], the number of clipped components of each row)."""
    clipped = np.count_nonzero((actions > 1.0) | (actions < -1.0), axis=1)
    return np.clip(actions, -1.0, 1.0), clipped


class VectorEnvBase(gym.vector.VectorEnv):
    """``num_envs`` independent episodes of one env in a numpy batch.

    Args:
        num_envs: number of sub-environments, >= 1 (refused if the estimated memory,
            ``_bytes_per_env`` each, exceeds what is available).
        max_episode_steps: truncation length, in [1, ``max_episode_steps_high``].
        render_mode: only None (render an episode with the single env).
        options: the single env's options, shared by all (``make_params``).

    ``reset(options=...)`` accepts the single env's reset options (``reset_option_keys``,
    applied to every reset sub-environment) and "reset_mask" (a bool array (num_envs,), all
    true on the first reset); ``seed`` is None, an integer s >= 0 (sub-environment i gets
    s + i) or num_envs such seeds. Actions: a real (num_envs, n) array-like; NaN or inf in a
    stepping sub-environment raises ``ValueError``. ``infos`` carries ``info_keys`` as
    (num_envs, ...) arrays, each with its ``_key`` mask (all true).

    Subclass contract (class attributes and methods):
        env_name, reset_option_keys, info_keys: the env's name in messages, its reset
            options, its info keys in order.
        step_info_dtypes: the per-step entries that ``_advance`` returns and a fresh
            episode starts from zero (name -> dtype), e.g. the power of the step.
        make_params(**options): the validated parameters (a staticmethod).
        _bytes_per_env(params), _single_spaces(params): memory estimate, (action space,
            observation space) of one sub-environment.
        _episode_options(options): the parsed reset options ({} gives the constructor's).
        _start_episodes(indices, episode): start episodes in rows ``indices`` (generators
            in ``self._env_rngs``), returning step-info arrays of full length whose entries
            at ``indices`` replace the zeros of a fresh episode (or {}).
        _advance(actions): one step of every row with the masked, float64 actions:
            (rewards, terminated, truncated by the env or None, step-info arrays).
        _observations_and_infos(step_info): (observations, info values by key).
    """

    metadata: ClassVar[dict] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    env_name: ClassVar[str]
    reset_option_keys: ClassVar[tuple[str, ...]]
    info_keys: ClassVar[tuple[str, ...]]
    step_info_dtypes: ClassVar[dict[str, Any]]

    def __init__(self, num_envs: int, max_episode_steps: int, render_mode, options: dict, *,
                 max_episode_steps_high: int = 2**62) -> None:
        name = self.env_name
        self.num_envs = n = positive_int(name, "num_envs", num_envs)
        self.max_episode_steps = positive_int(name, "max_episode_steps", max_episode_steps,
                                              max_episode_steps_high)
        if render_mode is not None:
            fail(name, "render_mode", "be None for the vector env (render an episode with "
                 "the single env)", render_mode)
        self.params = self.make_params(**options)
        check_batch_memory(name, n, self._bytes_per_env(self.params))
        self.render_mode = None
        self.single_action_space, self.single_observation_space = self._single_spaces(
            self.params)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._default_episode = self._episode_options({})
        self._env_rngs: list[np.random.Generator | None] = [None] * n
        self._steps = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False

    def reset(self, *, seed=None, options: dict | None = None):
        n, name = self.num_envs, self.env_name
        seeds = vector_seeds(name, seed, n)
        super().reset(seed=seeds[0] if isinstance(seed, (int, np.integer)) else None)
        options = reset_options(name, options, (*self.reset_option_keys, "reset_mask"))
        mask = reset_mask(name, options, n, first_reset=not self._started)
        episode = self._episode_options(options)
        indices = np.flatnonzero(mask)
        for i in indices:
            if seeds[i] is not None or self._env_rngs[i] is None:
                self._env_rngs[i], _ = seeding.np_random(seeds[i])
        step_info = {key: np.zeros(n, dtype=dtype)
                     for key, dtype in self.step_info_dtypes.items()}
        self._start(indices, episode, step_info)
        self._started = True
        self._autoreset[indices] = False
        observations, values = self._observations_and_infos(step_info)
        return observations, self._infos(values)

    def step(self, actions):
        name = self.env_name
        if not self._started:
            raise RuntimeError(f"{name}: call reset() before step()")
        where = f"{type(self).__name__}.step"
        actions = batched_actions(name, where, actions, self.num_envs,
                                  self.single_action_space.shape[0])
        stepping = ~self._autoreset
        finite = np.isfinite(actions)
        if not finite[stepping].all():
            env_idx, comp = np.nonzero(~finite & stepping[:, None])
            raise ValueError(f"{name} ({where}): non-finite action components (env, index) "
                             f"{list(zip(env_idx.tolist(), comp.tolist()))}")
        # Ignored actions of resetting sub-environments may be anything; make them harmless.
        actions = np.where(stepping[:, None], actions, 0.0)
        self._steps += 1
        rewards, terminated, env_truncated, step_info = self._advance(actions)
        truncated = self._steps >= self.max_episode_steps
        if env_truncated is not None:
            truncated = truncated | env_truncated
        resetting = np.flatnonzero(self._autoreset)
        if resetting.size:
            self._start(resetting, self._default_episode, step_info)
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
        self._autoreset = terminated | truncated
        observations, values = self._observations_and_infos(step_info)
        return observations, rewards, terminated, truncated, self._infos(values)

    def _start(self, indices: np.ndarray, episode, step_info: dict) -> None:
        """New episodes in rows ``indices``, their per-step infos those of a fresh episode."""
        start_info = self._start_episodes(indices, episode)
        self._steps[indices] = 0
        for key, values in step_info.items():
            values[indices] = start_info[key][indices] if key in start_info else 0

    def _infos(self, values: dict) -> dict:
        infos = {}
        for key in self.info_keys:
            infos[key] = values[key]
            infos[f"_{key}"] = np.ones(self.num_envs, dtype=bool)
        return infos

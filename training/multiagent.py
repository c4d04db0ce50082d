"""Parameter sharing for PettingZoo ParallelEnvs: every agent of every env copy is one
sub-environment of an SB3 ``VecEnv``, so one policy acts for all agents on their local
observations.

A small adapter of our own rather than SuperSuit's ``pettingzoo_env_to_vec_env_v1`` +
``concat_vec_envs_v1``: it has no extra dependency, and it follows SB3's VecEnv conventions
directly (auto-reset, ``terminal_observation`` and ``TimeLimit.truncated`` in the infos of
the last step, seeds applied at the next ``reset``).

Sub-environment layout: slot ``k * n_agents + i`` is agent ``possible_agents[i]`` of env copy
``k``. Timesteps therefore count agent-steps: one ``step`` of the VecEnv adds
``n_copies * n_agents`` to SB3's ``num_timesteps``.

Requirements on the ParallelEnv: all agents share one observation space and one action space
(checked), all are alive from ``reset`` to the episode end, and they end their episode on the
same step (checked at run time: a partial end raises RuntimeError).

Two options for the MAPPO agents of ``training.mappo``:

- ``global_state``: each slot's observation is the agent's local observation followed by the
  env's ``state()`` (the same for every agent of a copy), so a centralised critic reads the
  global state while the actor slices off the local part (``local_observation_dim``).
- ``residual_on="passivity"``: the action each slot is given is a correction, composed with
  the agent's passivity command by ``baselines.policies.residual_multiagent`` (the same
  composition ``ResidualPassivityController`` re-applies at evaluation).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from baselines.policies.residual_multiagent import RESIDUAL_BASES, PassivityResidualTeam

__all__ = ["ParallelEnvVecEnv"]


class ParallelEnvVecEnv(VecEnv):
    """An SB3 VecEnv over the agents of one or more PettingZoo ParallelEnvs.

    Args:
        env_fns: one zero-argument factory per env copy, each returning a ParallelEnv.
        global_state: append the env's ``state()`` to every agent's observation.
        residual_on: None, or a name of ``RESIDUAL_BASES``: actions are corrections to it.
    """

    def __init__(self, env_fns: Sequence[Callable[[], Any]], *, global_state: bool = False,
                 residual_on: str | None = None) -> None:
        if not env_fns:
            raise ValueError("ParallelEnvVecEnv needs at least one env factory")
        if residual_on is not None and residual_on not in RESIDUAL_BASES:
            raise ValueError(f"residual_on must be one of {', '.join(RESIDUAL_BASES)} on a "
                             f"multi-agent env, got {residual_on!r}")
        self.envs = [fn() for fn in env_fns]
        first = self.envs[0]
        self.agent_names = list(first.possible_agents)
        self.n_agents = len(self.agent_names)
        obs_space = first.observation_space(self.agent_names[0])
        act_space = first.action_space(self.agent_names[0])
        for env in self.envs:
            if list(env.possible_agents) != self.agent_names:
                raise ValueError("every env copy must have the same possible_agents")
            for agent in env.possible_agents:
                if env.observation_space(agent) != obs_space \
                        or env.action_space(agent) != act_space:
                    raise ValueError(f"agent {agent!r} has its own spaces; parameter sharing "
                                     f"needs one observation and one action space for all")
        self.global_state = global_state
        self.residual_on = residual_on
        self.local_observation_dim = int(np.prod(obs_space.shape))
        self.state_dim = 0
        if global_state:
            state_space = first.state_space
            self.state_dim = int(np.prod(state_space.shape))
            obs_space = spaces.Box(np.concatenate([obs_space.low, state_space.low]),
                                   np.concatenate([obs_space.high, state_space.high]),
                                   dtype=np.float32)
        self._residuals = [PassivityResidualTeam() for _ in self.envs] \
            if residual_on is not None else None
        self._local = np.zeros((len(self.envs), self.n_agents, self.local_observation_dim))
        self._obs = np.zeros((len(self.envs) * self.n_agents, *obs_space.shape),
                             dtype=obs_space.dtype)
        self._actions: np.ndarray | None = None
        super().__init__(len(self.envs) * self.n_agents, obs_space, act_space)

    # --- VecEnv API ---------------------------------------------------------------------------
    def reset(self):
        for k, env in enumerate(self.envs):
            first_slot = k * self.n_agents
            options = self._options[first_slot] or None
            observations, infos = env.reset(seed=self._seeds[first_slot], options=options)
            self._reset_residual(k)
            self._store(k, observations)
            for i, agent in enumerate(self.agent_names):
                self.reset_infos[first_slot + i] = dict(infos.get(agent, {}))
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for k, env in enumerate(self.envs):
            first_slot = k * self.n_agents
            if set(env.agents) != set(self.agent_names):
                raise RuntimeError(f"env copy {k}: live agents {env.agents} differ from "
                                   f"possible_agents; agents must stay alive until the end")
            actions = self._actions[first_slot:first_slot + self.n_agents]
            if self._residuals is not None:
                actions = self._residuals[k].compose(self._local[k], actions)
            action_dict = {agent: actions[i] for i, agent in enumerate(self.agent_names)}
            observations, agent_rewards, terminations, truncations, agent_infos = \
                env.step(action_dict)
            ended = [bool(terminations[a] or truncations[a]) for a in self.agent_names]
            if any(ended) and not all(ended):
                raise RuntimeError(f"env copy {k}: agents must end their episode together, "
                                   f"got ended = {dict(zip(self.agent_names, ended))}")
            for i, agent in enumerate(self.agent_names):
                slot = first_slot + i
                rewards[slot] = agent_rewards[agent]
                infos[slot] = dict(agent_infos.get(agent, {}))
            if all(ended):
                # SB3 convention: report the last observation in the infos, auto-reset, and
                # return the first observation of the next episode.
                for i, agent in enumerate(self.agent_names):
                    slot = first_slot + i
                    dones[slot] = True
                    infos[slot]["terminal_observation"] = self._slot_observation(
                        env, observations[agent])
                    infos[slot]["TimeLimit.truncated"] = bool(truncations[agent]
                                                              and not terminations[agent])
                observations, reset_infos = env.reset()
                self._reset_residual(k)
                for i, agent in enumerate(self.agent_names):
                    self.reset_infos[first_slot + i] = dict(reset_infos.get(agent, {}))
            self._store(k, observations)
        self._actions = None
        return self._obs.copy(), rewards, dones, infos

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.envs[slot // self.n_agents], attr_name)
                for slot in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for k in sorted({slot // self.n_agents for slot in self._get_indices(indices)}):
            setattr(self.envs[k], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [getattr(self.envs[slot // self.n_agents], method_name)(*method_args,
                                                                        **method_kwargs)
                for slot in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [env.render() for env in self.envs]

    # --- helpers ------------------------------------------------------------------------------
    def _store(self, k: int, observations: dict) -> None:
        first_slot = k * self.n_agents
        for i, agent in enumerate(self.agent_names):
            self._local[k, i] = observations[agent]
        block = self._obs[first_slot:first_slot + self.n_agents]
        block[:, :self.local_observation_dim] = self._local[k]
        if self.global_state:
            block[:, self.local_observation_dim:] = self.envs[k].state()

    def _slot_observation(self, env: Any, observation) -> np.ndarray:
        """One slot's observation as the VecEnv returns it (local, or local + state)."""
        local = np.array(observation)
        return np.concatenate([local, env.state()]) if self.global_state else local

    def _reset_residual(self, k: int) -> None:
        if self._residuals is not None:
            self._residuals[k].reset(self.envs[k])


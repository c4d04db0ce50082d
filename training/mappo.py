"""MAPPO: parameter-shared PPO with a centralised critic (Yu et al. 2022, "The Surprising
Effectiveness of PPO in Cooperative Multi-Agent Games"), on stable-baselines3's PPO.

Design. The multi-agent adapter (``training.multiagent.ParallelEnvVecEnv`` with
``global_state=True``) gives every agent-slot the observation [local observation, env
``state()``]. ``MAPPOPolicy`` is an SB3 ``ActorCriticPolicy`` whose MLP extractor
(``SplitMlpExtractor``) feeds the actor the first ``local_dim`` entries only and the critic
all of them: the agent-specific global state of MAPPO (the agent's own view plus the
state), so one shared value network serves all agents. Everything else is SB3's PPO
unchanged (rollouts, GAE, clipped objective, checkpoints and their resume).

Decentralised execution. ``MAPPO.save`` writes the model with the *local* observation
space (``local_observation_space``): a saved agent is an actor on the agent's own
observation, so ``sc-baselines evaluate --policy sb3:PATH`` (which loads it as the PPO it is
and checks its observation shape against the env's) runs it like any per-agent policy; the
critic's weights are in the file but never asked for. ``MAPPO.load`` with an env (resuming
a run) puts the env's full space back (SB3's ``custom_objects``).

Residual agents: with ``residual_on`` set on the adapter, ``MAPPO`` builds the policy with
``zero_init_action`` (the action network's weights and bias zero), so the untrained
agent's deterministic output is exactly 0 and the composed action is the reference's.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

__all__ = ["MAPPO", "MAPPOPolicy", "SplitMlpExtractor"]


def _mlp(in_dim: int, layers: list[int], activation_fn: type[nn.Module]) -> nn.Sequential:
    modules: list[nn.Module] = []
    for width in layers:
        modules += [nn.Linear(in_dim, width), activation_fn()]
        in_dim = width
    return nn.Sequential(*modules)


class SplitMlpExtractor(nn.Module):
    """SB3's ``MlpExtractor`` contract (``latent_dim_pi``, ``latent_dim_vf``, ``forward``,
    ``forward_actor``, ``forward_critic``) with an actor on ``features[..., :local_dim]`` and
    a critic on all ``local_dim + state_dim`` features.

    Args:
        local_dim, state_dim: widths of the local observation and of the global state.
        net_arch: ``dict(pi=[...], vf=[...])`` or one list for both.
        activation_fn: activation class.
    """

    def __init__(self, local_dim: int, state_dim: int, net_arch: Any,
                 activation_fn: type[nn.Module]) -> None:
        super().__init__()
        pi, vf = (net_arch.get("pi", []), net_arch.get("vf", [])) \
            if isinstance(net_arch, dict) else (list(net_arch), list(net_arch))
        self.local_dim, self.full_dim = local_dim, local_dim + state_dim
        self.policy_net = _mlp(local_dim, pi, activation_fn)
        self.value_net = _mlp(self.full_dim, vf, activation_fn)
        self.latent_dim_pi = pi[-1] if pi else local_dim
        self.latent_dim_vf = vf[-1] if vf else self.full_dim

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.policy_net(features[..., :self.local_dim])

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        if features.shape[-1] != self.full_dim:
            raise ValueError(f"MAPPO critic: needs the local observation and the global state "
                             f"({self.full_dim} entries), got {features.shape[-1]}")
        return self.value_net(features)


class MAPPOPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` with a decentralised actor and a centralised critic.

    Args (beyond ``ActorCriticPolicy``'s):
        local_dim: entries of the agent's own observation (the actor's input).
        state_dim: entries of the global state that follow it (the critic's extra input).
        zero_init_action: zero the action network, so the initial mean action is exactly 0
            (residual agents start at their reference).
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space,
                 lr_schedule, *, local_dim: int, state_dim: int,
                 zero_init_action: bool = False, **kwargs: Any) -> None:
        self.local_dim, self.state_dim = int(local_dim), int(state_dim)
        self.zero_init_action = bool(zero_init_action)
        width = int(np.prod(observation_space.shape))
        if width not in (self.local_dim, self.local_dim + self.state_dim):
            raise ValueError(f"MAPPOPolicy: observations of {width} entries are neither the "
                             f"local {self.local_dim} nor local + state "
                             f"{self.local_dim + self.state_dim}")
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = SplitMlpExtractor(self.local_dim, self.state_dim, self.net_arch,
                                               self.activation_fn).to(self.device)

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        if self.zero_init_action:
            with th.no_grad():
                self.action_net.weight.zero_()
                self.action_net.bias.zero_()

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(local_dim=self.local_dim, state_dim=self.state_dim,
                    zero_init_action=self.zero_init_action)
        return data


class MAPPO(PPO):
    """PPO with ``MAPPOPolicy`` on a ``ParallelEnvVecEnv(global_state=True)``: the policy's
    ``local_dim``/``state_dim`` are read from the adapter (and ``zero_init_action`` set when
    it composes residual actions); every PPO argument as SB3's."""

    policy_aliases: ClassVar[dict] = {"MlpPolicy": MAPPOPolicy, "MAPPOPolicy": MAPPOPolicy}

    def _setup_model(self) -> None:
        if self.env is not None:  # a new model, or one loaded to resume (not for evaluation)
            adapter = self.env.unwrapped
            if not getattr(adapter, "global_state", False):
                raise ValueError("MAPPO needs the multi-agent adapter with global_state=True "
                                 "(a PettingZoo env of the registry)")
            kwargs = dict(self.policy_kwargs)
            kwargs.setdefault("local_dim", adapter.local_observation_dim)
            kwargs.setdefault("state_dim", adapter.state_dim)
            if adapter.residual_on is not None:
                kwargs.setdefault("zero_init_action", True)
            self.policy_kwargs = kwargs
            full, local = self.observation_space, adapter.local_observation_dim
            self.local_observation_space = spaces.Box(full.low[:local], full.high[:local],
                                                      dtype=full.dtype)
        super()._setup_model()

    def save(self, path, exclude=None, include=None) -> None:
        """SB3's save with the local observation space in the file (decentralised
        execution; see the module docstring)."""
        full = self.observation_space
        self.observation_space = self.local_observation_space
        try:
            super().save(path, exclude=exclude, include=include)
        finally:
            self.observation_space = full

    @classmethod
    def load(cls, path, env=None, device="auto", custom_objects=None,
             print_system_info=False, force_reset=True, **kwargs):
        """SB3's load; with ``env`` (resuming a run) the env's observation space (local +
        state) replaces the saved local one."""
        if env is not None:
            custom_objects = {**(custom_objects or {}),
                              "observation_space": env.observation_space}
        return super().load(path, env=env, device=device, custom_objects=custom_objects,
                            print_system_info=print_system_info, force_reset=force_reset,
                            **kwargs)

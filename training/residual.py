"""The training side of residual agents (``python -m training.train --residual-on POLICY``):
the env wrapper that makes the agent's action the correction of a reference policy, and the
zero start of the network's action output.

The composition itself, a_env = clip(a_ref + S h c, low, high), is
``baselines.policies.residual.residual_action``, the one ``sb3:PATH`` re-applies when the
saved agent is evaluated (``ResidualPolicy``), so training and evaluation fly the same
action from the same reference.

``ResidualAction`` wraps each training env and the eval env (each sub-env of a VecEnv has its
own wrapper and its own reference): at every ``reset`` the reference is reset with the env
(an SCP policy plans there for the episode's task), at every ``step`` it acts from the env's
raw observation and the agent's action c in [-1, 1] is added to it, scaled and clipped.

``zero_action_output`` zeroes the last layer of the policy's action output, so the untrained
deterministic agent outputs c = 0 and flies the reference exactly:

- PPO (``ActorCriticPolicy``): ``action_net`` (weight and bias) gives the Gaussian's mean.
  The log-std is left as the hyperparameter entry sets it (``log_std_init``, state
  independent): exploration in training is Gaussian noise on c around 0, at most S h in the
  env's units after the clip; the deterministic agent (evaluation) has none.
- SAC: ``actor.mu`` (the pre-tanh mean; tanh(0) = 0). ``actor.log_std`` is left as built:
  the exploration noise is SAC's, entropy-tuned, squashed into [-1, 1] before the scale.
- TD3: the last linear layer of ``actor.mu`` (before its tanh), copied into
  ``actor_target``; exploration is the entry's action noise, clipped to [-1, 1].
"""

from __future__ import annotations

import copy
import hashlib
import pickle
from collections import OrderedDict
from typing import Any

import gymnasium as gym
from gymnasium import spaces

from baselines.policies.registry import make_policy
from baselines.policies.residual import ResidualSpec, residual_action

__all__ = [
    "PLANNING_POLICIES",
    "PLAN_CACHE_SIZE",
    "ResidualAction",
    "residual_wrappers",
    "zero_action_output",
]

#: References whose ``reset`` plans (an SCP solve of 0.15-20 s per episode): their reset is
#: a function of ``env.unwrapped.reference_problem()`` alone (their docstrings), so
#: ``ResidualAction`` keeps the policy as reset for each problem it has met and restores a
#: copy when the same problem comes back (the default pointing task: every episode). The
#: others reset in microseconds and are reset every episode.
PLANNING_POLICIES = ("scp-openloop", "scp-lqr")
#: Reset policies kept per wrapper (least recently used dropped first).
PLAN_CACHE_SIZE = 8


class ResidualAction(gym.Wrapper):
    """The agent's action is the correction c of ``base_policy``'s action (module docstring).

    Args:
        env: one (monitored) env of ``env_id``.
        env_id: its registry id (the reference is ``make_policy(base_policy, env_id)``).
        base_policy: the reference's name; scale: S in (0, 1].

    Raises:
        ValueError: a bad spec, or an env whose actions are not a ``Box``.
        UsageError: a reference name that does not apply to ``env_id`` (a ValueError).
    """

    def __init__(self, env: gym.Env, env_id: str, base_policy: str, scale: float) -> None:
        super().__init__(env)
        self.residual = ResidualSpec(base_policy, scale)
        space = env.action_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"residual: needs a Box action space, got {space}")
        self.base = make_policy(base_policy, env_id)
        self.action_space = spaces.Box(-1.0, 1.0, space.shape, dtype=space.dtype)
        self._bounds = (space.low, space.high)
        self._observation = None
        self._plans: OrderedDict[bytes, Any] | None = \
            OrderedDict() if base_policy in PLANNING_POLICIES else None

    def _keep(self) -> dict[int, Any]:
        """deepcopy memo: the policy's references to this env stay references to it."""
        return {id(self.env): self.env, id(self.env.unwrapped): self.env.unwrapped}

    def _reset_base(self, seed: int | None) -> None:
        if self._plans is None:
            self.base.reset(self.env, seed=seed)
            return
        problem = self.env.unwrapped.reference_problem()
        key = hashlib.sha256(pickle.dumps(problem, protocol=4)).digest()
        if key in self._plans:
            self._plans.move_to_end(key)
            self.base = copy.deepcopy(self._plans[key], self._keep())
            return
        self.base.reset(self.env, seed=seed)
        self._plans[key] = copy.deepcopy(self.base, self._keep())
        while len(self._plans) > PLAN_CACHE_SIZE:
            self._plans.popitem(last=False)

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        self._reset_base(kwargs.get("seed"))
        self._observation = observation
        return observation, info

    def step(self, action):
        if self._observation is None:
            raise RuntimeError("residual: step called before reset")
        reference, _ = self.base.predict(self._observation, deterministic=True)
        env_action = residual_action(reference, action, self.residual.scale, *self._bounds)
        observation, reward, terminated, truncated, info = self.env.step(env_action)
        self._observation = observation
        return observation, reward, terminated, truncated, info


def residual_wrappers(env_id: str, spec: ResidualSpec | None) -> tuple:
    """The ``(class, kwargs)`` wrapper entry of ``spec`` for ``env_id`` (empty for None),
    in the form ``training.envs.make_monitored_vec_env`` takes."""
    if spec is None:
        return ()
    return ((ResidualAction, {"env_id": env_id, "base_policy": spec.base_policy,
                              "scale": spec.scale}),)


def _last_linear(module):
    import torch.nn as nn

    if isinstance(module, nn.Linear):
        return module
    layers = [m for m in module.modules() if isinstance(m, nn.Linear)]
    if not layers:
        raise ValueError(f"residual: no linear layer in {type(module).__name__}")
    return layers[-1]


def zero_action_output(model) -> str:
    """Zero the weight and bias of the layer that outputs the action mean of ``model``'s
    policy (module docstring); returns its name. ``ValueError`` for a policy of another
    kind."""
    import torch

    policy = model.policy
    if hasattr(policy, "action_net"):
        name, layer = "policy.action_net", _last_linear(policy.action_net)
    elif hasattr(policy, "actor") and hasattr(policy.actor, "mu"):
        name, layer = "policy.actor.mu", _last_linear(policy.actor.mu)
    else:
        raise ValueError(f"residual: cannot find the action output of "
                         f"{type(policy).__name__}")
    with torch.no_grad():
        layer.weight.zero_()
        if layer.bias is not None:
            layer.bias.zero_()
    target = getattr(policy, "actor_target", None)
    if target is not None:
        target.load_state_dict(policy.actor.state_dict())
    return name


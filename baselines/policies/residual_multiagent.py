"""Residual agents on the Ch. 6 passivity law for the multi-agent phasing envs: each agent's
action is its passivity command plus a bounded learned correction.

The composition, written once for training (``training.multiagent.ParallelEnvVecEnv`` with
``residual_on="passivity"``) and evaluation (``ResidualPassivityController`` around a trained
per-agent policy):

    τ_i = sat(τ_i^pass) + β τ(c_i),     a_i = action_from_thrust(τ_i),

τ_i^pass the commanded thrust (6.10) with (6.14), (6.34)-(6.35)
(``baselines.control.passivity.law.thrust_from_observation``), sat the per-axis bound, c_i in
[-1, 1]^2 the network's output, τ(c) the env's own thrust map
(``sc_envs.envs.areostationary_phasing.gated.thrust_from_action``: v1's dead-zone cubic map, so
small outputs are no correction at all) and β = ``RESIDUAL_BOUND`` the correction's bound as
a fraction of τ_max; ``action_from_thrust`` re-saturates the sum and inverts the env's map.
With c = 0 the action is the passivity policy's to the bit: a network whose output starts at
zero is the passivity law until it learns otherwise.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.control.passivity.law import thrust_from_observation
from baselines.policies.passivity import PassivityController, PassivityTeam
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams
from sc_envs.envs.areostationary_phasing.gated import action_from_thrust, thrust_from_action

__all__ = ["RESIDUAL_BASES", "RESIDUAL_BOUND", "PassivityResidualTeam",
           "ResidualPassivityController", "residual_action"]

#: β: the largest correction per axis as a fraction of the thrust bound (20 mN of 100 mN).
RESIDUAL_BOUND = 0.2
#: The references a multi-agent residual agent can be trained on.
RESIDUAL_BASES = ("passivity",)


def residual_action(problem: AreostationaryParams, base_thrust_N: np.ndarray,
                    correction: np.ndarray, bound: float = RESIDUAL_BOUND) -> np.ndarray:
    """The env action of the passivity thrust ``base_thrust_N`` [N] (..., 2) plus the
    correction ``correction`` in [-1, 1] (..., 2) (see the module docstring), float32."""
    base = np.minimum(np.maximum(base_thrust_N, -problem.thrust_max_N), problem.thrust_max_N)
    clipped = np.minimum(np.maximum(np.asarray(correction, dtype=np.float64), -1.0), 1.0)
    thrust = base + bound * thrust_from_action(problem, clipped)
    return action_from_thrust(problem, thrust).astype(np.float32)


class PassivityResidualTeam(PassivityTeam):
    """All agents of one env copy: ``compose(observations (N, d), corrections (N, 2))`` gives
    the env actions (N, 2); ``reset(env)`` as ``PassivityTeam`` (gains for the env's N)."""

    def __init__(self, bound: float = RESIDUAL_BOUND) -> None:
        super().__init__()
        self.bound = bound

    def compose(self, observations: np.ndarray, corrections: np.ndarray) -> np.ndarray:
        if self.problem is None:
            raise RuntimeError("PassivityResidualTeam.compose called before reset(env)")
        thrust = thrust_from_observation(observations, self.problem, self.gains)
        return residual_action(self.problem, thrust, corrections, self.bound)


class ResidualPassivityController(PassivityController):
    """One agent's residual policy: its passivity command plus ``correction_policy``'s output
    (any ``Policy`` acting on the same observation, e.g. ``SB3Policy`` of a residual run),
    composed by ``residual_action``. ``reset`` resets both."""

    def __init__(self, correction_policy: Any, bound: float = RESIDUAL_BOUND) -> None:
        super().__init__()
        self.correction_policy = correction_policy
        self.bound = bound

    def check_spaces(self, observation_space, action_space) -> None:
        check = getattr(self.correction_policy, "check_spaces", None)
        if check is not None:
            check(observation_space, action_space)

    def reset(self, env: Any, seed: int | None = None) -> None:
        super().reset(env, seed)
        self.correction_policy.reset(env, seed)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("ResidualPassivityController.predict called before reset(env)")
        correction, state = self.correction_policy.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic)
        thrust = thrust_from_observation(observation, self.problem, self.gains)
        self.peak_command_N = np.maximum(self.peak_command_N, np.abs(thrust))
        return residual_action(self.problem, thrust, correction, self.bound), state

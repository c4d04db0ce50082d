"""The Ch. 6 passivity controller as policies (the ``Policy`` protocol of ``baselines.policy``).

``PassivityController`` is one satellite's controller, ``PassivityTeam`` all satellites' at
once; both apply the law ``baselines.control.passivity.law.thrust_from_observation`` (6.10),
(6.14), (6.34)-(6.35) to the env's local observations, with the gains of
``gains_for_constellation`` for the env's constellation size, and saturate the thrust to the
per-axis bound. The action is the one the env maps to that thrust
(``sc_envs.envs.areostationary_phasing.gated.action_from_thrust``: τ/τ_max on v0, the inverse
of v1's dead-zone cubic map), so the law flies the same on both versions. Notation as
``baselines.control.passivity.law``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    PassivityGains,
    gains_for_constellation,
    thrust_from_observation,
)
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams
from sc_envs.envs.areostationary_phasing.gated import action_from_thrust

__all__ = ["PassivityController", "PassivityTeam"]


def _problem_of(env: Any) -> AreostationaryParams:
    problem = env.unwrapped.reference_problem() if hasattr(env, "unwrapped") else None
    if not isinstance(problem, AreostationaryParams):
        raise TypeError(
            "passivity policy: env.unwrapped.reference_problem() must return "
            f"AreostationaryParams, got {type(problem).__name__}"
        )
    return problem


class _PassivityPolicyBase:
    """Shared reset logic: the env's task model and the gains for its constellation size."""

    def __init__(self, gains: PassivityGains | None = None) -> None:
        self._fixed_gains = gains
        self.gains = SAMPLED_DATA_GAINS if gains is None else gains
        self.problem: AreostationaryParams | None = None
        self.peak_command_N = np.zeros(2)

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.problem = _problem_of(env)
        if self._fixed_gains is None:
            self.gains = gains_for_constellation(
                self.problem.n_satellites, SAMPLED_DATA_GAINS,
                spacing_tolerance_rad=self.problem.spacing_tolerance_rad)
        self.peak_command_N = np.zeros(2)


class PassivityController(_PassivityPolicyBase):
    """One satellite's passivity controller (the ``Policy`` protocol of baselines.policy).

    The action is the saturated thrust (6.10) over the per-axis bound, in [-1, 1]. Its chain
    position needs no constructor argument: the link masks of the observation carry it (an
    end satellite has one link, (6.9)). ``peak_command_N`` keeps the largest commanded
    |thrust| per axis before saturation since ``reset``.

    Args:
        gains: controller gains; default: ``SAMPLED_DATA_GAINS`` (the env holds thrust over
            its control step) scaled to the env's N by ``gains_for_constellation`` at reset.
    """

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("PassivityController.predict called before reset(env)")
        thrust = thrust_from_observation(observation, self.problem, self.gains)
        self.peak_command_N = np.maximum(self.peak_command_N, np.abs(thrust))
        action = action_from_thrust(self.problem, thrust).astype(np.float32)
        return action, state


class PassivityTeam(_PassivityPolicyBase):
    """All agents' controllers at once: ``predict(obs_dict) -> (action_dict, None)``.

    Identical to one ``PassivityController`` per agent (the law is row-local) but a single
    vectorised call. Gains as ``PassivityController``.
    """

    def predict(self, observations: dict, state=None, episode_start=None,
                deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("PassivityTeam.predict called before reset(env)")
        agents = list(observations)
        thrust = thrust_from_observation(
            np.array([observations[a] for a in agents]), self.problem, self.gains
        )
        self.peak_command_N = np.maximum(self.peak_command_N, np.abs(thrust).max(axis=0))
        actions = action_from_thrust(self.problem, thrust).astype(np.float32)
        return dict(zip(agents, actions)), state

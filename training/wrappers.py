"""Training-only reward wrappers, named by a hyperparameter entry's ``env_wrapper`` key.

They change what the learner is paid, never what it observes or how the env evolves, and
the training script applies them to the training envs only: ``Monitor`` (inside them) logs
the benchmark env's own returns, and ``EvalCallback`` measures the unwrapped env, so the
learning curves are directly comparable with the reference policies' returns.

Potential-based shaping (Ng, Harada & Russell 1999): r' = r + γ Φ(s') - Φ(s), with Φ(s') := 0
when the episode terminates (absorbing goal state) and the learner's own discount γ. For
every γ this leaves the set of optimal policies of the discounted problem unchanged; with
γ = 1 the shaped return of an episode is the env's return + Φ(s_T) - Φ(s_0).
"""

from __future__ import annotations

import math

import gymnasium as gym

__all__ = ["PointingErrorShaping", "PotentialShaping", "SlewTimeToGoShaping",
           "slew_time_to_go_s"]

# Table 3.4 analog for the x and y axes (results/slew/slew_models.md): t_f = a sqrt(θ).
SLEW_MODEL_A_S_PER_SQRT_RAD = 14.4366


def _check_positive(name: str, value) -> float:
    if not (isinstance(value, (int, float)) and value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return float(value)


def slew_time_to_go_s(attitude_error_rad: float, rate_norm_rad_s: float,
                      a_s_per_sqrt_rad: float = SLEW_MODEL_A_S_PER_SQRT_RAD) -> float:
    """Estimated time to go of a rest-to-rest slew [s].

    The bang-bang eigenaxis time from rest, a sqrt(θ) (the Table 3.4 model, θ [rad]), plus
    the time to null the body rate at the same angular acceleration α = 4 / a^2 [rad/s^2]:
    ||ω|| / α = a^2 ||ω|| / 4 (ω [rad/s]). Zero at the goal, increasing in both errors.
    """
    if attitude_error_rad < 0 or rate_norm_rad_s < 0:
        raise ValueError("attitude error and rate norm must be non-negative, got "
                         f"{attitude_error_rad!r} rad and {rate_norm_rad_s!r} rad/s")
    a = a_s_per_sqrt_rad
    return a * math.sqrt(attitude_error_rad) + 0.25 * a * a * rate_norm_rad_s


class PotentialShaping(gym.Wrapper):
    """r' = r + γ Φ(s') - Φ(s), Φ(s') := 0 on termination; subclasses define ``potential``
    of the ``info`` the env returns with each state (reset and step).

    Args:
        env: the env to shape.
        gamma: the learner's discount (the training script passes the algorithm's), in (0, 1].
    """

    def __init__(self, env: gym.Env, gamma: float = 0.99) -> None:
        super().__init__(env)
        if not (isinstance(gamma, (int, float)) and 0.0 < gamma <= 1.0):
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        self.gamma = float(gamma)
        self._potential = 0.0

    def potential(self, info: dict) -> float:
        raise NotImplementedError

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        self._potential = self.potential(info)
        return observation, info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        after = 0.0 if terminated else self.potential(info)
        shaped = float(reward) + self.gamma * after - self._potential
        self._potential = after
        return observation, shaped, terminated, truncated, info


class SlewTimeToGoShaping(PotentialShaping):
    """Shaping of ``sc_envs/Slew-v0`` with Φ = -(estimated time to go) [s].

    Φ is ``slew_time_to_go_s`` of the ``attitude_error_deg`` and ``rate_norm_rad_s`` the env
    reports. The env's reward (minus the slew time and the priced energy, in seconds) is
    otherwise flat: every step costs the same until the 0.1 deg / 1e-3 rad/s goal is hit,
    which a random policy never does.

    Args:
        env: a Slew-v0 env (any env whose ``info`` has those two keys).
        gamma: the learner's discount, in (0, 1].
        a_s_per_sqrt_rad: the slew-time model coefficient a [s / sqrt(rad)], > 0.
    """

    def __init__(self, env: gym.Env, gamma: float = 0.99,
                 a_s_per_sqrt_rad: float = SLEW_MODEL_A_S_PER_SQRT_RAD) -> None:
        super().__init__(env, gamma)
        self.a_s_per_sqrt_rad = _check_positive("a_s_per_sqrt_rad", a_s_per_sqrt_rad)

    def potential(self, info: dict) -> float:
        return -slew_time_to_go_s(math.radians(info["attitude_error_deg"]),
                                  info["rate_norm_rad_s"], self.a_s_per_sqrt_rad)


class PointingErrorShaping(PotentialShaping):
    """Shaping of ``sc_envs/MultiTargetPointing-v0`` with Φ = -w e_q of the upcoming target.

    e_q = 2 sin(θ/4) is the pointing-error measure the env charges at each observation node
    (its reward unit), here for the *upcoming* target (θ = ``info["pointing_error_deg"]``).
    The env pays only at the scheduled nodes; Φ pays for closing in on the next target at
    every step. Φ is a function of the state (attitude and time, which fixes the upcoming
    target), so the shaping keeps the optimal policies.

    Args:
        env: a MultiTargetPointing-v0 env (any env whose ``info`` has that key).
        gamma: the learner's discount, in (0, 1].
        weight: w, the price of one unit of e_q in the potential [-], > 0.
    """

    def __init__(self, env: gym.Env, gamma: float = 0.99, weight: float = 1.0) -> None:
        super().__init__(env, gamma)
        self.weight = _check_positive("weight", weight)

    def potential(self, info: dict) -> float:
        return -self.weight * 2.0 * math.sin(0.25 * math.radians(info["pointing_error_deg"]))

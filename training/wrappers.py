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


def slew_time_to_go_s(error_vector, error_scalar: float, rate_rad_s,
                      a_s_per_sqrt_rad: float = SLEW_MODEL_A_S_PER_SQRT_RAD) -> float:
    """Estimated time to go of a rest-to-rest slew [s], from the error quaternion and rate.

    The error angle θ = 2 atan2(||q_v||, q_s) [rad] and its rate θ̇ = ω · d [rad/s] (d =
    q_v / ||q_v|| the error axis; from q̇_e = 1/2 q_e ⊗ [ω; 0], (2.69)) are driven to zero
    as a double integrator with |θ̈| <= α = 4 / a^2 [rad/s^2], the acceleration of the
    Table 3.4 model t_f = a sqrt(θ) (from rest the estimate is exactly a sqrt(θ)); the
    minimum time of that double integrator is closed form (bang-bang, one switch). The
    rate across the axis, ω - θ̇ d, adds the time to null it at the same acceleration.

    Args:
        error_vector: q_e,v (3,) [-]; error_scalar: q_e,s >= 0 [-]; rate_rad_s: ω (3,)
            [rad/s]; a_s_per_sqrt_rad: a [s / sqrt(rad)].
    """
    q1, q2, q3 = (float(v) for v in error_vector)
    w1, w2, w3 = (float(v) for v in rate_rad_s)
    alpha = 4.0 / (a_s_per_sqrt_rad * a_s_per_sqrt_rad)
    sin_half = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3)
    theta = 2.0 * math.atan2(sin_half, abs(float(error_scalar)))
    if sin_half > 0.0:
        d1, d2, d3 = q1 / sin_half, q2 / sin_half, q3 / sin_half
        theta_dot = w1 * d1 + w2 * d2 + w3 * d3
        p1, p2, p3 = w1 - theta_dot * d1, w2 - theta_dot * d2, w3 - theta_dot * d3
    else:
        theta_dot, (p1, p2, p3) = 0.0, (w1, w2, w3)
    half_y2 = 0.5 * theta_dot * theta_dot
    if theta + theta_dot * abs(theta_dot) / (2.0 * alpha) >= 0.0:  # on or above the curve
        along = (theta_dot + 2.0 * math.sqrt(alpha * theta + half_y2)) / alpha
    else:  # closing too fast to stop: overshoot, then come back
        along = (-theta_dot + 2.0 * math.sqrt(max(half_y2 - alpha * theta, 0.0))) / alpha
    return along + math.sqrt(p1 * p1 + p2 * p2 + p3 * p3) / alpha


class PotentialShaping(gym.Wrapper):
    """r' = r + γ Φ(s') - Φ(s), Φ(s') := 0 on termination; subclasses define ``potential``
    of the observation and ``info`` the env returns with each state (reset and step).

    With γ the learner's discount the optimal policy is unchanged (Ng, Harada & Russell
    1999). With γ = 1 the episode's shaping terms sum to Φ(s_T) - Φ(s_0) (the invariance
    is then approximate for a discounting learner), and a negative Φ no longer pays
    (1 - γ)|Φ| per step for standing still, which matters where that is comparable with
    the step cost (Slew-v0, see ``training/hyperparams/ppo.yml``).

    Args:
        env: the env to shape.
        gamma: the shaping's discount, in (0, 1]; the training script passes the
            algorithm's unless the hyperparameter entry gives one.
    """

    def __init__(self, env: gym.Env, gamma: float = 0.99) -> None:
        super().__init__(env)
        if not (isinstance(gamma, (int, float)) and 0.0 < gamma <= 1.0):
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        self.gamma = float(gamma)
        self._potential = 0.0

    def potential(self, observation, info: dict) -> float:
        raise NotImplementedError

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        self._potential = self.potential(observation, info)
        return observation, info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        after = 0.0 if terminated else self.potential(observation, info)
        shaped = float(reward) + self.gamma * after - self._potential
        self._potential = after
        return observation, shaped, terminated, truncated, info


class SlewTimeToGoShaping(PotentialShaping):
    """Shaping of ``sc_envs/Slew-v0`` with Φ = -(estimated time to go) [s].

    Φ is ``slew_time_to_go_s`` of the observed error quaternion and body rate (the rate
    unscaled with the env's ``params.rate_bound_rad_s``). The env's reward (minus the slew
    time and the priced energy, in seconds) is otherwise flat: every step costs the same
    until the 0.1 deg / 1e-3 rad/s goal is hit, which a random policy never does.

    Args:
        env: a Slew-v0 env.
        gamma: the learner's discount, in (0, 1].
        a_s_per_sqrt_rad: the slew-time model coefficient a [s / sqrt(rad)], > 0.
    """

    def __init__(self, env: gym.Env, gamma: float = 0.99,
                 a_s_per_sqrt_rad: float = SLEW_MODEL_A_S_PER_SQRT_RAD) -> None:
        super().__init__(env, gamma)
        self.a_s_per_sqrt_rad = _check_positive("a_s_per_sqrt_rad", a_s_per_sqrt_rad)
        params = getattr(env.unwrapped, "params", None)
        if params is None or not hasattr(params, "rate_bound_rad_s"):
            raise ValueError("SlewTimeToGoShaping needs a Slew-v0 env (params.rate_bound_rad_s)")
        self._rate_bound = [float(v) for v in params.rate_bound_rad_s]

    def potential(self, observation, info: dict) -> float:
        rate = [float(observation[4 + i]) * self._rate_bound[i] for i in range(3)]
        return -slew_time_to_go_s(observation[:3], observation[3], rate, self.a_s_per_sqrt_rad)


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

    def potential(self, observation, info: dict) -> float:
        return -self.weight * 2.0 * math.sin(0.25 * math.radians(info["pointing_error_deg"]))

"""Simple reference controllers: eigenaxis quaternion feedback, tangential thrust, random, zero.

Each class follows the ``Policy`` protocol of ``baselines.policy``: ``reset(env, seed)`` reads
what the controller needs through ``env.unwrapped.reference_problem()`` (never private
attributes), ``predict(observation)`` maps the env's own observation to its normalised action.

Eigenaxis feedback (Wie, Weiss & Arapostathis 1989, the thesis' ref. [8]) with a slew-rate
limit in the manner of Wie & Lu (1995, rate- and control-constrained eigenaxis rotations), so
that a large slew coasts at a rate the wheels can hold:

    ω_c = -(ω_n / ζ) q_e,v, scaled down to ||ω_c|| <= ω_max      commanded rate [rad/s]
    τ_body = -2 ζ ω_n J (ω - ω_c) + ω × (J ω + A_r ρ_r)           body torque [N m]
    τ_r = -A_r^+ τ_body, scaled to max_i |τ_ri| <= τ_max            wheel torques [N m]

Unsaturated, τ_body = -K q_e,v - C ω + ω × h with K = 2 ω_n² J, C = 2 ζ ω_n J (the eigenaxis
gains K = k J, C = c J of Wie et al.); small errors (q_e,v ≈ φ / 2) then obey φ̈ + 2 ζ ω_n φ̇
+ ω_n² φ = 0. The wheels act on the body with -A_r τ_r ((3.3): J ω̇ = -ω × h - A_r τ_r),
hence the minus sign of the pseudo-inverse. Scaling the whole torque vector (not clipping
each wheel) keeps its direction, so the rotation stays about the eigenaxis.

Notation:
    q_e = q_d^+ ⊗ q (2.65), q_e,v its vector part (sign-fixed so q_e,s >= 0) [-]
    ω [rad/s], ρ_r [N m s], J [kg m^2], A_r (3 x n_r), A_r^+ its pseudo-inverse
    ω_n [rad/s], ζ [-]     natural frequency and damping of the small-error loop
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sc_envs.constants import R_EARTH_M

__all__ = [
    "EigenaxisPD",
    "RandomPolicy",
    "TangentialThrust",
    "ZeroPolicy",
    "eigenaxis_rate_limit_rad_s",
    "eigenaxis_wheel_torque",
]

#: Fraction of ρ_max the wheels may hold at the rate limit (the rest is margin for errors).
_WHEEL_MOMENTUM_FRACTION = 0.8


def _problem(env: Any):
    return env.unwrapped.reference_problem()


def eigenaxis_rate_limit_rad_s(vehicle, fraction: float = _WHEEL_MOMENTUM_FRACTION) -> float:
    """Largest ||ω|| in any direction whose momentum, spread over the wheels by the
    pseudo-inverse, keeps every |ρ_ri| <= fraction ρ_max [rad/s].

    With zero total momentum J ω = -A_r ρ_r, and torques from A_r^+ keep ρ_r = -A_r^+ J ω,
    so max |ρ_ri| over unit ω is the largest row 2-norm of A_r^+ J.
    """
    spread = np.linalg.pinv(np.asarray(vehicle.actuator_jacobian)) @ vehicle.inertia_kg_m2
    return fraction * vehicle.wheel_momentum_max_Nms / float(np.linalg.norm(spread, axis=1).max())


def eigenaxis_wheel_torque(q_err_vec, omega, rho, vehicle, natural_frequency_rad_s: float,
                           damping: float, rate_limit_rad_s: float,
                           gyroscopic: bool = True) -> np.ndarray:
    """Wheel torques τ_r of the rate-limited eigenaxis law (module docstring) [N m], (n_r,).

    Args:
        q_err_vec: q_e,v with q_e,s >= 0, shape (3,) [-].
        omega: body rate ω, (3,) [rad/s]; rho: wheel momenta ρ_r, (n_r,) [N m s].
        vehicle: ``AgileImager``-like (J, A_r, τ_max).
        natural_frequency_rad_s, damping: ω_n [rad/s], ζ [-].
        rate_limit_rad_s: ω_max [rad/s].
        gyroscopic: add the compensation ω × (J ω + A_r ρ_r).
    """
    inertia = vehicle.inertia_kg_m2
    actuator = np.asarray(vehicle.actuator_jacobian)
    omega_cmd = -(natural_frequency_rad_s / damping) * np.asarray(q_err_vec, dtype=np.float64)
    norm = float(np.linalg.norm(omega_cmd))
    if norm > rate_limit_rad_s:
        omega_cmd *= rate_limit_rad_s / norm
    torque_body = -2.0 * damping * natural_frequency_rad_s * (inertia @ (omega - omega_cmd))
    if gyroscopic:
        torque_body += np.cross(omega, inertia @ omega + actuator @ rho)
    tau = -np.linalg.pinv(actuator) @ torque_body
    peak = float(np.abs(tau).max())
    if peak > vehicle.wheel_torque_max_Nm:
        tau *= vehicle.wheel_torque_max_Nm / peak
    return tau


#: Observation slices (q_e,v, ω / ω_bound, ρ_r / ρ_max) of the attitude envs.
_SLEW_LAYOUT = (slice(0, 3), slice(4, 7), slice(7, 11))
_POINTING_LAYOUT = (slice(0, 3), slice(6, 9), slice(9, 13))


class EigenaxisPD:
    """Rate-limited eigenaxis quaternion feedback (module docstring) for ``Slew-v0`` and
    ``MultiTargetPointing-v0``.

    Reads the error quaternion, scaled rates and wheel momenta from the observation and the
    scales from ``reference_problem()``. The target is the episode's attitude (Slew) or the
    upcoming scheduled observation's (MultiTargetPointing: its first observation entries);
    the pointing env is recognised by its problem's ``node_targets``.

    Measured on Slew-v0 seeds 0-7 (3-171 deg): all succeed, in 21-62 s (the 171 deg slew
    in 62 s against the SCP's 29.5 s), with 0.3-68 J.

    Args:
        natural_frequency_rad_s: ω_n (default 0.25 rad/s: an error of 0.1 rad already asks
            for the full wheel torque; ω_n Δt = 0.125 at the 0.5 s step).
        damping: ζ (default 1, no overshoot of the linear loop).
        rate_limit_rad_s: ω_max, or None for ``eigenaxis_rate_limit_rad_s(vehicle)``.
        gyroscopic: add the gyroscopic compensation (default True).
    """

    def __init__(self, natural_frequency_rad_s: float = 0.25, damping: float = 1.0,
                 rate_limit_rad_s: float | None = None, gyroscopic: bool = True) -> None:
        for name, value in (("natural_frequency_rad_s", natural_frequency_rad_s),
                            ("damping", damping)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"eigenaxis-pd: {name} must be positive, got {value!r}")
        if rate_limit_rad_s is not None and not (math.isfinite(rate_limit_rad_s)
                                                 and rate_limit_rad_s > 0):
            raise ValueError(f"eigenaxis-pd: rate_limit_rad_s must be positive, "
                             f"got {rate_limit_rad_s!r}")
        self.natural_frequency_rad_s = float(natural_frequency_rad_s)
        self.damping = float(damping)
        self.rate_limit_rad_s = rate_limit_rad_s
        self.gyroscopic = bool(gyroscopic)
        self.problem = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.problem = _problem(env)
        vehicle = self.problem.vehicle
        self._rate_limit = (eigenaxis_rate_limit_rad_s(vehicle) if self.rate_limit_rad_s is None
                            else float(self.rate_limit_rad_s))
        self._rate_scale = np.asarray(self.problem.rate_obs_scale_rad_s, dtype=np.float64)
        self._layout = (_POINTING_LAYOUT if hasattr(self.problem, "node_targets")
                        else _SLEW_LAYOUT)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("eigenaxis-pd: predict called before reset(env)")
        obs = np.asarray(observation, dtype=np.float64)
        vehicle = self.problem.vehicle
        q_slice, rate_slice, momentum_slice = self._layout
        omega = obs[rate_slice] * self._rate_scale
        rho = obs[momentum_slice] * vehicle.wheel_momentum_max_Nms
        tau = eigenaxis_wheel_torque(obs[q_slice], omega, rho, vehicle,
                                     self.natural_frequency_rad_s, self.damping,
                                     self._rate_limit, self.gyroscopic)
        return (tau / vehicle.wheel_torque_max_Nm).astype(np.float32), state


class TangentialThrust:
    """Orbit raise by thrust along the velocity, then trim of a and e, for ``OrbitRaise-v0``.

    From the observation (osculating elements in the RTN frame). Raise: full thrust along
    the velocity v̂ (the energy-optimal direction) until a first reaches a_des; the goal
    window (|a - a_des| <= 1 km) is crossed at full thrust, and with e small at that instant
    the episode already succeeds there. Trim, from then on (``trimming``; the osculating a
    oscillates by ~2 km under J2, so the switch is not undone):

        f = k_e [e_T, -2 e_R, 0] - k_a (a - a_des) t̂,   held to the unit ball

    The first term is the steepest descent of ||e|| per unit Δv: for a near-circular orbit
    an impulse changes the eccentricity vector by δe = (2 δv_T r̂ - δv_R t̂) / v (from
    e = ((v² - μ/r) r - (r·v) v) / μ), so -e·δe is largest for δv ∝ [e_T, -2 e_R]. The
    inclination is not controlled (the default task keeps it). Measured on seeds 0-5 of the
    default task: success at 47.33-47.75 h, against the Edelbaum time 47.02 h.

    Args:
        semi_major_axis_gain_per_km: k_a [1/km] (default 0.5: full throttle beyond 2 km).
        eccentricity_gain: k_e [-] (default 1000: full throttle at e = 1e-3).
    """

    def __init__(self, semi_major_axis_gain_per_km: float = 0.5,
                 eccentricity_gain: float = 1000.0) -> None:
        for name, value in (("semi_major_axis_gain_per_km", semi_major_axis_gain_per_km),
                            ("eccentricity_gain", eccentricity_gain)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"tangential-thrust: {name} must be >= 0, got {value!r}")
        self.k_a_per_m = float(semi_major_axis_gain_per_km) / 1e3
        self.k_e = float(eccentricity_gain)
        self.problem = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.problem = _problem(env)
        self.trimming = False

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("tangential-thrust: predict called before reset(env)")
        p = self.problem
        obs = np.asarray(observation, dtype=np.float64)
        # Observation scales of OrbitRaise-v0 (its docstring table).
        a_error_m = obs[0] * 500e3
        e_radial, e_tangential = obs[1] * 0.01, obs[2] * 0.01
        altitude_m = p.altitude_min_m + 0.5 * (obs[3] + 1.0) * (p.altitude_max_m
                                                                 - p.altitude_min_m)
        radius_m = R_EARTH_M + altitude_m
        v_radial = obs[4] * 100.0
        v_tangential = math.sqrt(p.mu_m3_s2 / radius_m) + obs[5] * 100.0
        v_hat = np.array([v_radial, v_tangential, 0.0]) / math.hypot(v_radial, v_tangential)
        if a_error_m < 0.0 and not self.trimming:
            return v_hat.astype(np.float32), state
        # Past a_des once: trim from here on (the osculating a oscillates under J2, so a
        # test on a alone would switch back and forth).
        self.trimming = True
        thrust = self.k_e * np.array([e_tangential, -2.0 * e_radial, 0.0])
        thrust[1] -= self.k_a_per_m * a_error_m
        norm = float(np.linalg.norm(thrust))
        if norm > 1.0:
            thrust /= norm
        return thrust.astype(np.float32), state


class RandomPolicy:
    """Uniform random actions from the env's action space, seeded in ``reset``."""

    def __init__(self) -> None:
        self.space = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.space = env.action_space
        self.space.seed(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.space is None:
            raise RuntimeError("random: predict called before reset(env)")
        return self.space.sample(), state


class ZeroPolicy:
    """The zero action (no torque, no thrust): the do-nothing floor of every table."""

    def __init__(self) -> None:
        self.shape = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.shape = env.action_space.shape

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.shape is None:
            raise RuntimeError("zero: predict called before reset(env)")
        return np.zeros(self.shape, dtype=np.float32), state

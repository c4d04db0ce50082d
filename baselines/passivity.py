"""Distributed passivity-based formation and station-keeping control (thesis Ch. 6).

Each satellite applies the internal feedback laws (6.10) with the coordination input (6.14),
built from the link outputs (6.34) of its own links only, and the decreasing coordination gain
(6.35)-(6.36); gains of Sec. 6.6. The law is written once, vectorised over agents, on the local
observation layout of ``sc_envs.envs.areostationary_core``: row i of the input produces row i
of the output, so a per-agent ``PassivityController`` and the team-level ``PassivityTeam`` are
the same computation.

Notation:
    r, v, ω                 own radius [m], radial speed [m/s], angular rate [rad/s]
    r_d, ω_d                areostationary radius [m] and rate sqrt(μ/r_d^3) [rad/s]
    e_ahead, e_behind       spacing errors θ_{i-1} - θ_i - θ_d and θ_i - θ_{i+1} - θ_d of
                            the satellite's links [rad]; h_l(θ_l^rel) = e_l, (6.34)
    u_i = -Σ_l D_il h_l     coordination input (6.14) = e_ahead - e_behind for the chain (6.9)
    k_r [N/m], k_v [N s/m]  radial gains of (6.10a) as printed (not multiplied by m, so the
                            closed loop (6.11b) reads -(k_v/m) v - (k_r/m)(r - r_d))
    k_ω [m/s per rad]       rate gain of (6.10b); (6.11c) then has -k_ω (ω - ω_d) / r
    k_c(t) [s^2 per rad]    coordination gain (6.35), decreasing from k̄_c to k̲_c, rate c/t_f
    V                       storage function (6.26), V = Σ k_c/2 (ω_i - ω_d)^2 + Σ T_l with
                            T_l = (θ_l^rel - θ_d)^2 / 2 from (6.24) and (6.34)
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar_chain import (
    SCALAR_MAX_SATELLITES,
    moon_accel_columns,
    moon_accel_scalar,
    planar_rhs_columns,
    rk4_columns,
    rk4_held_scalar,
)
from sc_envs.envs.areostationary_core import (
    OBS_HAS_AHEAD,
    OBS_HAS_BEHIND,
    OBS_RADIAL_SPEED,
    OBS_RADIUS_ERROR,
    OBS_RATE_ERROR,
    OBS_SPACING_AHEAD,
    OBS_SPACING_BEHIND,
    OBS_TIME_FRACTION,
    AreostationaryParams,
    sample_initial_conditions,
    spacing_errors,
)

__all__ = [
    "SAMPLED_DATA_GAINS",
    "THESIS_GAINS",
    "PassivityController",
    "PassivityGains",
    "PassivityTeam",
    "closed_loop_rhs",
    "closed_loop_step_scalar",
    "coordination_gain",
    "plot_areostationary",
    "simulate_areostationary",
    "storage_function",
    "storage_rate",
    "thrust_from_observation",
    "thrust_from_states",
]


@dataclass(frozen=True)
class PassivityGains:
    """Gains of (6.10), (6.35); defaults are the thesis' Sec. 6.6 values.

    Attributes:
        k_r: radial position gain [N/m]; k_v: radial speed gain [N s/m]; k_omega: rate gain
        [m/s per rad]; k_c_initial, k_c_final: k̄_c > k̲_c > 0 [s^2 per rad]; c_decay: c > 0;
        formation_time_s: t_f of (6.35) [s] (thesis: 355 sols).
    """

    k_r: float = 1.0e-5
    k_v: float = 1.0e-4
    k_omega: float = 1.0e4
    k_c_initial: float = 1.0e11
    k_c_final: float = 1.0e9
    c_decay: float = 30.0
    formation_time_s: float = 355.0 * SOL_S

    def __post_init__(self) -> None:
        for name in ("k_r", "k_v", "k_omega", "k_c_initial", "k_c_final", "c_decay",
                     "formation_time_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PassivityGains.{name} must be positive, got {value!r}")
        if not self.k_c_initial >= self.k_c_final:
            raise ValueError(
                f"PassivityGains: k_c_initial ({self.k_c_initial!r}) must be >= k_c_final "
                f"({self.k_c_final!r}), condition (6.20)"
            )


#: Sec. 6.6 gains, for the continuous-time closed loop the thesis simulates.
THESIS_GAINS = PassivityGains()
#: Sec. 6.6 gains with k_v raised for a zero-order-hold implementation at h = 600 s. Holding
#: the thrust delays the radial feedback by about h/2, which removes damping of about
#: (k_r + 3 m ω_d^2) h / 2 = 3.5e-3 N s/m from the radial loop (6.19); the thesis'
#: k_v = 1e-4 N s/m is far below that and the sampled loop diverges within a few sols.
#: k_v = 0.05 N s/m gives (6.19) a damping ratio of 0.79 and leaves k_r, k_ω and k_c as printed.
SAMPLED_DATA_GAINS = replace(THESIS_GAINS, k_v=5.0e-2)


def coordination_gain(t_s, gains: PassivityGains) -> tuple[np.ndarray, np.ndarray]:
    """k_c(t) and its derivative, implements (6.35)-(6.36).

    Args:
        t_s: time since the start of formation [s], scalar or array.
        gains: controller gains.

    Returns:
        (k_c [s^2/rad], dk_c/dt [s/rad]).
    """
    span = gains.k_c_initial - gains.k_c_final
    decay = np.exp(-gains.c_decay * np.asarray(t_s, dtype=np.float64) / gains.formation_time_s)
    return span * decay + gains.k_c_final, -gains.c_decay / gains.formation_time_s * span * decay


def thrust_from_observation(
    observation: np.ndarray, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """Commanded thrust of (6.10) with (6.14), (6.34), (6.35), before saturation.

    Args:
        observation: local observation(s), shape (..., OBS_DIM) in the layout of
            ``areostationary_core`` (float32 or float64); each row is one agent.
        params: the task model (scales, m, μ, r_d, ω_d, episode duration).
        gains: controller gains.

    Returns:
        [τ_r, τ_θ] [N], shape (..., 2); row i depends on row i of ``observation`` only.
    """
    obs = np.asarray(observation, dtype=np.float64)
    radius_err = obs[..., OBS_RADIUS_ERROR] * params.radius_scale_m
    radius = params.radius_desired_m + radius_err
    speed = obs[..., OBS_RADIAL_SPEED] * params.radial_speed_scale_m_s
    rate_err = obs[..., OBS_RATE_ERROR] * params.rate_scale_rad_s
    rate = params.omega_desired_rad_s + rate_err
    t_s = obs[..., OBS_TIME_FRACTION] * params.episode_duration_s
    u = (obs[..., OBS_HAS_AHEAD] * obs[..., OBS_SPACING_AHEAD]
         - obs[..., OBS_HAS_BEHIND] * obs[..., OBS_SPACING_BEHIND])
    k_c, _ = coordination_gain(t_s, gains)
    m = params.mass_kg
    thrust = np.empty((*obs.shape[:-1], 2))
    thrust[..., 0] = (m * (params.mu_m3_s2 / radius**2 - radius * rate**2)
                      - gains.k_v * speed - gains.k_r * radius_err)
    thrust[..., 1] = m * (2.0 * speed * rate - gains.k_omega * rate_err + radius * u / k_c)
    return thrust


def thrust_from_states(
    states: np.ndarray, t_s: float, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """The same law as ``thrust_from_observation`` evaluated on the exact states (float64, no
    observation scaling or clipping), for continuous-time closed-loop simulation.

    Args:
        states: (N, 4) [m, m/s, rad/s, rad] ordered along the chain; t_s: time [s].
        params, gains: task model and gains.

    Returns:
        (N, 2) commanded thrust [N] before saturation.
    """
    radius, speed, rate = states[:, 0], states[:, 1], states[:, 2]
    err = spacing_errors(params, states)
    u = np.zeros(params.n_satellites)
    u[1:] += err
    u[:-1] -= err
    k_c, _ = coordination_gain(t_s, gains)
    m = params.mass_kg
    thrust = np.empty((params.n_satellites, 2))
    thrust[:, 0] = (m * (params.mu_m3_s2 / radius**2 - radius * rate**2) - gains.k_v * speed
                    - gains.k_r * (radius - params.radius_desired_m))
    thrust[:, 1] = m * (2.0 * speed * rate - gains.k_omega * (rate - params.omega_desired_rad_s)
                        + radius * u / k_c)
    return thrust


def closed_loop_rhs(
    params: AreostationaryParams, gains: PassivityGains, moon_phases_rad: np.ndarray, *,
    saturate: bool = True,
) -> tuple[Callable[[np.ndarray, float, np.ndarray], np.ndarray], dict]:
    """Fused right-hand side of the closed loop: (6.7) with the thrust (6.10) at every call.

    The arithmetic and its order are those of ``thrust_from_states`` (``math.exp`` for the
    scalar k_c(t) of (6.35)) followed by ``planar.planar_rhs``; the terms r ω^2, μ/r^2 and
    2 v ω, common to both, are computed once. State in column form (4, N), rows [r, v, ω, θ]
    ordered along the chain, as in ``sc_envs.dynamics.planar_chain``.

    Args:
        params: task model (m, μ, r_d, ω_d, θ_d, thrust bound; ``moons`` and
            ``moon_force_per_stage`` select the moon force).
        gains: controller gains.
        moon_phases_rad: (2,) moon angles at t = 0 [rad].
        saturate: clip the thrust to the per-axis bound before it enters (6.7).

    Returns:
        (rhs, io): ``rhs(X, t_s, out) -> out`` writes dX/dt (4, N) into ``out``; ``io`` is a
        dict: set ``io["held_force"]`` to the moon force (a_r, a_θ) [m/s^2] held over a step
        (if moons and not per stage), read ``io["thrust"]``, the commanded (τ_r, τ_θ) [N]
        before saturation of the last call.
    """
    m = params.mass_kg
    mu = params.mu_m3_s2
    r_d, omega_d = params.radius_desired_m, params.omega_desired_rad_s
    theta_d = params.spacing_desired_rad
    k_r, k_v, k_omega = gains.k_r, gains.k_v, gains.k_omega
    span = gains.k_c_initial - gains.k_c_final
    k_c_final, c_decay, t_f = gains.k_c_final, gains.c_decay, gains.formation_time_s
    tau_max = params.thrust_max_N
    per_stage_moons = params.moons and params.moon_force_per_stage
    padded_err = np.zeros(params.n_satellites + 1)  # [0, e_1 .. e_M, 0], (6.34)
    err, err_ahead, err_behind = padded_err[1:-1], padded_err[:-1], padded_err[1:]
    io: dict = {"held_force": None, "thrust": None}

    def rhs(columns: np.ndarray, t_s: float, out: np.ndarray) -> np.ndarray:
        radius, speed, rate, theta = columns
        np.subtract(theta[:-1], theta[1:], out=err)
        np.subtract(err, theta_d, out=err)
        u = err_ahead - err_behind  # (6.14) for the chain (6.9)
        k_c = span * math.exp(-c_decay * t_s / t_f) + k_c_final
        gravity = mu / (radius * radius)
        centripetal = radius * (rate * rate)
        coriolis = 2.0 * speed * rate
        thrust_r = m * (gravity - centripetal) - k_v * speed - k_r * (radius - r_d)
        thrust_t = m * (coriolis - k_omega * (rate - omega_d) + radius * u / k_c)
        io["thrust"] = (thrust_r, thrust_t)
        if saturate:
            thrust_r = np.minimum(np.maximum(thrust_r, -tau_max), tau_max)
            thrust_t = np.minimum(np.maximum(thrust_t, -tau_max), tau_max)
        if per_stage_moons:
            force = moon_accel_columns(radius, theta, t_s, moon_phases_rad, mu=mu)
        else:
            force = io["held_force"]
        accel_r = thrust_r / m
        accel_t = thrust_t / m
        if force is not None:
            accel_r = accel_r + force[0]
            accel_t = accel_t + force[1]
        out[0] = speed
        np.add(centripetal - gravity, accel_r, out=out[1])
        np.divide(accel_t - coriolis, radius, out=out[2])
        out[3] = rate
        return out

    return rhs, io


def closed_loop_step_scalar(
    params: AreostationaryParams, gains: PassivityGains, rows: list, t_s: float,
    held_force: list | None, *, saturate: bool = True,
) -> tuple[list, list]:
    """One RK4 control step of ``closed_loop_rhs`` on lists of floats, for short chains.

    The arithmetic of ``closed_loop_rhs`` and ``planar_chain.rk4_columns`` in the same order,
    per satellite in floats (see ``planar_chain.SCALAR_MAX_SATELLITES``), so equal to the
    column path bit for bit. The moon force is held over the step.

    Args:
        params, gains: task model and gains (``params.n_substeps`` RK4 sub-steps).
        rows: [[r, v, ω, θ]] per satellite at t_s, ordered along the chain.
        t_s: time at the start of the step [s].
        held_force: [(a_r, a_θ)] per satellite [m/s^2], or None (no moons).
        saturate: clip the thrust to the per-axis bound.

    Returns:
        (rows at t_s + h, [(τ_r, τ_θ)] commanded at (rows, t_s) before saturation [N]).
    """
    m = params.mass_kg
    mu = params.mu_m3_s2
    r_d, omega_d = params.radius_desired_m, params.omega_desired_rad_s
    theta_d = params.spacing_desired_rad
    k_r, k_v, k_omega = gains.k_r, gains.k_v, gains.k_omega
    span = gains.k_c_initial - gains.k_c_final
    k_c_final, c_decay, t_f = gains.k_c_final, gains.c_decay, gains.formation_time_s
    tau_max = params.thrust_max_N
    force = held_force if held_force is not None else [(0.0, 0.0)] * len(rows)
    moons = held_force is not None

    def derivatives(radii, speeds, rates, thetas, t):
        err = [0.0, *[a - b - theta_d for a, b in itertools.pairwise(thetas)], 0.0]
        k_c = span * math.exp(-c_decay * t / t_f) + k_c_final
        d_speed, d_rate, thrust = [], [], []
        for r, v, w, (f_r, f_t), err_ahead, err_behind in zip(
                radii, speeds, rates, force, err, err[1:]):
            u = err_ahead - err_behind  # (6.14)
            gravity = mu / (r * r)
            centripetal = r * (w * w)
            coriolis = 2.0 * v * w
            tau_r = m * (gravity - centripetal) - k_v * v - k_r * (r - r_d)
            tau_t = m * (coriolis - k_omega * (w - omega_d) + r * u / k_c)
            thrust.append((tau_r, tau_t))
            if saturate:  # = min(max(τ, -τ_max), τ_max), without the two calls
                tau_r = tau_max if tau_r > tau_max else -tau_max if tau_r < -tau_max else tau_r
                tau_t = tau_max if tau_t > tau_max else -tau_max if tau_t < -tau_max else tau_t
            if moons:
                accel_r, accel_t = tau_r / m + f_r, tau_t / m + f_t
            else:
                accel_r, accel_t = tau_r / m, tau_t / m
            d_speed.append(centripetal - gravity + accel_r)
            d_rate.append((accel_t - coriolis) / r)
        return d_speed, d_rate, thrust

    h = params.control_step_s / params.n_substeps
    half = 0.5 * h
    sixth = h / 6.0
    radii, speeds, rates, thetas = (list(column) for column in zip(*rows))
    t = t_s
    commanded = None
    for _ in range(params.n_substeps):
        dv_1, dw_1, thrust = derivatives(radii, speeds, rates, thetas, t)
        commanded = thrust if commanded is None else commanded
        stage_2 = ([r + half * v for r, v in zip(radii, speeds)],
                   [v + half * a for v, a in zip(speeds, dv_1)],
                   [w + half * a for w, a in zip(rates, dw_1)],
                   [q + half * w for q, w in zip(thetas, rates)])
        dv_2, dw_2, _ = derivatives(*stage_2, t + half)
        stage_3 = ([r + half * v for r, v in zip(radii, stage_2[1])],
                   [v + half * a for v, a in zip(speeds, dv_2)],
                   [w + half * a for w, a in zip(rates, dw_2)],
                   [q + half * w for q, w in zip(thetas, stage_2[2])])
        dv_3, dw_3, _ = derivatives(*stage_3, t + half)
        stage_4 = ([r + h * v for r, v in zip(radii, stage_3[1])],
                   [v + h * a for v, a in zip(speeds, dv_3)],
                   [w + h * a for w, a in zip(rates, dw_3)],
                   [q + h * w for q, w in zip(thetas, stage_3[2])])
        dv_4, dw_4, _ = derivatives(*stage_4, t + h)
        # X + (h/6) (k1 + 2 (k2 + k3) + k4) with k = [v, dv/dt, dω/dt, ω] of each stage
        radii, speeds, rates, thetas = (
            [x + sixth * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(*rows_k)]
            for rows_k in ((radii, speeds, stage_2[1], stage_3[1], stage_4[1]),
                           (speeds, dv_1, dv_2, dv_3, dv_4),
                           (rates, dw_1, dw_2, dw_3, dw_4),
                           (thetas, rates, stage_2[2], stage_3[2], stage_4[2])))
        t = t + h
    return [list(row) for row in zip(radii, speeds, rates, thetas)], commanded


def storage_function(
    states: np.ndarray, t_s, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """V(t, x, x̄) of (6.26) at the equilibrium ω̄ = ω_d, θ̄^rel = θ_d (6.18) [rad^2].

    Args:
        states: (..., N, 4) [m, m/s, rad/s, rad]; t_s: time [s], broadcast with (...).
        params, gains: task model and gains.

    Returns:
        V, shape (...).
    """
    states = np.asarray(states, dtype=np.float64)
    k_c, _ = coordination_gain(t_s, gains)
    rate_err = states[..., 2] - params.omega_desired_rad_s
    err = spacing_errors(params, states)
    return 0.5 * k_c * np.sum(rate_err**2, axis=-1) + 0.5 * np.sum(err**2, axis=-1)


def storage_rate(
    states: np.ndarray, t_s, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """dV/dt along the unsaturated closed loop (6.11), implements (6.30) [rad^2/s]:
    -k_c k_ω Σ (ω_i - ω_d)^2 / r_i + (dk_c/dt)/2 Σ (ω_i - ω_d)^2 <= 0."""
    states = np.asarray(states, dtype=np.float64)
    k_c, k_c_dot = coordination_gain(t_s, gains)
    rate_err_sq = (states[..., 2] - params.omega_desired_rad_s) ** 2
    return (-k_c * gains.k_omega * np.sum(rate_err_sq / states[..., 0], axis=-1)
            + 0.5 * k_c_dot * np.sum(rate_err_sq, axis=-1))


def _problem_of(env: Any) -> AreostationaryParams:
    problem = env.unwrapped.reference_problem() if hasattr(env, "unwrapped") else None
    if not isinstance(problem, AreostationaryParams):
        raise TypeError(
            "passivity policy: env.unwrapped.reference_problem() must return "
            f"AreostationaryParams, got {type(problem).__name__}"
        )
    return problem


class PassivityController:
    """One satellite's passivity controller (the ``Policy`` protocol of baselines.policy).

    The action is the saturated thrust (6.10) over the per-axis bound, in [-1, 1]. Its chain
    position needs no constructor argument: the link masks of the observation carry it (an
    end satellite has one link, (6.9)). ``peak_command_N`` keeps the largest commanded
    |thrust| per axis before saturation since ``reset``.

    Args:
        gains: controller gains; default ``SAMPLED_DATA_GAINS`` (the env holds thrust over
            its control step).
    """

    def __init__(self, gains: PassivityGains | None = None) -> None:
        self.gains = SAMPLED_DATA_GAINS if gains is None else gains
        self.problem: AreostationaryParams | None = None
        self.peak_command_N = np.zeros(2)

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.problem = _problem_of(env)
        self.peak_command_N = np.zeros(2)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("PassivityController.predict called before reset(env)")
        thrust = thrust_from_observation(observation, self.problem, self.gains)
        self.peak_command_N = np.maximum(self.peak_command_N, np.abs(thrust))
        action = np.clip(thrust / self.problem.thrust_max_N, -1.0, 1.0).astype(np.float32)
        return action, state


class PassivityTeam:
    """All agents' controllers at once: ``predict(obs_dict) -> (action_dict, None)``.

    Identical to one ``PassivityController`` per agent (the law is row-local) but a single
    vectorised call.
    """

    def __init__(self, gains: PassivityGains | None = None) -> None:
        self.gains = SAMPLED_DATA_GAINS if gains is None else gains
        self.problem: AreostationaryParams | None = None
        self.peak_command_N = np.zeros(2)

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.problem = _problem_of(env)
        self.peak_command_N = np.zeros(2)

    def predict(self, observations: dict, state=None, episode_start=None,
                deterministic: bool = True):
        if self.problem is None:
            raise RuntimeError("PassivityTeam.predict called before reset(env)")
        agents = list(observations)
        thrust = thrust_from_observation(
            np.array([observations[a] for a in agents]), self.problem, self.gains
        )
        self.peak_command_N = np.maximum(self.peak_command_N, np.abs(thrust).max(axis=0))
        # = np.clip(thrust / τ_max, -1, 1), without its Python-level dispatch
        actions = np.minimum(np.maximum(thrust / self.problem.thrust_max_N, -1.0), 1.0)
        actions = actions.astype(np.float32)
        return dict(zip(agents, actions)), state


def _run_columns(params, gains, states, phases, feedback, saturate):
    """The closed loop of ``simulate_areostationary`` on the column-form kernels.

    Returns (states (K + 1, N, 4), commanded thrust (K + 1, N, 2)) for K = params.n_steps.
    """
    n, n_steps, dt = params.n_satellites, params.n_steps, params.control_step_s
    tau_max = params.thrust_max_N
    mu = params.mu_m3_s2
    rhs, io = closed_loop_rhs(params, gains, phases, saturate=saturate)
    held_moons = params.moons and not params.moon_force_per_stage
    # column form (4, N) and (2, N) per step in the loop, transposed once at the end
    x_cols = np.empty((n_steps + 1, 4, n))
    thrust_cols = np.empty((n_steps + 1, 2, n))
    k1 = np.empty((4, n))
    columns = states.T.copy()
    x_cols[0] = columns
    for k in range(n_steps):
        t = k * dt  # = t_hist[k], as a Python float
        if held_moons:  # held over the step, as propagate_step does
            io["held_force"] = moon_accel_columns(columns[0], columns[3], t, phases, mu=mu)
        rhs(columns, t, k1)  # the commanded thrust at the step start, and the first RK4 stage
        thrust_r, thrust_t = io["thrust"]
        thrust_cols[k, 0] = thrust_r
        thrust_cols[k, 1] = thrust_t
        if feedback == "continuous":
            step_rhs = rhs
        else:
            held = (thrust_r, thrust_t)
            if saturate:
                held = tuple(np.minimum(np.maximum(a, -tau_max), tau_max) for a in held)
            force = io["held_force"]
            accel_r, accel_t = held[0] / params.mass_kg, held[1] / params.mass_kg
            if force is not None:
                accel_r, accel_t = accel_r + force[0], accel_t + force[1]

            def step_rhs(x, time_s, out, accel_r=accel_r, accel_t=accel_t):
                return planar_rhs_columns(x, accel_r, accel_t, mu=mu, out=out)

        columns = rk4_columns(step_rhs, columns, t, dt, params.n_substeps, k1=k1)
        x_cols[k + 1] = columns
    rhs(columns, n_steps * dt, k1)
    thrust_cols[n_steps] = io["thrust"]
    return x_cols.transpose(0, 2, 1).copy(), thrust_cols.transpose(0, 2, 1).copy()


def _run_scalar(params, gains, states, phases, feedback, saturate):
    """``_run_columns`` per satellite in floats (short chains, moon force held per step)."""
    n, n_steps, dt = params.n_satellites, params.n_steps, params.control_step_s
    tau_max, mass, mu = params.thrust_max_N, params.mass_kg, params.mu_m3_s2
    x_hist = np.empty((n_steps + 1, n, 4))
    thrust_hist = np.empty((n_steps + 1, n, 2))
    x_hist[0] = states
    rows = states.tolist()
    force = None
    for k in range(n_steps):
        t = k * dt
        if params.moons:
            force = moon_accel_scalar([row[0] for row in rows], [row[3] for row in rows], t,
                                      phases, mu=mu)
        if feedback == "continuous":
            rows, commanded = closed_loop_step_scalar(params, gains, rows, t, force,
                                                      saturate=saturate)
        else:
            commanded = thrust_from_states(np.array(rows), t, params, gains)
            held = np.clip(commanded, -tau_max, tau_max) if saturate else commanded
            accel = held / mass if force is None else held / mass + np.array(force)
            rows = [rk4_held_scalar(row, a_r, a_t, dt, params.n_substeps, mu=mu)
                    for row, (a_r, a_t) in zip(rows, accel.tolist())]
        thrust_hist[k] = commanded
        x_hist[k + 1] = rows
    thrust_hist[n_steps] = thrust_from_states(x_hist[n_steps], n_steps * dt, params, gains)
    return x_hist, thrust_hist


def simulate_areostationary(
    n: int = 10,
    sols: float = 355.0,
    seed: int = 0,
    *,
    moons: bool = True,
    control_step_s: float = 600.0,
    feedback: str = "continuous",
    gains: PassivityGains | None = None,
    saturate: bool = True,
    history_stride: int = 10,
    **param_overrides: Any,
) -> dict:
    """Closed-loop phasing of N satellites under the passivity controller (thesis Sec. 6.6).

    The initial conditions are those of ``areostationary_phasing_v0`` reset with ``seed``
    (Sec. 6.5 distribution, random moon angles), and the plant is the env's core.

    Args:
        n: satellites N; sols: simulated time [sol]; seed: initial-condition seed.
        moons: include Phobos and Deimos (6.32).
        control_step_s: integration step h [s] (and the thrust hold time if sampled).
        feedback: ``"continuous"`` evaluates (6.10) at every RK4 stage (the thesis' closed
            loop, default gains ``THESIS_GAINS``); ``"sampled"`` holds the thrust over h like
            the env (default gains ``SAMPLED_DATA_GAINS``).
        gains: override the gains.
        saturate: clip thrust to the per-axis bound (False: the unsaturated law of Sec. 6.4).
        history_stride: keep every k-th step in the returned histories.
        **param_overrides: further ``AreostationaryParams`` fields (e.g. theta0_phobos_rad).

    Returns:
        dict with ``time_to_tolerance_sols`` (first time every link is within the tolerance,
        None if never), ``final_spacing_err_deg_max``, ``final_closing_gap_err_deg`` (gap
        from satellite N back to 1 minus 360/N, = -Σ e_l), ``max_thrust_N`` (peak commanded per
        axis before saturation, over agents and step starts), ``max_thrust_per_axis_N``
        ([radial, tangential]), ``delta_v_m_s`` (per agent, trapezoidal in time),
        ``wall_time_s``, the settings, and ``history`` (numpy arrays: ``t_s`` (K,), ``states``
        (K, N, 4), ``spacing_err_rad`` (K, M), ``thrust_N`` (K, N, 2) commanded,
        ``storage`` (K,) V of (6.26), ``moon_phases_rad`` (2,), ``params``).
    """
    if feedback not in ("continuous", "sampled"):
        raise ValueError(f"simulate_areostationary: feedback must be 'continuous' or "
                         f"'sampled', got {feedback!r}")
    if gains is None:
        gains = THESIS_GAINS if feedback == "continuous" else SAMPLED_DATA_GAINS
    params = AreostationaryParams(n_satellites=n, episode_sols=sols, moons=moons,
                                  control_step_s=control_step_s, **param_overrides)
    rng, _ = seeding.np_random(seed)
    states, phases = sample_initial_conditions(params, rng)
    tau_max = params.thrust_max_N
    dt = params.control_step_s
    n_steps = params.n_steps
    t_hist = np.arange(n_steps + 1) * dt
    started = time.perf_counter()
    run = (_run_scalar if n <= SCALAR_MAX_SATELLITES and not params.moon_force_per_stage
           else _run_columns)
    x_hist, thrust_hist = run(params, gains, states, phases, feedback, saturate)
    wall = time.perf_counter() - started
    err = spacing_errors(params, x_hist)
    within = np.flatnonzero(np.all(np.abs(err) <= params.spacing_tolerance_rad, axis=-1))
    tolerance_step = int(within[0]) if within.size else None
    used = np.clip(thrust_hist, -tau_max, tau_max) if saturate else thrust_hist
    if feedback == "sampled":
        delta_v = np.abs(used[:-1]).sum(axis=(0, 2)) * dt / params.mass_kg
    else:
        magnitude = np.abs(used).sum(axis=2)
        delta_v = 0.5 * (magnitude[:-1] + magnitude[1:]).sum(axis=0) * dt / params.mass_kg
    peak = np.abs(thrust_hist).max(axis=(0, 1))
    keep = slice(None, None, max(1, int(history_stride)))
    return {
        "n": n, "sols": sols, "seed": seed, "moons": moons, "feedback": feedback,
        "control_step_s": dt, "saturate": saturate,
        "time_to_tolerance_sols": None if tolerance_step is None
        else float(t_hist[tolerance_step] / SOL_S),
        "final_spacing_err_deg_max": float(np.degrees(np.abs(err[-1]).max())),
        "final_closing_gap_err_deg": float(np.degrees(-err[-1].sum())),
        "max_thrust_N": float(peak.max()),
        "max_thrust_per_axis_N": peak.tolist(),
        "delta_v_m_s": delta_v.tolist(),
        "wall_time_s": wall,
        "history": {
            "t_s": t_hist[keep], "states": x_hist[keep], "spacing_err_rad": err[keep],
            "thrust_N": thrust_hist[keep],
            "storage": storage_function(x_hist[keep], t_hist[keep], params, gains),
            "moon_phases_rad": phases, "params": params,
        },
    }


def plot_areostationary(history: dict, out_dir: str | Path) -> list[Path]:
    """Figures like thesis Figs. 6.4-6.6 from ``simulate_areostationary(...)["history"]``.

    Writes ``areostationary_states.png`` (r - r_d, v, ω - ω_d, link angles), ``..._thrust.png``
    (τ_r, τ_θ) and ``..._snapshots.png`` (polar views at five times). Agg backend.

    Returns:
        The written paths.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sc_envs.envs.areostationary_phasing import draw_constellation

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    params: AreostationaryParams = history["params"]
    t_sol = np.asarray(history["t_s"]) / SOL_S
    x = np.asarray(history["states"])
    paths = []

    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    series = [(x[..., 0] - params.radius_desired_m) / 1e3, x[..., 1],
              x[..., 2] - params.omega_desired_rad_s,
              np.degrees(-np.diff(x[..., 3], axis=-1))]
    labels = [r"$r - r_d$ [km]", r"$v$ [m/s]", r"$\omega - \omega_d$ [rad/s]",
              r"$\theta_l - \theta_{l+1}$ [deg]"]
    for ax, y, label in zip(axes, series, labels):
        ax.plot(t_sol, y, lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].axhline(np.degrees(params.spacing_desired_rad), color="k", ls=":")
    axes[-1].set_xlabel("time [sol]")
    paths.append(out / "areostationary_states.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    thrust = np.asarray(history["thrust_N"]) * 1e3
    for ax, j, label in zip(axes, (0, 1), (r"$\tau_r$ [mN]", r"$\tau_\theta$ [mN]")):
        ax.plot(t_sol, thrust[..., j], lw=0.8)
        ax.axhline(params.thrust_max_N * 1e3, color="k", ls=":")
        ax.axhline(-params.thrust_max_N * 1e3, color="k", ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [sol]")
    paths.append(out / "areostationary_thrust.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    picks = np.linspace(0, len(t_sol) - 1, 5).astype(int)
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.4), subplot_kw={"projection": "polar"})
    for ax, k in zip(axes, picks):
        draw_constellation(ax, params, x[k], float(history["t_s"][k]),
                           history["moon_phases_rad"])
        ax.set_title(f"t = {t_sol[k]:.0f} sol")
    paths.append(out / "areostationary_snapshots.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths


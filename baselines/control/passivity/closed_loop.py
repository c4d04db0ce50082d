"""Fused right-hand sides of the Ch. 6 closed loop: the plant (6.7) with the passivity thrust
(6.10), (6.14), (6.34)-(6.35) evaluated at every RK4 stage (the thesis' continuous-time loop).

``closed_loop_rhs`` works on the column-form state (4, N) of ``sc_envs.dynamics.planar_chain``;
``closed_loop_step_scalar`` is the same arithmetic in Python floats for short chains (equal bit
for bit). Both are checked against ``baselines.control.passivity.law.thrust_from_states``
followed by ``sc_envs.dynamics.planar.planar_rhs`` in tests/baselines/control/test_passivity.py.
Notation as ``baselines.control.passivity.law``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from baselines.control.passivity.law import PassivityGains
from sc_envs.dynamics.planar_chain import moon_accel_columns
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

__all__ = ["closed_loop_rhs", "closed_loop_step_scalar"]


def _loop_constants(params: AreostationaryParams, gains: PassivityGains) -> tuple:
    """The plant and gain constants both kernels read, in one order:
    (m, μ, r_d, ω_d, θ_d, k_r, k_v, k_ω, k̄_c - k̲_c, k̲_c, c, t_f, τ_max)."""
    return (params.mass_kg, params.mu_m3_s2, params.radius_desired_m,
            params.omega_desired_rad_s, params.spacing_desired_rad, gains.k_r, gains.k_v,
            gains.k_omega, gains.k_c_initial - gains.k_c_final, gains.k_c_final,
            gains.c_decay, gains.formation_time_s, params.thrust_max_N)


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
    (m, mu, r_d, omega_d, theta_d, k_r, k_v, k_omega, span, k_c_final, c_decay, t_f,
     tau_max) = _loop_constants(params, gains)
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
    (m, mu, r_d, omega_d, theta_d, k_r, k_v, k_omega, span, k_c_final, c_decay, t_f,
     tau_max) = _loop_constants(params, gains)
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


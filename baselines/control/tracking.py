"""Closed-loop simulation of a gyrostat tracking a reference attitude trajectory (Sec. 3.3).

``simulate_tracking`` integrates the "true" gyrostat (3.3), possibly with another inertia
than the one the reference and the gains were designed for (the thesis' J~ of (3.33)), under
the command of Sec. 3.3: τ = τ̄(t) + δτ, with the reference torque τ̄ linearly interpolated
between nodes (the thesis' "linearly-interpolated open-loop command", FOH) and the TVLQR
feedback δτ_k = -K_k δx_k sampled at each node and held over the interval (ZOH). Without
gains it is the open-loop simulation τ = τ̄(t). ``tracking_metrics`` implements (3.29)-(3.32)
/ (B.40)-(B.43).

Notation:
    K nodes t_k; x = [q, ω, ρ_r] (B.44); τ_r wheel torques [N m]
    x̄_k, τ̄_k   reference states and torques at the nodes
    q_e = q̄^+ ⊗ q   error quaternion (2.65); q^I identity quaternion
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from baselines.control.lqr import TVLQRGains, feedback_torque, limit_wheel_torque
from sc_envs.dynamics.attitude import RHO_START, adcs_power_W, gyrostat_rhs
from sc_envs.dynamics.integrators import rk4_step
from sc_envs.dynamics.quaternion import QUAT_IDENTITY, error_quaternion, quat_canonical
from sc_envs.spacecraft import AgileImager

__all__ = ["simulate_tracking", "tracking_metrics"]


def tracking_metrics(x, x_ref, mask=None) -> dict[str, float]:
    """Attitude and rate tracking errors, implements (3.29)-(3.32) / (B.40)-(B.43).

    q_e,k = q̄_k^+ ⊗ q_k is sign-fixed (q_e,s >= 0) before ‖q_e,k - q^I‖_2 is taken, so the
    metric is the same for q and -q (both are the same attitude); then ‖q_e - q^I‖ =
    2 sin(θ/4) for an error angle θ. The node set 𝕂 is ``mask``; the thesis defines the
    metrics over its observation nodes (3.29), and Table 3.6 reports them "with respect to
    the reference trajectory" without restating the set, so ``mask=None`` uses all nodes.

    Args:
        x, x_ref: simulated and reference states at the nodes, shape (K, 7 + n_r).
        mask: boolean node mask 𝕂, shape (K,), with at least one node; None: all nodes.

    Returns:
        ``q_err_max``, ``q_err_avg`` [-] and ``omega_err_max``, ``omega_err_avg`` [rad/s].
    """
    x, x_ref = np.asarray(x, dtype=np.float64), np.asarray(x_ref, dtype=np.float64)
    if x.shape != x_ref.shape or x.ndim != 2:
        raise ValueError(f"tracking_metrics: x {x.shape} and x_ref {x_ref.shape} must be "
                         f"equal (K, nx) arrays")
    mask = np.ones(x.shape[0], dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    if mask.shape != (x.shape[0],) or not mask.any():
        raise ValueError(f"tracking_metrics: mask must be a (K,) boolean array selecting at "
                         f"least one node, got shape {mask.shape} with {int(mask.sum())} nodes")
    q_e = quat_canonical(error_quaternion(x_ref[mask, :4], x[mask, :4]))
    q_err = np.linalg.norm(q_e - QUAT_IDENTITY, axis=-1)
    omega_err = np.linalg.norm(x[mask, 4:7] - x_ref[mask, 4:7], axis=-1)
    return {"q_err_max": float(q_err.max()), "q_err_avg": float(q_err.mean()),
            "omega_err_max": float(omega_err.max()), "omega_err_avg": float(omega_err.mean())}


def _external_torque(torque_ext) -> Callable[[float], np.ndarray | None]:
    if torque_ext is None:
        return lambda t: None
    if callable(torque_ext):
        return lambda t: np.asarray(torque_ext(t), dtype=np.float64)
    constant = np.asarray(torque_ext, dtype=np.float64)
    if constant.shape != (3,):
        raise ValueError(f"simulate_tracking: torque_ext must be (3,) or a callable, "
                         f"got shape {constant.shape}")
    return lambda t: constant


def simulate_tracking(t_s, x_ref, u_ref, vehicle_true: AgileImager,
                      gains: TVLQRGains | None = None, *, x0=None, substeps: int = 10,
                      torque_ext=None, metric_mask=None) -> dict:
    """Simulate the true gyrostat under the feedforward + TVLQR command of Sec. 3.3.

    On [t_k, t_{k+1}] the delivered torque is ``limit_wheel_torque``(τ̄(t) + δτ_k, ρ_r(t)):
    τ̄ linear between τ̄_k and τ̄_{k+1}, δτ_k = -K_k δx(t_k) held (0 in open loop), clipped
    to ±τ_max, and zero for a wheel at ±ρ_max pushing outward, evaluated at every RK4
    stage. The dynamics are advanced by ``substeps`` classical RK4 steps per interval (the
    interval's local time is carried as an extra state, so the FOH torque is sampled at the
    stage times). At 1 s nodes and 10 substeps the state error against a DOP853 solution at
    rtol 1e-12 is ~1e-10 over 300 s for the agile imager (measured in
    tests/baselines/control/test_lqr.py).
    The ADCS energy (B.39) is the trapezoid rule over the substep samples of the power
    (B.38); the peak power is the largest sample.

    Args:
        t_s: node times, shape (K,), increasing [s].
        x_ref: reference states, shape (K, 7 + n_r); u_ref: reference torques, (K, n_r) [N m].
        vehicle_true: the simulated vehicle (e.g. ``vehicle_with_inertia(v, "thesis-mismatch")``).
        gains: the TVLQR tracker from ``design_tvlqr``; None: open loop.
        x0: initial state, shape (7 + n_r,); default x_ref[0].
        substeps: RK4 steps per interval, >= 1.
        torque_ext: external body torque: None, a constant (3,), or ``f(t) -> (3,)`` [N m].
        metric_mask: node set for ``tracking_metrics``; None: all nodes.

    Returns:
        dict with ``t`` (K,) [s], ``x`` (K, 7 + n_r) states at the nodes, ``u`` (K, n_r)
        delivered torque at t_k^+ (last row: at t_f^-) [N m], ``u_feedback`` (K-1, n_r)
        δτ_k [N m], the four ``tracking_metrics`` keys, ``energy_J`` [J] and
        ``peak_power_W`` [W].
    """
    t_s, x_ref, u_ref = (np.asarray(a, dtype=np.float64) for a in (t_s, x_ref, u_ref))
    n_nodes, nx = x_ref.shape
    n_r = u_ref.shape[1]
    if t_s.shape != (n_nodes,) or u_ref.shape[0] != n_nodes or np.any(np.diff(t_s) <= 0):
        raise ValueError("simulate_tracking: t_s must be increasing with one time per node")
    if gains is not None and gains.gains.shape[0] != n_nodes - 1:
        raise ValueError(f"simulate_tracking: gains for {gains.gains.shape[0] + 1} nodes, "
                         f"reference has {n_nodes}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"simulate_tracking: substeps must be a positive integer, "
                         f"got {substeps!r}")
    ext = _external_torque(torque_ext)
    x = x_ref[0].copy() if x0 is None else np.asarray(x0, dtype=np.float64).copy()
    if x.shape != (nx,):
        raise ValueError(f"simulate_tracking: x0 must have shape ({nx},), got {x.shape}")

    xs = np.empty((n_nodes, nx))
    us = np.empty((n_nodes, n_r))
    feedback = np.zeros((n_nodes - 1, n_r))
    xs[0] = x
    h = 1.0 / substeps
    energy, peak_power = 0.0, 0.0
    for k in range(n_nodes - 1):
        t0, dt = t_s[k], t_s[k + 1] - t_s[k]
        u0, du = u_ref[k], u_ref[k + 1] - u_ref[k]
        if gains is not None:
            feedback[k] = feedback_torque(k, x, x_ref[k], gains)
        fb = feedback[k]

        def torque(x_s, s, u0=u0, du=du, fb=fb):
            return limit_wheel_torque(u0 + s * du + fb, x_s[RHO_START:], vehicle_true)

        def rhs(z, _, t0=t0, dt=dt, torque=torque):
            # z = [x, s]: s ∈ [0, 1] is the normalised time within the interval.
            s = z[-1]
            xdot = gyrostat_rhs(z[:-1], torque(z[:-1], s), vehicle_true, ext(t0 + s * dt))
            return dt * np.append(xdot, 1.0)

        z = np.append(x, 0.0)
        tau = torque(x, 0.0)
        us[k] = tau
        power = float(adcs_power_W(x[RHO_START:], tau, vehicle_true.rotor_inertia_kg_m2))
        peak_power = max(peak_power, power)
        for j in range(1, substeps + 1):
            z = rk4_step(rhs, z, None, h)
            tau = torque(z[:-1], j * h)
            power_next = float(adcs_power_W(z[RHO_START:-1], tau,
                                            vehicle_true.rotor_inertia_kg_m2))
            energy += 0.5 * (power + power_next) * h * dt
            power = power_next
            peak_power = max(peak_power, power)
        x = z[:-1]
        xs[k + 1] = x
    us[-1] = tau
    result = {"t": t_s.copy(), "x": xs, "u": us, "u_feedback": feedback}
    result.update(tracking_metrics(xs, x_ref, metric_mask))
    result.update(energy_J=energy, peak_power_W=peak_power)
    return result

"""The scalar form of the gyrostat (3.3): float-level attitude simulation shared by the
reaction-wheel environments (``Slew-v0``, ``MultiTargetPointing-v0``) and the single-state
defect propagation of the slew OCP. One zero-order-hold control step of the gyrostat with
an optional external torque (2.71), wheel momentum saturation and the exact ADCS energy
(B.38)-(B.39); the bounds on the body rate and the step energy that the environments'
option checks use. The batched form is ``sc_envs.dynamics.attitude.gyrostat_rhs``.

The functions act on *component sequences*: a state is 11 components, a wheel torque
command 4 and an external torque 3, each component either a Python float (one environment)
or a float64 array of shape (n,) (a batched environment). The same arithmetic runs on both,
in the same order, so a batched rollout equals the single-environment rollouts bit for bit.
On one state, ``rk4_step`` of ``sc_envs.dynamics.attitude.gyrostat_rhs`` costs about 0.9 ms
(numpy call overhead at size 11); a whole 2-sub-step control step here costs about 32 µs.
``tests/sc_envs/dynamics/test_gyrostat_forms.py`` and ``tests/sc_envs/envs/test_env_slew.py``
check ``gyrostat_rates`` against ``gyrostat_rhs`` and ``control_step`` against ``rk4`` of
``gyrostat_rhs`` to 1e-12.

Equations, body frame, SI units:
    q̇ = 1/2 q ⊗ [ω; 0]                                          (2.69)
    ω̇ = -J^-1 (ω × (J ω + A_r ρ_r) + A_r τ_r - τ_ext)            (2.71); (3.3) for τ_ext = 0
    ρ̇_r = τ_r                                                    (3.3)
q is the attitude relative to any fixed frame (body-to-inertial (2.68) for the inertial
frame; the Slew env propagates the error quaternion to its fixed target instead).

Notation:
    s = [q (4), ω (3), ρ_r (4)]   state; q scalar-last [-], ω body rate [rad/s], ρ_r wheel
                                  momenta [N m s]
    τ_c, τ_r (4)                  commanded and applied wheel torques [N m]
    τ_ext (3)                     external body torque [N m]
    J, J^-1 (3x3), A_r (3x4)      inertia [kg m^2], its inverse, wheel axes [-]
    J_r, ρ_max, τ_max             rotor inertia [kg m^2], wheel limits [N m s], [N m]
    Δt, h = Δt / n_sub            control step and RK4 sub-step [s]
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sc_envs.spacecraft import AgileImager

__all__ = [
    "ARRAY_OPS",
    "N_STATE",
    "N_WHEELS",
    "SCALAR_OPS",
    "GyrostatCoefficients",
    "Ops",
    "actuate",
    "body_rate_bound_rad_s",
    "control_step",
    "gyrostat_coefficients",
    "gyrostat_rates",
    "max_step_energy_J",
    "wheel_rate_bound_rad_s",
]

N_WHEELS = 4
N_STATE = 4 + 3 + N_WHEELS


class Ops(NamedTuple):
    """The few non-arithmetic operations, for floats or for arrays (same IEEE results)."""

    clip: object
    sqrt: object
    atan2: object


def _clip_float(x: float, low: float, high: float) -> float:
    return low if x < low else high if x > high else x


def _clip_array(x: np.ndarray, low: float, high: float) -> np.ndarray:
    return np.minimum(np.maximum(x, low), high)


SCALAR_OPS = Ops(_clip_float, math.sqrt, math.atan2)
ARRAY_OPS = Ops(_clip_array, np.sqrt, np.arctan2)


class GyrostatCoefficients(NamedTuple):
    """Flattened vehicle and step numbers read by ``control_step`` (row-major matrices).

    The entries may be floats, or (n,) arrays for per-environment vehicles in a batch.
    """

    inertia: tuple  # J, 9 entries [kg m^2]
    inertia_inv: tuple  # J^-1, 9 entries [1/(kg m^2)]
    actuator: tuple  # A_r, 3 x 4 = 12 entries [-]
    rho_max: float  # [N m s]
    tau_max: float  # [N m]
    half_energy_per_rotor_inertia: float  # 1 / (2 J_r) [1/(kg m^2)]
    substep_s: float  # h [s]
    n_substeps: int


def gyrostat_coefficients(vehicle: AgileImager, control_step_s: float,
                          n_substeps: int) -> GyrostatCoefficients:
    """``GyrostatCoefficients`` of ``vehicle`` for a control step Δt [s] of ``n_substeps``
    RK4 sub-steps (both assumed valid: Δt > 0, n_substeps >= 1)."""
    inertia = np.asarray(vehicle.inertia_kg_m2, dtype=np.float64)
    actuator = np.asarray(vehicle.actuator_jacobian, dtype=np.float64)
    return GyrostatCoefficients(
        inertia=tuple(inertia.ravel().tolist()),
        inertia_inv=tuple(np.linalg.inv(inertia).ravel().tolist()),
        actuator=tuple(actuator.ravel().tolist()),
        rho_max=float(vehicle.wheel_momentum_max_Nms),
        tau_max=float(vehicle.wheel_torque_max_Nm),
        half_energy_per_rotor_inertia=0.5 / float(vehicle.rotor_inertia_kg_m2),
        substep_s=float(control_step_s) / n_substeps,
        n_substeps=int(n_substeps),
    )


def wheel_rate_bound_rad_s(vehicle: AgileImager) -> np.ndarray:
    """ω_bound per body axis (3,) [rad/s]: the largest |ω_i| the wheels can hold at zero
    total angular momentum (J ω = -A_r ρ_r with |ρ_ri| <= ρ_max): ρ_max ||row_i(J^-1
    A_r)||_1. Table 3.1: (0.256, 0.256, 0.139)."""
    inv_actuator = np.linalg.solve(vehicle.inertia_kg_m2, vehicle.actuator_jacobian)
    return vehicle.wheel_momentum_max_Nms * np.abs(inv_actuator).sum(axis=1)


def gyrostat_rates(y, k, f, hw, tb, j, ji):
    """(q̇, ω̇) of (2.69), (2.71) at the RK4 stage state y + f k, in components.

    ρ̇_r = τ_r is integrated exactly by the caller, which passes hw = A_r ρ_r [N m s] at the
    stage time and tb = A_r τ_r - τ_ext [N m]; j, ji = J, J^-1 row-major (9 each);
    y, k: 7 components [q (4), ω (3)] [-, rad/s] and their rates; f [s].
    """
    q1 = y[0] + f * k[0]
    q2 = y[1] + f * k[1]
    q3 = y[2] + f * k[2]
    q4 = y[3] + f * k[3]
    w1 = y[4] + f * k[4]
    w2 = y[5] + f * k[5]
    w3 = y[6] + f * k[6]
    h1 = j[0] * w1 + j[1] * w2 + j[2] * w3 + hw[0]
    h2 = j[3] * w1 + j[4] * w2 + j[5] * w3 + hw[1]
    h3 = j[6] * w1 + j[7] * w2 + j[8] * w3 + hw[2]
    # ω × (J ω + A_r ρ_r) + A_r τ_r - τ_ext; J ω̇ is minus this.
    g1 = w2 * h3 - w3 * h2 + tb[0]
    g2 = w3 * h1 - w1 * h3 + tb[1]
    g3 = w1 * h2 - w2 * h1 + tb[2]
    return (
        0.5 * (q4 * w1 + q2 * w3 - q3 * w2),
        0.5 * (q4 * w2 + q3 * w1 - q1 * w3),
        0.5 * (q4 * w3 + q1 * w2 - q2 * w1),
        -0.5 * (q1 * w1 + q2 * w2 + q3 * w3),
        -(ji[0] * g1 + ji[1] * g2 + ji[2] * g3),
        -(ji[3] * g1 + ji[4] * g2 + ji[5] * g3),
        -(ji[6] * g1 + ji[7] * g2 + ji[8] * g3),
    )


def actuate(a, v):
    """A_r v (3 components) for 4 wheel components v (A_r row-major, 12 entries)."""
    v1, v2, v3, v4 = v
    return (a[0] * v1 + a[1] * v2 + a[2] * v3 + a[3] * v4,
            a[4] * v1 + a[5] * v2 + a[6] * v3 + a[7] * v4,
            a[8] * v1 + a[9] * v2 + a[10] * v3 + a[11] * v4)


def control_step(state, torque_cmd, c: GyrostatCoefficients, ops: Ops = SCALAR_OPS, *,
                 torque_ext=None):
    """Advance the state by one control step Δt with the commanded wheel torques held (ZOH).

    Wheel saturation rule, applied per RK4 sub-step: a wheel cannot be driven past ρ_max, so
    its momentum at the end of the sub-step is ρ_r' = clip(ρ_r + h τ_c, -ρ_max, ρ_max) and
    the torque it applies over the sub-step is τ_r = (ρ_r' - ρ_r) / h. A wheel at +ρ_max thus
    accepts only τ_c <= 0 (and symmetrically), and a saturated wheel sits exactly at ±ρ_max.
    As ρ̇_r = τ_r is constant over a sub-step, RK4 integrates ρ_r exactly; q and ω follow
    RK4 of (2.71) with that τ_r and the held τ_ext. The quaternion is renormalised once per
    control step (the exact flow stays on the unit sphere).

    The ADCS energy (B.38)-(B.39) is integrated exactly: with τ_c held, each ρ_ri moves
    monotonically, so ∫ |τ_ri ρ_ri| / J_r dt is the total variation of the wheel energy
    ρ_ri^2 / (2 J_r) over the step: |ρ1^2 - ρ0^2| if ρ_ri keeps its sign, ρ0^2 + ρ1^2 if it
    crosses zero (no regeneration), all over 2 J_r.

    Args:
        state: 11 components [q, ω, ρ_r] (floats or (n,) arrays) [-, rad/s, N m s].
        torque_cmd: 4 commanded torques τ_c, |τ_c| <= τ_max [N m].
        c: ``GyrostatCoefficients`` (or a NamedTuple with the same fields).
        ops: ``SCALAR_OPS`` for floats, ``ARRAY_OPS`` for arrays.
        torque_ext: 3 components of τ_ext in the body frame [N m], or None for none (the
            τ_ext = 0 result is the same bit for bit, without the subtractions).

    Returns:
        (next state components (list of 11), ADCS energy over the step [J]).
    """
    clip = ops.clip
    h, rho_max, a = c.substep_s, c.rho_max, c.actuator
    j, ji = c.inertia, c.inertia_inv
    half, sixth, inv_h = 0.5 * h, h / 6.0, 1.0 / h
    t1, t2, t3, t4 = torque_cmd
    if torque_ext is not None:
        d1, d2, d3 = torque_ext
    y = state[:7]
    rho_start = rho = state[7:]
    hw = actuate(a, rho)
    for _ in range(c.n_substeps):
        r1, r2, r3, r4 = rho
        rho = (clip(r1 + h * t1, -rho_max, rho_max), clip(r2 + h * t2, -rho_max, rho_max),
               clip(r3 + h * t3, -rho_max, rho_max), clip(r4 + h * t4, -rho_max, rho_max))
        hw_end = actuate(a, rho)
        # A_r ρ_r is linear in time over the sub-step: its mid value and slope A_r τ_r.
        hw_mid = (0.5 * (hw[0] + hw_end[0]), 0.5 * (hw[1] + hw_end[1]),
                  0.5 * (hw[2] + hw_end[2]))
        if torque_ext is None:
            tb = ((hw_end[0] - hw[0]) * inv_h, (hw_end[1] - hw[1]) * inv_h,
                  (hw_end[2] - hw[2]) * inv_h)
        else:
            tb = ((hw_end[0] - hw[0]) * inv_h - d1, (hw_end[1] - hw[1]) * inv_h - d2,
                  (hw_end[2] - hw[2]) * inv_h - d3)
        k1 = gyrostat_rates(y, y, 0.0, hw, tb, j, ji)
        k2 = gyrostat_rates(y, k1, half, hw_mid, tb, j, ji)
        k3 = gyrostat_rates(y, k2, half, hw_mid, tb, j, ji)
        k4 = gyrostat_rates(y, k3, h, hw_end, tb, j, ji)
        y = [s + sixth * (e1 + 2.0 * (e2 + e3) + e4)
             for s, e1, e2, e3, e4 in zip(y, k1, k2, k3, k4)]
        hw = hw_end
    energy = 0.0
    for r0, r1 in zip(rho_start, rho):
        e0, e1 = r0 * r0, r1 * r1
        energy = energy + (e0 + e1 - (r0 * r1 >= 0.0) * (e0 + e1 - abs(e1 - e0)))
    q1, q2, q3, q4 = y[:4]
    inv_norm = 1.0 / ops.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
    return ([q1 * inv_norm, q2 * inv_norm, q3 * inv_norm, q4 * inv_norm, *y[4:], *rho],
            energy * c.half_energy_per_rotor_inertia)


# ---- bounds for the option checks of the environments ---------------------------------------

def max_step_energy_J(vehicle: AgileImager) -> float:
    """Upper bound on the ADCS energy (B.38)-(B.39) of one control step [J]: each wheel's
    momentum moves monotonically over a step, so its energy is at most (ρ0² + ρ1²) / (2 J_r)
    <= ρ_max² / J_r; n_r ρ_max² / J_r in all (256 J for Table 3.1)."""
    rho_max = float(vehicle.wheel_momentum_max_Nms)
    return vehicle.n_wheels * (rho_max * rho_max) / float(vehicle.rotor_inertia_kg_m2)


def body_rate_bound_rad_s(vehicle: AgileImager, inertia_kg_m2=None, *,
                          inertia_min_eig_kg_m2: float | None = None,
                          torque_ext_Nm: float = 0.0, horizon_s: float = 0.0) -> float:
    """Upper bound on ||ω|| over ``horizon_s`` from rest with idle wheels [rad/s].

    The angular momentum H = J ω + A_r ρ_r obeys dH/dt = τ_ext - ω × H in the body frame
    (2.71), so d||H||²/dt = 2 H · τ_ext and ||H(t)|| <= ||τ_ext|| t from H(0) = 0. Each wheel
    is held within ±ρ_max, so ||ρ_r|| <= sqrt(n_r) ρ_max and

        ||ω|| = ||J^-1 (H - A_r ρ_r)|| <= σ_max(J^-1 A_r) sqrt(n_r) ρ_max + ||τ_ext|| t / λ_min(J)

    (0.256 rad/s for Table 3.1 without disturbance; RK4 keeps H = 0 exactly then, since
    every stage has H = 0). For an inertia known only through a lower bound λ on its
    eigenvalues (a random mismatch), σ_max(J^-1 A_r) <= ||A_r||_2 / λ is used.

    Args:
        vehicle: wheels (A_r, ρ_max) and, unless overridden, the inertia.
        inertia_kg_m2: the simulated inertia J (3x3) [kg m^2], default the vehicle's.
        inertia_min_eig_kg_m2: a lower bound on λ_min(J) instead of J [kg m^2].
        torque_ext_Nm: bound on ||τ_ext|| [N m]; horizon_s: time from the rest start [s].
    """
    rho = math.sqrt(vehicle.n_wheels) * float(vehicle.wheel_momentum_max_Nms)
    actuator = np.asarray(vehicle.actuator_jacobian)
    if inertia_min_eig_kg_m2 is None:
        inertia = np.asarray(vehicle.inertia_kg_m2 if inertia_kg_m2 is None else inertia_kg_m2)
        lam = float(np.linalg.eigvalsh(inertia)[0])
        wheel = float(np.linalg.norm(np.linalg.solve(inertia, actuator), 2)) * rho
    else:
        lam = float(inertia_min_eig_kg_m2)
        wheel = float(np.linalg.norm(actuator, 2)) * rho / lam
    return wheel + torque_ext_Nm * horizon_s / lam if torque_ext_Nm else wheel

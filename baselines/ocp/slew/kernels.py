"""The slew OCP's view of the gyrostat, and the closed-form slew times (thesis Sec. 3.2).

``GyrostatSlewDynamics`` is ``sc_envs.dynamics.attitude.GyrostatModel`` (the dynamics (3.3)
and Jacobians (B.48)-(B.54) of a reaction-wheel gyrostat, batched for the PTR
discretisation and in float arithmetic for the open-loop defect check) under the names of
the PTR engine's problem protocol. The rest-to-rest times set each instance's scale: the
closed-form principal-axis optimum and the fastest eigenaxis manoeuvre, an upper bound on
the minimum.

Notation:
    x = [q (4), ω (3), ρ_r (n_r)], u = τ_r (n_r)      state and input (3.1)-(3.2)
    J, A_r        inertia [kg m^2] and actuator Jacobian [-] (Table 3.1)
    d, θ          unit Euler axis [-] and angle [rad]
    τ_d, H_d      largest body torque / wheel momentum along a direction, (B.24) [N m], [N m s]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from sc_envs.dynamics.attitude import (
    GyrostatModel,
    momentum_envelope_Nms,
    torque_envelope_Nm,
)
from sc_envs.spacecraft import AgileImager

__all__ = [
    "EigenaxisManoeuvre",
    "GyrostatSlewDynamics",
    "eigenaxis_manoeuvre",
    "eigenaxis_time_s",
    "principal_axis_min_time_s",
]


class GyrostatSlewDynamics(GyrostatModel):
    """``GyrostatModel`` of ``vehicle`` as the PTR engine calls it: ``dynamics`` (batched
    f(x, u)), ``jacobians`` and ``defect_dynamics`` (one state, float arithmetic)."""

    def dynamics(self, x, u) -> np.ndarray:
        return self.rhs(x, u)

    def defect_dynamics(self, x, u) -> np.ndarray:
        return self.rhs_one(x, u)


def _bang_coast_bang_s(angle_rad: float, accel_rad_s2: float, rate_max_rad_s: float) -> float:
    """Rest-to-rest time of a single-axis rotation with bounded acceleration and rate [s]."""
    theta = abs(float(angle_rad))
    if np.sqrt(theta * accel_rad_s2) <= rate_max_rad_s:
        return 2.0 * np.sqrt(theta / accel_rad_s2)
    return theta / rate_max_rad_s + rate_max_rad_s / accel_rad_s2


def principal_axis_min_time_s(vehicle: AgileImager, axis_index: int, angle_rad: float) -> float:
    """Closed-form minimum rest-to-rest slew time about a principal axis [s].

    With d the principal axis, τ_d = τ_max ||A_r^T d||_1 and H_d = ρ_max ||A_r^T d||_1 (B.24),
    a = τ_d / J_dd and ω_m = H_d / J_dd (total momentum stays zero, so J ω = -A_r ρ_r):
    T = 2 sqrt(θ / a) if sqrt(θ a) <= ω_m (bang-bang), else T = θ / ω_m + ω_m / a
    (bang-coast-bang, momentum-limited).

    Args:
        vehicle: parameters (J must be diagonal for the axes to be principal).
        axis_index: 0, 1 or 2 for body x, y, z.
        angle_rad: slew angle θ [rad].
    """
    if axis_index not in (0, 1, 2):
        raise ValueError(f"principal_axis_min_time_s: axis_index must be 0, 1 or 2, "
                         f"got {axis_index!r}")
    d = np.eye(3)[axis_index]
    j_dd = float(vehicle.inertia_kg_m2[axis_index, axis_index])
    accel = float(torque_envelope_Nm(vehicle, d)) / j_dd
    rate = float(momentum_envelope_Nms(vehicle, d)) / j_dd
    return _bang_coast_bang_s(angle_rad, accel, rate)


def _radial_extent(actuator_jacobian: np.ndarray, direction: np.ndarray) -> float:
    """Largest t with t e = A_r w for some |w|_∞ <= 1: how far the actuator zonotope reaches
    along the unit vector e, with no off-axis component [-]. At most ||A_r^T e||_1 (B.24),
    with equality when the support point of (B.24) lies on e (the principal axes here)."""
    n_r = actuator_jacobian.shape[1]
    cost = np.zeros(n_r + 1)
    cost[-1] = -1.0
    a_eq = np.hstack([actuator_jacobian, -direction[:, None]])
    bounds = [(-1.0, 1.0)] * n_r + [(0.0, None)]
    sol = linprog(cost, A_eq=a_eq, b_eq=np.zeros(3), bounds=bounds, method="highs")
    if not sol.success:
        raise RuntimeError(f"_radial_extent: linprog failed: {sol.message}")
    return float(sol.x[-1])


@dataclass(frozen=True)
class EigenaxisManoeuvre:
    """The fastest bang-coast-bang rest-to-rest rotation about a fixed axis.

    Attributes:
        time_s: its duration [s].
        accel_rad_s2: angular acceleration of the bang arcs [rad/s^2].
        rate_max_rad_s: rate limit (wheel momentum, optionally (3.8)) [rad/s].
        peak_rate_rad_s: largest rate reached, min(sqrt(θ a), ω_m) [rad/s].
    """

    time_s: float
    accel_rad_s2: float
    rate_max_rad_s: float
    peak_rate_rad_s: float


def eigenaxis_manoeuvre(vehicle: AgileImager, axis, angle_rad: float,
                        omega_max_rad_s: float | None = None) -> EigenaxisManoeuvre:
    """The fastest bang-coast-bang eigenaxis rest-to-rest slew about ``axis``.

    An eigenaxis rotation ω = ω d with zero total momentum (J ω = -A_r ρ_r) needs wheel
    torques and momenta whose body resultants lie along e = J d / ||J d||; the actuator
    zonotope's reach along e (``_radial_extent``) times τ_max, resp. ρ_max, divided by
    ||J d|| bounds the angular acceleration, resp. rate. This manoeuvre is feasible, so its
    time bounds the minimum time from above; about principal axes it equals
    ``principal_axis_min_time_s``.
    """
    d = np.asarray(axis, dtype=np.float64)
    d = d / np.linalg.norm(d)
    jd = vehicle.inertia_kg_m2 @ d
    reach = _radial_extent(np.asarray(vehicle.actuator_jacobian), jd / np.linalg.norm(jd))
    accel = vehicle.wheel_torque_max_Nm * reach / np.linalg.norm(jd)
    rate = vehicle.wheel_momentum_max_Nms * reach / np.linalg.norm(jd)
    if omega_max_rad_s is not None:
        rate = min(rate, float(omega_max_rad_s))
    theta = abs(float(angle_rad))
    return EigenaxisManoeuvre(_bang_coast_bang_s(theta, accel, rate), float(accel),
                              float(rate), float(min(np.sqrt(theta * accel), rate)))


def eigenaxis_time_s(vehicle: AgileImager, axis, angle_rad: float,
                     omega_max_rad_s: float | None = None) -> float:
    """Time of the fastest bang-coast-bang eigenaxis rest-to-rest slew about ``axis`` [s]
    (``eigenaxis_manoeuvre``); an upper bound on the minimum time."""
    return eigenaxis_manoeuvre(vehicle, axis, angle_rad, omega_max_rad_s).time_s

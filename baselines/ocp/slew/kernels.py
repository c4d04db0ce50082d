"""Gyrostat kernels and closed-form slew times of the Minimum-Time Slew OCP (thesis Sec. 3.2).

The dynamics (3.3) and Jacobians (B.48)-(B.54) of a reaction-wheel gyrostat, written for the
PTR discretisation (batched, few numpy calls) and for the open-loop defect check (one state,
float arithmetic); and the rest-to-rest times that set each instance's scale: the closed-form
principal-axis optimum and the fastest eigenaxis manoeuvre, an upper bound on the minimum.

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
    OMEGA_SLICE,
    RHO_START,
    momentum_envelope_Nms,
    torque_envelope_Nm,
)
from sc_envs.dynamics.gyrostat import N_WHEELS, actuate, gyrostat_rates
from sc_envs.spacecraft import AgileImager

__all__ = [
    "EigenaxisManoeuvre",
    "GyrostatSlewDynamics",
    "eigenaxis_manoeuvre",
    "eigenaxis_time_s",
    "principal_axis_min_time_s",
]

#: Stage increment k of ``gyrostat_rates`` for evaluating the rates at the state itself.
_ZERO_RATES = (0.0,) * 7


def _linear_matrix_map(matrix_of, n_in: int, shape: tuple[int, int]) -> np.ndarray:
    """(n_in, rows * cols) map M with v @ M = vec(matrix_of(v)) for a linear matrix_of."""
    return np.stack([np.asarray(matrix_of(e), float).reshape(shape).ravel()
                     for e in np.eye(n_in)])


def _skew_of(v):
    return [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]


def _half_omega_of(w):  # ∂q̇/∂q = 1/2 [[-ω^×, ω], [-ω^T, 0]] (B.50)
    return 0.5 * np.block([[-np.asarray(_skew_of(w)), np.asarray(w)[:, None]],
                           [-np.asarray(w)[None, :], np.zeros((1, 1))]])


def _half_xi_of(q):  # ∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T] (B.51)
    return 0.5 * np.vstack([q[3] * np.eye(3) + np.asarray(_skew_of(q[:3])), -q[None, :3]])


_SKEW_MAP = _linear_matrix_map(_skew_of, 3, (3, 3))
_OMEGA_MAP = _linear_matrix_map(_half_omega_of, 3, (4, 4))
_XI_MAP = _linear_matrix_map(_half_xi_of, 4, (4, 3))


def _skew(v: np.ndarray) -> np.ndarray:
    """v^× for v of shape (..., 3), as (..., 3, 3)."""
    return (v @ _SKEW_MAP).reshape(*v.shape[:-1], 3, 3)


def _quat_rate_matrix(q: np.ndarray) -> np.ndarray:
    """∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T] of (2.69) for q of shape (..., 4), as (..., 4, 3)."""
    return (q @ _XI_MAP).reshape(*q.shape[:-1], 4, 3)


def _broadcast_leading(x, u) -> tuple[np.ndarray, np.ndarray]:
    x, u = np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64)
    if x.shape[:-1] == u.shape[:-1]:
        return x, u
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    return (np.broadcast_to(x, (*lead, x.shape[-1])),
            np.broadcast_to(u, (*lead, u.shape[-1])))


class GyrostatSlewDynamics:
    """Dynamics (3.3) and Jacobians (B.48)-(B.54) of ``vehicle`` in the forms PTR calls."""

    def __init__(self, vehicle: AgileImager) -> None:
        self.vehicle = vehicle
        self.nu = vehicle.n_wheels
        self.nx = RHO_START + self.nu
        inertia = np.asarray(vehicle.inertia_kg_m2, dtype=np.float64)
        actuator = np.asarray(vehicle.actuator_jacobian, dtype=np.float64)
        self._inertia_flat = tuple(inertia.ravel().tolist())
        self._inertia_inv_flat = tuple(np.linalg.inv(inertia).ravel().tolist())
        self._actuator_flat = tuple(actuator.ravel().tolist())
        self._actuator_rows = tuple(tuple(row) for row in actuator.tolist())
        self._inertia, self._actuator = inertia, actuator
        self._inertia_inv = np.linalg.inv(inertia)
        self._inv_actuator = self._inertia_inv @ actuator  # J^-1 A_r [1/(kg m^2)]

    def dynamics(self, x, u):
        """``gyrostat_rhs`` (3.3) batched over a leading axis, with fewer numpy calls (the
        FOH discretisation calls it 40 times an iteration on (K-1, nx)); equal to it to
        rounding (tests: 1e-12 relative) [1/s, rad/s^2, N m]."""
        x, u = _broadcast_leading(x, u)
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = omega @ self._inertia.T + rho @ self._actuator.T  # h [N m s]
        xdot = np.empty(x.shape)
        # q̇ = ∂q̇/∂ω ω (q̇ is linear in ω), (2.69).
        xdot[..., 0:4] = np.matmul(_quat_rate_matrix(x[..., 0:4]), omega[..., None])[..., 0]
        # ω̇ = J^-1 (h × ω - A_r τ_r) = J^-1 (h^× ω) - J^-1 A_r τ_r, (2.71).
        h_cross_w = np.matmul(_skew(momentum), omega[..., None])[..., 0]
        xdot[..., OMEGA_SLICE] = h_cross_w @ self._inertia_inv.T - u @ self._inv_actuator.T
        xdot[..., RHO_START:] = u
        return xdot

    def jacobians(self, x, u):
        """``gyrostat_jacobians`` (B.48)-(B.54), batched, with fewer numpy calls; equal to
        it to rounding (tests: 1e-12 relative)."""
        x, u = _broadcast_leading(x, u)
        lead, nx = x.shape[:-1], self.nx
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = omega @ self._inertia.T + rho @ self._actuator.T
        omega_x = _skew(omega)
        jinv_omega_x = self._inertia_inv @ omega_x
        a = np.zeros((*lead, nx, nx))
        a[..., 0:4, 0:4] = (omega @ _OMEGA_MAP).reshape(*lead, 4, 4)              # (B.50)
        a[..., 0:4, OMEGA_SLICE] = _quat_rate_matrix(x[..., 0:4])                 # (B.51)
        a[..., OMEGA_SLICE, OMEGA_SLICE] = (self._inertia_inv @ _skew(momentum)   # (B.52)
                                            - jinv_omega_x @ self._inertia)
        a[..., OMEGA_SLICE, RHO_START:] = -(jinv_omega_x @ self._actuator)        # (B.53)
        b = np.zeros((*lead, nx, self.nu))
        b[..., OMEGA_SLICE, :] = -self._inv_actuator                              # (B.54)
        b[..., RHO_START:, :] = np.eye(self.nu)
        return a, b

    def defect_dynamics(self, x, u) -> np.ndarray:
        """``gyrostat_rhs`` (3.3) for one state x (nx,) and input u (n_r,), in float arithmetic.

        Used by the engine's open-loop defect propagation, which evaluates it ~10^3 times
        per solve: numpy's per-call overhead makes ``gyrostat_rhs`` ~60 µs at size 11, this
        ~6 µs. Equal to ``gyrostat_rhs`` to rounding (tests: 1e-12 relative) [1/s, rad/s^2, N m].
        """
        xs, us = x.tolist(), u.tolist()
        rho = xs[RHO_START:]
        if self.nu == N_WHEELS:
            hw, tb = actuate(self._actuator_flat, rho), actuate(self._actuator_flat, us)
        else:
            hw = [sum([a * r for a, r in zip(row, rho)]) for row in self._actuator_rows]
            tb = [sum([a * t for a, t in zip(row, us)]) for row in self._actuator_rows]
        # hw = A_r ρ_r [N m s], tb = A_r τ_r [N m]; rates evaluated at xs itself (zero stage).
        rates = gyrostat_rates(xs, _ZERO_RATES, 0.0, hw, tb, self._inertia_flat,
                               self._inertia_inv_flat)
        return np.array(rates + tuple(us))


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

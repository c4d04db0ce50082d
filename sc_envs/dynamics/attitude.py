"""Gyrostat attitude dynamics with reaction wheels: dynamics, analytic Jacobians, ADCS metrics.

Implements the equations of rotational motion (2.70)-(2.72) / (3.3) of a rigid body carrying
n_r rotors whose spin axes are fixed in the body, their Jacobians (B.48)-(B.54), the ADCS
power and energy metrics (B.38)-(B.39) and the actuator envelopes of App. B.3 (B.24).
All kernels are pure functions on float64 arrays, batched over leading axes.

The batched gyrostat comes in two evaluation orders, equal to rounding (1e-12 relative,
``tests/sc_envs/dynamics/test_gyrostat_forms.py``): ``gyrostat_rhs`` / ``gyrostat_jacobians``
(any vehicle per call, an external torque, the LQR tracker and the pointing OCP) and
``GyrostatModel`` (one vehicle, fewer numpy calls: the PTR discretisation of the slew OCP;
ω̇ = J^-1 (h × ω) - (J^-1 A_r) τ_r there, J^-1 (h × ω - A_r τ_r) here). Results of each
user depend on its order bit for bit, so the two are kept; their kinematic blocks are one
code. The scalar form, for one state in floats, is ``sc_envs.dynamics.gyrostat``.

Notation:
    x = [q (4), ω (3), ρ_r (n_r)]   state (B.44); q scalar-last body-to-inertial [-],
                                    ω body rate in body coordinates [rad/s],
                                    ρ_r rotor momenta about their spin axes [N m s]
    u = τ_r (n_r)                   rotor torques (B.45) [N m]
    J (3x3)                         spacecraft inertia including the rotors [kg m^2]
    A_r (3 x n_r)                   actuator Jacobian, columns = rotor axes in body [-]
    J_r                             inertia of one rotor about its axis [kg m^2]
    h = J ω + A_r ρ_r               total angular momentum, body coordinates [N m s]
    τ_ext                           external torque, body coordinates [N m]
    x^×                             cross-product matrix (see ``vectors.skew``)
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from sc_envs.dynamics.gyrostat import N_WHEELS, actuate, gyrostat_rates
from sc_envs.dynamics.quaternion import quat_kinematics, rotate_vector
from sc_envs.dynamics.vectors import cross, skew
from sc_envs.spacecraft import AgileImager

__all__ = [
    "N_OMEGA",
    "N_QUAT",
    "OMEGA_SLICE",
    "QUAT_SLICE",
    "RHO_START",
    "GyrostatModel",
    "adcs_energy_J",
    "adcs_power_W",
    "gyrostat_jacobians",
    "gyrostat_rhs",
    "inertial_angular_momentum",
    "make_gyrostat_rhs",
    "momentum_envelope_Nms",
    "rotational_energy_J",
    "split_state",
    "state_dim",
    "torque_envelope_Nm",
]

N_QUAT = 4
N_OMEGA = 3
QUAT_SLICE = slice(0, N_QUAT)
OMEGA_SLICE = slice(N_QUAT, N_QUAT + N_OMEGA)
#: Index of the first rotor momentum in x; ρ_r = x[..., RHO_START:].
RHO_START = N_QUAT + N_OMEGA


class _GyrostatMatrices(NamedTuple):
    inertia: np.ndarray  # J (3, 3)
    inertia_inv: np.ndarray  # J^-1 (3, 3)
    actuator: np.ndarray  # A_r (3, n_r)
    inv_actuator: np.ndarray  # J^-1 A_r (3, n_r)


# Vehicles are frozen with read-only arrays, so J^-1 and J^-1 A_r can be computed once per
# vehicle object; the cache holds no reference that would keep a vehicle alive.
_MATRIX_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _matrices(vehicle: AgileImager) -> _GyrostatMatrices:
    cached = _MATRIX_CACHE.get(vehicle)
    if cached is None:
        inertia = np.asarray(vehicle.inertia_kg_m2, dtype=np.float64)
        actuator = np.asarray(vehicle.actuator_jacobian, dtype=np.float64)
        inertia_inv = np.linalg.inv(inertia)
        cached = _GyrostatMatrices(inertia, inertia_inv, actuator, inertia_inv @ actuator)
        _MATRIX_CACHE[vehicle] = cached
    return cached


def state_dim(vehicle: AgileImager) -> int:
    """Length of the state x of (B.44): 4 + 3 + n_r."""
    return RHO_START + vehicle.n_wheels


def split_state(x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Views (q, ω, ρ_r) of a state x = [q, ω, ρ_r] (B.44), shape (..., 7 + n_r).

    Returns:
        q (..., 4) [-], ω (..., 3) [rad/s], ρ_r (..., n_r) [N m s].
    """
    x = np.asarray(x, dtype=np.float64)
    return x[..., QUAT_SLICE], x[..., OMEGA_SLICE], x[..., RHO_START:]


def _body_momentum(omega, rho_r, mats: _GyrostatMatrices) -> np.ndarray:
    return omega @ mats.inertia.T + rho_r @ mats.actuator.T


def gyrostat_rhs(x, u, vehicle: AgileImager, torque_ext=None) -> np.ndarray:
    """Gyrostat equations of motion, implements (2.70)-(2.72) / (3.3).

    q̇ = 1/2 q ⊗ [ω; 0],  ω̇ = -J^-1 (ω × (J ω + A_r ρ_r) + A_r τ_r - τ_ext),  ρ̇_r = τ_r.

    Args:
        x: state [q, ω, ρ_r], shape (..., 7 + n_r) [-, rad/s, N m s].
        u: rotor torques τ_r, shape (..., n_r) [N m].
        vehicle: parameters (J, A_r).
        torque_ext: external torque in body coordinates, shape (..., 3), or None for
            none [N m].

    Returns:
        ẋ, shape broadcast of x and u leading axes + (7 + n_r,) [1/s, rad/s^2, N m].
    """
    mats = _matrices(vehicle)
    q, omega, rho_r = split_state(x)
    u = np.asarray(u, dtype=np.float64)
    # -ω × h - A_r τ_r (+ τ_ext), written as h × ω to save a negation.
    torque = cross(_body_momentum(omega, rho_r, mats), omega) - u @ mats.actuator.T
    if torque_ext is not None:
        torque = torque + np.asarray(torque_ext, dtype=np.float64)
    # torque carries the broadcast leading shape of x, u and τ_ext.
    xdot = np.empty((*torque.shape[:-1], RHO_START + u.shape[-1]))
    xdot[..., QUAT_SLICE] = quat_kinematics(q, omega)
    xdot[..., OMEGA_SLICE] = torque @ mats.inertia_inv.T
    xdot[..., RHO_START:] = u
    return xdot


def gyrostat_jacobians(x, u, vehicle: AgileImager, torque_ext=None):
    """Analytic Jacobians A = ∂f/∂x, B = ∂f/∂u of ``gyrostat_rhs``, implements (B.48)-(B.54).

    Blocks: ∂q̇/∂q = 1/2 [[-ω^×, ω], [-ω^T, 0]] (B.50), ∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T]
    (B.51), ∂ω̇/∂ω = -J^-1 (ω^× J - h^×) (B.52), ∂ω̇/∂ρ_r = -J^-1 ω^× A_r (B.53),
    ∂ω̇/∂τ_r = -J^-1 A_r (B.54), ∂ρ̇_r/∂τ_r = I.

    The kinematics are differentiated as written (q is not renormalised inside f), so
    ∂q̇/∂q is exact. τ_ext is taken as independent of x and u (it does not enter A, B); a
    state-dependent disturbance model must add its own Jacobian.

    Args:
        x: states, shape (..., 7 + n_r); u: rotor torques, shape (..., n_r) [N m].
        vehicle: parameters (J, A_r).
        torque_ext: accepted for signature symmetry with ``gyrostat_rhs``; unused.

    Returns:
        (A, B): shapes (..., nx, nx) and (..., nx, n_r), nx = 7 + n_r, leading axes the
        broadcast of those of x and u.
    """
    del torque_ext
    mats = _matrices(vehicle)
    q, omega, rho_r = split_state(x)
    u = np.asarray(u, dtype=np.float64)
    n_r = mats.actuator.shape[1]
    nx = RHO_START + n_r
    lead = np.broadcast_shapes(q.shape[:-1], u.shape[:-1])
    omega_x = skew(omega)
    h_x = skew(_body_momentum(omega, rho_r, mats))

    A = np.zeros((*lead, nx, nx))
    A[..., QUAT_SLICE, QUAT_SLICE] = _quat_rate_jacobian(omega, omega_x)
    A[..., QUAT_SLICE, OMEGA_SLICE] = _quat_rate_matrix(q)
    A[..., OMEGA_SLICE, OMEGA_SLICE] = -mats.inertia_inv @ (omega_x @ mats.inertia - h_x)
    A[..., OMEGA_SLICE, RHO_START:] = -mats.inertia_inv @ omega_x @ mats.actuator

    B = np.zeros((*lead, nx, n_r))
    B[..., OMEGA_SLICE, :] = -mats.inv_actuator
    B[..., RHO_START:, :] = np.eye(n_r)
    return A, B


def make_gyrostat_rhs(
    vehicle: AgileImager, torque_ext=None
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Bind ``gyrostat_rhs`` to a vehicle as ``f(x, u)`` for the integrators.

    Args:
        vehicle: parameters.
        torque_ext: constant external torque in body coordinates, shape (3,) or None [N m].
    """

    def f(x, u):
        return gyrostat_rhs(x, u, vehicle, torque_ext)

    return f


def _quat_rate_jacobian(omega, omega_x) -> np.ndarray:
    """∂q̇/∂q = 1/2 [[-ω^×, ω], [-ω^T, 0]] of (2.69), (B.50), shape (..., 4, 4)."""
    out = np.zeros((*omega.shape[:-1], N_QUAT, N_QUAT))
    out[..., :3, :3] = -0.5 * omega_x
    out[..., :3, 3] = 0.5 * omega
    out[..., 3, :3] = -0.5 * omega
    return out


def _quat_rate_matrix(q) -> np.ndarray:
    """∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T] of (2.69), (B.51), shape (..., 4, 3); q̇ is this
    times ω."""
    out = np.empty((*q.shape[:-1], N_QUAT, N_OMEGA))
    out[..., :3, :] = 0.5 * (q[..., 3, None, None] * np.eye(3) + skew(q[..., :3]))
    out[..., 3, :] = -0.5 * q[..., :3]
    return out


def _broadcast_leading(x, u) -> tuple[np.ndarray, np.ndarray]:
    x, u = np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64)
    if x.shape[:-1] == u.shape[:-1]:
        return x, u
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    return (np.broadcast_to(x, (*lead, x.shape[-1])),
            np.broadcast_to(u, (*lead, u.shape[-1])))


#: Stage increment k of ``gyrostat_rates`` for evaluating the rates at the state itself.
_ZERO_RATES = (0.0,) * (N_QUAT + N_OMEGA)


class GyrostatModel:
    """The gyrostat (3.3) of one vehicle in the forms a trajectory optimiser calls: ``rhs``
    and ``jacobians`` batched over leading axes with few numpy calls (a FOH discretisation
    calls them ~40 times an iteration on (K-1, nx)), and ``rhs_one`` for one state in float
    arithmetic (the scalar form's ``gyrostat_rates``: ~6 µs against ~60 µs for
    ``gyrostat_rhs`` at size 11, for an open-loop propagation of ~10^3 calls). No external
    torque. Each equals ``gyrostat_rhs`` / ``gyrostat_jacobians`` to rounding (module
    docstring for the order of operations).

    Attributes:
        vehicle: the parameters (J, A_r); nx = 7 + n_r, nu = n_r.
    """

    def __init__(self, vehicle: AgileImager) -> None:
        self.vehicle = vehicle
        self.nu = vehicle.n_wheels
        self.nx = RHO_START + self.nu
        self._mats = mats = _matrices(vehicle)
        self._inertia_flat = tuple(mats.inertia.ravel().tolist())
        self._inertia_inv_flat = tuple(mats.inertia_inv.ravel().tolist())
        self._actuator_flat = tuple(mats.actuator.ravel().tolist())
        self._actuator_rows = tuple(tuple(row) for row in mats.actuator.tolist())

    def rhs(self, x, u) -> np.ndarray:
        """ẋ of (3.3) for x (..., nx), u (..., nu) [1/s, rad/s^2, N m]."""
        mats = self._mats
        x, u = _broadcast_leading(x, u)
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = _body_momentum(omega, rho, mats)  # h [N m s]
        xdot = np.empty(x.shape)
        # q̇ = ∂q̇/∂ω ω (q̇ is linear in ω), (2.69).
        xdot[..., QUAT_SLICE] = np.matmul(_quat_rate_matrix(x[..., QUAT_SLICE]),
                                          omega[..., None])[..., 0]
        # ω̇ = J^-1 (h × ω - A_r τ_r) = J^-1 (h^× ω) - J^-1 A_r τ_r, (2.71).
        h_cross_w = np.matmul(skew(momentum), omega[..., None])[..., 0]
        xdot[..., OMEGA_SLICE] = h_cross_w @ mats.inertia_inv.T - u @ mats.inv_actuator.T
        xdot[..., RHO_START:] = u
        return xdot

    def jacobians(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) = (∂f/∂x, ∂f/∂u) of (B.48)-(B.54), shapes (..., nx, nx), (..., nx, nu)."""
        mats = self._mats
        x, u = _broadcast_leading(x, u)
        lead, nx = x.shape[:-1], self.nx
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = _body_momentum(omega, rho, mats)
        omega_x = skew(omega)
        jinv_omega_x = mats.inertia_inv @ omega_x
        a = np.zeros((*lead, nx, nx))
        a[..., QUAT_SLICE, QUAT_SLICE] = _quat_rate_jacobian(omega, omega_x)     # (B.50)
        a[..., QUAT_SLICE, OMEGA_SLICE] = _quat_rate_matrix(x[..., QUAT_SLICE])  # (B.51)
        a[..., OMEGA_SLICE, OMEGA_SLICE] = (mats.inertia_inv @ skew(momentum)    # (B.52)
                                            - jinv_omega_x @ mats.inertia)
        a[..., OMEGA_SLICE, RHO_START:] = -(jinv_omega_x @ mats.actuator)       # (B.53)
        b = np.zeros((*lead, nx, self.nu))
        b[..., OMEGA_SLICE, :] = -mats.inv_actuator                              # (B.54)
        b[..., RHO_START:, :] = np.eye(self.nu)
        return a, b

    def rhs_one(self, x, u) -> np.ndarray:
        """``rhs`` for one state x (nx,) and input u (nu,), in float arithmetic."""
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


def adcs_power_W(rho_r, tau_r, rotor_inertia_kg_m2: float) -> np.ndarray:
    """Instantaneous ADCS power P = Σ_i |τ_ri ρ_ri / J_r|, implements (B.38).

    ρ_ri / J_r is the wheel spin rate [rad/s]; its product with the wheel torque is the
    mechanical power of each wheel, counted as drawn whatever its sign (no regeneration).

    Args:
        rho_r: rotor momenta, shape (..., n_r) [N m s].
        tau_r: rotor torques, shape (..., n_r) [N m].
        rotor_inertia_kg_m2: J_r, > 0 [kg m^2].

    Returns:
        P, shape (...) [W].
    """
    if not rotor_inertia_kg_m2 > 0:
        raise ValueError(f"adcs_power_W: rotor_inertia_kg_m2 must be positive, "
                         f"got {rotor_inertia_kg_m2!r}")
    rho_r = np.asarray(rho_r, dtype=np.float64)
    tau_r = np.asarray(tau_r, dtype=np.float64)
    return np.sum(np.abs(tau_r * rho_r), axis=-1) / rotor_inertia_kg_m2


def adcs_energy_J(t, rho_r, tau_r, rotor_inertia_kg_m2: float) -> np.ndarray:
    """ADCS energy E = ∫ P dt by the trapezoid rule over samples, implements (B.39).

    Args:
        t: sample times, shape (n_t,), non-decreasing [s].
        rho_r: rotor momenta at the samples, shape (..., n_t, n_r) [N m s].
        tau_r: rotor torques at the samples, shape (..., n_t, n_r) [N m].
        rotor_inertia_kg_m2: J_r [kg m^2].

    Returns:
        E, shape (...) [J].
    """
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or np.any(np.diff(t) < 0):
        raise ValueError("adcs_energy_J: t must be a non-decreasing 1-D array of times [s]")
    power = adcs_power_W(rho_r, tau_r, rotor_inertia_kg_m2)
    if power.shape[-1] != t.shape[0]:
        raise ValueError(f"adcs_energy_J: {t.shape[0]} times but {power.shape[-1]} samples")
    return np.sum(0.5 * (power[..., 1:] + power[..., :-1]) * np.diff(t), axis=-1)


def _unit_directions(direction) -> np.ndarray:
    d = np.asarray(direction, dtype=np.float64)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm) & (norm > 0)):
        raise ValueError("envelope: direction must be a nonzero finite 3-vector")
    return d / norm


def torque_envelope_Nm(vehicle: AgileImager, direction) -> np.ndarray:
    """Largest body torque the wheels can apply along d, τ_max ||A_r^T d||_1, implements (B.24).

    Args:
        vehicle: parameters (A_r, wheel_torque_max_Nm).
        direction: body-frame directions d, shape (..., 3), normalised here [-].

    Returns:
        Torque magnitudes, shape (...) [N m].
    """
    d = _unit_directions(direction)
    z = d @ np.asarray(vehicle.actuator_jacobian)
    return vehicle.wheel_torque_max_Nm * np.sum(np.abs(z), axis=-1)


def momentum_envelope_Nms(vehicle: AgileImager, direction) -> np.ndarray:
    """Largest wheel momentum along d, ρ_max ||A_r^T d||_1 (App. B.3, (B.24) with ρ_max).

    Args:
        vehicle: parameters (A_r, wheel_momentum_max_Nms).
        direction: body-frame directions d, shape (..., 3), normalised here [-].

    Returns:
        Momentum magnitudes, shape (...) [N m s].
    """
    d = _unit_directions(direction)
    z = d @ np.asarray(vehicle.actuator_jacobian)
    return vehicle.wheel_momentum_max_Nms * np.sum(np.abs(z), axis=-1)


def inertial_angular_momentum(x, vehicle: AgileImager) -> np.ndarray:
    """Total angular momentum in inertial coordinates, R(q) (J ω + A_r ρ_r).

    Conserved when τ_ext = 0, whatever the rotor torques: they are internal.

    Args:
        x: states, shape (..., 7 + n_r).
        vehicle: parameters (J, A_r).

    Returns:
        h_I, shape (..., 3) [N m s].
    """
    mats = _matrices(vehicle)
    q, omega, rho_r = split_state(x)
    return rotate_vector(q, _body_momentum(omega, rho_r, mats))


def rotational_energy_J(x, vehicle: AgileImager) -> np.ndarray:
    """Body rotational energy E = 1/2 ω^T J ω.

    Conserved by the torque-free gyrostat with locked rotor momenta (τ_r = 0, τ_ext = 0):
    then ρ_r is constant and J ω̇ = -ω × h, so dE/dt = ω^T J ω̇ = -ω · (ω × h) = 0. With
    rotor torques this energy is not conserved (the wheels exchange energy with the body).

    Args:
        x: states, shape (..., 7 + n_r).
        vehicle: parameters (J).

    Returns:
        E, shape (...) [J].
    """
    mats = _matrices(vehicle)
    _, omega, _ = split_state(x)
    return 0.5 * np.sum(omega * (omega @ mats.inertia.T), axis=-1)

"""Gyrostat attitude dynamics with reaction wheels: dynamics, analytic Jacobians, ADCS metrics.

Implements the equations of rotational motion (2.70)-(2.72) / (3.3) of a rigid body carrying
n_r rotors whose spin axes are fixed in the body, their Jacobians (B.48)-(B.54), the ADCS
power and energy metrics (B.38)-(B.39) and the actuator envelopes of App. B.3 (B.24).
All kernels are pure functions on float64 arrays, batched over leading axes.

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
    x^×                             cross-product matrix (see ``quaternion.skew``)
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from sc_envs.dynamics.quaternion import cross, quat_kinematics, rotate_vector, skew
from sc_envs.spacecraft import AgileImager

__all__ = [
    "N_OMEGA",
    "N_QUAT",
    "OMEGA_SLICE",
    "QUAT_SLICE",
    "RHO_START",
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
    qq = A[..., QUAT_SLICE, QUAT_SLICE]
    qq[..., :3, :3] = -0.5 * omega_x
    qq[..., :3, 3] = 0.5 * omega
    qq[..., 3, :3] = -0.5 * omega
    qw = A[..., QUAT_SLICE, OMEGA_SLICE]
    qw[..., :3, :] = 0.5 * (q[..., 3, None, None] * np.eye(3) + skew(q[..., :3]))
    qw[..., 3, :] = -0.5 * q[..., :3]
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

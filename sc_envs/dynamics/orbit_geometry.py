"""Orbit geometry from an inertial state (r, v): directions, speeds, size and shape, and the
partial derivatives the SCP constraint linearisation needs (thesis (2.4)-(2.22), App. C.1).

All functions are pure, vectorised over leading batch axes (``r``, ``v`` of shape (..., 3))
and work in any central-body inertial frame (ECI, SCI, ...); ``mu`` is passed explicitly.
Angles and the element conversions live in :mod:`sc_envs.dynamics.orbit_elements`.

Notation (SI units):
    r, v       position [m] and velocity [m/s] in the inertial frame, shape (..., 3)
    mu         gravitational parameter of the central body [m^3/s^2]
    h          specific angular momentum r x v [m^2/s]                         (2.4)
    r^, t^, h^ radial, tangential and orbit-normal unit vectors [-]            (2.5)-(2.8)
    e          eccentricity vector [-]                                         (2.19)
    x^×        cross-product matrix, x^× y = x × y
    D f        Jacobian of f with respect to the stacked state [r; v]: shape (..., 6) for a
               scalar f, (..., 3, 6) for a vector f; columns 0-2 are d/dr, 3-5 are d/dv.

Singular points: unit vectors and the quantities built on them are undefined at r = 0,
h = 0 (rectilinear motion), and the eccentricity Jacobian at e = 0; callers keep away.
"""

from __future__ import annotations

import numpy as np

from sc_envs.dynamics.vectors import skew

__all__ = [
    "angular_momentum",
    "angular_momentum_jacobian",
    "circular_angular_rate",
    "circular_speed",
    "circular_speed_jacobian",
    "eccentricity",
    "eccentricity_jacobian",
    "eccentricity_vector",
    "eccentricity_vector_jacobian",
    "from_rtn",
    "inclination",
    "inclination_jacobian",
    "node_vector",
    "normal_speed",
    "normal_speed_jacobian",
    "normal_unit",
    "normal_unit_jacobian",
    "orbital_period",
    "radial_speed",
    "radial_speed_jacobian",
    "radial_unit",
    "radial_unit_jacobian",
    "radius",
    "radius_jacobian",
    "rtn_matrix",
    "semi_latus_rectum",
    "semi_latus_rectum_jacobian",
    "semi_major_axis",
    "semi_major_axis_jacobian",
    "specific_energy",
    "specific_energy_jacobian",
    "tangential_speed",
    "tangential_speed_jacobian",
    "tangential_unit",
    "tangential_unit_jacobian",
    "to_rtn",
    "velocity_unit",
]


def _f64(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, shape (...)."""
    return np.sqrt(np.sum(x * x, axis=-1))


def _unit_jacobian(x: np.ndarray) -> np.ndarray:
    """D_x (x / ||x||) = ||x||^-1 I - ||x||^-3 x x^T, shape (..., 3, 3) ((C.12)-(C.16))."""
    n = _norm(x)[..., None, None]
    return np.eye(3) / n - x[..., :, None] * x[..., None, :] / n**3


def _vec_jac(dr: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """Stack d/dr and d/dv blocks of a vector quantity into shape (..., 3, 6)."""
    dr, dv = np.broadcast_arrays(dr, dv)
    return np.concatenate([dr, dv], axis=-1)


def _row_times(row: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """row^T mat for row (..., 3) and mat (..., 3, k): shape (..., k)."""
    return np.einsum("...i,...ik->...k", row, mat)


# --- Vectors and frames ------------------------------------------------------------------


def radius(r) -> np.ndarray:
    """Orbit radius ||r|| [m], shape (...)."""
    return _norm(_f64(r))


def angular_momentum(r, v) -> np.ndarray:
    """Specific angular momentum h = r x v [m^2/s], shape (..., 3); implements (2.4)."""
    return np.cross(_f64(r), _f64(v))


def node_vector(r, v) -> np.ndarray:
    """Ascending-node vector n_A = k^ x h = [-h_y, h_x, 0] [m^2/s], shape (..., 3); (2.24)."""
    h = angular_momentum(r, v)
    return np.stack([-h[..., 1], h[..., 0], np.zeros_like(h[..., 0])], axis=-1)


def radial_unit(r) -> np.ndarray:
    """Radial unit vector r^ = r / ||r|| [-], shape (..., 3); implements (2.5)."""
    r = _f64(r)
    return r / _norm(r)[..., None]


def velocity_unit(v) -> np.ndarray:
    """Velocity unit vector v^ = v / ||v|| [-], shape (..., 3); implements (2.6)."""
    v = _f64(v)
    return v / _norm(v)[..., None]


def normal_unit(r, v) -> np.ndarray:
    """Orbit-normal unit vector h^ = h / ||h|| [-], shape (..., 3); implements (2.7)."""
    h = angular_momentum(r, v)
    return h / _norm(h)[..., None]


def tangential_unit(r, v) -> np.ndarray:
    """Tangential unit vector t^ = h^ x r^ [-], shape (..., 3); implements (2.8)."""
    return np.cross(normal_unit(r, v), radial_unit(r))


def rtn_matrix(r, v) -> np.ndarray:
    """Rotation ECI <- RTN, the matrix with columns [r^ t^ h^] [-], shape (..., 3, 3).

    Implements (2.12): ``x_eci = rtn_matrix(r, v) @ x_rtn``; its transpose is (2.13).
    Orthonormal with determinant +1 (t^ = h^ x r^ makes the triad right-handed).
    """
    return np.stack([radial_unit(r), tangential_unit(r, v), normal_unit(r, v)], axis=-1)


def to_rtn(x_inertial, r, v) -> np.ndarray:
    """Coordinates of inertial vectors x (..., 3) in the RTN frame of (r, v); (2.13)."""
    return np.einsum("...ji,...j->...i", rtn_matrix(r, v), _f64(x_inertial))


def from_rtn(x_rtn, r, v) -> np.ndarray:
    """Inertial coordinates of RTN vectors x (..., 3) for the state (r, v); (2.12)."""
    return np.einsum("...ij,...j->...i", rtn_matrix(r, v), _f64(x_rtn))


# --- Speeds, energy, size and shape ----------------------------------------------------------


def radial_speed(r, v) -> np.ndarray:
    """v_R = v . r^ [m/s], shape (...); implements (2.9)."""
    return np.sum(_f64(v) * radial_unit(r), axis=-1)


def tangential_speed(r, v) -> np.ndarray:
    """v_T = v . t^ [m/s], shape (...); implements (2.10). Equals ||h|| / ||r||."""
    return np.sum(_f64(v) * tangential_unit(r, v), axis=-1)


def normal_speed(r, v) -> np.ndarray:
    """v_N = v . h^ [m/s], shape (...); implements (2.11).

    With h^ taken from the same state this is identically zero (v is orthogonal to r x v);
    it is kept for completeness of the RTN decomposition. A normal-speed target in a
    fixed reference plane needs that plane's normal instead.
    """
    return np.sum(_f64(v) * normal_unit(r, v), axis=-1)


def circular_speed(r, mu: float) -> np.ndarray:
    """Circular-orbit speed v_C = sqrt(mu / ||r||) [m/s], shape (...); implements (2.14)."""
    return np.sqrt(mu / radius(r))


def circular_angular_rate(r, mu: float) -> np.ndarray:
    """Circular-orbit angular rate omega_c = sqrt(mu / ||r||^3) [rad/s]; implements (2.15)."""
    return np.sqrt(mu / radius(r) ** 3)


def specific_energy(r, v, mu: float) -> np.ndarray:
    """Specific orbital energy ||v||^2/2 - mu/||r|| [J/kg = m^2/s^2]; implements (2.16)."""
    v = _f64(v)
    return 0.5 * np.sum(v * v, axis=-1) - mu / radius(r)


def semi_major_axis(r, v, mu: float) -> np.ndarray:
    """Semi-major axis a = (2/||r|| - ||v||^2/mu)^-1 [m] (negative if hyperbolic); (2.17)."""
    v = _f64(v)
    return 1.0 / (2.0 / radius(r) - np.sum(v * v, axis=-1) / mu)


def orbital_period(a, mu: float) -> np.ndarray:
    """Keplerian period T_p = 2 pi sqrt(a^3 / mu) [s] for a > 0 [m]; implements (2.18)."""
    return 2.0 * np.pi * np.sqrt(_f64(a) ** 3 / mu)


def eccentricity_vector(r, v, mu: float) -> np.ndarray:
    """Eccentricity vector e = v x h / mu - r^ [-], shape (..., 3); implements (2.19)."""
    return np.cross(_f64(v), angular_momentum(r, v)) / mu - radial_unit(r)


def eccentricity(r, v, mu: float) -> np.ndarray:
    """Eccentricity e = ||e|| [-], shape (...); implements (2.20).

    Computed from the vector (2.19) rather than sqrt(1 - p/a) (2.22), which loses all
    digits near e = 0 to cancellation.
    """
    return _norm(eccentricity_vector(r, v, mu))


def semi_latus_rectum(r, v, mu: float) -> np.ndarray:
    """Semi-latus rectum p = ||h||^2 / mu [m], shape (...); implements (2.22)."""
    h = angular_momentum(r, v)
    return np.sum(h * h, axis=-1) / mu


def inclination(r, v) -> np.ndarray:
    """Inclination i in [0, pi] [rad], shape (...); implements (2.23).

    Evaluated as atan2(sqrt(h_x^2 + h_y^2), h_z), equal to arccos(h_z / ||h||) but accurate
    near i = 0 and i = pi where arccos loses half the digits.
    """
    h = angular_momentum(r, v)
    return np.arctan2(np.hypot(h[..., 0], h[..., 1]), h[..., 2])


# --- Jacobians with respect to [r; v] (App. C.1) ---------------------------------------------


def radius_jacobian(r, v) -> np.ndarray:
    """D ||r|| = [r^T / ||r||, 0] [-, s], shape (..., 6); as used in (C.88)."""
    rhat = radial_unit(r)
    return np.concatenate([rhat, np.zeros_like(rhat + _f64(v))], axis=-1)


def angular_momentum_jacobian(r, v) -> np.ndarray:
    """D h = [-v^×, r^×] [m/s, m], shape (..., 3, 6); implements (C.1)-(C.2)."""
    return _vec_jac(-skew(_f64(v)), skew(_f64(r)))


def radial_unit_jacobian(r, v) -> np.ndarray:
    """D r^ = [(I - r^ r^T)/||r||, 0] [1/m, s/m], shape (..., 3, 6); implements (C.12)."""
    d_r = _unit_jacobian(_f64(r))
    return _vec_jac(d_r, np.zeros_like(d_r + skew(_f64(v))))


def normal_unit_jacobian(r, v) -> np.ndarray:
    """D h^ = D_h h^ D h [1/m, s/m], shape (..., 3, 6); implements (C.17)-(C.20)."""
    d_hhat_dh = _unit_jacobian(angular_momentum(r, v))
    return d_hhat_dh @ angular_momentum_jacobian(r, v)


def tangential_unit_jacobian(r, v) -> np.ndarray:
    """D t^ = -r^^× D h^ + h^^× D r^ [1/m, s/m], shape (..., 3, 6); (C.27)-(C.34)."""
    rhat, hhat = radial_unit(r), normal_unit(r, v)
    return -skew(rhat) @ normal_unit_jacobian(r, v) + skew(hhat) @ radial_unit_jacobian(r, v)


def radial_speed_jacobian(r, v) -> np.ndarray:
    """D v_R = [v^T D_r r^, r^T] [1/s, -], shape (..., 6); implements (C.60)-(C.61)."""
    v = _f64(v)
    return _row_times(v, radial_unit_jacobian(r, v)) + np.concatenate(
        [np.zeros_like(v), radial_unit(r)], axis=-1
    )


def tangential_speed_jacobian(r, v) -> np.ndarray:
    """D v_T = [v^T D_r t^, t^T + v^T D_v t^] [1/s, -], shape (..., 6); (C.62)-(C.63)."""
    v = _f64(v)
    return _row_times(v, tangential_unit_jacobian(r, v)) + np.concatenate(
        [np.zeros_like(v), tangential_unit(r, v)], axis=-1
    )


def normal_speed_jacobian(r, v) -> np.ndarray:
    """D v_N = [v^T D_r h^, h^T + v^T D_v h^] [1/s, -], shape (..., 6); (C.64)-(C.65).

    Identically zero up to rounding, like v_N itself (see :func:`normal_speed`).
    """
    v = _f64(v)
    return _row_times(v, normal_unit_jacobian(r, v)) + np.concatenate(
        [np.zeros_like(v), normal_unit(r, v)], axis=-1
    )


def circular_speed_jacobian(r, v, mu: float) -> np.ndarray:
    """D v_C = [-sqrt(mu)/2 ||r||^-5/2 r^T, 0] [1/s, -], shape (..., 6); implements (C.66)."""
    r = _f64(r)
    d_r = -0.5 * np.sqrt(mu) * radius(r)[..., None] ** -2.5 * r
    return np.concatenate([d_r, np.zeros_like(d_r + _f64(v))], axis=-1)


def specific_energy_jacobian(r, v, mu: float) -> np.ndarray:
    """D energy = [mu r^T / ||r||^3, v^T] [m/s^2, m/s], shape (..., 6); from (2.16)."""
    r, v = np.broadcast_arrays(_f64(r), _f64(v))
    return np.concatenate([mu * r / radius(r)[..., None] ** 3, v], axis=-1)


def semi_major_axis_jacobian(r, v, mu: float) -> np.ndarray:
    """D a = a^2 [2 r^T / ||r||^3, 2 v^T / mu] [-, s], shape (..., 6); (C.40)-(C.41)."""
    r, v = np.broadcast_arrays(_f64(r), _f64(v))
    a2 = semi_major_axis(r, v, mu)[..., None] ** 2
    return np.concatenate([a2 * 2.0 * r / radius(r)[..., None] ** 3, a2 * 2.0 * v / mu], axis=-1)


def eccentricity_vector_jacobian(r, v, mu: float) -> np.ndarray:
    """D e [1/m, s/m], shape (..., 3, 6); implements (C.3)-(C.9).

    D_r e = v^× D_r h / mu - D_r r^ = -v^× v^× / mu - D_r r^,
    D_v e = (-h^× + v^× D_v h) / mu = (-h^× + v^× r^×) / mu.
    """
    r, v = _f64(r), _f64(v)
    v_x = skew(v)
    d_r = -(v_x @ v_x) / mu - _unit_jacobian(r)
    d_v = (-skew(angular_momentum(r, v)) + v_x @ skew(r)) / mu
    return _vec_jac(d_r, d_v)


def eccentricity_jacobian(r, v, mu: float) -> np.ndarray:
    """D e = (e^T / ||e||) D e_vec [1/m, s/m], shape (..., 6); implements (C.42)-(C.45).

    Singular at e = 0 (the norm is not differentiable there); the alternative route
    (C.46)-(C.53) through p and a has the same singularity and worse rounding.
    """
    e_vec = eccentricity_vector(r, v, mu)
    e_hat = e_vec / _norm(e_vec)[..., None]
    return _row_times(e_hat, eccentricity_vector_jacobian(r, v, mu))


def semi_latus_rectum_jacobian(r, v, mu: float) -> np.ndarray:
    """D p = (2 h^T / mu) D h [-, s], shape (..., 6); implements (C.47)-(C.49)."""
    h = angular_momentum(r, v)
    return _row_times(2.0 * h / mu, angular_momentum_jacobian(r, v))


def inclination_jacobian(r, v) -> np.ndarray:
    """D i [rad/m, rad s/m], shape (..., 6); implements (C.54)-(C.59).

    D_h i = -(k^T / ||h|| - h_z h^T / ||h||^3) / sin i, with sin i = ||h_xy|| / ||h||;
    singular for equatorial orbits (i = 0 or pi).
    """
    h = angular_momentum(r, v)
    h_norm = _norm(h)[..., None]
    sin_i = np.hypot(h[..., 0], h[..., 1])[..., None] / h_norm
    d_hz = np.zeros_like(h)
    d_hz[..., 2] = 1.0
    d_i_dh = -(d_hz / h_norm - h[..., 2:3] * h / h_norm**3) / sin_i
    return _row_times(d_i_dh, angular_momentum_jacobian(r, v))

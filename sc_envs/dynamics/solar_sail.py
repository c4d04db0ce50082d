"""Flat, perfectly reflecting solar sail in heliocentric two-body motion (thesis App. C.4-C.5).

The sail normal is set by the cone angle alpha (from the Sun line r^) and the clock angle
beta (from the orbit normal h^ towards the tangential t^), (C.126)-(C.129). The SRP
acceleration in the Sun-centred inertial (SCI) frame is (C.145); the Jacobians are
(C.82)-(C.86), assembled into the state-space Jacobians (C.149)-(C.151).

Notation (SI units):
    r, v     SCI position [m] and velocity [m/s], shape (..., 3)
    x        state [r; v], shape (..., 6)                                         (C.146)
    u        input [alpha, beta] [rad], shape (..., 2)                            (C.147)
    a_c      characteristic acceleration, SRP at 1 AU with the sail facing the Sun [m/s^2]
    r_AU     one astronomical unit, ``AU_M`` [m]
    s        a_c (r_AU / ||r||)^2, the SRP scale at the current distance [m/s^2]
    c        [cos^3 alpha, sin alpha cos^2 alpha sin beta, sin alpha cos^2 alpha cos beta],
             the RTN direction weights of (C.143) [-]

The thesis restricts alpha to [0, pi/2] (C.126). Negative cone angles are accepted: the
pair (-alpha, beta) gives the same acceleration as (alpha, beta + pi), so the radial part
cos^3 alpha is never negative for |alpha| <= pi/2 (a flat sail cannot pull towards the Sun).
"""

from __future__ import annotations

import numpy as np

from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.orbit_geometry import (
    normal_unit_jacobian,
    radial_unit_jacobian,
    rtn_matrix,
    tangential_unit_jacobian,
)
from sc_envs.dynamics.orbital import gravity_accel, gravity_accel_jacobian
from sc_envs.spacecraft import SolarSail

__all__ = [
    "sail_accel",
    "sail_accel_jacobians",
    "sail_jacobians",
    "sail_rhs",
]


def _direction_weights(cone_rad, clock_rad) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RTN weights c of (C.143) and their derivatives d c/d alpha (C.85), d c/d beta (C.86)."""
    ca, sa = np.cos(cone_rad), np.sin(cone_rad)
    cb, sb = np.cos(clock_rad), np.sin(clock_rad)
    ca2 = ca * ca
    weights = np.stack([ca2 * ca, sa * ca2 * sb, sa * ca2 * cb], axis=-1)
    transverse_rate = ca * (ca2 - 2.0 * sa * sa)  # d(sin a cos^2 a)/da
    d_cone = np.stack([-3.0 * sa * ca2, transverse_rate * sb, transverse_rate * cb], axis=-1)
    d_clock = np.stack([np.zeros_like(ca * cb), sa * ca2 * cb, -sa * ca2 * sb], axis=-1)
    return weights, d_cone, d_clock


def _srp_scale(r: np.ndarray, char_accel_m_s2) -> np.ndarray:
    """s = a_c (r_AU / ||r||)^2 [m/s^2], shape (...); from (C.139)-(C.141)."""
    return np.asarray(char_accel_m_s2, dtype=np.float64) * AU_M**2 / np.sum(r * r, axis=-1)


def sail_accel(r, v, cone_rad, clock_rad, char_accel_m_s2) -> np.ndarray:
    """SRP acceleration of an ideal flat sail in the SCI frame; implements (C.145).

    a_S = a_c (r_AU / ||r||)^2 [r^ t^ h^] c(alpha, beta).

    Args:
        r: SCI position, shape (..., 3) [m].
        v: SCI velocity, shape (..., 3) [m/s] (sets t^ and h^).
        cone_rad: cone angle alpha, shape (...) [rad], |alpha| <= pi/2.
        clock_rad: clock angle beta, shape (...) [rad].
        char_accel_m_s2: characteristic acceleration a_c [m/s^2], (C.141).

    Returns:
        Acceleration, shape (..., 3) [m/s^2].
    """
    r = np.asarray(r, dtype=np.float64)
    weights, _, _ = _direction_weights(cone_rad, clock_rad)
    direction = np.einsum("...ij,...j->...i", rtn_matrix(r, v), weights)
    return _srp_scale(r, char_accel_m_s2)[..., None] * direction


def sail_accel_jacobians(
    r, v, cone_rad, clock_rad, char_accel_m_s2
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Partials of :func:`sail_accel`; implements (C.82)-(C.86).

    Args:
        r, v, cone_rad, clock_rad, char_accel_m_s2: as in :func:`sail_accel`.

    Returns:
        (D_r a_S (..., 3, 3) [1/s^2], D_v a_S (..., 3, 3) [1/s],
        D_alpha a_S (..., 3) [m/s^2/rad], D_beta a_S (..., 3) [m/s^2/rad]).
    """
    r, v = np.broadcast_arrays(np.asarray(r, np.float64), np.asarray(v, np.float64))
    weights, d_cone, d_clock = _direction_weights(cone_rad, clock_rad)
    scale = _srp_scale(r, char_accel_m_s2)[..., None]
    frame = rtn_matrix(r, v)
    direction = np.einsum("...ij,...j->...i", frame, weights)
    # sum_k c_k D e_k over the RTN unit vectors e_k, each D e_k of shape (..., 3, 6)
    d_direction = (
        weights[..., 0, None, None] * radial_unit_jacobian(r, v)
        + weights[..., 1, None, None] * tangential_unit_jacobian(r, v)
        + weights[..., 2, None, None] * normal_unit_jacobian(r, v)
    )
    # d/dr (1/||r||^2) = -2 r^T / ||r||^4, (C.83), so D_r s = -2 s r^T / ||r||^2
    d_scale_dr = -2.0 * scale * r / np.sum(r * r, axis=-1, keepdims=True)
    d_r = scale[..., None] * d_direction[..., :3] + direction[..., :, None] * d_scale_dr[
        ..., None, :
    ]
    d_v = scale[..., None] * d_direction[..., 3:]
    d_alpha = scale * np.einsum("...ij,...j->...i", frame, d_cone)
    d_beta = scale * np.einsum("...ij,...j->...i", frame, d_clock)
    return d_r, d_v, d_alpha, d_beta


def sail_rhs(x, u, sail: SolarSail) -> np.ndarray:
    """Heliocentric sail dynamics x' = [v; a_G + a_S]; implements (C.146)-(C.148).

    Args:
        x: state [r; v], shape (..., 6) [m, m/s], SCI frame.
        u: input [cone alpha, clock beta], shape (..., 2) [rad].
        sail: sail parameters (characteristic acceleration).

    Returns:
        State derivative, shape (..., 6) [m/s, m/s^2].
    """
    x, u = np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64)
    r, v = x[..., :3], x[..., 3:]
    accel = gravity_accel(r, MU_SUN_M3_S2) + sail_accel(
        r, v, u[..., 0], u[..., 1], sail.characteristic_accel_m_s2
    )
    v, accel = np.broadcast_arrays(v, accel)
    return np.concatenate([v, accel], axis=-1)


def sail_jacobians(x, u, sail: SolarSail) -> tuple[np.ndarray, np.ndarray]:
    """State and input Jacobians of :func:`sail_rhs`; implements (C.149)-(C.151).

    Args:
        x: state [r; v], shape (..., 6) [m, m/s].
        u: input [alpha, beta], shape (..., 2) [rad].
        sail: sail parameters.

    Returns:
        (A = D_x f, shape (..., 6, 6); B = D_u f, shape (..., 6, 2)), SI units.
    """
    x, u = np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64)
    r, v = x[..., :3], x[..., 3:]
    d_r, d_v, d_alpha, d_beta = sail_accel_jacobians(
        r, v, u[..., 0], u[..., 1], sail.characteristic_accel_m_s2
    )
    batch = d_r.shape[:-2]
    a_mat = np.zeros((*batch, 6, 6))
    a_mat[..., :3, 3:] = np.eye(3)
    a_mat[..., 3:, :3] = gravity_accel_jacobian(r, MU_SUN_M3_S2) + d_r
    a_mat[..., 3:, 3:] = d_v
    b_mat = np.zeros((*batch, 6, 2))
    b_mat[..., 3:, 0] = d_alpha
    b_mat[..., 3:, 1] = d_beta
    return a_mat, b_mat

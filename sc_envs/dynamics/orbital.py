"""Earth orbital accelerations in ECI and the LEO low-thrust right-hand side, with Jacobians.

Implements central gravity (2.3)/(C.67)-(C.68), J2 (2.32)/(C.69)-(C.73), atmospheric drag
(2.33)/(C.74)-(C.77), thrust (2.34)/(C.78)-(C.80), mass flow (2.35)/(C.125) and the LEO
dynamics (2.36)-(2.38) in the state/input form of App. C.3, (C.117)-(C.124). Perturbations
compose by addition. Every function is vectorised over leading batch axes and works in
float64 SI units; Jacobians are analytic and returned in the same batched layout
(``(..., 3, 3)`` for a vector-by-vector derivative, ``(..., 3)`` for a vector-by-scalar or
scalar-by-vector one).

Modelling choices where the thesis is silent:

- Drag uses the inertial velocity, exactly as (2.33): the co-rotation of the atmosphere
  with the Earth is neglected (it would change the relative speed by up to ~7 %).
- Density comes from the static Harris-Priester model of ``sc_envs.dynamics.atmosphere``,
  a function of altitude h = ||r|| - R_EARTH_M over a spherical Earth of the equatorial
  radius (geodetic flattening neglected: near the poles h is overstated by up to ~21 km).
- ||T|| is not differentiable at T = 0; there the mass-flow Jacobian (C.125) returns 0,
  the minimum-norm subgradient.

Notation:
    r, v   ECI position [m] and velocity [m/s], shape (..., 3)
    m      spacecraft mass [kg], shape (...)
    T      thrust vector in ECI [N], shape (..., 3)
    x      state [r, v, m] (..., 7) (C.117); u = T (..., 3) (C.118)
    mu     gravitational parameter [m^3/s^2]; J2 [-]; r_E equatorial radius [m]
    C_D    drag coefficient [-]; S drag reference area [m^2]; rho density [kg/m^3]
    Isp    specific impulse [s]; g0 standard gravity [m/s^2]
    D_y f  Jacobian of f with respect to y
"""

from __future__ import annotations

import numpy as np

from sc_envs.constants import G0_M_S2, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import density_and_derivative
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "drag_accel",
    "drag_accel_jacobians",
    "gravity_accel",
    "gravity_accel_jacobian",
    "j2_accel",
    "j2_accel_jacobian",
    "leo_jacobians",
    "leo_rhs",
    "mass_flow_jacobian",
    "mass_flow_kg_s",
    "thrust_accel",
    "thrust_accel_jacobians",
]

# Diagonal offsets c of G_J2(r) = diag(5 (r_z/||r||)^2 - c), (C.71).
_J2_OFFSETS = np.array([1.0, 1.0, 3.0])
_EYE3 = np.eye(3)


def _f64(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64)


def _norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, shape (...)."""
    return np.sqrt(np.einsum("...i,...i->...", a, a))


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., :, None] * b[..., None, :]


# --- Central gravity --------------------------------------------------------------------
def gravity_accel(r, mu: float = MU_EARTH_M3_S2) -> np.ndarray:
    """Central-body gravity a_G = -mu r / ||r||^3, implements (2.3)/(C.67).

    Args:
        r: ECI position (..., 3) [m].
        mu: gravitational parameter [m^3/s^2].

    Returns:
        Acceleration (..., 3) [m/s^2].
    """
    r = _f64(r)
    rn = _norm(r)[..., None]
    return -mu * r / rn**3


def gravity_accel_jacobian(r, mu: float = MU_EARTH_M3_S2) -> np.ndarray:
    """D_r a_G = -mu/||r||^3 I + 3 mu/||r||^5 r r^T, implements (C.68).

    Args:
        r: ECI position (..., 3) [m].
        mu: gravitational parameter [m^3/s^2].

    Returns:
        Jacobian (..., 3, 3) [1/s^2].
    """
    r = _f64(r)
    rn = _norm(r)[..., None, None]
    return -mu / rn**3 * _EYE3 + 3.0 * mu / rn**5 * _outer(r, r)


# --- J2 ---------------------------------------------------------------------------------
def j2_accel(
    r, mu: float = MU_EARTH_M3_S2, j2: float = J2_EARTH, r_eq: float = R_EARTH_M
) -> np.ndarray:
    """Oblateness acceleration a_J2 = k_J2 / ||r||^5 G_J2(r) r, implements (2.32)/(C.69)-(C.71).

    k_J2 = 1.5 J2 mu r_E^2 and G_J2 = diag(5 (r_z/||r||)^2 - [1, 1, 3]).

    Args:
        r: ECI position (..., 3) [m] (z along the Earth's rotation axis).
        mu: gravitational parameter [m^3/s^2].
        j2: second zonal harmonic J2 [-].
        r_eq: equatorial radius r_E [m].

    Returns:
        Acceleration (..., 3) [m/s^2].
    """
    r = _f64(r)
    r2 = np.einsum("...i,...i->...", r, r)[..., None]
    k_j2 = 1.5 * j2 * mu * r_eq**2
    g = 5.0 * r[..., 2:3] ** 2 / r2 - _J2_OFFSETS
    return k_j2 / r2**2.5 * g * r


def j2_accel_jacobian(
    r, mu: float = MU_EARTH_M3_S2, j2: float = J2_EARTH, r_eq: float = R_EARTH_M
) -> np.ndarray:
    """D_r a_J2, implements (C.72)-(C.73).

    With g = 5 r_z^2/||r||^2 - c and dg = D_r g (the same row for every component, (C.73)):
    D_r a_J2 = k_J2/||r||^5 [diag(g) + r dg - 5 (g*r) r^T / ||r||^2].

    Args:
        r: ECI position (..., 3) [m].
        mu: gravitational parameter [m^3/s^2].
        j2: second zonal harmonic J2 [-].
        r_eq: equatorial radius r_E [m].

    Returns:
        Jacobian (..., 3, 3) [1/s^2].
    """
    r = _f64(r)
    r2 = np.einsum("...i,...i->...", r, r)[..., None]
    z = r[..., 2:3]
    k_j2 = 1.5 * j2 * mu * r_eq**2
    g = 5.0 * z**2 / r2 - _J2_OFFSETS
    # D_r (5 r_z^2/||r||^2) = 10 r_z e_z^T/||r||^2 - 10 r_z^2 r^T/||r||^4, (C.73)
    dg = -10.0 * z**2 / r2**2 * r
    dg[..., 2] += 10.0 * z[..., 0] / r2[..., 0]
    inner = g[..., :, None] * _EYE3 + _outer(r, dg) - 5.0 * _outer(g * r, r) / r2[..., None]
    return k_j2 / r2[..., None] ** 2.5 * inner


# --- Drag -------------------------------------------------------------------------------
def drag_accel(
    r, v, m, cd: float, area_m2: float, *, r_body_m: float = R_EARTH_M
) -> np.ndarray:
    """Drag a_D = -1/2 rho(h)/m C_D S ||v|| v, implements (2.33)/(C.74).

    v is the inertial velocity, as in (2.33): the atmosphere's co-rotation is neglected.
    rho is the static Harris-Priester density at h = ||r|| - r_body_m (spherical Earth).

    Args:
        r: ECI position (..., 3) [m].
        v: ECI velocity (..., 3) [m/s].
        m: mass (...) [kg].
        cd: drag coefficient C_D [-].
        area_m2: reference area S [m^2].
        r_body_m: radius of the spherical Earth for the altitude [m].

    Returns:
        Acceleration (..., 3) [m/s^2].
    """
    r, v, m = _f64(r), _f64(v), _f64(m)
    rho, _ = density_and_derivative(_norm(r) - r_body_m)
    coeff = -0.5 * cd * area_m2 * rho / m * _norm(v)
    return coeff[..., None] * v


def drag_accel_jacobians(
    r, v, m, cd: float, area_m2: float, *, r_body_m: float = R_EARTH_M
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Jacobians of the drag acceleration (2.33), implements (C.75)-(C.77).

    D_r a_D = -C_D S/(2m) ||v|| v (drho/dh) r^T/||r||                        (C.75)
    D_v a_D = -rho C_D S/(2m) (||v|| I + v v^T/||v||)   (= 0 at v = 0)         (C.76)
    D_m a_D = +rho C_D S/(2 m^2) ||v|| v                                       (C.77)

    At a Harris-Priester table height drho/dh is one-sided (see the atmosphere module).

    Args:
        r, v, m, cd, area_m2, r_body_m: as in :func:`drag_accel`.

    Returns:
        (D_r (..., 3, 3) [1/s^2], D_v (..., 3, 3) [1/s], D_m (..., 3) [m/(s^2 kg)]).
    """
    r, v, m = _f64(r), _f64(v), _f64(m)
    rn = _norm(r)
    vn = _norm(v)
    rho, drho_dh = density_and_derivative(rn - r_body_m)
    half_cds_over_m = 0.5 * cd * area_m2 / m
    speed_v = vn[..., None] * v
    d_r = _outer(-(half_cds_over_m * drho_dh / rn)[..., None] * speed_v, r)
    # v v^T / ||v|| -> 0 as v -> 0; guard the division so v = 0 gives the limit.
    v_over_vn = v / np.where(vn > 0.0, vn, 1.0)[..., None]
    d_v = -(half_cds_over_m * rho)[..., None, None] * (
        vn[..., None, None] * _EYE3 + _outer(v, v_over_vn)
    )
    d_m = (half_cds_over_m * rho / m)[..., None] * speed_v
    return d_r, d_v, d_m


# --- Thrust and mass flow ---------------------------------------------------------------
def thrust_accel(m, thrust_N) -> np.ndarray:
    """Thrust acceleration a_T = T/m, implements (2.34)/(C.78).

    Args:
        m: mass (...) [kg].
        thrust_N: thrust vector T (..., 3) [N], same frame as the output.

    Returns:
        Acceleration (..., 3) [m/s^2].
    """
    return _f64(thrust_N) / _f64(m)[..., None]


def thrust_accel_jacobians(m, thrust_N) -> tuple[np.ndarray, np.ndarray]:
    """D_m a_T = -T/m^2 and D_T a_T = I/m, implements (C.79)-(C.80).

    Args:
        m: mass (...) [kg].
        thrust_N: thrust vector T (..., 3) [N].

    Returns:
        (D_m (..., 3) [m/(s^2 kg)], D_T (..., 3, 3) [1/kg]).
    """
    m, thrust = _f64(m), _f64(thrust_N)
    inv_m = 1.0 / np.broadcast_to(m, np.broadcast_shapes(m.shape, thrust.shape[:-1]))
    return -thrust * inv_m[..., None] ** 2, inv_m[..., None, None] * _EYE3


def mass_flow_kg_s(thrust_N, isp_s: float) -> np.ndarray:
    """Mass rate dm/dt = -||T|| / (g0 Isp) [kg/s] (<= 0), implements (2.35)/(2.38).

    Args:
        thrust_N: thrust vector T (..., 3) [N].
        isp_s: specific impulse Isp [s].

    Returns:
        dm/dt (...) [kg/s].
    """
    return -_norm(_f64(thrust_N)) / (G0_M_S2 * isp_s)


def mass_flow_jacobian(thrust_N, isp_s: float) -> np.ndarray:
    """D_T (dm/dt) = -T^T / (g0 Isp ||T||), implements (C.125).

    ||T|| is not differentiable at T = 0; there this returns 0, the minimum-norm element
    of the subdifferential {-g^T/(g0 Isp) : ||g|| <= 1}.

    Args:
        thrust_N: thrust vector T (..., 3) [N].
        isp_s: specific impulse Isp [s].

    Returns:
        Row Jacobian (..., 3) [kg/(s N)].
    """
    thrust = _f64(thrust_N)
    tn = _norm(thrust)
    safe = np.where(tn > 0.0, tn, 1.0)[..., None]
    return np.where(tn[..., None] > 0.0, -thrust / (G0_M_S2 * isp_s * safe), 0.0)


# --- LEO right-hand side (App. C.3) ------------------------------------------------------
def _split_state(x, u):
    x, u = _f64(x), _f64(u)
    if x.shape[-1] != 7 or u.shape[-1] != 3:
        raise ValueError(f"leo: x must be (..., 7) and u (..., 3), got {x.shape} and {u.shape}")
    batch = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    if x.shape[:-1] != batch:
        x = np.broadcast_to(x, (*batch, 7))
    if u.shape[:-1] != batch:
        u = np.broadcast_to(u, (*batch, 3))
    return x[..., 0:3], x[..., 3:6], x[..., 6], u, batch


def leo_rhs(
    x, u, vehicle: LowThrustSmallsat, *, j2: bool = True, drag: bool = True
) -> np.ndarray:
    """LEO low-thrust dynamics xdot = f(x, u), implements (2.36)-(2.38)/(C.119)-(C.121).

    rdot = v;  vdot = a_G + a_J2 + a_D + a_T;  mdot = -||T||/(g0 Isp), with Earth constants
    from ``sc_envs.constants`` and C_D, S, Isp from ``vehicle``. No mass floor is applied
    here: keeping m above the dry mass is the caller's constraint.

    Args:
        x: state [r (m), v (m/s), m (kg)], shape (..., 7), ECI (C.117).
        u: thrust T in ECI, shape (..., 3) [N] (C.118); broadcast against x.
        vehicle: C_D, drag area and Isp source.
        j2: include the J2 acceleration (2.32).
        drag: include the drag acceleration (2.33).

    Returns:
        xdot (..., 7) [m/s, m/s^2, kg/s].
    """
    r, v, m, thrust, batch = _split_state(x, u)
    accel = gravity_accel(r, MU_EARTH_M3_S2) + thrust_accel(m, thrust)
    if j2:
        accel = accel + j2_accel(r, MU_EARTH_M3_S2, J2_EARTH, R_EARTH_M)
    if drag:
        accel = accel + drag_accel(r, v, m, vehicle.drag_coefficient, vehicle.drag_area_m2)
    xdot = np.empty((*batch, 7))
    xdot[..., 0:3] = v
    xdot[..., 3:6] = accel
    xdot[..., 6] = mass_flow_kg_s(thrust, vehicle.specific_impulse_s)
    return xdot


def leo_jacobians(
    x, u, vehicle: LowThrustSmallsat, *, j2: bool = True, drag: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """A = D_x f and B = D_u f of :func:`leo_rhs`, implements (C.123)-(C.125).

    A = [[0, I, 0], [D_r(a_G + a_J2 + a_D), D_v a_D, D_m(a_D + a_T)], [0, 0, 0]],
    B = [[0], [I/m], [-T^T/(g0 Isp ||T||)]] (last row 0 at T = 0, see
    :func:`mass_flow_jacobian`).

    Args:
        x, u, vehicle, j2, drag: as in :func:`leo_rhs`.

    Returns:
        (A (..., 7, 7), B (..., 7, 3)) in SI units of xdot per unit of x and of u.
    """
    r, v, m, thrust, batch = _split_state(x, u)
    a_mat = np.zeros((*batch, 7, 7))
    b_mat = np.zeros((*batch, 7, 3))
    a_mat[..., 0:3, 3:6] = _EYE3
    d_r = gravity_accel_jacobian(r, MU_EARTH_M3_S2)
    d_m, d_thrust = thrust_accel_jacobians(m, thrust)
    if j2:
        d_r = d_r + j2_accel_jacobian(r, MU_EARTH_M3_S2, J2_EARTH, R_EARTH_M)
    if drag:
        drag_r, drag_v, drag_m = drag_accel_jacobians(
            r, v, m, vehicle.drag_coefficient, vehicle.drag_area_m2
        )
        d_r = d_r + drag_r
        a_mat[..., 3:6, 3:6] = drag_v
        d_m = d_m + drag_m
    a_mat[..., 3:6, 0:3] = d_r
    a_mat[..., 3:6, 6] = d_m
    b_mat[..., 3:6, :] = d_thrust
    b_mat[..., 6, :] = mass_flow_jacobian(thrust, vehicle.specific_impulse_s)
    return a_mat, b_mat

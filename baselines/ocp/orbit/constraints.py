"""Linearised orbital constraints of App. C.2, (C.87)-(C.116), as affine maps about a reference.

Every function takes the reference state(s) and returns an ``AffineMap`` (coef, offset) with
g(z) ≈ coef · z + offset, the first-order expansion of the nonlinear quantity g about the
reference z̄; at z = z̄ it equals g(z̄). Problems turn these into cvxpy parameters (see
``scaled``) so one compiled subproblem serves every iteration. The functions are pure numpy,
vectorised over leading batch axes.

Which constraints are cone-free: every map here is affine, so a bound on it is a pair of
linear inequalities. The thesis keeps the convex upper bounds ||r|| <= r_max (C.89) and
||T|| <= T_max (C.91) as second-order cones; ``radius_upper_bound`` and
``thrust_direction_facets`` give the cone-free replacements used by the orbit problems at
large K (see those functions for why they are exact at a converged solution).

Notation (SI units):
    r, v     position [m] and velocity [m/s], shape (..., 3); z = [r; v] (..., 6)
    r̄, v̄, T̄  reference (previous-iterate) values; r̂ = r / ||r||
    T        thrust [N]; mu gravitational parameter [m^3/s^2]
    AffineMap.coef (..., n) and .offset (...): g ≈ coef · z + offset, n = 3 or 6 (or 6 for
             a pair of positions [r_i; r_j] in ``angular_spacing``)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sc_envs.dynamics import orbit_geometry as geo

__all__ = [
    "DEFAULT_FACET_RINGS",
    "AffineMap",
    "angular_spacing",
    "circularity_tangential_speed",
    "eccentricity_map",
    "eccentricity_vector_map",
    "normal_plane_basis",
    "normal_speed_in_plane",
    "orbit_normal_alignment",
    "radial_speed_map",
    "radius_lower_bound",
    "radius_map",
    "radius_upper_bound",
    "scaled",
    "semi_major_axis_map",
    "thrust_direction_facets",
    "thrust_lower_bound",
]


class AffineMap(NamedTuple):
    """g(z) ≈ coef · z + offset about a reference: coef (..., n) [g units / z units],
    offset (...) [g units]. ``__call__`` evaluates it."""

    coef: np.ndarray
    offset: np.ndarray

    def __call__(self, z) -> np.ndarray:
        return np.einsum("...i,...i->...", self.coef, np.asarray(z, dtype=np.float64)) + self.offset


def _expand(value, gradient, z_ref) -> AffineMap:
    """value + gradient · (z - z_ref) as coef · z + offset."""
    gradient = np.asarray(gradient, dtype=np.float64)
    offset = np.asarray(value, dtype=np.float64) - np.einsum("...i,...i->...", gradient, z_ref)
    return AffineMap(gradient, offset)


def _stack(r, v) -> np.ndarray:
    return np.concatenate([np.asarray(r, dtype=np.float64), np.asarray(v, dtype=np.float64)],
                          axis=-1)


def scaled(amap: AffineMap, z_scale, z_offset, unit: float = 1.0) -> AffineMap:
    """Re-express an ``AffineMap`` on scaled variables z = s ⊙ z̄ + c, divided by ``unit``.

    Returns the map of z̄ with coef s ⊙ coef / unit and offset (offset + coef · c) / unit, so a
    bound |g - g_des| <= eps becomes a bound in units of ``unit`` on the scaled variables.
    """
    coef = amap.coef * np.asarray(z_scale) / unit
    offset = (amap.offset + np.einsum("...i,i->...", amap.coef, np.asarray(z_offset))) / unit
    return AffineMap(coef, offset)


# --- Path constraints -------------------------------------------------------------------
def radius_lower_bound(r_ref) -> AffineMap:
    """Linearised ||r|| about r̄: ||r|| ≈ r̂(r̄) · r, implements (C.88) (offset 0).

    Since ||r|| >= r̂(r̄) · r for every r (Cauchy-Schwarz), r_min <= r̂(r̄) · r is an inner
    (conservative) approximation of r_min <= ||r||. Coef (..., 3) [-]."""
    r_ref = np.asarray(r_ref, dtype=np.float64)
    return AffineMap(geo.radial_unit(r_ref), np.zeros(r_ref.shape[:-1]))


def radius_upper_bound(r_ref) -> AffineMap:
    """Cone-free stand-in for the convex ||r|| <= r_max of (C.89): the same map r̂(r̄) · r.

    r̂(r̄) · r <= r_max is an outer approximation (r̂ · r <= ||r||): it can admit ||r|| above
    r_max by ||r_⊥||² / (2 r_max) to second order in the component r_⊥ normal to r̄, which
    vanishes at a converged solution (r = r̄). Used because a cone per node makes cvxpy's
    DPP compile explode at large K (docs/ARCHITECTURE.md). Coef (..., 3) [-]."""
    return radius_lower_bound(r_ref)


def thrust_lower_bound(thrust_ref) -> AffineMap:
    """Linearised ||T|| about T̄: ||T|| ≈ T̂(T̄) · T, implements (C.91) (offset 0).

    Undefined at T̄ = 0, where a zero coef is returned (the bound T_min <= 0 then fails for
    T_min > 0, so seed T_min > 0 problems with a nonzero thrust guess). Coef (..., 3) [-]."""
    thrust_ref = np.asarray(thrust_ref, dtype=np.float64)
    norm = np.linalg.norm(thrust_ref, axis=-1, keepdims=True)
    unit = np.divide(thrust_ref, norm, out=np.zeros_like(thrust_ref), where=norm > 0)
    return AffineMap(unit, np.zeros(thrust_ref.shape[:-1]))


#: Rings (tilt from d [deg], facet count, azimuth offset [fraction of the spacing]) of the
#: default ``thrust_direction_facets``: 46 facets. Measured largest ||T|| / T_max - 1 over
#: directions within 5 / 15 / 30 / 60 / 180 deg of d: 0.18 / 0.61 / 1.9 / 6.1 / 14.4 %.
DEFAULT_FACET_RINGS = ((0.0, 1, 0.0), (6.0, 6, 0.0), (15.0, 8, 0.5), (30.0, 8, 0.0),
                       (55.0, 8, 0.5), (90.0, 8, 0.0), (130.0, 6, 0.5), (180.0, 1, 0.0))


def normal_plane_basis(direction) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (p, q), each (..., 3), spanning the plane normal to ``direction`` [-]."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    axis = np.eye(3)[np.argmin(np.abs(d), axis=-1)]  # the axis least aligned with d
    p = np.cross(d, axis)
    p /= np.linalg.norm(p, axis=-1, keepdims=True)
    return p, np.cross(d, p)


def thrust_direction_facets(direction, rings=DEFAULT_FACET_RINGS) -> np.ndarray:
    """Unit normals n_j of a cone-free outer approximation of ||T|| <= T_max about ``direction``.

    Facet 0 is the reference direction d itself (the linearisation of ||T|| about T̄ = d
    T_max, as (C.91)); the others lie on rings tilted from d, dense near d and coarse away
    from it. Each half-space n_j · T <= T_max contains the ball, so the polytope
    {n_j · T <= T_max ∀j} is a bounded outer approximation; if the solution's thrust is
    parallel to d (a converged iterate with d = T̄ / ||T̄||) facet 0 is tight and ||T|| =
    d · T <= T_max exactly. Before convergence a thrust off d can exceed T_max by the
    amounts listed at ``DEFAULT_FACET_RINGS``.

    Args:
        direction: reference directions (..., 3), any nonzero length [-].
        rings: sequence of (tilt [deg], count, azimuth offset [fraction of 2π / count]).

    Returns:
        Facet normals (..., n_facets, 3) [-].
    """
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    p, q = normal_plane_basis(d)
    facets = []
    for tilt_deg, count, offset in rings:
        tilt = np.radians(tilt_deg)
        for j in range(count):
            phi = 2.0 * np.pi * (j + offset) / count
            side = np.cos(phi) * p + np.sin(phi) * q
            facets.append(np.cos(tilt) * d + np.sin(tilt) * side)
    return np.stack(facets, axis=-2)


# --- Terminal constraints on one state --------------------------------------------------
def radius_map(r_ref) -> AffineMap:
    """Linearised ||r|| (C.94): used for both sides of r_des - eps_r <= ||r|| <= r_des + eps_r,
    cone-free (the upper side as in ``radius_upper_bound``). Coef (..., 3) [-]."""
    return radius_lower_bound(r_ref)


def semi_major_axis_map(r_ref, v_ref, mu: float) -> AffineMap:
    """Linearised semi-major axis a(r, v), implements (C.97). Coef (..., 6) [-, s]."""
    return _expand(geo.semi_major_axis(r_ref, v_ref, mu),
                   geo.semi_major_axis_jacobian(r_ref, v_ref, mu), _stack(r_ref, v_ref))


def eccentricity_map(r_ref, v_ref, mu: float) -> AffineMap:
    """Linearised eccentricity e(r, v), implements (C.100). Coef (..., 6) [1/m, s/m].

    e = ||e_vec|| is convex in e_vec, so the map is a lower estimate of e away from the
    reference; ``eccentricity_vector_map`` avoids that (and the singularity at e = 0)."""
    return _expand(geo.eccentricity(r_ref, v_ref, mu),
                   geo.eccentricity_jacobian(r_ref, v_ref, mu), _stack(r_ref, v_ref))


def eccentricity_vector_map(r_ref, v_ref, mu: float) -> AffineMap:
    """Linearised eccentricity vector e_vec(r, v) (2.19), one map per component.

    Returns coef (..., 3, 6), offset (..., 3). Bounding its components, |e_vec,j| <= eps/√3,
    implies e <= eps at a converged solution and is smooth at e = 0, unlike (C.100)."""
    z = _stack(r_ref, v_ref)
    jac = geo.eccentricity_vector_jacobian(r_ref, v_ref, mu)
    offset = geo.eccentricity_vector(r_ref, v_ref, mu) - np.einsum("...ij,...j->...i", jac, z)
    return AffineMap(jac, offset)


def radial_speed_map(r_ref, v_ref) -> AffineMap:
    """Linearised radial speed v_R (C.103). Coef (..., 6) [1/s, -]."""
    return _expand(geo.radial_speed(r_ref, v_ref), geo.radial_speed_jacobian(r_ref, v_ref),
                   _stack(r_ref, v_ref))


def circularity_tangential_speed(r_ref, v_ref, mu: float) -> AffineMap:
    """Linearised v_T(r, v) - v_C(r), implements (C.109) as one map (bound |·| <= eps_vT).
    Coef (..., 6) [1/s, -]."""
    value = geo.tangential_speed(r_ref, v_ref) - geo.circular_speed(r_ref, mu)
    grad = (geo.tangential_speed_jacobian(r_ref, v_ref)
            - geo.circular_speed_jacobian(r_ref, v_ref, mu))
    return _expand(value, grad, _stack(r_ref, v_ref))


def normal_speed_in_plane(plane_normal, batch_shape=()) -> AffineMap:
    """Normal speed v · n̂ relative to a fixed plane of unit normal n̂, (C.104)-(C.106).

    v_N of (2.11) uses the state's own orbit normal and is identically zero, so (C.106) is
    read with a fixed reference-plane normal n̂ (e.g. the target plane); the map is then
    exactly linear. Coef (..., 6) [-] (zero on r)."""
    n = np.asarray(plane_normal, dtype=np.float64)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    coef = np.concatenate([np.zeros_like(n), n], axis=-1)
    coef = np.broadcast_to(coef, (*batch_shape, 6)) if batch_shape else coef
    return AffineMap(coef, np.zeros(coef.shape[:-1]))


def orbit_normal_alignment(r_ref, v_ref, h_des) -> AffineMap:
    """Linearised ĥ_des · ĥ(r, v), implements (C.112) (bound >= cos(eps_h)). Coef (..., 6)."""
    h_des = np.asarray(h_des, dtype=np.float64)
    h_des = h_des / np.linalg.norm(h_des, axis=-1, keepdims=True)
    value = np.einsum("...i,...i->...", h_des, geo.normal_unit(r_ref, v_ref))
    grad = np.einsum("...i,...ij->...j", h_des, geo.normal_unit_jacobian(r_ref, v_ref))
    return _expand(value, grad, _stack(r_ref, v_ref))


# --- Coupling constraint between satellites ---------------------------------------------
def angular_spacing(r_i_ref, r_j_ref) -> AffineMap:
    """Linearised cos of the angle between r_i and r_j, r̂_j · r̂_i, implements (C.115).

    The map acts on the stacked positions [r_i; r_j] (coef (..., 6) [1/m]); (C.115) sets it
    to cos(θ_des) + d with a slack d penalised by w_d |d| (C.116)."""
    r_i_ref = np.asarray(r_i_ref, dtype=np.float64)
    r_j_ref = np.asarray(r_j_ref, dtype=np.float64)
    ui, uj = geo.radial_unit(r_i_ref), geo.radial_unit(r_j_ref)
    zero_v = np.zeros_like(r_i_ref)
    d_ui = geo.radial_unit_jacobian(r_i_ref, zero_v)[..., :3]
    d_uj = geo.radial_unit_jacobian(r_j_ref, zero_v)[..., :3]
    grad = np.concatenate([np.einsum("...i,...ij->...j", uj, d_ui),
                           np.einsum("...i,...ij->...j", ui, d_uj)], axis=-1)
    value = np.einsum("...i,...i->...", ui, uj)
    return _expand(value, grad, np.concatenate([r_i_ref, r_j_ref], axis=-1))

"""Classical orbital elements from an inertial state and back (thesis (2.23)-(2.31)).

Vectorised over leading batch axes; SI units; ``mu`` passed explicitly.

Notation (SI units):
    r, v     position [m] and velocity [m/s] in the inertial frame, shape (..., 3)
    a, e     semi-major axis [m] and eccentricity [-]
    i        inclination [rad], in [0, pi]
    raan     right ascension (longitude) of the ascending node Omega [rad], in [0, 2 pi)
    argp     argument of periapsis omega [rad], in [0, 2 pi)
    nu       true anomaly [rad], in [0, 2 pi)
    u        argument of latitude omega + nu [rad], in [0, 2 pi)                 (2.30)
    l        true longitude Omega + omega + nu [rad], in [0, 2 pi)               (2.31)
    n^       unit vector towards the ascending node                              (2.25)

Special cases follow the thesis' conventions:
    equatorial (sin i < SIN_INCLINATION_EQUATORIAL_TOL): Omega = 0 and n^ = x^ (after
        (2.26)); omega is then measured from x^ about h^, which is (2.28) for both senses
        of motion;
    circular (e < ECCENTRICITY_CIRCULAR_TOL): omega = 0, the periapsis is put on n^
        (after (2.28)), so nu = u.

Every angle is evaluated as atan2(h^ . (a x b), a . b), the angle from a to b measured
counterclockwise about the orbit normal. This equals the thesis' arccos forms with their
sign tests ((2.26), (2.27), (2.29), (2.30)) but keeps full accuracy near 0 and pi, and
needs no normalised e or n_A. The true longitude (2.31) as printed takes the arccos branch
when v_x >= 0, which is the correct half-plane only for clockwise motion measured about +z;
here l is measured about h^ like (2.28): atan2(r_y, r_x) for prograde and atan2(-r_y, r_x)
for retrograde equatorial orbits, so that l = Omega + omega + nu always holds.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sc_envs.dynamics.orbit_geometry import (
    angular_momentum,
    eccentricity_vector,
    node_vector,
    semi_major_axis,
)

__all__ = [
    "ECCENTRICITY_CIRCULAR_TOL",
    "SIN_INCLINATION_EQUATORIAL_TOL",
    "OrbitalElements",
    "circular_elements_to_rv",
    "elements_to_rv",
    "rv_to_elements",
]

#: An orbit with e below this is treated as circular (omega := 0). Rounding in (2.19) for an
#: exactly circular state is ~1e-15, so this leaves a wide margin while any physically
#: meaningful eccentricity (1e-11 of a 7000 km orbit is 0.07 mm) is kept.
ECCENTRICITY_CIRCULAR_TOL = 1e-11
#: An orbit with sin(i) = ||h_xy|| / ||h|| below this is treated as equatorial (Omega := 0).
SIN_INCLINATION_EQUATORIAL_TOL = 1e-11

_TWO_PI = 2.0 * np.pi


class OrbitalElements(NamedTuple):
    """Orbital elements of a state, each an array of the batch shape (...).

    Attributes:
        a: semi-major axis [m] (negative for hyperbolic orbits).
        e: eccentricity [-].
        i: inclination [rad].
        raan: right ascension of the ascending node Omega [rad] (0 if equatorial).
        argp: argument of periapsis omega [rad] (0 if circular).
        nu: true anomaly [rad] (equal to u if circular).
        u: argument of latitude omega + nu [rad]; well defined for circular orbits.
        l: true longitude Omega + omega + nu [rad]; well defined for circular equatorial.
    """

    a: np.ndarray
    e: np.ndarray
    i: np.ndarray
    raan: np.ndarray
    argp: np.ndarray
    nu: np.ndarray
    u: np.ndarray
    l: np.ndarray


def _wrap_2pi(angle: np.ndarray) -> np.ndarray:
    """Map an angle [rad] into [0, 2 pi)."""
    wrapped = np.mod(angle, _TWO_PI)
    # mod of a tiny negative number rounds to exactly 2 pi.
    return np.where(wrapped >= _TWO_PI, 0.0, wrapped)


def _angle_about(axis: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle [rad] in [0, 2 pi) from a to b, counterclockwise about the unit vector axis."""
    sin_part = np.sum(axis * np.cross(a, b), axis=-1)
    return _wrap_2pi(np.arctan2(sin_part, np.sum(a * b, axis=-1)))


def rv_to_elements(r, v, mu: float) -> OrbitalElements:
    """Orbital elements of the inertial state (r, v); implements (2.17)-(2.31).

    Args:
        r: position, shape (..., 3) [m].
        v: velocity, shape (..., 3) [m/s].
        mu: gravitational parameter of the central body [m^3/s^2].

    Returns:
        :class:`OrbitalElements`, each field of shape (...). Special cases (circular,
        equatorial) follow the conventions in the module docstring. Undefined for
        rectilinear motion (h = 0) and parabolic orbits (a infinite).
    """
    r, v = np.broadcast_arrays(np.asarray(r, np.float64), np.asarray(v, np.float64))
    h = angular_momentum(r, v)
    h_norm = np.linalg.norm(h, axis=-1)
    h_hat = h / h_norm[..., None]
    h_xy = np.hypot(h[..., 0], h[..., 1])
    inc = np.arctan2(h_xy, h[..., 2])  # (2.23)

    x_hat = np.broadcast_to(np.array([1.0, 0.0, 0.0]), r.shape)
    equatorial = (h_xy / h_norm) < SIN_INCLINATION_EQUATORIAL_TOL
    node = np.where(equatorial[..., None], x_hat, node_vector(r, v))  # (2.24)
    raan = np.where(equatorial, 0.0, _wrap_2pi(np.arctan2(node[..., 1], node[..., 0])))  # (2.26)

    e_vec = eccentricity_vector(r, v, mu)  # (2.19)
    ecc = np.linalg.norm(e_vec, axis=-1)
    circular = ecc < ECCENTRICITY_CIRCULAR_TOL
    periapsis_dir = np.where(circular[..., None], node, e_vec)
    argp = np.where(circular, 0.0, _angle_about(h_hat, node, periapsis_dir))  # (2.27)-(2.28)
    arg_lat = _angle_about(h_hat, node, r)  # (2.30)
    nu = np.where(circular, arg_lat, _angle_about(h_hat, periapsis_dir, r))  # (2.29)
    true_lon = _wrap_2pi(raan + arg_lat)  # (2.31) for equatorial orbits, Omega + u in general
    return OrbitalElements(
        a=semi_major_axis(r, v, mu), e=ecc, i=inc, raan=raan, argp=argp, nu=nu,
        u=arg_lat, l=true_lon,
    )


def elements_to_rv(a, e, i, raan, argp, nu, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Inertial state from classical elements (inverse of :func:`rv_to_elements`).

    The perifocal state r = p/(1 + e cos nu) [cos nu, sin nu, 0],
    v = sqrt(mu/p) [-sin nu, e + cos nu, 0], p = a (1 - e^2), rotated by
    R3(Omega) R1(i) R3(omega). Written with u = omega + nu so that the node line
    n^ = [cos Omega, sin Omega, 0] and m^ = h^ x n^ carry the orientation.

    Args:
        a: semi-major axis [m] (negative with e > 1 for a hyperbola, then |nu| must stay
            inside the asymptotes; e = 1 is not supported).
        e: eccentricity [-].
        i: inclination [rad].
        raan: right ascension of the ascending node [rad] (0 for equatorial orbits).
        argp: argument of periapsis [rad] (0 for circular orbits).
        nu: true anomaly [rad] (the argument of latitude for circular orbits, the true
            longitude for circular equatorial ones).
        mu: gravitational parameter [m^3/s^2].

    Returns:
        (r, v), each of shape (..., 3) [m], [m/s], the broadcast of the element shapes.
    """
    a, e, i, raan, argp, nu = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (a, e, i, raan, argp, nu))
    )
    p = a * (1.0 - e * e)
    radius = p / (1.0 + e * np.cos(nu))
    arg_lat = argp + nu
    cos_o, sin_o, cos_i, sin_i = np.cos(raan), np.sin(raan), np.cos(i), np.sin(i)
    node_hat = np.stack([cos_o, sin_o, np.zeros_like(cos_o)], axis=-1)
    in_plane_hat = np.stack([-sin_o * cos_i, cos_o * cos_i, sin_i], axis=-1)  # h^ x n^
    cos_u, sin_u = np.cos(arg_lat)[..., None], np.sin(arg_lat)[..., None]
    r_hat = cos_u * node_hat + sin_u * in_plane_hat
    t_hat = -sin_u * node_hat + cos_u * in_plane_hat
    speed_scale = np.sqrt(mu / p)
    v_radial = (speed_scale * e * np.sin(nu))[..., None]
    v_tangential = (speed_scale * (1.0 + e * np.cos(nu)))[..., None]
    return radius[..., None] * r_hat, v_radial * r_hat + v_tangential * t_hat


def circular_elements_to_rv(a, i, raan, arg_latitude, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Inertial state on a circular orbit from (a, i, Omega, u).

    For equatorial orbits (i = 0 or pi) pass raan = 0 and the true longitude as
    ``arg_latitude`` (angle from x^ about h^), matching :func:`rv_to_elements`.

    Args:
        a: orbit radius [m].
        i: inclination [rad].
        raan: right ascension of the ascending node [rad].
        arg_latitude: argument of latitude u [rad], (2.30).
        mu: gravitational parameter [m^3/s^2].

    Returns:
        (r, v), each of shape (..., 3) [m], [m/s].
    """
    return elements_to_rv(a, 0.0, i, raan, 0.0, arg_latitude, mu)

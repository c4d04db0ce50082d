"""Low-thrust transfer bounds about the Earth: Edelbaum's delta-v between circular orbits,
the rocket-equation burn time at full thrust, and the delta-v of removing a small
eccentricity (thesis Sec. 2.1, 2.3, 4.2). Scalar functions of floats, SI units, and their
``*_batch`` twins on float64 arrays (row for row bit for bit: ``math.cos`` and ``math.exp``
elementwise).

Used by ``OrbitRaise-v0`` (its time bound t_lb and shaping potential) and by the orbit
planners (initial guesses, the transfer-time references).

Notation:
    v_k = sqrt(μ / r_k)   circular speed at radius r_k (2.14) [m/s]
    Δi                    inclination change [rad]
    g0 Isp                effective exhaust velocity [m/s]; T_max the thrust bound [N]
"""

from __future__ import annotations

import math

import numpy as np

from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2
from sc_envs.dynamics.elementwise import math_map
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["ECCENTRICITY_DV_FACTOR", "edelbaum_delta_v", "edelbaum_delta_v_batch",
           "rocket_burn_time_s", "rocket_burn_time_s_batch"]

_MU = MU_EARTH_M3_S2

#: Low-thrust delta-v per unit eccentricity removed from a near-circular orbit, in units of
#: v_c: steering along -grad_f(e) of Gauss' equation (f_R, f_T) ~ (e_T, -2 e_R) gives
#: |de/dt| = (f/v) sqrt(1 + 3 cos^2 nu); its orbit average is (4/pi) E(3/4) = 1.54196, so
#: dv = v e / 1.54196 = 0.64852 v e (E the complete elliptic integral, parameter m = 3/4).
ECCENTRICITY_DV_FACTOR = 0.6485233924101425


def edelbaum_delta_v(radius0_m: float, radius1_m: float, delta_i_rad: float) -> float:
    """Edelbaum's low-thrust delta-v between circular orbits [m/s].

    dv = sqrt(v0^2 + v1^2 - 2 v0 v1 cos(pi/2 * delta_i)) with v_k = sqrt(mu / r_k) (2.14);
    for delta_i = 0 this is |v0 - v1|, the slow tangential-spiral delta-v. A radius of +inf
    is the limit v_k = 0.

    Raises:
        ValueError: unless both radii are positive (not NaN) and delta_i is finite.
    """
    if not (radius0_m > 0.0 and radius1_m > 0.0 and math.isfinite(delta_i_rad)):
        raise ValueError(f"edelbaum_delta_v: radii must be positive and delta_i finite, got "
                         f"{radius0_m!r}, {radius1_m!r}, {delta_i_rad!r}")
    v0, v1 = math.sqrt(_MU / radius0_m), math.sqrt(_MU / radius1_m)
    return math.sqrt(max(v0 * v0 + v1 * v1 - 2.0 * v0 * v1 * math.cos(0.5 * math.pi * delta_i_rad),
                         0.0))


def rocket_burn_time_s(delta_v_m_s: float, mass_kg: float, vehicle: LowThrustSmallsat) -> float:
    """Full-thrust time to deliver delta_v from mass m [s].

    t = m g0 Isp (1 - exp(-dv / (g0 Isp))) / T_max: the rocket equation with the constant
    mass flow (2.35) of ||T|| = T_max.

    Raises:
        ValueError: unless delta_v >= 0 (inf allowed: the whole mass) and the mass is
            positive and finite.
    """
    if not (delta_v_m_s >= 0.0 and 0.0 < mass_kg < math.inf):
        raise ValueError(f"rocket_burn_time_s: need delta_v >= 0 and a positive finite mass, "
                         f"got {delta_v_m_s!r}, {mass_kg!r}")
    c = G0_M_S2 * vehicle.specific_impulse_s
    return mass_kg * c * (1.0 - math.exp(-delta_v_m_s / c)) / vehicle.thrust_max_N


def edelbaum_delta_v_batch(radius0_m, radius1_m, delta_i_rad) -> np.ndarray:
    """:func:`edelbaum_delta_v` of float64 arrays (broadcast), element for element bit for
    bit [m/s].

    Raises:
        ValueError: unless every radius is positive (not NaN) and every delta_i finite.
    """
    radius0_m, radius1_m, delta_i_rad = (np.asarray(a, dtype=np.float64)
                                         for a in (radius0_m, radius1_m, delta_i_rad))
    if not (np.all(radius0_m > 0.0) and np.all(radius1_m > 0.0)
            and np.all(np.isfinite(delta_i_rad))):
        raise ValueError("edelbaum_delta_v_batch: radii must be positive and delta_i finite")
    v0, v1 = np.sqrt(_MU / radius0_m), np.sqrt(_MU / radius1_m)
    cos_term = math_map(math.cos, 0.5 * math.pi * delta_i_rad)
    return np.sqrt(np.maximum(v0 * v0 + v1 * v1 - 2.0 * v0 * v1 * cos_term, 0.0))


def rocket_burn_time_s_batch(delta_v_m_s, mass_kg, vehicle: LowThrustSmallsat) -> np.ndarray:
    """:func:`rocket_burn_time_s` of float64 arrays (broadcast), element for element bit for
    bit [s].

    Raises:
        ValueError: unless every delta_v >= 0 and every mass is positive and finite.
    """
    delta_v_m_s, mass_kg = (np.asarray(a, dtype=np.float64) for a in (delta_v_m_s, mass_kg))
    if not (np.all(delta_v_m_s >= 0.0) and np.all((mass_kg > 0.0) & (mass_kg < math.inf))):
        raise ValueError("rocket_burn_time_s_batch: need delta_v >= 0 and positive finite "
                         "masses")
    c = G0_M_S2 * vehicle.specific_impulse_s
    return mass_kg * c * (1.0 - math_map(math.exp, -delta_v_m_s / c)) / vehicle.thrust_max_N

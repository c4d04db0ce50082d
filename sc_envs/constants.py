"""Physical constants, SI units, each with its source.

Thesis values (Sin 2021) are used where the dissertation states them, so that its numbers
can be reproduced; otherwise the standard published value is cited. Each value is pinned to
its source in tests/sc_envs/test_constants.py, with the published alternatives where they
differ.
"""

from __future__ import annotations

import math

# --- Universal --------------------------------------------------------------------------
#: Speed of light in vacuum [m/s] (exact, SI 2019).
SPEED_OF_LIGHT_M_S = 299_792_458.0
#: Standard gravity [m/s^2] (exact, CGPM 1901), the g0 of (2.35).
G0_M_S2 = 9.80665
#: Astronomical unit [m] (exact, IAU 2012 Resolution B2).
AU_M = 149_597_870_700.0
#: Total solar irradiance at 1 AU [W/m^2], G_SC of (C.139): the IAU 2015 Resolution B3 nominal
#: value (Kopp & Lean 2011, GRL 38, L01706, measured 1360.8 +/- 0.5).
SOLAR_CONSTANT_W_M2 = 1361.0

# --- Sun --------------------------------------------------------------------------------
#: Heliocentric gravitational constant [m^3/s^2]: JPL DE405 (Standish 1998, JPL IOM
#: 312.F-98-048); the IAU 2009 TDB-compatible value 1.32712440041e20 is 1.7e-10 higher.
MU_SUN_M3_S2 = 1.32712440018e20

# --- Earth (WGS84 GM, a and rotation; EGM96 J2) -------------------------------------------
#: Geocentric gravitational constant [m^3/s^2], atmosphere included (WGS84, NIMA TR8350.2,
#: 3rd ed. 2000, Table 3.1); EGM96's own GM is 3.986004415e14.
MU_EARTH_M3_S2 = 3.986004418e14
#: Equatorial radius [m] (WGS84 semi-major axis, TR8350.2 Table 3.1); r_E of (2.32) (the thesis
#: words it "mean radius"; J2 is referred to the equatorial radius).
R_EARTH_M = 6_378_137.0
#: Second zonal harmonic J2 = -sqrt(5) C20 of EGM96, C20 = -0.484165371736e-3 normalised
#: (Lemoine et al. 1998, NASA/TP-1998-206861). Paired here with WGS84's GM and a; with EGM96's
#: (3.986004415e14, 6 378 136.3 m) k_J2 = 1.5 J2 mu r_E^2 would be 2.2e-7 lower.
J2_EARTH = 1.08262668355e-3
#: Sidereal rotation rate [rad/s] (WGS84, TR8350.2 Table 3.1).
OMEGA_EARTH_RAD_S = 7.2921150e-5

# --- Mars (thesis Sec. 6.5) ---------------------------------------------------------------
#: Mars gravitational constant [m^3/s^2] (thesis Sec. 6.5); JPL DE430's Mars-system GM,
#: 4.2828375214e13 (Folkner et al. 2014, IPN PR 42-196), is 1.2e-7 higher.
MU_MARS_M3_S2 = 4.282837e13
#: Mars equatorial radius [m] (thesis Sec. 6.5); IAU WGCCRE 2009 (Archinal et al. 2011):
#: 3396.19 km.
R_MARS_M = 3_396.2e3
#: Areostationary radius [m] (thesis Sec. 6.5: r_d = 20 428.2 km); the synchronous radius of
#: Mars' IAU 2009 rotation (350.89198226 deg/day) with this mu is 20 427.68 km.
R_AREOSTATIONARY_M = 20_428.2e3
#: Areostationary angular rate [rad/s], sqrt(mu / r_d^3) (thesis: 7.088e-5 rad/s), 3.8e-5 below
#: Mars' sidereal rotation rate 7.088218e-5 rad/s.
OMEGA_AREOSTATIONARY_RAD_S = math.sqrt(MU_MARS_M3_S2 / R_AREOSTATIONARY_M**3)
#: Mean solar day on Mars, one sol [s] (Allison & McEwen 2000, PSS 48: 88 775.244 s).
SOL_S = 88_775.244

# --- Mars' moons (thesis Sec. 6.5: circular, equatorial, radius = periapsis radius) -------
#: Phobos gravitational constant [m^3/s^2] (thesis Sec. 6.5); Jacobson (2010, AJ 139, 668):
#: (7.104 +/- 0.006)e5, 0.8 % lower.
MU_PHOBOS_M3_S2 = 7.161e5
#: Phobos orbit radius [m] (thesis Sec. 6.5, periapsis distance 9 234.42 km = a (1 - e) of the
#: JPL mean elements a = 9 376 km, e = 0.0151).
R_PHOBOS_ORBIT_M = 9_234.42e3
#: Deimos gravitational constant [m^3/s^2] (thesis Sec. 6.5); Jacobson (2010): (0.98 +/- 0.02)e5,
#: 5.9 % lower.
MU_DEIMOS_M3_S2 = 1.041e5
#: Deimos orbit radius [m] (thesis Sec. 6.5, periapsis distance 23 455.50 km; a (1 - e) of the
#: JPL mean elements a = 23 458 km, e = 0.0002 is 23 453.3 km).
R_DEIMOS_ORBIT_M = 23_455.50e3

"""Physical constants, SI units, each with its source.

Thesis values (Sin 2021) are used where the dissertation states them, so that its numbers
can be reproduced; otherwise the standard published value is cited.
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
#: Total solar irradiance at 1 AU [W/m^2] (Kopp & Lean 2011, GRL 38, L01706), G_SC of (C.139).
SOLAR_CONSTANT_W_M2 = 1361.0

# --- Sun --------------------------------------------------------------------------------
#: Heliocentric gravitational constant [m^3/s^2] (IAU 2009 / DE430 TDB-compatible value).
MU_SUN_M3_S2 = 1.32712440018e20

# --- Earth (EGM96 / WGS84) --------------------------------------------------------------
#: Geocentric gravitational constant [m^3/s^2] (EGM96, WGS84 G1762).
MU_EARTH_M3_S2 = 3.986004418e14
#: Equatorial radius [m] (WGS84 semi-major axis); r_E of (2.32).
R_EARTH_M = 6_378_137.0
#: Second zonal harmonic, unnormalised (EGM96: C20 = -4.84165371736e-4 * sqrt(5)).
J2_EARTH = 1.08262668355e-3
#: Sidereal rotation rate [rad/s] (WGS84).
OMEGA_EARTH_RAD_S = 7.2921150e-5

# --- Mars (thesis Sec. 6.5) ---------------------------------------------------------------
#: Mars gravitational constant [m^3/s^2] (thesis Sec. 6.5).
MU_MARS_M3_S2 = 4.282837e13
#: Mars equatorial radius [m] (thesis Sec. 6.5).
R_MARS_M = 3_396.2e3
#: Areostationary radius [m] (thesis Sec. 6.5: r_d = 20 428.2 km).
R_AREOSTATIONARY_M = 20_428.2e3
#: Areostationary angular rate [rad/s], sqrt(mu / r_d^3) (thesis: 7.088e-5 rad/s).
OMEGA_AREOSTATIONARY_RAD_S = math.sqrt(MU_MARS_M3_S2 / R_AREOSTATIONARY_M**3)
#: Mean solar day on Mars, one sol [s] (Allison & McEwen 2000, PSS 48: 88 775.244 s).
SOL_S = 88_775.244

# --- Mars' moons (thesis Sec. 6.5: circular, equatorial, radius = periapsis radius) -------
#: Phobos gravitational constant [m^3/s^2] (thesis Sec. 6.5).
MU_PHOBOS_M3_S2 = 7.161e5
#: Phobos orbit radius [m] (thesis Sec. 6.5, periapsis distance 9 234.42 km).
R_PHOBOS_ORBIT_M = 9_234.42e3
#: Deimos gravitational constant [m^3/s^2] (thesis Sec. 6.5).
MU_DEIMOS_M3_S2 = 1.041e5
#: Deimos orbit radius [m] (thesis Sec. 6.5, periapsis distance 23 455.50 km).
R_DEIMOS_ORBIT_M = 23_455.50e3

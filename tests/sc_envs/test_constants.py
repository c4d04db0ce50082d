"""Every constant of ``sc_envs.constants`` pinned to its published source, and observables
that depend on them computed from independent published data.

Each expected value below is typed from its source (cited beside it), never read from
``sc_envs.constants``; the J2 node-drift observables are in
tests/sc_envs/dynamics/test_j2_observables.py. Where the code keeps the thesis' value and
the published one differs, both are here with the measured difference.
"""

from __future__ import annotations

import math

import pytest

from sc_envs import constants

DAY_S = 86_400.0

# --- Sources ---------------------------------------------------------------------------
#: Exact by definition: c (17th CGPM 1983, SI 2019), g0 (3rd CGPM 1901), au (IAU 2012 B2).
SPEED_OF_LIGHT_M_S = 299_792_458.0
STANDARD_GRAVITY_M_S2 = 9.80665
ASTRONOMICAL_UNIT_M = 149_597_870_700.0
#: IAU 2015 Resolution B3, nominal total solar irradiance; Kopp & Lean (2011, GRL 38,
#: L01706) measured 1360.8 +/- 0.5 W/m^2.
SOLAR_IRRADIANCE_IAU_2015_W_M2 = 1361.0
SOLAR_IRRADIANCE_KOPP_LEAN_W_M2 = 1360.8
#: GM of the Sun: JPL DE405 (Standish 1998, JPL IOM 312.F-98-048) 1.32712440018e20; IAU 2009
#: system, TDB-compatible (Luzum et al. 2011, CeMDA 110, 293): 1.32712440041e20 m^3/s^2.
GM_SUN_DE405_M3_S2 = 1.32712440018e20
GM_SUN_IAU_2009_TDB_M3_S2 = 1.32712440041e20
#: WGS84 (NIMA TR8350.2, 3rd ed. 2000, Table 3.1): a, GM (with atmosphere), ω.
WGS84_A_M = 6_378_137.0
WGS84_GM_M3_S2 = 3.986004418e14
WGS84_OMEGA_RAD_S = 7.292115e-5
#: EGM96 (Lemoine et al. 1998, NASA/TP-1998-206861): normalised C20 and GM; J2 = -sqrt(5) C20.
EGM96_C20_NORMALISED = -0.484165371736e-3
EGM96_GM_M3_S2 = 3.986004415e14
#: Mars: GM of the Mars system from JPL DE430 (Folkner et al. 2014, IPN PR 42-196),
#: 42 828.375214 km^3/s^2; equatorial radius 3396.19 km and rotation W = 176.630 +
#: 350.89198226 d [deg] (IAU WGCCRE 2009, Archinal et al. 2011, CeMDA 109, 101); sidereal
#: orbital period 686.980 d (NSSDC Mars fact sheet); sol 88 775.244 s (Allison & McEwen 2000,
#: PSS 48, 215).
GM_MARS_DE430_M3_S2 = 4.2828375214e13
MARS_EQUATORIAL_RADIUS_IAU_M = 3_396.19e3
MARS_ROTATION_DEG_PER_DAY = 350.89198226
MARS_SIDEREAL_YEAR_S = 686.980 * DAY_S
SOL_ALLISON_MCEWEN_S = 88_775.244
#: Phobos and Deimos GM (Jacobson 2010, AJ 139, 668): (7.104 +/- 0.006) and (0.98 +/- 0.02)
#: x 1e-4 km^3/s^2; mean elements a [km], e (JPL SSD planetary satellite mean elements).
GM_PHOBOS_JACOBSON_M3_S2 = 7.104e5
GM_DEIMOS_JACOBSON_M3_S2 = 0.98e5
PHOBOS_A_M, PHOBOS_E = 9_376.0e3, 0.0151
DEIMOS_A_M, DEIMOS_E = 23_458.0e3, 0.0002
#: Thesis Sec. 6.5 as printed: μ (Mars, Phobos, Deimos) [m^3/s^2], Mars' equatorial radius,
#: r_d, the moons' periapsis radii [km], and the mean initial rate ω_i(0) [rad/s].
THESIS_SEC_6_5 = {"mu_mars": 4.282837e13, "mu_phobos": 7.161e5, "mu_deimos": 1.041e5,
                  "r_mars_km": 3396.2, "r_d_km": 20_428.2, "r_phobos_km": 9234.42,
                  "r_deimos_km": 23_455.50, "omega_0": 7.0879e-5}


@pytest.mark.parametrize(("name", "published"), [
    ("SPEED_OF_LIGHT_M_S", SPEED_OF_LIGHT_M_S),
    ("G0_M_S2", STANDARD_GRAVITY_M_S2),
    ("AU_M", ASTRONOMICAL_UNIT_M),
    ("SOLAR_CONSTANT_W_M2", SOLAR_IRRADIANCE_IAU_2015_W_M2),
    ("MU_SUN_M3_S2", GM_SUN_DE405_M3_S2),
    ("MU_EARTH_M3_S2", WGS84_GM_M3_S2),
    ("R_EARTH_M", WGS84_A_M),
    ("OMEGA_EARTH_RAD_S", WGS84_OMEGA_RAD_S),
    ("SOL_S", SOL_ALLISON_MCEWEN_S),
])
def test_constant_is_its_published_value(name, published):
    assert getattr(constants, name) == published


def test_j2_is_egm96_c20_unnormalised():
    """J2 = -sqrt(5) C20 of EGM96; the code pairs it with WGS84's GM and a (EGM96's own are
    3.986004415e14 and 6 378 136.3 m: k_J2 = 1.5 J2 μ r_E^2 moves by 2.2e-7)."""
    assert constants.J2_EARTH == pytest.approx(-math.sqrt(5.0) * EGM96_C20_NORMALISED,
                                               rel=1e-11)
    assert constants.MU_EARTH_M3_S2 == pytest.approx(EGM96_GM_M3_S2, rel=1e-9)


def test_sun_and_irradiance_agree_with_the_other_published_values():
    """DE405's GM of the Sun against IAU 2009's TDB-compatible value: -1.7e-10."""
    assert constants.MU_SUN_M3_S2 == pytest.approx(GM_SUN_IAU_2009_TDB_M3_S2, rel=5e-10)
    assert abs(constants.SOLAR_CONSTANT_W_M2 - SOLAR_IRRADIANCE_KOPP_LEAN_W_M2) <= 0.5


@pytest.mark.parametrize(("name", "key", "scale"), [
    ("MU_MARS_M3_S2", "mu_mars", 1.0),
    ("R_MARS_M", "r_mars_km", 1e3),
    ("R_AREOSTATIONARY_M", "r_d_km", 1e3),
    ("MU_PHOBOS_M3_S2", "mu_phobos", 1.0),
    ("R_PHOBOS_ORBIT_M", "r_phobos_km", 1e3),
    ("MU_DEIMOS_M3_S2", "mu_deimos", 1.0),
    ("R_DEIMOS_ORBIT_M", "r_deimos_km", 1e3),
])
def test_mars_constants_are_the_thesis_sec_6_5_values(name, key, scale):
    assert getattr(constants, name) == pytest.approx(THESIS_SEC_6_5[key] * scale, rel=1e-15)


def test_thesis_mars_values_agree_with_the_published_ones():
    """μ_Mars: thesis 4.282837e13 against DE430's 4.2828375e13, -1.2e-7; radius 3396.2 km
    against IAU 2009's 3396.19 km, +2.9e-6."""
    assert constants.MU_MARS_M3_S2 == pytest.approx(GM_MARS_DE430_M3_S2, rel=5e-7)
    assert constants.R_MARS_M == pytest.approx(MARS_EQUATORIAL_RADIUS_IAU_M, rel=1e-5)


def test_areostationary_rate_is_mars_rotation_rate():
    """ω_d = sqrt(μ/r_d^3) against Mars' sidereal rotation (IAU 2009): -3.8e-5 (the thesis' r_d
    is 0.52 km above the synchronous radius (μ/Ω^2)^(1/3) = 20 427.68 km); the thesis' mean
    initial rate 7.0879e-5 rad/s to 1e-5."""
    rotation = math.radians(MARS_ROTATION_DEG_PER_DAY) / DAY_S
    assert constants.OMEGA_AREOSTATIONARY_RAD_S == pytest.approx(rotation, rel=1e-4)
    synchronous_radius = (GM_MARS_DE430_M3_S2 / rotation**2) ** (1.0 / 3.0)
    assert constants.R_AREOSTATIONARY_M == pytest.approx(synchronous_radius, rel=1e-4)
    assert constants.OMEGA_AREOSTATIONARY_RAD_S == pytest.approx(THESIS_SEC_6_5["omega_0"],
                                                                 rel=1e-5)
    assert constants.OMEGA_AREOSTATIONARY_RAD_S == \
        math.sqrt(constants.MU_MARS_M3_S2 / constants.R_AREOSTATIONARY_M**3)


def test_sol_is_the_synodic_day_of_mars():
    """1/sol = 1/sidereal day - 1/sidereal year: 88 775.2434 s, 7e-9 from the cited sol."""
    sidereal_day = 360.0 / MARS_ROTATION_DEG_PER_DAY * DAY_S
    synodic = 1.0 / (1.0 / sidereal_day - 1.0 / MARS_SIDEREAL_YEAR_S)
    assert constants.SOL_S == pytest.approx(synodic, rel=1e-7)


def test_moons_against_published_masses_and_orbits():
    """The thesis' moon values differ from Jacobson (2010): μ_Phobos +0.80 %, μ_Deimos +6.2 %
    (the code keeps the thesis' to reproduce its Ch. 6); checked at 1 % and 7 % so a slipped
    digit fails. The orbit radii are the periapses a (1 - e): Phobos to 2.6e-7, Deimos +9.3e-5."""
    assert constants.MU_PHOBOS_M3_S2 == pytest.approx(GM_PHOBOS_JACOBSON_M3_S2, rel=0.01)
    assert constants.MU_DEIMOS_M3_S2 == pytest.approx(GM_DEIMOS_JACOBSON_M3_S2, rel=0.07)
    assert constants.R_PHOBOS_ORBIT_M == pytest.approx(PHOBOS_A_M * (1 - PHOBOS_E), rel=1e-6)
    assert constants.R_DEIMOS_ORBIT_M == pytest.approx(DEIMOS_A_M * (1 - DEIMOS_E), rel=2e-4)
    # both moons inside and outside the areostationary orbit, as Sec. 6.5 and Fig. 6.6 show
    assert constants.R_PHOBOS_ORBIT_M < constants.R_AREOSTATIONARY_M < \
        constants.R_DEIMOS_ORBIT_M

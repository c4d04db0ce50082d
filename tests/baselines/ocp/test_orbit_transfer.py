"""Orbit transfers in either direction (baselines.ocp.orbit.transfer, orbit_raise).

Analytic references: Edelbaum's coplanar circular-to-circular delta-v |v0 - v1| is
symmetric in the direction of the transfer, and so is its rocket-equation burn time from
the wet mass (t_lb); the least impulsive delta-v (Hohmann, or the bi-parabolic limit) is a
strict lower bound of any transfer time. A lowering is the mirror of a raise between the
same orbits: its minimum time equals the raise's to within the mass effect (the lowering
starts at m0 on the high orbit, the raise's time reversal would start there at m_f; 0.1 %
of the mass on 250 <-> 300 km) and the σ tolerance of the minimum-time search (0.1 %
each): 0.5 % is asserted. Fast: validation and the references. Slow (one solve each): the
300 -> 250 km lowering (the mirror of test_orbit_raise's 250 -> 300 km raise, two-body and
with J2 + drag), and an 800 -> 850 km raise outside the thesis' band with a widened band.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.ocp.orbit.orbit_raise import solve_orbit_raise
from baselines.ocp.orbit.transfer import (
    DEFAULT_BAND_KM,
    OrbitTransfer,
    edelbaum_time_s,
    impulsive_delta_v_bound,
    validate_band_km,
)
from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.envs.orbit_raise.core import OrbitRaiseParams
from sc_envs.spacecraft import LowThrustSmallsat

MU = MU_EARTH_M3_S2


# --- The task and its references ---------------------------------------------------------
def test_default_task_is_the_thesis_case_with_the_envs_band_and_time_bound():
    env = OrbitRaiseParams()
    task = OrbitTransfer()
    assert DEFAULT_BAND_KM == (env.altitude_min_m / 1e3, env.altitude_max_m / 1e3)
    assert task.band_km == (200.0, 700.0) and (task.h0_km, task.h1_km) == (250.0, 550.0)
    assert task.lower_bound_s == pytest.approx(env.time_lower_bound_s, rel=1e-12)
    assert task.lower_bound_s / 3600.0 == pytest.approx(47.0, abs=0.05)  # Sec. 4.2's t_lb


@pytest.mark.parametrize("h0,h1", [(250.0, 550.0), (600.0, 550.0), (800.0, 2000.0)])
def test_edelbaum_time_is_symmetric_and_above_the_impulsive_bound(h0, h1):
    vehicle = LowThrustSmallsat()
    up, down = OrbitTransfer(h0, h1, band_km=(100, 3000)), OrbitTransfer(h1, h0,
                                                                       band_km=(100, 3000))
    # Edelbaum's sqrt(v0² + v1² - 2 v0 v1) cancels ~8 digits for nearby orbits.
    assert up.lower_bound_s == pytest.approx(down.lower_bound_s, rel=1e-8)
    assert up.strict_lower_bound_s == pytest.approx(down.strict_lower_bound_s, rel=1e-12)
    assert up.strict_lower_bound_s <= up.lower_bound_s
    r0, r1 = up.initial_radius_m, up.target_radius_m
    dv = abs(math.sqrt(MU / r0) - math.sqrt(MU / r1))
    c = G0_M_S2 * vehicle.specific_impulse_s
    t_rocket = vehicle.wet_mass_kg * c * (1.0 - math.exp(-dv / c)) / vehicle.thrust_max_N
    assert edelbaum_time_s(r0, r1, vehicle.wet_mass_kg, vehicle) == pytest.approx(t_rocket,
                                                                                  rel=1e-8)


def test_impulsive_bound_is_hohmann_then_the_biparabolic_limit():
    v0 = math.sqrt(MU / 7e6)
    # Radius ratio 2: Hohmann dv = (sqrt(4/3) - 1 + sqrt(1/2) (1 - sqrt(2/3))) v0.
    hohmann = (math.sqrt(4.0 / 3.0) - 1.0 + math.sqrt(0.5) * (1.0 - math.sqrt(2.0 / 3.0))) * v0
    assert impulsive_delta_v_bound(7e6, 14e6) == pytest.approx(hohmann, rel=1e-12)
    assert impulsive_delta_v_bound(14e6, 7e6) == pytest.approx(hohmann, rel=1e-12)
    # Ratio 20 (> 15.58): the bi-parabolic (sqrt(2) - 1)(v0 + v1) is below Hohmann.
    v1 = math.sqrt(MU / 140e6)
    assert impulsive_delta_v_bound(7e6, 140e6) == pytest.approx((math.sqrt(2) - 1) * (v0 + v1),
                                                                rel=1e-12)


@pytest.mark.parametrize("band,match", [
    ((700.0, 200.0), "LOW < HIGH"), ((300.0, 300.0), "LOW < HIGH"),
    ((0.0, 700.0), "above the surface"), ((-50.0, 700.0), "above the surface"),
    ((math.nan, 700.0), "finite"), ((200.0, math.inf), "finite"),
    ((200.0,), "pair"), ("200,700", "pair"), (None, "pair")])
def test_bad_bands_are_refused_naming_the_field(band, match):
    with pytest.raises(ValueError, match=rf"band_km.*{match}"):
        OrbitTransfer(band_km=band)
    with pytest.raises(ValueError, match="band_km"):
        validate_band_km(band)


@pytest.mark.parametrize("kwargs,match", [
    ({"h1_km": 750.0}, r"h1_km must lie strictly inside band_km \(200, 700\)"),
    ({"h0_km": 150.0}, r"h0_km must lie strictly inside band_km"),
    ({"h0_km": 250.0, "h1_km": 550.0, "band_km": (260.0, 700.0)}, "h0_km"),
    ({"h0_km": 550.0, "h1_km": 550.0}, "h1_km equals h0_km"),
    ({"h0_km": 400.0, "h1_km": 401.0}, "h1_km is 1 km from h0_km.*0.10 revolutions"),
    ({"h0_km": 400.0, "h1_km": 420.0, "perturbed": True}, "fewer than the 3"),
    ({"h0_km": 150.0, "h1_km": 300.0, "band_km": (100.0, 700.0), "perturbed": True},
     "h0_km is too low to raise from with drag"),
    ({"h0_km": 250.0, "h1_km": 1500.0, "band_km": (200.0, 2000.0),
      "vehicle": LowThrustSmallsat(propellant_mass_kg=1.0)}, "more than the propellant"),
    ({"inc_deg": 190.0}, "inc_deg"), ({"h0_km": math.nan}, "h0_km must be a finite number")])
def test_bad_transfers_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        OrbitTransfer(**kwargs)


def test_a_band_outside_the_thesis_one_is_accepted_and_sets_the_radius_band():
    task = OrbitTransfer(800.0, 850.0, band_km=(750.0, 900.0))
    assert task.radius_band_m == (R_EARTH_M + 750e3, R_EARTH_M + 900e3)
    assert task.direction == "raise" and OrbitTransfer(850.0, 800.0,
                                                       band_km=(750, 900)).direction == "lowering"


# --- Solves ------------------------------------------------------------------------------
def _acceptance(result, h1_km: float, band_km=DEFAULT_BAND_KM) -> None:
    check = result.check
    assert result.converged, result.scp.message
    assert band_km[0] * 1e3 <= check.altitude_min_m and check.altitude_max_m <= band_km[1] * 1e3
    # measured 136 m (lowering), 147 m (widened band), 50 m (both perturbed) off the target
    assert abs(check.a_final_m - (R_EARTH_M + h1_km * 1e3)) <= 500.0
    assert check.e_final <= 2e-3
    assert check.thrust_excess <= 1e-3


@pytest.fixture(scope="module")
def mirror_pair():
    return solve_orbit_raise(300.0, 250.0, 28.5), solve_orbit_raise(250.0, 300.0, 28.5)


@pytest.mark.slow
def test_lowering_converges_to_the_mirror_raise_time_with_thrust_against_the_velocity(
        mirror_pair):
    lowering, raising = mirror_pair
    _acceptance(lowering, 250.0)
    assert lowering.direction == "lowering" and raising.direction == "raise"
    assert lowering.lower_bound_s == pytest.approx(raising.lower_bound_s, rel=1e-8)
    assert lowering.final_time_s >= lowering.strict_lower_bound_s
    assert 1.00 <= lowering.final_time_s / lowering.lower_bound_s <= 1.03
    # measured 1.4e-5 apart (converged SCP plans of mirror problems)
    assert lowering.final_time_s == pytest.approx(raising.final_time_s, rel=1e-4)
    # Minimum time: full thrust, against the velocity at every node (along it for the raise;
    # measured |T . v̂| >= 0.974 T_max, the rest is the circularisation's radial part).
    for result, sign in ((lowering, -1.0), (raising, 1.0)):
        u, x = result.scp.u, result.scp.x
        along = np.einsum("ki,ki->k", u, geo.velocity_unit(x[:, 3:6]))
        assert np.all(sign * along > 0.95 * result.problem.vehicle.thrust_max_N)
    assert lowering.propellant_kg == pytest.approx(
        0.1 * lowering.final_time_s / (G0_M_S2 * 3000.0), rel=1e-2)


@pytest.mark.slow
def test_perturbed_lowering_converges_and_drag_makes_it_faster_than_the_raise():
    lowering = solve_orbit_raise(300.0, 250.0, 28.5, perturbed=True)
    raising = solve_orbit_raise(250.0, 300.0, 28.5, perturbed=True)
    _acceptance(lowering, 250.0)
    _acceptance(raising, 300.0)
    # Drag removes energy: it works for the lowering and against the raise. The perturbed
    # search steps t_f by half-periods (~48 min), far below the measured gap (~1.7 h).
    assert lowering.final_time_s < raising.final_time_s - 3600.0


@pytest.mark.slow
def test_raise_outside_the_thesis_band_converges_with_a_widened_band():
    with pytest.raises(ValueError, match="h0_km"):
        solve_orbit_raise(800.0, 850.0)
    result = solve_orbit_raise(800.0, 850.0, 28.5, band_km=(750.0, 900.0))
    _acceptance(result, 850.0, (750.0, 900.0))
    assert 1.00 <= result.final_time_s / result.lower_bound_s <= 1.03

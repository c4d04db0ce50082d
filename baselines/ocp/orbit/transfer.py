"""The orbit-transfer task of ``solve orbit-raise`` (thesis Sec. 4.2, generalised), validated,
with its analytic time references.

``OrbitTransfer`` is a coplanar transfer between circular orbits at altitudes h0 and h1 in
either direction (a raise, h1 > h0, or a lowering, h1 < h0) inside an altitude band (4.16) /
(4.28). The thesis case is the default: 250 -> 550 km at 28.5 deg inside 200-700 km.

Analytic references, symmetric in the direction of the transfer:
    * Edelbaum's low-thrust delta-v between coplanar circular orbits, dv = |v_C(r0) -
      v_C(r1)| (the slow tangential spiral), and the rocket-equation burn time of that
      delta-v at full thrust from the initial mass m0, t_lb = m0 g0 Isp (1 - exp(-dv / (g0
      Isp))) / T_max (``edelbaum_time_s``). Both depend on the end radii only through |v0 -
      v1|, so a lowering and the raise between the same two orbits have the same t_lb (from
      the same m0): the mirror transfer's reference. t_lb is the thesis' yardstick, not a
      strict bound: an impulsive Hohmann transfer needs slightly less delta-v (2e-6 relative
      for 250 -> 550 km), and a minimum-time low-thrust spiral comes within a few percent of
      t_lb from above when it spans many revolutions.
    * A strict lower bound (``impulsive_time_bound_s``): no continuous-thrust transfer needs
      less delta-v than the best impulsive one, which for coplanar circular orbits is the
      Hohmann transfer or, beyond a radius ratio of 11.94, at best the bi-parabolic limit
      (sqrt(2) - 1)(v0 + v1); its rocket-equation time bounds t_f from below. Used to refuse
      a transfer the propellant cannot pay for.

Choices where the thesis is silent:
    * Equal altitudes are refused (ValueError), not answered with t_f = 0: a zero-length
      transfer has nothing to plan, and the minimum-time machinery (a fixed-t_f solve per
      candidate t_f) needs t_f > 0.
    * Short transfers are refused too: t_lb must span at least ``MIN_REVOLUTIONS`` orbits
      (``MIN_REVOLUTIONS_PERTURBED`` with J2 and drag) of the mean radius. Edelbaum's
      analysis and the tangential-spiral guess assume a quasi-circular spiral over many
      revolutions; a change made in a fraction of an orbit is limited by circularising
      (the radial speed a tangential burn leaves), not by the thrust, and is a different
      problem. Measured with the Sec. 4.2 vehicle (0.1 N, 100 kg; 1 rev ~ 10 km of altitude
      change at 400 km), h0 in {260, 400, 640} km, changes of ±10 to ±50 km: two-body, 1
      revolution did not converge, all 12 cases from 1.8 revolutions did; with J2 and
      drag, 4 of 6 cases at 1.8-2.2 revolutions, 1 of 6 at 2.7-3.3 and none of 6 at 4.6-5.5
      stopped at the iteration limit (the peak-thrust objective falls ~3e-5 per iteration
      against the trust region there). Between the refusal and ~4.5 revolutions a perturbed
      solve may end unconverged; it is then reported as such.
    * The band is any 0 < LOW < HIGH [km] (both above the surface) containing h0 and h1
      strictly; drag (the perturbed case) uses the Harris-Priester table, which is tabulated
      from 100 to 1000 km and continued exponentially outside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.low_thrust import edelbaum_delta_v, rocket_burn_time_s
from sc_envs.dynamics.orbital import drag_accel
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "DEFAULT_BAND_KM",
    "MIN_REVOLUTIONS",
    "MIN_REVOLUTIONS_PERTURBED",
    "OrbitTransfer",
    "edelbaum_time_s",
    "impulsive_delta_v_bound",
    "impulsive_time_bound_s",
    "validate_band_km",
]

#: The thesis' altitude band (Sec. 4.2) [km]; also the OrbitRaise-v0 env's default.
DEFAULT_BAND_KM = (200.0, 700.0)
#: Fewest revolutions of t_lb planned, two-body and with J2 + drag (module docstring).
MIN_REVOLUTIONS, MIN_REVOLUTIONS_PERTURBED = 2.0, 3.0
_MU = MU_EARTH_M3_S2


def validate_band_km(band_km, owner: str = "band_km") -> tuple[float, float]:
    """``band_km`` as a (LOW, HIGH) float pair with 0 < LOW < HIGH, both finite [km].

    Raises:
        ValueError: naming ``owner`` and the value otherwise.
    """
    try:
        low, high = (float(b) for b in band_km)
    except (TypeError, ValueError):
        raise ValueError(f"{owner} must be a pair LOW,HIGH of altitudes [km], "
                         f"got {band_km!r}") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ValueError(f"{owner} must be finite, got ({low:g}, {high:g})")
    if not low > 0.0:
        raise ValueError(f"{owner} must lie above the surface (LOW > 0 km), got "
                         f"({low:g}, {high:g})")
    if not low < high:
        raise ValueError(f"{owner} must satisfy LOW < HIGH, got ({low:g}, {high:g})")
    return low, high


def impulsive_delta_v_bound(radius0_m: float, radius1_m: float, mu: float = _MU) -> float:
    """Least impulsive delta-v between coplanar circular orbits [m/s]: Hohmann, or the
    bi-parabolic limit (sqrt(2) - 1)(v0 + v1) where that is lower (radius ratio > 11.94).
    Symmetric in the two radii."""
    r_a, r_b = sorted((float(radius0_m), float(radius1_m)))
    v_a, v_b = math.sqrt(mu / r_a), math.sqrt(mu / r_b)
    a_t = 0.5 * (r_a + r_b)
    hohmann = (math.sqrt(mu * (2.0 / r_a - 1.0 / a_t)) - v_a
               + v_b - math.sqrt(mu * (2.0 / r_b - 1.0 / a_t)))
    return min(hohmann, (math.sqrt(2.0) - 1.0) * (v_a + v_b))


def edelbaum_time_s(radius0_m: float, radius1_m: float, mass_kg: float,
                    vehicle: LowThrustSmallsat) -> float:
    """t_lb: rocket-equation time at full thrust from ``mass_kg`` of Edelbaum's coplanar
    delta-v |v0 - v1| [s] (the module docstring; same for a raise and its mirror)."""
    return rocket_burn_time_s(edelbaum_delta_v(radius0_m, radius1_m, 0.0), mass_kg, vehicle)


def impulsive_time_bound_s(radius0_m: float, radius1_m: float, mass_kg: float,
                           vehicle: LowThrustSmallsat) -> float:
    """Strict lower bound on the transfer time: rocket-equation time of
    ``impulsive_delta_v_bound`` at full thrust from ``mass_kg`` [s]."""
    return rocket_burn_time_s(impulsive_delta_v_bound(radius0_m, radius1_m), mass_kg, vehicle)


def _field_error(name: str, what: str, value) -> ValueError:
    return ValueError(f"OrbitTransfer.{name} {what}, got {value!r}")


@dataclass(frozen=True)
class OrbitTransfer:
    """A minimum-time coplanar circular-to-circular transfer, up or down (validated).

    Attributes:
        h0_km, h1_km: initial and target circular altitudes above R_EARTH_M [km]; h1 < h0
            is a lowering (thrust against the velocity).
        inc_deg: inclination of both orbits [deg] in [0, 180] (no plane change: (4.22) is
            not modelled, see ``orbit_raise``).
        band_km: altitude band (LOW, HIGH) of (4.16) / (4.28) [km], 0 < LOW < HIGH, with
            h0 and h1 strictly inside; default the thesis' (200, 700).
        perturbed: J2 and drag (4.24)-(4.33) if True, two-body (4.12)-(4.23) otherwise.
        vehicle: propulsion, mass and drag parameters (Sec. 4.2 by default).

    Raises:
        ValueError: naming the field and the value, for non-finite numbers, a bad band,
            altitudes outside it, equal altitudes, a perturbed raise from an orbit where
            drag exceeds the thrust, a transfer shorter than
            ``MIN_REVOLUTIONS`` (``MIN_REVOLUTIONS_PERTURBED``) at full thrust, or one whose
            least impulsive delta-v exceeds the propellant's.
    """

    h0_km: float = 250.0
    h1_km: float = 550.0
    inc_deg: float = 28.5
    band_km: tuple[float, float] = DEFAULT_BAND_KM
    perturbed: bool = False
    vehicle: LowThrustSmallsat = field(default_factory=LowThrustSmallsat)

    def __post_init__(self) -> None:
        for name in ("h0_km", "h1_km", "inc_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise _field_error(name, "must be a finite number", value)
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "band_km", validate_band_km(self.band_km,
                                                             "OrbitTransfer.band_km"))
        if not isinstance(self.vehicle, LowThrustSmallsat):
            raise _field_error("vehicle", "must be a LowThrustSmallsat", self.vehicle)
        low, high = self.band_km
        for name in ("h0_km", "h1_km"):
            if not low < getattr(self, name) < high:
                raise _field_error(name, f"must lie strictly inside band_km ({low:g}, "
                                   f"{high:g}) [km] (widen band_km)",
                                   getattr(self, name))
        if self.h1_km == self.h0_km:
            raise _field_error("h1_km", f"equals h0_km ({self.h0_km:g} km): the transfer is "
                               "empty (minimum time 0) and there is nothing to plan",
                               self.h1_km)
        if not 0.0 <= self.inc_deg <= 180.0:
            raise _field_error("inc_deg", "must lie in [0, 180]", self.inc_deg)
        c = G0_M_S2 * self.vehicle.specific_impulse_s
        dv_max = c * math.log(self.vehicle.wet_mass_kg / self.dry_mass_kg)
        dv_min = impulsive_delta_v_bound(self.initial_radius_m, self.target_radius_m)
        if dv_min >= dv_max:
            raise _field_error("h1_km", f"needs at least {dv_min:.1f} m/s of delta-v "
                               f"(Hohmann), more than the propellant's {dv_max:.1f} m/s",
                               self.h1_km)
        if self.perturbed and self.h1_km > self.h0_km:
            drag, thrust = self.drag_accel_initial_m_s2, self.thrust_accel_initial_m_s2
            if drag >= thrust:
                raise _field_error("h0_km", f"is too low to raise from with drag: drag "
                                   f"{drag:.3g} m/s^2 exceeds the thrust acceleration "
                                   f"{thrust:.3g} m/s^2 on the initial orbit", self.h0_km)
        least = MIN_REVOLUTIONS_PERTURBED if self.perturbed else MIN_REVOLUTIONS
        if self.revolutions < least:
            model = "with J2 and drag" if self.perturbed else "two-body"
            raise _field_error("h1_km", f"is {abs(self.h1_km - self.h0_km):g} km from h0_km: "
                               f"t_lb = {self.lower_bound_s:.0f} s at full thrust is "
                               f"{self.revolutions:.2f} revolutions, fewer than the "
                               f"{least:g} the low-thrust spiral planner needs ({model})",
                               self.h1_km)

    @property
    def initial_radius_m(self) -> float:
        return R_EARTH_M + self.h0_km * 1e3

    @property
    def target_radius_m(self) -> float:
        """r_des of (4.19) and a_des of (4.31) [m]."""
        return R_EARTH_M + self.h1_km * 1e3

    @property
    def radius_band_m(self) -> tuple[float, float]:
        """(r_min, r_max) of (4.16) [m]."""
        return R_EARTH_M + self.band_km[0] * 1e3, R_EARTH_M + self.band_km[1] * 1e3

    @property
    def dry_mass_kg(self) -> float:
        """m_min of (4.18) [kg]."""
        return self.vehicle.wet_mass_kg - self.vehicle.propellant_mass_kg

    @property
    def direction(self) -> str:
        """"raise" or "lowering"."""
        return "raise" if self.h1_km > self.h0_km else "lowering"

    @property
    def drag_accel_initial_m_s2(self) -> float:
        """|drag (2.33)| on the initial circular orbit at the wet mass [m/s^2]."""
        v = math.sqrt(_MU / self.initial_radius_m)
        accel = drag_accel(np.array([self.initial_radius_m, 0.0, 0.0]), np.array([0.0, v, 0.0]),
                           self.vehicle.wet_mass_kg, self.vehicle.drag_coefficient,
                           self.vehicle.drag_area_m2)
        return float(np.linalg.norm(accel))

    @property
    def thrust_accel_initial_m_s2(self) -> float:
        """T_max / m0 [m/s^2]."""
        return self.vehicle.thrust_max_N / self.vehicle.wet_mass_kg

    @property
    def revolutions(self) -> float:
        """t_lb over the period of the mean radius (r0 + r1) / 2 [-]."""
        r_mean = 0.5 * (self.initial_radius_m + self.target_radius_m)
        return self.lower_bound_s / (2.0 * math.pi * math.sqrt(r_mean**3 / _MU))

    @property
    def lower_bound_s(self) -> float:
        """t_lb of the thesis (``edelbaum_time_s`` from the wet mass) [s]."""
        return edelbaum_time_s(self.initial_radius_m, self.target_radius_m,
                               self.vehicle.wet_mass_kg, self.vehicle)

    @property
    def strict_lower_bound_s(self) -> float:
        """``impulsive_time_bound_s`` from the wet mass [s]."""
        return impulsive_time_bound_s(self.initial_radius_m, self.target_radius_m,
                                      self.vehicle.wet_mass_kg, self.vehicle)

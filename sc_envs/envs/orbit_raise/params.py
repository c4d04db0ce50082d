"""Task parameters of the low-thrust orbit-raise environment (thesis Sec. 4.2, App. C.3):
the validated ``OrbitRaiseParams`` (SI units; the env's user-unit options are checked and
converted in ``orbit_raise.options``) and the shaping potential. The Edelbaum /
rocket-equation bounds are physics: ``sc_envs.dynamics.low_thrust``.

Validity limits of the model, beyond types and ranges (each refused with
``sc_envs.envs._options.InvalidParameter``, a ``ValueError`` naming the field):

- the RK4 sub-step h = control_step_s / substeps must follow the orbit: h n <= 0.075 rad at
  the band's lowest altitude (n the mean motion). RK4 on a Kepler orbit loses semi-major axis
  as θ⁴ per orbit (θ = h n): on a circular orbit at 200 km, 0.36 m per orbit at 0.05 rad,
  2.7 m at 0.075, 12 m at 0.1, 360 m at 0.2 and 41 km at 0.5, so past 0.075 rad the
  integration error alone nears the 1 km semi-major-axis tolerance within a transfer (and at
  0.4 rad, e.g. control_step_s 2384 with 6 sub-steps, the orbit falls through the atmosphere
  table and the step fails). The default 50 s gives 0.059 rad at 200 km;
- one sub-step may change the speed by at most 1 % of the circular speed there: h a_max <=
  0.01 v_c, a_max = T_max / m_dry + the drag acceleration (2.33) at the band's floor (the
  default: 0.06 m/s against 78 m/s);
- the time limit, time_limit_factor t_lb, must be at most 1e9 s (32 years), so a task needs
  enough thrust to end in a finite number of steps that fits every counter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import density_and_derivative
from sc_envs.dynamics.low_thrust import (
    ECCENTRICITY_DV_FACTOR,
    edelbaum_delta_v,
    edelbaum_delta_v_batch,
    rocket_burn_time_s,
    rocket_burn_time_s_batch,
)
from sc_envs.envs._options import InvalidParameter
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "MAX_ORBIT_ANGLE_PER_SUBSTEP_RAD",
    "MAX_SPEED_CHANGE_PER_SUBSTEP",
    "MAX_TIME_LIMIT_S",
    "OrbitRaiseParams",
    "potential_h",
    "potential_h_batch",
]

_MU = MU_EARTH_M3_S2
_S_PER_H = 3600.0
#: Model validity limits (module docstring).
MAX_ORBIT_ANGLE_PER_SUBSTEP_RAD = 0.075
MAX_SPEED_CHANGE_PER_SUBSTEP = 0.01
MAX_TIME_LIMIT_S = 1e9
_MAX_SUBSTEPS = 10_000
_MAX_FAILURE_PENALTY_H = 1e6
_MAX_TIME_LIMIT_FACTOR = 100.0
_OWNER = "OrbitRaiseParams"

@dataclass(frozen=True)
class OrbitRaiseParams:
    """Task and model parameters (SI units); validated on construction.

    Derived quantities (t_lb, time limit, ...) are cached properties: computed once.

    Attributes:
        vehicle: spacecraft (mass, propellant, T_max, Isp in [1, 1e5] s, C_D, S); Sec. 4.2
            by default.
        initial_altitude_m, target_altitude_m: circular-orbit altitudes above R_EARTH_M [m].
        initial_inclination_rad, target_inclination_rad: inclinations [rad], in [0, pi].
        altitude_min_m, altitude_max_m: allowed altitude band (4.28) [m], in [100, 1000] km
            (the atmosphere table starts at 100 km).
        j2, drag: include the J2 (2.32) and drag (2.33) accelerations.
        control_step_s: control step (thrust held in RTN) [s], in [1, 86400].
        substeps: RK4 sub-steps per control step [-], in [1, 10000], within the sub-step
            limits of the module docstring.
        semi_major_axis_tol_m, eccentricity_tol, inclination_tol_rad: success tolerances on
            the osculating |a - a_des| [m] (at most the band width), e [-] (below 1) and
            |i - i_des| [rad] (at most pi) ((C.96), (C.99)).
        time_limit_factor: truncation time / t_lb [-], in (0, 100].
        shaping_gamma: gamma of the shaping term gamma Phi(s') - Phi(s) [-], in (0, 1].
        failure_penalty_h: extra terminal cost on failure [h], in [0, 1e6]; ``None`` means
            :attr:`failure_cost_h`'s default, which ranks a failure below a truncation.
    """

    vehicle: LowThrustSmallsat = field(default_factory=LowThrustSmallsat)
    initial_altitude_m: float = 250e3
    target_altitude_m: float = 550e3
    initial_inclination_rad: float = math.radians(28.5)
    target_inclination_rad: float = math.radians(28.5)
    altitude_min_m: float = 200e3
    altitude_max_m: float = 700e3
    j2: bool = True
    drag: bool = True
    control_step_s: float = 300.0
    substeps: int = 6
    semi_major_axis_tol_m: float = 1e3
    eccentricity_tol: float = 1e-3
    inclination_tol_rad: float = math.radians(0.1)
    time_limit_factor: float = 1.5
    shaping_gamma: float = 1.0
    failure_penalty_h: float | None = None

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, what: str) -> None:
            if not ok:
                raise InvalidParameter(_OWNER, name, what, getattr(self, name))

        need(isinstance(self.vehicle, LowThrustSmallsat), "vehicle", "be a LowThrustSmallsat")
        need(1.0 <= self.vehicle.specific_impulse_s <= 1e5, "vehicle",
             "have a specific impulse in [1, 1e5] s")
        need(100e3 <= self.altitude_min_m < self.altitude_max_m <= 1000e3, "altitude_min_m",
             "lie in [100 km, altitude_max_m) with altitude_max_m <= 1000 km")
        for name in ("initial_altitude_m", "target_altitude_m"):
            need(self.altitude_min_m < getattr(self, name) < self.altitude_max_m, name,
                 "lie strictly inside (altitude_min_m, altitude_max_m)")
        for name in ("initial_inclination_rad", "target_inclination_rad"):
            need(0.0 <= getattr(self, name) <= math.pi, name, "lie in [0, pi]")
        for name in ("j2", "drag"):
            need(isinstance(getattr(self, name), bool), name, "be a bool")
        need(1.0 <= self.control_step_s <= 86400.0, "control_step_s", "lie in [1, 86400] s")
        need(isinstance(self.substeps, int) and not isinstance(self.substeps, bool)
             and 1 <= self.substeps <= _MAX_SUBSTEPS, "substeps",
             f"be an integer in [1, {_MAX_SUBSTEPS}]")
        band = self.altitude_max_m - self.altitude_min_m
        need(0.0 < self.semi_major_axis_tol_m <= band, "semi_major_axis_tol_m",
             f"lie in (0, {band:g}] m (the band width)")
        need(0.0 < self.eccentricity_tol < 1.0, "eccentricity_tol", "lie in (0, 1)")
        need(0.0 < self.inclination_tol_rad <= math.pi, "inclination_tol_rad", "lie in (0, pi]")
        need(0.0 < self.time_limit_factor <= _MAX_TIME_LIMIT_FACTOR, "time_limit_factor",
             f"lie in (0, {_MAX_TIME_LIMIT_FACTOR:g}]")
        need(0.0 < self.shaping_gamma <= 1.0, "shaping_gamma", "lie in (0, 1]")
        need(self.failure_penalty_h is None
             or 0.0 <= self.failure_penalty_h <= _MAX_FAILURE_PENALTY_H, "failure_penalty_h",
             f"be None or in [0, {_MAX_FAILURE_PENALTY_H:g}] h")
        self._check_substep()
        c = G0_M_S2 * self.vehicle.specific_impulse_s
        dv_max = c * math.log(self.vehicle.wet_mass_kg / self.dry_mass_kg)
        need(self.transfer_delta_v_m_s < dv_max, "target_inclination_rad",
             f"give an Edelbaum delta-v ({self.transfer_delta_v_m_s:.1f} m/s) below the "
             f"propellant's {dv_max:.1f} m/s")
        need(self.time_limit_factor * self.time_lower_bound_s <= MAX_TIME_LIMIT_S,
             "time_limit_factor", f"be small enough, for the vehicle's thrust, that the time "
             f"limit time_limit_factor * t_lb is at most {MAX_TIME_LIMIT_S:g} s "
             f"(t_lb = {self.time_lower_bound_s:.4g} s)")

    def _check_substep(self) -> None:
        """The RK4 sub-step limits of the module docstring, at the band's lowest altitude."""
        radius = R_EARTH_M + self.altitude_min_m
        mean_motion = math.sqrt(_MU / radius) / radius
        v_circular = math.sqrt(_MU / radius)
        h = self.control_step_s / self.substeps
        floor = f"the band floor (altitude_min_km = {self.altitude_min_m / 1e3:g})"
        if not h * mean_motion <= MAX_ORBIT_ANGLE_PER_SUBSTEP_RAD:
            raise InvalidParameter(
                _OWNER, "substeps", f"make the RK4 sub-step control_step_s / substeps follow "
                f"the orbit (at most {MAX_ORBIT_ANGLE_PER_SUBSTEP_RAD:g} rad of it at {floor}, "
                f"i.e. "
                f"{MAX_ORBIT_ANGLE_PER_SUBSTEP_RAD / mean_motion:.4g} s); {h:.4g} s covers "
                f"{h * mean_motion:.3g} rad", self.substeps)
        vehicle = self.vehicle
        drag = 0.0
        if self.drag:
            rho = float(density_and_derivative(self.altitude_min_m)[0])
            drag = (0.5 * rho * v_circular * v_circular * vehicle.drag_coefficient
                    * vehicle.drag_area_m2)
        accel = (vehicle.thrust_max_N + drag) / self.dry_mass_kg
        if not accel * h <= MAX_SPEED_CHANGE_PER_SUBSTEP * v_circular:
            raise InvalidParameter(
                _OWNER, "substeps", f"make the RK4 sub-step control_step_s / substeps short "
                f"enough that the vehicle's thrust and drag at {floor} change the speed by at most "
                f"{MAX_SPEED_CHANGE_PER_SUBSTEP:.0%} of the circular speed: {accel:.4g} m/s^2 "
                f"over {h:.4g} s gives {accel * h:.4g} m/s against "
                f"{MAX_SPEED_CHANGE_PER_SUBSTEP * v_circular:.4g} m/s", self.substeps)

    @cached_property
    def dry_mass_kg(self) -> float:
        return self.vehicle.wet_mass_kg - self.vehicle.propellant_mass_kg

    @cached_property
    def target_semi_major_axis_m(self) -> float:
        return R_EARTH_M + self.target_altitude_m

    @cached_property
    def transfer_delta_v_m_s(self) -> float:
        """Edelbaum delta-v of the task [m/s] (``low_thrust.edelbaum_delta_v``)."""
        return edelbaum_delta_v(R_EARTH_M + self.initial_altitude_m,
                                self.target_semi_major_axis_m,
                                self.target_inclination_rad - self.initial_inclination_rad)

    @cached_property
    def time_lower_bound_s(self) -> float:
        """t_lb = m0 g0 Isp (1 - exp(-dv/(g0 Isp))) / T_max [s] (default task: 47.0 h)."""
        return rocket_burn_time_s(self.transfer_delta_v_m_s, self.vehicle.wet_mass_kg,
                                  self.vehicle)

    @cached_property
    def goal_time_lower_bound_s(self) -> float:
        """t_lb to the near edge of the goal window [s] (default task: 46.86 h).

        Edelbaum from r0 to a_des -+ semi_major_axis_tol_m with the inclination change less
        inclination_tol_rad: a success at a control-step end within the tolerances cannot
        come earlier (for quasi-circular transfers, Edelbaum's assumption); t_lb itself,
        which targets a_des exactly, can be beaten by up to the time to cross the window.
        """
        r0, a_des = R_EARTH_M + self.initial_altitude_m, self.target_semi_major_axis_m
        gap = max(abs(a_des - r0) - self.semi_major_axis_tol_m, 0.0)
        delta_i = max(abs(self.target_inclination_rad - self.initial_inclination_rad)
                      - self.inclination_tol_rad, 0.0)
        dv = edelbaum_delta_v(r0, r0 + math.copysign(gap, a_des - r0), delta_i)
        return rocket_burn_time_s(dv, self.vehicle.wet_mass_kg, self.vehicle)

    @cached_property
    def max_steps(self) -> int:
        """Control steps until truncation, ceil(time_limit_factor t_lb / control_step_s),
        at least 1 (a task whose start meets the goal has t_lb = 0)."""
        return max(1, math.ceil(self.time_limit_factor * self.time_lower_bound_s
                                / self.control_step_s))

    @cached_property
    def time_limit_s(self) -> float:
        return self.max_steps * self.control_step_s

    @cached_property
    def failure_cost_h(self) -> float:
        """Extra terminal cost on failure [h] (``failure_penalty_h`` or its default).

        The default is -(lowest potential of an orbit that fits the band): a at either band
        edge, the largest e the band allows, the task's whole inclination change, full
        mass. A failure then scores below any truncation whose final orbit fits the band
        with at most the task's inclination error (failure: -t_limit - cost - Phi(s_0);
        truncation: -t_limit + Phi(s_T) - Phi(s_0)).
        """
        if self.failure_penalty_h is not None:
            return self.failure_penalty_h
        r_min, r_max = R_EARTH_M + self.altitude_min_m, R_EARTH_M + self.altitude_max_m
        e_max = (r_max - r_min) / (r_max + r_min)
        inclination = 2.0 * self.target_inclination_rad - self.initial_inclination_rad
        return -min(potential_h(r, e_max, inclination, self.vehicle.wet_mass_kg, self)
                    for r in (r_min, r_max))


def potential_h(a_m: float, e: float, inclination_rad: float, mass_kg: float,
                params: OrbitRaiseParams) -> float:
    """Shaping potential Phi = -(estimated time to go) [h], <= 0.

    Time to go = rocket burn time (``low_thrust.rocket_burn_time_s``) at the current mass for
    dv = Edelbaum(a -> a_des, i - i_des) + ECCENTRICITY_DV_FACTOR v_c(a_des) e. A heuristic:
    potential-based shaping leaves the optimal policy unchanged whatever Phi is.
    """
    a = max(a_m, R_EARTH_M)  # keeps v_c defined for any osculating state
    dv = edelbaum_delta_v(a, params.target_semi_major_axis_m,
                          inclination_rad - params.target_inclination_rad)
    dv += ECCENTRICITY_DV_FACTOR * math.sqrt(_MU / params.target_semi_major_axis_m) * e
    return -rocket_burn_time_s(dv, mass_kg, params.vehicle) / _S_PER_H


def potential_h_batch(a_m, e, inclination_rad, mass_kg, target_semi_major_axis_m,
                      target_inclination_rad, vehicle: LowThrustSmallsat):
    """:func:`potential_h` of (N,) arrays with each row's target (a_des [m], i_des [rad]),
    row for row bit for bit [h]."""
    a = np.maximum(a_m, R_EARTH_M)
    dv = edelbaum_delta_v_batch(a, target_semi_major_axis_m,
                                inclination_rad - target_inclination_rad)
    dv += ECCENTRICITY_DV_FACTOR * np.sqrt(_MU / target_semi_major_axis_m) * e
    return -rocket_burn_time_s_batch(dv, mass_kg, vehicle) / _S_PER_H

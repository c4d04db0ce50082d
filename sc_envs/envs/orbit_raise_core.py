"""Pure core of the low-thrust orbit-raise environment (thesis Sec. 4.2, App. C.3).

Functional style after Gymnasium's ``phys2d`` envs: a frozen parameter dataclass, a small
immutable state, and pure functions ``initial_state``, ``transition``, ``observation``,
``potential_h`` and ``step_reward``. The Gymnasium shell (``orbit_raise.py``) only validates
user input, keeps the current state and renders.

Dynamics: (2.36)-(2.38)/(C.119)-(C.121) with J2 (2.32) and drag (2.33) switchable, thrust
from the action held constant **in the RTN frame** of the current state over a control step
(re-evaluated continuously, so "tangential" stays tangential while the orbit turns by ~20 deg
in a 300 s step), mass flow (2.35). Integration is fixed-step RK4 with ``substeps`` per
control step. Single-state stepping through the batched numpy kernel ``leo_rhs`` costs
~100-300 us per call on our machine (array overhead dominates a 7-element state), so the
stepper below is a scalar pure-Python evaluation of the same model; ``tests`` check it
against ``leo_rhs`` (and ``rk4_step`` of it) to 1e-12 relative. ``leo_rhs_rtn`` is the batched
reference with the same thrust convention, for planners and reference propagation.

Propellant: with constant ||T|| over a step, dm/dt is constant, so the burn ends exactly at
t_burn = (m - m_dry) / |dm/dt|; a step that runs out of propellant is integrated as a burn
of t_burn followed by a coast (thrust zero), both with RK4, and m ends exactly at m_dry.

Notation:
    x        state [r (m), v (m/s), m (kg)] in ECI, a 7-tuple of floats (C.117)
    T_rtn    thrust in RTN [N] = T_max * action (action in the unit ball)
    a, e     osculating semi-major axis [m] and eccentricity [-] (2.17), (2.20)
    i, u     osculating inclination and argument of latitude [rad] (2.27), (2.30)
    e_R,e_T  eccentricity vector (2.19) components along r^ and t^ [-]
    v_c      circular speed sqrt(mu/r) [m/s] (2.14)
    t_lb     Edelbaum/rocket-equation lower bound on the transfer time [s]
    Phi      shaping potential [h] = -(estimated time to go)
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from sc_envs.constants import G0_M_S2, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_and_derivative
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbit_geometry import from_rtn
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "ECCENTRICITY_DV_FACTOR",
    "OBSERVATION_HIGH",
    "OBSERVATION_NAMES",
    "OrbitRaiseParams",
    "OrbitRaiseState",
    "OrbitSummary",
    "StepResult",
    "edelbaum_delta_v",
    "initial_state",
    "leo_rhs_rtn",
    "observation",
    "orbit_summary",
    "potential_h",
    "rocket_burn_time_s",
    "rtn_rk4_stepper",
    "step_reward",
    "transition",
]

_MU = MU_EARTH_M3_S2
_S_PER_H = 3600.0
#: Low-thrust delta-v per unit eccentricity removed from a near-circular orbit, in units of
#: v_c: steering along -grad_f(e) of Gauss' equation (f_R, f_T) ~ (e_T, -2 e_R) gives
#: |de/dt| = (f/v) sqrt(1 + 3 cos^2 nu); its orbit average is (4/pi) E(3/4) = 1.54196, so
#: dv = v e / 1.54196 = 0.64852 v e (E the complete elliptic integral, parameter m = 3/4).
ECCENTRICITY_DV_FACTOR = 0.6485233924101425

#: Observation components (see ``observation``) and their finite bounds (symmetric).
OBSERVATION_NAMES = (
    "a_error_per_500km", "e_radial_per_0.01", "e_tangential_per_0.01", "altitude_in_band",
    "v_radial_per_100m_s", "v_tangential_error_per_100m_s", "inclination_error_per_10deg",
    "cos_arg_latitude", "sin_arg_latitude", "propellant_fraction", "time_fraction",
)
OBSERVATION_HIGH = np.array([5, 10, 10, 2, 10, 10, 18, 1, 1, 1, 1], dtype=np.float32)
OBSERVATION_LOW = np.array([-5, -10, -10, -2, -10, -10, -18, -1, -1, 0, 0], dtype=np.float32)
_A_SCALE_M = 500e3
_E_SCALE = 0.01
_V_SCALE_M_S = 100.0
_I_SCALE_RAD = math.radians(10.0)


# --- Task parameters --------------------------------------------------------------------
def edelbaum_delta_v(radius0_m: float, radius1_m: float, delta_i_rad: float) -> float:
    """Edelbaum's low-thrust delta-v between circular orbits [m/s].

    dv = sqrt(v0^2 + v1^2 - 2 v0 v1 cos(pi/2 * delta_i)) with v_k = sqrt(mu / r_k) (2.14);
    for delta_i = 0 this is |v0 - v1|, the slow tangential-spiral delta-v.
    """
    v0, v1 = math.sqrt(_MU / radius0_m), math.sqrt(_MU / radius1_m)
    return math.sqrt(max(v0 * v0 + v1 * v1 - 2.0 * v0 * v1 * math.cos(0.5 * math.pi * delta_i_rad),
                         0.0))


def rocket_burn_time_s(delta_v_m_s: float, mass_kg: float, vehicle: LowThrustSmallsat) -> float:
    """Full-thrust time to deliver delta_v from mass m [s].

    t = m g0 Isp (1 - exp(-dv / (g0 Isp))) / T_max: the rocket equation with the constant
    mass flow (2.35) of ||T|| = T_max.
    """
    c = G0_M_S2 * vehicle.specific_impulse_s
    return mass_kg * c * (1.0 - math.exp(-delta_v_m_s / c)) / vehicle.thrust_max_N


@dataclass(frozen=True)
class OrbitRaiseParams:
    """Task and model parameters (SI units); validated on construction.

    Derived quantities (t_lb, time limit, ...) are cached properties: computed once.

    Attributes:
        vehicle: spacecraft (mass, propellant, T_max, Isp, C_D, S); Sec. 4.2 by default.
        initial_altitude_m, target_altitude_m: circular-orbit altitudes above R_EARTH_M [m].
        initial_inclination_rad, target_inclination_rad: inclinations [rad], in [0, pi].
        altitude_min_m, altitude_max_m: allowed altitude band (4.28) [m].
        j2, drag: include the J2 (2.32) and drag (2.33) accelerations.
        control_step_s: control step (thrust held in RTN) [s].
        substeps: RK4 sub-steps per control step [-].
        semi_major_axis_tol_m, eccentricity_tol, inclination_tol_rad: success tolerances on
            the osculating |a - a_des| [m], e [-] and |i - i_des| [rad] ((C.96), (C.99)).
        time_limit_factor: truncation time / t_lb [-].
        shaping_gamma: gamma of the shaping term gamma Phi(s') - Phi(s) [-].
        failure_penalty_h: extra terminal cost on failure [h]; ``None`` means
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
                value = getattr(self, name)
                raise ValueError(f"OrbitRaiseParams.{name} must {what}, got {value!r}")

        need(0.0 < self.altitude_min_m < self.altitude_max_m, "altitude_min_m",
             "be positive and below altitude_max_m")
        for name in ("initial_altitude_m", "target_altitude_m"):
            need(self.altitude_min_m < getattr(self, name) < self.altitude_max_m, name,
                 "lie strictly inside (altitude_min_m, altitude_max_m)")
        for name in ("initial_inclination_rad", "target_inclination_rad"):
            need(0.0 <= getattr(self, name) <= math.pi, name, "lie in [0, pi]")
        for name in ("control_step_s", "semi_major_axis_tol_m", "eccentricity_tol",
                     "inclination_tol_rad", "time_limit_factor"):
            need(math.isfinite(getattr(self, name)) and getattr(self, name) > 0, name,
                 "be positive and finite")
        need(isinstance(self.substeps, int) and self.substeps >= 1, "substeps",
             "be a positive integer")
        need(0.0 < self.shaping_gamma <= 1.0, "shaping_gamma", "lie in (0, 1]")
        need(self.failure_penalty_h is None or self.failure_penalty_h >= 0, "failure_penalty_h",
             "be None or non-negative")
        c = G0_M_S2 * self.vehicle.specific_impulse_s
        dv_max = c * math.log(self.vehicle.wet_mass_kg / self.dry_mass_kg)
        need(self.transfer_delta_v_m_s < dv_max, "target_inclination_rad",
             f"give an Edelbaum delta-v ({self.transfer_delta_v_m_s:.1f} m/s) below the "
             f"propellant's {dv_max:.1f} m/s")

    @cached_property
    def dry_mass_kg(self) -> float:
        return self.vehicle.wet_mass_kg - self.vehicle.propellant_mass_kg

    @cached_property
    def target_semi_major_axis_m(self) -> float:
        return R_EARTH_M + self.target_altitude_m

    @cached_property
    def transfer_delta_v_m_s(self) -> float:
        """Edelbaum delta-v of the task [m/s] (see :func:`edelbaum_delta_v`)."""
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
        """Control steps until truncation, ceil(time_limit_factor t_lb / control_step_s)."""
        return math.ceil(self.time_limit_factor * self.time_lower_bound_s / self.control_step_s)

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


class OrbitRaiseState(NamedTuple):
    """Env state: ECI state x = (r, v, m) as a 7-tuple of floats [m, m/s, kg], time [s]."""

    x: tuple[float, ...]
    time_s: float


class StepResult(NamedTuple):
    """Diagnostics of one control step: burn time [s], min/max altitude at sub-step ends [m]."""

    burn_time_s: float
    altitude_min_m: float
    altitude_max_m: float


# --- Dynamics ---------------------------------------------------------------------------
def leo_rhs_rtn(x, thrust_rtn_N, vehicle: LowThrustSmallsat, *, j2: bool = True,
                drag: bool = True) -> np.ndarray:
    """xdot of (C.119)-(C.121) with the thrust given in the RTN frame of x [N] (batched).

    T_ECI = [r^ t^ h^] T_RTN (2.12), then :func:`sc_envs.dynamics.orbital.leo_rhs`.
    Reference model of the env's stepper (same thrust convention).
    """
    x = np.asarray(x, dtype=np.float64)
    thrust_eci = from_rtn(thrust_rtn_N, x[..., 0:3], x[..., 3:6])
    return leo_rhs(x, thrust_eci, vehicle, j2=j2, drag=drag)


@lru_cache(maxsize=1)
def _density_layers() -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], int]:
    """Harris-Priester node heights [m], densities [kg/m^3] and layer scale heights [m].

    Read from the public ``density_and_derivative`` (at a node it returns the layer above:
    H_i = -rho_i / rho'_i), so the scalar lookup below reproduces it exactly.
    """
    rho, drho_dh = density_and_derivative(HARRIS_PRIESTER_ALTITUDE_M)
    return (tuple(map(float, HARRIS_PRIESTER_ALTITUDE_M)), tuple(map(float, rho)),
            tuple(float(-p / d) for p, d in zip(rho, drho_dh)), len(rho) - 2)


@lru_cache(maxsize=32)
def rtn_rk4_stepper(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True):
    """Scalar single-state model and RK4 stepper with thrust held in RTN.

    Returns ``(make_accel, step)``:
      ``make_accel(T_R, T_T, T_N)`` [N] gives ``accel(x, y, z, vx, vy, vz, m) -> (ax, ay,
      az)`` [m/s^2], the velocity part of (C.121), equal to :func:`leo_rhs_rtn` (the other
      parts are rdot = v and a constant mdot over a step);
      ``step(x7, T_R, T_T, T_N, mdot, h, n) -> (x7, r_min, r_max)``: n RK4 steps of h [s]
      with dm/dt = mdot [kg/s], plus the min/max radius at sub-step ends [m].
    """
    mu, r_e, sqrt, exp = _MU, R_EARTH_M, math.sqrt, math.exp
    k_j2 = 1.5 * J2_EARTH * _MU * R_EARTH_M**2 if j2 else 0.0
    half_cds = 0.5 * vehicle.drag_coefficient * vehicle.drag_area_m2 if drag else 0.0
    heights, rho_nodes, scale_heights, last_layer = _density_layers()

    def make_accel(t_r: float, t_t: float, t_n: float):
        def accel(x, y, z, vx, vy, vz, m):
            r2 = x * x + y * y + z * z
            rn = sqrt(r2)
            g_xy = g_z = -mu / (r2 * rn)
            if k_j2:  # (2.32): k/r^5 diag(5 z^2/r^2 - [1, 1, 3]) r
                kr = k_j2 / (r2 * r2 * rn)
                s = 5.0 * z * z / r2
                g_xy += kr * (s - 1.0)
                g_z += kr * (s - 3.0)
            rv = x * vx + y * vy + z * vz
            v2 = vx * vx + vy * vy + vz * vz
            inv_h = 1.0 / sqrt(r2 * v2 - rv * rv)
            inv_m = 1.0 / m
            # RTN -> ECI (2.12) without forming the frame: t^ = (r^2 v - (r.v) r)/(|h| |r|).
            c_r = (t_r - t_t * rv * inv_h) / rn * inv_m
            c_v = t_t * rn * inv_h * inv_m
            if half_cds:  # (2.33), the Harris-Priester layer lookup of the atmosphere module
                h = rn - r_e
                i = bisect_right(heights, h) - 1
                i = 0 if i < 0 else (last_layer if i > last_layer else i)
                rho = rho_nodes[i] * exp(-(h - heights[i]) / scale_heights[i])
                c_v -= half_cds * rho * inv_m * sqrt(v2)
            g_xy += c_r
            ax, ay, az = g_xy * x + c_v * vx, g_xy * y + c_v * vy, (g_z + c_r) * z + c_v * vz
            if t_n:
                c_n = t_n * inv_h * inv_m
                ax += c_n * (y * vz - z * vy)
                ay += c_n * (z * vx - x * vz)
                az += c_n * (x * vy - y * vx)
            return ax, ay, az

        return accel

    def step(state, t_r, t_t, t_n, mdot, h, n):
        accel = make_accel(t_r, t_t, t_n)
        x, y, z, vx, vy, vz, m = state
        hh, h6 = 0.5 * h, h / 6.0
        r_min = r_max = sqrt(x * x + y * y + z * z)
        for _ in range(n):
            a1x, a1y, a1z = accel(x, y, z, vx, vy, vz, m)
            m2 = m + hh * mdot
            v2x, v2y, v2z = vx + hh * a1x, vy + hh * a1y, vz + hh * a1z
            a2x, a2y, a2z = accel(x + hh * vx, y + hh * vy, z + hh * vz, v2x, v2y, v2z, m2)
            v3x, v3y, v3z = vx + hh * a2x, vy + hh * a2y, vz + hh * a2z
            a3x, a3y, a3z = accel(x + hh * v2x, y + hh * v2y, z + hh * v2z, v3x, v3y, v3z, m2)
            m4 = m + h * mdot
            v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
            a4x, a4y, a4z = accel(x + h * v3x, y + h * v3y, z + h * v3z, v4x, v4y, v4z, m4)
            x += h6 * (vx + 2.0 * (v2x + v3x) + v4x)
            y += h6 * (vy + 2.0 * (v2y + v3y) + v4y)
            z += h6 * (vz + 2.0 * (v2z + v3z) + v4z)
            vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
            vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
            vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
            m = m4  # RK4 is exact for the constant mass rate
            rn = sqrt(x * x + y * y + z * z)
            if rn < r_min:
                r_min = rn
            elif rn > r_max:
                r_max = rn
        return (x, y, z, vx, vy, vz, m), r_min, r_max

    return make_accel, step


def initial_state(params: OrbitRaiseParams, raan_rad: float, arg_latitude_rad: float
                  ) -> OrbitRaiseState:
    """Circular orbit at the initial altitude and inclination, full mass, t = 0."""
    r, v = circular_elements_to_rv(R_EARTH_M + params.initial_altitude_m,
                                   params.initial_inclination_rad, raan_rad, arg_latitude_rad,
                                   _MU)
    return OrbitRaiseState((*map(float, r), *map(float, v), params.vehicle.wet_mass_kg), 0.0)


def transition(state: OrbitRaiseState, thrust_rtn_N: tuple[float, float, float],
               params: OrbitRaiseParams) -> tuple[OrbitRaiseState, StepResult]:
    """Advance one control step with the RTN thrust held; thrust stops at m = m_dry.

    Args:
        state: current state.
        thrust_rtn_N: (T_R, T_T, T_N) [N], ||T|| <= T_max (the caller scales the action).
        params: task parameters.

    Returns:
        (next state, step diagnostics).
    """
    _, step = rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
    dt, n = params.control_step_s, params.substeps
    t_r, t_t, t_n = (float(c) for c in thrust_rtn_N)
    thrust = math.sqrt(t_r * t_r + t_t * t_t + t_n * t_n)
    mdot = -thrust / (G0_M_S2 * params.vehicle.specific_impulse_s)
    propellant = state.x[6] - params.dry_mass_kg
    if thrust == 0.0 or propellant >= -mdot * dt:  # coast, or a burn the tank can feed
        burn = dt if thrust > 0.0 else 0.0
        x, r_lo, r_hi = step(state.x, t_r, t_t, t_n, mdot, dt / n, n)
    else:  # burn to empty, then coast; sub-steps shared in proportion, >= 1 each
        burn = max(propellant / -mdot, 0.0)
        n_burn = min(max(round(n * burn / dt), 1), n) if burn > 0.0 else 0
        x, r_lo, r_hi = state.x, math.inf, -math.inf
        if n_burn:
            x, r_lo, r_hi = step(x, t_r, t_t, t_n, mdot, burn / n_burn, n_burn)
        x = (*x[:6], params.dry_mass_kg)
        n_coast = max(n - n_burn, 1)
        x, lo, hi = step(x, 0.0, 0.0, 0.0, 0.0, (dt - burn) / n_coast, n_coast)
        r_lo, r_hi = min(r_lo, lo), max(r_hi, hi)
    return (OrbitRaiseState(x, state.time_s + dt),
            StepResult(burn, r_lo - R_EARTH_M, r_hi - R_EARTH_M))


# --- Orbit summary, observation, reward ---------------------------------------------------
class OrbitSummary(NamedTuple):
    """Osculating quantities of a state (SI): a [m], e, e_R, e_T [-], v_R, v_T - v_c [m/s],
    i [rad], cos u, sin u [-], altitude h [m], radius ||r|| [m]."""

    a: float
    e: float
    e_radial: float
    e_tangential: float
    v_radial: float
    v_tangential_error: float
    inclination: float
    cos_u: float
    sin_u: float
    altitude: float
    radius: float


def orbit_summary(x: tuple[float, ...]) -> OrbitSummary:
    """Osculating elements of the ECI state x (2.9)-(2.20), (2.27), (2.30); scalar floats."""
    rx, ry, rz, vx, vy, vz = x[:6]
    r2 = rx * rx + ry * ry + rz * rz
    rn = math.sqrt(r2)
    v2 = vx * vx + vy * vy + vz * vz
    rv = rx * vx + ry * vy + rz * vz
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    a = 1.0 / (2.0 / rn - v2 / _MU)
    # e = ((v^2 - mu/r) r - (r.v) v) / mu (2.19); components along r^ and t^.
    e_radial = (hn * hn / rn - _MU) / _MU  # e.r^ = (v^2 r - (r.v)^2/r)/mu - 1 = h^2/(mu r) - 1
    e_tangential = -rv * hn / (_MU * rn)
    # Argument of latitude from the node vector n = [-h_y, h_x, 0] (x^ if equatorial).
    nx, ny = -hy, hx
    nn = math.hypot(nx, ny)
    if nn < 1e-11 * hn:
        nx, ny, nn = 1.0, 0.0, 1.0
    cos_u = (nx * rx + ny * ry) / (nn * rn)
    # h^ . (n x r) / (|n| |r|)
    sin_u = (hx * ny * rz - hy * nx * rz + hz * (nx * ry - ny * rx)) / (hn * nn * rn)
    return OrbitSummary(
        a=a, e=math.hypot(e_radial, e_tangential), e_radial=e_radial, e_tangential=e_tangential,
        v_radial=rv / rn, v_tangential_error=hn / rn - math.sqrt(_MU / rn),
        inclination=math.acos(max(-1.0, min(1.0, hz / hn))), cos_u=cos_u, sin_u=sin_u,
        altitude=rn - R_EARTH_M, radius=rn)


def potential_h(a_m: float, e: float, inclination_rad: float, mass_kg: float,
                params: OrbitRaiseParams) -> float:
    """Shaping potential Phi = -(estimated time to go) [h], <= 0.

    Time to go = rocket burn time (see :func:`rocket_burn_time_s`) at the current mass for
    dv = Edelbaum(a -> a_des, i - i_des) + ECCENTRICITY_DV_FACTOR v_c(a_des) e. A heuristic:
    potential-based shaping leaves the optimal policy unchanged whatever Phi is.
    """
    a = max(a_m, R_EARTH_M)  # keeps v_c defined for any osculating state
    dv = edelbaum_delta_v(a, params.target_semi_major_axis_m,
                          inclination_rad - params.target_inclination_rad)
    dv += ECCENTRICITY_DV_FACTOR * math.sqrt(_MU / params.target_semi_major_axis_m) * e
    return -rocket_burn_time_s(dv, mass_kg, params.vehicle) / _S_PER_H


def step_reward(potential_before_h: float, potential_after_h: float, *, success: bool,
                failure: bool, time_after_s: float, params: OrbitRaiseParams) -> float:
    """Reward of one control step [h] (see the env docstring, "Rewards").

    r = -dt_h + gamma Phi(s') - Phi(s), with Phi(s') := 0 at termination (success or failure:
    the absorbing state of Ng et al. 1999), and on failure the terminal cost
    -(t_limit - t') [h] - failure_cost_h (charged as if the whole time limit were used).
    """
    reward = -params.control_step_s / _S_PER_H - potential_before_h
    if success or failure:
        if failure:
            reward -= (params.time_limit_s - time_after_s) / _S_PER_H + params.failure_cost_h
        return reward
    return reward + params.shaping_gamma * potential_after_h


def observation(state: OrbitRaiseState, summary: OrbitSummary, params: OrbitRaiseParams
                ) -> np.ndarray:
    """Scaled observation, float32 (11,), clipped to [OBSERVATION_LOW, OBSERVATION_HIGH].

    See ``OBSERVATION_NAMES`` and the env docstring for the components and scales.
    """
    band = params.altitude_max_m - params.altitude_min_m
    obs = np.array([
        (summary.a - params.target_semi_major_axis_m) / _A_SCALE_M,
        summary.e_radial / _E_SCALE,
        summary.e_tangential / _E_SCALE,
        2.0 * (summary.altitude - params.altitude_min_m) / band - 1.0,
        summary.v_radial / _V_SCALE_M_S,
        summary.v_tangential_error / _V_SCALE_M_S,
        (summary.inclination - params.target_inclination_rad) / _I_SCALE_RAD,
        summary.cos_u,
        summary.sin_u,
        (state.x[6] - params.dry_mass_kg) / params.vehicle.propellant_mass_kg,
        state.time_s / params.time_limit_s,
    ], dtype=np.float32)  # a fresh array every call
    np.minimum(obs, OBSERVATION_HIGH, out=obs)  # two ufuncs: ~10x cheaper than np.clip here
    return np.maximum(obs, OBSERVATION_LOW, out=obs)

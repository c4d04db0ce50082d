"""Pure core of the low-thrust orbit-raise environment (thesis Sec. 4.2, App. C.3).

Functional style after Gymnasium's ``phys2d`` envs: a frozen parameter dataclass, a small
immutable state, and pure functions ``initial_state``, ``transition``, ``observation`` and
``step_reward``. They take validated values: the parameters (``OrbitRaiseParams``, with the
model's validity limits) and the shaping potential live in ``orbit_raise.params``, the
checks of the user-unit options in ``orbit_raise.options``, the Edelbaum / rocket-equation
bounds in ``sc_envs.dynamics.low_thrust``. The Gymnasium shell (``orbit_raise.env``) keeps
the current state; ``orbit_raise.render`` draws it.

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
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from sc_envs.constants import G0_M_S2, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_and_derivative
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbit_geometry import from_rtn
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.envs.orbit_raise.params import OrbitRaiseParams
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "OBSERVATION_HIGH",
    "OBSERVATION_LOW",
    "OBSERVATION_NAMES",
    "OrbitRaiseState",
    "OrbitSummary",
    "StepResult",
    "initial_state",
    "leo_rhs_rtn",
    "norm3",
    "observation",
    "orbit_summary",
    "rtn_rk4_stepper",
    "step_reward",
    "transition",
]

_MU = MU_EARTH_M3_S2
_S_PER_H = 3600.0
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


def norm3(x: float, y: float, z: float) -> float:
    """Euclidean norm of 3 finite floats without overflow or underflow of the squares.

    Where x² + y² + z² lies in [1e-290, 1e290] (every norm from 1e-145 to 1e145) this is
    ``math.sqrt(x*x + y*y + z*z)`` bit for bit (a term that underflowed there is below
    1e-16 of the sum); outside, the vector is first divided by its largest magnitude. The
    result overflows to inf only if the true norm exceeds the float range.
    """
    squared = x * x + y * y + z * z
    if 1e-290 <= squared <= 1e290:
        return math.sqrt(squared)
    scale = max(abs(x), abs(y), abs(z))
    if scale == 0.0:
        return 0.0
    x, y, z = x / scale, y / scale, z / scale
    return scale * math.sqrt(x * x + y * y + z * z)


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

    Raises:
        ValueError: if the thrust is not finite or exceeds T_max.
    """
    _, step = rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
    dt, n = params.control_step_s, params.substeps
    t_r, t_t, t_n = (float(c) for c in thrust_rtn_N)
    thrust = norm3(t_r, t_t, t_n)
    if not thrust <= params.vehicle.thrust_max_N * (1.0 + 1e-12):
        raise ValueError(f"transition: thrust_rtn_N must be finite with a norm of at most "
                         f"T_max = {params.vehicle.thrust_max_N:g} N, got {thrust_rtn_N!r}")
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
    inv_a = 2.0 / rn - v2 / _MU
    a = 1.0 / inv_a if inv_a else math.inf  # a parabolic state has no finite a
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

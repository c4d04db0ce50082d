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
env steps with the float-level evaluation of the same model,
``sc_envs.dynamics.leo_rtn.rtn_rk4_stepper`` (compiled by numba when installed, else plain
Python, same bits); ``tests`` check it against ``leo_rhs`` (and ``rk4_step`` of it) to 1e-12
relative. ``leo_rhs_rtn`` is the batched reference with the
same thrust convention, for planners and reference propagation.

The ``*_batch`` functions are the batched twins used by ``orbit_raise.vector``: the same
operations in the same order on (N,) float64 arrays (``math`` functions elementwise, the
RK4 step through ``leo_rtn.rtn_rk4_batch_stepper``, a loop over rows of the single-state
step, the rare burn-to-empty step through the scalar ``transition``), so row i equals the
scalar function of row i bit for bit.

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
from typing import NamedTuple

import numpy as np

from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.elementwise import math_map
from sc_envs.dynamics.leo_rtn import rtn_rk4_batch_stepper, rtn_rk4_stepper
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
    "norm3_batch",
    "observation",
    "observation_batch",
    "orbit_summary",
    "orbit_summary_batch",
    "step_reward",
    "step_reward_batch",
    "transition",
    "transition_batch",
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


def norm3_batch(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """:func:`norm3` of (N,) float64 arrays, row for row bit for bit."""
    with np.errstate(over="ignore"):  # rows out of the plain range are redone below
        squared = x * x + y * y + z * z
    norm = np.sqrt(squared)
    for i in np.flatnonzero(~((squared >= 1e-290) & (squared <= 1e290))):
        norm[i] = norm3(float(x[i]), float(y[i]), float(z[i]))
    return norm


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


def transition_batch(y: np.ndarray, mass_kg: np.ndarray, thrust_rtn_N: np.ndarray,
                     params: OrbitRaiseParams):
    """:func:`transition` of N states at once, row for row bit for bit.

    Args:
        y: (2, 3, N) [r; v] in ECI [m, m/s]; mass_kg: (N,) [kg].
        thrust_rtn_N: (3, N) thrust (T_R, T_T, T_N) [N], each row's norm at most T_max.
        params: task parameters (their dynamics part, shared by the rows).

    Returns:
        (y, mass_kg, burn_time_s, altitude_min_m, altitude_max_m) of the step, new arrays.
    """
    _, step = rtn_rk4_batch_stepper(params.vehicle, params.j2, params.drag)
    dt, n = params.control_step_s, params.substeps
    t_r, t_t, t_n = thrust_rtn_N
    thrust = norm3_batch(t_r, t_t, t_n)
    if not np.all(thrust <= params.vehicle.thrust_max_N * (1.0 + 1e-12)):
        raise ValueError(f"transition_batch: thrust_rtn_N must be finite with norms of at "
                         f"most T_max = {params.vehicle.thrust_max_N:g} N")
    mdot = -thrust / (G0_M_S2 * params.vehicle.specific_impulse_s)
    propellant = mass_kg - params.dry_mass_kg
    burn = np.where(thrust > 0.0, dt, 0.0)
    y_next, m_next, r_lo, r_hi = step(y, mass_kg, t_r, t_t, t_n, mdot, dt / n, n)
    low, high = r_lo - R_EARTH_M, r_hi - R_EARTH_M
    # A step that empties the tank (once per episode at most): the scalar burn-then-coast.
    for i in np.flatnonzero((thrust != 0.0) & ~(propellant >= -mdot * dt)):
        state = OrbitRaiseState((*y[:, :, i].ravel().tolist(), float(mass_kg[i])), 0.0)
        state, result = transition(state, thrust_rtn_N[:, i].tolist(), params)
        y_next[:, :, i] = np.reshape(state.x[:6], (2, 3))
        m_next[i] = state.x[6]
        burn[i], low[i], high[i] = result
    return y_next, m_next, burn, low, high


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


def _moments(rx, ry, rz, vx, vy, vz, sqrt):
    """||r||, v^2, r.v, h = r x v and ||h|| of a state, floats or arrays alike (one operation
    order for the scalar and the batched summary)."""
    rn = sqrt(rx * rx + ry * ry + rz * rz)
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
    return (rn, vx * vx + vy * vy + vz * vz, rx * vx + ry * vy + rz * vz, (hx, hy, hz),
            sqrt(hx * hx + hy * hy + hz * hz))


def orbit_summary(x: tuple[float, ...]) -> OrbitSummary:
    """Osculating elements of the ECI state x (2.9)-(2.20), (2.27), (2.30); scalar floats."""
    rx, ry, rz, vx, vy, vz = x[:6]
    rn, v2, rv, (hx, hy, hz), hn = _moments(rx, ry, rz, vx, vy, vz, math.sqrt)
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


def orbit_summary_batch(y: np.ndarray) -> OrbitSummary:
    """:func:`orbit_summary` of the (2, 3, N) states [r; v], as (N,) arrays, row for row bit
    for bit (``math.hypot`` and ``math.acos`` elementwise)."""
    (rx, ry, rz), (vx, vy, vz) = y
    rn, v2, rv, (hx, hy, hz), hn = _moments(rx, ry, rz, vx, vy, vz, np.sqrt)
    inv_a = 2.0 / rn - v2 / _MU
    with np.errstate(divide="ignore"):
        a = np.where(inv_a != 0.0, 1.0 / inv_a, math.inf)
    e_radial = (hn * hn / rn - _MU) / _MU
    e_tangential = -rv * hn / (_MU * rn)
    nx, ny = -hy, hx
    nn = math_map(math.hypot, nx, ny)
    equatorial = nn < 1e-11 * hn
    if equatorial.any():
        nx, ny, nn = (np.where(equatorial, c, w) for c, w in ((1.0, nx), (0.0, ny), (1.0, nn)))
    cos_u = (nx * rx + ny * ry) / (nn * rn)
    sin_u = (hx * ny * rz - hy * nx * rz + hz * (nx * ry - ny * rx)) / (hn * nn * rn)
    return OrbitSummary(
        a=a, e=math_map(math.hypot, e_radial, e_tangential), e_radial=e_radial,
        e_tangential=e_tangential, v_radial=rv / rn,
        v_tangential_error=hn / rn - np.sqrt(_MU / rn),
        inclination=math_map(math.acos, np.maximum(-1.0, np.minimum(1.0, hz / hn))),
        cos_u=cos_u, sin_u=sin_u, altitude=rn - R_EARTH_M, radius=rn)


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


def step_reward_batch(potential_before_h, potential_after_h, *, success, failure,
                      time_after_s, time_limit_s, failure_cost_h, params: OrbitRaiseParams
                      ) -> np.ndarray:
    """:func:`step_reward` of (N,) arrays, row for row bit for bit; the time limit [s] and
    the failure cost [h] per row (reset options may set each episode's task)."""
    reward = -params.control_step_s / _S_PER_H - potential_before_h
    penalty = (time_limit_s - time_after_s) / _S_PER_H + failure_cost_h
    return np.where(failure, reward - penalty,
                    np.where(success, reward, reward + params.shaping_gamma * potential_after_h))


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


def observation_batch(summary: OrbitSummary, mass_kg, time_s, target_semi_major_axis_m,
                      target_inclination_rad, time_limit_s, params: OrbitRaiseParams
                      ) -> np.ndarray:
    """:func:`observation` of (N,) arrays (the targets and time limit per row), float32
    (N, 11), row for row bit for bit."""
    band = params.altitude_max_m - params.altitude_min_m
    with np.errstate(over="ignore"):  # beyond float32: inf, then clipped, as np.array does
        obs = np.stack([
            (summary.a - target_semi_major_axis_m) / _A_SCALE_M,
            summary.e_radial / _E_SCALE,
            summary.e_tangential / _E_SCALE,
            2.0 * (summary.altitude - params.altitude_min_m) / band - 1.0,
            summary.v_radial / _V_SCALE_M_S,
            summary.v_tangential_error / _V_SCALE_M_S,
            (summary.inclination - target_inclination_rad) / _I_SCALE_RAD,
            summary.cos_u,
            summary.sin_u,
            (mass_kg - params.dry_mass_kg) / params.vehicle.propellant_mass_kg,
            time_s / time_limit_s,
        ], axis=1).astype(np.float32)
    np.minimum(obs, OBSERVATION_HIGH, out=obs)
    return np.maximum(obs, OBSERVATION_LOW, out=obs)

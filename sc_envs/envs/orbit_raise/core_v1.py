"""Pure core of ``sc_envs/OrbitRaise-v1``: v0's control step (``orbit_raise.core``) with a
terminal-burn monitor, and the v1 observation's extra component.

Monitor: within a control step the goal (|a - a_des| <= tol_a, e <= tol_e, |i - i_des| <=
tol_i, osculating, (C.96)/(C.99)) is tested at the end of every RK4 sub-step, and the step
stops at the first sub-step end where it holds: the thrust is cut there, and the step's
time, burn time and propellant are those of the sub-steps flown. This is how a low-thrust
mission ends its last burn (the on-board monitor of the target elements), and it removes
v0's misses between step ends: under J2 the osculating a of a near-circular LEO orbit swings
by ~±2 km twice per revolution and a full-thrust 300 s step moves it by up to ~2 km, as wide
as the goal window, so v0 (goal tested at step ends only) can cross the window with no step
end inside it. It does not rescue a crossing made while the eccentricity is above its
tolerance (results/bench/orbit-raise-v1/README.md: of 30 full-thrust episodes the same 5 fail
on v0 and v1); for that an agent must throttle down, which the extra observation helps it
see.

The sub-steps are v0's, flown one at a time through the same scalar stepper
(``step(x, T_R, T_T, T_N, mdot, h, 1)`` repeated n times equals ``step(..., h, n)`` bit for
bit, as the loop carries the state and the radius bounds unchanged between sub-steps): a
step whose sub-step ends all miss the goal is v0's step bit for bit (state, time, burn
time, altitude bounds). The burn-to-empty step is v0's split (n_burn burn sub-steps of
burn / n_burn, the mass set to m_dry, then the coast), monitored the same way.

Extra observation: (a - a_des) / Δa_step, the a error in units of the secular change of a
in one full-thrust tangential step at the current state, Δa_step = 2 sqrt(a³/μ) (T_max / m)
dt: the energy (2.16)-(2.17) gives da/dt = 2 a² (v · T/m) / μ (Gauss' equation for a),
= 2 sqrt(a³/μ) T/m for tangential thrust on a circular orbit. Clipped to
±``STEP_A_ERROR_BOUND``: near the goal it reads "steps of full thrust still to go" (~0.55
km per step at 550 km on the default task), which the v0 observation (a error / 500 km)
shows only in its third decimal.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.leo_rtn import rtn_rk4_stepper
from sc_envs.envs.orbit_raise.core import (
    OrbitRaiseState,
    OrbitSummary,
    norm3,
    orbit_summary,
)
from sc_envs.envs.orbit_raise.params import OrbitRaiseParams

__all__ = [
    "STEP_A_ERROR_BOUND",
    "MonitoredStep",
    "full_thrust_step_delta_a_m",
    "goal_met",
    "monitored_transition",
    "step_a_error",
]

_MU = MU_EARTH_M3_S2
#: Bound of the observation (a - a_des) / Δa_step [-] (values are clipped to it).
STEP_A_ERROR_BOUND = 20.0


class MonitoredStep(NamedTuple):
    """Diagnostics of one monitored control step: burn time [s], min/max altitude at the
    sub-step ends flown [m], sub-steps flown, whether the goal cut the step before its last
    sub-step, and the time flown [s] (the control step unless cut)."""

    burn_time_s: float
    altitude_min_m: float
    altitude_max_m: float
    substeps_flown: int
    goal_cut: bool
    elapsed_s: float


def goal_met(summary: OrbitSummary, params: OrbitRaiseParams) -> bool:
    """The success test of (C.96)/(C.99) on osculating elements, as v0's env applies it."""
    return (abs(summary.a - params.target_semi_major_axis_m) <= params.semi_major_axis_tol_m
            and summary.e <= params.eccentricity_tol
            and abs(summary.inclination - params.target_inclination_rad)
            <= params.inclination_tol_rad)


def _near_goal_a(x: tuple[float, ...], params: OrbitRaiseParams) -> bool:
    """A necessary condition of :func:`goal_met`, ~20x cheaper than ``orbit_summary``: a
    (2.17) within the tolerance of a_des, with a 1 mm margin over the rounding of
    ``orbit_summary``'s a (whose result decides)."""
    rx, ry, rz, vx, vy, vz = x[:6]
    inv_a = 2.0 / math.sqrt(rx * rx + ry * ry + rz * rz) - (vx * vx + vy * vy + vz * vz) / _MU
    return inv_a > 0.0 and (abs(1.0 / inv_a - params.target_semi_major_axis_m)
                            <= params.semi_major_axis_tol_m + 1e-3)


def _segments(state: OrbitRaiseState, thrust_rtn_N, params: OrbitRaiseParams):
    """v0's sub-step schedule of one control step: ((T_R, T_T, T_N, mdot, h, n, burning),
    ...), the step's burn time [s] and whether it empties the tank (then m is set to m_dry
    at the burn's end, before the coast, as v0 does)."""
    t_r, t_t, t_n = (float(c) for c in thrust_rtn_N)
    thrust = norm3(t_r, t_t, t_n)
    if not thrust <= params.vehicle.thrust_max_N * (1.0 + 1e-12):
        raise ValueError(f"monitored_transition: thrust_rtn_N must be finite with a norm of "
                         f"at most T_max = {params.vehicle.thrust_max_N:g} N, got "
                         f"{thrust_rtn_N!r}")
    dt, n = params.control_step_s, params.substeps
    mdot = -thrust / (G0_M_S2 * params.vehicle.specific_impulse_s)
    propellant = state.x[6] - params.dry_mass_kg
    if thrust == 0.0 or propellant >= -mdot * dt:  # coast, or a burn the tank can feed
        return ((t_r, t_t, t_n, mdot, dt / n, n, thrust > 0.0),), (dt if thrust > 0.0 else 0.0), \
            False
    burn = max(propellant / -mdot, 0.0)
    n_burn = min(max(round(n * burn / dt), 1), n) if burn > 0.0 else 0
    n_coast = max(n - n_burn, 1)
    burn_part = ((t_r, t_t, t_n, mdot, burn / n_burn, n_burn, True),) if n_burn else ()
    return (*burn_part, (0.0, 0.0, 0.0, 0.0, (dt - burn) / n_coast, n_coast, False)), burn, True


def monitored_transition(state: OrbitRaiseState, thrust_rtn_N: tuple[float, float, float],
                         params: OrbitRaiseParams) -> tuple[OrbitRaiseState, MonitoredStep]:
    """Advance one control step with the RTN thrust held, stopping at the first RK4
    sub-step end where :func:`goal_met` holds (the thrust cut there).

    Args:
        state: current state.
        thrust_rtn_N: (T_R, T_T, T_N) [N], ||T|| <= T_max (the caller scales the action).
        params: task parameters.

    Returns:
        (state at the cut or the step's end, diagnostics); without a cut (the goal missed
        at every sub-step end before the last) the state and the first three diagnostics
        equal ``orbit_raise.core.transition``'s bit for bit.

    Raises:
        ValueError: if the thrust is not finite or exceeds T_max.
    """
    _, step = rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
    segments, burn, empties = _segments(state, thrust_rtn_N, params)
    x, r_lo, r_hi = state.x, math.inf, -math.inf
    flown, elapsed, burned = 0, 0.0, 0.0
    total = sum(segment[5] for segment in segments)
    for t_r, t_t, t_n, mdot, h, n, burning in segments:
        if empties and not burning:  # v0 sets m = m_dry exactly before the coast
            x = (*x[:6], params.dry_mass_kg)
        for k in range(n):
            x, lo, hi = step(x, t_r, t_t, t_n, mdot, h, 1)
            r_lo, r_hi = min(r_lo, lo), max(r_hi, hi)
            flown += 1
            elapsed += h
            burned += h if burning else 0.0
            if empties and burning and k == n - 1:
                x = (*x[:6], params.dry_mass_kg)  # the burn's end, as v0 sets it
            # The step's last sub-step end is v0's step end: no cut, v0's time and burn.
            if flown < total and _near_goal_a(x, params) and goal_met(orbit_summary(x),
                                                                         params):
                return (OrbitRaiseState(x, state.time_s + elapsed),
                        MonitoredStep(min(burned, burn), r_lo - R_EARTH_M, r_hi - R_EARTH_M,
                                      flown, True, elapsed))
    dt = params.control_step_s
    return (OrbitRaiseState(x, state.time_s + dt),
            MonitoredStep(burn, r_lo - R_EARTH_M, r_hi - R_EARTH_M, flown, False, dt))


def full_thrust_step_delta_a_m(a_m: float, mass_kg: float, params: OrbitRaiseParams) -> float:
    """Δa_step = 2 sqrt(a³/μ) (T_max / m) dt [m]: the secular change of a in one control step
    of full tangential thrust on a circular orbit of semi-major axis a (from (2.17))."""
    a = max(a_m, R_EARTH_M)
    return (2.0 * math.sqrt(a * a * a / _MU) * params.vehicle.thrust_max_N / mass_kg
            * params.control_step_s)


def step_a_error(summary: OrbitSummary, mass_kg: float, params: OrbitRaiseParams) -> float:
    """(a - a_des) / Δa_step, clipped to ±``STEP_A_ERROR_BOUND`` [-]."""
    ratio = ((summary.a - params.target_semi_major_axis_m)
             / full_thrust_step_delta_a_m(summary.a, mass_kg, params))
    return max(-STEP_A_ERROR_BOUND, min(STEP_A_ERROR_BOUND, ratio))

"""Initial guesses of the orbit transfers: tangential spirals, up or down (thesis Sec. 4.2).

The thesis' guess is maximum thrust along the tangential direction t̂ (2.8) until the target
semi-major axis is reached. For a lowering (a_des < a0) the same guess is flown against t̂:
da/dt = 2 a² v T_t / (μ m) on a near-circular orbit (Gauss' equation for a), so -t̂ is the
locally fastest way down exactly as +t̂ is the fastest way up, and the spiral of a lowering
is the mirror of the raise's. Every function here takes the direction from the sign of
a_des - a0 (``transfer_direction``); nothing assumes a raise.

Notation:
    x = [r (3), v (3), m] ECI [m, m/s, kg]; T_RTN thrust in the RTN frame (2.12) [N]
    η   throttle: tangential thrust η T_max, η in [0, 1] up, in [-1, 0] down [-]
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from baselines.ocp.orbit.blocks import MU
from baselines.scp.engine import Guess
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.low_thrust import edelbaum_delta_v, rocket_burn_time_s
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["nodes_for", "rtn_profile_guess", "tangential_spiral_time_s",
           "throttled_spiral_guess", "transfer_direction"]

#: How far the guess spiral may leave the altitude band before it is given up [m] (the
#: osculating radius oscillates by a few km under J2).
_BAND_ESCAPE_M = 50e3


def transfer_direction(x0, target_radius_m: float) -> float:
    """+1.0 for a raise (a_des > a(x0)), -1.0 for a lowering [-]."""
    a0 = float(geo.semi_major_axis(np.asarray(x0[0:3], float), np.asarray(x0[3:6], float), MU))
    return 1.0 if target_radius_m >= a0 else -1.0


def rtn_profile_guess(x0, t_f: float, thrust_rtn_N: np.ndarray, vehicle: LowThrustSmallsat,
                      perturbed: bool, nodes: int) -> Guess:
    """Propagate x0 for t_f under a thrust given in the RTN frame (2.12) of the current state,
    linear in normalised time between the rows of ``thrust_rtn_N`` (n, 3) [N]; sample K nodes
    and return them with the ECI thrust at the nodes."""
    profile = np.asarray(thrust_rtn_N, dtype=np.float64)
    tau_rows = np.linspace(0.0, 1.0, len(profile))

    def thrust(t, x):
        rtn = np.array([np.interp(t / t_f, tau_rows, col) for col in profile.T])
        return geo.from_rtn(rtn, x[0:3], x[3:6])

    def rhs(t, x):
        return leo_rhs(x, thrust(t, x), vehicle, j2=perturbed, drag=perturbed)

    t = np.linspace(0.0, t_f, nodes)
    sol = solve_ivp(rhs, (0.0, t_f), np.asarray(x0, float), method="DOP853", rtol=1e-9,
                    atol=1e-6, t_eval=t)
    if not sol.success:
        raise RuntimeError(f"rtn_profile_guess: propagation failed: {sol.message}")
    x = sol.y.T
    return Guess(x, np.stack([thrust(tk, xk) for tk, xk in zip(t, x, strict=True)]), t_f)


def throttled_spiral_guess(x0, t_f: float, throttle: float, target_radius_m: float,
                           vehicle: LowThrustSmallsat, perturbed: bool, nodes: int,
                           secant_steps: int = 2) -> Guess:
    """Tangential thrust at a constant signed fraction η of T_max, propagated for t_f.

    η starts at ``throttle`` (its sign is the direction: > 0 raises, < 0 lowers) and is
    corrected by secant steps on a(t_f) = target_radius_m, kept on the side of its sign
    (drag makes the needed |η| grow faster than 1 / t_f on a raise and slower on a
    lowering)."""
    low, high = (0.0, 1.0) if throttle >= 0.0 else (-1.0, 0.0)

    def run(eta):
        profile = np.tile([0.0, vehicle.thrust_max_N * eta, 0.0], (2, 1))
        g = rtn_profile_guess(x0, t_f, profile, vehicle, perturbed, nodes)
        return g, geo.semi_major_axis(g.x[-1, 0:3], g.x[-1, 3:6], MU) - target_radius_m

    eta = float(np.clip(throttle, low, high))
    guess, miss = run(eta)
    eta_prev, miss_prev = 0.0, geo.semi_major_axis(x0[0:3], x0[3:6], MU) - target_radius_m
    for _ in range(secant_steps):
        if abs(miss) < 100.0 or miss == miss_prev:
            break
        eta_next = eta - miss * (eta - eta_prev) / (miss - miss_prev)
        eta_prev, miss_prev = eta, miss
        eta = float(np.clip(eta_next, low, high))
        guess, miss = run(eta)
    return guess


def tangential_spiral_time_s(x0, target_radius_m: float, vehicle: LowThrustSmallsat,
                             perturbed: bool,
                             radius_band_m: tuple[float, float] | None = None,
                             dry_mass_kg: float | None = None) -> float:
    """Time for maximum thrust along +t̂ (2.8) (a raise) or -t̂ (a lowering) from x0, with J2
    and drag when ``perturbed``, to reach a = target_radius_m [s]: the thesis' initial
    guess (Sec. 4.2), in either direction.

    Raises:
        RuntimeError: if a_des is not reached within three times the Edelbaum/rocket
            time plus one hour, or if the spiral leaves ``radius_band_m`` (r_min, r_max)
            [m] by more than ``_BAND_ESCAPE_M`` (e.g. drag stronger than the thrust: the
            orbit decays, and the integration would otherwise follow it into the ground),
            or if its mass falls below ``dry_mass_kg`` (the spiral needs more propellant
            than the vehicle carries, so the guess violates (4.18)).
    """
    t_max = vehicle.thrust_max_N
    sign = transfer_direction(x0, target_radius_m)

    def rhs(_t, x):
        thrust = sign * t_max * geo.tangential_unit(x[0:3], x[3:6])
        return leo_rhs(x, thrust, vehicle, j2=perturbed, drag=perturbed)

    def reached(_t, x):
        return geo.semi_major_axis(x[0:3], x[3:6], MU) - target_radius_m

    reached.terminal = True
    low, high = radius_band_m if radius_band_m is not None else (0.0, math.inf)

    def escaped(_t, x):
        radius = float(np.linalg.norm(x[0:3]))
        return min(radius - (low - _BAND_ESCAPE_M), (high + _BAND_ESCAPE_M) - radius)

    escaped.terminal = True

    def empty(_t, x):
        return float(x[6]) - (dry_mass_kg if dry_mass_kg is not None else -math.inf)

    empty.terminal = True
    dv = edelbaum_delta_v(np.linalg.norm(x0[0:3]), target_radius_m, 0.0)
    t_end = 3.0 * rocket_burn_time_s(dv, float(x0[6]), vehicle) + 3600.0
    sol = solve_ivp(rhs, (0.0, t_end), np.asarray(x0, float), method="DOP853", rtol=1e-9,
                    atol=1e-6, events=(reached, escaped, empty))
    way = "raise" if sign > 0 else "lowering"
    if sol.status == 1 and len(sol.t_events[2]):
        raise RuntimeError(f"tangential_spiral_time_s: the tangential-thrust spiral ({way}) "
                           f"used up the propellant after {sol.t_events[2][0] / 3600:.1f} h, "
                           f"before reaching the target semi-major axis (Edelbaum delta-v "
                           f"{dv:.0f} m/s)")
    if sol.status == 1 and len(sol.t_events[1]):
        raise RuntimeError(f"tangential_spiral_time_s: the tangential-thrust spiral ({way}) "
                           f"left the altitude band after {sol.t_events[1][0] / 3600:.2f} h, "
                           f"before reaching the target semi-major axis")
    if sol.status != 1:
        raise RuntimeError(f"tangential_spiral_time_s: the target semi-major axis was not "
                           f"reached in {t_end / 3600:.1f} h of tangential thrust ({way})")
    return float(sol.t_events[0][0])


def nodes_for(x0, target_radius_m: float, t_f: float, nodes_per_revolution: int,
              minimum: int = 3) -> int:
    """K = nodes_per_revolution x revolutions at the mean radius, + 1 (at least ``minimum``)."""
    r_mean = 0.5 * (np.linalg.norm(x0[0:3]) + target_radius_m)
    revolutions = t_f / (2.0 * math.pi * math.sqrt(r_mean**3 / MU))
    return max(math.ceil(revolutions * nodes_per_revolution) + 1, int(minimum))

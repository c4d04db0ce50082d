"""Minimum-time low-thrust orbit raise (or lowering) and circularisation, implements
(4.12)-(4.33), with PTR.

Unperturbed (4.12)-(4.23): two-body gravity and thrust; terminal radius (4.19), circular
tangential speed (4.20) and zero radial speed (4.21). Perturbed (4.24)-(4.33): J2 and drag
added; terminal semi-major axis (4.31) and eccentricity (4.32). Objective t_f. Thesis case
(Sec. 4.2): 250 km circular at 28.5 deg to 550 km, 100 kg wet, 20 kg propellant, 0.1 N,
3000 s, 200 km <= altitude <= 700 km. The task (``transfer.OrbitTransfer``) may go
either way, h1 > h0 or h1 < h0, inside any band 0 < LOW < HIGH.

Either direction: nothing in the problem assumes a raise. The band (4.16), the mass floor
(4.18) and the terminal conditions (4.19)-(4.21), (4.31)-(4.32) are two-sided
(|g - g_des| <= eps), the objective and the minimum-time iteration measure the thrust
magnitude only, and t_lb (Edelbaum's |v0 - v1| through the rocket equation from m0) is the
same for a transfer and its mirror. What carries the sign: the initial guess (tangential
thrust along +t̂ up, -t̂ down, ``guess``), its throttle (kept on the side of its
sign), and the reference direction of the thrust facets where the previous thrust is ~0
(± t̂). The mirror of a raise (same end orbits swapped) takes the raise's time to within
the mass effect: the lowering starts at m0 at the higher orbit, the raise's time reversal
would start at m_f there (0.2 % of the mass on the 250 <-> 300 km pair).

Minimum time, and why not a free-t_f subproblem: over ~30 revolutions every node's orbit
phase moves by n t_k δt_f / t_f when t_f changes, so the trust region (2.116) on ECI states
charges a t_f step for a rotation of the whole trajectory, and the linearised rotation is
poor beyond ~0.01 rad. Measured on the 250 -> 300 km case with free t_f: PTR crawled
(t_f +0.13 s per iteration) or paid virtual controls, and never met (2.141). Instead t_f is
held fixed in each PTR solve, whose objective is the peak thrust fraction σ = max_k ||T_k|| /
T_max (with ||T_k|| <= σ T_max); ``minimum_time_iteration`` then moves t_f (σ t_f is nearly
invariant for a transfer that needs a fixed impulse) until a solve has 1 - SIGMA_TOLERANCE
<= σ <= 1, and returns the smallest t_f found with σ <= 1: a minimum-time trajectory to
that tolerance. Each solve starts from a fresh guess, tangential thrust throttled so that
a(t_f) = a_des: it needs less thrust than the solution, so σ rises to it, a fast
constraint-driven move (from the previous solution σ had to fall, objective-driven against
the trust region, ~2e-4 per iteration). Perturbed: the J2 short-period terms make σ*(t_f)
depend on the final orbit phase (a solve 1046 s later needed σ = 1.010 where the first had
1.0056), so t_f moves by whole half-periods from the tangential-spiral time; the result is
within one half-period (~48 min) of a local minimum time.

Other choices where the thesis is silent (or where cvxpy at large K forces one):
    * Cone-free subproblem. ||T|| <= T_max (4.17) is replaced, per node, by |T_j| <= σ T_max
      on the ECI components plus the facets of ``constraints.thrust_direction_facets``
      (``THRUST_FACET_RINGS``) about the previous iterate's thrust direction (± t̂ by the
      transfer's direction where that thrust is ~0). Every facet's half-space contains the
      ball, so this is an outer approximation, exact at a converged iterate (T parallel to
      the reference direction); the residual is measured (``OpenLoopCheck.thrust_excess``)
      and the open-loop check propagates the thrust projected onto the ball. ||r|| <= r_max is
      linearised the same way (``radius_upper_bound``). Reason, measured here: with one
      second-order cone per node the cvxpy DPP compile took 5.6 s / 1.2 GB at K = 131 and
      29 s / 5.9 GB at K = 300 (cone-free: 0.35 s / 0.13 GB at K = 131, 0.9 s / 0.17 GB
      at the thesis case's K = 733).
    * A regularisation (THRUST_REGULARISATION / K) Σ ||T_k / T_max||² makes the fixed-t_f
      optimum unique (at σ < 1 the thrust is not needed at full magnitude everywhere).
    * (4.22) is dropped: v_N of (2.11) is identically zero, and the thesis case has no plane
      change; plane changes are refused (``solve_orbit_raise_from_problem``). (C.106) with
      a fixed plane normal is available in ``constraints``.
    * (4.32) with e_des = 0 is enforced on the linearised eccentricity-vector components
      (|e_j| <= eps_e / √3), smooth at e = 0, instead of the scalar (C.100).
    * Terminal equalities are the eps-intervals of (C.93)-(C.109) with eps_r = 50 m,
      eps_vR = eps_vT = 0.05 m/s, eps_a = 50 m, eps_e = 1e-3 (J2 alone makes the osculating
      e oscillate by a few 1e-4, so a tighter bound ties t_f to the final orbit phase).
    * Scaling: designer units (2.74)-(2.78) for r, v, m; time in s0 / 2π (one radian of the
      initial orbit); thrust in units of T_max (T_0 of (2.79) is 23 N here, which would
      make Ū ~ 4e-3 and the trust region blind to it).
    * Nodes: ``nodes_per_revolution`` (default 24) times the revolutions of the guess, at
      least ``MIN_NODES``. An FOH of an ECI thrust turning 15 deg per interval keeps 99.7 %
      of its mean magnitude, and RK4 with 10 steps an interval integrates 1.5 deg steps.
    * Initial guess: the thesis' maximum tangential thrust (against t̂ for a lowering),
      propagated (with J2 and drag in the perturbed case) until a = a_des; that time is
      the first fixed t_f.

Modules, all in ``baselines.ocp.orbit``: the task and its analytic references ``transfer``;
the subproblem ``orbit_raise_problem`` built from ``blocks`` (scaling, settings, thrust facets)
and ``constraints`` (the linearised maps); the guesses ``guess``; the t_f search ``min_time``;
the open-loop verification ``check``. This module solves; every public name of those is
importable from here.

Notation:
    x = [r (3), v (3), m] ECI [m, m/s, kg], u = T ECI [N] (C.117)-(C.118)
    r0, s0, v0, m0   designer units (2.74)-(2.78): initial radius, period, r0/s0, mass
    t_lb = m0 g0 Isp (1 - exp(-dv / (g0 Isp))) / T_max, dv = |v_c(r0) - v_c(r1)|
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from baselines.ocp.orbit.blocks import (
    MU,
    ORBIT_PTR_SETTINGS,
    SIGMA_WEIGHT,
    THRUST_FACET_RINGS,
    THRUST_REGULARISATION,
    designer_scaling,
    set_thrust_parameters,
    thrust_bound_constraints,
    thrust_facet_values,
)
from baselines.ocp.orbit.check import OpenLoopCheck, open_loop_check
from baselines.ocp.orbit.guess import (
    nodes_for,
    rtn_profile_guess,
    tangential_spiral_time_s,
    throttled_spiral_guess,
    transfer_direction,
)
from baselines.ocp.orbit.min_time import (
    MAX_TIME_UPDATES,
    SIGMA_TOLERANCE,
    MinimumTimeResult,
    minimum_time_iteration,
)
from baselines.ocp.orbit.orbit_raise_problem import TERMINAL_TOLERANCES, MinTimeOrbitRaiseProblem
from baselines.ocp.orbit.transfer import (
    DEFAULT_BAND_KM,
    OrbitTransfer,
    edelbaum_time_s,
    impulsive_time_bound_s,
    validate_band_km,
)
from baselines.scp.engine import PTRSettings, SCPResult, solve_ptr
from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "DEFAULT_BAND_KM",
    "MAX_TIME_UPDATES",
    "MIN_NODES",
    "MU",
    "ORBIT_PTR_SETTINGS",
    "SIGMA_TOLERANCE",
    "SIGMA_WEIGHT",
    "TERMINAL_TOLERANCES",
    "THRUST_FACET_RINGS",
    "THRUST_REGULARISATION",
    "MinTimeOrbitRaiseProblem",
    "OpenLoopCheck",
    "OrbitRaiseResult",
    "OrbitTransfer",
    "designer_scaling",
    "minimum_time_iteration",
    "nodes_for",
    "open_loop_check",
    "rtn_profile_guess",
    "set_thrust_parameters",
    "solve_orbit_raise",
    "solve_orbit_raise_from_problem",
    "solve_orbit_transfer",
    "tangential_spiral_time_s",
    "throttled_spiral_guess",
    "thrust_bound_constraints",
    "thrust_facet_values",
    "with_settings",
]

#: Fewest nodes of a default discretisation (short transfers span a fraction of an orbit).
MIN_NODES = 25


@dataclass
class OrbitRaiseResult(MinimumTimeResult):
    """A solved orbit transfer (raise or lowering): ``scp`` (``SCPResult``: status, history,
    t, x, u [SI]) and metrics (totals and defect: ``MinimumTimeResult``).

    Attributes:
        final_time_s: t_f [s]; lower_bound_s: t_lb [s] (module docstring);
            strict_lower_bound_s: ``transfer.impulsive_time_bound_s`` [s].
        propellant_kg: m0 - m(t_f) of the open-loop propagation [kg].
        a_err_m: |a(t_f) - a_des| of the propagation [m]; e_final: e(t_f) [-].
        check: the ``OpenLoopCheck``; problem: the ``MinTimeOrbitRaiseProblem`` solved.
        time_updates: one dict per fixed-t_f solve (t_f_s, sigma, converged, iterations,
            solve_s, compile_s, defect_s); wall_time_s: the whole call [s].
    """

    scp: SCPResult
    problem: MinTimeOrbitRaiseProblem
    final_time_s: float
    lower_bound_s: float
    propellant_kg: float
    a_err_m: float
    e_final: float
    check: OpenLoopCheck | None
    time_updates: list = dataclasses.field(default_factory=list)
    wall_time_s: float = math.nan
    strict_lower_bound_s: float = math.nan

    @property
    def direction(self) -> str:
        """"raise" or "lowering"."""
        return "raise" if self.problem.direction > 0 else "lowering"

    @property
    def iterations(self) -> int:
        return self.scp.iterations


def _solve(x0, target_radius_m: float, vehicle: LowThrustSmallsat, perturbed: bool,
           radius_min_m: float, radius_max_m: float, dry_mass_kg: float, nodes: int | None,
           nodes_per_revolution: int, settings: PTRSettings | None) -> OrbitRaiseResult:
    """Minimum time by the fixed-t_f minimum-peak-thrust iteration (module docstring)."""
    wall_start = time.perf_counter()
    x0 = np.asarray(x0, dtype=np.float64)
    settings = settings or ORBIT_PTR_SETTINGS
    direction = transfer_direction(x0, target_radius_m)
    t_spiral = t_f = tangential_spiral_time_s(x0, target_radius_m, vehicle, perturbed,
                                              (radius_min_m, radius_max_m), dry_mass_kg)
    nodes = nodes or nodes_for(x0, target_radius_m, t_f, nodes_per_revolution, MIN_NODES)

    def solve_at(t_f):
        # Tangential thrust (along ±t̂ by the direction) throttled to reach a_des at t_f: it
        # needs less thrust than the solution, so σ rises to it (constraint-driven, fast).
        guess = throttled_spiral_guess(x0, t_f, direction * t_spiral / t_f, target_radius_m,
                                       vehicle, perturbed, nodes)
        problem = MinTimeOrbitRaiseProblem(x0, target_radius_m, vehicle, perturbed, nodes,
                                           radius_min_m, radius_max_m, dry_mass_kg, guess,
                                           direction)
        result = solve_ptr(problem, settings)
        peak = np.max(np.linalg.norm(result.u, axis=1)) if result.u is not None else np.nan
        return result, problem, float(peak / vehicle.thrust_max_N)

    half_period = math.pi * math.sqrt(target_radius_m**3 / MU)
    result, problem, outer = minimum_time_iteration(
        solve_at, t_f, exponent=1.0, phase_step_s=half_period if perturbed else None)
    r0, m0 = float(np.linalg.norm(x0[0:3])), float(x0[6])
    t_lb = edelbaum_time_s(r0, target_radius_m, m0, vehicle)
    check, prop, a_err, e_f = None, math.nan, math.nan, math.nan
    if result.x is not None and result.t_f > 0:
        check = open_loop_check(problem.dynamics, x0, result.u, result.t_f,
                                vehicle.thrust_max_N)
        prop = float(x0[6] - check.x_nodes[-1, 6])
        a_err, e_f = abs(check.a_final_m - target_radius_m), check.e_final
    return OrbitRaiseResult(result, problem, result.t_f, t_lb, prop, a_err, e_f, check, outer,
                            time.perf_counter() - wall_start,
                            impulsive_time_bound_s(r0, target_radius_m, m0, vehicle))


def _check_discretisation(nodes, nodes_per_revolution) -> None:
    if nodes is not None and (isinstance(nodes, bool) or int(nodes) != nodes or nodes < 3):
        raise ValueError(f"nodes must be an integer >= 3, got {nodes!r}")
    if (isinstance(nodes_per_revolution, bool) or int(nodes_per_revolution)
            != nodes_per_revolution or nodes_per_revolution < 1):
        raise ValueError(f"nodes_per_revolution must be an integer >= 1, "
                         f"got {nodes_per_revolution!r}")


def solve_orbit_transfer(transfer: OrbitTransfer, *, nodes: int | None = None,
                         settings: PTRSettings | None = None,
                         nodes_per_revolution: int = 24) -> OrbitRaiseResult:
    """Solve the minimum-time transfer ``transfer`` (a raise or a lowering, validated).

    Args:
        transfer: the ``OrbitTransfer`` (altitudes, inclination, band, perturbations,
            vehicle).
        nodes: K; default ``nodes_per_revolution`` times the guess' revolutions (at least
            ``MIN_NODES``).
        settings: default ``ORBIT_PTR_SETTINGS``.

    Raises:
        ValueError: for nodes < 3 or nodes_per_revolution < 1.
        RuntimeError: if the initial-guess spiral cannot reach the target (e.g. drag
            stronger than the thrust); everything else is reported by the result's status.
    """
    _check_discretisation(nodes, nodes_per_revolution)
    r, v = circular_elements_to_rv(transfer.initial_radius_m, math.radians(transfer.inc_deg),
                                   0.0, 0.0, MU)
    x0 = np.concatenate([r, v, [transfer.vehicle.wet_mass_kg]])
    r_min, r_max = transfer.radius_band_m
    return _solve(x0, transfer.target_radius_m, transfer.vehicle, transfer.perturbed, r_min,
                  r_max, transfer.dry_mass_kg, None if nodes is None else int(nodes),
                  int(nodes_per_revolution), settings)


def solve_orbit_raise(h0_km: float = 250.0, h1_km: float = 550.0, inc_deg: float = 28.5, *,
                      perturbed: bool = False, nodes: int | None = None,
                      vehicle: LowThrustSmallsat | None = None,
                      settings: PTRSettings | None = None,
                      band_km: tuple[float, float] = DEFAULT_BAND_KM,
                      nodes_per_revolution: int = 24, x0=None) -> OrbitRaiseResult:
    """Solve the minimum-time transfer from an h0 circular orbit to an h1 circular orbit,
    a raise (h1 > h0) or a lowering (h1 < h0).

    Args:
        h0_km, h1_km: initial and target circular altitudes above R_EARTH_M [km].
        inc_deg: inclination of the initial orbit [deg] (ascending node on x̂, u = 0).
        perturbed: J2 and drag (4.24)-(4.33) if True, two-body (4.12)-(4.23) otherwise.
        nodes: K; default ``nodes_per_revolution`` times the guess' revolutions.
        vehicle: default ``LowThrustSmallsat()``; settings: default ``ORBIT_PTR_SETTINGS``.
        band_km: altitude band (LOW, HIGH) of (4.16) [km] (``OrbitTransfer.band_km``).
        x0: explicit initial state [r (m), v (m/s), m (kg)] (7,), overriding h0_km/inc_deg
            (then only x0, h1_km and the band are validated).

    Raises:
        ValueError: naming the field, for a bad band, altitudes outside it, equal
            altitudes, or other nonsensical inputs (see ``OrbitTransfer``).
    """
    vehicle = vehicle or LowThrustSmallsat()
    if x0 is None:
        transfer = OrbitTransfer(h0_km, h1_km, inc_deg, band_km, bool(perturbed), vehicle)
        return solve_orbit_transfer(transfer, nodes=nodes, settings=settings,
                                    nodes_per_revolution=nodes_per_revolution)
    x0 = np.asarray(x0, dtype=np.float64)
    if x0.shape != (7,) or not np.all(np.isfinite(x0)) or x0[6] <= 0:
        raise ValueError(f"x0 must be a finite [r, v, m] state of shape (7,) with m > 0, "
                         f"got {x0!r}")
    low, high = validate_band_km(band_km)
    if not low < h1_km < high:
        raise ValueError(f"h1_km must lie strictly inside band_km ({low:g}, {high:g}) [km], "
                         f"got {h1_km!r}")
    _check_discretisation(nodes, nodes_per_revolution)
    return _solve(x0, R_EARTH_M + h1_km * 1e3, vehicle, bool(perturbed),
                  R_EARTH_M + low * 1e3, R_EARTH_M + high * 1e3,
                  vehicle.wet_mass_kg - vehicle.propellant_mass_kg, nodes,
                  int(nodes_per_revolution), settings)


def solve_orbit_raise_from_problem(problem, *, nodes: int | None = None,
                                   settings: PTRSettings | None = None,
                                   nodes_per_revolution: int = 24) -> OrbitRaiseResult:
    """Plan the OrbitRaise-v0 episode ``env.unwrapped.reference_problem()`` (an
    ``sc_envs.envs.orbit_raise.env.OrbitRaiseProblem``): its x0, target a, band, dry mass and
    vehicle; perturbed iff the env has J2 or drag (the planner then models both). A
    lowering task (target below the start) is planned the same way. The plan's thrust is
    ECI; convert it to the env's RTN action with ``orbit_geometry.to_rtn``."""
    if abs(problem.target_inclination_rad - problem.initial_inclination_rad) > 1e-9:
        raise ValueError("solve_orbit_raise_from_problem: plane changes are not modelled by "
                         "(4.12)-(4.33)")
    _check_discretisation(nodes, nodes_per_revolution)
    perturbed = bool(problem.j2 or problem.drag)
    return _solve(np.array(problem.initial_state), problem.target_semi_major_axis_m,
                  problem.vehicle, perturbed, R_EARTH_M + problem.altitude_min_m,
                  R_EARTH_M + problem.altitude_max_m, problem.dry_mass_kg, nodes,
                  nodes_per_revolution, settings)


def with_settings(settings: PTRSettings | None, **changes) -> PTRSettings:
    """``ORBIT_PTR_SETTINGS`` (or ``settings``) with fields replaced."""
    return dataclasses.replace(settings or ORBIT_PTR_SETTINGS, **changes)

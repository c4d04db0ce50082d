"""Minimum-time low-thrust orbit raise and circularisation, implements (4.12)-(4.33), with PTR.

Unperturbed (4.12)-(4.23): two-body gravity and thrust; terminal radius (4.19), circular
tangential speed (4.20) and zero radial speed (4.21). Perturbed (4.24)-(4.33): J2 and drag
added; terminal semi-major axis (4.31) and eccentricity (4.32). Objective t_f. Thesis case
(Sec. 4.2): 250 km circular at 28.5 deg to 550 km, 100 kg wet, 20 kg propellant, 0.1 N,
3000 s, 200 km <= altitude <= 700 km.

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
      on the ECI components plus the facets of ``orbit_constraints.thrust_direction_facets``
      (``THRUST_FACET_RINGS``) about the previous iterate's thrust direction (tangential
      where that thrust is ~0). Every facet's half-space contains the ball, so this is an
      outer approximation, exact at a converged iterate (T parallel to the reference
      direction); the residual is measured (``OpenLoopCheck.thrust_excess``) and the
      open-loop check propagates the thrust projected onto the ball. ||r|| <= r_max is
      linearised the same way (``radius_upper_bound``). Reason, measured here: with one
      second-order cone per node the cvxpy DPP compile took 5.6 s / 1.2 GB at K = 131 and
      29 s / 5.9 GB at K = 300 (cone-free: 0.35 s / 0.13 GB at K = 131, 0.9 s / 0.17 GB
      at the thesis case's K = 733).
    * A regularisation (THRUST_REGULARISATION / K) Σ ||T_k / T_max||² makes the fixed-t_f
      optimum unique (at σ < 1 the thrust is not needed at full magnitude everywhere).
    * (4.22) is dropped: v_N of (2.11) is identically zero, and the thesis case has no plane
      change. (C.106) with a fixed plane normal is available in ``orbit_constraints``.
    * (4.32) with e_des = 0 is enforced on the linearised eccentricity-vector components
      (|e_j| <= eps_e / √3), smooth at e = 0, instead of the scalar (C.100).
    * Terminal equalities are the eps-intervals of (C.93)-(C.109) with eps_r = 50 m,
      eps_vR = eps_vT = 0.05 m/s, eps_a = 50 m, eps_e = 1e-3 (J2 alone makes the osculating
      e oscillate by a few 1e-4, so a tighter bound ties t_f to the final orbit phase).
    * Scaling: designer units (2.74)-(2.78) for r, v, m; time in s0 / 2π (one radian of the
      initial orbit); thrust in units of T_max (T_0 of (2.79) is 23 N here, which would
      make Ū ~ 4e-3 and the trust region blind to it).
    * Nodes: ``nodes_per_revolution`` (default 24) times the revolutions of the guess. An
      FOH of an ECI thrust turning 15 deg per interval keeps 99.7 % of its mean magnitude,
      and RK4 with 10 steps an interval integrates 1.5 deg steps.
    * Initial guess: the thesis' maximum tangential thrust, propagated (with J2 and drag in
      the perturbed case) until a = a_des; that time is the first fixed t_f.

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

import cvxpy as cp
import numpy as np
from scipy.integrate import solve_ivp

from baselines.scp import orbit_constraints as oc
from baselines.scp.engine import Guess, PTRSettings, Reference, SCPResult, solve_ptr
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbital import leo_jacobians, leo_rhs
from sc_envs.envs.orbit_raise_core import edelbaum_delta_v, rocket_burn_time_s
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "ORBIT_PTR_SETTINGS",
    "MinTimeOrbitRaiseProblem",
    "OpenLoopCheck",
    "OrbitRaiseResult",
    "designer_scaling",
    "minimum_time_iteration",
    "open_loop_check",
    "solve_orbit_raise",
    "solve_orbit_raise_from_problem",
    "throttled_spiral_guess",
    "thrust_bound_constraints",
    "with_settings",
]

MU = MU_EARTH_M3_S2
#: PTR parameters of the orbit problems (tuned on the thesis case; see the report).
#: The engine's own open-loop defect check is off: ``open_loop_check`` propagates the final
#: solve once (with the thrust projected onto the ball) and gives ``max_defect_m``.
ORBIT_PTR_SETTINGS = PTRSettings(max_iterations=40, w_vc=1e4, w_tr=1e-2, eps_vc=1e-3,
                                 eps_tr=1e-6, rk4_substeps=10, compute_defect=False)
#: Weight of σ in the objective: sets how fast σ falls against the trust region (2.116).
SIGMA_WEIGHT = 1.0
#: Weight w_u of (w_u / K) Σ_k ||T_k / T_max||², which makes the fixed-t_f optimum unique.
THRUST_REGULARISATION = 1e-3
#: Fixed-t_f solves of the minimum-time iteration, and the |σ - 1| that ends it.
MAX_TIME_UPDATES, SIGMA_TOLERANCE = 6, 1e-3
_EPS_R_M, _EPS_V_M_S, _EPS_A_M, _EPS_E = 50.0, 0.05, 50.0, 1e-3
#: Facet rings of the thrust polytope (see ``orbit_constraints.thrust_direction_facets``).
THRUST_FACET_RINGS = ((0.0, 1, 0.0), (10.0, 6, 0.0))
_N_FACETS = sum(count for _, count, _ in THRUST_FACET_RINGS)


def designer_scaling(x0: np.ndarray, thrust_max_N: float, n_sat: int = 1) -> Scaling:
    """Designer units (2.74)-(2.78) of the state [r, v, m] per satellite; thrust in T_max;
    time in s0 / 2π (see the module docstring)."""
    r0 = float(np.linalg.norm(x0[0:3]))
    s0 = 2.0 * math.pi * math.sqrt(r0**3 / MU)
    one = np.array([r0] * 3 + [r0 / s0] * 3 + [float(x0[6])])
    return Scaling(np.tile(one, n_sat), np.zeros(7 * n_sat), np.full(3 * n_sat, thrust_max_N),
                   np.zeros(3 * n_sat), s0 / (2.0 * math.pi))


def thrust_bound_constraints(u_bar: cp.Expression, nodes: int, name: str,
                             bound: cp.Expression | float = 1.0) -> tuple[list, dict]:
    """Cone-free ||T|| <= bound T_max on scaled thrusts (K, 3) (Ū = T / T_max).

    |Ū_j| <= bound and n_j · Ū <= bound for the facets n_j of
    ``orbit_constraints.thrust_direction_facets`` about the reference direction d_k
    (parameters, set with ``set_thrust_parameters``); ``bound`` may be a variable.

    Returns (constraints, {"facets": [...]}).
    """
    facets = [cp.Parameter((nodes, 3), name=f"{name}_facet{j}") for j in range(_N_FACETS)]
    cons = [cp.abs(u_bar) <= bound]
    cons += [cp.sum(cp.multiply(f, u_bar), axis=1) <= bound for f in facets]
    return cons, {"facets": facets}


def thrust_facet_values(thrust_ref: np.ndarray, r_ref: np.ndarray, v_ref: np.ndarray,
                        thrust_max_N: float) -> np.ndarray:
    """Facet normals (n_facets, K, 3) about the reference thrust direction d (the tangential
    direction where ||T̄|| < 1e-3 T_max)."""
    norm = np.linalg.norm(thrust_ref, axis=-1, keepdims=True)
    direction = np.where(norm > 1e-3 * thrust_max_N, thrust_ref,
                         geo.tangential_unit(r_ref, v_ref))
    facets = oc.thrust_direction_facets(direction, THRUST_FACET_RINGS)
    return np.moveaxis(facets, -2, 0)


def set_thrust_parameters(params: dict, thrust_ref, r_ref, v_ref, thrust_max_N) -> None:
    facets = thrust_facet_values(thrust_ref, r_ref, v_ref, thrust_max_N)
    for param, value in zip(params["facets"], facets, strict=True):
        param.value = value


class MinTimeOrbitRaiseProblem:
    """``SCPProblem`` of the orbit raise (4.12)-(4.33) at the fixed t_f of ``guess``: minimise
    the peak thrust fraction σ (module docstring) under the dynamics, bands and terminal
    constraints.

    Args:
        x0: initial state [r (m), v (m/s), m (kg)] ECI (7,) (4.23).
        target_radius_m: r_des (4.19) and a_des (4.31) [m].
        vehicle: propulsion and drag parameters.
        perturbed: J2 + drag dynamics and terminal a, e (4.24)-(4.33) if True.
        nodes: K.
        radius_min_m, radius_max_m: band (4.16) [m].
        dry_mass_kg: m_min of (4.18) [kg].
        guess: initial ``Guess``, whose t_f is held (see ``throttled_spiral_guess``).
    """

    free_final_time = False
    nx, nu = 7, 3

    def __init__(self, x0, target_radius_m: float, vehicle: LowThrustSmallsat, perturbed: bool,
                 nodes: int, radius_min_m: float, radius_max_m: float, dry_mass_kg: float,
                 guess: Guess) -> None:
        self.x0 = np.asarray(x0, dtype=np.float64)
        self.target_radius_m = float(target_radius_m)
        self.vehicle, self.perturbed, self.nodes = vehicle, bool(perturbed), int(nodes)
        self.radius_min_m, self.radius_max_m = float(radius_min_m), float(radius_max_m)
        self.dry_mass_kg = float(dry_mass_kg)
        self.guess = guess
        self.scaling = designer_scaling(self.x0, vehicle.thrust_max_N)

    def dynamics(self, x, u):
        return leo_rhs(x, u, self.vehicle, j2=self.perturbed, drag=self.perturbed)

    def jacobians(self, x, u):
        return leo_jacobians(x, u, self.vehicle, j2=self.perturbed, drag=self.perturbed)

    def cache_key(self) -> tuple:
        return (self.perturbed,)

    def build(self, v: SubproblemVariables):
        k = self.nodes
        p = {"x0": cp.Parameter(7, name="x0_bar"), "r_hat": cp.Parameter((k, 3), name="r_hat"),
             "r_min": cp.Parameter(name="r_min_bar"), "r_max": cp.Parameter(name="r_max_bar"),
             "m_min": cp.Parameter(name="m_min_bar")}
        radial = cp.sum(cp.multiply(p["r_hat"], v.x[:, 0:3]), axis=1)
        cons = [v.x[0, :] == p["x0"], radial >= p["r_min"], radial <= p["r_max"],  # (C.89)
                v.x[k - 1, 6] >= p["m_min"]]                                       # (4.18)
        sigma = cp.Variable(nonneg=True, name="thrust_fraction")
        thrust_cons, p["thrust"] = thrust_bound_constraints(v.u, k, "thrust", sigma)  # (4.17)
        cons += thrust_cons
        p["sigma"] = sigma
        z_f = v.x[k - 1, 0:6]
        n_terminal = 4 if self.perturbed else 3  # a + 3 e-vector rows, or r, v_R, v_T - v_C
        p["term_coef"] = cp.Parameter((n_terminal, 6), name="terminal_coef")
        p["term_off"] = cp.Parameter(n_terminal, name="terminal_offset")
        p["term_eps"] = cp.Parameter(n_terminal, nonneg=True, name="terminal_eps")
        cons.append(cp.abs(p["term_coef"] @ z_f + p["term_off"]) <= p["term_eps"])
        objective = SIGMA_WEIGHT * sigma + (THRUST_REGULARISATION / k) * cp.sum_squares(v.u)
        return objective, cons, p

    def update(self, p, ref: Reference) -> None:
        s, k = self.scaling, self.nodes
        r0 = s.x_scale[0]
        r_ref, v_ref = ref.x[:, 0:3], ref.x[:, 3:6]
        p["x0"].value = s.scale_x(self.x0)
        p["r_hat"].value = geo.radial_unit(r_ref)
        p["r_min"].value, p["r_max"].value = self.radius_min_m / r0, self.radius_max_m / r0
        p["m_min"].value = self.dry_mass_kg / s.x_scale[6]
        set_thrust_parameters(p["thrust"], ref.u, r_ref, v_ref, self.vehicle.thrust_max_N)
        coef, offset, eps = self.terminal_rows(r_ref[k - 1], v_ref[k - 1])
        p["term_coef"].value, p["term_off"].value, p["term_eps"].value = coef, offset, eps

    def terminal_rows(self, r_f, v_f) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Terminal constraints as |coef · z̄_f + offset| <= eps on the scaled [r; v] at t_f,
        each row in units of r0 (a, r) or of v0 (speeds) or 1 (e) so coef is O(1)."""
        z_scale, z_off = self.scaling.x_scale[0:6], self.scaling.x_offset[0:6]
        r0, v0 = z_scale[0], z_scale[3]
        if self.perturbed:
            a_map = oc.semi_major_axis_map(r_f, v_f, MU)                            # (C.97)
            a_map = oc.AffineMap(a_map.coef, a_map.offset - self.target_radius_m)
            e_map = oc.eccentricity_vector_map(r_f, v_f, MU)                        # (4.32)
            rows = [oc.scaled(a_map, z_scale, z_off, r0)]
            rows += [oc.scaled(oc.AffineMap(e_map.coef[j], e_map.offset[j]), z_scale, z_off)
                     for j in range(3)]
            eps = np.array([_EPS_A_M / r0] + [_EPS_E / math.sqrt(3.0)] * 3)
        else:
            r_map = oc.radius_map(r_f)                                              # (C.94)
            r_map = oc.AffineMap(np.concatenate([r_map.coef, np.zeros(3)]),
                                 r_map.offset - self.target_radius_m)
            rows = [oc.scaled(r_map, z_scale, z_off, r0),
                    oc.scaled(oc.radial_speed_map(r_f, v_f), z_scale, z_off, v0),   # (C.103)
                    oc.scaled(oc.circularity_tangential_speed(r_f, v_f, MU), z_scale, z_off,
                              v0)]                                                 # (C.109)
            eps = np.array([_EPS_R_M / r0, _EPS_V_M_S / v0, _EPS_V_M_S / v0])
        return (np.stack([row.coef for row in rows]),
                np.array([float(row.offset) for row in rows]), eps)

    def initial_guess(self) -> Guess:
        return self.guess

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        """Position error of the open-loop propagation at each node [m]."""
        return np.linalg.norm(x_prop[:, 0:3] - x_plan[:, 0:3], axis=1)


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
    """Tangential thrust at a constant fraction of T_max, propagated for t_f: the fraction
    starts at ``throttle`` and is corrected by secant steps on a(t_f) = target_radius_m
    (drag makes the needed fraction grow faster than 1 / t_f)."""
    def run(eta):
        profile = np.tile([0.0, vehicle.thrust_max_N * eta, 0.0], (2, 1))
        g = rtn_profile_guess(x0, t_f, profile, vehicle, perturbed, nodes)
        return g, geo.semi_major_axis(g.x[-1, 0:3], g.x[-1, 3:6], MU) - target_radius_m

    eta, (guess, miss) = throttle, run(throttle)
    eta_prev, miss_prev = 0.0, geo.semi_major_axis(x0[0:3], x0[3:6], MU) - target_radius_m
    for _ in range(secant_steps):
        if abs(miss) < 100.0 or miss == miss_prev:
            break
        eta_next = eta - miss * (eta - eta_prev) / (miss - miss_prev)
        eta_prev, miss_prev = eta, miss
        eta = float(np.clip(eta_next, 0.0, 1.0))
        guess, miss = run(eta)
    return guess


def tangential_spiral_time_s(x0, target_radius_m: float, vehicle: LowThrustSmallsat,
                             perturbed: bool) -> float:
    """Time for maximum thrust along t̂ (2.8) from x0 (J2 and drag when ``perturbed``) to
    reach a = target_radius_m [s]: the thesis' initial guess (Sec. 4.2)."""
    t_max = vehicle.thrust_max_N

    def rhs(_t, x):
        thrust = t_max * geo.tangential_unit(x[0:3], x[3:6])
        return leo_rhs(x, thrust, vehicle, j2=perturbed, drag=perturbed)

    def reached(_t, x):
        return geo.semi_major_axis(x[0:3], x[3:6], MU) - target_radius_m

    reached.terminal = True
    dv = edelbaum_delta_v(np.linalg.norm(x0[0:3]), target_radius_m, 0.0)
    t_end = 3.0 * rocket_burn_time_s(dv, float(x0[6]), vehicle) + 3600.0
    sol = solve_ivp(rhs, (0.0, t_end), np.asarray(x0, float), method="DOP853", rtol=1e-9,
                    atol=1e-6, events=reached)
    if sol.status != 1:
        raise RuntimeError("tangential_spiral_time_s: the target semi-major axis was not "
                           f"reached in {t_end / 3600:.1f} h of tangential thrust")
    return float(sol.t_events[0][0])


def nodes_for(x0, target_radius_m: float, t_f: float, nodes_per_revolution: int) -> int:
    """K = nodes_per_revolution x revolutions at the mean radius, + 1."""
    r_mean = 0.5 * (np.linalg.norm(x0[0:3]) + target_radius_m)
    revolutions = t_f / (2.0 * math.pi * math.sqrt(r_mean**3 / MU))
    return math.ceil(revolutions * nodes_per_revolution) + 1


@dataclass(frozen=True)
class OpenLoopCheck:
    """Open-loop solve_ivp propagation of the planned thrust (projected onto ||T|| <= T_max).

    Attributes:
        t (n,), x (n, 7): propagated instants [s] and states [SI] (solver steps and 8 points
            per interval).
        x_nodes (K, 7): propagated states at the nodes.
        altitude_min_m, altitude_max_m: extremes over all propagated instants [m].
        a_final_m, e_final: osculating a [m] and e [-] at t_f.
        thrust_excess: max_k ||T_k|| / T_max - 1 of the plan before projection [-].
    """

    t: np.ndarray
    x: np.ndarray
    x_nodes: np.ndarray
    altitude_min_m: float
    altitude_max_m: float
    a_final_m: float
    e_final: float
    thrust_excess: float


def open_loop_check(dynamics, x0, u_nodes, t_f: float, thrust_max_N: float,
                    rtol: float = 1e-10, n_sat: int = 1) -> OpenLoopCheck:
    """Propagate the FOH thrust (each node clipped to T_max) with DOP853 at ``rtol``, interval
    by interval, recording every solver step and 8 points per interval. For ``n_sat`` > 1
    the state stacks satellites ([r, v, m] each) and altitudes/elements are the worst ones."""
    u = np.asarray(u_nodes, dtype=np.float64).reshape(len(u_nodes), n_sat, 3)
    norms = np.linalg.norm(u, axis=-1, keepdims=True)
    excess = float(np.max(norms) / thrust_max_N - 1.0)
    u = np.where(norms > thrust_max_N, u * thrust_max_N / np.maximum(norms, 1e-300), u)
    u = u.reshape(len(u_nodes), 3 * n_sat)
    t_nodes = np.linspace(0.0, t_f, len(u))
    ts, xs, nodes_x = [0.0], [np.asarray(x0, float)], [np.asarray(x0, float)]
    for k in range(len(u) - 1):
        t0, t1, u0, u1 = t_nodes[k], t_nodes[k + 1], u[k], u[k + 1]

        def rhs(t, x, t0=t0, dt=t1 - t0, u0=u0, u1=u1):
            frac = (t - t0) / dt
            return dynamics(x, (1.0 - frac) * u0 + frac * u1)

        sol = solve_ivp(rhs, (t0, t1), nodes_x[-1], method="DOP853", rtol=rtol,
                        atol=rtol * 1e-2, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"open_loop_check: integration failed: {sol.message}")
        t_in = np.union1d(sol.t[1:], np.linspace(t0, t1, 9)[1:])
        ts.extend(t_in)
        xs.extend(sol.sol(t_in).T)
        nodes_x.append(sol.y[:, -1])
    x = np.array(xs).reshape(len(xs), n_sat, 7)
    alt = np.linalg.norm(x[..., 0:3], axis=-1) - R_EARTH_M
    xf = np.asarray(nodes_x[-1]).reshape(n_sat, 7)
    a_f = geo.semi_major_axis(xf[:, 0:3], xf[:, 3:6], MU)
    e_f = geo.eccentricity(xf[:, 0:3], xf[:, 3:6], MU)
    return OpenLoopCheck(np.array(ts), np.array(xs), np.array(nodes_x), float(alt.min()),
                         float(alt.max()), float(a_f[0]) if n_sat == 1 else a_f,
                         float(np.max(e_f)), excess)


@dataclass
class OrbitRaiseResult:
    """A solved orbit raise: ``scp`` (``SCPResult``: status, history, t, x, u [SI]) and metrics.

    Attributes:
        final_time_s: t_f [s]; lower_bound_s: t_lb [s] (module docstring).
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

    @property
    def converged(self) -> bool:
        return self.scp.converged

    @property
    def iterations(self) -> int:
        return self.scp.iterations

    @property
    def solve_time_s(self) -> float:
        """Wall time of the PTR iterations of all fixed-t_f solves, without compile and
        defect checks [s]."""
        return float(sum(u["solve_s"] for u in self.time_updates))

    @property
    def total_iterations(self) -> int:
        return int(sum(u["iterations"] for u in self.time_updates))

    @property
    def max_defect_m(self) -> float:
        """Largest node position error of the open-loop propagation against the plan [m]."""
        if self.check is None:
            return math.nan
        return float(np.max(self.problem.defect(self.check.x_nodes, self.scp.x)))


def _update_record(t_f: float, sigma: float, result: SCPResult) -> dict:
    return {"t_f_s": float(t_f), "sigma": sigma, "converged": result.converged,
            "iterations": result.iterations, "solve_s": result.solve_s,
            "compile_s": result.compile_s, "defect_s": result.defect_s}


def minimum_time_iteration(solve_at, t_f: float, exponent: float,
                           phase_step_s: float | None = None):
    """Smallest t_f with peak thrust fraction σ*(t_f) <= 1, to SIGMA_TOLERANCE.

    ``solve_at(t_f) -> (SCPResult, problem, σ)``. Steps t_f <- t_f σ^exponent (σ t_f^(1 /
    exponent) is nearly invariant) until a solve has 1 - SIGMA_TOLERANCE <= σ <= 1; once
    t_f values with σ > 1 and σ <= 1 are known (σ*(t_f) need not be monotone: with J2 the
    osculating terminal a and e depend on the final orbit phase), the next t_f is the
    regula-falsi point of that bracket. With ``phase_step_s`` (the perturbed orbit raise: half
    the final period, the period of the J2 short-period terms in the osculating a and e) t_f
    only moves by whole steps from the first t_f, rounded up, so the final phase, and with
    it σ*'s dependence on it, is kept; the first feasible solve ends the search. Returns
    the (result, problem) of the smallest feasible t_f found (the last solve if none is) and
    one ``_update_record`` per solve.
    """
    records, solves = [], []
    for _ in range(MAX_TIME_UPDATES):
        result, problem, sigma = solve_at(t_f)
        if result.u is None:
            break
        records.append(_update_record(t_f, sigma, result))
        solves.append((t_f, sigma, result, problem))
        if not result.converged:
            break
        if 1.0 - SIGMA_TOLERANCE <= sigma <= 1.0:
            break
        above = [(t, s) for t, s, r, _ in solves if s > 1.0 and r.converged]
        below = [(t, s) for t, s, r, _ in solves if s <= 1.0 and r.converged]
        lo = max(above, default=None)
        hi = min(below, default=None)
        if phase_step_s is not None:
            if hi is not None:
                break
            steps = math.ceil(t_f * (sigma**exponent - 1.0) / phase_step_s - 1e-9)
            t_f = t_f + max(steps, 1) * phase_step_s
        elif lo is not None and hi is not None and lo[0] < hi[0]:
            frac = (lo[1] - 1.0) / (lo[1] - hi[1])
            t_f = lo[0] + float(np.clip(frac, 0.1, 0.9)) * (hi[0] - lo[0])
        else:  # aim just inside the tolerance band
            t_f = t_f * sigma**exponent * (1.0 + 0.5 * SIGMA_TOLERANCE * exponent)
    feasible = [item for item in solves if item[1] <= 1.0 and item[2].converged]
    if feasible:
        _, _, result, problem = min(feasible, key=lambda item: item[0])
    elif solves:
        _, _, result, problem = solves[-1]
    return result, problem, records


def _solve(x0, target_radius_m: float, vehicle: LowThrustSmallsat, perturbed: bool,
           radius_min_m: float, radius_max_m: float, dry_mass_kg: float, nodes: int | None,
           nodes_per_revolution: int, settings: PTRSettings | None) -> OrbitRaiseResult:
    """Minimum time by the fixed-t_f minimum-peak-thrust iteration (module docstring)."""
    wall_start = time.perf_counter()
    x0 = np.asarray(x0, dtype=np.float64)
    settings = settings or ORBIT_PTR_SETTINGS
    t_spiral = t_f = tangential_spiral_time_s(x0, target_radius_m, vehicle, perturbed)
    nodes = nodes or nodes_for(x0, target_radius_m, t_f, nodes_per_revolution)

    def solve_at(t_f):
        # Tangential thrust throttled to reach a_des at t_f: it needs less thrust than the
        # solution, so σ rises to it (constraint-driven, fast).
        guess = throttled_spiral_guess(x0, t_f, t_spiral / t_f, target_radius_m, vehicle,
                                       perturbed, nodes)
        problem = MinTimeOrbitRaiseProblem(x0, target_radius_m, vehicle, perturbed, nodes,
                                    radius_min_m, radius_max_m, dry_mass_kg, guess)
        result = solve_ptr(problem, settings)
        peak = np.max(np.linalg.norm(result.u, axis=1)) if result.u is not None else np.nan
        return result, problem, float(peak / vehicle.thrust_max_N)

    half_period = math.pi * math.sqrt(target_radius_m**3 / MU)
    result, problem, outer = minimum_time_iteration(
        solve_at, t_f, exponent=1.0, phase_step_s=half_period if perturbed else None)
    dv = edelbaum_delta_v(float(np.linalg.norm(x0[0:3])), target_radius_m, 0.0)
    t_lb = rocket_burn_time_s(dv, float(x0[6]), vehicle)
    check, prop, a_err, e_f = None, math.nan, math.nan, math.nan
    if result.x is not None and result.t_f > 0:
        check = open_loop_check(problem.dynamics, x0, result.u, result.t_f,
                                vehicle.thrust_max_N)
        prop = float(x0[6] - check.x_nodes[-1, 6])
        a_err, e_f = abs(check.a_final_m - target_radius_m), check.e_final
    return OrbitRaiseResult(result, problem, result.t_f, t_lb, prop, a_err, e_f, check, outer,
                            time.perf_counter() - wall_start)


def solve_orbit_raise(h0_km: float = 250.0, h1_km: float = 550.0, inc_deg: float = 28.5, *,
                      perturbed: bool = False, nodes: int | None = None,
                      vehicle: LowThrustSmallsat | None = None,
                      settings: PTRSettings | None = None, h_min_km: float = 200.0,
                      h_max_km: float = 700.0, nodes_per_revolution: int = 24,
                      x0=None) -> OrbitRaiseResult:
    """Solve the minimum-time orbit raise from an h0 circular orbit to an h1 circular orbit.

    Args:
        h0_km, h1_km: initial and target circular altitudes above R_EARTH_M [km].
        inc_deg: inclination of the initial orbit [deg] (ascending node on x̂, u = 0).
        perturbed: J2 and drag (4.24)-(4.33) if True, two-body (4.12)-(4.23) otherwise.
        nodes: K; default ``nodes_per_revolution`` times the guess' revolutions.
        vehicle: default ``LowThrustSmallsat()``; settings: default ``ORBIT_PTR_SETTINGS``.
        h_min_km, h_max_km: altitude band (4.16) [km].
        x0: explicit initial state [r (m), v (m/s), m (kg)] (7,), overriding h0_km/inc_deg.

    Raises:
        ValueError: for altitudes outside the band or nonsensical inputs.
    """
    vehicle = vehicle or LowThrustSmallsat()
    if not (0 < h_min_km < h_max_km):
        raise ValueError(f"altitude band must satisfy 0 < h_min < h_max, got {h_min_km}, "
                         f"{h_max_km}")
    if not h_min_km < h1_km < h_max_km:
        raise ValueError(f"h1_km must lie inside ({h_min_km}, {h_max_km}), got {h1_km}")
    if x0 is None:
        if not h_min_km < h0_km < h_max_km or abs(h1_km - h0_km) < 1.0:
            raise ValueError(f"h0_km must lie inside ({h_min_km}, {h_max_km}) and differ from "
                             f"h1_km by >= 1 km, got {h0_km}")
        if not 0.0 <= inc_deg <= 180.0:
            raise ValueError(f"inc_deg must lie in [0, 180], got {inc_deg}")
        r, v = circular_elements_to_rv(R_EARTH_M + h0_km * 1e3, math.radians(inc_deg), 0.0,
                                       0.0, MU)
        x0 = np.concatenate([r, v, [vehicle.wet_mass_kg]])
    if nodes is not None and nodes < 3:
        raise ValueError(f"nodes must be >= 3, got {nodes}")
    return _solve(x0, R_EARTH_M + h1_km * 1e3, vehicle, perturbed, R_EARTH_M + h_min_km * 1e3,
                  R_EARTH_M + h_max_km * 1e3, vehicle.wet_mass_kg - vehicle.propellant_mass_kg,
                  nodes, nodes_per_revolution, settings)


def solve_orbit_raise_from_problem(problem, *, nodes: int | None = None,
                                   settings: PTRSettings | None = None,
                                   nodes_per_revolution: int = 24) -> OrbitRaiseResult:
    """Plan the OrbitRaise-v0 episode ``env.unwrapped.reference_problem()`` (an
    ``sc_envs.envs.orbit_raise.OrbitRaiseProblem``): its x0, target a, band, dry mass and
    vehicle; perturbed iff the env has J2 or drag (the planner then models both). The plan's
    thrust is ECI; convert it to the env's RTN action with ``orbit_geometry.to_rtn``."""
    if abs(problem.target_inclination_rad - problem.initial_inclination_rad) > 1e-9:
        raise ValueError("solve_orbit_raise_from_problem: plane changes are not modelled by "
                         "(4.12)-(4.33)")
    perturbed = bool(problem.j2 or problem.drag)
    return _solve(np.array(problem.initial_state), problem.target_semi_major_axis_m,
                  problem.vehicle, perturbed, R_EARTH_M + problem.altitude_min_m,
                  R_EARTH_M + problem.altitude_max_m, problem.dry_mass_kg, nodes,
                  nodes_per_revolution, settings)


def with_settings(settings: PTRSettings | None, **changes) -> PTRSettings:
    """``ORBIT_PTR_SETTINGS`` (or ``settings``) with fields replaced."""
    return dataclasses.replace(settings or ORBIT_PTR_SETTINGS, **changes)

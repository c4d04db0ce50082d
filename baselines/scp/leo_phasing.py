"""Centralised minimum-time phasing of a LEO constellation, implements (5.1)-(5.15), with PTR.

N satellites start from one state on a circular equatorial orbit (Sec. 5.2 example: N = 4,
600 km, 300-900 km band, the Sec. 4.2 propulsion) and must end equally spaced by 2π/N on
that circular orbit, in one plane, in minimum time. Two-body dynamics and thrust (5.2)-(5.4);
bands (5.5)-(5.7); per satellite terminal radius, circularity and radial speed (5.8)-(5.10)
as in ``orbit_raise``; (5.11) read with the fixed target-plane normal (C.106); plane (5.12)
as (C.112) with eps_h = 0.01 deg; spacing (5.13) as (C.115) with slacks d penalised by
w_d ||d||_1 (C.116). Satellites are coupled only through (5.13) and the objective.

Minimum time uses the fixed-t_f minimum-peak-thrust iteration of ``orbit_raise`` (its
module docstring explains why): σ = max over satellites and nodes of ||T|| / T_max is
minimised at fixed t_f, then t_f <- t_f σ^(1/2) (a phase change grows as thrust × t_f², so
σ t_f² is nearly invariant), until |σ - 1| <= SIGMA_TOLERANCE.

Two solution methods (``solve_leo_phasing(method=...)``): "centralized", one PTR problem
over the stacked 7N-state exactly as (5.1)-(5.15) (``LeoPhasingProblem``); "separable"
(default), the same problem with one more constraint, the constellation's mean along-track
phase equal to that of a coasting satellite: (5.13) then splits into one final-direction
constraint per satellite and the problem into N 7-state problems sharing t_f
(``SatellitePhaseProblem``). Why: the engine writes the dynamics as dense (7N x 7N)
parameter blocks, and cvxpy's compile of the centralized thesis case (N = 4, K = 307) asked
for a 32.5 GiB array (measured); the centralized form is used for small cases (the tests
solve N = 3 both ways: t_f 22.59 h centralized, 22.70 h separable).

Choices where the thesis is silent:
    * Initial guess (Fig. 5.2 style): zero radial and normal thrust, a bang-bang tangential
      profile per satellite, +-T_max |Δθ_i| / Δθ_max, reversing at t_f / 2, with target
      phase offsets Δθ_i = (i - (N - 1)/2) 2π/N about the mean (satellites behind thrust
      forward first: a higher orbit is slower). Guess t_f = sqrt(4 Δθ_max a / (3 a_T)), the
      bang-bang time of the linearised along-track drift θ'' = -3 a_T / a.
    * (5.13) constrains cos θ, which does not tell θ from -θ; the guess fixes the order.
    * Nodes: 12 per revolution (an FOH chord of 30 deg keeps 98.9 % of the mean thrust, and
      the subproblem of the 28-state stack stays small enough to solve in seconds).

Notation:
    x = [x_1, ..., x_N], x_i = [r_i, v_i, m_i] ECI (7N,); u = [T_1, ..., T_N] ECI (3N,) [N]
    θ_des = 2π/N; ĥ_des = initial orbit normal; σ peak thrust fraction [-]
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
from baselines.scp.orbit_raise import (
    MU,
    ORBIT_PTR_SETTINGS,
    SIGMA_WEIGHT,
    THRUST_REGULARISATION,
    OpenLoopCheck,
    designer_scaling,
    minimum_time_iteration,
    open_loop_check,
    rtn_profile_guess,
    set_thrust_parameters,
    thrust_bound_constraints,
)
from baselines.scp.subproblem import SubproblemVariables
from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbital import leo_jacobians, leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["PHASING_PTR_SETTINGS", "LeoPhasingProblem", "LeoPhasingResult",
           "SatellitePhaseProblem", "solve_leo_phasing", "spacing_history"]

#: PTR parameters of the phasing: those of the orbit raise but J_tr <= 1e-5 for (2.141). The
#: peak-thrust objective then still falls by ~2e-5 per iteration at that point (it moves
#: the along-track phase, which the trust region charges); the next fixed-t_f solve absorbs it.
PHASING_PTR_SETTINGS = dataclasses.replace(ORBIT_PTR_SETTINGS, eps_tr=1e-5)
#: Spacing slack weight w_d of (C.116) and the terminal tolerances (C.93)-(C.112).
W_SPACING = 1e3
_EPS_R_M, _EPS_V_M_S, _EPS_H_RAD = 50.0, 0.05, math.radians(0.01)
_ROWS = 4  # two-sided terminal rows per satellite: r, v_R, v_T - v_C, v . ĥ_des


def _circular_rows(r_f, v_f, radius_m: float, h_des, z_scale, z_off):
    """Terminal rows |coef · z̄ + offset| <= eps of (5.8)-(5.11) on the scaled [r; v] of one
    satellite, in units of r0 / v0, and the plane map (5.12) as (C.112)."""
    r0, v0 = z_scale[0], z_scale[3]
    r_map = oc.radius_map(r_f)
    r_map = oc.AffineMap(np.concatenate([r_map.coef, np.zeros(3)]), r_map.offset - radius_m)
    rows = [oc.scaled(r_map, z_scale, z_off, r0),
            oc.scaled(oc.radial_speed_map(r_f, v_f), z_scale, z_off, v0),
            oc.scaled(oc.circularity_tangential_speed(r_f, v_f, MU), z_scale, z_off, v0),
            oc.scaled(oc.normal_speed_in_plane(h_des), z_scale, z_off, v0)]
    eps = [_EPS_R_M / r0, _EPS_V_M_S / v0, _EPS_V_M_S / v0, _EPS_V_M_S / v0]
    plane = oc.scaled(oc.orbit_normal_alignment(r_f, v_f, h_des), z_scale, z_off)
    return rows, eps, plane


class LeoPhasingProblem:
    """``SCPProblem`` of (5.1)-(5.14) at fixed t_f (the guess'), minimising peak thrust σ.

    Args:
        x0: initial stacked state (7N,) [m, m/s, kg]; n: N >= 2.
        radius_m: r_des of (5.8) [m]; radius_min_m, radius_max_m: band (5.5) [m].
        vehicle: propulsion (same for all); dry_mass_kg: m_min of (5.7) [kg].
        guess: initial ``Guess``.
    """

    free_final_time = False

    def __init__(self, x0, n: int, radius_m: float, radius_min_m: float, radius_max_m: float,
                 vehicle: LowThrustSmallsat, dry_mass_kg: float, guess: Guess) -> None:
        self.x0, self.n = np.asarray(x0, dtype=np.float64), int(n)
        self.nx, self.nu, self.nodes = 7 * self.n, 3 * self.n, len(guess.x)
        self.radius_m, self.radius_min_m, self.radius_max_m = radius_m, radius_min_m, radius_max_m
        self.vehicle, self.dry_mass_kg, self.guess = vehicle, dry_mass_kg, guess
        self.scaling = designer_scaling(self.x0[0:7], vehicle.thrust_max_N, self.n)
        self.h_des = geo.normal_unit(self.x0[0:3], self.x0[3:6])

    def dynamics(self, x, u):
        xs = np.asarray(x).reshape(*np.shape(x)[:-1], self.n, 7)
        us = np.asarray(u).reshape(*np.shape(u)[:-1], self.n, 3)
        out = leo_rhs(xs, us, self.vehicle, j2=False, drag=False)
        return out.reshape(*out.shape[:-2], self.nx)

    def jacobians(self, x, u):
        xs = np.asarray(x).reshape(*np.shape(x)[:-1], self.n, 7)
        us = np.asarray(u).reshape(*np.shape(u)[:-1], self.n, 3)
        a_blocks, b_blocks = leo_jacobians(xs, us, self.vehicle, j2=False, drag=False)
        batch = a_blocks.shape[:-3]
        a = np.zeros((*batch, self.nx, self.nx))
        b = np.zeros((*batch, self.nx, self.nu))
        for i in range(self.n):
            a[..., 7 * i:7 * i + 7, 7 * i:7 * i + 7] = a_blocks[..., i, :, :]
            b[..., 7 * i:7 * i + 7, 3 * i:3 * i + 3] = b_blocks[..., i, :, :]
        return a, b

    def cache_key(self) -> tuple:
        return (self.n,)

    def build(self, v: SubproblemVariables):
        k, n = self.nodes, self.n
        p = {"x0": cp.Parameter(self.nx, name="x0_bar"),
             "r_hat": cp.Parameter((k, 3 * n), name="r_hat"),
             "r_min": cp.Parameter(name="r_min_bar"), "r_max": cp.Parameter(name="r_max_bar"),
             "m_min": cp.Parameter(name="m_min_bar"),
             "term_coef": cp.Parameter((n * _ROWS, 6), name="terminal_coef"),
             "term_off": cp.Parameter(n * _ROWS, name="terminal_offset"),
             "term_eps": cp.Parameter(n * _ROWS, nonneg=True, name="terminal_eps"),
             "plane_coef": cp.Parameter((n, 6), name="plane_coef"),
             "plane_off": cp.Parameter(n, name="plane_offset"),
             "plane_min": cp.Parameter(name="plane_min"),
             "gap_coef": cp.Parameter((n - 1, 6), name="spacing_coef"),
             "gap_off": cp.Parameter(n - 1, name="spacing_offset"), "thrust": []}
        sigma = cp.Variable(nonneg=True, name="thrust_fraction")
        slack = cp.Variable(n - 1, name="spacing_slack")
        cons = [v.x[0, :] == p["x0"]]
        terminal, plane = [], []
        for i in range(n):
            pos = v.x[:, 7 * i:7 * i + 3]
            radial = cp.sum(cp.multiply(p["r_hat"][:, 3 * i:3 * i + 3], pos), axis=1)
            cons += [radial >= p["r_min"], radial <= p["r_max"],                  # (5.5)
                     v.x[k - 1, 7 * i + 6] >= p["m_min"]]                          # (5.7)
            thrust_cons, handles = thrust_bound_constraints(v.u[:, 3 * i:3 * i + 3], k,
                                                            f"thrust{i}", sigma)   # (5.6)
            cons += thrust_cons
            p["thrust"].append(handles)
            z_f = v.x[k - 1, 7 * i:7 * i + 6]
            rows = slice(_ROWS * i, _ROWS * i + _ROWS)
            terminal.append(p["term_coef"][rows, :] @ z_f + p["term_off"][rows])  # (5.8)-(5.11)
            plane.append(p["plane_coef"][i, :] @ z_f + p["plane_off"][i])         # (5.12)
        cons.append(cp.abs(cp.hstack(terminal)) <= p["term_eps"])
        cons.append(cp.hstack(plane) >= p["plane_min"])
        pairs = cp.hstack([p["gap_coef"][i, 0:3] @ v.x[k - 1, 7 * i:7 * i + 3]
                           + p["gap_coef"][i, 3:6] @ v.x[k - 1, 7 * i + 7:7 * i + 10]
                           for i in range(n - 1)])
        cons.append(pairs + p["gap_off"] == slack)                                # (C.115)
        p["sigma"], p["slack"] = sigma, slack
        objective = (SIGMA_WEIGHT * sigma + (THRUST_REGULARISATION / k) * cp.sum_squares(v.u)
                     + W_SPACING * cp.norm1(slack))                                # (C.116)
        return objective, cons, p

    def update(self, p, ref: Reference) -> None:
        s, k, n = self.scaling, self.nodes, self.n
        r0 = s.x_scale[0]
        z_scale, z_off = s.x_scale[0:6], s.x_offset[0:6]
        xs = ref.x.reshape(k, n, 7)
        us = ref.u.reshape(k, n, 3)
        p["x0"].value = s.scale_x(self.x0)
        p["r_hat"].value = geo.radial_unit(xs[..., 0:3]).reshape(k, 3 * n)
        p["r_min"].value, p["r_max"].value = self.radius_min_m / r0, self.radius_max_m / r0
        p["m_min"].value = self.dry_mass_kg / s.x_scale[6]
        coef, off, eps, plane_coef, plane_off = [], [], [], [], []
        for i in range(n):
            set_thrust_parameters(p["thrust"][i], us[:, i], xs[:, i, 0:3], xs[:, i, 3:6],
                                  self.vehicle.thrust_max_N)
            rows, row_eps, plane = _circular_rows(xs[-1, i, 0:3], xs[-1, i, 3:6], self.radius_m,
                                                  self.h_des, z_scale, z_off)
            coef += [row.coef for row in rows]
            off += [float(row.offset) for row in rows]
            eps += row_eps
            plane_coef.append(plane.coef)
            plane_off.append(float(plane.offset))
        p["term_coef"].value, p["term_off"].value = np.array(coef), np.array(off)
        p["term_eps"].value = np.array(eps)
        p["plane_coef"].value, p["plane_off"].value = np.array(plane_coef), np.array(plane_off)
        p["plane_min"].value = math.cos(_EPS_H_RAD)
        gap_coef, gap_off = [], []
        for i in range(n - 1):
            gap = oc.angular_spacing(xs[-1, i, 0:3], xs[-1, i + 1, 0:3])
            pos_scale = np.tile(z_scale[0:3], 2)
            gap = oc.scaled(gap, pos_scale, np.tile(z_off[0:3], 2))
            gap_coef.append(gap.coef)
            gap_off.append(float(gap.offset) - math.cos(2.0 * math.pi / n))
        p["gap_coef"].value, p["gap_off"].value = np.array(gap_coef), np.array(gap_off)

    def initial_guess(self) -> Guess:
        return self.guess

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        """Largest position error over satellites at each node [m]."""
        d = (x_prop - x_plan).reshape(len(x_plan), self.n, 7)[..., 0:3]
        return np.max(np.linalg.norm(d, axis=-1), axis=1)


class SatellitePhaseProblem:
    """One satellite of the separable phasing: (5.2)-(5.12) for satellite i with (5.13)
    replaced by its share, the final direction ŵ_i = the coasting reference rotated by Δθ_i
    about ĥ_des: p̂_i · r̂_i(t_f) = d_i (p̂_i = ĥ_des × ŵ_i, linearised as (C.115), slack
    penalised as (C.116)), with r̂_i · ŵ_i > 0 kept by the guess. Fixed t_f, objective σ_i.

    Args:
        x0 (7,), radius_m, radius_min_m, radius_max_m, vehicle, dry_mass_kg, guess: as
            ``LeoPhasingProblem`` for one satellite; target_direction: ŵ_i (3,) [-];
            h_des: target-plane normal (3,) [-].
    """

    free_final_time = False
    nx, nu = 7, 3

    def __init__(self, x0, radius_m, radius_min_m, radius_max_m, vehicle, dry_mass_kg, guess,
                 target_direction, h_des) -> None:
        self.x0 = np.asarray(x0, dtype=np.float64)
        self.radius_m, self.radius_min_m, self.radius_max_m = radius_m, radius_min_m, radius_max_m
        self.vehicle, self.dry_mass_kg, self.guess = vehicle, dry_mass_kg, guess
        self.nodes = len(guess.x)
        self.scaling = designer_scaling(self.x0, vehicle.thrust_max_N)
        self.h_des = np.asarray(h_des, dtype=np.float64)
        self.normal_to_target = np.cross(self.h_des, target_direction)

    def dynamics(self, x, u):
        return leo_rhs(x, u, self.vehicle, j2=False, drag=False)

    def jacobians(self, x, u):
        return leo_jacobians(x, u, self.vehicle, j2=False, drag=False)

    def cache_key(self) -> tuple:
        return ()

    def build(self, v: SubproblemVariables):
        k = self.nodes
        p = {"x0": cp.Parameter(7, name="x0_bar"), "r_hat": cp.Parameter((k, 3), name="r_hat"),
             "r_min": cp.Parameter(name="r_min_bar"), "r_max": cp.Parameter(name="r_max_bar"),
             "m_min": cp.Parameter(name="m_min_bar"),
             "term_coef": cp.Parameter((_ROWS, 6), name="terminal_coef"),
             "term_off": cp.Parameter(_ROWS, name="terminal_offset"),
             "term_eps": cp.Parameter(_ROWS, nonneg=True, name="terminal_eps"),
             "plane_coef": cp.Parameter(6, name="plane_coef"),
             "plane_off": cp.Parameter(name="plane_offset"),
             "plane_min": cp.Parameter(name="plane_min"),
             "phase_coef": cp.Parameter(3, name="phase_coef"),
             "phase_off": cp.Parameter(name="phase_offset")}
        sigma = cp.Variable(nonneg=True, name="thrust_fraction")
        slack = cp.Variable(name="phase_slack")
        radial = cp.sum(cp.multiply(p["r_hat"], v.x[:, 0:3]), axis=1)
        z_f = v.x[k - 1, 0:6]
        thrust_cons, p["thrust"] = thrust_bound_constraints(v.u, k, "thrust", sigma)  # (5.6)
        cons = [v.x[0, :] == p["x0"], radial >= p["r_min"], radial <= p["r_max"],      # (5.5)
                v.x[k - 1, 6] >= p["m_min"],                                           # (5.7)
                cp.abs(p["term_coef"] @ z_f + p["term_off"]) <= p["term_eps"],         # (5.8)-
                p["plane_coef"] @ z_f + p["plane_off"] >= p["plane_min"],              # (5.12)
                p["phase_coef"] @ v.x[k - 1, 0:3] + p["phase_off"] == slack, *thrust_cons]
        p["sigma"] = sigma
        objective = (SIGMA_WEIGHT * sigma + (THRUST_REGULARISATION / k) * cp.sum_squares(v.u)
                     + W_SPACING * cp.abs(slack))
        return objective, cons, p

    def update(self, p, ref: Reference) -> None:
        s = self.scaling
        r0, z_scale, z_off = s.x_scale[0], s.x_scale[0:6], s.x_offset[0:6]
        r_ref, v_ref = ref.x[:, 0:3], ref.x[:, 3:6]
        p["x0"].value = s.scale_x(self.x0)
        p["r_hat"].value = geo.radial_unit(r_ref)
        p["r_min"].value, p["r_max"].value = self.radius_min_m / r0, self.radius_max_m / r0
        p["m_min"].value = self.dry_mass_kg / s.x_scale[6]
        set_thrust_parameters(p["thrust"], ref.u, r_ref, v_ref, self.vehicle.thrust_max_N)
        rows, eps, plane = _circular_rows(r_ref[-1], v_ref[-1], self.radius_m, self.h_des,
                                          z_scale, z_off)
        p["term_coef"].value = np.stack([row.coef for row in rows])
        p["term_off"].value = np.array([float(row.offset) for row in rows])
        p["term_eps"].value = np.array(eps)
        p["plane_coef"].value, p["plane_off"].value = plane.coef, float(plane.offset)
        p["plane_min"].value = math.cos(_EPS_H_RAD)
        phase = oc.angular_spacing(r_ref[-1], self.normal_to_target)  # (C.115), p̂ fixed
        offset = phase.offset + phase.coef[3:] @ self.normal_to_target
        phase = oc.scaled(oc.AffineMap(phase.coef[:3], offset), z_scale[0:3], z_off[0:3])
        p["phase_coef"].value, p["phase_off"].value = phase.coef, float(phase.offset)

    def initial_guess(self) -> Guess:
        return self.guess

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        return np.linalg.norm(x_prop[:, 0:3] - x_plan[:, 0:3], axis=1)


def _combine(results: list[SCPResult]) -> SCPResult:
    """The satellites' ``SCPResult``s as one over the stacked state (no history)."""
    ok = all(r.converged for r in results)
    worst = next((r for r in results if not r.converged), results[0])
    combined = SCPResult(worst.status, ok, "; ".join(f"sat {i + 1}: {r.message}"
                                                     for i, r in enumerate(results)),
                         sum(r.iterations for r in results), [],
                         sum(r.compile_s for r in results), sum(r.total_s for r in results))
    if all(r.x is not None for r in results):
        combined.t, combined.t_f = results[0].t, results[0].t_f
        combined.x = np.concatenate([r.x for r in results], axis=1)
        combined.u = np.concatenate([r.u for r in results], axis=1)
    return combined


def spacing_history(x: np.ndarray, n: int, h_des) -> np.ndarray:
    """Signed angle from satellite i to i+1 about ĥ_des, (n_t, N-1) [rad]."""
    xs = np.asarray(x).reshape(len(x), n, 7)
    r_i, r_j = xs[:, :-1, 0:3], xs[:, 1:, 0:3]
    sin = np.einsum("i,tki->tk", np.asarray(h_des), np.cross(r_i, r_j))
    cos = np.einsum("tki,tki->tk", r_i, r_j)
    return np.arctan2(sin, cos)


@dataclass
class LeoPhasingResult:
    """A solved phasing: ``scp`` (``SCPResult``) and the acceptance figures.

    Attributes:
        n: N; final_time_s: t_f [s]; propellant_kg: per satellite, from the propagation (N,).
        spacing_err_deg_max: max over neighbours and over 10 coasting orbits after t_f of
            | |θ_i| - 360/N | [deg]; e_max_coast: largest e over that coast [-].
        check: ``OpenLoopCheck`` of the manoeuvre; coast_t, coast_x: the coast propagation.
        time_updates: one dict per fixed-t_f solve (see ``orbit_raise``); wall_time_s [s].
    """

    scp: SCPResult
    problem: LeoPhasingProblem
    n: int
    final_time_s: float
    propellant_kg: np.ndarray
    spacing_err_deg_max: float
    e_max_coast: float
    check: OpenLoopCheck | None
    coast_t: np.ndarray | None
    coast_x: np.ndarray | None
    time_updates: list
    wall_time_s: float = math.nan
    method: str = "separable"

    @property
    def converged(self) -> bool:
        return self.scp.converged

    @property
    def solve_time_s(self) -> float:
        """PTR iteration time of all fixed-t_f solves, without compile and checks [s]."""
        return float(sum(u["solve_s"] for u in self.time_updates))

    @property
    def total_iterations(self) -> int:
        return int(sum(u["iterations"] for u in self.time_updates))

    @property
    def max_defect_m(self) -> float:
        """Largest node position error over satellites, propagation against plan [m]."""
        if self.check is None:
            return math.nan
        return float(np.max(self.problem.defect(self.check.x_nodes, self.scp.x)))


def _coast(problem: LeoPhasingProblem, x_f: np.ndarray, orbits: float = 10.0):
    """Zero-thrust propagation of all satellites for ``orbits`` periods at r_des."""
    period = 2.0 * math.pi * math.sqrt(problem.radius_m**3 / MU)
    t = np.linspace(0.0, orbits * period, int(orbits * 48) + 1)

    def rhs(_t, x):
        return problem.dynamics(x, np.zeros(problem.nu))

    sol = solve_ivp(rhs, (0.0, t[-1]), x_f, method="DOP853", rtol=1e-10, atol=1e-6, t_eval=t)
    return sol.t, sol.y.T


def solve_leo_phasing(n: int = 4, *, altitude_km: float = 600.0, nodes: int | None = None,
                      settings: PTRSettings | None = None, band_km: tuple = (300.0, 900.0),
                      vehicle: LowThrustSmallsat | None = None,
                      nodes_per_revolution: int = 12,
                      method: str = "separable") -> LeoPhasingResult:
    """Solve the minimum-time phasing of N satellites on a circular equatorial orbit.

    Args:
        n: N >= 2; altitude_km: circular altitude [km]; band_km: (5.5) [km].
        nodes: K (default ``nodes_per_revolution`` x revolutions of the guess).
        settings: default ``PHASING_PTR_SETTINGS``; vehicle: default ``LowThrustSmallsat()``.
        method: "centralized", one PTR problem over the stacked 7N-state (5.1)-(5.15), or
            "separable" (default): the same problem with the constellation's mean
            along-track phase fixed to that of a coasting satellite, which splits it into N
            7-state problems (``SatellitePhaseProblem``) sharing t_f. Reason: the engine
            writes dense (7N x 7N) dynamics parameters, and cvxpy's compile of the
            centralized N = 4 thesis case (K = 307) asked for a 32.5 GiB array (measured).

    Raises:
        ValueError: for N < 2, an altitude outside the band or an unknown method.
    """
    if method not in ("centralized", "separable"):
        raise ValueError(f"method must be 'centralized' or 'separable', got {method!r}")
    if int(n) != n or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    if not band_km[0] < altitude_km < band_km[1]:
        raise ValueError(f"altitude_km must lie inside {band_km}, got {altitude_km}")
    wall_start = time.perf_counter()
    n, vehicle = int(n), vehicle or LowThrustSmallsat()
    settings = settings or PHASING_PTR_SETTINGS
    radius = R_EARTH_M + altitude_km * 1e3
    r, v = circular_elements_to_rv(radius, 0.0, 0.0, 0.0, MU)
    x0_one = np.concatenate([r, v, [vehicle.wet_mass_kg]])
    x0 = np.tile(x0_one, n)
    offsets = (np.arange(n) - 0.5 * (n - 1)) * 2.0 * math.pi / n  # Δθ_i about the mean
    accel = 3.0 * vehicle.thrust_max_N / vehicle.wet_mass_kg / radius
    t_f = math.sqrt(4.0 * np.max(np.abs(offsets)) / accel)
    revolutions = t_f / (2.0 * math.pi * math.sqrt(radius**3 / MU))
    nodes = nodes or math.ceil(revolutions * nodes_per_revolution) + 1
    tau = np.linspace(0.0, 1.0, nodes)
    profiles = []
    for offset in offsets:
        level = -np.sign(offset) * abs(offset) / np.max(np.abs(offsets)) * vehicle.thrust_max_N
        tangential = np.where(tau < 0.5, level, -level)
        profiles.append(np.stack([np.zeros(nodes), tangential, np.zeros(nodes)], axis=1))
    dry = vehicle.wet_mass_kg - vehicle.propellant_mass_kg
    base_time = t_f

    r_min, r_max = R_EARTH_M + band_km[0] * 1e3, R_EARTH_M + band_km[1] * 1e3
    h_des = geo.normal_unit(r, v)
    r_hat0 = r / np.linalg.norm(r)
    mean_motion = math.sqrt(MU / radius**3)

    def solve_at(t_f):
        scale = (base_time / t_f) ** 2  # the guess' phase change is ∝ thrust × t_f²
        guesses = [rtn_profile_guess(x0_one, t_f, prof * scale, vehicle, False, nodes)
                   for prof in profiles]
        guess = Guess(np.concatenate([g.x for g in guesses], axis=1),
                      np.concatenate([g.u for g in guesses], axis=1), t_f)
        problem = LeoPhasingProblem(x0, n, radius, r_min, r_max, vehicle, dry, guess)
        if method == "centralized":
            result = solve_ptr(problem, settings)
        else:
            parts = []
            for g, offset in zip(guesses, offsets, strict=True):
                angle = mean_motion * t_f + offset  # coasting reference, then Δθ_i
                target = math.cos(angle) * r_hat0 + math.sin(angle) * np.cross(h_des, r_hat0)
                parts.append(solve_ptr(SatellitePhaseProblem(
                    x0_one, radius, r_min, r_max, vehicle, dry, g, target, h_des), settings))
            result = _combine(parts)
        if result.u is None:
            return result, problem, math.nan
        peak = np.max(np.linalg.norm(result.u.reshape(nodes, n, 3), axis=-1))
        return result, problem, float(peak / vehicle.thrust_max_N)

    result, problem, updates = minimum_time_iteration(solve_at, t_f, exponent=0.5)
    check = coast_t = coast_x = None
    spacing_err = e_max = math.nan
    propellant = np.full(n, math.nan)
    if result.x is not None:
        check = open_loop_check(problem.dynamics, x0, result.u, result.t_f,
                                vehicle.thrust_max_N, n_sat=n)
        x_f = check.x_nodes[-1]
        propellant = vehicle.wet_mass_kg - x_f.reshape(n, 7)[:, 6]
        coast_t, coast_x = _coast(problem, x_f)
        gaps = np.abs(spacing_history(coast_x, n, problem.h_des))
        spacing_err = float(np.degrees(np.max(np.abs(gaps - 2.0 * math.pi / n))))
        cx = coast_x.reshape(len(coast_x), n, 7)
        e_max = float(np.max(geo.eccentricity(cx[..., 0:3], cx[..., 3:6], MU)))
    return LeoPhasingResult(result, problem, n, result.t_f, propellant, spacing_err, e_max,
                            check, coast_t, coast_x, updates, time.perf_counter() - wall_start,
                            method)

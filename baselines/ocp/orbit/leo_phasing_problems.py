"""The fixed-t_f subproblems of the LEO constellation phasing (5.1)-(5.15): the stacked
N-satellite problem (``LeoPhasingProblem``, "centralized") and one satellite of the
separable form (``SatellitePhaseProblem``); the method, the minimum-time iteration, the
choices where the thesis is silent and the notation are in the ``leo_phasing`` module
docstring.
"""

from __future__ import annotations

import dataclasses
import math

import cvxpy as cp
import numpy as np

from baselines.ocp.orbit import constraints as oc
from baselines.ocp.orbit.blocks import (
    MU,
    ORBIT_PTR_SETTINGS,
    SIGMA_WEIGHT,
    THRUST_REGULARISATION,
    designer_scaling,
    set_thrust_parameters,
    thrust_bound_constraints,
)
from baselines.scp.engine import Guess, Reference
from baselines.scp.subproblem import SubproblemVariables
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbital import leo_jacobians, leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["PHASING_PTR_SETTINGS", "W_SPACING", "LeoPhasingProblem", "SatellitePhaseProblem"]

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

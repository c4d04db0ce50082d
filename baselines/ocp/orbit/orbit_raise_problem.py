"""The fixed-t_f subproblem of the minimum-time orbit transfer (4.12)-(4.33): minimum peak
thrust fraction σ under the dynamics, the altitude band, the mass floor and the terminal
circular-orbit conditions (the ``orbit_raise`` module docstring gives the method and the
choices where the thesis is silent).

Either direction: the band (4.16), mass floor (4.18) and terminal rows (4.19)-(4.21),
(4.31)-(4.32) are two-sided intervals |g - g_des| <= eps; only the thrust facets' fallback
direction (± t̂ where the reference thrust is ~0) depends on whether the orbit goes up
(``direction`` = +1) or down (-1).

Notation:
    x = [r (3), v (3), m] ECI [m, m/s, kg], u = T ECI [N] (C.117)-(C.118)
    z̄_f   scaled [r; v] at t_f; r0, v0 designer length and speed units (2.74)-(2.76)
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from baselines.ocp.orbit import constraints as oc
from baselines.ocp.orbit.blocks import (
    MU,
    SIGMA_WEIGHT,
    THRUST_REGULARISATION,
    designer_scaling,
    set_thrust_parameters,
    thrust_bound_constraints,
)
from baselines.ocp.orbit.guess import transfer_direction
from baselines.scp.engine import Guess, Reference
from baselines.scp.subproblem import SubproblemVariables
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbital import leo_jacobians, leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["TERMINAL_TOLERANCES", "MinTimeOrbitRaiseProblem"]

_EPS_R_M, _EPS_V_M_S, _EPS_A_M, _EPS_E = 50.0, 0.05, 50.0, 1e-3
#: eps_r [m], eps_vR = eps_vT [m/s], eps_a [m], eps_e [-] of the terminal rows.
TERMINAL_TOLERANCES = {"radius_m": _EPS_R_M, "speed_m_s": _EPS_V_M_S,
                       "semi_major_axis_m": _EPS_A_M, "eccentricity": _EPS_E}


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
        direction: +1 for a raise, -1 for a lowering (default: from x0 and the target);
            only the thrust facets' fallback direction uses it.
    """

    free_final_time = False
    nx, nu = 7, 3

    def __init__(self, x0, target_radius_m: float, vehicle: LowThrustSmallsat, perturbed: bool,
                 nodes: int, radius_min_m: float, radius_max_m: float, dry_mass_kg: float,
                 guess: Guess, direction: float | None = None) -> None:
        self.x0 = np.asarray(x0, dtype=np.float64)
        self.target_radius_m = float(target_radius_m)
        self.vehicle, self.perturbed, self.nodes = vehicle, bool(perturbed), int(nodes)
        self.radius_min_m, self.radius_max_m = float(radius_min_m), float(radius_max_m)
        self.dry_mass_kg = float(dry_mass_kg)
        self.guess = guess
        self.direction = (transfer_direction(self.x0, self.target_radius_m)
                          if direction is None else math.copysign(1.0, direction))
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
        set_thrust_parameters(p["thrust"], ref.u, r_ref, v_ref, self.vehicle.thrust_max_N,
                              self.direction)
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

"""Building blocks shared by the orbit subproblems (``orbit_raise``, ``leo_phasing``).

Designer scaling (2.74)-(2.78) of the [r, v, m] state, the PTR settings tuned on the thesis'
orbit raise, the weights of the peak-thrust objective, and the cone-free outer approximation
of ||T|| <= σ T_max (4.17), (5.6) about the previous iterate's thrust direction (see the
``orbit_raise`` module docstring for why it is cone-free).

Notation:
    x = [r (3), v (3), m] ECI [m, m/s, kg], u = T ECI [N] (C.117)-(C.118)
    r0, s0   designer units (2.74)-(2.75): initial radius [m], initial period [s]
    Ū = T / T_max   scaled thrust [-]; σ peak thrust fraction [-]
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from baselines.ocp.orbit import constraints as oc
from baselines.scp.engine import PTRSettings
from baselines.scp.subproblem import Scaling
from sc_envs.constants import MU_EARTH_M3_S2
from sc_envs.dynamics import orbit_geometry as geo

__all__ = [
    "MU",
    "ORBIT_PTR_SETTINGS",
    "SIGMA_WEIGHT",
    "THRUST_FACET_RINGS",
    "THRUST_REGULARISATION",
    "designer_scaling",
    "set_thrust_parameters",
    "thrust_bound_constraints",
    "thrust_facet_values",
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
#: Facet rings of the thrust polytope (see ``constraints.thrust_direction_facets``).
THRUST_FACET_RINGS = ((0.0, 1, 0.0), (10.0, 6, 0.0))
_N_FACETS = sum(count for _, count, _ in THRUST_FACET_RINGS)


def designer_scaling(x0: np.ndarray, thrust_max_N: float, n_sat: int = 1) -> Scaling:
    """Designer units (2.74)-(2.78) of the state [r, v, m] per satellite; thrust in T_max;
    time in s0 / 2π (one radian of the initial orbit)."""
    r0 = float(np.linalg.norm(x0[0:3]))
    s0 = 2.0 * math.pi * math.sqrt(r0**3 / MU)
    one = np.array([r0] * 3 + [r0 / s0] * 3 + [float(x0[6])])
    return Scaling(np.tile(one, n_sat), np.zeros(7 * n_sat), np.full(3 * n_sat, thrust_max_N),
                   np.zeros(3 * n_sat), s0 / (2.0 * math.pi))


def thrust_bound_constraints(u_bar: cp.Expression, nodes: int, name: str,
                             bound: cp.Expression | float = 1.0) -> tuple[list, dict]:
    """Cone-free ||T|| <= bound T_max on scaled thrusts (K, 3) (Ū = T / T_max).

    |Ū_j| <= bound and n_j · Ū <= bound for the facets n_j of
    ``constraints.thrust_direction_facets`` about the reference direction d_k
    (parameters, set with ``set_thrust_parameters``); ``bound`` may be a variable.

    Returns (constraints, {"facets": [...]}).
    """
    facets = [cp.Parameter((nodes, 3), name=f"{name}_facet{j}") for j in range(_N_FACETS)]
    cons = [cp.abs(u_bar) <= bound]
    cons += [cp.sum(cp.multiply(f, u_bar), axis=1) <= bound for f in facets]
    return cons, {"facets": facets}


def thrust_facet_values(thrust_ref: np.ndarray, r_ref: np.ndarray, v_ref: np.ndarray,
                        thrust_max_N: float, default_sign: float = 1.0) -> np.ndarray:
    """Facet normals (n_facets, K, 3) about the reference thrust direction d; where
    ||T̄|| < 1e-3 T_max, d = ``default_sign`` t̂ (+t̂ raises the orbit, -t̂ lowers it)."""
    norm = np.linalg.norm(thrust_ref, axis=-1, keepdims=True)
    fallback = math.copysign(1.0, default_sign) * geo.tangential_unit(r_ref, v_ref)
    direction = np.where(norm > 1e-3 * thrust_max_N, thrust_ref, fallback)
    facets = oc.thrust_direction_facets(direction, THRUST_FACET_RINGS)
    return np.moveaxis(facets, -2, 0)


def set_thrust_parameters(params: dict, thrust_ref, r_ref, v_ref, thrust_max_N,
                          default_sign: float = 1.0) -> None:
    """Set the facet parameters of ``thrust_bound_constraints`` (``thrust_facet_values``)."""
    facets = thrust_facet_values(thrust_ref, r_ref, v_ref, thrust_max_N, default_sign)
    for param, value in zip(params["facets"], facets, strict=True):
        param.value = value

"""Open-loop verification of a planned orbit manoeuvre (the check behind every orbit result).

The plan's FOH thrust, each node projected onto ||T|| <= T_max (the cone-free subproblem
bounds it only by an outer polytope, see ``blocks``), is propagated through the
nonlinear dynamics with DOP853 interval by interval; the altitude band, the terminal
elements and the node defects are measured on that propagation, not on the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from baselines.ocp.orbit.blocks import MU
from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo

__all__ = ["OpenLoopCheck", "open_loop_check"]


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


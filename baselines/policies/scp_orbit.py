"""SCP policies for ``OrbitRaise-v0``: the minimum-time transfer plan replayed in RTN, or
followed with element feedback and a terminal correction (``OrbitRaiseSCPPolicy``).

Either direction: an env task whose target lies below the start (a lowering) is planned
the same way (``solve_orbit_raise_from_problem`` thrusts against the velocity there), and
nothing below assumes a raise: the replay is the plan's own RTN thrust, the feedback acts
on signed deviations from the plan, and the trim law past t_f is symmetric in a - a_des.

Notation:
    T_RTN           thrust in the RTN frame (2.12)-(2.13) over T_max [-]
    a, e = (e_R, e_T)   osculating semi-major axis [m] and eccentricity vector in RTN [-]
    u               argument of latitude (2.30) [rad]; (e_x, e_y) the eccentricity vector
                    along the ascending node and 90 deg ahead of it in the orbit plane [-]
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from baselines.policies.scp import foh_step_average

__all__ = ["OrbitRaiseSCPPolicy"]

_FALLBACKS = ("zero", "heuristic")


def _in_plane(vectors_rtn_r, vectors_rtn_t, cos_u, sin_u):
    """RTN (R, T) components -> coordinates along (node, node + 90 deg) in the orbit plane."""
    return (vectors_rtn_r * cos_u - vectors_rtn_t * sin_u,
            vectors_rtn_r * sin_u + vectors_rtn_t * cos_u)


class OrbitRaiseSCPPolicy:
    """Minimum-time transfer plan (``baselines.ocp.orbit.orbit_raise``) for ``OrbitRaise-v0``.

    The plan's ECI thrust is expressed in the RTN frame of the plan's own state at each node,
    then averaged over each 300 s control step: held in RTN as the env does, it keeps its
    meaning when the env's along-track phase drifts from the plan's.

    ``track=False`` (``scp-openloop``): that replay, then zero thrust after t_f.
    ``track=True`` (``scp-lqr`` on this env; "plan + element feedback + terminal
    correction"): the replay plus the feedback of ``TangentialThrust`` on the deviation of
    the osculating a and eccentricity vector from the plan's at the same time (the e-vector
    compared in the orbit plane, through the argument of latitude of each), saturated to the
    unit ball; after t_f the ``TangentialThrust`` trim law takes a and e to the goal. Why not
    a TVLQR on the ECI state or periodic re-planning: the goal is on a, e and i only, and an
    ECI tracker would spend thrust on the along-track phase, which the task leaves free; one
    plan costs ~2 min at K ≈ 730 (measured), so re-planning every few steps is not credible
    inside an evaluation.

    Args:
        track: see above.
        accept_unconverged: use a plan that stopped at the iteration limit (its status is
            still recorded as ``planning_status``); default True.
        fallback: "zero" or "heuristic" (``TangentialThrust``) without a usable plan.
        planner_kwargs: passed to ``solve_orbit_raise_from_problem`` (e.g. ``nodes``).
    """

    def __init__(self, track: bool = False, accept_unconverged: bool = True,
                 fallback: str = "zero", planner_kwargs: dict | None = None) -> None:
        if fallback not in _FALLBACKS:
            raise ValueError(f"scp policy: fallback must be one of {_FALLBACKS}, "
                             f"got {fallback!r}")
        self.track, self.accept_unconverged = bool(track), bool(accept_unconverged)
        self.fallback, self.planner_kwargs = fallback, dict(planner_kwargs or {})
        self.episode_info: dict = {}
        self._problem = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        from baselines.ocp.orbit.orbit_raise import solve_orbit_raise_from_problem
        from baselines.policies.heuristics import TangentialThrust

        problem = env.unwrapped.reference_problem()
        self._problem, self._step, self._plan = problem, 0, None
        self._trim = TangentialThrust()
        self._trim.reset(env, seed)
        self.episode_info = {"planning_status": "", "planning_message": "",
                             "plan_final_time_s": math.nan, "plan_final_time_h": math.nan,
                             "plan_direction": ("raise" if problem.target_semi_major_axis_m
                                                >= np.linalg.norm(problem.initial_state[0:3])
                                                else "lowering"),
                             "planning_s": 0.0}
        start = time.perf_counter()
        try:
            result = solve_orbit_raise_from_problem(problem, **self.planner_kwargs)
        except Exception as exc:
            self._finish("error", f"{type(exc).__name__}: {exc}", start, failed=True)
            return
        scp = result.scp
        usable = scp.x is not None and (scp.converged or (
            self.accept_unconverged and scp.status == "max_iterations"))
        if not usable:
            self._finish(scp.status, scp.message, start, failed=True)
            return
        self._set_plan(np.asarray(scp.t), np.asarray(scp.x), np.asarray(scp.u))
        self.episode_info["plan_final_time_s"] = float(result.final_time_s)
        self.episode_info["plan_final_time_h"] = float(result.final_time_s) / 3600.0
        self._finish(scp.status, scp.message, start)

    def _finish(self, status: str, message: str, start: float, failed: bool = False) -> None:
        if failed:
            message = f"{message} (fallback: {self.fallback})"
        self.episode_info.update(planning_status=status, planning_message=message,
                                 planning_s=time.perf_counter() - start)

    def _set_plan(self, t, x, u) -> None:
        from sc_envs.dynamics import orbit_geometry as geo

        r, v = x[:, 0:3], x[:, 3:6]
        mu = self._problem.mu_m3_s2
        thrust_rtn = geo.to_rtn(u, r, v) / self._problem.vehicle.thrust_max_N
        e_rtn = geo.to_rtn(geo.eccentricity_vector(r, v, mu), r, v)
        h = np.cross(r, v)
        node = np.stack([-h[:, 1], h[:, 0], np.zeros(len(h))], axis=1)
        node_norm = np.linalg.norm(node, axis=1, keepdims=True)
        node = np.where(node_norm > 1e-11 * np.linalg.norm(h, axis=1, keepdims=True),
                        node / np.maximum(node_norm, 1e-300), np.array([1.0, 0.0, 0.0]))
        r_unit = r / np.linalg.norm(r, axis=1, keepdims=True)
        cos_u = np.sum(node * r_unit, axis=1)
        sin_u = np.sum(np.cross(node, r_unit) * (h / np.linalg.norm(h, axis=1,
                                                                     keepdims=True)), axis=1)
        e_x, e_y = _in_plane(e_rtn[:, 0], e_rtn[:, 1], cos_u, sin_u)
        self._plan = {"t": t, "thrust_rtn": thrust_rtn,
                      "a": geo.semi_major_axis(r, v, mu), "e_x": e_x, "e_y": e_y}

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self._problem is None:
            raise RuntimeError("scp policy: predict called before reset(env)")
        j = self._step
        self._step += 1
        step_s = self._problem.control_step_s
        if self._plan is None:
            if self.fallback == "heuristic":
                return self._trim.predict(observation, state)
            return np.zeros(3, dtype=np.float32), state
        plan, t = self._plan, j * step_s
        if t >= plan["t"][-1]:
            if not self.track:
                return np.zeros(3, dtype=np.float32), state
            self._trim.trimming = True  # past the plan: trim a and e to the goal
            return self._trim.predict(observation, state)
        thrust = foh_step_average(plan["t"], plan["thrust_rtn"], t, step_s)
        if self.track:
            thrust = thrust + self._element_feedback(np.asarray(observation, np.float64), t)
        norm = float(np.linalg.norm(thrust))
        if norm > 1.0:
            thrust = thrust / norm
        return thrust.astype(np.float32), state

    def _element_feedback(self, obs: np.ndarray, t: float) -> np.ndarray:
        """``TangentialThrust`` trim law on (a - a_plan(t), e - e_plan(t)), RTN, unitless."""
        plan, trim = self._plan, self._trim
        a_dev = obs[0] * 500e3 + self._problem.target_semi_major_axis_m - np.interp(
            t, plan["t"], plan["a"])
        cos_u, sin_u = obs[7], obs[8]
        e_x, e_y = _in_plane(obs[1] * 0.01, obs[2] * 0.01, cos_u, sin_u)
        dx = e_x - np.interp(t, plan["t"], plan["e_x"])
        dy = e_y - np.interp(t, plan["t"], plan["e_y"])
        de_r, de_t = dx * cos_u + dy * sin_u, -dx * sin_u + dy * cos_u
        return np.array([trim.k_e * de_t, -2.0 * trim.k_e * de_r - trim.k_a_per_m * a_dev, 0.0])

"""SCP-based policies: plan the episode at ``reset``, then replay (open loop) or track (TVLQR).

``scp-openloop`` replays the planned input at the env's control steps: the plan's input is
first-order hold (FOH) between its nodes, the env holds an action over each step (ZOH), so
the action of step j is the plan's input averaged over [t_j, t_j + Δt] (the ZOH input with
the same impulse per step), and zero once the plan has ended (t > t_f).

``scp-lqr`` adds the TVLQR feedback of App. B.4 (``baselines.control.lqr``) designed on the env's
control grid t_j = j Δt. Its reference is what the env does under that step-averaged input:
ū_j the step averages, x̄_j their exact (``solve_ivp``) propagation from x_0, so the nominal
feedback is zero and only real deviations are fed back; beyond the last planned step the
reference holds the target at rest for ``hold_steps`` steps, after which the last gain keeps
regulating the final state. (A first version tracked the plan's continuous trajectory
sampled at t_j: the feedback then fought the O(Δt) offset between the FOH plan and its ZOH
replay on saturated torques and arrived later than open loop on a 105 deg slew.) The tracker
reads the float64 state through ``env.unwrapped.physical_state()`` (a documented public
method of ``Slew-v0``). The reference ignores the env's wheel clip at ±ρ_max (the plan
bounds |ρ_r| at its nodes only). The orbit raise is in ``scp_orbit``
(``OrbitRaiseSCPPolicy``: RTN replay, element feedback, terminal correction).

A planning failure (an exception, or a solver status other than "converged"; the orbit
raise may accept "max_iterations") is recorded in
``episode_info`` (``planning_status``, ``planning_message``) and the policy falls back to
``fallback``: "zero" (no torque, the default: a failed plan then shows as a failed episode)
or "heuristic" (``EigenaxisPD``).

Notation:
    t_k, u_k        plan node times [s] and inputs (wheel torques [N m]); t_f = t_K
    Δt, t_j = j Δt  env control step and grid [s]
    x̄_j, ū_j, K_j   tracking reference on the grid and TVLQR gains
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from baselines.policies.heuristics import EigenaxisPD

__all__ = [
    "PointingSCPPolicy",
    "SlewSCPPolicy",
    "design_zoh_tracker",
    "foh_integral",
    "foh_sample",
    "foh_step_average",
]

_FALLBACKS = ("zero", "heuristic")


def foh_integral(t_nodes, u_nodes, t) -> np.ndarray:
    """∫_{t_0}^{t} u(s) ds of the FOH input through (t_k, u_k), zero outside [t_0, t_K].

    Args:
        t_nodes: increasing node times (K,) [s]; u_nodes: inputs (K, m).
        t: upper limits, scalar or (n,) [s].

    Returns:
        Integral, shape (m,) or (n, m) [input unit × s].
    """
    t_nodes = np.asarray(t_nodes, dtype=np.float64)
    u_nodes = np.asarray(u_nodes, dtype=np.float64)
    dt = np.diff(t_nodes)
    cumulative = np.concatenate([np.zeros((1, u_nodes.shape[1])),
                                 np.cumsum(0.5 * dt[:, None] * (u_nodes[1:] + u_nodes[:-1]),
                                           axis=0)])
    t_arr = np.clip(np.atleast_1d(np.asarray(t, dtype=np.float64)), t_nodes[0], t_nodes[-1])
    k = np.clip(np.searchsorted(t_nodes, t_arr, side="right") - 1, 0, t_nodes.size - 2)
    s = (t_arr - t_nodes[k])[:, None]
    slope = (u_nodes[k + 1] - u_nodes[k]) / dt[k][:, None]
    out = cumulative[k] + u_nodes[k] * s + 0.5 * slope * s * s
    return out[0] if np.ndim(t) == 0 else out


def foh_step_average(t_nodes, u_nodes, t_start, step_s: float) -> np.ndarray:
    """Mean of the FOH input over [t_start, t_start + step_s] (zero beyond the plan) [u]."""
    ends = foh_integral(t_nodes, u_nodes, np.array([t_start, t_start + step_s]))
    return (ends[1] - ends[0]) / step_s


def foh_sample(t_nodes, u_nodes, t) -> np.ndarray:
    """FOH input at times t (n,), zero outside [t_0, t_K]; shape (n, m)."""
    t = np.asarray(t, dtype=np.float64)
    u = np.stack([np.interp(t, t_nodes, u_nodes[:, i]) for i in range(u_nodes.shape[1])], axis=1)
    u[(t < t_nodes[0]) | (t > t_nodes[-1])] = 0.0
    return u


def design_zoh_tracker(t_nodes, x0, u_nodes, vehicle, step_s: float, hold_state=None,
                       hold_steps: int = 0, weights=None, observation_nodes=None):
    """TVLQR along the env's replay of an FOH plan, on the control grid t_j = j Δt.

    ū_j = ``foh_step_average`` of the plan over step j (j < n = ceil(t_f / Δt)); x̄_j the
    exact propagation of those ZOH inputs from x_0 (``solve_ivp``, tight tolerance); then,
    if given, ``hold_steps`` grid points at ``hold_state`` with ū = 0.

    Args:
        t_nodes (K,), u_nodes (K, n_r): plan [s], [N m]; x0: initial state (11,).
        vehicle: design vehicle; step_s: Δt [s].
        hold_state: state held after the plan (11,), or None; hold_steps: its grid points.
        weights: ``TVLQRWeights`` or None; observation_nodes: boolean mask on the grid of
            (B.32)'s observation nodes (length n + 1 + hold_steps), or None.

    Returns:
        (x̄ (N, 11), ū (N, n_r), ``TVLQRGains``) with N = n + 1 + hold_steps.
    """
    from baselines.control.lqr import design_tvlqr
    from sc_envs.dynamics.attitude import gyrostat_rhs
    from sc_envs.dynamics.integrators import propagate

    n_plan = math.ceil(float(t_nodes[-1]) / step_s - 1e-9)
    hold_steps = hold_steps if hold_state is not None else 0
    n_ref = n_plan + 1 + hold_steps
    t_grid = step_s * np.arange(n_ref)
    u_ref = np.zeros((n_ref, u_nodes.shape[1]))
    x_ref = np.empty((n_ref, len(x0)))
    x_ref[0] = x0

    def rhs(x, u):
        return gyrostat_rhs(x, u, vehicle)

    for j in range(n_plan):
        u_ref[j] = foh_step_average(t_nodes, u_nodes, t_grid[j], step_s)
        sol = propagate(rhs, x_ref[j], (t_grid[j], t_grid[j + 1]), lambda t, u=u_ref[j]: u,
                        t_eval=t_grid[j + 1:j + 2])
        x_ref[j + 1] = sol.y[:, -1]
    if hold_steps:
        x_ref[n_plan + 1:] = hold_state
    gains = design_tvlqr(t_grid, x_ref, u_ref, vehicle, weights, observation_nodes)
    return x_ref, u_ref, gains


class _AttitudePlanPolicy:
    """Plan at ``reset`` (``_solve``), then replay or TVLQR-track it; see the module docstring.

    Subclasses give ``_solve(problem) -> (status, message, plan (t, x, u) or None, t_f)``
    and ``_tracker_args(problem, plan) -> (hold_state, hold_steps, observation mask)``.
    """

    def __init__(self, track: bool = False, fallback: str = "zero", weights=None,
                 solver: str | None = None) -> None:
        if fallback not in _FALLBACKS:
            raise ValueError(f"scp policy: fallback must be one of {_FALLBACKS}, "
                             f"got {fallback!r}")
        self.track, self.fallback, self.weights, self.solver = bool(track), fallback, weights, \
            solver
        self.episode_info: dict = {}
        self._env = None

    def reset(self, env: Any, seed: int | None = None) -> None:
        self._env = env.unwrapped
        problem = self._env.reference_problem()
        self.vehicle, self.step_s = problem.vehicle, problem.control_step_s
        self._step, self._plan, self._fallback_policy = 0, None, None
        self.episode_info = {"planning_status": "", "planning_message": "",
                             "plan_final_time_s": math.nan, "planning_s": 0.0}
        start = time.perf_counter()
        try:
            status, message, plan, t_f = self._solve(problem)
            self.episode_info["plan_final_time_s"] = float(t_f)
            if plan is not None and self.track:
                hold_state, hold_steps, mask = self._tracker_args(problem, plan)
                self._x_ref, self._u_ref, self._gains = design_zoh_tracker(
                    plan[0], plan[1][0], plan[2], self.vehicle, self.step_s, hold_state,
                    hold_steps, self.weights, mask)
        except Exception as exc:  # a planner bug must not stop the evaluation
            status, message, plan = "error", f"{type(exc).__name__}: {exc}", None
        if plan is None and status != "trivial":
            message = f"{message} (fallback: {self.fallback})"
            if self.fallback == "heuristic":
                self._fallback_policy = EigenaxisPD()
                self._fallback_policy.reset(env, seed)
        self._plan = plan
        self.episode_info.update(planning_status=status, planning_message=message,
                                 planning_s=time.perf_counter() - start)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self._env is None:
            raise RuntimeError("scp policy: predict called before reset(env)")
        j = self._step
        self._step += 1
        if self._plan is None:
            if self._fallback_policy is not None:
                return self._fallback_policy.predict(observation, state)
            return np.zeros(self.vehicle.n_wheels, dtype=np.float32), state
        t_nodes, _, u_nodes = self._plan
        if self.track:
            from baselines.control.lqr import feedback_torque, limit_wheel_torque

            x = self._env.physical_state()
            last = self._x_ref.shape[0] - 1
            k = min(j, last - 1)
            tau = self._u_ref[min(j, last)] + feedback_torque(k, x, self._x_ref[min(j, last)],
                                                              self._gains)
            tau = limit_wheel_torque(tau, x[7:], self.vehicle)
        else:
            tau = foh_step_average(t_nodes, u_nodes, j * self.step_s, self.step_s)
        action = np.clip(tau / self.vehicle.wheel_torque_max_Nm, -1.0, 1.0)
        return action.astype(np.float32), state


class SlewSCPPolicy(_AttitudePlanPolicy):
    """Minimum-time slew plan (``baselines.ocp.slew.solve``) replayed open loop or tracked by TVLQR.

    Args:
        track: False for ``scp-openloop``, True for ``scp-lqr``.
        nodes: K of the plan (default 30, as Table 3.3).
        solver: "QOCO" or "CLARABEL" (None: the planner's default).
        hold_steps: steps of the held final reference (target at rest) after the plan.
        fallback: "zero" or "heuristic" after a planning failure.
        weights: ``baselines.control.lqr.TVLQRWeights`` (None: its defaults).
        momentum_margin: plan with the wheel momentum bound reduced by this fraction. The
            planner bounds momentum only at its nodes (between them the FOH plan exceeds
            it by up to ~1.6 %), while the env saturates a wheel exactly at the bound; on a
            momentum-limited slew an unmargined plan drives wheels into saturation and the
            tracker loses seconds (Slew-v0 seed 9: 37.5 s against a 32.19 s plan; with the
            default 2 % margin 33.0 s). Measured on seeds 0-9: 1 % leaves seed 9 outside
            3 % + one step of the unmargined minimum time, 2 % brings all ten inside.
    """

    def __init__(self, track: bool = False, nodes: int = 30, solver: str | None = None,
                 hold_steps: int = 20, fallback: str = "zero", weights=None,
                 momentum_margin: float = 0.02) -> None:
        super().__init__(track, fallback, weights, solver)
        if not 0.0 <= momentum_margin < 1.0:
            raise ValueError(f"scp policy: momentum_margin must be in [0, 1), "
                             f"got {momentum_margin!r}")
        self.momentum_margin = float(momentum_margin)
        if int(nodes) != nodes or nodes < 3:
            raise ValueError(f"scp policy: nodes must be an integer >= 3, got {nodes!r}")
        if int(hold_steps) != hold_steps or hold_steps < 1:
            raise ValueError(f"scp policy: hold_steps must be an integer >= 1, "
                             f"got {hold_steps!r}")
        self.nodes, self.hold_steps = int(nodes), int(hold_steps)

    def _solve(self, problem):
        from baselines.ocp.slew.solve import solve_min_time_slew

        if problem.target_angle_rad <= problem.attitude_tol_rad:
            return "trivial", "target within the attitude tolerance: no slew", None, 0.0
        bound = self.vehicle.wheel_momentum_max_Nms * (1.0 - self.momentum_margin)
        planning_vehicle = dataclasses.replace(self.vehicle, wheel_momentum_max_Nms=bound)
        result = solve_min_time_slew(problem.target_axis, math.degrees(problem.target_angle_rad),
                                     vehicle=planning_vehicle, nodes=self.nodes,
                                     solver=self.solver)
        scp = result.scp
        plan = (np.asarray(scp.t), np.asarray(scp.x), np.asarray(scp.u)) \
            if scp.converged and scp.x is not None else None
        return scp.status, scp.message, plan, result.final_time_s

    def _tracker_args(self, problem, plan):
        final = plan[1][-1].copy()
        final[4:7] = 0.0  # at rest on the target
        return final, self.hold_steps, None


class PointingSCPPolicy(_AttitudePlanPolicy):
    """Minimum-effort multi-target pointing plan (``baselines.ocp.pointing.solve``, (3.14)-(3.28))
    on the env's node grid, replayed or tracked (TVLQR with α-weighted observation nodes
    (B.32)) for ``MultiTargetPointing-v0``.

    The plan uses the episode's nominal vehicle, x_0, node targets and weights (γ, ρ,
    ``gamma_on``) from ``reference_problem()``; the window t_f is its last node.

    Args:
        track: False for ``scp-openloop``, True for ``scp-lqr``.
        accept_unconverged: use a plan stopped at the iteration limit (default True; the
            status is still recorded).
        fallback: "zero" or "heuristic" (``EigenaxisPD`` on the upcoming target).
        weights: ``TVLQRWeights`` (None: its defaults).
        planner_kwargs: more ``solve_pointing`` arguments (e.g. ``formulation``).
    """

    def __init__(self, track: bool = False, accept_unconverged: bool = True,
                 fallback: str = "zero", weights=None, planner_kwargs: dict | None = None
                 ) -> None:
        super().__init__(track, fallback, weights)
        self.accept_unconverged = bool(accept_unconverged)
        self.planner_kwargs = dict(planner_kwargs or {})

    def _solve(self, problem):
        from baselines.ocp.pointing.solve import solve_pointing

        times = np.asarray(problem.node_times_s)
        result = solve_pointing(targets=problem.node_targets, x_initial=problem.initial_state,
                                t_f_s=float(times[-1]), nodes=times.size, vehicle=self.vehicle,
                                gamma=problem.gamma, rho=problem.rho, gamma_on=problem.gamma_on,
                                **self.planner_kwargs)
        scp = result.scp
        usable = scp.x is not None and (scp.converged or (
            self.accept_unconverged and scp.status == "max_iterations"))
        plan = (np.asarray(scp.t), np.asarray(scp.x), np.asarray(scp.u)) if usable else None
        return scp.status, scp.message, plan, float(times[-1])

    def _tracker_args(self, problem, plan):
        return None, 0, np.asarray(problem.node_targets.q_mask, dtype=bool)

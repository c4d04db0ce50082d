"""Minimum-Effort Multi-Target Pointing OCP of a reaction-wheel gyrostat, implements (3.14)-(3.28).

Given a schedule {t_k, q̄_k, ω̄_k}, k ∈ 𝕂, plan wheel torques on K nodes over a fixed t_f that
pass the attitude through every scheduled pointing attitude, with zero body rate at and next
to each observation, at minimum effort. Solved with the PTR engine (``baselines.scp.engine``).

Penalty formulation (3.14), written in the designer units (2.84)-(2.93) of attitude problems,
with (w_q, w_ω) = (γ, 1) by default (see below):

    minimise  w_q Σ_{k∈𝕂_q} ||q̄_k^+ ⊗ q_k - q^I||_2 + w_ω Σ_{k∈𝕂_ω} ||ω_k - ω̄_k||_2
              + ρ (t_f / (K-1)) Σ_k w_k ||τ̄_k||²                      (3.23)-(3.24)

with trapezoid weights w_k (1/2 at both ends). ``constraint`` formulation: the two error sums
become the bounds (3.25)-(3.26) at every target node. Optional: slew-rate bound (3.18), ADCS
power (3.27) and energy (3.28) bounds, linearised as in ``_power_constraints``.

What we found about γ and ρ (Table 3.2: γ = 1e5, ρ = 1), measured on the default scenario:
    * Designer units rescale only the torque here (τ̄ = τ / τ_r0, τ_r0 = m r_0² / s_0² =
      110 N m; ω_0 = 1/s_0 = 1 rad/s), so ρ weighs ∫||τ̄||² dt = ∫||τ||² dt / 12100, ~3e-4
      for the plan: negligible, and the torques saturate "bang-bang" as the thesis remarks
      (Fig. 3.18). With ρ on ∫||τ||² in SI (``effort_units="SI"``) the plan no longer
      saturates (max 0.053 N m) and uses 77 J instead of 272 J: not the thesis' behaviour.
    * Read literally, γ weighs the *rate* error. The schedule asks for zero rate at every
      node between observations 2 s apart, so any motion costs γ|ω| ~ 1e3 against attitude
      errors ~1e-2: the minimiser stays nearly still and q_e^max is 0.028 (first minute,
      K = 61) to 0.042 (K = 121), far from Table 3.5's 0.0079 (``gamma_on="rate"``).
      With γ on the *attitude* term (``gamma_on="attitude"``, the default) the attitude
      penalty is exact (q_e ~ 1e-7) and the rate errors are those the pointing motion needs,
      ~0.01 rad/s; Table 3.5's 0.81 / 0.20 only make sense in deg/s (0.014 / 0.0035 rad/s;
      the wheels cannot spin the body to 0.8 rad/s).

Choices where the thesis is silent:
    * q_initial is the nadir pointing frame at t_0 (the attitude the scheduler starts from);
      ω_initial = 0, ρ_r,initial = 0. The terminal conditions (3.22) are left free: the
      thesis gives no q_final or ω_final for this problem.
    * Each q̄_k is sign-aligned with its predecessor (q and -q are one attitude, but the
      penalty's 2-norm is not sign-invariant), starting from q_initial.
    * Target data enter through parameters on the error variables' defining equalities,
      e_k = m_k (L(q̄_k^+) q_k - q^I), with m_k the target mask, so cones act on variables
      only and instances of one shape (K, t_f, weights, options) share one compiled
      subproblem. cvxpy's DPP compile of these cones is made affordable by
      ``soc_restructure_by_row_permutation`` (K = 121: 34.6 s and 6.7 GB without it, 0.8 s
      and 0.16 GB with it; K = 601: 2-4 s, 0.25 GB).
    * Initial guess. The thesis' (slerp attitudes at zero rate, ``initial_rates="zero"``)
      violates the dynamics by up to 1.8e-2 a step, so its first subproblem leans on the
      virtual controls; with the engine's objective scaling it converges (default scenario:
      4 PTR iterations; 40 of 40 seeded random tasks, 3-6 iterations). The default,
      ``"slerp"``, gives the guess the slerp's own body rates (kinematically consistent,
      (2.69)) and converges in 2-3 iterations (40 of 40 random tasks) to plans that meet the
      same Table 3.5 tolerances in fewer iterations, and is what ``solve pointing`` and
      the ``scp-*`` policies use. The plans cost the same (J 2.30 on the thesis' pass), but
      the env scores how the plan replays under a zero-order hold of its step-averaged
      inputs: on the nominal plant that replay scores 15-80 % worse on (3.14) than the
      zero-rate guess's plan (4 tasks measured), under the thesis' inertia mismatch 27 %
      better (CHANGELOG.md).

Notation:
    x = [q (4), ω (3), ρ_r (n_r)], u = τ_r (n_r)      state and input (3.1)-(3.2)
    𝕂_q, 𝕂_ω      nodes with an attitude / rate target (``NodeTargets`` masks)
    L(p)          left-multiplication matrix, p ⊗ q = L(p) q (2.61)
    e_k (4), f_k (3)   attitude and rate error variables [-], [rad/s]
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from baselines.ocp.adcs_power import update_wheel_power, wheel_power_constraints
from baselines.ocp.pointing.task import (
    PointingResult,
    PointingTask,
    nadir_attitude_quat,
    schedule_metrics,
    task_from_schedule,
)
from baselines.scp.cvxpy_compile import soc_restructure_by_row_permutation
from baselines.scp.engine import Guess, PTRSettings, Reference, solve_ptr
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.dynamics.attitude import (
    OMEGA_SLICE,
    RHO_START,
    adcs_energy_J,
    adcs_power_W,
    gyrostat_jacobians,
    gyrostat_rhs,
)
from sc_envs.dynamics.quaternion import (
    QUAT_IDENTITY,
    error_quaternion,
    error_to_rotation_vector,
    quat_canonical,
    quat_conjugate,
    quat_left_matrix,
    quat_multiply,
    quat_to_rotation_matrix,
    slerp,
)
from sc_envs.scenarios.earth_observation import EarthObservationPass
from sc_envs.scenarios.pointing_schedule import (
    NodeTargets,
    ScheduleOptions,
    build_schedule,
)
from sc_envs.spacecraft import AgileImager

__all__ = [
    "POINTING_SETTINGS",
    "PointingProblem",
    "PointingResult",
    "PointingTask",
    "designer_scaling",
    "nadir_attitude_quat",
    "schedule_metrics",
    "solve_pointing",
    "task_from_schedule",
    "trapezoid_weights",
]

#: Table 3.3, Min-Error Mult-Pt row (N_max 20, w_vc 1e5, w_tr 1e-1, ε_vc 1e-3), with ε_tr
#: tightened from 1e-4 to 1e-5: at 1e-4 the slerp-rate guess stops after 2 iterations with a
#: last step (J_tr 9e-5) whose second-order dynamics error, accumulated over the 600 s
#: window, leaves an open-loop defect of 4.5e-3 (quaternion error); at 1e-5 it takes 4
#: iterations, the defect is 4.7e-6 and the plan uses 211 J instead of 212 J (default
#: scenario, measured). Solver tolerances are the engine's (derived from ε_vc and the
#: objective scale 1/γ, see ``PTRSettings``): with the objective scaled, the exact attitude
#: penalty's cones at their apex need neither loosened tolerances nor an early hand-over.
POINTING_SETTINGS = PTRSettings(max_iterations=20, w_vc=1e5, w_tr=1e-1, eps_vc=1e-3,
                                eps_tr=1e-5)
_FORMULATIONS = ("penalty", "constraint")
_GAMMA_ON = ("attitude", "rate")


def designer_scaling(vehicle: AgileImager) -> Scaling:
    """Designer units of attitude problems (2.84)-(2.93): r_0 = 1 m, s_0 = 1 s, m_0 = m, so
    q̄ = q, ω̄ = ω [rad/s], ρ̄_r = ρ_r / (m r_0²/s_0), τ̄_r = τ_r / (m r_0²/s_0²)."""
    n_r, m0 = vehicle.n_wheels, vehicle.mass_kg
    x_scale = np.concatenate([np.ones(7), np.full(n_r, m0)])
    return Scaling(x_scale, np.zeros(7 + n_r), np.full(n_r, m0), np.zeros(n_r), 1.0)


def trapezoid_weights(n_nodes: int) -> np.ndarray:
    """w_k of (3.24): 1 inside, 1/2 at both ends (times t_f / (K-1) for the integral)."""
    w = np.ones(n_nodes)
    w[[0, -1]] = 0.5
    return w


class PointingProblem:
    """``SCPProblem`` of the Minimum-Effort Multi-Target Pointing OCP (3.14)-(3.28).

    Args:
        vehicle: gyrostat parameters (Table 3.1 by default).
        task: ``PointingTask`` (targets, initial state, t_f).
        formulation: "penalty" (3.14) or "constraint" (3.25)-(3.26).
        gamma: γ of (3.14) [-] (Table 3.2: 1e5); see ``gamma_on``.
        rho: ρ of (3.14), on the designer-unit torque integral (Table 3.2: 1).
        gamma_on: "attitude" (γ weighs the quaternion error, rate error weight 1; the reading
            that reproduces Table 3.5, see the module docstring) or "rate" (literal (3.14)).
        eps_q, eps_omega_rad_s: tolerances ε_q [-], ε_ω [rad/s] of the constraint formulation.
        omega_max_rad_s: slew-rate bound (3.18) at the nodes [rad/s], or None.
        power_max_W, energy_max_J: ADCS bounds (3.27)-(3.28) [W], [J], or None.
        effort_units: "designer" (ρ on ∫||τ_r / τ_r0||² dt, the thesis' scaled units) or
            "SI" (ρ on ∫||τ_r||² dt [N² m² s], 12100 times heavier for the 110 kg imager).
        initial_rates: body rates of the initial guess, "slerp" (default) or "zero" (the
            thesis' guess); see ``initial_guess`` and the module docstring.
    """

    free_final_time = False

    def __init__(self, vehicle: AgileImager, task: PointingTask, *,
                 formulation: str = "penalty", gamma: float = 1e5, rho: float = 1.0,
                 gamma_on: str = "attitude", eps_q: float = 0.01,
                 eps_omega_rad_s: float = 0.02, omega_max_rad_s: float | None = None,
                 power_max_W: float | None = None, energy_max_J: float | None = None,
                 effort_units: str = "designer", initial_rates: str = "slerp") -> None:
        if formulation not in _FORMULATIONS:
            raise ValueError(f"PointingProblem: formulation must be one of {_FORMULATIONS}, "
                             f"got {formulation!r}")
        if effort_units not in ("designer", "SI"):
            raise ValueError(f"PointingProblem: effort_units must be 'designer' or 'SI', "
                             f"got {effort_units!r}")
        if initial_rates not in ("zero", "slerp"):
            raise ValueError(f"PointingProblem: initial_rates must be 'zero' or 'slerp', "
                             f"got {initial_rates!r}")
        if gamma_on not in _GAMMA_ON:
            raise ValueError(f"PointingProblem: gamma_on must be one of {_GAMMA_ON}, "
                             f"got {gamma_on!r}")
        for name, value in (("gamma", gamma), ("eps_q", eps_q),
                            ("eps_omega_rad_s", eps_omega_rad_s)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PointingProblem: {name} must be positive, got {value!r}")
        if not (np.isfinite(rho) and rho >= 0):
            raise ValueError(f"PointingProblem: rho must be >= 0, got {rho!r}")
        for name, value in (("omega_max_rad_s", omega_max_rad_s), ("power_max_W", power_max_W),
                            ("energy_max_J", energy_max_J)):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"PointingProblem: {name} must be positive, got {value!r}")
        if task.x_initial.shape != (7 + vehicle.n_wheels,):
            raise ValueError(f"PointingProblem: x_initial has shape {task.x_initial.shape}, "
                             f"expected ({7 + vehicle.n_wheels},)")
        self.vehicle, self.task = vehicle, task
        self.formulation, self.gamma, self.rho, self.gamma_on = formulation, gamma, rho, gamma_on
        self.eps_q, self.eps_omega_rad_s = float(eps_q), float(eps_omega_rad_s)
        self.omega_max_rad_s = omega_max_rad_s
        self.power_max_W, self.energy_max_J = power_max_W, energy_max_J
        self.effort_units, self.initial_rates = effort_units, initial_rates
        self.nodes = task.nodes
        self.nu = vehicle.n_wheels
        self.nx = RHO_START + self.nu
        self.scaling = designer_scaling(vehicle)

    @property
    def objective_weight(self) -> float:
        """Largest weight of the objective (3.14): the engine divides the subproblem's
        objective by it (``PTRSettings.objective_scale``)."""
        return max(self.attitude_weight, self.rate_weight, self.rho)

    @property
    def attitude_weight(self) -> float:
        return self.gamma if self.gamma_on == "attitude" else 1.0

    @property
    def rate_weight(self) -> float:
        return 1.0 if self.gamma_on == "attitude" else self.gamma

    def dynamics(self, x, u):
        return gyrostat_rhs(x, u, self.vehicle)

    def jacobians(self, x, u):
        return gyrostat_jacobians(x, u, self.vehicle)

    def cache_key(self) -> tuple:
        v = self.vehicle
        return (v.mass_kg, v.wheel_momentum_max_Nms, v.wheel_torque_max_Nm, self.formulation,
                self.attitude_weight, self.rate_weight, self.rho, self.task.t_f_s,
                self.omega_max_rad_s, self.power_max_W is not None,
                self.energy_max_J is not None, self.effort_units)

    def build(self, v: SubproblemVariables, chunk_nodes: int = 50):
        s, veh, n_nodes = self.scaling, self.vehicle, self.nodes
        x_initial = cp.Parameter(self.nx, name="x_initial_bar")
        q_err = cp.Variable((n_nodes, 4), name="attitude_error")
        w_err = cp.Variable((n_nodes, 3), name="rate_error")
        handles: dict = {"x_initial": x_initial, "q_chunks": [], "w_chunks": []}
        constraints = [
            v.x[0, :] == x_initial,                                                   # (3.21)
            cp.abs(v.x[:, RHO_START:]) <= veh.wheel_momentum_max_Nms / s.x_scale[RHO_START],
            cp.abs(v.u) <= veh.wheel_torque_max_Nm / s.u_scale[0],              # (3.19)-(3.20)
        ]
        # e_k = m_k L(q̄_k^+) q_k - m_k q^I and f_k = m_k ω_k - m_k ω̄_k, in node chunks: the
        # parameters sit in equalities, the cones below act on the error variables only.
        for a in range(0, n_nodes, chunk_nodes):
            b = min(a + chunk_nodes, n_nodes)
            n = b - a
            cols = [cp.Parameter((n, 4)) for _ in range(4)]
            q_off, w_gain, w_off = cp.Parameter((n, 4)), cp.Parameter((n, 3)), cp.Parameter((n, 3))
            q_phys = v.x_physical(slice(a, b), slice(0, 4))
            rhs = -q_off
            for j in range(4):
                rhs = rhs + cp.multiply(cols[j], q_phys[:, j:j + 1])
            constraints += [q_err[a:b] == rhs,
                            w_err[a:b] == cp.multiply(w_gain, v.x_physical(slice(a, b),
                                                                           OMEGA_SLICE)) - w_off]
            handles["q_chunks"].append((a, b, cols, q_off))
            handles["w_chunks"].append((a, b, w_gain, w_off))
        q_norms = cp.norm(q_err, 2, axis=1)
        w_norms = cp.norm(w_err, 2, axis=1)
        if self.formulation == "penalty":                                            # (3.14)
            objective = self.attitude_weight * cp.sum(q_norms) + self.rate_weight * cp.sum(w_norms)
        else:                                                                 # (3.25)-(3.26)
            constraints += [q_norms <= self.eps_q, w_norms <= self.eps_omega_rad_s]
            objective = 0.0
        weights = trapezoid_weights(n_nodes) * self.task.t_f_s / (n_nodes - 1)
        if self.rho > 0:                                                      # (3.23)-(3.24)
            # ∫||τ̄||² dt in designer units; ``effort_units="SI"`` weighs ∫||τ||² [N² m² s].
            tau_unit = veh.mass_kg if self.effort_units == "designer" else 1.0  # τ_r0 [N m]
            objective = objective + self.rho * cp.sum_squares(
                cp.multiply((s.u_scale / tau_unit)[None, :] * np.sqrt(weights)[:, None], v.u))
        if self.omega_max_rad_s is not None:                                         # (3.18)
            constraints.append(cp.norm(v.x[:, OMEGA_SLICE], 2, axis=1)
                               <= self.omega_max_rad_s / s.x_scale[OMEGA_SLICE][0])
        if self.power_max_W is not None or self.energy_max_J is not None:
            constraints += self._power_constraints(v, handles, weights)
        return objective, constraints, handles

    def _power_constraints(self, v: SubproblemVariables, handles: dict, weights) -> list:
        """Linearised (3.27)-(3.28) with t_f fixed, (2.118) and (2.123).

        Each wheel's power |τ_i ρ_i| / J_r is bounded by a slack p_i >= |b̃_i| / J_r, where
        b̃ = τ̄ ρ + ρ̄ τ - τ̄ ρ̄ is the first-order expansion of τ_i ρ_i about the reference;
        at a converged solution (zero trust-region step) b̃ = τ ρ. The energy is the
        trapezoid sum (t_f / (K-1)) Σ_k w_k Σ_i p_ki, linear because t_f is fixed.
        """
        n_nodes = self.nodes
        constraints, node_power = wheel_power_constraints(v, n_nodes, self.nu, handles)
        if self.power_max_W is not None:
            handles["power_max"] = cp.Parameter(nonneg=True, name="power_max_W")
            constraints.append(node_power <= handles["power_max"])                     # (3.27)
        if self.energy_max_J is not None:
            handles["energy_max"] = cp.Parameter(nonneg=True, name="energy_max_J")
            constraints.append(weights @ node_power <= handles["energy_max"])          # (3.28)
        return constraints

    def update(self, handles, reference: Reference) -> None:
        task = self.task
        handles["x_initial"].value = self.scaling.scale_x(task.x_initial)
        tg = task.targets
        q_mask = tg.q_mask.astype(np.float64)[:, None]
        left = quat_left_matrix(quat_conjugate(tg.q_desired)) * q_mask[:, :, None]  # (K, 4, 4)
        w_mask = tg.omega_mask.astype(np.float64)[:, None]
        for a, b, cols, q_off in handles["q_chunks"]:
            for j in range(4):
                cols[j].value = left[a:b, :, j]
            q_off.value = q_mask[a:b] * QUAT_IDENTITY
        for a, b, w_gain, w_off in handles["w_chunks"]:
            w_gain.value = np.repeat(w_mask[a:b], 3, axis=1)
            w_off.value = w_mask[a:b] * tg.omega_desired[a:b]
        if "coef_rho" in handles:
            update_wheel_power(handles, reference, self.scaling,
                               self.vehicle.rotor_inertia_kg_m2)
        if "power_max" in handles:
            handles["power_max"].value = self.power_max_W
        if "energy_max" in handles:
            handles["energy_max"].value = self.energy_max_J

    def initial_guess(self) -> Guess:
        """S^0 as in the thesis: slerp between consecutive scheduled attitudes (from
        q_initial at node 0, holding the last target after it), zero momenta and torques, and
        zero rates (``initial_rates="zero"``, the thesis) or the slerp's own body rates
        (``"slerp"``: constant on each segment, φ / T with φ the rotation vector of
        q_a^+ ⊗ q_b; the attitude guess is then kinematically consistent, (2.69))."""
        tg, n_nodes = self.task.targets, self.nodes
        keys = np.flatnonzero(tg.q_mask)
        keys = keys[keys > 0]
        key_nodes = np.concatenate([[0], keys])
        key_quats = np.vstack([self.task.x_initial[:4], tg.q_desired[keys]])
        k = np.arange(n_nodes)
        seg = np.clip(np.searchsorted(key_nodes, k, side="right") - 1, 0, len(key_nodes) - 1)
        nxt = np.minimum(seg + 1, len(key_nodes) - 1)
        span = np.maximum(key_nodes[nxt] - key_nodes[seg], 1)
        frac = np.where(nxt > seg, (k - key_nodes[seg]) / span, 0.0)
        x = np.zeros((n_nodes, self.nx))
        x[:, :4] = slerp(key_quats[seg], key_quats[nxt], np.clip(frac, 0.0, 1.0))
        if self.initial_rates == "slerp":
            step_s = self.task.t_f_s / (n_nodes - 1)
            phi = error_to_rotation_vector(quat_canonical(
                quat_multiply(quat_conjugate(key_quats[:-1]), key_quats[1:])))
            rates = np.vstack([phi / (np.diff(key_nodes)[:, None] * step_s), np.zeros(3)])
            x[:, OMEGA_SLICE] = rates[seg]
        return Guess(x, np.zeros((n_nodes, self.nu)), self.task.t_f_s)

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        """Quaternion error norm ||q_plan^+ ⊗ q_prop - q^I||_2 at each node (as (3.25)) [-]."""
        q_e = quat_canonical(error_quaternion(x_plan[:, 0:4], x_prop[:, 0:4]))
        return np.linalg.norm(q_e - QUAT_IDENTITY, axis=1)


def solve_pointing(
    scenario: EarthObservationPass | None = None,
    schedule_options: ScheduleOptions | None = None,
    *,
    nodes: int = 601,
    formulation: str = "penalty",
    gamma: float = 1e5,
    rho: float = 1.0,
    gamma_on: str = "attitude",
    eps_q: float = 0.01,
    eps_omega_rad_s: float = 0.02,
    power_max_W: float | None = None,
    energy_max_J: float | None = None,
    omega_max_rad_s: float | None = None,
    effort_units: str = "designer",
    initial_rates: str = "slerp",
    settings: PTRSettings | None = None,
    vehicle: AgileImager | None = None,
    task: PointingTask | None = None,
    targets: NodeTargets | None = None,
    x_initial=None,
    t_f_s: float | None = None,
) -> PointingResult:
    """Solve the Minimum-Effort Multi-Target Pointing OCP with PTR.

    The instance is, in order of precedence: an explicit ``task``; explicit ``targets`` with
    ``x_initial`` and ``t_f_s`` (e.g. from an environment's reset); or the schedule that
    ``build_schedule(scenario, schedule_options)`` makes for ``scenario`` (default: the
    thesis' Sec. 3.3 pass), truncated to its first ``nodes`` nodes when ``nodes`` is fewer
    than the scenario's (601 for the default, one a second).

    Args:
        formulation, gamma, rho, gamma_on, eps_q, eps_omega_rad_s, omega_max_rad_s,
        power_max_W, energy_max_J, effort_units, initial_rates: see ``PointingProblem``.
        settings: ``PTRSettings``; default ``POINTING_SETTINGS`` (Table 3.3).
        vehicle: default ``AgileImager()`` (Table 3.1).

    Returns:
        A ``PointingResult``; check ``converged``.

    Raises:
        ValueError: for inconsistent instance data or bad option values.
    """
    vehicle = vehicle or AgileImager()
    schedule = None
    if task is None and targets is not None:
        if x_initial is None or t_f_s is None:
            raise ValueError("solve_pointing: targets need x_initial and t_f_s")
        task = PointingTask.aligned(targets, x_initial, t_f_s)
    if task is None:
        scenario = scenario or EarthObservationPass()
        n_grid = scenario.geometry.n_nodes
        if not 3 <= nodes <= n_grid:
            raise ValueError(f"solve_pointing: nodes must be in [3, {n_grid}] (the scenario's "
                             f"node grid), got {nodes!r}")
        q0 = nadir_attitude_quat(scenario)
        schedule = build_schedule(scenario, schedule_options, quat_to_rotation_matrix(q0))
        if schedule.n_observations == 0:
            raise ValueError("solve_pointing: the schedule has no observation")
        task = task_from_schedule(scenario, schedule, vehicle, nodes)
        if not task.targets.q_mask.any():
            raise ValueError(f"solve_pointing: no observation in the first {nodes} nodes")
    problem = PointingProblem(vehicle, task, formulation=formulation, gamma=gamma, rho=rho,
                              gamma_on=gamma_on, eps_q=eps_q, eps_omega_rad_s=eps_omega_rad_s,
                              omega_max_rad_s=omega_max_rad_s, power_max_W=power_max_W,
                              energy_max_J=energy_max_J, effort_units=effort_units,
                              initial_rates=initial_rates)
    with soc_restructure_by_row_permutation():
        result = solve_ptr(problem, settings or POINTING_SETTINGS)
    metrics, energy, peak = {}, float("nan"), float("nan")
    if result.x is not None:
        metrics = schedule_metrics(result.x, task.targets)
        rho_r, tau = result.x[:, RHO_START:], result.u
        energy = float(adcs_energy_J(result.t, rho_r, tau, vehicle.rotor_inertia_kg_m2))
        peak = float(np.max(adcs_power_W(rho_r, tau, vehicle.rotor_inertia_kg_m2)))
    return PointingResult(result, task, schedule, scenario if schedule else None, metrics,
                          energy, peak)

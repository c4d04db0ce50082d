"""Minimum-Time Slew OCP of a reaction-wheel gyrostat, implements (3.4)-(3.13), solved with PTR.

Rest-to-rest from the identity attitude to an Euler axis-angle target (Sec. 3.2): initial
rotor momenta zero, final momenta free, |ρ_r|_∞ <= ρ_max (3.9), |τ_r|_∞ <= τ_max (3.10), an
optional slew-rate bound ||ω||_2 <= ω_max (3.8), all enforced at the nodes. Objective t_f (3.13)
plus a small control regularisation (see ``CONTROL_REGULARISATION_S``). Optional ADCS power
and energy bounds (3.27)-(3.28).

Choices where the thesis is silent:
    * Only the vector part of the terminal error quaternion q_e = q_final^+ ⊗ q(t_f) (2.65)
      is constrained to zero: with ||q|| = 1 kept by the dynamics the scalar part is
      redundant, and a redundant equality makes the solvers' KKT singular. In error form the
      constraint's sensitivity to a rotation is 1/2 I at any slew angle, whereas constraining
      q_v(t_f) = d sin(θ/2) directly loses rank at θ = 180° (d sin(θ/2) / dθ = 0 there); it
      accepts q(t_f) = ±q_final, the same attitude.
    * Four wheels on three axes leave min-time torques non-unique (null space of A_r); the
      regularisation w_u (1/K) Σ_k ||τ_k / τ_max||² with w_u = 1e-3 s picks one and keeps the
      tail of the iterations short; its effect on t_f is checked in the tests (< 0.1 %).
    * Power and energy bounds (3.27)-(3.28) are linearised as described in
      ``MinTimeSlewProblem._power_constraints``; like the other bounds they hold at the nodes.
    * Initial guess S^0 as in the thesis (slerp, zero rates, momenta and torques) with t_f
      of the fastest feasible bang-coast-bang eigenaxis manoeuvre (``eigenaxis_time_s``).

Notation:
    x = [q (4), ω (3), ρ_r (n_r)], u = τ_r (n_r)      state and input (3.1)-(3.2)
    d, θ          unit Euler axis and angle of the target attitude [-], [rad]
    J, A_r        inertia [kg m^2] and actuator Jacobian [-] (Table 3.1)
    τ_d, H_d      largest body torque / wheel momentum along a direction, (B.24) [N m], [N m s]
    Scaling (2.84)-(2.93): r_0 = 1 m, s_0 = 1 s, m_0 = m; ρ_r0 = τ_r0 = m_0 r_0² / s_0^(1,2).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from scipy.optimize import linprog

from baselines.scp.adcs_power import update_wheel_power, wheel_power_constraints
from baselines.scp.engine import (
    Guess,
    PTRSettings,
    Reference,
    SCPResult,
    SCPResultView,
    solve_ptr,
)
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.dynamics.attitude import (
    OMEGA_SLICE,
    RHO_START,
    adcs_energy_J,
    adcs_power_W,
    momentum_envelope_Nms,
    torque_envelope_Nm,
)
from sc_envs.dynamics.quaternion import (
    axis_angle_to_quat,
    error_quaternion,
    quat_conjugate,
    quat_left_matrix,
    slerp,
)
from sc_envs.envs.gyrostat_core import N_WHEELS, actuate, gyrostat_rates
from sc_envs.spacecraft import AgileImager

__all__ = [
    "CONTROL_REGULARISATION_S",
    "MinTimeSlewProblem",
    "SlewResult",
    "eigenaxis_time_s",
    "principal_axis_min_time_s",
    "solve_min_time_slew",
]

#: Weight w_u [s] of the control regularisation w_u (1/K) Σ_k ||τ_k / τ_max||².
CONTROL_REGULARISATION_S = 1e-3
#: Lower bound on t_f as a fraction of the eigenaxis guess (keeps early iterates positive).
_TF_MIN_FRACTION = 0.2
#: Stage increment k of ``gyrostat_rates`` for evaluating the rates at the state itself.
_ZERO_RATES = (0.0,) * 7


def _linear_matrix_map(matrix_of, n_in: int, shape: tuple[int, int]) -> np.ndarray:
    """(n_in, rows * cols) map M with v @ M = vec(matrix_of(v)) for a linear matrix_of."""
    return np.stack([np.asarray(matrix_of(e), float).reshape(shape).ravel()
                     for e in np.eye(n_in)])


def _skew_of(v):
    return [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]


def _half_omega_of(w):  # ∂q̇/∂q = 1/2 [[-ω^×, ω], [-ω^T, 0]] (B.50)
    return 0.5 * np.block([[-np.asarray(_skew_of(w)), np.asarray(w)[:, None]],
                           [-np.asarray(w)[None, :], np.zeros((1, 1))]])


def _half_xi_of(q):  # ∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T] (B.51)
    return 0.5 * np.vstack([q[3] * np.eye(3) + np.asarray(_skew_of(q[:3])), -q[None, :3]])


_SKEW_MAP = _linear_matrix_map(_skew_of, 3, (3, 3))
_OMEGA_MAP = _linear_matrix_map(_half_omega_of, 3, (4, 4))
_XI_MAP = _linear_matrix_map(_half_xi_of, 4, (4, 3))


def _skew(v: np.ndarray) -> np.ndarray:
    """v^× for v of shape (..., 3), as (..., 3, 3)."""
    return (v @ _SKEW_MAP).reshape(*v.shape[:-1], 3, 3)


def _quat_rate_matrix(q: np.ndarray) -> np.ndarray:
    """∂q̇/∂ω = 1/2 [q_s I + q_v^×; -q_v^T] of (2.69) for q of shape (..., 4), as (..., 4, 3)."""
    return (q @ _XI_MAP).reshape(*q.shape[:-1], 4, 3)


def _broadcast_leading(x, u) -> tuple[np.ndarray, np.ndarray]:
    x, u = np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64)
    if x.shape[:-1] == u.shape[:-1]:
        return x, u
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    return (np.broadcast_to(x, (*lead, x.shape[-1])),
            np.broadcast_to(u, (*lead, u.shape[-1])))


def _bang_coast_bang_s(angle_rad: float, accel_rad_s2: float, rate_max_rad_s: float) -> float:
    """Rest-to-rest time of a single-axis rotation with bounded acceleration and rate [s]."""
    theta = abs(float(angle_rad))
    if np.sqrt(theta * accel_rad_s2) <= rate_max_rad_s:
        return 2.0 * np.sqrt(theta / accel_rad_s2)
    return theta / rate_max_rad_s + rate_max_rad_s / accel_rad_s2


def principal_axis_min_time_s(vehicle: AgileImager, axis_index: int, angle_rad: float) -> float:
    """Closed-form minimum rest-to-rest slew time about a principal axis [s].

    With d the principal axis, τ_d = τ_max ||A_r^T d||_1 and H_d = ρ_max ||A_r^T d||_1 (B.24),
    a = τ_d / J_dd and ω_m = H_d / J_dd (total momentum stays zero, so J ω = -A_r ρ_r):
    T = 2 sqrt(θ / a) if sqrt(θ a) <= ω_m (bang-bang), else T = θ / ω_m + ω_m / a
    (bang-coast-bang, momentum-limited).

    Args:
        vehicle: parameters (J must be diagonal for the axes to be principal).
        axis_index: 0, 1 or 2 for body x, y, z.
        angle_rad: slew angle θ [rad].
    """
    if axis_index not in (0, 1, 2):
        raise ValueError(f"principal_axis_min_time_s: axis_index must be 0, 1 or 2, "
                         f"got {axis_index!r}")
    d = np.eye(3)[axis_index]
    j_dd = float(vehicle.inertia_kg_m2[axis_index, axis_index])
    accel = float(torque_envelope_Nm(vehicle, d)) / j_dd
    rate = float(momentum_envelope_Nms(vehicle, d)) / j_dd
    return _bang_coast_bang_s(angle_rad, accel, rate)


def _radial_extent(actuator_jacobian: np.ndarray, direction: np.ndarray) -> float:
    """Largest t with t e = A_r w for some |w|_∞ <= 1: how far the actuator zonotope reaches
    along the unit vector e, with no off-axis component [-]. At most ||A_r^T e||_1 (B.24),
    with equality when the support point of (B.24) lies on e (the principal axes here)."""
    n_r = actuator_jacobian.shape[1]
    cost = np.zeros(n_r + 1)
    cost[-1] = -1.0
    a_eq = np.hstack([actuator_jacobian, -direction[:, None]])
    bounds = [(-1.0, 1.0)] * n_r + [(0.0, None)]
    sol = linprog(cost, A_eq=a_eq, b_eq=np.zeros(3), bounds=bounds, method="highs")
    if not sol.success:
        raise RuntimeError(f"_radial_extent: linprog failed: {sol.message}")
    return float(sol.x[-1])


def eigenaxis_time_s(vehicle: AgileImager, axis, angle_rad: float,
                     omega_max_rad_s: float | None = None) -> float:
    """Time of the fastest bang-coast-bang eigenaxis rest-to-rest slew about ``axis`` [s].

    An eigenaxis rotation ω = ω d with zero total momentum (J ω = -A_r ρ_r) needs wheel
    torques and momenta whose body resultants lie along e = J d / ||J d||; the actuator
    zonotope's reach along e (``_radial_extent``) times τ_max, resp. ρ_max, divided by
    ||J d|| bounds the angular acceleration, resp. rate. This manoeuvre is feasible, so its
    time bounds the minimum time from above; about principal axes it equals
    ``principal_axis_min_time_s``.
    """
    d = np.asarray(axis, dtype=np.float64)
    d = d / np.linalg.norm(d)
    jd = vehicle.inertia_kg_m2 @ d
    reach = _radial_extent(np.asarray(vehicle.actuator_jacobian), jd / np.linalg.norm(jd))
    accel = vehicle.wheel_torque_max_Nm * reach / np.linalg.norm(jd)
    rate = vehicle.wheel_momentum_max_Nms * reach / np.linalg.norm(jd)
    if omega_max_rad_s is not None:
        rate = min(rate, float(omega_max_rad_s))
    return _bang_coast_bang_s(angle_rad, accel, rate)


def _thesis_scaling(vehicle: AgileImager) -> Scaling:
    """Designer units of attitude problems, (2.84)-(2.93)."""
    n_r = vehicle.n_wheels
    m0 = vehicle.mass_kg  # (2.86), with r_0 = 1 m and s_0 = 1 s
    x_scale = np.concatenate([np.ones(4), np.ones(3), np.full(n_r, m0)])
    return Scaling(x_scale, np.zeros(7 + n_r), np.full(n_r, m0), np.zeros(n_r), 1.0)


class MinTimeSlewProblem:
    """``SCPProblem`` of the Minimum-Time Slew OCP (3.4)-(3.12).

    Args:
        vehicle: gyrostat parameters (Table 3.1 by default).
        q_final: target attitude (4,), scalar-last unit quaternion [-].
        nodes: K >= 3.
        omega_max_rad_s: slew-rate bound of (3.8) [rad/s], or None.
        t_f_guess_s: initial guess of t_f [s].
        control_weight_s: w_u of the control regularisation [s] (0 disables it).
        power_max_W: ADCS power bound P_max of (3.27) at the nodes [W], or None.
        energy_max_J: ADCS energy bound E_max of (3.28) [W s], or None.
    """

    free_final_time = True

    def __init__(self, vehicle: AgileImager, q_final, nodes: int = 30,
                 omega_max_rad_s: float | None = None, t_f_guess_s: float = 10.0,
                 control_weight_s: float = CONTROL_REGULARISATION_S,
                 power_max_W: float | None = None, energy_max_J: float | None = None) -> None:
        if int(nodes) != nodes or nodes < 3:
            raise ValueError(f"MinTimeSlewProblem: nodes must be an integer >= 3, got {nodes!r}")
        for name, value in (("omega_max_rad_s", omega_max_rad_s), ("power_max_W", power_max_W),
                            ("energy_max_J", energy_max_J)):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"MinTimeSlewProblem: {name} must be positive, got {value!r}")
        self.power_max_W, self.energy_max_J = power_max_W, energy_max_J
        self.vehicle = vehicle
        self.q_final = np.asarray(q_final, dtype=np.float64)
        self.nodes = int(nodes)
        self.nu = vehicle.n_wheels
        self.nx = RHO_START + self.nu
        self.omega_max_rad_s = omega_max_rad_s
        self.t_f_guess_s = float(t_f_guess_s)
        if not control_weight_s >= 0:
            raise ValueError(f"MinTimeSlewProblem: control_weight_s must be >= 0, "
                             f"got {control_weight_s!r}")
        self.control_weight_s = float(control_weight_s)
        self.scaling = _thesis_scaling(vehicle)
        inertia = np.asarray(vehicle.inertia_kg_m2, dtype=np.float64)
        actuator = np.asarray(vehicle.actuator_jacobian, dtype=np.float64)
        self._inertia_flat = tuple(inertia.ravel().tolist())
        self._inertia_inv_flat = tuple(np.linalg.inv(inertia).ravel().tolist())
        self._actuator_flat = tuple(actuator.ravel().tolist())
        self._actuator_rows = tuple(tuple(row) for row in actuator.tolist())
        self._inertia, self._actuator = inertia, actuator
        self._inertia_inv = np.linalg.inv(inertia)
        self._inv_actuator = self._inertia_inv @ actuator  # J^-1 A_r [1/(kg m^2)]

    def dynamics(self, x, u):
        """``gyrostat_rhs`` (3.3) batched over a leading axis, with fewer numpy calls (the
        FOH discretisation calls it 40 times an iteration on (K-1, nx)); equal to it to
        rounding (tests: 1e-12 relative) [1/s, rad/s^2, N m]."""
        x, u = _broadcast_leading(x, u)
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = omega @ self._inertia.T + rho @ self._actuator.T  # h [N m s]
        xdot = np.empty(x.shape)
        # q̇ = ∂q̇/∂ω ω (q̇ is linear in ω), (2.69).
        xdot[..., 0:4] = np.matmul(_quat_rate_matrix(x[..., 0:4]), omega[..., None])[..., 0]
        # ω̇ = J^-1 (h × ω - A_r τ_r) = J^-1 (h^× ω) - J^-1 A_r τ_r, (2.71).
        h_cross_w = np.matmul(_skew(momentum), omega[..., None])[..., 0]
        xdot[..., OMEGA_SLICE] = h_cross_w @ self._inertia_inv.T - u @ self._inv_actuator.T
        xdot[..., RHO_START:] = u
        return xdot

    def jacobians(self, x, u):
        """``gyrostat_jacobians`` (B.48)-(B.54), batched, with fewer numpy calls; equal to
        it to rounding (tests: 1e-12 relative)."""
        x, u = _broadcast_leading(x, u)
        lead, nx = x.shape[:-1], self.nx
        omega, rho = x[..., OMEGA_SLICE], x[..., RHO_START:]
        momentum = omega @ self._inertia.T + rho @ self._actuator.T
        omega_x = _skew(omega)
        jinv_omega_x = self._inertia_inv @ omega_x
        a = np.zeros((*lead, nx, nx))
        a[..., 0:4, 0:4] = (omega @ _OMEGA_MAP).reshape(*lead, 4, 4)              # (B.50)
        a[..., 0:4, OMEGA_SLICE] = _quat_rate_matrix(x[..., 0:4])                 # (B.51)
        a[..., OMEGA_SLICE, OMEGA_SLICE] = (self._inertia_inv @ _skew(momentum)   # (B.52)
                                            - jinv_omega_x @ self._inertia)
        a[..., OMEGA_SLICE, RHO_START:] = -(jinv_omega_x @ self._actuator)        # (B.53)
        b = np.zeros((*lead, nx, self.nu))
        b[..., OMEGA_SLICE, :] = -self._inv_actuator                              # (B.54)
        b[..., RHO_START:, :] = np.eye(self.nu)
        return a, b

    def defect_dynamics(self, x, u) -> np.ndarray:
        """``gyrostat_rhs`` (3.3) for one state x (nx,) and input u (n_r,), in float arithmetic.

        Used by the engine's open-loop defect propagation, which evaluates it ~10^3 times
        per solve: numpy's per-call overhead makes ``gyrostat_rhs`` ~60 µs at size 11, this
        ~6 µs. Equal to ``gyrostat_rhs`` to rounding (tests: 1e-12 relative) [1/s, rad/s^2, N m].
        """
        xs, us = x.tolist(), u.tolist()
        rho = xs[RHO_START:]
        if self.nu == N_WHEELS:
            hw, tb = actuate(self._actuator_flat, rho), actuate(self._actuator_flat, us)
        else:
            hw = [sum([a * r for a, r in zip(row, rho)]) for row in self._actuator_rows]
            tb = [sum([a * t for a, t in zip(row, us)]) for row in self._actuator_rows]
        # hw = A_r ρ_r [N m s], tb = A_r τ_r [N m]; rates evaluated at xs itself (zero stage).
        rates = gyrostat_rates(xs, _ZERO_RATES, 0.0, hw, tb, self._inertia_flat,
                               self._inertia_inv_flat)
        return np.array(rates + tuple(us))

    def cache_key(self) -> tuple:
        v = self.vehicle
        return (v.mass_kg, v.wheel_momentum_max_Nms, v.wheel_torque_max_Nm,
                self.omega_max_rad_s, self.control_weight_s, self.power_max_W is not None,
                self.energy_max_J is not None)

    def build(self, v: SubproblemVariables):
        s, veh, n_nodes = self.scaling, self.vehicle, self.nodes
        x_initial = cp.Parameter(self.nx, name="x_initial_bar")
        terminal_map = cp.Parameter((3, 4), name="error_quaternion_vector_map")
        tf_min = cp.Parameter(nonneg=True, name="tf_min_bar")
        rho_max_bar = veh.wheel_momentum_max_Nms / s.x_scale[RHO_START]
        tau_max_bar = veh.wheel_torque_max_Nm / s.u_scale[0]
        constraints = [
            v.x[0, :] == x_initial,                                    # (3.11)
            terminal_map @ v.x_physical(n_nodes - 1, slice(0, 4)) == 0.0,  # (3.12), see above
            v.x[n_nodes - 1, OMEGA_SLICE] == 0.0,                      # (3.12), ω_final = 0
            cp.abs(v.x[:, RHO_START:]) <= rho_max_bar,                 # (3.9)
            cp.abs(v.u) <= tau_max_bar,                                # (3.10)
            v.tf >= tf_min,
        ]
        if self.omega_max_rad_s is not None:                           # (3.8), one SOC a node
            omega_max_bar = self.omega_max_rad_s / s.x_scale[OMEGA_SLICE][0]
            constraints.append(cp.norm(v.x[:, OMEGA_SLICE], 2, axis=1) <= omega_max_bar)
        handles = {"x_initial": x_initial, "terminal_map": terminal_map, "tf_min": tf_min}
        if self.power_max_W is not None or self.energy_max_J is not None:
            constraints += self._power_constraints(v, handles)
        regularisation = (self.control_weight_s / n_nodes / tau_max_bar**2) * cp.sum_squares(v.u)
        objective = v.tf_physical() + regularisation  # t_f [s], (3.13)
        return objective, constraints, handles

    def _power_constraints(self, v: SubproblemVariables, handles: dict) -> list:
        """Linearised (3.27)-(3.28), (2.118) and (2.123).

        The wheel power |τ_i ρ_i| / J_r is bounded by a slack p_i >= |b̃_i| / J_r, where
        b̃ = τ̄ ρ + ρ̄ τ - τ̄ ρ̄ is the first-order expansion of the product τ_i ρ_i about the
        reference; at a converged solution (zero trust-region step) b̃ = τ ρ. The energy
        t_f ∫_0^1 P dτ uses the trapezoid rule (2.123) and the expansion of t_f · S about (t̄_f, S̄).
        """
        n_nodes = self.nodes
        constraints, node_power = wheel_power_constraints(v, n_nodes, self.nu, handles)
        if self.power_max_W is not None:
            power_max = cp.Parameter(nonneg=True, name="power_max_W")
            constraints.append(node_power <= power_max)                            # (3.27)
            handles["power_max"] = power_max
        if self.energy_max_J is not None:
            weights = np.full(n_nodes, 1.0 / (n_nodes - 1))
            weights[[0, -1]] *= 0.5
            mean_power = weights @ node_power                                     # ∫_0^1 P dτ
            tf_ref = cp.Parameter(nonneg=True, name="energy_tf_ref_s")
            mean_ref = cp.Parameter(nonneg=True, name="energy_mean_power_ref_W")
            product_ref = cp.Parameter(nonneg=True, name="energy_ref_J")
            energy = tf_ref * mean_power + mean_ref * v.tf_physical() - product_ref
            energy_max = cp.Parameter(nonneg=True, name="energy_max_J")
            constraints.append(energy <= energy_max)                              # (3.28)
            handles.update(energy_max=energy_max, tf_ref=tf_ref, mean_ref=mean_ref,
                           product_ref=product_ref, weights=weights)
        return constraints

    def update(self, handles, reference: Reference) -> None:
        x0 = np.zeros(self.nx)
        x0[3] = 1.0
        handles["x_initial"].value = self.scaling.scale_x(x0)
        # Vector part of q_e = q_final^+ ⊗ q(t_f) (2.65), linear in q(t_f).
        handles["terminal_map"].value = quat_left_matrix(quat_conjugate(self.q_final))[:3, :]
        handles["tf_min"].value = _TF_MIN_FRACTION * self.t_f_guess_s / self.scaling.time_scale_s
        if "coef_rho" in handles:
            j_r = self.vehicle.rotor_inertia_kg_m2
            update_wheel_power(handles, reference, self.scaling, j_r)
        if "power_max" in handles:
            handles["power_max"].value = self.power_max_W
        if "tf_ref" in handles:
            handles["energy_max"].value = self.energy_max_J
            rho, tau = reference.x[:, RHO_START:], reference.u
            mean_ref = float(handles["weights"] @ adcs_power_W(rho, tau, j_r))
            handles["tf_ref"].value = reference.t_f
            handles["mean_ref"].value = mean_ref
            handles["product_ref"].value = reference.t_f * mean_ref

    def initial_guess(self) -> Guess:
        s = np.linspace(0.0, 1.0, self.nodes)
        x = np.zeros((self.nodes, self.nx))
        x[:, 0:4] = slerp(np.array([0.0, 0.0, 0.0, 1.0]), self.q_final, s)
        return Guess(x, np.zeros((self.nodes, self.nu)), self.t_f_guess_s)

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        """Quaternion error norm ||q_plan^+ ⊗ q_prop - q_I||_2 at each node (as (3.25)) [-]."""
        q_e = error_quaternion(x_plan[:, 0:4], x_prop[:, 0:4])
        q_e = np.where(q_e[:, 3:4] < 0, -q_e, q_e)
        return np.linalg.norm(q_e - np.array([0.0, 0.0, 0.0, 1.0]), axis=1)


@dataclass
class SlewResult(SCPResultView):
    """A solved min-time slew: the engine's ``SCPResult`` and slew metrics.

    Attributes:
        scp: the ``SCPResult`` (status, history, trajectory t [s], x, u [SI]).
        axis: unit Euler axis (3,) [-]; angle_deg: slew angle solved, in (-180, 180] [deg].
        final_time_s: t_f [s].
        energy_J: ADCS energy (B.39), trapezoid over the nodes, J_r from the vehicle [J].
        peak_power_W: largest node value of the ADCS power (B.38) [W].
        eigenaxis_time_s: the fastest eigenaxis manoeuvre's time, the t_f guess [s]; an
            upper bound on the minimum time.
    """

    scp: SCPResult
    axis: np.ndarray
    angle_deg: float
    final_time_s: float
    energy_J: float
    peak_power_W: float
    eigenaxis_time_s: float



#: Trust-region weights w_tr re-tried, in order, when PTR stops at N_max with Table 3.3's
#: w_tr = 0.1. On some large non-principal slews the iterates settle into a 2-cycle
#: (J_tr stuck near 3e-2, defects up to 2e-2) that a stiffer trust region breaks: on 40
#: random instances 35 converged with 0.1 alone, all 40 with these retries.
TRUST_REGION_RETRIES: tuple[float, ...] = (1.0, 10.0)


def _combine(first: SCPResult, retry: SCPResult, w_tr: float) -> SCPResult:
    """The retry's trajectory, with the whole cost of both attempts on the books."""
    return dataclasses.replace(
        retry,
        message=f"{retry.message} (re-solved with w_tr = {w_tr:g} after: {first.message})",
        iterations=first.iterations + retry.iterations,
        history=list(first.history) + list(retry.history),
        compile_s=first.compile_s + retry.compile_s,
        total_s=first.total_s + retry.total_s,
        defect_s=first.defect_s + retry.defect_s,
    )


def solve_min_time_slew(
    axis,
    angle_deg: float,
    *,
    vehicle: AgileImager | None = None,
    nodes: int = 30,
    omega_max_rad_s: float | None = None,
    power_max_W: float | None = None,
    energy_max_J: float | None = None,
    settings: PTRSettings | None = None,
    solver: str | None = None,
    trust_region_retries: tuple[float, ...] = TRUST_REGION_RETRIES,
) -> SlewResult:
    """Solve the rest-to-rest Minimum-Time Slew OCP from the identity to (axis, angle).

    Args:
        axis: Euler axis (3,), any nonzero length [-].
        angle_deg: rotation angle, nonzero [deg]; wrapped into (-180, 180] (the same
            rotation), so the shorter way round is solved.
        vehicle: gyrostat; default ``AgileImager()`` (Table 3.1).
        nodes: K, >= 3.
        omega_max_rad_s: optional slew-rate bound (3.8) [rad/s].
        power_max_W: optional ADCS power bound (3.27) [W].
        energy_max_J: optional ADCS energy bound (3.28) [J].
        settings: ``PTRSettings``; default Table 3.3.
        solver: "QOCO" or "CLARABEL"; overrides ``settings.solver`` when given.
        trust_region_retries: w_tr values to re-solve with, in order, while the result
            stopped at N_max (``TRUST_REGION_RETRIES``); ``()`` for a single attempt.
            Iterations and times of all attempts are summed in the result.

    Returns:
        A ``SlewResult``; check ``converged`` / ``status``.

    Raises:
        ValueError: for a zero or non-finite axis, a non-finite angle, or nodes < 3.
    """
    vehicle = vehicle or AgileImager()
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis) if axis.shape == (3,) else 0.0
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f"solve_min_time_slew: axis must be a nonzero finite 3-vector, "
                         f"got {axis.tolist()}")
    if not (np.isfinite(angle_deg) and angle_deg != 0):
        raise ValueError(f"solve_min_time_slew: angle_deg must be finite and nonzero, "
                         f"got {angle_deg!r}")
    axis = axis / norm
    settings = settings or PTRSettings()
    if solver is not None:
        settings = dataclasses.replace(settings, solver=solver)
    wrapped_deg = 180.0 - (180.0 - float(angle_deg)) % 360.0
    if wrapped_deg == 0.0:
        raise ValueError(f"solve_min_time_slew: angle_deg {angle_deg!r} is a full turn (no slew)")
    angle_rad = np.deg2rad(wrapped_deg)
    t_guess = eigenaxis_time_s(vehicle, axis, angle_rad, omega_max_rad_s)
    problem = MinTimeSlewProblem(vehicle, axis_angle_to_quat(axis, angle_rad), nodes,
                                 omega_max_rad_s, t_guess, power_max_W=power_max_W,
                                 energy_max_J=energy_max_J)
    result = solve_ptr(problem, settings)
    for w_tr in trust_region_retries:
        if result.status != "max_iterations":
            break
        retry = solve_ptr(problem, dataclasses.replace(settings, w_tr=float(w_tr)))
        result = _combine(result, retry, float(w_tr))
    energy = peak = float("nan")
    if result.x is not None:
        rho, tau = result.x[:, RHO_START:], result.u
        energy = float(adcs_energy_J(result.t, rho, tau, vehicle.rotor_inertia_kg_m2))
        peak = float(np.max(adcs_power_W(rho, tau, vehicle.rotor_inertia_kg_m2)))
    return SlewResult(result, axis, wrapped_deg, result.t_f, energy, peak, t_guess)

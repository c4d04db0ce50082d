"""The Minimum-Time Slew OCP (3.4)-(3.13) as an ``SCPProblem``, scaled by the instance itself.

Scaling. The thesis' designer units (2.84)-(2.93) (r_0 = 1 m, s_0 = 1 s, m_0 = m) fit slews of
tens of degrees. A slew's own size varies over orders of magnitude (1e-7 deg takes 0.6 ms,
180 deg about 40 s), and the convergence test (2.141) compares absolute quantities: in units of
1 s and 1 (quaternion), a 1e-5 deg slew whose t_f drops from its guess to its floor moves t_f by
5 ms (J_tr ~ 2e-6 < ε_tr) and misses its target by the whole rotation at no visible cost. So
every quantity is scaled by the instance's own estimate (``SlewScales``), which makes the
subproblem data O(1) and the tolerances ε_vc, ε_tr relative to the instance; for θ -> 0 the
scaled problem tends to a fixed one (t ∝ sqrt(θ), ω, ρ ∝ sqrt(θ), τ fixed), so tiny slews
converge like a 1 degree slew:

    s_t  time: the estimate t̂ of ``slew_time_estimate_s`` (eigenaxis bang-coast-bang, or the
         power / energy limited bound when that is longer)
    s_q  quaternion: sin(θ/2) = ||q_v(t_f)||, offset c_q = q_I (so q̄(0) = 0)
    s_ω  rate: 2 θ / t̂ (the peak rate of a bang-bang slew)
    s_ρ  wheel momentum: κ min(ρ_max, ||A_r^+ J d||_∞ s_ω) (the eigenaxis manoeuvre's wheels)
    s_τ  wheel torque: κ min(τ_max, 4 s_ρ / (κ t̂)) (κ τ_max unless power-limited)

with κ = ``WHEEL_TRUST_REGION_FACTOR`` = 100: the trust region (2.116) weighs every scaled
variable alike, but the dynamics are affine in τ_r and, with the total momentum zero, nearly
so in ρ_r, so the trust region need not hold the wheels back; at κ = 1 it does (moving a
bang-bang switch by one node costs more than the t_f it saves), and PTR stops 0.16 % above the
principal-axis optimum at 60 deg (K = 30), against 0.02 % (the node-spacing bias) for
κ = 30 to 1000. The thesis' own units give |τ̄| <= 5e-4, the same effect.

Choices where the thesis is silent:
    * Only the vector part of the terminal error quaternion q_e = q_final^+ ⊗ q(t_f) (2.65)
      is constrained to zero: with ||q|| = 1 kept by the dynamics the scalar part is
      redundant, and a redundant equality makes the solvers' KKT singular. In error form the
      constraint's sensitivity to a rotation is 1/2 I at any slew angle, whereas constraining
      q_v(t_f) = d sin(θ/2) directly loses rank at θ = 180° (d sin(θ/2) / dθ = 0 there); it
      accepts q(t_f) = ±q_final, the same attitude.
    * Four wheels on three axes leave min-time torques non-unique (null space of A_r); the
      regularisation w_u (1/K) Σ_k ||τ_k / τ_n||² with w_u = ``CONTROL_REGULARISATION`` t̂
      and τ_n = s_τ / κ (τ_max unless power-limited) picks one and keeps the tail of the
      iterations short; its effect on t_f is checked in the tests (< 0.1 %). Its coefficient
      in the scaled objective, (w_u / t̂) κ² / K, is a constant, not a parameter: cvxpy
      densifies (objective variables x parameter entries) for a parameter in the objective
      (78 GiB at K = 1920).
    * The momentum, rate, power and energy bounds hold between the nodes too
      (``baselines.ocp.slew.bounds``); ``continuous_bounds=False`` gives the thesis' node-only
      form (momentum and rate at the nodes, power at the nodes, energy by the trapezoid rule).
    * The initial guess S^0 is the thesis' (slerp, zero rates, momenta and torques) with
      t_f = t̂; t_f is kept above ``TF_MIN_FRACTION`` t̂ so that early iterates stay positive.

Notation:
    x = [q (4), ω (3), ρ_r (n_r)], u = τ_r (n_r)      state and input (3.1)-(3.2)
    d, θ          unit Euler axis and angle of the target attitude [-], [rad]
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from baselines.ocp.adcs_power import update_wheel_power, wheel_power_constraints
from baselines.ocp.slew.bounds import ContinuousBounds
from baselines.ocp.slew.kernels import GyrostatSlewDynamics, eigenaxis_manoeuvre
from baselines.scp.engine import Guess, Reference
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.dynamics.attitude import OMEGA_SLICE, RHO_START, adcs_power_W
from sc_envs.dynamics.quaternion import (
    axis_angle_to_quat,
    error_quaternion,
    quat_conjugate,
    quat_left_matrix,
    quat_to_axis_angle,
    slerp,
)
from sc_envs.spacecraft import AgileImager

__all__ = ["CONTROL_REGULARISATION", "TF_MIN_FRACTION", "WHEEL_TRUST_REGION_FACTOR",
           "MinTimeSlewProblem", "SlewScales", "slew_scales", "slew_time_estimate_s"]

#: Control regularisation weight w_u as a fraction of the instance's time estimate t̂ [-]
#: (5e-5 t̂ is the 1e-3 s used for a typical 20 s slew).
CONTROL_REGULARISATION = 5e-5
#: Factor κ by which wheel torques and momenta are scaled beyond their natural size [-]
#: (module docstring).
WHEEL_TRUST_REGION_FACTOR = 100.0
#: Lower bound on t_f as a fraction of the time estimate (keeps early iterates positive).
TF_MIN_FRACTION = 0.2


def _eigenaxis_wheel_gain(vehicle: AgileImager, axis: np.ndarray) -> float:
    """||A_r^+ J d||_∞: wheel momentum per unit rate of an eigenaxis rotation about d [kg m^2]
    (minimum-norm wheel momenta with zero total momentum, J ω d = -A_r ρ_r)."""
    return float(np.max(np.abs(np.linalg.pinv(vehicle.actuator_jacobian)
                               @ (vehicle.inertia_kg_m2 @ axis))))


def slew_time_estimate_s(vehicle: AgileImager, axis, angle_rad: float, *,
                         omega_max_rad_s: float | None = None, power_max_W: float | None = None,
                         energy_max_J: float | None = None) -> float:
    """Instance time scale t̂ [s]: the eigenaxis bang-coast-bang time, or longer when the
    power or energy bound limits the slew more.

    With eigenaxis wheel momenta ρ = A_r^+ J d ω (gain g_2 = ||A_r^+ J d||_2): an energy
    bound caps the rate, since each wheel spends at least ρ_i,peak² / (2 J_r) to spin up
    (B.39), so ω <= sqrt(2 J_r E_max) / g_2; a power bound gives d||ρ||²/dt <= 2 J_r P_max,
    so ω(t) <= sqrt(2 J_r P_max t) / g_2 on the way up (and mirrored down), hence
    θ <= (4/3) c (t/2)^(3/2) with c = sqrt(2 J_r P_max) / g_2. These are estimates for the
    scaling and the initial guess, not bounds on the optimum (which need not be eigenaxis).
    """
    d = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    theta = abs(float(angle_rad))
    j_r = vehicle.rotor_inertia_kg_m2
    gain = float(np.linalg.norm(np.linalg.pinv(vehicle.actuator_jacobian)
                                @ (vehicle.inertia_kg_m2 @ d)))
    rate_cap = omega_max_rad_s
    if energy_max_J is not None:
        energy_rate = np.sqrt(2.0 * j_r * energy_max_J) / gain
        rate_cap = energy_rate if rate_cap is None else min(rate_cap, energy_rate)
    estimate = eigenaxis_manoeuvre(vehicle, d, theta, rate_cap).time_s
    if power_max_W is not None:
        c = np.sqrt(2.0 * j_r * power_max_W) / gain
        estimate = max(estimate, 2.0 * (3.0 * theta / (4.0 * c)) ** (2.0 / 3.0))
    return float(estimate)


@dataclass(frozen=True)
class SlewScales:
    """The instance's own units (module docstring): t̂ [s], sin(θ/2) [-], rate [rad/s],
    wheel momentum [N m s], wheel torque [N m]."""

    time_s: float
    quaternion: float
    rate_rad_s: float
    momentum_Nms: float
    torque_Nm: float

    def scaling(self, n_wheels: int) -> Scaling:
        """The ``Scaling`` x = s_x ⊙ x̄ + c_x, u = s_τ ū, t_f = s_t t̄_f."""
        x_scale = np.concatenate([np.full(4, self.quaternion), np.full(3, self.rate_rad_s),
                                  np.full(n_wheels, self.momentum_Nms)])
        x_offset = np.zeros(RHO_START + n_wheels)
        x_offset[3] = 1.0
        return Scaling(x_scale, x_offset, np.full(n_wheels, self.torque_Nm),
                       np.zeros(n_wheels), self.time_s)


def slew_scales(vehicle: AgileImager, axis, angle_rad: float, time_s: float) -> SlewScales:
    """``SlewScales`` of the slew by ``angle_rad`` in (0, 2π) about ``axis`` with time scale
    ``time_s`` (see the module docstring; s_q is the largest ||q_v|| on the way, 1 past π)."""
    d = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    theta = abs(float(angle_rad))
    rate = 2.0 * theta / time_s
    momentum = min(vehicle.wheel_momentum_max_Nms, _eigenaxis_wheel_gain(vehicle, d) * rate)
    torque = min(vehicle.wheel_torque_max_Nm, 4.0 * momentum / time_s)
    kappa = WHEEL_TRUST_REGION_FACTOR
    return SlewScales(float(time_s), float(np.sin(min(theta, np.pi) / 2.0)), float(rate),
                      float(kappa * momentum), float(kappa * torque))


class MinTimeSlewProblem(GyrostatSlewDynamics):
    """``SCPProblem`` of the Minimum-Time Slew OCP (3.4)-(3.12).

    Args:
        vehicle: gyrostat parameters (Table 3.1 by default).
        q_final: target attitude (4,), scalar-last unit quaternion, not the identity [-].
        nodes: K >= 3.
        omega_max_rad_s: slew-rate bound of (3.8) [rad/s], or None.
        t_f_guess_s: initial guess of t_f [s]; default the estimate t̂
            (``slew_time_estimate_s``), which also sets the scaling.
        control_weight_s: w_u of the control regularisation [s] (0 disables it); default
            ``CONTROL_REGULARISATION`` t̂ (other fractions w_u / t̂ compile their own
            subproblem).
        power_max_W: ADCS power bound P_max of (3.27) [W], or None.
        energy_max_J: ADCS energy bound E_max of (3.28) [W s], or None.
        continuous_bounds: impose (3.8), (3.9), (3.27), (3.28) between the nodes too
            (``baselines.ocp.slew.bounds``); False for the thesis' node-only form.
        long_way: start from the rotation the other way round, by 2π - θ about -d (the
            same target attitude), instead of the thesis' shortest-path slerp; the time
            estimate and scales are those of that rotation.
    """

    free_final_time = True

    def __init__(self, vehicle: AgileImager, q_final, nodes: int = 30,
                 omega_max_rad_s: float | None = None, t_f_guess_s: float | None = None,
                 control_weight_s: float | None = None,
                 power_max_W: float | None = None, energy_max_J: float | None = None,
                 continuous_bounds: bool = True, long_way: bool = False) -> None:
        if int(nodes) != nodes or nodes < 3:
            raise ValueError(f"MinTimeSlewProblem: nodes must be an integer >= 3, got {nodes!r}")
        for name, value in (("omega_max_rad_s", omega_max_rad_s), ("power_max_W", power_max_W),
                            ("energy_max_J", energy_max_J), ("t_f_guess_s", t_f_guess_s)):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"MinTimeSlewProblem: {name} must be positive, got {value!r}")
        super().__init__(vehicle)
        self.q_final = np.asarray(q_final, dtype=np.float64)
        axis, angle = quat_to_axis_angle(self.q_final)
        angle = float(angle)
        if angle > np.pi:  # the same attitude the short way round
            axis, angle = -np.asarray(axis), 2.0 * np.pi - angle
        if not angle > 0:
            raise ValueError("MinTimeSlewProblem: q_final is the identity attitude (no slew)")
        self.axis, self.angle_rad = np.asarray(axis, dtype=np.float64), angle
        self.long_way = bool(long_way)
        if self.long_way:  # the path's axis and angle: 2π - θ about -d
            axis, angle = -self.axis, 2.0 * np.pi - angle
        self.path_axis, self.path_angle_rad = np.asarray(axis, dtype=np.float64), angle
        self.nodes = int(nodes)
        self.omega_max_rad_s = omega_max_rad_s
        self.power_max_W, self.energy_max_J = power_max_W, energy_max_J
        self.continuous_bounds = bool(continuous_bounds)
        estimate = slew_time_estimate_s(vehicle, axis, angle, omega_max_rad_s=omega_max_rad_s,
                                        power_max_W=power_max_W, energy_max_J=energy_max_J)
        self.t_f_guess_s = float(t_f_guess_s) if t_f_guess_s is not None else estimate
        self.scales = slew_scales(vehicle, axis, angle, self.t_f_guess_s)
        self.scaling = self.scales.scaling(self.nu)
        if control_weight_s is None:
            control_weight_s = CONTROL_REGULARISATION * self.t_f_guess_s
        if not control_weight_s >= 0:
            raise ValueError(f"MinTimeSlewProblem: control_weight_s must be >= 0, "
                             f"got {control_weight_s!r}")
        self.control_weight_s = float(control_weight_s)
        self._weight_fraction = self.control_weight_s / self.t_f_guess_s  # w_u / t̂, baked in

    def cache_key(self) -> tuple:
        return (self.omega_max_rad_s is not None, self.power_max_W is not None,
                self.energy_max_J is not None, self.continuous_bounds,
                round(self._weight_fraction, 12))

    def build(self, v: SubproblemVariables):
        n_nodes = self.nodes
        names = ("tau_max_bar", "rho_max_bar", "omega_max_bar", "tf_min_bar")
        h = {name: cp.Parameter(nonneg=True, name=name) for name in names}
        h["x_initial"] = cp.Parameter(self.nx, name="x_initial_bar")
        h["terminal_map"] = cp.Parameter((3, 4), name="error_quaternion_vector_map")
        h["terminal_offset"] = cp.Parameter(3, name="error_quaternion_vector_offset")
        constraints = [
            v.x[0, :] == h["x_initial"],                                               # (3.11)
            h["terminal_map"] @ v.x[n_nodes - 1, 0:4] + h["terminal_offset"] == 0.0,   # (3.12)
            v.x[n_nodes - 1, OMEGA_SLICE] == 0.0,                       # (3.12), ω_final = 0
            cp.abs(v.x[:, RHO_START:]) <= h["rho_max_bar"],                            # (3.9)
            cp.abs(v.u) <= h["tau_max_bar"],                                           # (3.10)
            v.tf >= h["tf_min_bar"],
        ]
        if self.omega_max_rad_s is not None:                          # (3.8), one SOC a node
            constraints.append(cp.norm(v.x[:, OMEGA_SLICE], 2, axis=1) <= h["omega_max_bar"])
        power = self.power_max_W is not None or self.energy_max_J is not None
        if self.continuous_bounds:
            h["bounds"] = ContinuousBounds(n_nodes, self.nu, rate=self.omega_max_rad_s
                                           is not None, power=self.power_max_W is not None,
                                           energy=self.energy_max_J is not None)
            constraints += h["bounds"].constraints(v)
        elif power:
            constraints += self._node_power_constraints(v, h)
        # t_f / t̂ + (w_u / t̂) (1/K) Σ ||τ / τ_n||²: (3.13) in the instance's time unit.
        weight = self._weight_fraction * WHEEL_TRUST_REGION_FACTOR**2 / n_nodes
        objective = v.tf + weight * cp.sum_squares(v.u)
        return objective, constraints, h

    def _node_power_constraints(self, v: SubproblemVariables, h: dict) -> list:
        """(3.27)-(3.28) at the nodes, linearised as in ``baselines.ocp.adcs_power``; the
        energy t_f ∫_0^1 P dτ by the trapezoid rule (2.123), expanded about (t̄_f, S̄)."""
        n_nodes = self.nodes
        constraints, node_power = wheel_power_constraints(v, n_nodes, self.nu, h)
        if self.power_max_W is not None:
            h["power_max"] = cp.Parameter(nonneg=True, name="power_max_W")
            constraints.append(node_power <= h["power_max"])                      # (3.27)
        if self.energy_max_J is not None:
            weights = np.full(n_nodes, 1.0 / (n_nodes - 1))
            weights[[0, -1]] *= 0.5
            for name in ("energy_max", "tf_ref", "mean_ref", "product_ref"):
                h[name] = cp.Parameter(nonneg=True, name=f"node_{name}")
            energy = (h["tf_ref"] * (weights @ node_power) + h["mean_ref"] * v.tf
                      - h["product_ref"])
            constraints.append(energy <= h["energy_max"])                          # (3.28)
            h["weights"] = weights
        return constraints

    def update(self, handles, reference: Reference) -> None:
        h, s, veh = handles, self.scaling, self.vehicle
        x0 = np.zeros(self.nx)
        x0[3] = 1.0
        h["x_initial"].value = s.scale_x(x0)
        # Vector part of q_e = q_final^+ ⊗ q(t_f) (2.65), linear in q(t_f) = s_q q̄ + q_I.
        terminal = quat_left_matrix(quat_conjugate(self.q_final))[:3, :]
        h["terminal_map"].value = terminal
        h["terminal_offset"].value = terminal[:, 3] / self.scales.quaternion
        h["tf_min_bar"].value = TF_MIN_FRACTION * self.t_f_guess_s / s.time_scale_s
        h["tau_max_bar"].value = veh.wheel_torque_max_Nm / self.scales.torque_Nm
        h["rho_max_bar"].value = veh.wheel_momentum_max_Nms / self.scales.momentum_Nms
        h["omega_max_bar"].value = (self.omega_max_rad_s or 0.0) / self.scales.rate_rad_s
        if "bounds" in h:
            h["bounds"].update(reference, s, veh, omega_max_rad_s=self.omega_max_rad_s,
                               power_max_W=self.power_max_W, energy_max_J=self.energy_max_J)
            return
        j_r = veh.rotor_inertia_kg_m2
        if "coef_rho" in h:
            update_wheel_power(h, reference, s, j_r)
        if "power_max" in h:
            h["power_max"].value = self.power_max_W
        if "tf_ref" in h:
            mean_ref = float(h["weights"] @ adcs_power_W(reference.x[:, RHO_START:],
                                                         reference.u, j_r))
            h["energy_max"].value = self.energy_max_J
            h["tf_ref"].value = reference.t_f
            h["mean_ref"].value = mean_ref * s.time_scale_s  # multiplies t̄_f
            h["product_ref"].value = reference.t_f * mean_ref

    def initial_guess(self) -> Guess:
        s = np.linspace(0.0, 1.0, self.nodes)
        x = np.zeros((self.nodes, self.nx))
        if self.long_way:
            x[:, 0:4] = axis_angle_to_quat(self.path_axis, s * self.path_angle_rad)
        else:
            x[:, 0:4] = slerp(np.array([0.0, 0.0, 0.0, 1.0]), self.q_final, s)
        return Guess(x, np.zeros((self.nodes, self.nu)), self.t_f_guess_s)

    def defect(self, x_prop: np.ndarray, x_plan: np.ndarray) -> np.ndarray:
        """Quaternion error norm ||q_plan^+ ⊗ q_prop - q_I||_2 at each node (as (3.25)) [-]."""
        q_e = error_quaternion(x_plan[:, 0:4], x_prop[:, 0:4])
        q_e = np.where(q_e[:, 3:4] < 0, -q_e, q_e)
        return np.linalg.norm(q_e - np.array([0.0, 0.0, 0.0, 1.0]), axis=1)

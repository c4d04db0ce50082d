"""Bounds of the Minimum-Time Slew OCP that hold in continuous time, not only at the nodes.

The thesis imposes the wheel-momentum bound (3.9), the slew-rate bound (3.8) and the ADCS
power and energy bounds (3.27)-(3.28) at the K nodes. Between two nodes the FOH torque
(2.105) is linear in time, so each wheel momentum ρ_i(t) = ρ_i(t_k) + ∫ τ_i is a quadratic,
the body rate a linear image of it, and the wheel power |τ_i ρ_i| / J_r (B.38) the absolute
value of a cubic: node values say nothing about their extremes (a plan whose torques change
sign between nodes can meet a power bound of 1e-6 W at every node and draw 0.5 W in between).

Here each bound is imposed on the Bernstein control points of those polynomials on every
interval. A polynomial on [0, 1] lies in the convex hull of its Bernstein control points, so
these are sufficient conditions for the bound at every instant, not samples of it:

    ρ(s) = Σ_j b_j B_j,2(s):  b_0 = ρ_k,  b_1 = ρ_k + Δ τ_k / 2,  b_2 = ρ_{k+1}
    ω(s) = -J^-1 A_r ρ(s)    (the total momentum of a rest-to-rest slew from rest with zero
                              wheel momenta is zero at all times, J ω + A_r ρ_r = 0)
    τ_i ρ_i (s) = Σ_j c_j B_j,3(s):  c_0 = a_0 b_0,  c_1 = (2 a_0 b_1 + a_1 b_0) / 3,
                              c_2 = (a_0 b_2 + 2 a_1 b_1) / 3,  c_3 = a_1 b_2
    (a_0, a_1 = τ_i at the interval's ends, Δ = t_f / (K - 1), s = (t - t_k) / Δ)

so |ρ_i| <= ρ_max needs |b_1| <= ρ_max (the nodes carry b_0, b_2), ||ω|| <= ω_max needs
||J^-1 A_r b_j||_2 <= ω_max, the power Σ_i |τ_i ρ_i| / J_r <= P_max needs
Σ_i max_j |c_ij| / J_r <= P_max, and since ∫_0^1 B_j,3 = 1/4 the energy is at most
Δ Σ_k Σ_i Σ_j |c_ijk| / (4 J_r) <= E_max. The products (Δ τ, τ ρ) are linearised about
the reference trajectory as in (2.118); at a converged solution (zero trust-region step) the
linearisation is exact. The thesis is silent on between-node behaviour; a GNC engineer
certifies a command profile for all time, so this is the default (``continuous_bounds``).

All quantities are in the problem's scaled units (``baselines.scp.subproblem.Scaling``):
ρ̄ = ρ / s_ρ, τ̄ = τ / s_τ, t̄_f = t_f / s_t.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from baselines.scp.engine import Reference
from baselines.scp.subproblem import SubproblemVariables
from sc_envs.dynamics.attitude import RHO_START

__all__ = ["ContinuousBounds"]


class ContinuousBounds:
    """Bernstein control-point constraints of (3.8), (3.9), (3.27), (3.28) on every interval.

    Args:
        n_nodes: K.
        n_wheels: n_r.
        rate: add the between-node slew-rate constraint (3.8).
        power: add the power bound (3.27).
        energy: add the energy bound (3.28).
    """

    def __init__(self, n_nodes: int, n_wheels: int, *, rate: bool, power: bool,
                 energy: bool) -> None:
        self.n_int, self.n_wheels = n_nodes - 1, n_wheels
        self.rate, self.power, self.energy = rate, power, energy
        shape = (self.n_int, n_wheels)
        self.p = {name: cp.Parameter(shape, name=f"bernstein_{name}")
                  for name in ("beta_tau", "beta_tf", "beta_off")}
        self.p.update({name: cp.Parameter(nonneg=True, name=name)
                       for name in ("rho_max_bar", "omega_max_bar", "power_max_bar",
                                    "energy_max_bar", "energy_tf_ref", "energy_sum_ref",
                                    "energy_product_ref")})
        self.p["rate_map"] = cp.Parameter((3, n_wheels), name="bernstein_rate_map")
        for name in ("a0", "a1", "b0", "b2", "b1", "off0", "off1", "off2", "off3"):
            self.p[name] = cp.Parameter(shape, name=f"power_{name}")

    def constraints(self, v: SubproblemVariables) -> list:
        """The convex constraints on the scaled variables ``v``."""
        p = self.p
        rho, tau = v.x[:, RHO_START:], v.u
        # b̄_1 = ρ̄_k + β t̄_f τ̄_k, linearised in (t̄_f, τ̄_k): an auxiliary variable keeps the
        # rate cone DPP (a parameter map times a variable).
        b1 = cp.Variable((self.n_int, self.n_wheels), name="momentum_midpoint_bar")
        cons = [b1 == rho[:-1] + cp.multiply(p["beta_tau"], tau[:-1])
                + p["beta_tf"] * v.tf - p["beta_off"],
                cp.abs(b1) <= p["rho_max_bar"]]                                  # (3.9)
        if self.rate:
            cons.append(cp.norm(b1 @ p["rate_map"].T, 2, axis=1) <= p["omega_max_bar"])  # (3.8)
        if not (self.power or self.energy):
            return cons
        a0, a1, b0, b2 = tau[:-1], tau[1:], rho[:-1], rho[1:]

        def product(x, y, x_ref, y_ref):  # first-order expansion of x y, without its constant
            return cp.multiply(p[x_ref], y) + cp.multiply(p[y_ref], x)

        points = [product(a0, b0, "a0", "b0"),
                  (2 * product(a0, b1, "a0", "b1") + product(a1, b0, "a1", "b0")) / 3,
                  (product(a0, b2, "a0", "b2") + 2 * product(a1, b1, "a1", "b1")) / 3,
                  product(a1, b2, "a1", "b2")]
        slack = [cp.Variable((self.n_int, self.n_wheels), name=f"power_point{j}_bar")
                 for j in range(4)]
        for j, (point, s) in enumerate(zip(points, slack)):
            linear = point - p[f"off{j}"]
            cons += [s >= linear, s >= -linear]
        if self.power:
            peak = cp.Variable((self.n_int, self.n_wheels), name="power_peak_bar")
            cons += [peak >= s for s in slack]
            cons.append(cp.sum(peak, axis=1) <= p["power_max_bar"])              # (3.27)
        if self.energy:
            total = sum(cp.sum(s) for s in slack) / (4.0 * self.n_int)   # ∫ P dτ upper bound
            energy = (p["energy_tf_ref"] * total + p["energy_sum_ref"] * v.tf
                      - p["energy_product_ref"])                                  # t_f ∫ P dτ
            cons.append(energy <= p["energy_max_bar"])                            # (3.28)
        return cons

    def update(self, reference: Reference, scaling, vehicle, *, omega_max_rad_s,
               power_max_W, energy_max_J) -> None:
        """Set the parameters: bounds in scaled units and the linearisation about
        ``reference``."""
        p = self.p
        s_rho, s_tau = scaling.x_scale[RHO_START], scaling.u_scale[0]
        s_t, s_omega = scaling.time_scale_s, scaling.x_scale[4]
        beta = s_t * s_tau / (2.0 * self.n_int * s_rho)
        tau_ref = reference.u_bar
        rho_ref = reference.x_bar[:, RHO_START:]
        tf_ref = reference.tf_bar
        p["beta_tau"].value = np.full((self.n_int, self.n_wheels), beta * tf_ref)
        p["beta_tf"].value = beta * tau_ref[:-1]
        p["beta_off"].value = beta * tf_ref * tau_ref[:-1]
        p["rho_max_bar"].value = vehicle.wheel_momentum_max_Nms / s_rho
        rate_map = np.linalg.solve(vehicle.inertia_kg_m2, vehicle.actuator_jacobian)
        p["rate_map"].value = rate_map * s_rho / s_omega
        p["omega_max_bar"].value = (omega_max_rad_s or 0.0) / s_omega
        a0, a1, b0, b2 = tau_ref[:-1], tau_ref[1:], rho_ref[:-1], rho_ref[1:]
        b1 = b0 + beta * tf_ref * a0
        for name, value in (("a0", a0), ("a1", a1), ("b0", b0), ("b2", b2), ("b1", b1)):
            p[name].value = value
        # Constant of each linearised control point: the expansion of x y is
        # x̄ y + ȳ x - x̄ ȳ, so a point's constant is minus its reference value.
        points_ref = [a0 * b0, (2 * a0 * b1 + a1 * b0) / 3, (a0 * b2 + 2 * a1 * b1) / 3,
                      a1 * b2]
        for j, value in enumerate(points_ref):
            p[f"off{j}"].value = value
        j_r = vehicle.rotor_inertia_kg_m2
        power_scale = s_tau * s_rho / j_r                       # P = power_scale * τ̄ ρ̄ [W]
        p["power_max_bar"].value = (power_max_W or 0.0) / power_scale
        sum_ref = float(sum(np.sum(np.abs(c)) for c in points_ref) / (4.0 * self.n_int))
        p["energy_tf_ref"].value = tf_ref
        p["energy_sum_ref"].value = sum_ref
        p["energy_product_ref"].value = tf_ref * sum_ref
        p["energy_max_bar"].value = (energy_max_J or 0.0) / (power_scale * s_t)

"""The slew plan's wheel momenta, body rate, ADCS power and energy in continuous time.

A PTR plan is a first-order-hold torque profile (2.105) on K nodes. Its wheel momenta follow
from ρ̇_r = τ_r exactly: on interval k, with s = (t - t_k) / Δ in [0, 1] and Δ = t_f / (K-1),

    ρ(s) = ρ_k + Δ (s τ_k + s²/2 (τ_{k+1} - τ_k)),   ρ_{k+1} = ρ_k + Δ (τ_k + τ_{k+1}) / 2,

from ρ(0) = 0, which is the open-loop propagation of the commanded torques, not the plan's
own node values. The total angular momentum of a slew from rest with zero wheel momenta stays
zero (no external torque), so the body rate is ω(t) = -J^-1 A_r ρ(t) exactly. The power
(B.38) P = Σ_i |τ_i ρ_i| / J_r and the energy (B.39) E = ∫ P dt are evaluated on
``SAMPLES_PER_INTERVAL`` equal sub-steps per interval (E by the composite Simpson rule, whose
error on these piecewise cubics is below 1e-6 relative for K >= 10; extremes of ρ_i exactly,
at the zero of τ_i).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sc_envs.spacecraft import AgileImager

__all__ = ["SAMPLES_PER_INTERVAL", "ContinuousProfile", "continuous_profile"]

#: Sub-steps per FOH interval of the continuous-time evaluation (even, for Simpson's rule).
SAMPLES_PER_INTERVAL = 64


@dataclass(frozen=True)
class ContinuousProfile:
    """Extremes and integrals of an FOH torque plan over [0, t_f].

    Attributes:
        peak_power_W: max_t Σ_i |τ_i ρ_i| / J_r (B.38) [W].
        energy_J: ∫_0^{t_f} P dt (B.39) [J].
        peak_rate_rad_s: max_t ||ω(t)||_2 [rad/s].
        peak_momentum_Nms: max_t max_i |ρ_i(t)| [N m s].
        node_momenta_Nms: ρ(t_k) of the propagation, (K, n_r) [N m s].
    """

    peak_power_W: float
    energy_J: float
    peak_rate_rad_s: float
    peak_momentum_Nms: float
    node_momenta_Nms: np.ndarray


def continuous_profile(t_f: float, u_nodes, vehicle: AgileImager,
                       samples: int = SAMPLES_PER_INTERVAL) -> ContinuousProfile:
    """Evaluate the FOH torque plan ``u_nodes`` (K, n_r) [N m] over ``t_f`` [s] from rest."""
    tau = np.asarray(u_nodes, dtype=np.float64)
    if samples < 2 or samples % 2:
        raise ValueError(f"continuous_profile: samples must be even and >= 2, got {samples!r}")
    n_int = tau.shape[0] - 1
    delta = float(t_f) / n_int
    lo, hi = tau[:-1], tau[1:]
    rho_nodes = np.concatenate([np.zeros((1, tau.shape[1])),
                                np.cumsum(0.5 * delta * (lo + hi), axis=0)])
    s = np.linspace(0.0, 1.0, samples + 1)[None, :, None]                       # (1, m+1, 1)
    tau_s = (1.0 - s) * lo[:, None] + s * hi[:, None]                          # (N, m+1, n_r)
    rho_s = rho_nodes[:-1, None] + delta * (s * lo[:, None] + 0.5 * s**2 * (hi - lo)[:, None])
    power = np.sum(np.abs(tau_s * rho_s), axis=-1) / vehicle.rotor_inertia_kg_m2  # (N, m+1)
    simpson = np.ones(samples + 1)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    energy = float(np.sum(power @ simpson) * delta / (3.0 * samples))
    rate_map = np.linalg.solve(vehicle.inertia_kg_m2, vehicle.actuator_jacobian)
    rate = np.linalg.norm(rho_s @ rate_map.T, axis=-1)
    # Extremes of each quadratic ρ_i(s): the ends, and the vertex where τ_i(s) = 0.
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(lo != hi, lo / (lo - hi), -1.0)
    inside = (vertex > 0.0) & (vertex < 1.0)
    v = np.where(inside, vertex, 0.0)
    rho_vertex = rho_nodes[:-1] + delta * (v * lo + 0.5 * v**2 * (hi - lo))
    peak_momentum = max(float(np.max(np.abs(rho_nodes))),
                        float(np.max(np.abs(np.where(inside, rho_vertex, 0.0)), initial=0.0)))
    return ContinuousProfile(float(np.max(power)), energy, float(np.max(rate)), peak_momentum,
                             rho_nodes)

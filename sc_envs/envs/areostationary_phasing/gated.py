"""What ``areostationary_phasing_v1`` changes in the task: a gated reward (orbit first, spacing
only inside the radius/eccentricity gate) and a thrust map on which zero is easy to choose.
Pure functions on float64 arrays, used by the env shell and by the controllers (the passivity
policies invert ``thrust_from_action`` with ``action_from_thrust``). With the v0 parameters
(``thrust_dead_zone`` 0, ``thrust_exponent`` 1, ``gated_reward`` False) nothing here is used.

Notation (as ``areostationary_phasing.core``):
    h_i = r_i^2 ω_i          specific angular momentum of the planar orbit [m^2/s]
    e_i                      osculating eccentricity, |e| of (2.19)-(2.20) in polar form
    ρ_i = |r_i - r_d|        radius error [m]
    g_i                      gate: ρ_i <= gate_radius_m and e_i <= gate_eccentricity
    s_i                      mean |e_l| of the agent's links [rad] (as the v0 reward)
    θ_d = 2π/N               desired link angle (6.34)
    δ, p                     dead zone and exponent of the thrust map
"""

from __future__ import annotations

import numpy as np

from sc_envs.constants import SOL_S
from sc_envs.envs.areostationary_phasing.params import AreostationaryParams

__all__ = [
    "V1_OPTIONS",
    "action_from_thrust",
    "eccentricities",
    "gated_lost_cost",
    "gated_step_rewards",
    "in_gate",
    "link_mean_errors",
    "orbit_cost_rate_max",
    "thrust_from_action",
]

#: The ``AreostationaryParams`` fields that make v1 (the rest as v0). δ = 0.1 gives every
#: action within ±0.1 of zero exactly zero thrust (a deterministic policy reaches it without
#: aiming at a point); p = 3 makes thrust grow as the cube beyond it, so exploration noise
#: of std 0.1-0.4 around zero costs ~1e-4-1e-2 of the bound, while full thrust stays at
#: |a| = 1 and the passivity law's sub-mN commands (1e-6 N: |a| = 0.119) stay representable.
V1_OPTIONS = {"thrust_dead_zone": 0.1, "thrust_exponent": 3.0, "gated_reward": True,
              "orbit_observation": True}


def thrust_from_action(params: AreostationaryParams, action: np.ndarray) -> np.ndarray:
    """Per-axis thrust [N] of actions in [-1, 1]: τ = τ_max sign(a) ((|a| - δ)/(1 - δ))^p for
    |a| > δ, 0 within the dead zone |a| <= δ. v0 (δ = 0, p = 1): τ = τ_max a exactly."""
    if params.thrust_dead_zone == 0.0 and params.thrust_exponent == 1.0:
        return action * params.thrust_max_N
    dead = params.thrust_dead_zone
    beyond = np.maximum(np.abs(action) - dead, 0.0) / (1.0 - dead)
    return np.sign(action) * beyond**params.thrust_exponent * params.thrust_max_N


def action_from_thrust(params: AreostationaryParams, thrust_N: np.ndarray) -> np.ndarray:
    """The action in [-1, 1] whose thrust is ``thrust_N`` saturated to ±τ_max (the inverse of
    ``thrust_from_action``; a zero thrust gives 0, any other the edge of the dead zone or
    beyond). v0: clip(τ/τ_max, -1, 1)."""
    scaled = np.minimum(np.maximum(thrust_N / params.thrust_max_N, -1.0), 1.0)
    if params.thrust_dead_zone == 0.0 and params.thrust_exponent == 1.0:
        return scaled
    dead = params.thrust_dead_zone
    magnitude = np.abs(scaled) ** (1.0 / params.thrust_exponent)
    return np.where(scaled == 0.0, 0.0, np.sign(scaled) * (dead + (1.0 - dead) * magnitude))


def eccentricities(params: AreostationaryParams, states: np.ndarray) -> np.ndarray:
    """Osculating eccentricity of each satellite's planar two-body orbit, (N,).

    (2.19) in the polar frame of (6.6): with h = r^2 ω, e = (h^2/(μ r) - 1) e_r - (h v/μ) e_θ,
    and e = |e| (2.20). Mars' μ only (the moons and the thrust perturb it)."""
    radius, speed, rate = states[:, 0], states[:, 1], states[:, 2]
    h = radius * radius * rate
    mu = params.mu_m3_s2
    return np.hypot(h * h / (mu * radius) - 1.0, h * speed / mu)


def in_gate(params: AreostationaryParams, states: np.ndarray,
            ecc: np.ndarray | None = None) -> np.ndarray:
    """g_i: |r_i - r_d| <= gate_radius_m and e_i <= gate_eccentricity, (N,) bool."""
    ecc = eccentricities(params, states) if ecc is None else ecc
    return ((np.abs(states[:, 0] - params.radius_desired_m) <= params.gate_radius_m)
            & (ecc <= params.gate_eccentricity))


def link_mean_errors(spacing_err_rad: np.ndarray) -> np.ndarray:
    """s_i: mean |e_l| over agent i's links (one for the chain's ends, two inside) [rad]."""
    padded = np.abs(np.concatenate(([0.0], spacing_err_rad, [0.0])))
    links = np.full(padded.size - 1, 2.0)
    links[[0, -1]] = 1.0
    return (padded[:-1] + padded[1:]) / links


def orbit_cost_rate_max(params: AreostationaryParams) -> float:
    """The largest orbit term per sol, w_o (B + B) with B = radius_band_m / gate_radius_m
    (each of its two parts capped at B): what a lost satellite's agents pay per remaining sol."""
    return params.orbit_cost_weight * 2.0 * params.radius_band_m / params.gate_radius_m


def gated_step_rewards(params: AreostationaryParams, states: np.ndarray,
                       spacing_err_rad: np.ndarray, thrust_N: np.ndarray,
                       ecc: np.ndarray | None = None) -> np.ndarray:
    """Per-agent reward of one v1 step, in units of one sol of the best spacing score:

        r_i = (h/sol) [g_i max(0, 1 - s_i/θ_d) - w_o (min(ρ_i/ρ_g, B) + min(e_i/e_g, B))]
              - w Δv_i,

    ρ_g = gate_radius_m, e_g = gate_eccentricity, B = radius_band_m/ρ_g, w_o =
    orbit_cost_weight, w = delta_v_weight_per_m_s, Δv_i = (|τ_r| + |τ_θ|) h/m as v0. The
    spacing score is 0 outside the gate whatever the spacing (orbit first, the OrbitZoo
    kind of gate), 1 at the desired spacing (6.34) and 0 at an error of θ_d (the batch
    deployment's), so an agent gains nothing from spacing while off the orbit.

    Args:
        params: task parameters; states: (N, 4); spacing_err_rad: (M,) [rad];
        thrust_N: (N, 2) applied [N]; ecc: ``eccentricities(params, states)`` if computed.

    Returns:
        (N,) rewards.
    """
    ecc = eccentricities(params, states) if ecc is None else ecc
    gate = in_gate(params, states, ecc)
    spacing = np.maximum(1.0 - link_mean_errors(spacing_err_rad) / params.spacing_desired_rad,
                         0.0)
    cap = params.radius_band_m / params.gate_radius_m
    orbit = (np.minimum(np.abs(states[:, 0] - params.radius_desired_m) / params.gate_radius_m,
                        cap)
             + np.minimum(ecc / params.gate_eccentricity, cap))
    step_sols = params.control_step_s / SOL_S
    delta_v = np.abs(thrust_N).sum(axis=-1) * (params.control_step_s / params.mass_kg)
    return (step_sols * (np.where(gate, spacing, 0.0) - params.orbit_cost_weight * orbit)
            - params.delta_v_weight_per_m_s * delta_v)


def gated_lost_cost(params: AreostationaryParams, t_s: float) -> np.ndarray:
    """Per-agent terminal cost when a satellite leaves the radius band at ``t_s`` [s]: the
    largest orbit term (``orbit_cost_rate_max``) times the remaining episode time [sol], the
    same for every agent, so that losing a satellite never pays. Returns (N,) (<= 0)."""
    remaining_sols = max(params.n_steps * params.control_step_s - t_s, 0.0) / SOL_S
    return np.full(params.n_satellites, -orbit_cost_rate_max(params) * remaining_sols)

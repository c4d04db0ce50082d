"""Slew bounds in continuous time: the evaluation of an FOH plan between its nodes, and the
Bernstein control-point constraints that keep power, energy, rate and momentum bounded there."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from baselines.ocp.slew.continuous import continuous_profile
from baselines.ocp.slew.solve import BOUND_TOLERANCE, solve_min_time_slew
from sc_envs.dynamics.attitude import RHO_START, gyrostat_rhs
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
J_R = VEHICLE.rotor_inertia_kg_m2
AXIS_111 = np.ones(3) / np.sqrt(3)


def test_constant_torque_profile_has_the_analytic_energy_and_peaks():
    """τ constant: ρ = τ t, P = Σ τ_i² t / J_r, E = Σ τ_i² t_f² / (2 J_r)."""
    tau = np.array([0.01, -0.02, 0.03, 0.0])
    t_f = 7.0
    profile = continuous_profile(t_f, np.tile(tau, (11, 1)), VEHICLE)
    assert profile.energy_J == pytest.approx(np.sum(tau**2) * t_f**2 / (2 * J_R), rel=1e-12)
    assert profile.peak_power_W == pytest.approx(np.sum(tau**2) * t_f / J_R, rel=1e-12)
    assert profile.peak_momentum_Nms == pytest.approx(0.03 * t_f, rel=1e-12)
    rate_map = np.linalg.solve(VEHICLE.inertia_kg_m2, VEHICLE.actuator_jacobian)
    assert profile.peak_rate_rad_s == pytest.approx(np.linalg.norm(rate_map @ tau) * t_f,
                                                    rel=1e-12)


def test_sign_changes_between_nodes_are_seen():
    """Torques alternating sign at every node have zero power at the nodes, not between."""
    tau = 0.05 * np.array([[1.0, -1.0, 1.0, -1.0]]) * (-1.0) ** np.arange(9)[:, None]
    profile = continuous_profile(8.0, tau, VEHICLE)
    rho = profile.node_momenta_Nms
    assert np.allclose(rho, 0.0, atol=1e-15)  # each interval integrates to zero
    # Within interval 0: ρ(s) = Δ τ_0 (s - s²), τ(s) = τ_0 (1 - 2 s); the momentum peaks at
    # s = 1/2 (Δ τ / 4) and |τ ρ| at s = (3 - √3) / 6.
    delta = 1.0
    assert profile.peak_momentum_Nms == pytest.approx(delta * 0.05 / 4, rel=1e-12)
    s = (3 - math.sqrt(3)) / 6
    peak = 4 * 0.05**2 * delta * (1 - 2 * s) * (s - s**2) / J_R
    assert profile.peak_power_W == pytest.approx(peak, rel=1e-3)  # 64 samples an interval


def test_profile_matches_an_open_loop_propagation_of_a_plan():
    """ρ from the exact integral of the FOH torques equals the nonlinear propagation, and
    the body rate is -J^-1 A_r ρ at every instant (zero total momentum)."""
    result = solve_min_time_slew(AXIS_111, 60.0)
    assert result.converged
    t_f, u = result.final_time_s, result.scp.u
    profile = continuous_profile(t_f, u, VEHICLE)
    np.testing.assert_allclose(profile.node_momenta_Nms, result.scp.x_propagated[:, RHO_START:],
                               rtol=0, atol=2e-10)  # measured 2.8e-11 (solve_ivp rtol 1e-10)
    t_nodes = np.linspace(0.0, t_f, u.shape[0])

    def rhs(t, x):
        tau = np.array([np.interp(t, t_nodes, col) for col in u.T])
        return gyrostat_rhs(x, tau, VEHICLE)

    x0 = np.r_[0.0, 0.0, 0.0, 1.0, np.zeros(7)]
    fine = np.linspace(0.0, t_f, 30 * 64 + 1)
    sol = solve_ivp(rhs, (0.0, t_f), x0, t_eval=fine, rtol=1e-10, atol=1e-12, max_step=0.05)
    rate_map = np.linalg.solve(VEHICLE.inertia_kg_m2, VEHICLE.actuator_jacobian)
    np.testing.assert_allclose(sol.y[4:7].T, -(sol.y[RHO_START:].T @ rate_map.T), atol=1e-8)
    # the peaks on the 64-per-interval grid: measured 4.7e-10 and 3.3e-10 apart
    assert np.max(np.linalg.norm(sol.y[4:7], axis=0)) == pytest.approx(
        profile.peak_rate_rad_s, rel=2e-9)
    assert np.max(np.abs(sol.y[RHO_START:])) == pytest.approx(profile.peak_momentum_Nms,
                                                              rel=2e-9)
    assert result.peak_rate_rad_s == profile.peak_rate_rad_s
    assert result.energy_J == pytest.approx(profile.energy_J, rel=1e-12)


@pytest.mark.parametrize(("bound", "value"), [("power_max_W", 4.0), ("omega_max_rad_s", 0.02)],
                         ids=["power", "rate"])
def test_node_only_bounds_are_reported_and_continuous_ones_hold(bound, value):
    """In the thesis' node-only form the plan exceeds the bound between nodes (power by
    0.7 %, rate by 17 % here: torques change sign between nodes), which the status says;
    imposed on the Bernstein control points the bound holds at every instant."""
    peak = {"power_max_W": "peak_power_W", "omega_max_rad_s": "peak_rate_rad_s"}[bound]
    nodes_only = solve_min_time_slew(AXIS_111, 60.0, continuous_bounds=False, **{bound: value})
    assert nodes_only.status == "converged_at_nodes" and not nodes_only.converged
    assert nodes_only.bounds_hold_between_nodes is False
    assert getattr(nodes_only, peak) > value * (1 + BOUND_TOLERANCE)
    assert "between nodes" in nodes_only.scp.message
    held = solve_min_time_slew(AXIS_111, 60.0, **{bound: value})
    assert held.converged and held.bounds_hold_between_nodes, held.scp.message
    assert getattr(held, peak) <= value * (1 + BOUND_TOLERANCE)
    assert held.final_time_s >= nodes_only.final_time_s * (1 - 1e-6)


def test_momentum_bound_holds_between_nodes_on_a_momentum_limited_slew():
    """About z above ~106 deg the wheels ride their momentum bound; between nodes the
    node-only plan exceeds it, the Bernstein-bounded plan does not."""
    nodes_only = solve_min_time_slew([0, 0, 1], 170.0, continuous_bounds=False)
    held = solve_min_time_slew([0, 0, 1], 170.0)
    rho_max = VEHICLE.wheel_momentum_max_Nms
    assert nodes_only.peak_momentum_Nms > rho_max * (1 + BOUND_TOLERANCE)
    assert nodes_only.status == "converged_at_nodes"
    assert held.converged and held.peak_momentum_Nms <= rho_max * (1 + BOUND_TOLERANCE)


def test_a_power_bound_the_nodes_cannot_see_is_never_reported_converged():
    """1e-6 W for a 60 deg slew: node-only, the plan hides 600 times the bound between nodes;
    the report says so instead of "converged"."""
    result = solve_min_time_slew(AXIS_111, 60.0, power_max_W=1e-6, continuous_bounds=False)
    assert not result.converged and result.status != "converged"
    assert result.peak_power_W > 10 * 1e-6  # what the nodes did not show

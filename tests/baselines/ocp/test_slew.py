"""Minimum-Time Slew OCP (3.4)-(3.12) with PTR: analytic principal-axis optima, non-principal
axes, constraints, regularisation and solver agreement."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from baselines.ocp.slew.solve import (
    BOUND_TOLERANCE,
    SLEW_SETTINGS,
    MinTimeSlewProblem,
    eigenaxis_time_s,
    principal_axis_min_time_s,
    solve_min_time_slew,
)
from baselines.scp.engine import solve_ptr
from sc_envs.dynamics.attitude import gyrostat_jacobians, gyrostat_rhs
from sc_envs.dynamics.quaternion import (
    attitude_error_angle_rad,
    axis_angle_to_quat,
    random_quaternion,
)
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
RHO_MAX, TAU_MAX = VEHICLE.wheel_momentum_max_Nms, VEHICLE.wheel_torque_max_Nm
RANDOM_AXES = np.random.default_rng(2021).standard_normal((2, 3))


def _random_states(rng, n):
    """n gyrostat states with unit q, |ω| ~ 0.1 rad/s, |ρ_r| <= ρ_max, and torques."""
    x = np.concatenate([random_quaternion(rng, (n,)), 0.1 * rng.standard_normal((n, 3)),
                        rng.uniform(-RHO_MAX, RHO_MAX, (n, 4))], axis=1)
    return x, rng.uniform(-TAU_MAX, TAU_MAX, (n, 4))


def _relative_error(value, reference):
    return np.max(np.abs(value - reference)) / np.max(np.abs(reference))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_right_hand_sides_equal_gyrostat_rhs_and_jacobians(seed):
    """The problem's own kernels (single-state float ``defect_dynamics`` and the batched
    ``dynamics`` / ``jacobians`` used by the discretisation) equal the reference kernels."""
    rng = np.random.default_rng(seed)
    problem = MinTimeSlewProblem(VEHICLE, axis_angle_to_quat(np.ones(3), 1.0))
    x, u = _random_states(rng, 200)
    reference = gyrostat_rhs(x, u, VEHICLE)
    single = np.stack([problem.defect_dynamics(xk, uk) for xk, uk in zip(x, u)])
    assert _relative_error(single, reference) < 1e-12
    for xk, uk, rk in zip(x[:20], u[:20], reference[:20]):  # per state, not only overall
        assert _relative_error(problem.defect_dynamics(xk, uk), rk) < 1e-12
    assert _relative_error(problem.dynamics(x, u), reference) < 1e-12
    a, b = problem.jacobians(x, u)
    a_ref, b_ref = gyrostat_jacobians(x, u, VEHICLE)
    assert _relative_error(a, a_ref) < 1e-12 and _relative_error(b, b_ref) < 1e-12
    # Broadcast leading axes, as the reference kernels allow.
    grid = x[:6].reshape(2, 3, 11)
    assert _relative_error(problem.dynamics(grid, u[0]), gyrostat_rhs(grid, u[0], VEHICLE)) < 1e-12
    assert problem.jacobians(x[0], u[:5])[0].shape == (5, 11, 11)


def test_principal_axis_closed_form_values():
    # x: ||A_r^T e_x||_1 = 2.72, J_xx = 8.5: a = 0.0192 rad/s², bang-bang for all θ <= 180°.
    a_x = TAU_MAX * 2.72 / 8.5
    theta = np.deg2rad(60.0)
    assert principal_axis_min_time_s(VEHICLE, 0, theta) == pytest.approx(2 * np.sqrt(theta / a_x))
    # z: ||A_r^T e_z||_1 = 1.04, J_zz = 6: ω_m = 0.8 * 1.04 / 6, momentum-limited above ~106°.
    a_z, w_z = TAU_MAX * 1.04 / 6.0, RHO_MAX * 1.04 / 6.0
    theta_switch = w_z**2 / a_z
    assert np.rad2deg(theta_switch) == pytest.approx(106.0, abs=0.5)
    big = np.deg2rad(170.0)
    assert principal_axis_min_time_s(VEHICLE, 2, big) == pytest.approx(big / w_z + w_z / a_z)
    # Continuous across the switch.
    below = principal_axis_min_time_s(VEHICLE, 2, theta_switch * (1 - 1e-9))
    above = principal_axis_min_time_s(VEHICLE, 2, theta_switch * (1 + 1e-9))
    assert below == pytest.approx(above, rel=1e-8)


@pytest.mark.parametrize("axis_index", [0, 1, 2])
def test_eigenaxis_time_equals_closed_form_about_principal_axes(axis_index):
    for angle in np.deg2rad([10.0, 120.0, 175.0]):
        assert eigenaxis_time_s(VEHICLE, np.eye(3)[axis_index], angle) == pytest.approx(
            principal_axis_min_time_s(VEHICLE, axis_index, angle), rel=1e-9)


@pytest.mark.parametrize("angle_deg", [10.0, 75.0, 170.0])
@pytest.mark.parametrize("axis_index", [0, 1, 2])
def test_principal_axis_slew_matches_closed_form(axis_index, angle_deg):
    """K = 30 leaves a node-spacing bias of +0.02 % (the bang-bang switch falls inside an FOH
    interval); z at 170° is momentum-limited (bang-coast-bang), +0.1 % with the momentum
    bound held between the nodes. The plan's torques are feasible in continuous time, so it
    cannot beat the optimum.

    Measured biases: +1.980e-4 to +1.983e-4 in every case but z at 170° (+9.88e-4); the
    bounds leave 5e-5 above them, four times the shift a converged SCP t_f can show between
    iterates (SLEW_SETTINGS). Relative defects measured <= 1.7e-6."""
    result = solve_min_time_slew(np.eye(3)[axis_index], angle_deg, nodes=30)
    assert result.converged, result.scp.message
    exact = principal_axis_min_time_s(VEHICLE, axis_index, np.deg2rad(angle_deg))
    bias_max = 1.04e-3 if (axis_index, angle_deg) == (2, 170.0) else 2.5e-4
    assert -1e-6 < result.final_time_s / exact - 1.0 < bias_max
    assert result.relative_defect < 1e-5 and result.bounds_hold_between_nodes


def _check_slew_solution(result, axis, angle_deg):
    """Measured over the three axes of the 60° test: 5-6 iterations, max defect 5.4e-11 to
    1.6e-8 (it grows with the last step, which varies 300x between axes: bound 1e-6),
    propagated terminal error 1.1e-10 to 3.2e-8 rad (bound 2e-7), and rounding-level
    terminal conditions (1e-14 rad, 3e-11, 1e-15 rad/s: bounds 1e-12, 2e-10, 1e-13)."""
    scp = result.scp
    assert scp.converged and scp.iterations <= 20, scp.message
    assert scp.max_defect < 1e-6
    x, u = scp.x, scp.u
    q_target = axis_angle_to_quat(axis, np.deg2rad(angle_deg))
    assert attitude_error_angle_rad(q_target, x[-1, :4]) < 1e-12           # (3.12)
    assert attitude_error_angle_rad(q_target, scp.x_propagated[-1, :4]) < 2e-7
    assert np.allclose(x[0], np.r_[0, 0, 0, 1, np.zeros(7)], atol=2e-10)    # (3.11)
    assert np.max(np.abs(x[-1, 4:7])) < 1e-13                               # ω(t_f) = 0
    assert np.max(np.abs(x[:, 7:])) <= RHO_MAX * (1 + 1e-6)                 # (3.9)
    assert np.max(np.abs(u)) <= TAU_MAX * (1 + 1e-6)                        # (3.10)
    # The plan's quaternions satisfy the linearised kinematics; their norm is off by the
    # second-order error of the last step (J_tr <= ε_tr with w_tr = 0.003: up to ~1e-5, the
    # bound kept because the last step depends on the iteration path; measured <= 1.1e-8).
    assert np.max(np.abs(np.linalg.norm(x[:, :4], axis=1) - 1)) < 3e-5
    # Torque saturation: a minimum-time slew uses the wheels at their limits (Fig. 3.6);
    # measured 97-98 % of the node torques within 1 % of the limit.
    assert np.mean(np.abs(u) > 0.99 * TAU_MAX) > 0.9


@pytest.mark.parametrize("axis", [np.ones(3) / np.sqrt(3), *RANDOM_AXES],
                         ids=["111", "random0", "random1"])
def test_non_principal_60_degree_slews(axis):
    axis = axis / np.linalg.norm(axis)
    result = solve_min_time_slew(axis, 60.0)
    _check_slew_solution(result, axis, 60.0)
    # No slower than the fastest eigenaxis manoeuvre (feasible, so an upper bound), up to the
    # node-spacing bias; the thesis notes the optimum is generally not an eigenaxis slew.
    assert result.final_time_s <= eigenaxis_time_s(VEHICLE, axis, np.deg2rad(60.0)) * 1.001
    assert 0 < result.energy_J <= result.peak_power_W * result.final_time_s
    assert result.peak_power_W < 15.0 and result.energy_J < 150.0  # thesis Figs. 3.7-3.8


def test_control_regularisation_changes_final_time_by_less_than_0p1_percent():
    axis, angle = np.ones(3) / np.sqrt(3), np.deg2rad(60.0)
    settings = dataclasses.replace(SLEW_SETTINGS, max_iterations=40, compute_defect=False)
    times = []
    for weight in (0.0, 1e-3):
        problem = MinTimeSlewProblem(VEHICLE, axis_angle_to_quat(axis, angle), 30,
                                     control_weight_s=weight)
        result = solve_ptr(problem, settings)
        assert result.converged, result.message
        times.append(result.t_f)
    assert abs(times[1] / times[0] - 1) < 1e-6  # measured 1.3e-9


@pytest.mark.parametrize("omega_max", [0.02, 0.05])
def test_slew_rate_bound(omega_max):
    axis = np.ones(3) / np.sqrt(3)
    free = solve_min_time_slew(axis, 60.0)
    bounded = solve_min_time_slew(axis, 60.0, omega_max_rad_s=omega_max)
    assert bounded.converged, bounded.scp.message
    rates = np.linalg.norm(bounded.scp.x[:, 4:7], axis=1)
    assert rates.max() <= omega_max * (1 + 1e-6)                            # (3.8)
    assert bounded.final_time_s >= free.final_time_s * (1 - 1e-6)
    # Rotating 60° at most at ω_max takes at least θ / ω_max.
    assert bounded.final_time_s >= np.deg2rad(60.0) / omega_max * (1 - 1e-3)


def test_clarabel_agrees_with_qoco():
    axis = np.array([0.3, -0.5, 0.8])
    qoco = solve_min_time_slew(axis, 60.0, solver="QOCO")
    clarabel = solve_min_time_slew(axis, 60.0, solver="CLARABEL")
    assert qoco.converged and clarabel.converged
    # measured 9.5e-11 apart (3.5e-9 on the 111 axis); 1e-6 allows another last iterate
    assert clarabel.final_time_s == pytest.approx(qoco.final_time_s, rel=1e-6)


@pytest.mark.parametrize("kwargs", [dict(axis=[0, 0, 0], angle_deg=30.0),
                                    dict(axis=[1, 0, 0], angle_deg=float("nan")),
                                    dict(axis=[1, 0, 0], angle_deg=0.0),
                                    dict(axis=[1, 0, 0], angle_deg=360.0),
                                    dict(axis=[1, 0, 0], angle_deg=-720.0),
                                    dict(axis=[1, 0, 0], angle_deg=1e9),
                                    dict(axis=[1, 0, 0], angle_deg=1e-13),
                                    dict(axis=[1, 0, 0], angle_deg=30.0, nodes=2)])
def test_bad_inputs_raise_value_error(kwargs):
    with pytest.raises(ValueError, match=r"solve_min_time_slew|nodes"):
        solve_min_time_slew(**kwargs)


@pytest.mark.parametrize("bounds", [dict(power_max_W=4.0), dict(energy_max_J=60.0),
                                    dict(power_max_W=7.0, energy_max_J=80.0)],
                         ids=["power", "energy", "both"])
def test_power_and_energy_bounds_hold_in_continuous_time(bounds):
    """(3.27)-(3.28): the unconstrained 60° slew peaks at 9.9 W and uses 105 J; with the
    bounds the FOH torques keep them at every instant (Bernstein control points), up to the
    last trust-region step (``BOUND_TOLERANCE``)."""
    axis = np.ones(3) / np.sqrt(3)
    free = solve_min_time_slew(axis, 60.0)
    bounded = solve_min_time_slew(axis, 60.0, **bounds)
    assert bounded.converged and bounded.bounds_hold_between_nodes, bounded.scp.message
    assert bounded.relative_defect < 1e-4
    if "power_max_W" in bounds:
        assert free.peak_power_W > bounds["power_max_W"]
        assert bounded.peak_power_W <= bounds["power_max_W"] * (1 + BOUND_TOLERANCE)
    if "energy_max_J" in bounds:
        assert free.energy_J > bounds["energy_max_J"]
        assert bounded.energy_J <= bounds["energy_max_J"] * (1 + BOUND_TOLERANCE)
    assert bounded.final_time_s > free.final_time_s


@pytest.mark.parametrize("axis", [np.array([0.0, 0.0, 1.0]), np.ones(3) / np.sqrt(3)],
                         ids=["z", "111"])
def test_half_turn_converges(axis):
    """At θ = 180° a terminal constraint on q_v(t_f) itself loses rank; the error-quaternion
    form used here does not."""
    result = solve_min_time_slew(axis, 180.0)
    assert result.converged and result.scp.iterations <= 20, result.scp.message
    q_target = axis_angle_to_quat(axis, np.pi)
    # measured (z, 111): terminal error 7.7e-14 / 2.0e-14 rad (rounding: bound 1e-12),
    # defect 7.7e-11 / 3.1e-8 (bound 1e-6, as for the 60° slews)
    assert attitude_error_angle_rad(q_target, result.scp.x[-1, :4]) < 1e-12
    assert result.scp.max_defect < 1e-6
    assert result.final_time_s <= eigenaxis_time_s(VEHICLE, axis, np.pi) * 1.001


def test_large_non_principal_slew_that_two_cycled_converges_in_one_attempt():
    # Slew-v0's seed-9 target: in the thesis' units with w_tr = 0.1, PTR alternated between
    # two iterates until N_max; in the instance's own units one attempt converges.
    axis, angle = (-0.43242071, 0.13080281, -0.89213393), 139.95613492563217
    single = solve_min_time_slew(axis, angle)
    assert single.converged and single.iterations <= 20, single.scp.message
    # measured: 9 iterations, relative defect 1.75e-7
    assert single.relative_defect < 1e-6 and single.bounds_hold_between_nodes
    # A minimum-time slew is never slower than the fastest eigenaxis manoeuvre.
    assert single.final_time_s <= single.eigenaxis_time_s


@pytest.mark.parametrize("bounds", [{}, dict(omega_max_rad_s=0.05, power_max_W=5.0,
                                             energy_max_J=90.0)], ids=["plain", "bounded"])
def test_memory_preflight_counts_the_parameters_the_subproblem_has(bounds):
    """The per-node parameter count behind the memory refusal covers the built subproblem
    (cvxpy's dense array grows with it) to within 5 %, from above."""
    from baselines.ocp.slew.solve import (
        BOUNDED_PARAMETER_ENTRIES_PER_NODE,
        PARAMETER_ENTRIES_PER_NODE,
    )
    from baselines.scp.ptr_memory import ptr_parameters_per_node
    from baselines.scp.subproblem import ConvexSubproblem

    per_node = BOUNDED_PARAMETER_ENTRIES_PER_NODE if bounds else PARAMETER_ENTRIES_PER_NODE
    for nodes in (30, 90):
        problem = MinTimeSlewProblem(VEHICLE, axis_angle_to_quat(np.ones(3), 1.0), nodes,
                                     **bounds)
        count = sum(p.size for p in ConvexSubproblem(problem).problem.parameters())
        estimate = nodes * ptr_parameters_per_node(11, 4, per_node)
        assert 0.95 * estimate <= count <= estimate

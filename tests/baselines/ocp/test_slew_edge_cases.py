"""Minimum-time slews from 1e-7 deg to a full turn: the right time, or a refusal with a reason.

The analytic reference is the rest-to-rest bang-bang time about a principal axis,
t = 2 sqrt(θ J_dd / τ_d), with τ_d the vehicle's torque envelope about the axis (B.24); it is
exact below the momentum limit (106 deg about z, beyond 180 deg about x). The FOH plan with
K = 30 cannot switch between nodes, which costs +1.98e-4 of t at every angle (the problem is
self-similar below the momentum limit); its torques are feasible in continuous time, so it
can never beat the optimum.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from baselines.ocp.slew.solve import (
    DEFECT_TOLERANCE,
    MinTimeSlewProblem,
    judge_convergence,
    normalize_slew,
    solve_min_time_slew,
)
from baselines.scp.engine import SCPResult
from sc_envs.dynamics.attitude import torque_envelope_Nm
from sc_envs.dynamics.quaternion import attitude_error_angle_rad, axis_angle_to_quat
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
#: Node-spacing bias of K = 30 is 1.98e-4; the margin covers solver and CPU differences.
TIME_RTOL = 1e-3


def bang_bang_time_s(axis_index: int, angle_deg: float) -> float:
    d = np.eye(3)[axis_index]
    tau_d = float(torque_envelope_Nm(VEHICLE, d))
    return 2.0 * math.sqrt(math.radians(angle_deg) * VEHICLE.inertia_kg_m2[axis_index,
                                                                           axis_index] / tau_d)


@pytest.mark.parametrize("angle_deg", [1e-7, 1e-5, 1e-3, 0.1, 1.0, 10.0])
@pytest.mark.parametrize("axis_index", [0, 2], ids=["x", "z"])
def test_small_slews_take_the_bang_bang_time(axis_index, angle_deg):
    result = solve_min_time_slew(np.eye(3)[axis_index], angle_deg)
    assert result.converged, result.scp.message
    exact = bang_bang_time_s(axis_index, angle_deg)
    assert -1e-6 < result.final_time_s / exact - 1.0 < TIME_RTOL
    # The open-loop propagation of the torques reaches the target to a small fraction of
    # the rotation, however small the rotation.
    q_target = axis_angle_to_quat(np.eye(3)[axis_index], math.radians(angle_deg))
    miss = attitude_error_angle_rad(q_target, result.scp.x_propagated[-1, :4])
    assert miss < 1e-4 * math.radians(angle_deg)
    assert result.relative_defect < DEFECT_TOLERANCE


def test_almost_a_full_turn_is_the_short_way_round():
    """359.9999 deg about d is 1e-4 deg about -d: same axis solved, same time."""
    near_turn = solve_min_time_slew([0.0, 0.0, 1.0], 359.9999)
    short = solve_min_time_slew([0.0, 0.0, -1.0], 1e-4)
    assert near_turn.converged and short.converged, near_turn.scp.message
    np.testing.assert_allclose(near_turn.axis, [0.0, 0.0, -1.0], atol=0)
    assert near_turn.angle_deg == pytest.approx(1e-4, rel=1e-8)  # 359.9999 is not exact
    assert near_turn.final_time_s == pytest.approx(short.final_time_s, rel=1e-9)  # 1.3e-10
    assert near_turn.final_time_s == pytest.approx(bang_bang_time_s(2, 1e-4), rel=TIME_RTOL)


@pytest.mark.parametrize(("axis", "angle", "expected_axis", "expected_deg"), [
    ([2.0, 0.0, 0.0], 90.0, [1.0, 0.0, 0.0], 90.0),
    ([1.0, 0.0, 0.0], -90.0, [-1.0, 0.0, 0.0], 90.0),
    ([1.0, 0.0, 0.0], 270.0, [-1.0, 0.0, 0.0], 90.0),
    ([1.0, 0.0, 0.0], -270.0, [1.0, 0.0, 0.0], 90.0),
    ([1.0, 0.0, 0.0], 180.0, [1.0, 0.0, 0.0], 180.0),
    ([1.0, 0.0, 0.0], -180.0, [-1.0, 0.0, 0.0], 180.0),
    ([0.0, 1.0, 0.0], 360.0 - 1e-6, [0.0, -1.0, 0.0], 1e-6),
])
def test_angles_reduce_to_the_same_rotation(axis, angle, expected_axis, expected_deg):
    unit, reduced = normalize_slew(axis, angle)
    np.testing.assert_allclose(unit, expected_axis, atol=0)
    assert reduced == pytest.approx(expected_deg, rel=1e-7)
    # Same attitude: the quaternions agree up to sign.
    q_in = axis_angle_to_quat(axis, math.radians(angle))
    q_out = axis_angle_to_quat(unit, math.radians(reduced))
    assert attitude_error_angle_rad(q_in, q_out) < 1e-9


@pytest.mark.parametrize(("angle", "reason"), [
    (0.0, "multiple of 360"), (360.0, "multiple of 360"), (-720.0, r"\[-360, 360\]"),
    (1e9, r"\[-360, 360\]"), (360.0 + 1e-9, r"\[-360, 360\]"), (1e-13, "floor"),
    (360.0 - 1e-13, "floor"), (float("inf"), "finite"),
])
def test_angles_without_a_slew_are_refused_with_the_reason(angle, reason):
    with pytest.raises(ValueError, match=reason):
        normalize_slew([1.0, 0.0, 0.0], angle)


def test_identity_target_is_refused_by_the_problem():
    with pytest.raises(ValueError, match="identity"):
        MinTimeSlewProblem(VEHICLE, np.array([0.0, 0.0, 0.0, 1.0]))


def _converged(t_f):
    return SCPResult("converged", True, "converged in 1 iterations", 1, t_f=t_f)


def test_a_converged_test_that_the_plan_does_not_bear_out_is_not_convergence():
    """What the former code reported for 1e-5 deg: t_f at its floor after one iteration with a
    defect the size of the rotation."""
    problem = MinTimeSlewProblem(VEHICLE, axis_angle_to_quat([1, 0, 0], math.radians(1e-5)))
    floor = 0.2 * problem.t_f_guess_s
    judged = judge_convergence(_converged(floor), problem, 1.0, {})
    assert (judged.status, judged.converged) == ("tf_at_floor", False)
    judged = judge_convergence(_converged(problem.t_f_guess_s), problem, 1.0, {})
    assert judged.status == "defect_above_tolerance" and "defect" in judged.message
    judged = judge_convergence(_converged(problem.t_f_guess_s), problem, 1e-9, {"power": 0.5})
    assert judged.status == "converged_at_nodes" and "50 %" in judged.message
    assert judge_convergence(_converged(problem.t_f_guess_s), problem, 1e-9, {}).converged


def test_scaling_makes_the_subproblem_data_order_one_for_tiny_and_large_slews():
    for angle_deg in (1e-7, 1.0, 180.0):
        problem = MinTimeSlewProblem(VEHICLE, axis_angle_to_quat([1, 1, 1],
                                                                 math.radians(angle_deg)))
        s = problem.scaling
        x0 = np.r_[0.0, 0.0, 0.0, 1.0, np.zeros(7)]
        np.testing.assert_array_equal(s.scale_x(x0), 0.0)
        q_bar = s.scale_x(np.r_[problem.q_final, np.zeros(7)])[:4]
        assert 0.5 < np.linalg.norm(q_bar[:3]) <= 1.0 + 1e-12  # the target, in s_q units
        assert problem.t_f_guess_s / s.time_scale_s == 1.0
        bound = VEHICLE.wheel_torque_max_Nm / s.u_scale[0]
        assert 1e-3 < bound <= 1.0
        assert dataclasses.asdict(problem.scales)["quaternion"] == pytest.approx(
            math.sin(math.radians(angle_deg) / 2))


def test_a_half_turn_is_solved_both_ways_round_and_the_faster_kept():
    """180 deg about a non-principal grid axis: from the slerp guess PTR ends in a local
    minimum 8 % slower than the one it reaches from the rotation about -d."""
    axis = (-0.48798376651655784, -0.07051130133753968, -0.87)
    short = solve_min_time_slew(axis, 180.0, both_ways=False)
    best = solve_min_time_slew(axis, 180.0)
    assert short.converged and best.converged, best.scp.message
    assert best.long_way and best.final_time_s < 0.95 * short.final_time_s
    assert "the short way" in best.scp.message and best.relative_defect < DEFECT_TOLERANCE
    assert best.final_time_s <= best.eigenaxis_time_s

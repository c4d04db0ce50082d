"""More contracts of the PTR engine that the mutation run found unchecked (results/mutation/
REPORT.md, group scp_other): what each iteration record and the result report (the step norm
of (2.141), J_obj, t_f, the subproblem's status, the wall times, the messages), the adaptive
ratio of a step that keeps virtual control, the open-loop defect check and its failure, the
verbose log, and which settings PTRSettings accepts."""

from __future__ import annotations

import time

import cvxpy as cp
import numpy as np
import pytest

from baselines.scp.conic import SolveAttempt, solve_with_fallback
from baselines.scp.engine import PTRSettings, solve_ptr
from baselines.scp.subproblem import Scaling
from tests.baselines.scp.test_scp_engine import DoubleIntegrator
from tests.baselines.scp.test_scp_mutants import _Spring


def test_the_recorded_step_norm_is_w_tr_times_the_squared_step_of_the_iterate():
    """(2.141) J_tr = w_tr ||Δz||²: one iteration from the guess (fixed t_f, identity
    scaling), so Δz is the returned trajectory minus the guess; the guess' straight line
    lies above and below the minimum-energy path, so Δx has both signs."""
    problem = DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False)
    guess = problem.initial_guess()
    result = solve_ptr(problem, PTRSettings(w_tr=0.5, max_iterations=1, compute_defect=False))
    dx, du = result.x - guess.x, result.u - guess.u
    assert dx.min() < -1e-2 and dx.max() > 1e-2
    step2 = np.sum(dx**2) + np.sum(du**2)
    np.testing.assert_allclose(result.history[0].j_tr, 0.5 * step2, rtol=1e-9)


def test_each_iteration_record_holds_that_iteration_s_values():
    """Minimum time (objective t̄_f = t_f, identity scaling): each record's J_obj is its
    iterate's t_f, the last one the returned final time; every record names an accepted
    subproblem status and non-negative wall times."""
    result = solve_ptr(DoubleIntegrator(1.0, nodes=21, free_final_time=True),
                       PTRSettings(max_iterations=4, compute_defect=False))
    assert result.history[-1].t_f == result.t_f
    for record in result.history:
        np.testing.assert_allclose(record.objective, record.t_f, rtol=1e-7)
    for record in result.history:
        assert record.solver_status.startswith("optimal")
        assert record.discretize_s >= 0.0 and record.solve_s >= 0.0


def test_a_linear_system_that_keeps_virtual_control_has_ratio_one():
    """A spring asked to move 5 in 3 s with |u| <= 1 cannot: every subproblem keeps
    J_vc > 0. FOH is exact for it, so the new iterate's defect is its virtual control and
    the predicted merit J_obj + J_vc is the actual one: the judged ratios are near 1 and the
    weight stays nominal (a model value without J_vc predicts a far larger reduction)."""
    problem = _Spring(5.0, nodes=21, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings(trust_region_update="adaptive", w_vc=100.0,
                                            w_tr=10.0, max_iterations=4, compute_defect=False))
    assert all(h.j_vc > 1.0 for h in result.history)
    ratios = [h.ratio for h in result.history[:3]]
    assert np.isnan(ratios[0])  # the guess has no J_obj: the first step is not judged
    assert all(r > 0.5 for r in ratios[1:]), ratios
    assert all(h.w_tr == 10.0 for h in result.history)


def test_the_messages_say_how_the_run_ended():
    converged = solve_ptr(DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False),
                          PTRSettings(compute_defect=False))
    assert converged.converged
    assert converged.message.startswith(f"converged in {converged.iterations} iterations")
    assert "last J_vc" not in converged.message
    capped = solve_ptr(DoubleIntegrator(1.0, nodes=21, t_f=3.0, free_final_time=False),
                       PTRSettings(w_tr=1e4, max_iterations=2, compute_defect=False))
    assert capped.status == "max_iterations"
    assert capped.message.startswith("not converged in 2 iterations (last J_vc=")


def test_the_defect_check_runs_only_when_asked_and_for_short_plans_too():
    """compute_defect=False leaves max_defect NaN; a 0.5 s plan is checked like any other,
    and for a linear system (FOH exact) its defect is at the propagation's tolerance."""
    off = solve_ptr(_Spring(0.02, nodes=11, t_f=0.5, free_final_time=False),
                    PTRSettings(compute_defect=False))
    assert off.converged and np.isnan(off.max_defect) and off.x_propagated is None
    on = solve_ptr(_Spring(0.02, nodes=11, t_f=0.5, free_final_time=False), PTRSettings())
    assert on.converged and on.x_propagated is not None
    assert 0.0 <= on.max_defect < 1e-7


def test_the_spring_s_propagated_plan_has_a_defect_at_the_propagation_tolerance():
    result = solve_ptr(_Spring(0.5, nodes=21, t_f=3.0, free_final_time=False), PTRSettings())
    assert result.converged
    assert 0.0 <= result.max_defect < 1e-7


class _FailingPropagation(DoubleIntegrator):
    def defect_dynamics(self, x, u):
        raise RuntimeError("integration refused")


def test_a_failed_defect_propagation_is_reported_in_the_message_not_raised():
    result = solve_ptr(_FailingPropagation(1.0, nodes=11, t_f=3.0, free_final_time=False),
                       PTRSettings())
    assert result.converged and np.isnan(result.max_defect)
    assert result.message.startswith("converged in ")
    assert result.message.endswith("; defect propagation failed: integration refused")


def test_the_wall_times_are_parts_of_the_call():
    """0 <= defect_s <= total_s <= the wall time measured around the call."""
    t0 = time.perf_counter()
    result = solve_ptr(_Spring(0.5, nodes=11, t_f=3.0, free_final_time=False), PTRSettings())
    wall = time.perf_counter() - t0
    assert result.converged
    assert 0.0 < result.defect_s <= result.total_s <= wall


def test_verbose_prints_one_line_per_iteration_on_stderr(capsys):
    result = solve_ptr(DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False),
                       PTRSettings(verbose=True, compute_defect=False))
    err = capsys.readouterr()
    lines = [ln for ln in err.err.splitlines() if ln.startswith("PTR iteration")]
    assert len(lines) == result.iterations
    assert lines[0].startswith("PTR iteration 1: J_obj=") and "subproblem optimal" in lines[0]
    assert "PTR iteration" not in err.out


@pytest.mark.parametrize("kwargs", [{"chunk_nodes": 0}, {"chunk_nodes": 2.5},
                                    {"trust_region_max_factor": 0.99},
                                    {"fallback_solver": "NOPE"}, {"solver": "NOPE"}])
def test_settings_out_of_range_are_refused(kwargs):
    with pytest.raises(ValueError, match=f"PTRSettings.{next(iter(kwargs))}"):
        PTRSettings(**kwargs)


@pytest.mark.parametrize("kwargs", [{"chunk_nodes": 1}, {"trust_region_max_factor": 1.0},
                                    {"trust_region_max_factor": 1.5},
                                    {"fallback_solver": None}, {"fallback_solver": "qoco"}])
def test_settings_at_the_edge_of_their_range_are_accepted(kwargs):
    settings = PTRSettings(**kwargs)
    assert getattr(settings, next(iter(kwargs))) == next(iter(kwargs.values()))



@pytest.mark.parametrize("field", ["x_scale", "u_scale"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_a_scaling_refuses_a_scale_that_is_not_positive(field, bad):
    kwargs = {"x_scale": np.ones(2), "x_offset": np.zeros(2), "u_scale": np.ones(1),
              "u_offset": np.zeros(1)}
    kwargs[field] = np.array([1.0, bad]) if field == "x_scale" else np.array([bad])
    with pytest.raises(ValueError, match=f"Scaling.{field} must be positive"):
        Scaling(**kwargs)


@pytest.mark.parametrize("bad", [0.0, -2.0, np.nan])
def test_a_scaling_refuses_a_time_scale_that_is_not_positive(bad):
    with pytest.raises(ValueError, match="time_scale_s must be positive"):
        Scaling(np.ones(2), np.zeros(2), np.ones(1), np.zeros(1), bad)


def test_a_scaling_holds_read_only_copies_of_its_arrays():
    """A problem's Scaling cannot change under the subproblem compiled for it."""
    given = np.ones(2)
    scaling = Scaling(given, np.zeros(2), np.ones(1), np.zeros(1), 1.0)
    given[0] = 5.0
    assert scaling.x_scale[0] == 1.0
    for name in ("x_scale", "x_offset", "u_scale", "u_offset"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(scaling, name)[0] = 2.0


def _ball_problem():
    y = cp.Variable(2)
    return cp.Problem(cp.Minimize(cp.sum_squares(y - 1)), [cp.norm(y) <= 0.5])


def test_a_problem_the_solver_cannot_take_is_a_failed_attempt_with_its_reason():
    """QOCO takes no exponential cone: cvxpy refuses the problem before any solve."""
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(-cp.sum(cp.log(x))), [cp.sum(x) <= 1])
    result = solve_with_fallback(problem, "QOCO", {}, None, {}, set())
    assert result.status == cp.SOLVER_ERROR and not result.ok
    assert result.attempts == (SolveAttempt("QOCO", cp.SOLVER_ERROR, "", None, 0.0,
                                            "The solver QOCO cannot solve this problem."),)
    assert result.compile_s == 0.0 and result.solve_s == 0.0
    assert result.describe() == "solver_error (QOCO solver_error)"


def test_a_solver_that_raises_is_a_failed_attempt_named_by_its_exception():
    t0 = time.perf_counter()
    result = solve_with_fallback(_ball_problem(), "QOCO", {"max_iters": "many"}, None, {}, set())
    wall = time.perf_counter() - t0
    (attempt,) = result.attempts
    assert result.status == cp.SOLVER_ERROR and attempt.solver == "QOCO"
    assert attempt.status == cp.SOLVER_ERROR and attempt.raw_status == "TypeError"
    assert attempt.iterations is None and attempt.error.startswith("TypeError: ")
    assert 0.0 <= attempt.seconds <= wall and 0.0 < result.compile_s <= wall
    assert result.describe().startswith("solver_error (QOCO solver_error (TypeError)")


def test_the_times_of_a_fallback_solve_add_up_over_its_attempts():
    """QOCO stopped after one iteration (iterate not usable), then Clarabel: the solve time
    is the sum of both attempts', each shorter than the call; a solver compiled before
    reports no compile time."""
    problem, compiled = _ball_problem(), set()
    t0 = time.perf_counter()
    result = solve_with_fallback(problem, "QOCO", {"max_iters": 1}, "CLARABEL", {}, compiled)
    wall = time.perf_counter() - t0
    assert [a.solver for a in result.attempts] == ["QOCO", "CLARABEL"]
    assert result.status == cp.OPTIMAL and compiled == {"QOCO", "CLARABEL"}
    assert all(0.0 < a.seconds <= wall for a in result.attempts)
    assert result.solve_s == pytest.approx(sum(a.seconds for a in result.attempts), rel=1e-12)
    assert 0.0 < result.compile_s <= wall
    again = solve_with_fallback(problem, "CLARABEL", {}, None, {}, compiled)
    assert again.status == cp.OPTIMAL and again.compile_s == 0.0


def test_an_infeasibility_clarabel_detects_ends_the_subproblem():
    """Policy: Clarabel's infeasibility verdict is trusted, no further attempt is made."""
    y = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum(y)), [y >= 1, y <= 0])
    result = solve_with_fallback(problem, "CLARABEL", {}, "QOCO", {}, set())
    assert result.status == cp.INFEASIBLE and len(result.attempts) == 1
    assert result.solve_s == result.attempts[0].seconds > 0.0


def test_a_usable_iterate_reports_its_attempts_and_times():
    problem = cp.Problem(cp.Minimize(cp.sum(x := cp.Variable(3))), [x >= 1, cp.norm(x) <= 10])
    result = solve_with_fallback(problem, "QOCO", {"max_iters": 3}, None, {}, set())
    assert result.status == "usable" and len(result.attempts) == 1
    assert result.solve_s == result.attempts[0].seconds > 0.0 and result.compile_s > 0.0
    assert result.describe().startswith("usable (QOCO user_limit")


def test_one_compiled_problem_solves_each_new_parameter_value_from_scratch():
    """The subproblem is compiled once and solved for changing parameter values; each
    solution is the projection of p onto {||z|| <= 1, z >= -0.5}, as a fresh solve gives."""
    p, z = cp.Parameter(2), cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(z - p)), [cp.norm(z) <= 1, z >= -0.5])
    compiled: set[str] = set()
    for value in ([2.0, 0.0], [0.0, 3.0], [-1.0, -1.0], [0.3, 0.2]):
        p.value = np.array(value)
        assert solve_with_fallback(problem, "QOCO", {}, None, {}, compiled).status == cp.OPTIMAL
        fresh = cp.Variable(2)
        cp.Problem(cp.Minimize(cp.sum_squares(fresh - np.array(value))),
                   [cp.norm(fresh) <= 1, fresh >= -0.5]).solve(solver=cp.CLARABEL)
        np.testing.assert_allclose(z.value, fresh.value, atol=1e-3)


def test_the_solvers_print_their_logs_only_when_verbose(capfd):
    solve_with_fallback(_ball_problem(), "QOCO", {}, None, {}, set())
    assert "QOCO" not in capfd.readouterr().out
    solve_ptr(DoubleIntegrator(1.0, nodes=5, t_f=3.0, free_final_time=False),
              PTRSettings(verbose=True, max_iterations=1, compute_defect=False))
    assert "QOCO" in capfd.readouterr().out


class _FastSpring(_Spring):
    """p'' = -400 p + u (ω = 20 rad/s): over a few long FOH intervals an integrator without
    error control goes far wrong, so the engine's defect propagation must keep its own."""

    def dynamics(self, x, u):
        return np.concatenate([x[..., 1:2], -400.0 * x[..., 0:1] + u[..., 0:1]], axis=-1)

    def jacobians(self, x, u):
        a, b = super().jacobians(x, u)
        a[..., 1, 0] = -400.0
        return a, b


def test_the_defect_propagation_keeps_its_error_control_over_long_fast_intervals():
    """4 intervals of 0.75 s (15 rad each): the engine's propagated plan equals an
    independent DOP853 propagation at rtol 1e-12 to 1e-8 (measured 1.1e-11 on states of
    3.8e-3); with the absolute tolerance voided (atol 1e8) it is off by 6e7."""
    from baselines.scp.discretization import propagate_foh

    problem = _FastSpring(0.001, nodes=5, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings())
    assert result.x_propagated is not None
    reference = propagate_foh(problem.dynamics, result.x[0], result.u, result.t_f,
                              rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(result.x_propagated, reference, rtol=0, atol=1e-8)

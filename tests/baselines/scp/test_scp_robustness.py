"""PTR engine robustness: the solver fallback and its statuses, the objective scaling, and the
adaptive trust-region rule (``baselines.scp.conic``, ``baselines.scp.trust_region``)."""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest

from baselines.scp.conic import default_options, solve_with_fallback
from baselines.scp.engine import PTRSettings, solve_ptr
from baselines.scp.trust_region import FACTOR, TrustRegionState
from tests.baselines.scp.test_scp_engine import DoubleIntegrator


def _toy_socp(infeasible: bool = False) -> cp.Problem:
    x = cp.Variable(3)
    cons = [cp.norm(x, 2) <= 1.0, x[0] >= (2.0 if infeasible else 0.5)]
    return cp.Problem(cp.Minimize(cp.sum(x)), cons)


def test_fallback_takes_over_when_the_primary_stops_and_the_message_names_both():
    problem = _toy_socp()
    outcome = solve_with_fallback(problem, "QOCO", {"max_iters": 1}, "CLARABEL",
                                  default_options("CLARABEL", 1e-8), set())
    assert outcome.ok and outcome.status == "optimal"
    assert [a.solver for a in outcome.attempts] == ["QOCO", "CLARABEL"]
    assert outcome.attempts[0].raw_status == "QOCO_MAX_ITER"
    text = outcome.describe()
    assert "QOCO user_limit (QOCO_MAX_ITER) after 1 iterations" in text
    assert "CLARABEL optimal" in text
    # The optimum of min Σx s.t. ||x|| <= 1, x_0 >= 1/2: x = (1/2, -sqrt(3/8), -sqrt(3/8)).
    # Clarabel at a 1e-8 gap: measured 2.7e-9 off
    np.testing.assert_allclose(problem.variables()[0].value,
                               [0.5, -math.sqrt(3 / 8), -math.sqrt(3 / 8)], atol=1e-8)


def test_an_infeasible_subproblem_is_reported_as_infeasible_by_clarabel():
    outcome = solve_with_fallback(_toy_socp(infeasible=True), "QOCO", {}, "CLARABEL",
                                  default_options("CLARABEL", 1e-8), set())
    assert not outcome.ok and outcome.status == "infeasible"
    assert "CLARABEL infeasible (PrimalInfeasible)" in outcome.describe()


def test_without_fallback_an_iteration_limit_is_a_solver_error_with_its_reason():
    x = cp.Variable(3)  # an iterate far from feasible after one iteration is not "usable"
    problem = cp.Problem(cp.Minimize(cp.sum(x)), [cp.norm(x, 2) <= 1.0, x[0] >= 0.5])
    outcome = solve_with_fallback(problem, "QOCO", {"max_iters": 1}, None, {}, set())
    # QOCO's first iterate (-0.25, -1, -1) violates x_0 >= 1/2 by 0.75 (USABLE_VIOLATION 1e-6)
    assert outcome.status == "solver_error"
    assert "QOCO_MAX_ITER" in outcome.describe()


def test_default_gap_tolerance_never_loosens_the_solvers_own():
    assert default_options("QOCO", 1.0)["abstol"] == 1e-7
    assert default_options("QOCO", 1e-11)["abstol"] == 1e-11
    assert default_options("CLARABEL", 1e-12)["tol_gap_abs"] == 1e-12
    assert default_options("CLARABEL", 1.0)["accept_unknown"] is True


@pytest.mark.parametrize("scale", [1e-3, 10.0])
def test_objective_scale_does_not_move_the_optimum(scale):
    """c (J_obj + J_vc + J_tr) has the minimiser of J_obj + J_vc + J_tr: the bang-bang time
    2 sqrt(d) is found at any scale."""
    result = solve_ptr(DoubleIntegrator(4.0), PTRSettings(w_tr=1e-2, objective_scale=scale))
    assert result.converged, result.message
    assert result.t_f == pytest.approx(4.0, rel=1e-3)  # measured 2.0e-4 above, both scales


@pytest.mark.parametrize(("field", "value"), [("objective_scale", 0.0),
                                              ("objective_scale", float("nan")),
                                              ("trust_region_update", "sometimes"),
                                              ("trust_region_max_factor", 0.5)])
def test_bad_settings_raise_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PTRSettings(**{field: value})


def test_trust_region_rule_grows_on_poor_steps_and_relaxes_to_the_nominal_floor():
    state = TrustRegionState(nominal=0.1, adaptive=True, max_factor=8.0, tolerance=1e-6)
    state.update(merit_ref=10.0, model_value=9.0, merit_new=9.99)  # r = 0.01
    assert state.weight == pytest.approx(0.1 * FACTOR) and state.last_ratio == pytest.approx(0.01)
    for _ in range(10):
        state.update(10.0, 9.0, 11.0)  # r = -1: stiffen, up to the cap
    assert state.weight == pytest.approx(0.8)
    for _ in range(10):
        state.update(10.0, 9.0, 9.05)  # r = 0.95: relax, never below the nominal weight
    assert state.weight == pytest.approx(0.1)
    state.update(10.0, 9.0, 9.5)  # r = 0.5: unchanged
    assert state.weight == pytest.approx(0.1)


def test_trust_region_rule_ignores_predictions_below_the_convergence_tolerances():
    state = TrustRegionState(nominal=0.1, adaptive=True, max_factor=8.0, tolerance=1e-3)
    state.update(10.0, 10.0 - 5e-3, 11.0)  # Δ_pred 5e-3 < 10 (ε_vc + ε_tr)
    assert state.weight == 0.1 and math.isnan(state.last_ratio)
    fixed = TrustRegionState(nominal=0.1, adaptive=False, max_factor=8.0, tolerance=1e-6)
    fixed.update(10.0, 9.0, 11.0)
    assert fixed.weight == 0.1


def test_convergence_test_value_is_the_nominal_weights_step():
    """J_tr,test = (w / w_nom) w ||Δz||²: equal to (2.141) at the nominal weight, and, for a
    step g / (2 w) of a linear model, independent of the stiffened weight."""
    state = TrustRegionState(nominal=0.1, adaptive=True, max_factor=100.0)
    g2 = 4.0
    assert state.test_value(g2 / (4 * 0.1**2)) == pytest.approx(g2 / (4 * 0.1))
    state.weight = 3.2
    assert state.test_value(g2 / (4 * 3.2**2)) == pytest.approx(g2 / (4 * 0.1))


@pytest.mark.slow
def test_adaptive_trust_region_breaks_a_slew_two_cycle_that_stalls_algorithm_1():
    """60 deg about (1,1,1)/sqrt(3) with a 4 W power bound (3.27) held between the nodes:
    with w_tr fixed the iterates alternate between two plans until N_max (a wheel's switch
    point hops between two nodes); the ratio rule stiffens w_tr and converges."""
    import dataclasses

    from baselines.ocp.slew.solve import SLEW_SETTINGS, solve_min_time_slew

    common = dataclasses.replace(SLEW_SETTINGS, solver="QOCO", fallback_solver="CLARABEL",
                                 max_iterations=60)
    runs = {rule: solve_min_time_slew(np.ones(3), 60.0, power_max_W=4.0,
                                      settings=dataclasses.replace(common,
                                                                   trust_region_update=rule))
            for rule in ("fixed", "adaptive")}
    fixed, adaptive = runs["fixed"], runs["adaptive"]
    assert fixed.scp.status == "max_iterations"
    assert adaptive.converged and adaptive.scp.iterations <= 40, adaptive.scp.message
    assert max(h.w_tr for h in adaptive.scp.history) > SLEW_SETTINGS.w_tr
    assert adaptive.scp.max_defect < 1e-4
    # The cycle straddles the optimum: its t_f is within 0.1 % of the converged plan's.
    assert fixed.final_time_s == pytest.approx(adaptive.final_time_s, rel=1e-3)

"""Contracts of the PTR engine's pieces that the mutation run found unchecked (results/
mutation/REPORT.md, group scp_other and the hand mutants of the properties mutmut does not
mutate): which subproblem outcomes the engine may use (an iteration-limit iterate only when
feasible), the wall-time split of a run, the identity scaling, dynamics split into blocks,
the trust-region term and the rule that updates its weight."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from baselines.scp.conic import (
    USABLE_VIOLATION,
    SolveAttempt,
    SubproblemSolve,
    default_options,
    solve_with_fallback,
)
from baselines.scp.engine import Guess, PTRSettings, clear_subproblem_cache, solve_ptr
from baselines.scp.results import SCPResult
from baselines.scp.subproblem import ConvexSubproblem, Scaling
from baselines.scp.trust_region import TrustRegionState, merit
from tests.baselines.scp.test_scp_engine import DoubleIntegrator


@pytest.mark.parametrize(("status", "ok"), [
    ("optimal", True), ("optimal_inaccurate", True), ("usable", True),
    ("user_limit", False), ("infeasible", False), ("unbounded", False),
    ("solver_error", False)])
def test_a_usable_iterate_is_accepted_like_an_optimal_one(status, ok):
    """Step 3 of the policy (conic module docstring): an iteration-limit iterate within
    USABLE_VIOLATION is used, so its outcome is ok; a failed subproblem is not."""
    attempt = SolveAttempt("QOCO", "user_limit", "QOCO_MAX_ITER", 200, 0.01)
    assert SubproblemSolve(status, (attempt,), 0.0, 0.01).ok is ok


def test_the_solve_time_excludes_compile_and_defect_check():
    result = SCPResult("converged", True, "", 3, compile_s=1.5, total_s=10.0, defect_s=2.0)
    assert result.solve_s == pytest.approx(6.5, abs=1e-12)


def _small_socp():
    x = cp.Variable(3)
    return cp.Problem(cp.Minimize(cp.sum(x)), [x >= 1, cp.norm(x) <= 10]), x


def test_an_iteration_limit_iterate_that_is_feasible_is_used_and_flagged_usable():
    """Step 3 of the policy: QOCO stopped after 3 interior-point iterations (its iterate
    x = 1.08 (1, 1, 1) already satisfies every constraint) and no fallback."""
    problem, x = _small_socp()
    options = {**default_options("QOCO", 1e-7), "max_iters": 3}
    result = solve_with_fallback(problem, "QOCO", options, None, {}, set())
    assert [a.status for a in result.attempts] == [cp.USER_LIMIT]
    assert result.status == "usable" and result.ok
    assert np.all(x.value >= 1.0 - USABLE_VIOLATION) and np.linalg.norm(x.value) <= 10.0
    assert np.all(x.value > 1.0 + 1e-3)  # not converged: it is the stopped iterate


def test_an_iteration_limit_iterate_that_violates_the_constraints_is_a_failure():
    """After one iteration QOCO's iterate is x = 0, which violates x >= 1 by 1: not usable."""
    problem, _ = _small_socp()
    options = {**default_options("QOCO", 1e-7), "max_iters": 1}
    result = solve_with_fallback(problem, "QOCO", options, None, {}, set())
    assert result.status == cp.SOLVER_ERROR and not result.ok
    assert "QOCO user_limit (QOCO_MAX_ITER) after 1 iterations" in result.describe()


def test_the_identity_scaling_is_the_identity_in_states_inputs_and_time():
    scaling = Scaling.identity(3, 2)
    x, u = np.array([1.5, -2.0, 7.0]), np.array([0.3, -0.1])
    np.testing.assert_array_equal(scaling.scale_x(x), x)
    np.testing.assert_array_equal(scaling.unscale_x(x), x)
    np.testing.assert_array_equal(scaling.scale_u(u), u)
    assert scaling.time_scale_s == 1.0


@pytest.mark.parametrize("scale", [0.0, -1.0, np.inf, np.nan])
def test_the_subproblem_refuses_an_objective_scale_that_is_not_positive_and_finite(scale):
    """Checked before the problem is read (None here)."""
    with pytest.raises(ValueError, match="objective_scale must be positive"):
        ConvexSubproblem(None, objective_scale=scale)


def test_chunked_dynamics_blocks_give_the_unchunked_solution():
    """40 intervals in blocks of 7 (six blocks, the last one partial) and in one block of
    50: the same subproblems, so the same converged minimum-energy transfer."""
    problem = DoubleIntegrator(1.0, nodes=41, t_f=3.0, free_final_time=False)
    whole = solve_ptr(problem, PTRSettings())
    chunked = solve_ptr(problem, PTRSettings(chunk_nodes=7))
    assert whole.converged and chunked.converged, (whole.message, chunked.message)
    np.testing.assert_allclose(chunked.u, whole.u, rtol=0, atol=1e-6)
    np.testing.assert_allclose(chunked.x, whole.x, rtol=0, atol=1e-6)


class _Spring(DoubleIntegrator):
    """p'' = -p + u: a linear system whose ∂ṗ'/∂p = -1 couples the state columns (the double
    integrator's A has no such entry), rest to rest from 0 to 0.5 in 3 s, |u| <= 1."""

    def dynamics(self, x, u):
        return np.concatenate([x[..., 1:2], -x[..., 0:1] + u[..., 0:1]], axis=-1)

    def jacobians(self, x, u):
        a, b = super().jacobians(x, u)
        a[..., 1, 0] = -1.0
        return a, b


class _TwoInputSpring(_Spring):
    """p'' = -p + u_0 + 0.5 u_1: two inputs into one row, minimum Σ (u_0² + u_1²)."""

    nu = 2

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.scaling = Scaling.identity(2, 2)

    def dynamics(self, x, u):
        return np.concatenate([x[..., 1:2], -x[..., 0:1] + u[..., 0:1] + 0.5 * u[..., 1:2]],
                              axis=-1)

    def jacobians(self, x, u):
        a, b = super().jacobians(x, u[..., :1])
        return a, np.concatenate([b, 0.5 * b], axis=-1)

    def build(self, v):
        _, cons, target = super().build(v)
        return cp.sum(cp.square(v.u)), cons, target

    def initial_guess(self):
        guess = super().initial_guess()
        return Guess(guess.x, np.zeros((self.nodes, 2)), guess.t_f)


@pytest.mark.parametrize("system", [_Spring, _TwoInputSpring])
def test_the_converged_plan_of_a_coupled_linear_system_follows_its_true_dynamics(system):
    """For a linear system FOH is exact, so the converged nodes equal an accurate
    propagation of the FOH input from x_0 (each state and input column enters every row
    with its own coefficient; the double integrator has no such coupling)."""
    problem = system(0.5, nodes=21, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings())
    assert result.converged, result.message

    def rhs(t, x):
        return problem.dynamics(x, np.array([np.interp(t, result.t, column)
                                             for column in result.u.T]))

    sol = solve_ivp(rhs, (0.0, 3.0), result.x[0], t_eval=result.t, rtol=1e-11, atol=1e-12,
                    max_step=0.05)
    np.testing.assert_allclose(sol.y.T, result.x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result.x[-1], [0.5, 0.0], atol=1e-7)


@pytest.mark.parametrize("free_final_time", [False, True])
def test_the_trust_region_term_holds_one_iteration_near_its_reference(free_final_time):
    """(2.116): with w_tr large against the objective, the first PTR iterate stays near the
    guess it linearised about (states, inputs and, when free, the final time); with w_tr
    small it goes most of the way to the optimum."""
    def first_step(w_tr):
        problem = DoubleIntegrator(1.0, nodes=21, t_f=3.0, free_final_time=free_final_time)
        guess = problem.initial_guess()
        result = solve_ptr(problem, PTRSettings(w_tr=w_tr, max_iterations=1))
        return (np.abs(result.x - guess.x).max(), np.abs(result.u - guess.u).max(),
                abs(result.t_f - guess.t_f))

    held, free = first_step(1e6), first_step(1e-3)
    assert held[0] < 0.05 * free[0] and held[1] < 0.05 * free[1]
    if free_final_time:
        assert held[2] < 0.05 * free[2]


def test_the_build_variables_carry_the_problem_scaling_to_physical_units():
    """What a problem's build() receives: the scaled variables and its own Scaling, so that
    x_physical = s_x ⊙ x̄ + c_x, u_physical likewise, t_f = s_t t̄_f."""
    problem = DoubleIntegrator(1.0, nodes=5)
    problem.scaling = Scaling(np.array([2.0, 3.0]), np.array([0.5, -1.0]), np.array([4.0]),
                              np.array([0.25]), 7.0)
    v = ConvexSubproblem(problem).variables
    assert v.scaling is problem.scaling
    v.x.value = np.arange(10.0).reshape(5, 2)
    v.u.value = np.arange(5.0).reshape(5, 1)
    v.tf.value = 1.5
    np.testing.assert_allclose(v.x_physical().value, v.x.value * [2.0, 3.0] + [0.5, -1.0])
    np.testing.assert_allclose(v.x_physical(slice(1, 3), 1).value, v.x.value[1:3, 1] * 3.0 - 1.0)
    np.testing.assert_allclose(v.u_physical().value, v.u.value * 4.0 + 0.25)
    assert v.tf_physical().value == pytest.approx(10.5)


def test_the_merit_is_the_objective_plus_the_weighted_l1_defect():
    defect = np.array([[1.0, -2.0], [0.5, 0.0]])
    assert merit(2.0, 10.0, defect) == 37.0
    assert merit(-1.0, 0.0, defect) == -1.0


def _state(**kwargs):
    # tolerance 2^-10: the prediction floor 10 * 2^-10 is exact in binary
    return TrustRegionState(nominal=0.1, adaptive=True, max_factor=8.0, tolerance=2.0**-10,
                            **kwargs)


def test_the_trust_region_rule_grows_on_a_poor_ratio_up_to_its_cap():
    """r < 1/4: w_tr doubles (FACTOR), capped at max_factor times the nominal weight; the
    convergence test uses (w/w_nom) w ||Δz||² (module docstring)."""
    state = _state()
    assert state.weight == 0.1 and state.test_value(2.0) == pytest.approx(0.2)
    for expected in (0.2, 0.4, 0.8, 0.8):
        state.update(1.0, 0.0, 0.9)  # Δ_act 0.1 of Δ_pred 1: r = 0.1
        assert state.weight == pytest.approx(expected)
        assert state.last_ratio == pytest.approx(0.1)
    assert state.test_value(2.0) == pytest.approx(8.0 * 0.8 * 2.0)


def test_the_trust_region_rule_shrinks_on_a_good_ratio_down_to_the_nominal_weight():
    state = _state()
    state.weight = 0.4
    for expected in (0.2, 0.1, 0.1):
        state.update(1.0, 0.0, 0.05)  # r = 0.95 > 0.7
        assert state.weight == pytest.approx(expected)


@pytest.mark.parametrize("new", [0.75, 0.5, 0.3])  # r = 0.25, 0.5, 0.7: the band's edges
def test_the_trust_region_rule_keeps_the_weight_for_a_ratio_in_the_band(new):
    state = _state()
    state.weight = 0.4
    state.update(1.0, 0.0, new)
    assert state.weight == 0.4
    assert state.last_ratio == pytest.approx(1.0 - new)


@pytest.mark.parametrize(("ref", "model"),
                         [(None, 0.0), (1.0, 0.991), (1.0, 1.0 - 10 * 2.0**-10)])
def test_no_ratio_is_judged_without_a_reference_or_below_the_prediction_floor(ref, model):
    """The floor is PREDICTION_FLOOR (ε_vc + ε_tr) = 0.0098 here; Δ_pred = 0.009 and exactly
    the floor are not judged."""
    state = _state()
    state.update(ref, model, 5.0)  # a terrible step, were it judged
    assert state.weight == 0.1 and np.isnan(state.last_ratio)


def test_the_fixed_rule_never_changes_the_weight():
    state = TrustRegionState(nominal=0.1, adaptive=False, max_factor=8.0, tolerance=1e-3)
    state.update(1.0, 0.0, 5.0)
    assert state.weight == 0.1 and np.isnan(state.last_ratio)


def test_for_a_linear_system_the_adaptive_ratio_is_one():
    """With linear dynamics FOH is exact, so the defect of a new iterate is its virtual
    control and the actual merit reduction equals the predicted one: r = 1 at every judged
    iteration (measured 1 - 1e-5), and the weight stays nominal."""
    problem = _Spring(0.5, nodes=21, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings(trust_region_update="adaptive", w_tr=10.0,
                                            max_iterations=5))
    ratios = [h.ratio for h in result.history if not np.isnan(h.ratio)]
    assert len(ratios) >= 3
    np.testing.assert_allclose(ratios, 1.0, atol=1e-3)
    assert all(h.w_tr == 10.0 for h in result.history)


class _CustomDefect(DoubleIntegrator):
    """A problem that measures its own defect: 1000 x the velocity error, signed."""

    def defect(self, x_propagated, x_plan):
        return 1000.0 * (x_propagated[:, 1] - x_plan[:, 1]) + 42.0


def test_a_problem_defect_replaces_the_default_scaled_state_difference():
    problem = _CustomDefect(1.0, nodes=21, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings())
    assert result.converged, result.message
    expected = np.max(1000.0 * (result.x_propagated[:, 1] - result.x[:, 1]) + 42.0)
    assert result.max_defect == expected
    assert abs(result.max_defect - 42.0) < 1e-2  # the plan is dynamically exact


def test_a_scaling_maps_to_and_from_scaled_units():
    """x = s_x ⊙ x̄ + c_x and u = s_u ⊙ ū + c_u (2.84)-(2.94), and back."""
    scaling = Scaling(np.array([2.0, 0.5]), np.array([1.0, -3.0]), np.array([4.0]),
                      np.array([0.25]), 7.0)
    x_bar, u_bar = np.array([[1.0, 2.0], [-1.0, 0.5]]), np.array([[0.5], [-2.0]])
    np.testing.assert_array_equal(scaling.unscale_x(x_bar), x_bar * [2.0, 0.5] + [1.0, -3.0])
    np.testing.assert_array_equal(scaling.unscale_u(u_bar), u_bar * 4.0 + 0.25)
    np.testing.assert_allclose(scaling.scale_x(scaling.unscale_x(x_bar)), x_bar, rtol=1e-15)
    np.testing.assert_allclose(scaling.scale_u(scaling.unscale_u(u_bar)), u_bar, rtol=1e-15)


def test_the_ratio_divides_the_actual_by_the_predicted_reduction():
    """Δ_pred = 2, Δ_act = 1.2: r = 0.6, inside the band (a product would give 2.4)."""
    state = _state()
    state.weight = 0.4
    state.update(2.0, 0.0, 0.8)
    assert state.last_ratio == pytest.approx(0.6) and state.weight == 0.4


@pytest.mark.parametrize("field", ["x_scale", "x_offset", "u_scale", "u_offset"])
@pytest.mark.parametrize("bad", ["2-D", "nan"])
def test_a_scaling_refuses_arrays_that_are_not_finite_and_one_dimensional(field, bad):
    args = {"x_scale": np.ones(2), "x_offset": np.zeros(2), "u_scale": np.ones(1),
            "u_offset": np.zeros(1)}
    args[field] = np.ones((2, 2)) if bad == "2-D" else np.full(args[field].size, np.nan)
    with pytest.raises(ValueError, match=f"Scaling.{field} must be a finite 1-D array"):
        Scaling(**args)


class _PhysicalSpring(_Spring):
    """_Spring with its constraints and objective written in physical units (through
    SubproblemVariables' *_physical), so that any Scaling describes the same problem."""

    def cache_key(self):  # build bakes the scaling in as constants
        s = self.scaling
        arrays = (s.x_scale, s.x_offset, s.u_scale, s.u_offset)
        return (*(tuple(a) for a in arrays), s.time_scale_s)

    def build(self, v):
        target = cp.Parameter(2)
        u = v.u_physical(slice(None), 0)
        cons = [v.x_physical(0) == 0, v.x_physical(self.nodes - 1) == target, cp.abs(u) <= 1,
                v.tf_physical() >= 0.1]
        if self.free_final_time:
            return v.tf_physical(), cons, target
        weights = np.ones(self.nodes)
        weights[[0, -1]] = 0.5
        return cp.sum(cp.multiply(weights, cp.square(u))), cons, target


@pytest.mark.parametrize("free_final_time", [False, True])
def test_a_scaled_problem_has_the_physical_solution_of_the_unscaled_one(free_final_time):
    """(2.84)-(2.94): the subproblem in scaled units (states, inputs, time, with offsets)
    converges to the same physical plan; only the units the solver sees change."""
    def solve(scaling):
        problem = _PhysicalSpring(0.5, nodes=21, t_f=3.0, free_final_time=free_final_time)
        if scaling is not None:
            problem.scaling = scaling
        return solve_ptr(problem, PTRSettings(w_tr=1e-2))

    plain = solve(None)
    scaled = solve(Scaling(np.array([0.5, 2.0]), np.array([0.2, -0.1]), np.array([0.8]),
                           np.array([0.1]), 1.5))
    assert plain.converged and scaled.converged, (plain.message, scaled.message)
    assert scaled.t_f == pytest.approx(plain.t_f, rel=1e-5)
    np.testing.assert_allclose(scaled.x, plain.x, rtol=0, atol=1e-4)
    np.testing.assert_allclose(scaled.u, plain.u, rtol=0, atol=1e-3)


class _Unbounded(DoubleIntegrator):
    """Minimum time to 1 m, no position bound (position_bound stays None)."""


class _Bounded(DoubleIntegrator):
    """The same key fields as _Unbounded, but build adds p <= 0.6 (and cannot reach 1)."""

    def build(self, v):
        objective, cons, target = super().build(v)
        return objective, [*cons, v.x[:, 0] <= 0.6], target


def test_compiled_subproblems_are_not_shared_across_classes_or_final_time_modes():
    """The cache key holds the problem class and whether t_f is free: a class with another
    build, or the fixed-time variant of a class, gets its own subproblem."""
    clear_subproblem_cache()
    assert solve_ptr(_Unbounded(1.0, nodes=21), PTRSettings(w_tr=1e-2)).converged
    bounded = solve_ptr(_Bounded(1.0, nodes=21), PTRSettings(w_tr=1e-2))
    assert not bounded.converged  # its own constraint p <= 0.6 makes p(T) = 1 unreachable
    fixed = solve_ptr(_Unbounded(1.0, nodes=21, t_f=3.0, free_final_time=False), PTRSettings())
    assert fixed.converged and fixed.t_f == pytest.approx(3.0, abs=1e-7)


class _Exploding(DoubleIntegrator):
    """Dynamics that turn non-finite: the FOH discretisation fails."""

    def dynamics(self, x, u):
        return super().dynamics(x, u) * np.nan


def test_non_finite_dynamics_are_a_discretization_error_status():
    result = solve_ptr(_Exploding(1.0, nodes=11), PTRSettings())
    assert isinstance(result, SCPResult)
    assert result.status == "discretization_error" and not result.converged
    assert "non-finite discrete dynamics" in result.message


class _RecordingReference(DoubleIntegrator):
    """Keeps the reference each update() receives."""

    def update(self, target, reference):
        self.references = [*getattr(self, "references", []), reference]
        super().update(target, reference)


def test_three_nodes_and_settings_reach_the_solve():
    """K = 3 is the smallest grid; the first update gets the guess as its reference; no
    fallback solver; the solver options given are the ones used (one QOCO iteration)."""
    problem = _RecordingReference(1.0, nodes=3, t_f=3.0, free_final_time=False)
    assert solve_ptr(problem, PTRSettings(fallback_solver=None)).converged
    np.testing.assert_array_equal(problem.references[0].x, problem.initial_guess().x)
    with pytest.raises(ValueError, match="need at least 3 nodes"):
        solve_ptr(DoubleIntegrator(1.0, nodes=2), PTRSettings())
    limited = solve_ptr(DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False),
                        PTRSettings(fallback_solver=None, solver_options={"max_iters": 1}))
    assert not limited.converged  # every subproblem stops after one interior-point step
    both = solve_ptr(DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False),
                     PTRSettings(solver_options={"max_iters": 1},
                                 fallback_solver_options={"max_iter": 1}))
    assert not both.converged  # and so does the fallback's with its own options
    assert solve_ptr(DoubleIntegrator(1.0, nodes=11, t_f=3.0, free_final_time=False),
                     PTRSettings(solver_options={"max_iters": 1})).converged  # fallback


def test_the_rk4_substeps_setting_reaches_the_discretisation():
    """One RK4 step per interval instead of ten moves the FOH matrices of a spring (RK4
    error ~(Δt)^5), so the converged plan moves too, slightly."""
    def plan(substeps):
        problem = _Spring(0.5, nodes=11, t_f=3.0, free_final_time=False)
        return solve_ptr(problem, PTRSettings(rk4_substeps=substeps)).u
    difference = np.abs(plan(1) - plan(10)).max()
    assert 1e-9 < difference < 1e-2


def test_the_engine_judges_no_ratio_below_the_prediction_floor_of_its_tolerances():
    """ε_vc = ε_tr = 1e-5 set the floor 10 (ε_vc + ε_tr) = 2e-4: the spring's first steps
    are judged (r = 1), the last ones, predicting less than the floor, are not."""
    problem = _Spring(0.5, nodes=21, t_f=3.0, free_final_time=False)
    result = solve_ptr(problem, PTRSettings(trust_region_update="adaptive", w_tr=1.0))
    assert result.converged
    ratios = [h.ratio for h in result.history]
    assert not np.isnan(ratios[1])
    assert all(np.isnan(r) for r in ratios[-3:])


def test_the_iteration_count_stops_at_convergence_or_at_n_max():
    """Algorithm 1: stop when (2.141) holds, else after N_max subproblems."""
    converged = solve_ptr(DoubleIntegrator(1.0, nodes=21, t_f=3.0, free_final_time=False),
                          PTRSettings())
    assert converged.converged and converged.iterations < PTRSettings().max_iterations
    capped = solve_ptr(DoubleIntegrator(1.0, nodes=21, t_f=3.0, free_final_time=False),
                       PTRSettings(w_tr=1e4, max_iterations=2))
    assert capped.status == "max_iterations" and capped.iterations == 2
    assert len(capped.history) == 2

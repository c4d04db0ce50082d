"""PTR engine (baselines.scp): FOH discretisation against exact solutions, and the SCP loop on
toy problems with known optima."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from scipy.linalg import expm

from baselines.scp.discretization import foh_discretize, propagate_foh
from baselines.scp.engine import Guess, PTRSettings, SCPResult, clear_subproblem_cache, solve_ptr
from baselines.scp.subproblem import Scaling


class DoubleIntegrator:
    """p'' = u, rest to rest over ``distance`` [m], |u| <= 1 [m/s^2].

    Free final time: minimum time, optimum T = 2 sqrt(distance). Fixed final time: minimum
    Σ u_k² (trapezoid), optimum u(t) = 6 d / T² (1 - 2 t / T).
    """

    nx, nu = 2, 1

    def __init__(self, distance=1.0, nodes=30, t_f=3.0, free_final_time=True, bound=None):
        self.distance, self.nodes, self.t_f = distance, nodes, t_f
        self.free_final_time = free_final_time
        self.position_bound = bound
        self.scaling = Scaling.identity(2, 1)

    def dynamics(self, x, u):
        return np.concatenate([x[..., 1:2], u[..., 0:1]], axis=-1)

    def jacobians(self, x, u):
        lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        a = np.zeros((*lead, 2, 2))
        a[..., 0, 1] = 1.0
        b = np.zeros((*lead, 2, 1))
        b[..., 1, 0] = 1.0
        return a, b

    def cache_key(self):
        return (self.position_bound,)

    def build(self, v):
        target = cp.Parameter(2)
        cons = [v.x[0] == 0, v.x[self.nodes - 1] == target, cp.abs(v.u) <= 1, v.tf >= 0.1]
        if self.position_bound is not None:
            cons.append(cp.abs(v.x[:, 0]) <= self.position_bound)
        if self.free_final_time:
            objective = v.tf
        else:
            weights = np.ones(self.nodes)
            weights[[0, -1]] = 0.5
            objective = cp.sum(cp.multiply(weights, cp.square(v.u[:, 0])))
        return objective, cons, target

    def update(self, target, reference):
        target.value = np.array([self.distance, 0.0])

    def initial_guess(self):
        x = np.zeros((self.nodes, 2))
        x[:, 0] = np.linspace(0.0, self.distance, self.nodes)
        return Guess(x, np.zeros((self.nodes, 1)), self.t_f)


class Pendulum:
    """θ'' = -sin θ + u: a small nonlinear system for the discretisation checks."""

    nx, nu = 2, 1

    def dynamics(self, x, u):
        return np.stack([x[..., 1], -np.sin(x[..., 0]) + u[..., 0]], axis=-1)

    def jacobians(self, x, u):
        lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        a = np.zeros((*lead, 2, 2))
        a[..., 0, 1] = 1.0
        a[..., 1, 0] = -np.cos(x[..., 0])
        b = np.zeros((*lead, 2, 1))
        b[..., 1, 0] = 1.0
        return a, b


def _lti_exact(a_c, b_c, t_f, n_intervals):
    """Exact FOH matrices of x' = t_f (A x + B u) over Δτ = 1/N from one augmented expm."""
    nx, nu = b_c.shape
    h = t_f / n_intervals  # physical interval length
    m = np.zeros((nx + 2 * nu, nx + 2 * nu))
    m[:nx, :nx] = a_c * h
    m[:nx, nx:nx + nu] = b_c * h
    m[nx:nx + nu, nx + nu:] = np.eye(nu)  # w' = (u_{k+1} - u_k), in units of the interval
    e = expm(m)
    phi, g1, g2 = e[:nx, :nx], e[:nx, nx:nx + nu], e[:nx, nx + nu:]
    return phi, g1 - g2, g2


@pytest.mark.parametrize("t_f", [0.7, 2.0])
def test_foh_matches_expm_for_lti(t_f):
    rng = np.random.default_rng(1)
    nx, nu, n_nodes = 4, 2, 11
    a_c = 0.3 * rng.standard_normal((nx, nx))
    b_c = rng.standard_normal((nx, nu))
    x_ref = rng.standard_normal((n_nodes, nx))
    u_ref = rng.standard_normal((n_nodes, nu))

    def f(x, u):
        return x @ a_c.T + u @ b_c.T

    def jac(x, u):
        lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        return np.broadcast_to(a_c, (*lead, nx, nx)), np.broadcast_to(b_c, (*lead, nx, nu))

    model = foh_discretize(f, jac, x_ref, u_ref, t_f, n_substeps=20)
    phi, b_minus, b_plus = _lti_exact(a_c, b_c, t_f, n_nodes - 1)
    assert np.max(np.abs(model.A - phi)) < 1e-9
    assert np.max(np.abs(model.B_minus - b_minus)) < 1e-9
    assert np.max(np.abs(model.B_plus - b_plus)) < 1e-9
    # Σ_k = ∂x_{k+1}/∂t_f: central difference of the exact propagation in t_f.
    def x_next(tf):
        p, bm, bp = _lti_exact(a_c, b_c, tf, n_nodes - 1)
        return x_ref[:-1] @ p.T + u_ref[:-1] @ bm.T + u_ref[1:] @ bp.T

    dt = 1e-5
    sigma_fd = (x_next(t_f + dt) - x_next(t_f - dt)) / (2 * dt)
    assert np.max(np.abs(model.Sigma - sigma_fd)) < 1e-7
    # x' = t_f (A x + B u) is bilinear in t_f, so the offset is ξ_k = -Σ_k t̄_f exactly.
    assert np.max(np.abs(model.xi + model.Sigma * t_f)) < 1e-9


def test_foh_model_reproduces_and_linearises_nonlinear_propagation():
    """At the nominal the discrete model equals solve_ivp; off it the error is second order."""
    sys = Pendulum()
    rng = np.random.default_rng(2)
    n_nodes, t_f = 9, 4.0
    x_ref = np.column_stack([np.linspace(0, 2.5, n_nodes), np.ones(n_nodes)])
    u_ref = rng.uniform(-0.5, 0.5, (n_nodes, 1))
    model = foh_discretize(sys.dynamics, sys.jacobians, x_ref, u_ref, t_f, n_substeps=10)

    def one_interval(x0, u0, u1, tf):
        return np.stack([propagate_foh(sys.dynamics, x0[k], np.stack([u0[k], u1[k]]),
                                       tf / (n_nodes - 1))[-1] for k in range(n_nodes - 1)])

    exact = one_interval(x_ref[:-1], u_ref[:-1], u_ref[1:], t_f)
    error_10 = np.max(np.abs(model.x_end - exact))
    fine = foh_discretize(sys.dynamics, sys.jacobians, x_ref, u_ref, t_f, n_substeps=20)
    error_20 = np.max(np.abs(fine.x_end - exact))
    assert error_10 < 1e-6  # measured 4.6e-8 (RK4 step 0.05 s)
    assert error_20 < error_10 / 10  # fourth order: ~1/16

    dx, du = rng.standard_normal(x_ref.shape), rng.standard_normal(u_ref.shape)

    def model_error(scale):
        x, u, tf = x_ref + scale * dx, u_ref + scale * du, t_f + scale * 0.5
        predicted = (np.einsum("kij,kj->ki", model.A, x[:-1])
                     + np.einsum("kij,kj->ki", model.B_minus, u[:-1])
                     + np.einsum("kij,kj->ki", model.B_plus, u[1:])
                     + model.Sigma * tf + model.xi)
        return np.max(np.abs(predicted - one_interval(x[:-1], u[:-1], u[1:], tf)))

    e1, e2 = model_error(1e-2), model_error(1e-3)
    assert e1 < 1e-3
    assert e2 / e1 < 0.03  # ~ (1e-3 / 1e-2)^2 = 0.01 for a second-order remainder


@pytest.mark.parametrize("distance", [1.0, 4.0])
@pytest.mark.parametrize("solver", ["QOCO", "CLARABEL"])
def test_min_time_double_integrator_matches_bang_bang(distance, solver):
    # The toy is unscaled (unit scales), so a trust-region weight below Table 3.3's is used.
    settings = PTRSettings(w_tr=1e-2, solver=solver)
    result = solve_ptr(DoubleIntegrator(distance), settings)
    assert result.status == "converged" and result.converged, result.message
    assert result.iterations <= settings.max_iterations
    optimum = 2.0 * np.sqrt(distance)
    assert abs(result.t_f / optimum - 1.0) < 5e-3
    assert result.max_defect < 1e-6
    last = result.history[-1]
    assert last.j_vc <= settings.eps_vc and last.j_tr <= settings.eps_tr
    assert np.allclose(result.t, np.linspace(0, result.t_f, 30))
    assert np.max(np.abs(result.u)) <= 1 + 1e-6


def test_fixed_final_time_min_energy_matches_analytic():
    t_f, d = 3.0, 1.0  # peak |u| = 6 d / t_f² = 0.67 < 1: the bound is inactive
    problem = DoubleIntegrator(d, nodes=41, t_f=t_f, free_final_time=False)
    result = solve_ptr(problem, PTRSettings())
    assert result.converged, result.message
    assert result.t_f == pytest.approx(t_f, abs=1e-7)
    analytic = 6 * d / t_f**2 * (1 - 2 * result.t / t_f)
    assert np.max(np.abs(result.u[:, 0] - analytic)) < 2e-2 * np.max(np.abs(analytic))
    assert result.x[-1] == pytest.approx([d, 0.0], abs=1e-7)


def test_cached_subproblem_gives_identical_results():
    clear_subproblem_cache()
    settings = PTRSettings(w_tr=1e-2)
    first = solve_ptr(DoubleIntegrator(4.0), settings)
    assert first.compile_s > 0
    solve_ptr(DoubleIntegrator(1.0), settings)  # another instance, same compiled problem
    again = solve_ptr(DoubleIntegrator(4.0), settings)
    assert again.compile_s == 0.0
    assert again.iterations == first.iterations
    assert again.t_f == pytest.approx(first.t_f, rel=1e-9)


def test_infeasible_subproblem_is_a_status_not_an_exception():
    result = solve_ptr(DoubleIntegrator(1.0, bound=0.5), PTRSettings(w_tr=1e-2))
    assert isinstance(result, SCPResult)
    assert result.status == "infeasible" and not result.converged
    assert "infeasible" in result.message
    assert result.iterations == 0


def test_max_iterations_status():
    result = solve_ptr(DoubleIntegrator(4.0), PTRSettings(w_tr=1e-2, max_iterations=2))
    assert result.status == "max_iterations" and not result.converged
    assert result.iterations == 2 and len(result.history) == 2


@pytest.mark.parametrize("field,value", [("w_tr", 0.0), ("max_iterations", 0),
                                         ("rk4_substeps", 0), ("solver", "ECOS")])
def test_settings_validation(field, value):
    with pytest.raises(ValueError, match=field):
        PTRSettings(**{field: value})


class _CountingDefectDynamics(DoubleIntegrator):
    """DoubleIntegrator whose single-state defect right-hand side counts its calls."""

    def __init__(self, distance):
        super().__init__(distance)
        self.defect_calls = 0

    def defect_dynamics(self, x, u):
        self.defect_calls += 1
        return np.array([x[1], u[0]])


def test_engine_propagates_the_defect_through_defect_dynamics_when_given():
    settings = PTRSettings(w_tr=1e-2)
    problem = _CountingDefectDynamics(4.0)
    result = solve_ptr(problem, settings)
    assert result.converged, result.message
    assert problem.defect_calls > 0
    # The same propagation as through the batched ``dynamics`` (the fallback).
    reference = propagate_foh(problem.dynamics, result.x[0], result.u, result.t_f,
                              rtol=settings.defect_rtol, atol=1e-2 * settings.defect_rtol)
    assert np.max(np.abs(result.x_propagated - reference)) < 1e-12
    assert result.max_defect < 1e-6

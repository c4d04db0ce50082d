"""Penalized-Trust-Region (PTR) sequential convex programming, implements Sec. 2.3 / Algorithm 1.

The engine is problem-agnostic: a problem object (``SCPProblem``) supplies dimensions,
scaling, continuous dynamics and Jacobians, its convex constraints and objective (written on
the scaled cvxpy variables, with its own parameters for instance data and linearised
non-convex constraints), and an initial guess. Each iteration linearises and discretises the
dynamics about the previous solution with an exact FOH (``discretization``), solves the convex
subproblem (``subproblem``) and stops on the convergence test (2.141) or after N_max.

Notation (shapes):
    K, nx, nu      nodes, state and input dimensions
    x (K, nx), u (K, nu), t_f     trajectory at the nodes [problem units], final time [s]
    x̄, ū, t̄_f      the same in scaled units (``Scaling``), also the nominal of an iteration
    ν (K-1, nx)    virtual controls (2.114), scaled
    J_vc = w_vc ||ν̄||_1                                      (2.115)
    J_tr = w_tr (Σ_k ||x̄_k - x̄_k^ref||² + ||ū_k - ū_k^ref||² + (t̄_f - t̄_f^ref)²)
                   trust-region penalty (2.116) with squared norms (cone-free, see subproblem)
    converged  ⇔  J_vc <= ε_vc  ∧  J_tr <= ε_tr                (2.141)
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import cvxpy as cp
import numpy as np

from baselines.scp.conic import SOLVERS, default_options, solve_with_fallback
from baselines.scp.cvxpy_compile import soc_restructure_by_row_permutation
from baselines.scp.discretization import foh_discretize, propagate_foh
from baselines.scp.results import Guess, IterationRecord, Reference, SCPResult, SCPResultView
from baselines.scp.subproblem import ConvexSubproblem, Scaling, SubproblemVariables
from baselines.scp.trust_region import TrustRegionState, merit

__all__ = [
    "Guess",
    "IterationRecord",
    "PTRSettings",
    "Reference",
    "SCPProblem",
    "SCPResult",
    "SCPResultView",
    "clear_subproblem_cache",
    "solve_ptr",
]

@dataclass(frozen=True)
class PTRSettings:
    """PTR algorithm parameters; defaults are Table 3.3 (minimum-time slew).

    Attributes:
        max_iterations: N_max of Algorithm 1.
        w_vc: virtual-control weight (2.115).
        w_tr: trust-region weight (2.116).
        eps_vc, eps_tr: convergence tolerances on J_vc and J_tr (2.141).
        rk4_substeps: RK4 steps per interval in the FOH discretisation.
        chunk_nodes: intervals per dynamics parameter block of the subproblem.
        solver: "QOCO" (default) or "CLARABEL".
        fallback_solver: solver to retry a subproblem with when ``solver`` fails or returns
            no optimal solution (QOCO has no infeasibility detection; Clarabel then tells an
            infeasible subproblem from a numerical failure); None to disable. See
            ``baselines.scp.conic`` for the whole policy.
        solver_options, fallback_solver_options: keyword arguments for each solver (through
            cvxpy); None takes ``conic.default_options`` with the absolute duality-gap
            tolerance at GAP_FRACTION c ε_vc (c the objective scale): at the optimum the L1
            penalty's epigraph keeps ||ν||_1 ~ gap / (c w_vc), so this keeps the solver's
            own residual a tenth of what (2.141) tolerates, J_vc <= ε_vc. (With c = 1e-5
            and QOCO's default 1e-7 a double integrator stalled at J_vc = 3.7e-5.)
        objective_scale: constant c the subproblem's whole objective (J_obj + J_vc + J_tr)
            is multiplied by before it reaches the solver (same minimiser; w_vc keeps its
            ratio to J_obj, so the exact-penalty property of (2.115) is untouched). None
            (default): c = 1 / max(1, ``problem.objective_weight``), the problem's largest
            objective weight (1 if it declares none), so that the problem's own terms reach
            the solver at O(1). Unscaled, the pointing problem (γ = 1e5 on cones at their
            apex, w_vc = 1e5, against a trust-region term of 0.1) gave multipliers near 1e5,
            and from the thesis' zero-rate guess QOCO stopped at its iteration limit and
            Clarabel with InsufficientProgress; scaled by 1e-5 QOCO solves it in ~40
            iterations. w_vc alone is not scaled away: c w_vc ≈ 1 raised the virtual-control
            floor a double integrator's J_vc test meets (2.141) 25-fold.
        trust_region_update: "fixed" (default: w_tr constant, Algorithm 1 as written) or
            "adaptive" (the ratio test of ``baselines.scp.trust_region``, identical to
            Algorithm 1 while the model predicts well). Adaptive breaks the 2-cycles of large
            non-principal slews; on the orbit raise, where the subproblem trades virtual
            control against σ, its ratios stay negative and it stalled a transfer that
            Algorithm 1 converges in 7 iterations, so each problem chooses.
        trust_region_max_factor: cap of the adaptive w_tr as a multiple of ``w_tr``.
        compute_defect: propagate the final input open loop with solve_ivp (``max_defect``),
            through ``problem.defect_dynamics`` if the problem has it, else ``dynamics``.
        defect_rtol: relative tolerance of that propagation.
        verbose: print one line per PTR iteration (J_obj, J_vc, J_tr, t_f, the subproblem's
            status) on stderr, and let the conic solvers print their own logs.
    """

    max_iterations: int = 20
    w_vc: float = 1e5
    w_tr: float = 1e-1
    eps_vc: float = 1e-5
    eps_tr: float = 1e-5
    rk4_substeps: int = 10
    chunk_nodes: int = 50
    solver: str = "QOCO"
    fallback_solver: str | None = "CLARABEL"
    solver_options: dict[str, Any] | None = None
    fallback_solver_options: dict[str, Any] | None = None
    objective_scale: float | None = None
    trust_region_update: str = "fixed"
    trust_region_max_factor: float = 1e3
    compute_defect: bool = True
    defect_rtol: float = 1e-10
    verbose: bool = False

    def __post_init__(self) -> None:
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise ValueError(f"PTRSettings.max_iterations must be >= 1, got {self.max_iterations}")
        for name in ("w_vc", "w_tr", "eps_vc", "eps_tr", "defect_rtol"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PTRSettings.{name} must be positive, got {value!r}")
        if int(self.rk4_substeps) != self.rk4_substeps or self.rk4_substeps < 1:
            raise ValueError(f"PTRSettings.rk4_substeps must be >= 1, got {self.rk4_substeps}")
        if int(self.chunk_nodes) != self.chunk_nodes or self.chunk_nodes < 1:
            raise ValueError(f"PTRSettings.chunk_nodes must be >= 1, got {self.chunk_nodes}")
        if self.objective_scale is not None and not (np.isfinite(self.objective_scale)
                                                     and self.objective_scale > 0):
            raise ValueError(f"PTRSettings.objective_scale must be positive or None, "
                             f"got {self.objective_scale!r}")
        if self.trust_region_update not in ("adaptive", "fixed"):
            raise ValueError(f"PTRSettings.trust_region_update must be 'adaptive' or 'fixed', "
                             f"got {self.trust_region_update!r}")
        if not (np.isfinite(self.trust_region_max_factor) and self.trust_region_max_factor >= 1):
            raise ValueError(f"PTRSettings.trust_region_max_factor must be >= 1, "
                             f"got {self.trust_region_max_factor!r}")
        for name in ("solver", "fallback_solver"):
            value = getattr(self, name)
            if (value is not None or name == "solver") and str(value).upper() not in SOLVERS:
                raise ValueError(f"PTRSettings.{name} must be one of {sorted(SOLVERS)}, "
                                 f"got {value!r}")


@runtime_checkable
class SCPProblem(Protocol):
    """What a problem module supplies to ``solve_ptr``.

    Attributes:
        nx, nu, nodes: dimensions and K (>= 3).
        free_final_time: True for free t_f (a decision variable), False to fix t_f to the
            guess' value.
        scaling: ``Scaling`` of states, inputs and time.
    """

    nx: int
    nu: int
    nodes: int
    free_final_time: bool
    scaling: Scaling

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """f(x, u) in physical time, batched over a leading axis [state units / s]."""

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(∂f/∂x (..., nx, nx), ∂f/∂u (..., nx, nu)), batched."""

    # Optional, looked up with getattr (not part of the runtime protocol check):
    #   defect_dynamics(x (nx,), u (nu,)) -> ẋ (nx,): f for one state, equal to ``dynamics``
    #       to rounding but cheap per call; the open-loop defect propagation calls it ~10^3
    #       times per solve. Falls back to ``dynamics``.
    #   defect(x_prop (K, nx), x_plan (K, nx)) -> (K,): the defect measure of ``max_defect``.

    def cache_key(self) -> tuple:
        """Hashable key: problems with equal keys share one compiled subproblem, so it must
        cover everything ``build`` bakes in as constants."""

    def build(self, v: SubproblemVariables) -> tuple[cp.Expression, list, Any]:
        """Objective (DPP, scaled variables), convex and linearised constraints, and a handle
        (typically the problem's own cp.Parameters) passed back to ``update``.

        For large K keep parameters out of the objective (tie them to variables with
        equalities instead; cvxpy densifies objective coefficients per parameter entry) and
        avoid second-order cones (see ``subproblem``)."""

    def update(self, handles: Any, reference: Reference) -> None:
        """Set the values of the problem's parameters (instance data, linearisations (2.118))
        for the subproblem about ``reference``."""

    def initial_guess(self) -> Guess:
        """S^0 of Algorithm 1."""


#: Fraction of c ε_vc given to the solvers as absolute duality-gap tolerance (see
#: ``PTRSettings.solver_options``).
GAP_FRACTION = 0.1

# One compiled subproblem per problem shape, reused by later solves in this process; the
# entries hold parameter values between calls, so concurrent solves must use processes.
_SUBPROBLEM_CACHE: dict[tuple, ConvexSubproblem] = {}


def clear_subproblem_cache() -> None:
    """Drop all compiled subproblems (the next solve of each shape compiles again)."""
    _SUBPROBLEM_CACHE.clear()


def _objective_scale(problem: SCPProblem, settings: PTRSettings) -> float:
    if settings.objective_scale is not None:
        return float(settings.objective_scale)
    weight = float(getattr(problem, "objective_weight", 1.0))
    return 1.0 / max(1.0, weight)


def _subproblem_for(problem: SCPProblem, settings: PTRSettings) -> tuple[ConvexSubproblem, bool]:
    scale = _objective_scale(problem, settings)
    key = (type(problem).__module__, type(problem).__qualname__, problem.nx, problem.nu,
           problem.nodes, bool(problem.free_final_time), settings.chunk_nodes, scale,
           problem.cache_key())
    sub = _SUBPROBLEM_CACHE.get(key)
    if sub is not None:
        return sub, False
    sub = ConvexSubproblem(problem, chunk_nodes=settings.chunk_nodes, objective_scale=scale)
    _SUBPROBLEM_CACHE[key] = sub
    return sub, True


def _reference(scaling: Scaling, x, u, t_f) -> Reference:
    return Reference(x, u, float(t_f), scaling.scale_x(x), scaling.scale_u(u),
                     float(t_f) / scaling.time_scale_s)


def _defect(problem: SCPProblem, x_prop: np.ndarray, x_plan: np.ndarray) -> float:
    custom = getattr(problem, "defect", None)
    if custom is not None:
        return float(np.max(custom(x_prop, x_plan)))
    s = problem.scaling
    return float(np.max(np.abs(s.scale_x(x_prop) - s.scale_x(x_plan))))


def solve_ptr(problem: SCPProblem, settings: PTRSettings | None = None) -> SCPResult:
    """Solve a non-convex OCP with the PTR algorithm (Algorithm 1 of Sec. 2.3).

    Args:
        problem: an ``SCPProblem``.
        settings: ``PTRSettings``; default Table 3.3.

    Returns:
        An ``SCPResult``. Infeasible subproblems, solver failures and non-convergence are
        reported through ``status`` and ``message``, not raised.
    """
    # cvxpy's DPP compile of cones grows with (variables x parameters) without this fix
    # (``cvxpy_compile``); with it the compile is O(nnz). Identical problem data either way.
    with soc_restructure_by_row_permutation():
        return _solve_ptr(problem, settings or PTRSettings())


def _discretize(problem: SCPProblem, ref: Reference, settings: PTRSettings):
    """FOH model about ``ref`` and its wall time, or (None, s) if it is not finite."""
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):
        model = foh_discretize(problem.dynamics, problem.jacobians, ref.x, ref.u, ref.t_f,
                               settings.rk4_substeps)
    ok = all(np.all(np.isfinite(arr)) for arr in model)
    return (model if ok else None), time.perf_counter() - t0


def _scaled_defect(scaling: Scaling, model, ref: Reference) -> np.ndarray:
    """Multiple-shooting defect d̄_k = x̄_{k+1} - scale(x_k propagated over interval k)."""
    return ref.x_bar[1:] - scaling.scale_x(model.x_end)


def _solve_ptr(problem: SCPProblem, settings: PTRSettings) -> SCPResult:
    t_start = time.perf_counter()
    if problem.nodes < 3:
        raise ValueError(f"solve_ptr: need at least 3 nodes, got {problem.nodes}")
    scaling = problem.scaling
    sub, built = _subproblem_for(problem, settings)
    compile_s = time.perf_counter() - t_start if built else 0.0
    solver = settings.solver.upper()
    fallback = settings.fallback_solver.upper() if settings.fallback_solver else None
    gap_abs = GAP_FRACTION * sub.objective_scale * settings.eps_vc
    options = settings.solver_options
    options = default_options(solver, gap_abs) if options is None else options
    fallback_options = settings.fallback_solver_options
    if fallback and fallback_options is None:
        fallback_options = default_options(fallback, gap_abs)

    guess = problem.initial_guess()
    ref = _reference(scaling, np.asarray(guess.x, float), np.asarray(guess.u, float), guess.t_f)
    sub.tf_fixed.value = ref.tf_bar
    trust = TrustRegionState(settings.w_tr, settings.trust_region_update == "adaptive",
                             settings.trust_region_max_factor, settings.eps_vc + settings.eps_tr)
    history: list[IterationRecord] = []
    status, message = "max_iterations", f"not converged in {settings.max_iterations} iterations"
    model, discretize_s = _discretize(problem, ref, settings)
    merit_ref: float | None = None  # φ(z_ref); unknown for the guess (no J_obj there)

    for iteration in range(1, settings.max_iterations + 1):
        if model is None:
            status, message = "discretization_error", (
                f"non-finite discrete dynamics at iteration {iteration}")
            break
        sub.set_model(model, scaling)
        sub.set_reference(ref.x_bar, ref.u_bar, ref.tf_bar)
        sub.set_weights(settings.w_vc, trust.weight)
        problem.update(sub.handles, ref)
        outcome = solve_with_fallback(sub.problem, solver, options, fallback, fallback_options,
                                      sub.compiled_for, verbose=settings.verbose)
        compile_s += outcome.compile_s
        if not outcome.ok:
            status = outcome.status if outcome.status in ("infeasible", "unbounded") else \
                "solver_error"
            message = f"iteration {iteration}: subproblem {outcome.describe()}"
            break

        x_bar, u_bar, tf_bar = sub.x.value, sub.u.value, float(sub.tf.value)
        j_obj = float(sub.objective.value)
        j_vc = settings.w_vc * float(np.sum(np.abs(sub.nu_vc.value)))
        step2 = float(np.sum((x_bar - ref.x_bar) ** 2) + np.sum((u_bar - ref.u_bar) ** 2)
                      + (tf_bar - ref.tf_bar) ** 2)
        j_tr = trust.test_value(step2)
        new = Reference(scaling.unscale_x(x_bar), scaling.unscale_u(u_bar),
                        tf_bar * scaling.time_scale_s, x_bar, u_bar, tf_bar)
        w_used = trust.weight
        converged = j_vc <= settings.eps_vc and j_tr <= settings.eps_tr        # (2.141)
        model, merit_new = None, None
        if not converged and iteration < settings.max_iterations:
            model, discretize_s = _discretize(problem, new, settings)
            if model is not None:
                merit_new = merit(j_obj, settings.w_vc, _scaled_defect(scaling, model, new))
                trust.update(merit_ref, j_obj + j_vc, merit_new)
        history.append(IterationRecord(iteration, j_obj, j_vc, j_tr, new.t_f,
                                       outcome.describe(), discretize_s, outcome.solve_s,
                                       w_used, trust.last_ratio))
        if settings.verbose:
            print(f"PTR iteration {iteration}: J_obj={j_obj:.6g} J_vc={j_vc:.2e} "
                  f"J_tr={j_tr:.2e} t_f={new.t_f:.6g} s w_tr={w_used:.3g} "
                  f"subproblem {outcome.describe()}", file=sys.stderr, flush=True)
        ref, merit_ref = new, merit_new
        if converged:
            status = "converged"
            message = f"converged in {iteration} iterations (J_vc={j_vc:.2e}, J_tr={j_tr:.2e})"
            break
    if status == "max_iterations" and history:
        last = history[-1]
        message += f" (last J_vc={last.j_vc:.2e}, J_tr={last.j_tr:.2e}, w_tr={last.w_tr:.3g})"

    result = SCPResult(status, status == "converged", message, len(history), history, compile_s)
    if history:
        result.t = np.linspace(0.0, ref.t_f, problem.nodes)
        result.x, result.u, result.t_f = ref.x, ref.u, ref.t_f
        if settings.compute_defect and ref.t_f > 0:
            t0 = time.perf_counter()
            try:
                rhs = getattr(problem, "defect_dynamics", None) or problem.dynamics
                x_prop = propagate_foh(rhs, ref.x[0], ref.u, ref.t_f,
                                       rtol=settings.defect_rtol, atol=1e-2 * settings.defect_rtol)
                result.x_propagated = x_prop
                result.max_defect = _defect(problem, x_prop, ref.x)
            except RuntimeError as exc:
                result.message += f"; defect propagation failed: {exc}"
            result.defect_s = time.perf_counter() - t0
    result.total_s = time.perf_counter() - t_start
    return result

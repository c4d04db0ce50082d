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

import time
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import cvxpy as cp
import numpy as np

from baselines.scp.cvxpy_compile import soc_restructure_by_row_permutation
from baselines.scp.discretization import foh_discretize, propagate_foh
from baselines.scp.subproblem import ConvexSubproblem, Scaling, SubproblemVariables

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

_SOLVERS = {"QOCO": cp.QOCO, "CLARABEL": cp.CLARABEL}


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
            infeasible subproblem from a numerical failure); None to disable.
        solver_options: extra keyword arguments for the solver (through cvxpy).
        compute_defect: propagate the final input open loop with solve_ivp (``max_defect``),
            through ``problem.defect_dynamics`` if the problem has it, else ``dynamics``.
        defect_rtol: relative tolerance of that propagation.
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
    compute_defect: bool = True
    defect_rtol: float = 1e-10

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
        for name in ("solver", "fallback_solver"):
            value = getattr(self, name)
            if (value is not None or name == "solver") and str(value).upper() not in _SOLVERS:
                raise ValueError(f"PTRSettings.{name} must be one of {sorted(_SOLVERS)}, "
                                 f"got {value!r}")


@dataclass(frozen=True)
class Guess:
    """Initial guess S^0 of (2.140): x (K, nx), u (K, nu) [problem units], t_f [s]."""

    x: np.ndarray
    u: np.ndarray
    t_f: float


@dataclass(frozen=True)
class Reference:
    """Nominal trajectory of an iteration, physical and scaled, handed to ``SCPProblem.update``.

    Attributes:
        x, u, t_f: physical nominal, (K, nx), (K, nu) [problem units], [s].
        x_bar, u_bar, tf_bar: the same in scaled units.
    """

    x: np.ndarray
    u: np.ndarray
    t_f: float
    x_bar: np.ndarray
    u_bar: np.ndarray
    tf_bar: float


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


@dataclass(frozen=True)
class IterationRecord:
    """One PTR iteration: objective J_obj, J_vc, J_tr and timings [s]."""

    iteration: int
    objective: float
    j_vc: float
    j_tr: float
    t_f: float
    solver_status: str
    discretize_s: float
    solve_s: float


@dataclass
class SCPResult:
    """Outcome of ``solve_ptr``; never raised, always returned.

    Attributes:
        status: "converged", "max_iterations", "infeasible", "unbounded", "solver_error" or
            "discretization_error".
        converged: True iff status == "converged".
        message: human-readable explanation.
        iterations: subproblems solved.
        history: per-iteration ``IterationRecord``s.
        compile_s: one-time cvxpy build and DPP compile time spent in this call [s] (0 when
            the cached subproblem was reused).
        total_s: wall time of the call, compile included [s].
        t: node times, shape (K,) [s]; x (K, nx), u (K, nu): last trajectory [problem units].
        t_f: final time [s].
        max_defect: largest ``problem.defect`` (default: max |scaled state difference|)
            between the nodes and the open-loop solve_ivp propagation of the final FOH input
            from x_1; NaN when not computed.
        x_propagated: that propagation at the nodes, (K, nx), or None.
        defect_s: wall time of that propagation [s] (included in ``total_s``).
    """

    status: str
    converged: bool
    message: str
    iterations: int
    history: list[IterationRecord] = field(default_factory=list)
    compile_s: float = 0.0
    total_s: float = 0.0
    t: np.ndarray | None = None
    x: np.ndarray | None = None
    u: np.ndarray | None = None
    t_f: float = float("nan")
    max_defect: float = float("nan")
    x_propagated: np.ndarray | None = None
    defect_s: float = 0.0

    @property
    def solve_s(self) -> float:
        """Wall time of the PTR iterations: total minus compile and defect check [s]."""
        return self.total_s - self.compile_s - self.defect_s


# One compiled subproblem per problem shape, reused by later solves in this process; the
# entries hold parameter values between calls, so concurrent solves must use processes.
_SUBPROBLEM_CACHE: dict[tuple, ConvexSubproblem] = {}


def clear_subproblem_cache() -> None:
    """Drop all compiled subproblems (the next solve of each shape compiles again)."""
    _SUBPROBLEM_CACHE.clear()


def _subproblem_for(problem: SCPProblem, settings: PTRSettings) -> tuple[ConvexSubproblem, bool]:
    key = (type(problem).__module__, type(problem).__qualname__, problem.nx, problem.nu,
           problem.nodes, bool(problem.free_final_time), settings.chunk_nodes,
           problem.cache_key())
    sub = _SUBPROBLEM_CACHE.get(key)
    if sub is not None:
        return sub, False
    sub = ConvexSubproblem(problem, chunk_nodes=settings.chunk_nodes)
    _SUBPROBLEM_CACHE[key] = sub
    return sub, True


_OPTIMAL = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


def _solve_subproblem(sub: ConvexSubproblem, solver: str, settings: PTRSettings):
    """Compile if needed and solve; return (cvxpy status or None, solve s, compile s, error)."""
    compile_s = 0.0
    options = settings.solver_options if solver == settings.solver.upper() else None
    try:
        if solver not in sub.compiled_for:
            t0 = time.perf_counter()
            sub.compile(solver)
            compile_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        status = sub.solve(solver, options)
        return status, time.perf_counter() - t0, compile_s, None
    except cp.SolverError as exc:
        return None, 0.0, compile_s, f"{solver}: {exc}"


def _reference(scaling: Scaling, x, u, t_f) -> Reference:
    return Reference(x, u, float(t_f), scaling.scale_x(x), scaling.scale_u(u),
                     float(t_f) / scaling.time_scale_s)


def _defect(problem: SCPProblem, x_prop: np.ndarray, x_plan: np.ndarray) -> float:
    custom = getattr(problem, "defect", None)
    if custom is not None:
        return float(np.max(custom(x_prop, x_plan)))
    s = problem.scaling
    return float(np.max(np.abs(s.scale_x(x_prop) - s.scale_x(x_plan))))


class SCPResultView:
    """Shortcuts to the ``SCPResult`` held as ``self.scp`` by a problem's result object."""

    scp: SCPResult

    @property
    def converged(self) -> bool:
        return self.scp.converged

    @property
    def status(self) -> str:
        return self.scp.status

    @property
    def iterations(self) -> int:
        return self.scp.iterations

    @property
    def solve_time_s(self) -> float:
        """Wall time of the PTR iterations, without compile and defect check [s]."""
        return self.scp.solve_s

    @property
    def compile_time_s(self) -> float:
        return self.scp.compile_s

    @property
    def max_defect(self) -> float:
        return self.scp.max_defect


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
    # (DESIGN.md Sec. 6); with it the compile is O(nnz). Identical problem data either way.
    with soc_restructure_by_row_permutation():
        return _solve_ptr(problem, settings or PTRSettings())


def _solve_ptr(problem: SCPProblem, settings: PTRSettings) -> SCPResult:
    solver = _SOLVERS[settings.solver.upper()]
    t_start = time.perf_counter()
    if problem.nodes < 3:
        raise ValueError(f"solve_ptr: need at least 3 nodes, got {problem.nodes}")
    scaling = problem.scaling
    sub, built = _subproblem_for(problem, settings)
    compile_s = time.perf_counter() - t_start if built else 0.0

    guess = problem.initial_guess()
    ref = _reference(scaling, np.asarray(guess.x, float), np.asarray(guess.u, float), guess.t_f)
    sub.set_weights(settings.w_vc, settings.w_tr)
    sub.tf_fixed.value = ref.tf_bar
    history: list[IterationRecord] = []
    status, message = "max_iterations", f"not converged in {settings.max_iterations} iterations"

    for iteration in range(1, settings.max_iterations + 1):
        t0 = time.perf_counter()
        with np.errstate(all="ignore"):
            model = foh_discretize(problem.dynamics, problem.jacobians, ref.x, ref.u, ref.t_f,
                                   settings.rk4_substeps)
        discretize_s = time.perf_counter() - t0
        if not all(np.all(np.isfinite(arr)) for arr in model):
            status, message = "discretization_error", (
                f"non-finite discrete dynamics at iteration {iteration}")
            break
        sub.set_model(model, scaling)
        sub.set_reference(ref.x_bar, ref.u_bar, ref.tf_bar)
        problem.update(sub.handles, ref)
        solver_status, solve_s, compile_extra, error = _solve_subproblem(sub, solver, settings)
        compile_s += compile_extra
        fallback = settings.fallback_solver and _SOLVERS[settings.fallback_solver.upper()]
        if solver_status not in _OPTIMAL and fallback and fallback != solver:
            primary = solver_status or "error"
            solver_status, fb_s, compile_extra, error = _solve_subproblem(sub, fallback, settings)
            compile_s += compile_extra
            solve_s += fb_s
            solver_status = f"{solver_status or 'error'} ({fallback} after {solver} {primary})"
        if not solver_status or not solver_status.startswith(_OPTIMAL):
            if error is not None:
                status, message = "solver_error", f"iteration {iteration}: {error}"
            else:
                status = ("infeasible" if solver_status.startswith(cp.INFEASIBLE) else
                          "unbounded" if solver_status.startswith(cp.UNBOUNDED) else
                          "solver_error")
                message = f"iteration {iteration}: subproblem {solver_status}"
            break

        x_bar, u_bar, tf_bar = sub.x.value, sub.u.value, float(sub.tf.value)
        j_vc = settings.w_vc * float(np.sum(np.abs(sub.nu_vc.value)))
        j_tr = settings.w_tr * float(np.sum((x_bar - ref.x_bar) ** 2)
                                     + np.sum((u_bar - ref.u_bar) ** 2)
                                     + (tf_bar - ref.tf_bar) ** 2)
        ref = Reference(scaling.unscale_x(x_bar), scaling.unscale_u(u_bar),
                        tf_bar * scaling.time_scale_s, x_bar, u_bar, tf_bar)
        history.append(IterationRecord(iteration, float(sub.objective.value), j_vc, j_tr,
                                       ref.t_f, solver_status, discretize_s, solve_s))
        if j_vc <= settings.eps_vc and j_tr <= settings.eps_tr:
            status = "converged"
            message = f"converged in {iteration} iterations (J_vc={j_vc:.2e}, J_tr={j_tr:.2e})"
            break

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

"""Solving one PTR subproblem: a primary conic solver, a fallback, and what each reported.

cvxpy's ``Problem.solve`` turns a solver's own stop (QOCO's ``QOCO_MAX_ITER``, Clarabel's
``InsufficientProgress``, ``NumericalError``) into a generic status or a ``SolverError`` with
no iterate and no reason. The PTR engine needs both: the iterate, when it is usable, because
PTR's own convergence test (2.141) judges the trajectory, not the subproblem's last digits;
and the reason, so that a failure says which solver stopped how. So the subproblem is solved
through cvxpy's documented three-step path (``get_problem_data``, ``solve_via_data``,
``unpack_results``), which keeps the solver's raw result.

Policy (``solve_with_fallback``):
    1. the primary solver (QOCO by default, the fastest on these SOCPs); "optimal" or
       "optimal_inaccurate" is accepted;
    2. otherwise the fallback (Clarabel by default, the more robust interior-point method),
       with ``accept_unknown``: an ``InsufficientProgress`` stop that still holds a primal-dual
       iterate comes back as "optimal_inaccurate" instead of an error;
    3. otherwise, if an attempt left a primal iterate (an iteration-limit stop) whose
       constraint violation is below ``USABLE_VIOLATION`` (in the solver's scaled units),
       that iterate is used and flagged "usable";
    4. otherwise the subproblem failed; the message names every attempt's raw status.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

__all__ = ["DEFAULT_SOLVER_OPTIONS", "SOLVERS", "SolveAttempt", "SubproblemSolve",
           "default_options", "solve_with_fallback"]

SOLVERS = {"QOCO": cp.QOCO, "CLARABEL": cp.CLARABEL}

#: Options each solver gets unless ``PTRSettings.solver_options`` / ``fallback_solver_options``
#: say otherwise (besides the gap tolerance of ``default_options``). Clarabel: twice its
#: default iteration budget and ``accept_unknown`` (see the module docstring).
DEFAULT_SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "QOCO": {},
    "CLARABEL": {"max_iter": 400, "accept_unknown": True},
}
#: Each solver's option name for its absolute duality-gap tolerance, and its default.
_GAP_ABS = {"QOCO": ("abstol", 1e-7), "CLARABEL": ("tol_gap_abs", 1e-8)}

#: Largest constraint violation of a primal iterate stopped at an iteration limit for it to be
#: used (step 3 of the policy) [scaled units of the subproblem, which are O(1)].
USABLE_VIOLATION = 1e-6

_OPTIMAL = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


@dataclass(frozen=True)
class SolveAttempt:
    """One solver call: cvxpy status, the solver's own status, iterations, wall time [s]."""

    solver: str
    status: str
    raw_status: str
    iterations: int | None
    seconds: float
    error: str | None = None

    def describe(self) -> str:
        its = "" if self.iterations is None else f" after {self.iterations} iterations"
        raw = f" ({self.raw_status})" if self.raw_status and self.raw_status != self.status else ""
        return f"{self.solver} {self.status}{raw}{its}"


@dataclass(frozen=True)
class SubproblemSolve:
    """Outcome of ``solve_with_fallback``.

    Attributes:
        status: "optimal", "optimal_inaccurate", "usable" (step 3), "infeasible", "unbounded"
            or "solver_error".
        attempts: every solver call, in order.
        compile_s: cvxpy compile time spent in the calls [s]; solve_s: solver time [s].
    """

    status: str
    attempts: tuple[SolveAttempt, ...]
    compile_s: float
    solve_s: float

    @property
    def ok(self) -> bool:
        return self.status in (*_OPTIMAL, "usable")

    def describe(self) -> str:
        """One line: the accepted status and every attempt, e.g. ``optimal_inaccurate
        (QOCO user_limit (QOCO_MAX_ITER) after 80 iterations; CLARABEL optimal ...)``."""
        return f"{self.status} ({'; '.join(a.describe() for a in self.attempts)})"


def default_options(solver: str, gap_abs: float) -> dict[str, Any]:
    """``DEFAULT_SOLVER_OPTIONS[solver]`` with the absolute gap tolerance at most ``gap_abs``
    (in the solver's objective units; the solver's own default if that is tighter)."""
    name, default = _GAP_ABS[solver]
    return {**DEFAULT_SOLVER_OPTIONS[solver], name: min(default, float(gap_abs))}


def _raw_status(solution: Any) -> tuple[str, int | None]:
    raw = str(getattr(solution, "status", ""))
    raw = raw.split(".")[-1]  # Clarabel's enum prints as SolverStatus.X
    iterations = getattr(solution, "iterations", getattr(solution, "iters", None))
    return raw, (int(iterations) if iterations is not None else None)


def _attempt(problem: cp.Problem, solver: str, options: dict[str, Any],
             compiled: set[str], verbose: bool = False) -> tuple[SolveAttempt, float]:
    """Solve once with ``solver``; returns the attempt and the compile time it took."""
    t0 = time.perf_counter()
    try:
        data, chain, inverse = problem.get_problem_data(SOLVERS[solver], solver_opts=options)
    except cp.SolverError as exc:
        return SolveAttempt(solver, cp.SOLVER_ERROR, "", None, 0.0, str(exc)), 0.0
    compile_s = time.perf_counter() - t0 if solver not in compiled else 0.0
    compiled.add(solver)
    t0 = time.perf_counter()
    try:
        # warm_start off: cvxpy's QOCO path would reuse the solver object and only overwrite
        # its matrix values, which gave wrong solutions once parameter values changed between
        # instances of one shape (cvxpy 1.9.3, QOCO 0.3.2).
        solution = chain.solve_via_data(problem, data, False, verbose, dict(options))
    except Exception as exc:  # a solver crash is a failed attempt, not a crashed PTR run
        return (SolveAttempt(solver, cp.SOLVER_ERROR, type(exc).__name__, None,
                             time.perf_counter() - t0, f"{type(exc).__name__}: {exc}"),
                compile_s)
    seconds = time.perf_counter() - t0
    raw, iterations = _raw_status(solution)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.unpack_results(solution, chain, inverse)
        status = problem.status
    except cp.SolverError:
        status = cp.SOLVER_ERROR
    return SolveAttempt(solver, status, raw, iterations, seconds), compile_s


def _max_violation(problem: cp.Problem) -> float:
    worst = 0.0
    for constraint in problem.constraints:
        try:
            violation = constraint.violation()
        except (ValueError, TypeError):  # no values assigned: not a usable iterate
            return float("inf")
        value = float(np.max(violation)) if np.size(violation) else 0.0
        if not np.isfinite(value):
            return float("inf")
        worst = max(worst, value)
    return worst


def _has_primal(problem: cp.Problem) -> bool:
    return all(v.value is not None and np.all(np.isfinite(v.value)) for v in problem.variables())


def solve_with_fallback(problem: cp.Problem, solver: str, options: dict[str, Any],
                        fallback: str | None, fallback_options: dict[str, Any],
                        compiled: set[str], verbose: bool = False) -> SubproblemSolve:
    """Solve ``problem`` with the policy of the module docstring.

    Args:
        problem: the compiled-once (DPP) subproblem with its parameter values set.
        solver, fallback: keys of ``SOLVERS`` (fallback may be None or equal to solver).
        options, fallback_options: each solver's options (e.g. from ``default_options``).
        compiled: names of the solvers this problem was already compiled for (updated), so
            the first call's compile time can be told apart.
        verbose: let each solver print its own log (cvxpy's ``verbose``).
    """
    plan = [(solver, options)]
    if fallback and fallback != solver:
        plan.append((fallback, fallback_options))
    attempts: list[SolveAttempt] = []
    compile_s = solve_s = 0.0
    usable: tuple[int, dict] | None = None
    for name, opts in plan:
        attempt, c_s = _attempt(problem, name, opts, compiled, verbose)
        attempts.append(attempt)
        compile_s += c_s
        solve_s += attempt.seconds
        if attempt.status in _OPTIMAL:
            return SubproblemSolve(attempt.status, tuple(attempts), compile_s, solve_s)
        if attempt.status in (cp.INFEASIBLE, cp.UNBOUNDED) and name == "CLARABEL":
            # Clarabel detects infeasibility (QOCO does not): trust it, do not look further.
            return SubproblemSolve(attempt.status, tuple(attempts), compile_s, solve_s)
        if (usable is None and attempt.status == cp.USER_LIMIT and _has_primal(problem)
                and _max_violation(problem) <= USABLE_VIOLATION):
            usable = (len(attempts) - 1, {v.id: np.array(v.value) for v in problem.variables()})
    if usable is not None:
        for variable in problem.variables():
            variable.value = usable[1][variable.id]
        return SubproblemSolve("usable", tuple(attempts), compile_s, solve_s)
    status = next((a.status for a in attempts if a.status in (cp.INFEASIBLE, cp.UNBOUNDED)),
                  cp.SOLVER_ERROR)
    return SubproblemSolve(status, tuple(attempts), compile_s, solve_s)

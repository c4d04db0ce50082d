"""The data the PTR engine takes and returns: the initial guess, the nominal of an
iteration, and the result with its per-iteration history (``baselines.scp.engine``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Guess", "IterationRecord", "Reference", "SCPResult", "SCPResultView"]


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


@dataclass(frozen=True)
class IterationRecord:
    """One PTR iteration (one subproblem solved).

    Attributes:
        iteration: 1-based index.
        objective: the problem's J_obj at the subproblem solution.
        j_vc: w_vc ||ν||_1 (2.115); j_tr: the trust-region test value (2.141), see
            ``baselines.scp.trust_region`` (w_tr ||Δz||² while w_tr is nominal).
        t_f: final time of the solution [s].
        solver_status: the accepted status and every solver attempt (``conic``).
        discretize_s, solve_s: wall times [s].
        w_tr: trust-region weight the subproblem was solved with.
        ratio: actual / predicted merit reduction of the step (NaN if not computed).
    """

    iteration: int
    objective: float
    j_vc: float
    j_tr: float
    t_f: float
    solver_status: str
    discretize_s: float
    solve_s: float
    w_tr: float = float("nan")
    ratio: float = float("nan")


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

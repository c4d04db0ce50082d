"""Contracts of the PTR engine's pieces that the mutation run found unchecked (results/
mutation/REPORT.md, group scp_other and the hand mutants of the properties mutmut does not
mutate): which subproblem outcomes the engine may use, and the wall-time split of a run."""

from __future__ import annotations

import pytest

from baselines.scp.conic import SolveAttempt, SubproblemSolve
from baselines.scp.results import SCPResult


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

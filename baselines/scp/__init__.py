"""Penalized-Trust-Region sequential convex programming (thesis Sec. 2.3) and its problems.

``engine`` holds the problem-agnostic PTR loop (``solve_ptr``, ``PTRSettings``, ``SCPResult``),
``discretization`` the exact FOH discretisation, ``subproblem`` the parametrised convex
subproblem and ``slew`` the Minimum-Time Slew OCP of Sec. 3.2.
"""

from baselines.scp.discretization import FOHModel, foh_discretize, propagate_foh
from baselines.scp.engine import (
    Guess,
    IterationRecord,
    PTRSettings,
    Reference,
    SCPProblem,
    SCPResult,
    clear_subproblem_cache,
    solve_ptr,
)
from baselines.scp.subproblem import Scaling, SubproblemVariables

__all__ = [
    "FOHModel",
    "Guess",
    "IterationRecord",
    "PTRSettings",
    "Reference",
    "SCPProblem",
    "SCPResult",
    "Scaling",
    "SubproblemVariables",
    "clear_subproblem_cache",
    "foh_discretize",
    "propagate_foh",
    "solve_ptr",
]

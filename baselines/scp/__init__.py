"""Penalized-Trust-Region sequential convex programming (thesis Sec. 2.3, Algorithm 1): the
problem-agnostic engine; the thesis' problems that it solves are in ``baselines.ocp``.

* ``engine``: the PTR loop (``solve_ptr``, ``PTRSettings``) and the ``SCPProblem`` protocol a
  problem implements;
* ``results``: what a solve returns (``SCPResult``, ``IterationRecord``, ``Guess``,
  ``Reference``);
* ``discretization``: the exact FOH discretisation (``foh_discretize``, ``propagate_foh``);
* ``subproblem``: the parametrised convex subproblem and its ``Scaling``;
* ``trust_region``: the merit function and the adaptive trust-region weight;
* ``conic``: the conic solvers and their fallback; ``cvxpy_compile``: a memory fix for
  cvxpy's DPP compile of problems with second-order cones;
* ``ptr_memory``: the memory estimate of a solve, checked before any work.

``solve_ptr``, ``PTRSettings``, ``SCPProblem`` and ``SCPResult`` are importable from here.
"""

from baselines.scp.engine import PTRSettings, SCPProblem, SCPResult, solve_ptr

__all__ = ["PTRSettings", "SCPProblem", "SCPResult", "solve_ptr"]

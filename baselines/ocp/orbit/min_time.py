"""The fixed-t_f minimum-peak-thrust iteration that gives the orbit problems minimum time.

Each PTR solve holds t_f fixed and minimises the peak thrust fraction σ = max_k ||T_k|| /
T_max; ``minimum_time_iteration`` moves t_f until a solve has 1 - SIGMA_TOLERANCE <= σ <= 1
(the ``orbit_raise`` module docstring explains why minimum time is not a free-t_f PTR solve
here). Nothing here depends on the direction of the transfer: σ measures the thrust
magnitude, and σ t_f (or σ t_f² for a phase change) is nearly invariant either way.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.scp.engine import SCPResult

__all__ = ["MAX_TIME_UPDATES", "SIGMA_TOLERANCE", "MinimumTimeResult", "minimum_time_iteration"]

#: Fixed-t_f solves of the minimum-time iteration, and the |σ - 1| that ends it.
MAX_TIME_UPDATES, SIGMA_TOLERANCE = 6, 1e-3


def _update_record(t_f: float, sigma: float, result: SCPResult) -> dict:
    return {"t_f_s": float(t_f), "sigma": sigma, "converged": result.converged,
            "iterations": result.iterations, "solve_s": result.solve_s,
            "compile_s": result.compile_s, "defect_s": result.defect_s}


def minimum_time_iteration(solve_at, t_f: float, exponent: float,
                           phase_step_s: float | None = None):
    """Smallest t_f with peak thrust fraction σ*(t_f) <= 1, to SIGMA_TOLERANCE.

    ``solve_at(t_f) -> (SCPResult, problem, σ)``. Steps t_f <- t_f σ^exponent (σ t_f^(1 /
    exponent) is nearly invariant) until a solve has 1 - SIGMA_TOLERANCE <= σ <= 1; once
    t_f values with σ > 1 and σ <= 1 are known (σ*(t_f) need not be monotone: with J2 the
    osculating terminal a and e depend on the final orbit phase), the next t_f is the
    regula-falsi point of that bracket. With ``phase_step_s`` (the perturbed orbit raise: half
    the final period, the period of the J2 short-period terms in the osculating a and e) t_f
    only moves by whole steps from the first t_f, rounded up, so the final phase, and with
    it σ*'s dependence on it, is kept; the first feasible solve ends the search. Returns
    the (result, problem) of the smallest feasible t_f found (the last solve if none is) and
    one ``_update_record`` per solve.
    """
    records, solves = [], []
    for _ in range(MAX_TIME_UPDATES):
        result, problem, sigma = solve_at(t_f)
        if result.u is None:
            break
        records.append(_update_record(t_f, sigma, result))
        solves.append((t_f, sigma, result, problem))
        if not result.converged:
            break
        if 1.0 - SIGMA_TOLERANCE <= sigma <= 1.0:
            break
        above = [(t, s) for t, s, r, _ in solves if s > 1.0 and r.converged]
        below = [(t, s) for t, s, r, _ in solves if s <= 1.0 and r.converged]
        lo = max(above, default=None)
        hi = min(below, default=None)
        if phase_step_s is not None:
            if hi is not None:
                break
            steps = math.ceil(t_f * (sigma**exponent - 1.0) / phase_step_s - 1e-9)
            t_f = t_f + max(steps, 1) * phase_step_s
        elif lo is not None and hi is not None and lo[0] < hi[0]:
            frac = (lo[1] - 1.0) / (lo[1] - hi[1])
            t_f = lo[0] + float(np.clip(frac, 0.1, 0.9)) * (hi[0] - lo[0])
        else:  # aim just inside the tolerance band
            t_f = t_f * sigma**exponent * (1.0 + 0.5 * SIGMA_TOLERANCE * exponent)
    feasible = [item for item in solves if item[1] <= 1.0 and item[2].converged]
    if feasible:
        _, _, result, problem = min(feasible, key=lambda item: item[0])
    elif solves:
        _, _, result, problem = solves[-1]
    return result, problem, records


class MinimumTimeResult:
    """What the orbit results (``OrbitRaiseResult``, ``LeoPhasingResult``) read off their
    fixed-t_f solves and their open-loop check. A subclass has ``scp`` (the ``SCPResult``
    kept), ``problem`` (with ``defect(x_prop, x_plan)``), ``check`` (``OpenLoopCheck`` or
    None) and ``time_updates`` (the records of ``minimum_time_iteration``)."""

    @property
    def converged(self) -> bool:
        return self.scp.converged

    @property
    def solve_time_s(self) -> float:
        """Wall time of the PTR iterations of all fixed-t_f solves, without compile and
        defect checks [s]."""
        return float(sum(u["solve_s"] for u in self.time_updates))

    @property
    def total_iterations(self) -> int:
        return int(sum(u["iterations"] for u in self.time_updates))

    @property
    def max_defect_m(self) -> float:
        """Largest node position error of the open-loop propagation against the plan (over
        the satellites of a constellation) [m]."""
        if self.check is None:
            return math.nan
        return float(np.max(self.problem.defect(self.check.x_nodes, self.scp.x)))

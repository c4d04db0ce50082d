"""Speed of the Minimum-Effort Multi-Target Pointing OCP on the default scenario, K = 601
(Tables 3.2-3.3; the thesis reports 9 iterations and 144.6 s in MATLAB/CVX).

Timed separately: the scenario and schedule (orbit propagation, access, scheduler); the
one-time build (cvxpy problem construction and DPP compile, with the process' peak-memory
growth over it); then ``--repeats`` PTR solves on the cached subproblem without the defect
check (the wall time a planner pays per instance), split per iteration into discretisation
and subproblem; and one open-loop solve_ivp defect check. The machine is shared, so the
1/5/15-minute load averages are recorded before and after. Writes
``results/benchmarks/bench_pointing.json`` atomically.

    python benchmarks/bench_pointing.py [--repeats 3] [--out FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, write_json_atomic

TARGET_TOTAL_S = 10.0
THESIS = {"iterations": 9, "wall_s": 144.6, "platform": "MATLAB/CVX, 2015 MacBook Pro 2.5 GHz i7"}


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def _summary(values) -> dict:
    values = list(values)
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def _series(problem, settings, repeats: int, solve_ptr, build_s: float) -> dict:
    """``repeats`` solves on the cached subproblem: wall time and its per-iteration split."""
    solves = [solve_ptr(problem, settings) for _ in range(repeats)]
    for result in solves:
        if not result.converged:
            raise RuntimeError(f"bench_pointing: not converged: {result.message}")
    iterations = [r.iterations for r in solves]
    disc = [sum(h.discretize_s for h in r.history) for r in solves]
    sub = [sum(h.solve_s for h in r.history) for r in solves]
    wall = [r.total_s for r in solves]
    total = build_s + statistics.median(wall)
    return {
        "solve_wall_s": _summary(wall),
        "iterations": _summary(iterations),
        "discretization_s_total": _summary(disc),
        "subproblem_s_total": _summary(sub),
        "discretization_s_per_iteration": _summary(d / n for d, n in zip(disc, iterations)),
        "subproblem_s_per_iteration": _summary(s / n for s, n in zip(sub, iterations)),
        "total_s_build_plus_median_solve": total,
        "meets_target": total <= TARGET_TOTAL_S,
    }


def run(repeats: int) -> dict:
    from baselines.scp.engine import clear_subproblem_cache, solve_ptr
    from baselines.scp.pointing import (
        POINTING_SETTINGS,
        PointingProblem,
        nadir_attitude_quat,
        soc_restructure_by_row_permutation,
        task_from_schedule,
    )
    from sc_envs.dynamics.quaternion import quat_to_rotation_matrix
    from sc_envs.scenarios.earth_observation import EarthObservationPass
    from sc_envs.scenarios.pointing_schedule import build_schedule
    from sc_envs.spacecraft import AgileImager

    load_before = list(os.getloadavg())
    vehicle = AgileImager()
    t0 = time.perf_counter()
    scenario = EarthObservationPass()
    initial_attitude = quat_to_rotation_matrix(nadir_attitude_quat(scenario))
    schedule = build_schedule(scenario, None, initial_attitude)
    task = task_from_schedule(scenario, schedule, vehicle)
    scenario_s = time.perf_counter() - t0
    problem = PointingProblem(vehicle, task)
    timing = dataclasses.replace(POINTING_SETTINGS, compute_defect=False)

    clear_subproblem_cache()
    rss0 = _rss_mb()
    with soc_restructure_by_row_permutation():
        first = solve_ptr(problem, POINTING_SETTINGS)
        rss1 = _rss_mb()
        series = {guess: _series(PointingProblem(vehicle, task, initial_rates=guess), timing,
                                 repeats, solve_ptr, first.compile_s)
                  for guess in ("zero", "slerp")}
    if not first.converged:
        raise RuntimeError(f"bench_pointing: not converged: {first.message}")
    record = {
        "what": "Minimum-Effort Multi-Target Pointing OCP (3.14), default scenario, K = 601, "
                "PTR (Table 3.3 settings), QOCO with Clarabel fallback",
        "n_targets": int(task.targets.q_mask.sum()),
        "n_regions": len(schedule.regions_visited),
        "scenario_and_schedule_s": scenario_s,
        "build_and_compile_s": first.compile_s,
        "build_peak_memory_growth_MB": rss1 - rss0,
        "process_peak_memory_MB": _rss_mb(),
        "first_solve_wall_s": first.total_s,
        "defect_check_s": first.defect_s,
        "max_defect": first.max_defect,
        "guess_zero_rates_thesis": series["zero"],
        "guess_slerp_rates": series["slerp"],
        "target_total_s": TARGET_TOTAL_S,
        "thesis": THESIS,
        "load_average_1_5_15_min_before": load_before,
        "load_average_1_5_15_min_after": list(os.getloadavg()),
        "machine": machine_info(),
    }
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_pointing.json")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    record = run(args.repeats)
    write_json_atomic(args.out, record)
    print(f"build {record['build_and_compile_s']:.2f} s "
          f"(+{record['build_peak_memory_growth_MB']:.0f} MB), defect check "
          f"{record['defect_check_s']:.2f} s; load {record['load_average_1_5_15_min_before']} "
          f"-> {record['load_average_1_5_15_min_after']}")
    for key in ("guess_zero_rates_thesis", "guess_slerp_rates"):
        r = record[key]
        print(f"  {key}: solve median {r['solve_wall_s']['median']:.2f} s in "
              f"{r['iterations']['median']} iterations (subproblem "
              f"{r['subproblem_s_per_iteration']['median']:.2f} s, discretisation "
              f"{r['discretization_s_per_iteration']['median']:.3f} s per iteration); "
              f"build + solve {r['total_s_build_plus_median_solve']:.2f} s")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

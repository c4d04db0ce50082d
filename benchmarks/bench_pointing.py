"""Speed and reach of the Minimum-Effort Multi-Target Pointing OCP, K = 601 (Tables 3.2-3.3;
the thesis reports 9 iterations and 144.6 s in MATLAB/CVX on its default scenario).

Timed separately: the scenario and schedule (orbit propagation, access, scheduler); the
one-time build (cvxpy problem construction and DPP compile, with the process' peak-memory
growth over it); then ``--repeats`` PTR solves of the default scenario on the cached
subproblem without the defect check (the wall time a planner pays per instance), for the
default slerp-rate guess and the thesis' zero-rate guess, split per iteration into
discretisation and subproblem; one open-loop solve_ivp defect check. Then the reach: the
seeded random tasks of ``MultiTargetPointing-v0`` (``random_pointing_task(seed)``, seeds
0..``--random-tasks``-1), each solved once with each guess: status, iterations, schedule
errors against Table 3.5's tolerances (q_e^max <= 0.01, q_e^avg <= 0.002), open-loop
defect and wall time. The machine is shared, so the 1/5/15-minute load averages are
recorded before and after. Writes ``results/benchmarks/bench_pointing.json`` atomically.

    python benchmarks/bench_pointing.py [--repeats 5] [--random-tasks 40] [--out FILE]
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

#: Acceptance of the robustness work: median solve of the default scenario [s].
TARGET_SOLVE_S = 3.0
TARGET_RANDOM_CONVERGED = 38  # of seeds 0-39
TABLE_3_5_TOLERANCES = {"q_err_max": 0.01, "q_err_avg": 0.002}
THESIS = {"iterations": 9, "wall_s": 144.6, "platform": "MATLAB/CVX, 2015 MacBook Pro 2.5 GHz i7"}
GUESSES = ("slerp", "zero")


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def _summary(values) -> dict:
    values = list(values)
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def _series(problem, settings, repeats: int, solve_ptr) -> dict:
    """``repeats`` solves on the cached subproblem: wall time and its per-iteration split."""
    solves = [solve_ptr(problem, settings) for _ in range(repeats)]
    for result in solves:
        if not result.converged:
            raise RuntimeError(f"bench_pointing: not converged: {result.message}")
    iterations = [r.iterations for r in solves]
    disc = [sum(h.discretize_s for h in r.history) for r in solves]
    sub = [sum(h.solve_s for h in r.history) for r in solves]
    wall = [r.total_s for r in solves]
    return {
        "solve_wall_s": _summary(wall),
        "iterations": _summary(iterations),
        "discretization_s_total": _summary(disc),
        "subproblem_s_total": _summary(sub),
        "discretization_s_per_iteration": _summary(d / n for d, n in zip(disc, iterations)),
        "subproblem_s_per_iteration": _summary(s / n for s, n in zip(sub, iterations)),
        "meets_target": statistics.median(wall) <= TARGET_SOLVE_S,
    }


def _random_tasks(n_seeds: int) -> dict:
    from baselines.ocp.pointing.solve import solve_pointing
    from baselines.ocp.pointing.task import random_pointing_task

    rows = []
    for seed in range(n_seeds):
        drawn = random_pointing_task(seed)
        for guess in GUESSES:
            t0 = time.perf_counter()
            r = solve_pointing(task=drawn.task, initial_rates=guess)
            wall = time.perf_counter() - t0
            meets = r.converged and all(r.metrics.get(k, float("inf")) <= v
                                        for k, v in TABLE_3_5_TOLERANCES.items())
            rows.append({"seed": seed, "initial_rates": guess, "status": r.scp.status,
                         "iterations": r.scp.iterations,
                         "n_targets": int(drawn.task.targets.q_mask.sum()),
                         "q_err_max": r.metrics.get("q_err_max"),
                         "q_err_avg": r.metrics.get("q_err_avg"),
                         "max_defect": r.scp.max_defect, "energy_J": r.energy_J,
                         "meets_table_3_5": bool(meets), "wall_s": wall,
                         "message": r.scp.message})
            print(f"  random task {seed:2d} {guess:5s}: {r.scp.status} in "
                  f"{r.scp.iterations} iterations, q_e^max {rows[-1]['q_err_max']}, "
                  f"{wall:.1f} s", flush=True)
    summary = {}
    for guess in GUESSES:
        mine = [row for row in rows if row["initial_rates"] == guess]
        summary[guess] = {
            "converged": sum(row["status"] == "converged" for row in mine),
            "meets_table_3_5": sum(row["meets_table_3_5"] for row in mine),
            "seeds": len(mine),
            "iterations": _summary(row["iterations"] for row in mine),
            "wall_s": _summary(row["wall_s"] for row in mine),
            "meets_target": sum(row["meets_table_3_5"] for row in mine)
            >= TARGET_RANDOM_CONVERGED * len(mine) / 40,
        }
    return {"summary": summary, "rows": rows}


def run(repeats: int, n_random: int) -> dict:
    from baselines.ocp.pointing.solve import (
        POINTING_SETTINGS,
        PointingProblem,
        nadir_attitude_quat,
        soc_restructure_by_row_permutation,
        task_from_schedule,
    )
    from baselines.scp.engine import clear_subproblem_cache, solve_ptr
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
    timing = dataclasses.replace(POINTING_SETTINGS, compute_defect=False)

    clear_subproblem_cache()
    rss0 = _rss_mb()
    with soc_restructure_by_row_permutation():
        first = solve_ptr(PointingProblem(vehicle, task), POINTING_SETTINGS)
        rss1 = _rss_mb()
        series = {guess: _series(PointingProblem(vehicle, task, initial_rates=guess), timing,
                                 repeats, solve_ptr) for guess in GUESSES}
    if not first.converged:
        raise RuntimeError(f"bench_pointing: not converged: {first.message}")
    random = _random_tasks(n_random) if n_random else None
    return {
        "what": "Minimum-Effort Multi-Target Pointing OCP (3.14), K = 601, PTR (Table 3.3 "
                "settings, eps_tr 1e-5), QOCO with Clarabel fallback; default scenario and "
                "seeded random tasks",
        "n_targets": int(task.targets.q_mask.sum()),
        "n_regions": len(schedule.regions_visited),
        "scenario_and_schedule_s": scenario_s,
        "build_and_compile_s": first.compile_s,
        "build_peak_memory_growth_MB": rss1 - rss0,
        "process_peak_memory_MB": _rss_mb(),
        "first_solve_wall_s": first.total_s,
        "defect_check_s": first.defect_s,
        "max_defect": first.max_defect,
        "guess_slerp_rates_default": series["slerp"],
        "guess_zero_rates_thesis": series["zero"],
        "target_solve_s": TARGET_SOLVE_S,
        "random_tasks": random,
        "target_random_tasks": f">= {TARGET_RANDOM_CONVERGED} of seeds 0-39 converge within "
                               f"Table 3.5's tolerances",
        "thesis": THESIS,
        "load_average_1_5_15_min_before": load_before,
        "load_average_1_5_15_min_after": list(os.getloadavg()),
        "machine": machine_info(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--random-tasks", type=int, default=40, metavar="N",
                        help="seeded random tasks 0..N-1 (0 to skip)")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_pointing.json")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.random_tasks < 0:
        parser.error("--repeats must be >= 1 and --random-tasks >= 0")
    record = run(args.repeats, args.random_tasks)
    write_json_atomic(args.out, record)
    print(f"build {record['build_and_compile_s']:.2f} s "
          f"(+{record['build_peak_memory_growth_MB']:.0f} MB), defect check "
          f"{record['defect_check_s']:.2f} s; load {record['load_average_1_5_15_min_before']} "
          f"-> {record['load_average_1_5_15_min_after']}")
    for key in ("guess_slerp_rates_default", "guess_zero_rates_thesis"):
        r = record[key]
        print(f"  {key}: solve median {r['solve_wall_s']['median']:.2f} s in "
              f"{r['iterations']['median']} iterations (subproblem "
              f"{r['subproblem_s_per_iteration']['median']:.2f} s, discretisation "
              f"{r['discretization_s_per_iteration']['median']:.3f} s per iteration)")
    if record["random_tasks"]:
        for guess, s in record["random_tasks"]["summary"].items():
            print(f"  random tasks, {guess}: {s['converged']}/{s['seeds']} converged, "
                  f"{s['meets_table_3_5']} within Table 3.5's tolerances, iterations median "
                  f"{s['iterations']['median']}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

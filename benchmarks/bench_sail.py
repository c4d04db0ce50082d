"""Speed of the minimum-time solar-sail rendezvous (4.34)-(4.41), thesis example: 1 AU circular
ecliptic start, 2 AU circular target inclined 5 deg, a_c = 1 mm/s^2, K = 80, QOCO.

One warm-up solve pays the cvxpy build and DPP compile of both subproblem shapes; then the
whole ``solve_sail_rendezvous`` call (phasing and guess propagation, both PTR stages, the
open-loop solve_ivp defect check) is timed ``--repeats`` times, with its split into guess,
discretisation, subproblem solves and defect check. Target: <= 30 s a solve on 2 cores.
Writes ``results/benchmarks/bench_sail.json`` atomically.

    python benchmarks/bench_sail.py [--repeats 3] [--nodes 80] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import RESULTS_DIR, machine_info, write_json_atomic

from baselines.ocp.sail.solve import solve_sail_rendezvous

TARGET_S = 30.0


def _spread(values) -> dict:
    values = sorted(values)
    q1, _, q3 = statistics.quantiles(values, n=4) if len(values) > 1 else (values[0],) * 3
    return {"median": statistics.median(values), "iqr": q3 - q1, "min": values[0],
            "max": values[-1], "n": len(values)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--nodes", type=int, default=80)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_sail.json")
    args = parser.parse_args(argv)

    load_before = list(os.getloadavg())
    t0 = time.perf_counter()
    warm = solve_sail_rendezvous(nodes=args.nodes)
    warm_s = time.perf_counter() - t0
    samples = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        res = solve_sail_rendezvous(nodes=args.nodes)
        wall = time.perf_counter() - t0
        scp = res.scp
        samples.append({
            "wall_s": wall,
            "iterations": scp.iterations,
            "polish_iterations": res.polish_iterations,
            "converged": scp.converged,
            "final_time_days": res.final_time_days,
            "guess_and_phasing_s": wall - scp.total_s,
            "discretize_s": sum(rec.discretize_s for rec in scp.history),
            "subproblem_s": sum(rec.solve_s for rec in scp.history),
            "ptr_iterations_s": scp.solve_s,
            "compile_s": scp.compile_s,
            "defect_check_s": scp.defect_s,
        })
    record = {
        "what": "solve_sail_rendezvous, thesis Sec. 4.3 example (a_c = 1 mm/s^2, 1 -> 2 AU, "
                "5 deg), whole call incl. guess, both PTR stages and the defect check",
        "nodes": args.nodes,
        "target_s": TARGET_S,
        "warmup_s": warm_s,
        "warmup_compile_s": warm.scp.compile_s,
        "wall_s": _spread([s["wall_s"] for s in samples]),
        "split_median_s": {key: statistics.median(s[key] for s in samples) for key in (
            "guess_and_phasing_s", "discretize_s", "subproblem_s", "ptr_iterations_s",
            "compile_s", "defect_check_s")},
        "iterations": [s["iterations"] for s in samples],
        "polish_iterations": [s["polish_iterations"] for s in samples],
        "converged": all(s["converged"] for s in samples),
        "final_time_days": samples[-1]["final_time_days"],
        "samples": samples,
        "load_average_1_5_15_min_before": load_before,
        "load_average_1_5_15_min_after": list(os.getloadavg()),
        "machine": machine_info(),
    }
    write_json_atomic(args.out, record)
    median = record["wall_s"]["median"]
    print(f"sail rendezvous K={args.nodes}: median {median:.2f} s a solve "
          f"(target <= {TARGET_S:g} s), iterations {record['iterations']}, "
          f"t_f {record['final_time_days']:.2f} d, load {load_before[0]:.2f} -> "
          f"{record['load_average_1_5_15_min_after'][0]:.2f}; wrote {args.out}")
    return 0 if record["converged"] and median <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())

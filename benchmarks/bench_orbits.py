"""Wall time of the thesis' orbit problems on the PTR engine: the 250 -> 550 km orbit raise
(unperturbed and with J2 + drag, Sec. 4.2) and the 4-satellite LEO phasing (Sec. 5.2).

Each case is solved ``--repeats`` times in this process (the first solve includes the cvxpy
build and DPP compile, later ones reuse it); recorded: wall time of the whole call, PTR
iteration time, compile time, defect/verification time, iterations, the fixed-t_f solves of
the minimum-time iteration, the answers (t_f, propellant, terminal errors) and the load
average (the machine may be shared). Targets on 2 cores: orbit raise <= 60 s unperturbed and
<= 120 s perturbed, phasing <= 120 s. Writes ``results/benchmarks/bench_orbits.json``.

    python benchmarks/bench_orbits.py [--cases raise,raise-perturbed,phasing] [--repeats 1]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from common import RESULTS_DIR, machine_info, write_json_atomic

TARGETS_S = {"raise": 60.0, "raise-perturbed": 120.0, "phasing": 120.0}


def _raise_case(perturbed: bool) -> dict:
    from baselines.cli.orbits import orbit_raise_record
    from baselines.ocp.orbit.orbit_raise import solve_orbit_raise

    t0 = time.perf_counter()
    result = solve_orbit_raise(250.0, 550.0, 28.5, perturbed=perturbed)
    wall = time.perf_counter() - t0
    record = orbit_raise_record(result)
    record["wall_time_s"] = wall
    return record


def _phasing_case() -> dict:
    from baselines.cli.orbits import leo_phasing_record
    from baselines.ocp.orbit.leo_phasing import solve_leo_phasing

    t0 = time.perf_counter()
    result = solve_leo_phasing(4)
    wall = time.perf_counter() - t0
    record = leo_phasing_record(result)
    record["wall_time_s"] = wall
    return record


_CASES = {"raise": lambda: _raise_case(False), "raise-perturbed": lambda: _raise_case(True),
          "phasing": _phasing_case}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="raise,raise-perturbed,phasing")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_orbits.json")
    args = parser.parse_args(argv)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = sorted(set(cases) - set(_CASES))
    if unknown:
        parser.error(f"unknown case(s) {unknown}; choose from {sorted(_CASES)}")
    record = {"what": "orbit problems on the PTR engine (thesis Secs. 4.2, 5.2)",
              "machine": machine_info(), "targets_s": TARGETS_S, "cases": {}}
    for case in cases:
        runs = []
        for _ in range(args.repeats):
            load_before = os.getloadavg()
            run = _CASES[case]()
            run["load_average_before_1_5_15_min"] = list(load_before)
            run["load_average_after_1_5_15_min"] = list(os.getloadavg())
            runs.append(run)
            print(f"{case}: wall {run['wall_time_s']:.1f} s (solve {run['solve_time_s']:.1f} s, "
                  f"{run['iterations_total']} iterations), converged {run['converged']}, "
                  f"t_f {run['final_time_h']:.3f} h, load {run['load_average_after_1_5_15_min']}",
                  flush=True)
        walls = sorted(r["wall_time_s"] for r in runs)
        record["cases"][case] = {"runs": runs, "median_wall_s": walls[len(walls) // 2],
                                 "meets_target": walls[len(walls) // 2] <= TARGETS_S[case]}
    write_json_atomic(args.out, record)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Speed of the PTR engine on the thesis' reference case: a 60-degree minimum-time slew about
(1, 1, 1)/sqrt(3), K = 30 (Tables 3.2-3.3; the thesis reports 20.3 s in MATLAB/CVX).

The one-time build (cvxpy problem construction and DPP compile) is timed separately; then the
slew is solved ``--repeats`` times on the cached subproblem, with and without the open-loop
solve_ivp defect check. Writes ``results/benchmarks/bench_scp.json`` atomically.

    python benchmarks/bench_scp.py [--repeats 15] [--out results/benchmarks/bench_scp.json]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from baselines.scp.engine import PTRSettings, clear_subproblem_cache
from baselines.scp.slew import solve_min_time_slew

AXIS = np.ones(3) / np.sqrt(3.0)
ANGLE_DEG = 60.0
NODES = 30
TARGET_S = 0.25
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "results" / "benchmarks" / "bench_scp.json"


def _spread(values) -> dict:
    v = np.asarray(values, dtype=np.float64)
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": med, "iqr": q3 - q1, "min": v.min(), "max": v.max(), "n": int(v.size)}


def _machine() -> dict:
    versions = {}
    for pkg in ("numpy", "scipy", "cvxpy", "qoco", "clarabel"):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = None
    return {"platform": platform.platform(), "processor": platform.processor() or None,
            "machine": platform.machine(), "cpu_count": os.cpu_count(),
            "python": sys.version.split()[0], "versions": versions,
            "load_average_1_5_15_min": list(os.getloadavg()) if hasattr(os, "getloadavg")
            else None}


def _series(repeats: int, settings: PTRSettings) -> dict:
    wall, iterations, disc, sub, defect, final_times = [], [], [], [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = solve_min_time_slew(AXIS, ANGLE_DEG, nodes=NODES, settings=settings)
        wall.append(time.perf_counter() - t0)
        if not result.converged:
            raise RuntimeError(f"bench_scp: slew did not converge: {result.scp.message}")
        history = result.scp.history
        iterations.append(result.scp.iterations)
        disc.append(sum(h.discretize_s for h in history))
        sub.append(sum(h.solve_s for h in history))
        defect.append(result.scp.defect_s)
        final_times.append(result.final_time_s)
    per_iter_disc = np.asarray(disc) / np.asarray(iterations)
    per_iter_sub = np.asarray(sub) / np.asarray(iterations)
    return {
        "wall_s": _spread(wall),
        "iterations": _spread(iterations),
        "discretization_s_total": _spread(disc),
        "subproblem_s_total": _spread(sub),
        "discretization_s_per_iteration": _spread(per_iter_disc),
        "subproblem_s_per_iteration": _spread(per_iter_sub),
        "defect_check_s": _spread(defect),
        "final_time_s": _spread(final_times),
    }


def run(repeats: int) -> dict:
    clear_subproblem_cache()
    t0 = time.perf_counter()
    first = solve_min_time_slew(AXIS, ANGLE_DEG, nodes=NODES)
    first_wall = time.perf_counter() - t0
    full = _series(repeats, PTRSettings())
    no_defect = _series(repeats, PTRSettings(compute_defect=False))
    return {
        "what": "PTR minimum-time slew, 60 deg about (1,1,1)/sqrt(3), K=30, QOCO, Table 3.3",
        "timestamp_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "repeats": repeats,
        "target_s_per_slew": TARGET_S,
        "build": {"compile_s": first.scp.compile_s, "first_solve_wall_s": first_wall,
                  "final_time_s": first.final_time_s, "iterations": first.scp.iterations,
                  "max_defect": first.scp.max_defect, "energy_J": first.energy_J,
                  "peak_power_W": first.peak_power_W},
        "with_defect_check": full,
        "without_defect_check": no_defect,
        "thesis_reference": {"final_time_s_arbitrary_axis": 21.2, "iterations": 10,
                             "solve_s": 20.3},
        "machine": _machine(),
    }


def write_json_atomically(record: dict, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(record, fh, indent=2, default=float)
            fh.write("\n")
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="timed solves (>= 10)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output JSON path")
    args = parser.parse_args(argv)
    if args.repeats < 10:
        parser.error("--repeats must be >= 10")
    record = run(args.repeats)
    write_json_atomically(record, args.out)
    full, bare = record["with_defect_check"], record["without_defect_check"]
    print(f"build {record['build']['compile_s']:.3f} s; per slew median "
          f"{full['wall_s']['median']:.3f} s (IQR {full['wall_s']['iqr']:.3f}) with defect "
          f"check, {bare['wall_s']['median']:.3f} s without; "
          f"{full['iterations']['median']:.0f} iterations; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of the PTR engine on the thesis' reference case: a 60-degree minimum-time slew about
(1, 1, 1)/sqrt(3), K = 30 (Tables 3.2-3.3; the thesis reports 20.3 s in MATLAB/CVX).

The one-time build (cvxpy problem construction and DPP compile) is timed separately; then the
slew is solved ``--repeats`` times on the cached subproblem, with and without the open-loop
solve_ivp defect check. A second figure is the throughput of the slew-table runner
(``baselines.ocp.slew_table.table.run_slew_table``) on a small grid with ``--workers`` processes,
everything included (process start, per-process build, defect checks, CSV writing), and its
extrapolation to the 8,800-instance grid. Writes ``results/benchmarks/bench_scp.json``
atomically. The machine's load average is recorded: other processes on the machine slow
every figure.

    python benchmarks/bench_scp.py [--repeats 15] [--grid-axes 10 --grid-angles 8 --workers 2]
        [--out results/benchmarks/bench_scp.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from baselines.ocp.slew.solve import SLEW_SETTINGS, solve_min_time_slew
from baselines.scp.engine import PTRSettings, clear_subproblem_cache

AXIS = np.ones(3) / np.sqrt(3.0)
ANGLE_DEG = 60.0
NODES = 30
TARGET_S = 0.25
FULL_GRID_INSTANCES = 8800  # slew-table grid of the project issue: 100 axes x 88 angles
TARGET_FULL_GRID_MIN = 30.0  # with 2 workers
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


def _series(repeats: int, settings_by_name: dict[str, PTRSettings]) -> dict[str, dict]:
    """Time ``repeats`` solves per settings, interleaved so that a change in machine load
    affects all series alike."""
    samples = {name: {k: [] for k in ("wall", "iterations", "disc", "sub", "defect", "t_f")}
               for name in settings_by_name}
    for _ in range(repeats):
        for name, settings in settings_by_name.items():
            t0 = time.perf_counter()
            result = solve_min_time_slew(AXIS, ANGLE_DEG, nodes=NODES, settings=settings)
            wall = time.perf_counter() - t0
            if not result.converged:
                raise RuntimeError(f"bench_scp: slew did not converge: {result.scp.message}")
            history, rec = result.scp.history, samples[name]
            rec["wall"].append(wall)
            rec["iterations"].append(result.scp.iterations)
            rec["disc"].append(sum(h.discretize_s for h in history))
            rec["sub"].append(sum(h.solve_s for h in history))
            rec["defect"].append(result.scp.defect_s)
            rec["t_f"].append(result.final_time_s)
    out = {}
    for name, rec in samples.items():
        iterations = np.asarray(rec["iterations"])
        out[name] = {
            "wall_s": _spread(rec["wall"]),
            "iterations": _spread(iterations),
            "discretization_s_total": _spread(rec["disc"]),
            "subproblem_s_total": _spread(rec["sub"]),
            "discretization_s_per_iteration": _spread(np.asarray(rec["disc"]) / iterations),
            "subproblem_s_per_iteration": _spread(np.asarray(rec["sub"]) / iterations),
            "defect_check_s": _spread(rec["defect"]),
            "final_time_s": _spread(rec["t_f"]),
        }
    return out


def _load() -> list | None:
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


def _grid_throughput(n_axes: int, n_angles: int, workers: int) -> dict:
    """Instances per second of ``run_slew_table`` on an n_axes x n_angles grid [1/s]."""
    from baselines.ocp.slew_table.table import read_slew_csv, run_slew_table

    load_before = _load()
    with tempfile.TemporaryDirectory(prefix="bench_scp_grid_") as tmp:
        out_csv = Path(tmp) / "slew_table.csv"
        t0 = time.perf_counter()
        summary = run_slew_table(out_csv, n_axes, n_angles, workers=workers, progress=False)
        wall = time.perf_counter() - t0
        rows = read_slew_csv(out_csv)
    rate = summary.n_solved / wall
    iterations = [row["iterations"] for row in rows]
    return {
        "grid": f"{n_axes} axes x {n_angles} angles (baselines.ocp.slew_table.grid.slew_grid)",
        "instances": summary.n_solved, "workers": workers, "wall_s": wall,
        "instances_per_s": rate,
        "extrapolated_full_grid_min": FULL_GRID_INSTANCES / rate / 60.0,
        "full_grid_instances": FULL_GRID_INSTANCES, "target_full_grid_min": TARGET_FULL_GRID_MIN,
        "converged": sum(bool(row["converged"]) for row in rows),
        "at_max_iterations": sum(row["status"] == "max_iterations" for row in rows),
        "iterations": _spread(iterations),
        "ptr_solve_s_per_instance": _spread([row["solve_time_s"] for row in rows]),
        "load_average_before": load_before, "load_average_after": _load(),
    }


def run(repeats: int, grid_axes: int = 10, grid_angles: int = 8, workers: int = 2) -> dict:
    clear_subproblem_cache()
    t0 = time.perf_counter()
    first = solve_min_time_slew(AXIS, ANGLE_DEG, nodes=NODES)
    first_wall = time.perf_counter() - t0
    series = _series(repeats, {"with": SLEW_SETTINGS,
                               "without": dataclasses.replace(SLEW_SETTINGS,
                                                              compute_defect=False)})
    full, no_defect = series["with"], series["without"]
    load_after_series = _load()
    throughput = _grid_throughput(grid_axes, grid_angles, workers) if grid_axes > 0 else None
    return {
        "what": "PTR minimum-time slew, 60 deg about (1,1,1)/sqrt(3), K=30, QOCO, "
                "baselines.ocp.slew.solve.SLEW_SETTINGS (Table 3.3 but w_tr)",
        "timestamp_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "repeats": repeats,
        "target_s_per_slew": TARGET_S,
        "build": {"compile_s": first.scp.compile_s, "first_solve_wall_s": first_wall,
                  "final_time_s": first.final_time_s, "iterations": first.scp.iterations,
                  "max_defect": first.scp.max_defect, "energy_J": first.energy_J,
                  "peak_power_W": first.peak_power_W},
        "with_defect_check": full,
        "without_defect_check": no_defect,
        "load_average_after_single_slew_series": load_after_series,
        "slew_table_throughput": throughput,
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
    parser.add_argument("--grid-axes", type=int, default=10,
                        help="axes of the throughput grid (0 skips the throughput figure)")
    parser.add_argument("--grid-angles", type=int, default=8, help="angles of that grid")
    parser.add_argument("--workers", type=int, default=2, help="processes of that run")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output JSON path")
    args = parser.parse_args(argv)
    if args.repeats < 10:
        parser.error("--repeats must be >= 10")
    if args.grid_axes < 0 or args.grid_angles < 1 or args.workers < 1:
        parser.error("--grid-axes must be >= 0, --grid-angles and --workers >= 1")
    record = run(args.repeats, args.grid_axes, args.grid_angles, args.workers)
    write_json_atomically(record, args.out)
    full, bare = record["with_defect_check"], record["without_defect_check"]
    print(f"build {record['build']['compile_s']:.3f} s; per slew median "
          f"{full['wall_s']['median']:.3f} s (IQR {full['wall_s']['iqr']:.3f}) with defect "
          f"check, {bare['wall_s']['median']:.3f} s without; "
          f"{full['iterations']['median']:.0f} iterations; load "
          f"{record['machine']['load_average_1_5_15_min']}")
    grid = record["slew_table_throughput"]
    if grid is not None:
        print(f"slew table: {grid['instances']} instances, {grid['workers']} workers, "
              f"{grid['instances_per_s']:.2f} /s -> {grid['extrapolated_full_grid_min']:.1f} min "
              f"for {FULL_GRID_INSTANCES} ({grid['at_max_iterations']} at N_max); "
              f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

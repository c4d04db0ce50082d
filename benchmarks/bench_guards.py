"""Regression guards of the execution paths: the slew table on the local pool and the
evaluator's cost over the bare closed loop.

* ``slew_table_80``: the slew table of 8 axes x 10 angles (80 instances, K = 30) solved into
  a CSV by ``baselines.ocp.slew_table.table.run_slew_table`` on 2 local workers, everything
  included (worker start, their build of the subproblem, the defect checks, the CSV);
  target <= 12 s. The CPU time of the driver and its workers is recorded too: divided by
  the workers, it is the wall time the table would take on an idle machine.
* ``passivity_evaluate_episode``: one evaluate episode of the ``passivity`` policy on
  ``areostationary_phasing_v0`` (``baselines.evaluation.evaluate.run_episode`` with its
  trajectory recorded, exactly what ``sc-baselines evaluate`` runs for the first episode: 10
  satellites, 600 s steps, 355 sols) against ``sc-baselines simulate areostationary`` with its
  defaults (``simulate_areostationary(10, 355.0, 0)``, the thesis' closed loop); target: the
  episode within 4x the simulation's wall time. Both run in this process, so neither pays
  the interpreter's start; CPU times (``time.process_time``) are recorded beside the wall
  times, the fairer comparison on a loaded machine.

The cases are interleaved repeat by repeat so that a change of the machine's load hits them
alike; medians are reported. The machine is shared: its load average before and after is
recorded. Writes ``results/benchmarks/bench_guards.json`` atomically.

    python benchmarks/bench_guards.py [--repeats 3] [--out results/benchmarks/bench_guards.json]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import RESULTS_DIR, machine_info, write_json_atomic

from baselines.control.passivity.sim import simulate_areostationary
from baselines.evaluation.evaluate import run_episode
from baselines.ocp.slew_table.table import read_slew_csv, run_slew_table

SLEW_AXES, SLEW_ANGLES, SLEW_NODES, SLEW_WORKERS = 8, 10, 30, 2
SLEW_TARGET_S = 12.0
EPISODE_TARGET_RATIO = 4.0


def _cpu() -> float:
    """CPU time of this process and of its children that have ended (pool workers) [s]."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _timed(fn) -> tuple[float, float, object]:
    """(wall [s], CPU of this process and its ended children [s], result) of ``fn()``."""
    wall, cpu = time.perf_counter(), _cpu()
    result = fn()
    return time.perf_counter() - wall, _cpu() - cpu, result


def _spread(samples: list[float]) -> dict:
    return {"median_s": statistics.median(samples), "min_s": min(samples),
            "max_s": max(samples), "samples_s": samples}


def run(repeats: int) -> dict:
    slew, slew_cpu, converged, solve_sums = [], [], [], []
    episode_wall, episode_cpu, sim_wall, sim_cpu = [], [], [], []
    load_before = list(os.getloadavg())
    with tempfile.TemporaryDirectory(prefix="bench_guards_") as tmp:
        out = Path(tmp) / "slew.csv"
        for _ in range(repeats):
            wall, cpu, _ = _timed(lambda: run_slew_table(
                out, SLEW_AXES, SLEW_ANGLES, workers=SLEW_WORKERS, force=True,
                nodes=SLEW_NODES, progress=False))
            slew.append(wall)
            slew_cpu.append(cpu)
            rows = read_slew_csv(out)
            converged.append(sum(bool(r["converged"]) for r in rows))
            solve_sums.append(sum(float(r["solve_time_s"]) for r in rows))
            wall, cpu, (row, _) = _timed(lambda: run_episode(
                "areostationary_phasing_v0", "passivity", 0, record_trajectory=True))
            assert row["termination"] != "error", row["error"]
            episode_wall.append(wall)
            episode_cpu.append(cpu)
            wall, cpu, _ = _timed(lambda: simulate_areostationary(10, 355.0, 0))
            sim_wall.append(wall)
            sim_cpu.append(cpu)
    slew_median = statistics.median(slew)
    ratio = statistics.median(episode_wall) / statistics.median(sim_wall)
    return {
        "benchmark": "regression guards: slew table on 2 local workers; evaluate episode "
                     "vs simulate areostationary",
        "repeats": repeats,
        "slew_table_80": {
            "grid": {"axes": SLEW_AXES, "angles": SLEW_ANGLES, "nodes": SLEW_NODES,
                     "instances": SLEW_AXES * SLEW_ANGLES},
            "workers": SLEW_WORKERS, "wall": _spread(slew), "converged": converged,
            # CPU of the driver and the workers: / workers, the wall time of an idle machine
            "cpu": _spread(slew_cpu),
            "idle_wall_estimate_s": statistics.median(slew_cpu) / SLEW_WORKERS,
            # the solves' own time; the rest of workers x wall is start-up and overhead
            "solve_time_sum": _spread(solve_sums),
            "wall_per_instance_median_s": slew_median / (SLEW_AXES * SLEW_ANGLES),
            "target_s": SLEW_TARGET_S, "within_target": slew_median <= SLEW_TARGET_S},
        "passivity_evaluate_episode": {
            "episode": {"wall": _spread(episode_wall), "cpu": _spread(episode_cpu),
                        "steps": int(row["length"])},
            "simulate_areostationary": {"wall": _spread(sim_wall), "cpu": _spread(sim_cpu)},
            "ratio_wall": ratio,
            "ratio_cpu": statistics.median(episode_cpu) / statistics.median(sim_cpu),
            "target_ratio": EPISODE_TARGET_RATIO, "within_target": ratio <= EPISODE_TARGET_RATIO},
        "load_average_before": load_before, "load_average_after": list(os.getloadavg()),
        "niceness": os.nice(0),
        "note": "wall times move with the machine's load, recorded here before and after; "
                "the CPU times are the steadier comparison on a shared machine",
        "machine": machine_info(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_guards.json")
    args = parser.parse_args(argv)
    record = run(args.repeats)
    write_json_atomic(args.out, record)
    slew, episode = record["slew_table_80"], record["passivity_evaluate_episode"]
    print(f"slew table, 80 instances, 2 workers: median {slew['wall']['median_s']:.2f} s "
          f"(target <= {SLEW_TARGET_S:g} s)")
    print(f"passivity evaluate episode: {episode['episode']['wall']['median_s']:.2f} s, "
          f"x{episode['ratio_wall']:.2f} the simulation's wall time (CPU "
          f"x{episode['ratio_cpu']:.2f}; target <= {EPISODE_TARGET_RATIO:g}x)")
    print(f"load average before/after: {record['load_average_before']} / "
          f"{record['load_average_after']}; wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

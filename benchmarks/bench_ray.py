"""Overhead of the Ray backend on the slew table (``sc-baselines slew-table --backend ray``).

The same grid (``--axes`` x ``--angles``, K = ``--nodes``) is solved into a CSV by
``baselines.ocp.slew_table.table.run_slew_table``, everything included (worker start, their
per-process build of the subproblem, the defect checks, the CSV), ``--repeats`` times on
each of:

* ``local_pool``: the local process pool with 2 workers (the default backend);
* ``ray_local``: a 2-CPU local Ray (``ray.init(num_cpus=2)``, as ``--backend ray --workers 2``
  without ``--address`` does); its start-up is timed apart and the run is timed without it
  (cold workers: a Ray job never inherits another job's workers);
* ``ray_two_nodes``: a two-node cluster on this machine (``ray.cluster_utils.Cluster``, 1 CPU
  a node, started once), each repeat a new driver connecting to it (as ``--address A``);
  the connection is timed apart.

The configurations are interleaved repeat by repeat so that a change of the machine's load
hits them alike; medians are reported with the ratio to the local pool (target: within 15 %).
The machine is shared: its load average before and after is recorded. Writes
``results/benchmarks/bench_ray.json`` atomically.

    python benchmarks/bench_ray.py [--axes 4 --angles 5 --nodes 30 --repeats 3]
        [--out results/benchmarks/bench_ray.json]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import ray
from common import RESULTS_DIR, machine_info, write_json_atomic
from ray.cluster_utils import Cluster

from baselines.common.backend import BackendChoice
from baselines.ocp.slew_table.table import read_slew_csv, run_slew_table

TARGET_RATIO = 1.15
WORKERS = 2
#: Ray starts workers at niceness 15, the local pool runs at 0: on a shared machine that alone
#: halves Ray's share of the CPUs, so every Ray here runs its workers at 0 too (as the
#: backend's own local Ray does; ``ray start`` takes ``RAY_worker_niceness=0``).
NICE = {"_system_config": {"worker_niceness": 0}}


def _table(tmp: Path, name: str, args, backend: BackendChoice | None) -> tuple[float, list]:
    out = tmp / f"{name}.csv"
    t0 = time.perf_counter()
    run_slew_table(out, args.axes, args.angles, workers=WORKERS, force=True, nodes=args.nodes,
                   progress=False, backend=backend)
    return time.perf_counter() - t0, read_slew_csv(out)


def _key(rows: list) -> list:
    return [(r["instance_id"], r["converged"], r["status"], r["iterations"]) for r in rows]


def _spread(samples: list[float]) -> dict:
    return {"median_s": statistics.median(samples), "min_s": min(samples),
            "max_s": max(samples), "samples_s": samples}


def run(args) -> dict:
    walls: dict[str, list[float]] = {"local_pool": [], "ray_local": [], "ray_two_nodes": []}
    setup: dict[str, list[float]] = {"ray_local_start": [], "ray_two_nodes_connect": []}
    same_rows = True
    load_before = list(os.getloadavg())
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, **NICE})
    cluster.add_node(num_cpus=1)  # the head's system config holds for every node
    cluster.wait_for_nodes()
    try:
        with tempfile.TemporaryDirectory(prefix="bench_ray_") as tmp:
            tmp = Path(tmp)
            for _ in range(args.repeats):
                wall, reference = _table(tmp, "local", args, None)
                walls["local_pool"].append(wall)
                for name, init, setup_key in (
                        ("ray_local", {"address": "local", "num_cpus": WORKERS, **NICE},
                         "ray_local_start"),
                        ("ray_two_nodes", {"address": cluster.address},
                         "ray_two_nodes_connect")):
                    t0 = time.perf_counter()
                    ray.init(**init, include_dashboard=False, log_to_driver=False,
                             logging_level="warning")
                    setup[setup_key].append(time.perf_counter() - t0)
                    try:
                        wall, rows = _table(tmp, name, args, BackendChoice("ray"))
                    finally:
                        ray.shutdown()
                    walls[name].append(wall)
                    same_rows &= _key(rows) == _key(reference)
    finally:
        cluster.shutdown()
    local = statistics.median(walls["local_pool"])
    results = {name: {**_spread(samples), "ratio_to_local_pool":
                      statistics.median(samples) / local} for name, samples in walls.items()}
    for name, key in (("ray_local", "ray_local_start"), ("ray_two_nodes",
                                                        "ray_two_nodes_connect")):
        start = statistics.median(setup[key])
        results[name]["setup_median_s"] = start
        results[name]["ratio_to_local_pool_with_setup"] = (results[name]["median_s"]
                                                           + start) / local
        results[name]["within_target"] = results[name]["ratio_to_local_pool"] <= TARGET_RATIO
    return {
        "benchmark": "slew table: Ray backend vs the local process pool",
        "grid": {"axes": args.axes, "angles": args.angles, "nodes": args.nodes,
                 "instances": args.axes * args.angles},
        "workers_or_cpus": WORKERS, "repeats": args.repeats, "target_ratio": TARGET_RATIO,
        "results": results, "same_rows_as_local_pool": bool(same_rows),
        "ray_version": ray.__version__,
        "load_average_before": load_before, "load_average_after": list(os.getloadavg()),
        "note": "wall times and ratios move with the machine's load, recorded here before "
                "and after",
        "machine": machine_info(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--axes", type=int, default=4)
    parser.add_argument("--angles", type=int, default=5)
    parser.add_argument("--nodes", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_ray.json")
    args = parser.parse_args(argv)
    record = run(args)
    write_json_atomic(args.out, record)
    for name, result in record["results"].items():
        print(f"{name}: median {result['median_s']:.2f} s, x{result['ratio_to_local_pool']:.3f}"
              f" of the local pool")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

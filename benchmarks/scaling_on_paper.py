"""Scaling on paper: the expected wall time of the large workloads on a cluster, from the
per-task costs and the Ray overhead measured on this machine (no cluster run).

Inputs (all committed):

* ``results/slew/slew_table.csv``: the thesis grid (100 axes x 88 angles, K = 30) with each
  instance's ``solve_time_s``: the per-task cost (mean, median, max);
* ``results/benchmarks/bench_guards.json``: the 80-instance slew table on 2 workers; its wall
  time x workers minus the sum of its solve times, per worker, is a worker's start-up (its
  imports and its build of the DPP subproblem) plus the pool's overhead;
* ``results/benchmarks/bench_ray.json``: the same table on the local pool, a 2-CPU local Ray
  and a two-node cluster: Ray's overhead per task (the two-node run's extra wall time x
  CPUs / instances, floored at ``MIN_TASK_OVERHEAD_S``), its start-up and connect times;
* ``results/rl/train/*/*/config.yml`` (and the evaluations' ``config.json``): each RL run's
  wall time. A run with ``ended_utc`` has it; for the older records it is inferred from the
  start times: runs started together (three on the 2 cores) took until the first
  evaluation after them, on ``2 / 3`` of a CPU each; runs started one after another by
  ``run.sh``'s pool of ``JOBS = 2`` took until the start of the run two places later (the
  pool's slot freed; the last two only have the first evaluation as an upper bound). The
  one-CPU time per run is the median per env.

Workloads: the thesis grid for 10 vehicles (88,000 instances, one task each) on 64 CPUs;
4 envs x 10 seeds x 32 trials of RL (1,280 runs of one CPU each, every trial at the full
per-seed budget: an upper bound, early stopping of poor trials cuts it) on 64 CPUs. Model:
wall = cluster connect + worker start-up + the tasks packed onto the CPUs (the slew tasks as a
stream: total / CPUs plus the longest task; the RL runs by longest-first list scheduling),
each task paying Ray's overhead (and an RL run its process start, ``RL_RUN_START_S``). The
same model on this machine's 2 CPUs is given for comparison. Writes
``results/benchmarks/scaling_on_paper.json`` and prints the Markdown table.

    python benchmarks/scaling_on_paper.py [--cpus 64]
        [--out results/benchmarks/scaling_on_paper.json]
"""

from __future__ import annotations

import argparse
import csv
import heapq
import json
import statistics
import sys
from datetime import datetime
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import RESULTS_DIR, write_json_atomic

ROOT = Path(__file__).resolve().parent.parent
VEHICLES, RL_ENVS, RL_SEEDS, RL_TRIALS = 10, 4, 10, 32
#: A floor on Ray's per-task overhead (submission, scheduling, result transfer): the measured
#: difference is within the noise of the shared machine, Ray's own figure is ~1 ms.
MIN_TASK_OVERHEAD_S = 0.005
#: A training run's process start (interpreter, torch and SB3 imports) [s] (assumed).
RL_RUN_START_S = 10.0
RUN_SH_JOBS, MACHINE_CPUS = 2, 2


def _utc(text: str) -> datetime:
    return datetime.fromisoformat(str(text).replace("Z", "+00:00"))


def slew_costs() -> dict:
    with (ROOT / "results/slew/slew_table.csv").open(newline="") as stream:
        times = [float(r["solve_time_s"]) for r in csv.DictReader(stream)]
    guards = json.loads((RESULTS_DIR / "bench_guards.json").read_text())["slew_table_80"]
    workers = guards["workers"]
    start = (guards["wall"]["median_s"] * workers - guards["solve_time_sum"]["median_s"]) \
        / workers
    ray = json.loads((RESULTS_DIR / "bench_ray.json").read_text())
    local = ray["results"]["local_pool"]["median_s"]
    two = ray["results"]["ray_two_nodes"]
    measured = (two["median_s"] - local) * ray["workers_or_cpus"] / ray["grid"]["instances"]
    return {"instances_per_vehicle": len(times), "task_mean_s": statistics.fmean(times),
            "task_median_s": statistics.median(times), "task_max_s": max(times),
            "worker_start_s": max(start, 0.0),
            "ray_task_overhead_measured_s": measured,
            "ray_task_overhead_s": max(measured, MIN_TASK_OVERHEAD_S),
            "ray_connect_s": two["setup_median_s"],
            "ray_local_start_s": ray["results"]["ray_local"]["setup_median_s"]}


def _training_runs() -> list[dict]:
    runs = []
    for path in sorted((ROOT / "results/rl/train").glob("*/*/config.yml")):
        config = yaml.safe_load(path.read_text())
        first, last = config["runs"][0], config["runs"][-1]
        runs.append({"env": path.parent.parent.name, "run": path.parent.name,
                     "steps": int(config["total_timesteps"]),
                     "start": _utc(first["started_utc"]),
                     "end": _utc(last["ended_utc"]) if "ended_utc" in last else None})
    return runs


def rl_costs() -> dict:
    """Per env: the one-CPU wall time of a run [s] (median), how it was found, the steps."""
    runs = _training_runs()
    evals = sorted(_utc(json.loads(p.read_text())["started_utc"])
                   for p in (ROOT / "results/rl/eval").glob("*/*/config.json"))
    for run in runs:
        if run["end"] is not None:
            run.update(cpu_s=(run["end"] - run["start"]).total_seconds(), how="ended_utc")
    sessions: dict = {}
    for run in (r for r in runs if r["end"] is None):
        sessions.setdefault(min(t for t in evals if t > run["start"]), []).append(run)
    for end, members in sessions.items():
        members.sort(key=lambda r: r["start"])
        if len({r["start"] for r in members}) == 1:  # started together on the machine
            share = min(len(members), MACHINE_CPUS) / len(members)
            for run in members:
                run.update(cpu_s=(end - run["start"]).total_seconds() * share,
                           how="concurrent")
            continue
        for i, run in enumerate(members):  # run.sh's pool: a slot frees, the next starts
            later = members[i + RUN_SH_JOBS]["start"] if i + RUN_SH_JOBS < len(members) \
                else None
            run.update(cpu_s=((later or end) - run["start"]).total_seconds(),
                       how="pool" if later else "bound")
    out = {}
    for env in sorted({r["env"] for r in runs}):
        mine = [r for r in runs if r["env"] == env]
        known = [r["cpu_s"] for r in mine if r["how"] != "bound"] or \
            [min(r["cpu_s"] for r in mine)]
        out[env] = {"steps": mine[0]["steps"], "run_cpu_s": statistics.median(known),
                    "how": sorted({r["how"] for r in mine}),
                    "runs_cpu_s": {r["run"]: r["cpu_s"] for r in mine}}
    return out


def pack_longest_first(durations: list[float], cpus: int) -> float:
    """Makespan of ``durations`` on ``cpus`` slots, longest first onto the freest slot."""
    slots = [0.0] * cpus
    for duration in sorted(durations, reverse=True):
        heapq.heapreplace(slots, slots[0] + duration)
    return max(slots)


def estimate(cpus: int) -> dict:
    slew, rl = slew_costs(), rl_costs()
    instances = VEHICLES * slew["instances_per_vehicle"]
    per_task = slew["task_mean_s"] + slew["ray_task_overhead_s"]
    runs = [cost["run_cpu_s"] + RL_RUN_START_S + slew["ray_task_overhead_s"]
            for cost in rl.values() for _ in range(RL_SEEDS * RL_TRIALS)]
    rows = {}
    for where, n in (("cluster", cpus), ("this_machine", MACHINE_CPUS)):
        grid = slew["ray_connect_s"] + slew["worker_start_s"] + instances * per_task / n \
            + slew["task_max_s"]
        rows[where] = {"cpus": n, "slew_grid_s": grid,
                       "rl_s": slew["ray_connect_s"] + pack_longest_first(runs, n)}
    return {
        "benchmark": "scaling on paper: expected wall times from measured per-task costs",
        "workloads": {"slew_grid": {"vehicles": VEHICLES, "instances": instances},
                      "rl": {"envs": RL_ENVS, "seeds": RL_SEEDS, "trials": RL_TRIALS,
                             "runs": len(runs), "cpus_per_run": 1}},
        "measured": {"slew": slew, "rl": rl}, "estimates": rows,
        "assumptions": [
            "slew: every vehicle's grid costs the Table 3.1 vehicle's (the committed table's "
            "mean solve time per instance; the median is recorded beside it)",
            f"Ray overhead per task: the measured two-node figure, floored at "
            f"{MIN_TASK_OVERHEAD_S} s; cluster start: the measured connect time (the cluster "
            "itself already up); each worker pays the measured start-up once",
            "slew tasks packed as a stream (total / CPUs + the longest task); RL runs by "
            "longest-first list scheduling, one CPU each (DummyVecEnv, one torch thread)",
            f"RL: every trial at the full per-seed budget (an upper bound: early stopping "
            f"cuts it), each run paying {RL_RUN_START_S} s of process start (assumed); per-run "
            "times from a shared 2-core machine, so a dedicated CPU is likely faster",
            "CPUs of the cluster as fast as this machine's"],
        "sources": ["results/slew/slew_table.csv", "results/benchmarks/bench_guards.json",
                    "results/benchmarks/bench_ray.json", "results/rl/train/*/*/config.yml",
                    "results/rl/eval/*/*/config.json"],
    }


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h" if seconds >= 5400 else f"{seconds / 60:.0f} min"


def markdown(record: dict) -> str:
    grid, rl = record["workloads"]["slew_grid"], record["workloads"]["rl"]
    cluster, here = record["estimates"]["cluster"], record["estimates"]["this_machine"]
    slew = record["measured"]["slew"]
    return "\n".join([
        f"| workload | tasks | per task (measured) | {cluster['cpus']} CPUs | "
        f"{here['cpus']} CPUs (this machine) |", "|---|---|---|---|---|",
        f"| slew grid, {grid['vehicles']} vehicles | {grid['instances']:,} instances | "
        f"{slew['task_mean_s']:.2f} s mean ({slew['task_median_s']:.2f} s median) | "
        f"{_hours(cluster['slew_grid_s'])} | {_hours(here['slew_grid_s'])} |",
        f"| RL, {rl['envs']} envs x {rl['seeds']} seeds x {rl['trials']} trials | "
        f"{rl['runs']:,} runs | "
        + ", ".join(f"{env} {c['run_cpu_s'] / 60:.0f} min"
                    for env, c in record["measured"]["rl"].items())
        + f" | {_hours(cluster['rl_s'])} | {_hours(here['rl_s'])} |"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cpus", type=int, default=64)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "scaling_on_paper.json")
    args = parser.parse_args(argv)
    record = estimate(args.cpus)
    record["markdown"] = markdown(record)
    write_json_atomic(args.out, record)
    print(record["markdown"])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

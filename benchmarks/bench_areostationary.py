"""Speed of the areostationary phasing env and of a full passivity-controlled episode.

Measures (N = 10 satellites, 600 s control step):
- joint steps per second of ``areostationary_phasing_v0.parallel_env`` with random actions,
  with and without the moons (target >= 5000 /s);
- wall time of a full 355-sol passivity episode (target <= 20 s): the thesis' continuous-time
  closed loop (``simulate_areostationary``), the sampled-data loop on the core, and the
  ParallelEnv driven by ``PassivityTeam``;
- optionally (``--seeds K``) the thesis closed loop over seeds 0..K-1: time to tolerance,
  peak commanded thrust and delta-v.

Writes ``results/benchmarks/bench_areostationary.json``. Run:
``python benchmarks/bench_areostationary.py [--seeds 10]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

from baselines.passivity import PassivityTeam, simulate_areostationary
from sc_envs import areostationary_phasing_v0

STEPS_PER_SAMPLE = 500


def env_steps_per_second(moons: bool, repeats: int) -> dict:
    env = areostationary_phasing_v0.parallel_env(n_satellites=10, moons=moons)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [{a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.possible_agents}
               for _ in range(STEPS_PER_SAMPLE)]

    def block() -> None:
        for act in actions:
            env.step(act)

    timing = time_call(block, repeats=repeats)
    timing["joint_steps_per_s"] = STEPS_PER_SAMPLE / timing["median_s"]
    return timing


def env_passivity_episode(seed: int) -> dict:
    env = areostationary_phasing_v0.parallel_env(n_satellites=10)
    team = PassivityTeam()
    started = time.perf_counter()
    observations, _ = env.reset(seed=seed)
    team.reset(env)
    infos = {}
    while env.agents:
        actions, _ = team.predict(observations)
        observations, _, _, _, infos = env.step(actions)
    wall = time.perf_counter() - started
    info = infos["satellite_0"]
    return {"wall_time_s": wall, "time_to_tolerance_sols": info["time_to_tolerance_sols"],
            "final_spacing_err_deg_max": info["final_spacing_err_deg_max"],
            "peak_command_N": team.peak_command_N.tolist()}


def summary(result: dict) -> dict:
    return {k: v for k, v in result.items() if k != "history"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=0,
                        help="also run the thesis closed loop over seeds 0..K-1")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)

    record: dict = {"what": "areostationary_phasing_v0 (N=10, h=600 s) and passivity control",
                    "machine": machine_info(),
                    # other jobs on a shared machine slow every figure below; say how busy it was
                    "load_average_1min_start": os.getloadavg()[0]}
    record["env_random_actions_moons"] = env_steps_per_second(True, args.repeats)
    record["env_random_actions_no_moons"] = env_steps_per_second(False, args.repeats)
    print(f"env steps/s: {record['env_random_actions_moons']['joint_steps_per_s']:.0f} "
          f"(no moons {record['env_random_actions_no_moons']['joint_steps_per_s']:.0f})")
    record["passivity_episode_continuous"] = summary(simulate_areostationary(10, 355.0, 0))
    record["passivity_episode_sampled_core"] = summary(
        simulate_areostationary(10, 355.0, 0, feedback="sampled"))
    record["passivity_episode_env_team"] = env_passivity_episode(0)
    for key in ("continuous", "sampled_core", "env_team"):
        entry = record[f"passivity_episode_{key}"]
        print(f"passivity episode ({key}): {entry['wall_time_s']:.1f} s, "
              f"time to tolerance {entry['time_to_tolerance_sols']} sols")
    if args.seeds > 0:
        runs = [summary(simulate_areostationary(10, 355.0, s)) for s in range(args.seeds)]
        times = [r["time_to_tolerance_sols"] for r in runs]
        reached = [t for t in times if t is not None]
        record["thesis_closed_loop_seeds"] = {
            "seeds": list(range(args.seeds)),
            "time_to_tolerance_sols": times,
            "median_time_to_tolerance_sols": statistics.median(reached) if reached else None,
            "thesis_time_to_tolerance_sols": 303.06,
            "max_thrust_per_axis_N": [r["max_thrust_per_axis_N"] for r in runs],
            "delta_v_m_s_max_per_seed": [max(r["delta_v_m_s"]) for r in runs],
            "delta_v_m_s_mean_per_seed": [float(np.mean(r["delta_v_m_s"])) for r in runs],
            "final_spacing_err_deg_max": [r["final_spacing_err_deg_max"] for r in runs],
        }
        print(f"time to tolerance over {args.seeds} seeds: {times}")
    record["load_average_1min_end"] = os.getloadavg()[0]
    path = write_json_atomic(RESULTS_DIR / "bench_areostationary.json", record)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

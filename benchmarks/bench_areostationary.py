"""Speed of the areostationary phasing env and of a full passivity-controlled episode.

Measures (N = 10 satellites, 600 s control step):
- joint steps per second of ``areostationary_phasing_v0.parallel_env`` with random actions,
  with and without the moons (target >= 5000 /s; the env is reset when random thrust has
  pushed a satellite out of the radius band and ended the episode);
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

from baselines.control.passivity.sim import simulate_areostationary
from baselines.policies.passivity import PassivityTeam
from sc_envs import areostationary_phasing_v0

STEPS_PER_SAMPLE = 500
TARGET_STEPS_PER_S = 5000
TARGET_EPISODE_S = 20.0


def env_steps_per_second(moons: bool, repeats: int) -> dict:
    env = areostationary_phasing_v0.parallel_env(n_satellites=10, moons=moons)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [{a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.possible_agents}
               for _ in range(STEPS_PER_SAMPLE)]

    resets = [0]

    def block() -> None:
        for act in actions:
            if not env.agents:  # random thrust loses a satellite after ~1700 steps
                env.reset()
                resets[0] += 1
            env.step(act)

    block()  # warm-up
    cpu_start = time.process_time()
    timing = time_call(block, repeats=repeats)
    cpu_s = (time.process_time() - cpu_start) / repeats
    timing["joint_steps_per_s"] = STEPS_PER_SAMPLE / timing["median_s"]
    # process CPU time: what the env costs without waiting for a core on a shared machine
    timing["cpu_joint_steps_per_s"] = STEPS_PER_SAMPLE / cpu_s
    timing["target_joint_steps_per_s"] = TARGET_STEPS_PER_S
    timing["episode_resets_in_loop"] = resets[0]
    return timing


def env_passivity_episode(seed: int) -> dict:
    env = areostationary_phasing_v0.parallel_env(n_satellites=10)
    team = PassivityTeam()
    started = time.perf_counter()
    cpu_start = time.process_time()
    observations, _ = env.reset(seed=seed)
    team.reset(env)
    infos = {}
    while env.agents:
        actions, _ = team.predict(observations)
        observations, _, _, _, infos = env.step(actions)
    wall = time.perf_counter() - started
    cpu = time.process_time() - cpu_start
    info = infos["satellite_0"]
    return {"wall_time_s": wall, "cpu_time_s": cpu,
            "time_to_tolerance_sols": info["time_to_tolerance_sols"],
            "final_spacing_err_deg_max": info["final_spacing_err_deg_max"],
            "peak_command_N": team.peak_command_N.tolist()}


def summary(result: dict) -> dict:
    return {k: v for k, v in result.items() if k != "history"}


def timed_simulation(*args, **kwargs) -> dict:
    """``simulate_areostationary`` summary with the process CPU time of the whole call [s]
    (its ``wall_time_s`` covers the integration loop only)."""
    cpu_start = time.process_time()
    result = summary(simulate_areostationary(*args, **kwargs))
    result["cpu_time_s"] = time.process_time() - cpu_start
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=0,
                        help="also run the thesis closed loop over seeds 0..K-1")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_areostationary.json")
    args = parser.parse_args(argv)

    record: dict = {"what": "areostationary_phasing_v0 (N=10, h=600 s) and passivity control",
                    "machine": machine_info(),
                    # other jobs on a shared machine slow every figure below; say how busy it was
                    "load_average_1min_start": os.getloadavg()[0],
                    "load_average_1_5_15_min_start": list(os.getloadavg()),
                    "target_episode_wall_s": TARGET_EPISODE_S}
    record["env_random_actions_moons"] = env_steps_per_second(True, args.repeats)
    record["env_random_actions_no_moons"] = env_steps_per_second(False, args.repeats)
    for key in ("moons", "no_moons"):
        entry = record[f"env_random_actions_{key}"]
        print(f"env steps/s ({key}): {entry['joint_steps_per_s']:.0f} wall, "
              f"{entry['cpu_joint_steps_per_s']:.0f} CPU time")
    record["passivity_episode_continuous"] = timed_simulation(10, 355.0, 0)
    record["passivity_episode_sampled_core"] = timed_simulation(10, 355.0, 0, feedback="sampled")
    record["passivity_episode_env_team"] = env_passivity_episode(0)
    for key in ("continuous", "sampled_core", "env_team"):
        entry = record[f"passivity_episode_{key}"]
        print(f"passivity episode ({key}): {entry['wall_time_s']:.1f} s wall, "
              f"{entry['cpu_time_s']:.1f} s CPU, "
              f"time to tolerance {entry['time_to_tolerance_sols']} sols")
    if args.seeds > 0:
        runs = [timed_simulation(10, 355.0, s) for s in range(args.seeds)]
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
    record["load_average_1_5_15_min_end"] = list(os.getloadavg())
    path = write_json_atomic(args.out, record)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

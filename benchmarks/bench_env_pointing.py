"""MultiTargetPointing-v0 step rates and reset costs.

Steps per second with random actions (drawn, seeded, before timing; resets at episode ends
inside the timed loop) through ``gym.make`` (TimeLimit, OrderEnforcing, PassiveEnvChecker
included), through the raw ``env.unwrapped.step``, and env-steps per second of the natively
batched ``MultiTargetPointingVectorEnv`` at 1024 sub-environments, for the default options
and for a randomised set (inertia mismatch, disturbance torque, start error). Also the cost
of ``reset`` with the default (cached) task and with a fresh random task. Each figure is a
median over repeats; the CPU-time rate shows what the env costs without waiting for a core
on a shared machine. Writes results/benchmarks/bench_env_pointing.json.

Run: python benchmarks/bench_env_pointing.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import gymnasium as gym

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_envs import VECTOR_NUM_ENVS, bench_single, bench_vector, print_rates, with_target
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.envs.multi_target_pointing.env import MultiTargetPointingEnv
from sc_envs.envs.multi_target_pointing.vector import MultiTargetPointingVectorEnv

ENV_ID = "sc_envs/MultiTargetPointing-v0"
TARGETS_STEPS_PER_S = {"gym_make": 10_000, f"vector_{VECTOR_NUM_ENVS}": 200_000}
RANDOMISED = {"inertia_mismatch": 0.2, "disturbance_torque_random_Nm": 1e-4,
              "initial_attitude_error_deg": 10.0}


def bench_resets(repeats: int) -> dict:
    """Wall time of ``reset``: default task (cached schedule) and random task (a new
    schedule: orbit propagation, access and scheduling), each seed a new draw."""
    env = MultiTargetPointingEnv()
    env.reset(seed=0)
    default = time_call(lambda: env.reset(), repeats=repeats, inner=20)
    seeds = iter(range(1000, 1000 + 10 * repeats))
    random_task = time_call(lambda: env.reset(seed=next(seeds), options={"task": "random"}),
                            repeats=max(3, repeats // 3))
    return {"default_task_s": default, "random_task_s": random_task}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    args = parser.parse_args(argv)
    n_steps, vector_steps, repeats = (600, 10, 3) if args.quick else (2400, 60, 9)
    results = {}
    for name, options in (("default", {}), ("randomised", RANDOMISED)):
        env = gym.make(ENV_ID, **options)
        res = {
            "gym_make": with_target(bench_single(env, env.step, env.reset, n_steps, repeats),
                                    TARGETS_STEPS_PER_S.get("gym_make")),
            "raw_step": bench_single(env, env.unwrapped.step, env.unwrapped.reset, n_steps,
                                     repeats),
        }
        env.close()
        vec = MultiTargetPointingVectorEnv(VECTOR_NUM_ENVS, **options)
        key = f"vector_{VECTOR_NUM_ENVS}"
        res[key] = with_target(bench_vector(vec, vector_steps, repeats),
                               TARGETS_STEPS_PER_S.get(key))
        vec.close()
        results[name] = {"options": options, **res}
    record = {
        "what": "MultiTargetPointing-v0 steps per second with random actions (median over "
                "repeats) and reset wall times",
        "machine": machine_info(),
        "load_average_1_5_15_min": list(os.getloadavg()),
        "results": results,
        "reset": bench_resets(repeats),
        "load_average_after_1_5_15_min": list(os.getloadavg()),
    }
    path = write_json_atomic(RESULTS_DIR / "bench_env_pointing.json", record)
    print_rates(results)
    for kind, r in record["reset"].items():
        print(f"reset {kind:16s} median {r['median_s'] * 1e3:8.2f} ms")
    print(f"load average {record['load_average_1_5_15_min']} -> "
          f"{record['load_average_after_1_5_15_min']}")
    print(f"wrote {path}")
    return record


if __name__ == "__main__":
    main()

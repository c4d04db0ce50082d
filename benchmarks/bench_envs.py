"""Environment step rates: steps per second with random actions.

For each entry of ``ENTRIES``: through ``gym.make`` (the registered wrappers included:
TimeLimit, OrderEnforcing, PassiveEnvChecker), through the raw ``env.unwrapped.step``, and,
when the env has a natively batched twin, env-steps per second of that vector env at 1024
sub-environments. Actions are drawn (seeded) before timing, so only the env is timed;
resets at episode ends are inside the timed loop, as in training. Each figure is the median
over repeats of a block of steps. Writes results/benchmarks/bench_envs.json.

Run: python benchmarks/bench_envs.py [--quick]
Add an env: append an ``EnvBenchmark`` to ``ENTRIES``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

import sc_envs  # noqa: F401  (registers the ids)

VECTOR_NUM_ENVS = 1024


@dataclass(frozen=True)
class EnvBenchmark:
    """One environment to benchmark.

    Attributes:
        name: key in the JSON record.
        env_id: registered Gymnasium id.
        make_kwargs: keyword arguments for ``gym.make``.
        make_vector: ``num_envs -> VectorEnv`` for the natively batched twin, or None.
        targets_steps_per_s: target rates by measurement name (for the report only).
    """

    name: str
    env_id: str
    make_kwargs: dict = field(default_factory=dict)
    make_vector: Callable[[int], gym.vector.VectorEnv] | None = None
    targets_steps_per_s: dict = field(default_factory=dict)


def _slew_vector(num_envs: int) -> gym.vector.VectorEnv:
    from sc_envs.envs.slew.vector import SlewVectorEnv

    return SlewVectorEnv(num_envs)


ENTRIES = [
    EnvBenchmark(
        name="Slew-v0",
        env_id="sc_envs/Slew-v0",
        make_vector=_slew_vector,
        targets_steps_per_s={"gym_make": 10_000, f"vector_{VECTOR_NUM_ENVS}": 200_000},
    ),
]


def _timed(block: Callable[[], None], repeats: int) -> tuple[dict, float]:
    """Wall-time statistics of ``block`` and its mean process CPU time [s]. On a shared
    machine the CPU figure shows what the env costs without waiting for a core."""
    cpu_start = time.process_time()
    stats = time_call(block, repeats=repeats)
    return stats, (time.process_time() - cpu_start) / repeats


def _rate(timing: tuple[dict, float], steps_per_call: int, **extra) -> dict:
    stats, cpu_s = timing
    return {
        "steps_per_s_median": steps_per_call / stats["median_s"],
        "cpu_steps_per_s_mean": steps_per_call / cpu_s,
        "steps_per_s_min": steps_per_call / stats["max_s"],
        "steps_per_s_max": steps_per_call / stats["min_s"],
        "us_per_step_median": stats["median_s"] / steps_per_call * 1e6,
        "us_per_step_iqr": stats["iqr_s"] / steps_per_call * 1e6,
        "steps_per_repeat": steps_per_call,
        "repeats": stats["repeats"],
        **extra,
    }


def bench_single(env: gym.Env, step: Callable, reset: Callable, n_steps: int,
                 repeats: int, seed: int = 0) -> dict:
    """Median rate of ``step(action)`` over blocks of ``n_steps`` random actions."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(n_steps)]
    reset(seed=seed)

    def block() -> None:
        for action in actions:
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                reset()

    block()  # warm-up
    return _rate(_timed(block, repeats), n_steps)


def bench_vector(env: gym.vector.VectorEnv, n_steps: int, repeats: int,
                 seed: int = 0) -> dict:
    """Median env-steps per second of a vector env (autoreset inside)."""
    rng = np.random.default_rng(seed)
    space = env.single_action_space
    actions = rng.uniform(space.low, space.high, (n_steps, env.num_envs, *space.shape))
    actions = actions.astype(space.dtype)
    env.reset(seed=seed)

    def block() -> None:
        for batch in actions:
            env.step(batch)

    block()
    return _rate(_timed(block, repeats), n_steps * env.num_envs,
                 num_envs=env.num_envs)


def run_entry(entry: EnvBenchmark, n_steps: int, vector_steps: int, repeats: int) -> dict:
    env = gym.make(entry.env_id, **entry.make_kwargs)
    result = {
        "gym_make": bench_single(env, env.step, env.reset, n_steps, repeats),
        "raw_step": bench_single(env, env.unwrapped.step, env.unwrapped.reset, n_steps,
                                 repeats),
    }
    env.close()
    if entry.make_vector is not None:
        vec = entry.make_vector(VECTOR_NUM_ENVS)
        result[f"vector_{VECTOR_NUM_ENVS}"] = bench_vector(vec, vector_steps, repeats)
        vec.close()
    for key, target in entry.targets_steps_per_s.items():
        if key in result:
            with_target(result[key], target)
    return result


def with_target(rate: dict, target: float | None) -> dict:
    """``rate`` (a ``bench_single`` / ``bench_vector`` record) with ``target_steps_per_s``
    and ``meets_target`` added when there is a target."""
    if target is not None:
        rate["target_steps_per_s"] = target
        rate["meets_target"] = rate["steps_per_s_median"] >= target
    return rate


def print_rates(results: dict) -> None:
    """One line per env and measurement of ``{env: {measurement: rate}}`` (an ``options``
    entry beside the measurements is skipped): median steps/s, us/step, CPU-time rate,
    target."""
    for name, res in results.items():
        for kind, r in res.items():
            if kind == "options":
                continue
            target = r.get("target_steps_per_s")
            note = "" if target is None else (
                f"  target {target:,}: {'met' if r['meets_target'] else 'NOT met'}")
            print(f"{name:10s} {kind:12s} {r['steps_per_s_median']:12,.0f} steps/s "
                  f"({r['us_per_step_median']:.2f} us/step; CPU-time rate "
                  f"{r['cpu_steps_per_s_mean']:,.0f}/s){note}")


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    args = parser.parse_args(argv)
    n_steps, vector_steps, repeats = (500, 20, 3) if args.quick else (2000, 100, 9)
    record = {
        "what": "environment steps per second with random actions (median over repeats)",
        "machine": machine_info(),
        "load_average_1_5_15_min": list(os.getloadavg()),
        "results": {e.name: run_entry(e, n_steps, vector_steps, repeats) for e in ENTRIES},
    }
    path = write_json_atomic(RESULTS_DIR / "bench_envs.json", record)
    print_rates(record["results"])
    print(f"wrote {path}")
    return record


if __name__ == "__main__":
    main()

"""Speed of ``sc_envs/OrbitRaise-v0``: steps/s with random actions, through ``gym.make``
(wrappers included) and through the raw ``env.unwrapped.step``, plus where a step's time goes;
and the natively batched env (``vector_entry_point``) against ``SyncVectorEnv`` of the single
env: env-steps/s at each batch size and the ratio at 256 copies (target >= 10x and >= 200,000
env-steps/s, issue 14). Both run the RK4 step of ``sc_envs.dynamics.leo_rtn``, compiled by
numba (a dependency; the record says whether it compiled and which version).

The machine is shared: the vector samples alternate with the sync ones (so both see the same
load), wall and CPU (process) time are both recorded, and the ratio of the medians is the
figure least sensitive to the load, which is recorded before and after.

Run: ``python benchmarks/bench_env_orbit_raise.py [--steps N] [--repeats R]
[--vector-sizes 256,4096] [--vector-repeats R]``; writes
``results/benchmarks/bench_env_orbit_raise.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.dynamics import jit, leo_rtn
from sc_envs.dynamics.integrators import rk4
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.envs.orbit_raise import core

ENV_ID = "sc_envs/OrbitRaise-v0"
TARGET_STEPS_PER_S = 5000.0
#: Issue 14's targets for the batched env at 256 copies.
VECTOR_TARGET_RATIO, VECTOR_TARGET_ENV_STEPS_PER_S, VECTOR_REFERENCE_SIZE = 10.0, 200_000.0, 256


def _stepping(env, step, actions: np.ndarray):
    """Return fn() that runs len(actions) steps with ``step``, resetting at episode ends."""
    def run() -> None:
        for action in actions:
            *_, terminated, truncated, _ = step(action)
            if terminated or truncated:
                env.reset()
    return run


def _timed_batch(env, actions: np.ndarray) -> tuple[float, float]:
    """(wall, CPU) seconds of ``env.step`` over the batched ``actions`` (autoreset inside)."""
    wall, cpu = time.perf_counter(), time.process_time()
    for batch in actions:
        env.step(batch)
    return time.perf_counter() - wall, time.process_time() - cpu


def _rates(seconds: list[float], env_steps: int) -> dict:
    return {"median_env_steps_per_s": env_steps / statistics.median(seconds),
            "best_env_steps_per_s": env_steps / min(seconds),
            "median_s_per_sample": statistics.median(seconds), "samples": len(seconds)}


def vector_benchmark(sizes: list[int], repeats: int) -> dict:
    """env-steps/s of the batched env at each size and of SyncVectorEnv at 256 copies,
    alternating samples; wall and CPU time."""
    rng = np.random.default_rng(1)
    record: dict = {"sizes": {}}
    for n in sorted(set(sizes) | {VECTOR_REFERENCE_SIZE}):
        modes = ["vector_entry_point"] + (["sync"] if n == VECTOR_REFERENCE_SIZE else [])
        envs = {mode: gym.make_vec(ENV_ID, n, vectorization_mode=mode) for mode in modes}
        # ~1 s per vector sample at the reference size; the sync env is ~10x slower per step.
        steps = {"vector_entry_point": max(5, 200_000 // n), "sync": max(2, 20_000 // n)}
        actions = {mode: rng.uniform(-1.0, 1.0, (steps[mode], n, 3)).astype(np.float32)
                   for mode in modes}
        times = {mode: {"wall": [], "cpu": []} for mode in modes}
        for mode, env in envs.items():
            env.reset(seed=0)
            _timed_batch(env, actions[mode][:2])  # warm-up
        for _ in range(repeats):
            for mode, env in envs.items():
                wall, cpu = _timed_batch(env, actions[mode])
                times[mode]["wall"].append(wall)
                times[mode]["cpu"].append(cpu)
        entry = {}
        for mode in modes:
            env_steps = steps[mode] * n
            entry[mode] = {"batch_steps_per_sample": steps[mode],
                           "wall": _rates(times[mode]["wall"], env_steps),
                           "cpu": _rates(times[mode]["cpu"], env_steps)}
            envs[mode].close()
        if "sync" in entry:
            entry["ratio_vector_over_sync"] = {
                clock: entry["vector_entry_point"][clock]["median_env_steps_per_s"]
                / entry["sync"][clock]["median_env_steps_per_s"] for clock in ("wall", "cpu")}
        record["sizes"][str(n)] = entry
        rate = entry["vector_entry_point"]["wall"]["median_env_steps_per_s"]
        ratio = entry.get("ratio_vector_over_sync", {}).get("wall")
        print(f"  vector env, {n} copies: {rate:,.0f} env-steps/s (wall, median)"
              + (f"; {ratio:.1f}x SyncVectorEnv" if ratio else ""), flush=True)
    reference = record["sizes"][str(VECTOR_REFERENCE_SIZE)]
    ratio = reference["ratio_vector_over_sync"]["wall"]
    rate = reference["vector_entry_point"]["wall"]["median_env_steps_per_s"]
    record["targets"] = {"ratio_at_256": VECTOR_TARGET_RATIO,
                         "env_steps_per_s_at_256": VECTOR_TARGET_ENV_STEPS_PER_S}
    record["meets_target"] = {"ratio_at_256": ratio >= VECTOR_TARGET_RATIO,
                              "env_steps_per_s_at_256": rate >= VECTOR_TARGET_ENV_STEPS_PER_S}
    return record


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per timed sample")
    parser.add_argument("--repeats", type=int, default=7, help="timed samples (median kept)")
    parser.add_argument("--vector-sizes", default="256,1024,4096",
                        help="comma-separated batch sizes of the vector env (256 always runs)")
    parser.add_argument("--vector-repeats", type=int, default=5,
                        help="timed samples per vector size (median kept)")
    args = parser.parse_args(argv)
    try:
        sizes = [int(v) for v in args.vector_sizes.split(",") if v.strip()]
    except ValueError:
        parser.error(f"--vector-sizes must be comma-separated integers, got "
                     f"{args.vector_sizes!r}")
    if any(n < 1 for n in sizes) or args.steps < 1 or args.repeats < 1 \
            or args.vector_repeats < 1:
        parser.error("--steps, --repeats, --vector-repeats and the sizes must be >= 1")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(args.steps, 3)).astype(np.float32)

    load_before = os.getloadavg()
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    wrapped = time_call(_stepping(env, env.step, actions), args.repeats)
    raw_env = gym.make(ENV_ID).unwrapped
    raw_env.reset(seed=0)
    raw = time_call(_stepping(raw_env, raw_env.step, actions), args.repeats)

    # Where the time goes, per control step [s].
    params = raw_env.params
    state = raw_env._state  # benchmark only: the core functions need a state
    thrust = (0.03, 0.09, 0.03)
    inner = 200
    breakdown = {
        "transition_s": time_call(lambda: core.transition(state, thrust, params), args.repeats,
                                  inner)["median_s"],
        "orbit_summary_s": time_call(lambda: core.orbit_summary(state.x), args.repeats,
                                     inner)["median_s"],
        "orbit_summary_plus_observation_s": time_call(
            lambda: core.observation(state, core.orbit_summary(state.x), params), args.repeats,
            inner)["median_s"],
    }
    make_accel, _ = leo_rtn.rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
    accel, x = make_accel(*thrust), tuple(state.x)
    breakdown["scalar_rhs_s"] = time_call(lambda: accel(*x), args.repeats, inner)["median_s"]
    x_arr, u_arr = np.array(x), np.array(thrust)
    breakdown["numpy_leo_rhs_single_state_s"] = time_call(
        lambda: leo_rhs(x_arr, u_arr, params.vehicle), args.repeats, inner)["median_s"]
    numpy_step = rk4(lambda xx, uu: core.leo_rhs_rtn(xx, uu, params.vehicle),
                     params.control_step_s, params.substeps)
    breakdown["numpy_rk4_control_step_s"] = time_call(lambda: numpy_step(x_arr, u_arr),
                                                      args.repeats, 5)["median_s"]
    breakdown["rhs_evaluations_per_step"] = 4 * params.substeps

    print("vector env against SyncVectorEnv (alternating samples):", flush=True)
    vector = vector_benchmark(sizes, args.vector_repeats)
    wrapped_rate = args.steps / wrapped["median_s"]
    raw_rate = args.steps / raw["median_s"]
    record = {
        "what": f"{ENV_ID} steps/s, uniform random actions, default task "
                f"({params.substeps} RK4 sub-steps per {params.control_step_s:g} s step)",
        "steps_per_sample": args.steps,
        "gym_make_steps_per_s": wrapped_rate,
        "gym_make_timing": wrapped,
        "unwrapped_steps_per_s": raw_rate,
        "unwrapped_timing": raw,
        "best_sample_steps_per_s": {"gym_make": args.steps / wrapped["min_s"],
                                    "unwrapped": args.steps / raw["min_s"]},
        "target_steps_per_s": TARGET_STEPS_PER_S,
        "meets_target": {"gym_make": wrapped_rate >= TARGET_STEPS_PER_S,
                         "unwrapped": raw_rate >= TARGET_STEPS_PER_S},
        "per_step_breakdown": breakdown,
        "numba": {"compiled": jit.ENABLED, "version": jit.NUMBA_VERSION},
        "vector_env": vector,
        "load_average_1_5_15_min": {"before": load_before, "after": os.getloadavg()},
        "machine": machine_info(),
    }
    path = write_json_atomic(RESULTS_DIR / "bench_env_orbit_raise.json", record)
    best = record["best_sample_steps_per_s"]
    print(f"median: gym.make {wrapped_rate:,.0f} steps/s, unwrapped {raw_rate:,.0f} steps/s; "
          f"best sample: {best['gym_make']:,.0f} and {best['unwrapped']:,.0f} "
          f"(target {TARGET_STEPS_PER_S:,.0f})")
    for key, value in breakdown.items():
        print(f"  {key}: {value * 1e6:,.1f} us" if key.endswith("_s") else f"  {key}: {value}")
    print(f"wrote {path}")
    return record


if __name__ == "__main__":
    main()

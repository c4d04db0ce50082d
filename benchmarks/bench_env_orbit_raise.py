"""Speed of ``sc_envs/OrbitRaise-v0``: steps/s with random actions, through ``gym.make``
(wrappers included) and through the raw ``env.unwrapped.step``, plus where a step's time goes.

Run: ``python benchmarks/bench_env_orbit_raise.py [--steps N] [--repeats R]``; writes
``results/benchmarks/bench_env_orbit_raise.json``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

import sc_envs  # noqa: F401  (registers the ids)
from sc_envs.dynamics.integrators import rk4
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.envs.orbit_raise import core

ENV_ID = "sc_envs/OrbitRaise-v0"
TARGET_STEPS_PER_S = 5000.0


def _stepping(env, step, actions: np.ndarray):
    """Return fn() that runs len(actions) steps with ``step``, resetting at episode ends."""
    def run() -> None:
        for action in actions:
            *_, terminated, truncated, _ = step(action)
            if terminated or truncated:
                env.reset()
    return run


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per timed sample")
    parser.add_argument("--repeats", type=int, default=7, help="timed samples (median kept)")
    args = parser.parse_args(argv)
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
    make_accel, _ = core.rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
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

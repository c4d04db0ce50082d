"""How OrbitRaise-v0 misses its goal window and what OrbitRaise-v1's sub-step monitor changes:
the same agent flown on both versions, seed by seed, with the crossing of the window.

    python results/bench/orbit-raise-v1/crossing.py --episodes 30 --out crossing.json
    python results/bench/orbit-raise-v1/crossing.py --model DIR/model.zip --episodes 5 \\
        --out crossing-ppo.json

The agent is full thrust along the velocity for ever (no trim: what an agent that never
throttles down does), or a saved SB3 model trained on v0 (``--model``; on v1 it sees the
first 11 observation components, v0's). Per seed and version: success, termination, final
time [h], the step ends with |a - a_des| <= 1 km and their e, and, over the steps with
|a - a_des| < 5 km, the largest and smallest change of the osculating a in one 300 s step
[km]; with the secular change of a in one full-thrust step at the target (Gauss, the v1
observation's unit). Seeds 0..N-1 (those of the reference run's OrbitRaise-v0 episodes).
"""

from __future__ import annotations

import argparse
import math
import warnings

import gymnasium as gym
import numpy as np

import sc_envs  # noqa: F401  (registers the ids)
from baselines.common.jsonio import write_json
from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.envs.orbit_raise.core_v1 import full_thrust_step_delta_a_m


def along_velocity(obs: np.ndarray) -> np.ndarray:
    """The unit thrust along v in RTN, from OrbitRaise's observation (components 3-5)."""
    radius = R_EARTH_M + 200e3 + 0.5 * (float(obs[3]) + 1.0) * 500e3
    v_r = float(obs[4]) * 100.0
    v_t = math.sqrt(MU_EARTH_M3_S2 / radius) + float(obs[5]) * 100.0
    norm = math.hypot(v_r, v_t)
    return np.array([v_r / norm, v_t / norm, 0.0], dtype=np.float32)


def fly(env_id: str, seed: int, act) -> dict:
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    a_before, changes, in_window = info["a_error_km"], [], []
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs[:11]))
        a = info["a_error_km"]
        if abs(a) < 5.0:
            changes.append(a - a_before)
        if abs(a) <= 1.0:
            in_window.append({"a_error_km": a, "eccentricity": info["eccentricity"]})
        a_before = a
        if terminated or truncated:
            env.close()
            return {"success": bool(info["is_success"]), "termination": info["termination"],
                    "final_time_h": info["final_time_h"], "a_error_km": a,
                    "eccentricity": info["eccentricity"],
                    "substeps_flown": info.get("substeps_flown"),
                    "step_ends_in_window": in_window[:8],
                    "step_change_of_a_km": [min(changes, default=0.0),
                                            max(changes, default=0.0)]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--model", help="a saved SB3 model trained on OrbitRaise-v0")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)  # v0 beside v1
    if args.model:
        from baselines.policies.sb3 import SB3Policy

        model = SB3Policy(args.model)

        def act(obs):
            return model.predict(obs, deterministic=True)[0]
    else:
        act = along_velocity
    env = gym.make("sc_envs/OrbitRaise-v1")
    params = env.unwrapped.params
    env.close()
    step_km = full_thrust_step_delta_a_m(params.target_semi_major_axis_m,
                                         params.vehicle.wet_mass_kg - 0.6, params) / 1e3
    rows = []
    for seed in range(args.episodes):
        row = {"seed": seed, **{version: fly(f"sc_envs/OrbitRaise-{version}", seed, act)
                                for version in ("v0", "v1")}}
        rows.append(row)
        print(seed, row["v0"]["success"], row["v1"]["success"], flush=True)
    write_json(args.out, {
        "agent": args.model or "full thrust along the velocity",
        "full_thrust_step_delta_a_km_at_target": step_km,
        "successes": {v: sum(r[v]["success"] for r in rows) for v in ("v0", "v1")},
        "episodes": rows})


if __name__ == "__main__":
    main()

"""The SCP policy of OrbitRaise-v0 on a lowering task (baselines.policies.scp_orbit).

The env accepts a target below the start (its band is unchanged, 200-700 km); the planner
then thrusts against the velocity and the tracked plan must reach the goal window as it
does for a raise: within 5 % of the plan's own t_f (the raise counterpart, 500 -> 550 km,
is in tests/baselines/policies/test_policies.py).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sc_envs  # noqa: F401  (registers the env ids)
from baselines.policies import make_policy

ORBIT = "sc_envs/OrbitRaise-v0"


@pytest.mark.slow
def test_scp_tracked_lowering_succeeds_within_five_percent_of_its_plan():
    env = gym.make(ORBIT, initial_altitude_km=550.0, target_altitude_km=500.0)
    obs, _ = env.reset(seed=0)
    problem = env.unwrapped.reference_problem()
    assert (problem.altitude_min_m, problem.altitude_max_m) == (200e3, 700e3)
    policy = make_policy("scp-lqr", ORBIT)
    policy.reset(env, seed=0)
    info = policy.episode_info
    assert info["planning_status"] == "converged" and info["plan_direction"] == "lowering"
    # The plan thrusts against the velocity (RTN: negative tangential component).
    thrust_rtn = policy._plan["thrust_rtn"]
    assert np.mean(thrust_rtn[:, 1]) < -0.9
    first = policy.predict(obs)[0]
    assert first[1] < 0.0 and np.linalg.norm(first) <= 1.0 + 1e-6
    obs, _, terminated, truncated, step_info = env.step(first)
    while not (terminated or truncated):
        obs, _, terminated, truncated, step_info = env.step(policy.predict(obs)[0])
    plan_h = info["plan_final_time_s"] / 3600.0
    assert terminated and step_info["is_success"], step_info.get("termination")
    assert math.isfinite(plan_h)
    assert abs(step_info["final_time_h"] - plan_h) <= 0.05 * plan_h
    # The episode ended on the target orbit (within the env's 1 km window), 50 km down.
    assert abs(step_info["a_error_km"]) <= 1.0
    assert step_info["altitude_km"] < 530.0

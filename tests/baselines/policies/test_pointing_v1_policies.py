"""The reference policies of ``MultiTargetPointing-v0`` on ``MultiTargetPointing-v1``: the same
names apply, and the eigenaxis PD heuristic, which reads the entries v1 keeps in v0's places
(q_e,v to the upcoming target, rates, wheel momenta), flies v1 exactly as it flies v0 until
v1's episode ends at the last target window."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import sc_envs  # noqa: F401  (registers the ids)
from baselines.policies import available_policies, make_policy

V0, V1 = "sc_envs/MultiTargetPointing-v0", "sc_envs/MultiTargetPointing-v1"


def test_v1_has_v0s_reference_policies():
    assert available_policies(V1) == available_policies(V0)


def test_eigenaxis_pd_flies_v1_as_it_flies_v0():
    envs = {v: gym.make(v, inertia_mismatch="thesis") for v in (V0, V1)}
    policies = {v: make_policy("eigenaxis-pd", v) for v in envs}
    obs = {}
    for v, env in envs.items():
        obs[v], _ = env.reset(seed=0)
        policies[v].reset(env, seed=0)
    while obs[V1][17] == 0.0:  # until the last target (v0 then shows it again, v1 none)
        actions = {v: policies[v].predict(obs[v])[0] for v in envs}
        np.testing.assert_array_equal(actions[V0], actions[V1])
        steps = {v: envs[v].step(actions[v]) for v in envs}
        obs = {v: s[0] for v, s in steps.items()}
    info0, info1 = steps[V0][4], steps[V1][4]
    assert info1["time_s"] == 578.0 and info1["targets_passed"] == 198
    for key in ("targets_hit", "q_e_avg", "q_e_max", "energy_J"):
        assert info1[key] == info0[key]
    *_, terminated, truncated, _ = envs[V1].step(policies[V1].predict(obs[V1])[0])
    assert (terminated, truncated) == (True, False)

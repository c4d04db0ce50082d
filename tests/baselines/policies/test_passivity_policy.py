"""The Ch. 6 passivity policies (baselines/policies/passivity.py) on the PettingZoo env: the
per-agent and team controllers agree with each other and with the core simulation, take the
gains of the env's constellation size, and refuse to act before ``reset``."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    gains_for_constellation,
)
from baselines.control.passivity.sim import simulate_areostationary
from baselines.policies.passivity import PassivityController, PassivityTeam
from baselines.policy import Policy
from sc_envs import areostationary_phasing_v0


def test_policies_on_the_env_match_each_other_and_the_core_simulation():
    env = areostationary_phasing_v0.parallel_env(episode_sols=1.0)
    observations, _ = env.reset(seed=5)
    controllers = {a: PassivityController() for a in env.agents}
    team = PassivityTeam()
    for policy in [*controllers.values(), team]:
        assert isinstance(policy, Policy)
        policy.reset(env)
    while env.agents:
        actions = {a: controllers[a].predict(observations[a])[0] for a in env.agents}
        team_actions, _ = team.predict(observations)
        for a in actions:
            assert actions[a].dtype == np.float32 and np.all(np.abs(actions[a]) <= 1)
            np.testing.assert_array_equal(actions[a], team_actions[a])
        observations, *_ = env.step(actions)
    final_env = env.unwrapped._states
    core = simulate_areostationary(10, 1.0, 5, feedback="sampled", history_stride=1)
    final_core = core["history"]["states"][-1]
    np.testing.assert_allclose(final_env[:, 0], final_core[:, 0], atol=5e-5)  # 7e-6 m measured
    np.testing.assert_allclose(final_env[:, 3], final_core[:, 3], atol=1e-9)
    assert team.peak_command_N.max() == pytest.approx(core["max_thrust_N"], rel=1e-6)


def test_policies_take_the_gains_of_the_env_size():
    env = areostationary_phasing_v0.parallel_env(n_satellites=4, episode_sols=0.01)
    env.reset(seed=0)
    controller = PassivityController()
    controller.reset(env)
    assert controller.gains == gains_for_constellation(4, SAMPLED_DATA_GAINS)
    fixed = PassivityController(gains=THESIS_GAINS)
    fixed.reset(env)
    assert fixed.gains is THESIS_GAINS


def test_controller_contract_errors():
    with pytest.raises(RuntimeError, match="before reset"):
        PassivityController().predict(np.zeros(8, dtype=np.float32))
    with pytest.raises(TypeError, match="reference_problem"):
        PassivityController().reset(object())

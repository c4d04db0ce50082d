"""``baselines.policies.residual``: the spec's validation and record, the composition's bound
and clip, and ``ResidualPolicy`` resetting and feeding its reference as on its own."""

from __future__ import annotations

import re

import numpy as np
import pytest

import sc_envs
from baselines.policies import make_policy
from baselines.policies.residual import (
    DEFAULT_RESIDUAL_SCALE,
    ResidualPolicy,
    ResidualSpec,
    residual_action,
)

SLEW = "sc_envs/Slew-v0"


@pytest.mark.parametrize(("base", "scale", "message"), [
    ("", 0.25, "base_policy must be a policy name"),
    (3, 0.25, "base_policy must be a policy name"),
    ("sb3:model.zip", 0.25, "not a trained model"),
    ("zero", 0.0, "scale must be a number in (0, 1], got 0.0"),
    ("zero", 1.01, "scale must be a number in (0, 1]"),
    ("zero", float("nan"), "scale must be a number in (0, 1]"),
    ("zero", True, "scale must be a number in (0, 1]"),
])
def test_a_bad_spec_is_refused_naming_the_field(base, scale, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ResidualSpec(base, scale)


def test_the_record_round_trips_and_a_bad_one_is_refused():
    spec = ResidualSpec("scp-lqr", 0.5)
    assert ResidualSpec.from_record(spec.as_record()) == spec
    assert ResidualSpec("zero").scale == DEFAULT_RESIDUAL_SCALE
    for record in (None, {"base_policy": "zero"}, {"base_policy": "zero", "scale": 0.1, "x": 1},
                   ["zero", 0.1]):
        with pytest.raises(ValueError, match="expected a record with base_policy and scale"):
            ResidualSpec.from_record(record)


def test_the_correction_moves_the_reference_by_at_most_the_scale_and_stays_in_bounds():
    rng = np.random.default_rng(1)
    low, high = np.full(4, -1.0, np.float32), np.full(4, 1.0, np.float32)
    for scale in (0.05, 0.25, 1.0):
        reference = rng.uniform(-1, 1, (200, 4)).astype(np.float32)
        correction = rng.normal(0.0, 5.0, (200, 4)).astype(np.float32)
        action = residual_action(reference, correction, scale, low, high)
        assert action.dtype == np.float32
        assert np.all((action >= -1) & (action <= 1))
        assert np.all(np.abs(action.astype(np.float64) - reference) <= scale * (1 + 1e-6))
        saturated = np.abs(correction) >= 1  # full correction, clipped to the box
        expected = np.clip(reference + scale * np.sign(correction), -1, 1)
        np.testing.assert_allclose(action[saturated], expected[saturated], atol=1e-6)
    # A box other than [-1, 1]: the scale is in half-ranges of it.
    action = residual_action([0.0], [1.0], 0.5, np.array([-2.0], np.float32),
                             np.array([2.0], np.float32))
    assert action.tolist() == [1.0]
    # A zero correction leaves the reference's own action unchanged, bit for bit.
    reference = np.array([0.3, -1.0, 1.0, 1e-8], np.float32)
    assert residual_action(reference, np.zeros(4), 0.25, low, high).tobytes() \
        == reference.tobytes()


class _Constant:
    """A stand-in for a trained model: a constant correction, the calls recorded."""

    def __init__(self, value) -> None:
        self.value, self.resets, self.seen = np.asarray(value, np.float32), [], []

    def reset(self, env, seed=None) -> None:
        self.resets.append(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.seen.append(np.array(observation))
        return self.value, state


def test_the_reference_is_reset_every_episode_and_acts_from_the_raw_observation():
    correction = _Constant([1.0, -1.0, 0.0, 0.5])
    agent = ResidualPolicy(make_policy("eigenaxis-pd", SLEW), correction,
                           ResidualSpec("eigenaxis-pd", 0.2))
    reference = make_policy("eigenaxis-pd", SLEW)
    with pytest.raises(RuntimeError, match="before reset"):
        agent.predict(np.zeros(11, np.float32))
    for seed in (3, 5):  # two tasks: the reference follows each
        env, twin = sc_envs.make(SLEW), sc_envs.make(SLEW)
        observation, _ = env.reset(seed=seed)
        twin.reset(seed=seed)
        agent.reset(env, seed=seed)
        reference.reset(twin, seed=seed)
        for _ in range(5):
            action, _ = agent.predict(observation)
            wanted, _ = reference.predict(observation)
            np.testing.assert_allclose(action, np.clip(wanted + 0.2 * correction.value, -1, 1),
                                       atol=1e-6)
            assert correction.seen[-1].tobytes() == observation.tobytes()
            observation, *_ = env.step(action)
        env.close()
        twin.close()
    assert correction.resets == [3, 5]
    assert agent.episode_info == {"residual_on": "eigenaxis-pd", "residual_scale": 0.2}
    assert agent.accept_unconverged is False

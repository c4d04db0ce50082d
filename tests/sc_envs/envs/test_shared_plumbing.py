"""The plumbing the envs share: one option-message format (``_options``), the vector-env
base (``_vector``) on a toy env of its own, and the renderers (``_render``), which leave the
process's matplotlib backend alone."""

from __future__ import annotations

import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from sc_envs.envs._options import InvalidParameter, fail, finite_action_values
from sc_envs.envs._vector import VectorEnvBase, clip_unit_batch


@pytest.mark.parametrize("env_id, option, value", [
    ("sc_envs/Slew-v0", "control_step_s", -1.0),
    ("sc_envs/MultiTargetPointing-v0", "gamma", 0.0),
    ("sc_envs/OrbitRaise-v0", "eccentricity_tol", 0.0),
    ("sc_envs/OrbitRaise-v0", "render_mode", "ansi"),
])
def test_every_gymnasium_env_words_a_bad_option_alike(env_id, option, value):
    import sc_envs

    name = env_id.removeprefix("sc_envs/")
    entry = sc_envs.env_entry(env_id)
    env_class = sc_envs.registry.load_entry_point(entry.entry_point)
    with pytest.raises(ValueError) as info:
        env_class(**{option: value})
    message = str(info.value)
    assert message.startswith(f"{name}: option '{option}' must ")
    assert message.endswith(f", got {value!r}")


def test_fail_and_invalid_parameter_formats():
    with pytest.raises(ValueError, match=r"^Toy: option 'x' must be positive, got -1$"):
        fail("Toy", "x", "be positive", -1)
    err = InvalidParameter("ToyParams", "x", "be positive", -1)
    assert str(err) == "ToyParams.x must be positive, got -1"
    assert (err.field, err.requirement, err.value) == ("x", "be positive", -1)
    assert isinstance(err, ValueError)


@pytest.mark.parametrize("options", [{"radius_desired_m": 1e120}, {"radius_desired_m": 1e-120},
                                     {"mu_m3_s2": 1e-320}])
def test_a_parameter_dataclass_names_the_field_of_an_unusable_orbit_rate(options):
    """Radii and μ whose ω_d = sqrt(μ / r_d^3) overflows or vanishes are refused with the
    dataclass-field message (they raised OverflowError / ZeroDivisionError before)."""
    from sc_envs import areostationary_phasing_v0

    with pytest.raises(InvalidParameter, match=r"^AreostationaryParams\.radius_desired_m must"):
        areostationary_phasing_v0.parallel_env(**options)


def test_finite_action_values_names_the_bad_components():
    assert finite_action_values("Toy", "Toy.step", [1, 2.5], 2) == [1.0, 2.5]
    with pytest.raises(ValueError, match=r"Toy \(Toy.step\): .* indices \[1\] \(1 \(T\)\)"):
        finite_action_values("Toy", "Toy.step", [0.0, math.inf], 2, ("R", "T"))


# ---- the vector base on a toy env: x' = x + a, reward -|x|, ends at |x| >= 1 or 5 steps ----

class ToySingle(gym.Env):
    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(-0.5, 0.5))
        return np.array([self.x]), {"start": self.x}

    def step(self, action):
        self.x += 0.25 * float(np.clip(action[0], -1.0, 1.0))
        return np.array([self.x]), -abs(self.x), abs(self.x) >= 1.0, False, {"start": 0.0}


class ToyVector(VectorEnvBase):
    env_name = "Toy"
    reset_option_keys = ()
    info_keys = ("start",)
    step_info_dtypes = {"start": np.float64}  # noqa: RUF012
    make_params = staticmethod(lambda **options: dict(options))

    def __init__(self, num_envs, max_episode_steps=5):
        super().__init__(num_envs, max_episode_steps, None, {})
        self.x = np.zeros(self.num_envs)

    @staticmethod
    def _bytes_per_env(params):
        return 64

    @staticmethod
    def _single_spaces(params):
        return ToySingle.action_space, ToySingle.observation_space

    @staticmethod
    def _episode_options(options):
        return None

    def _start_episodes(self, indices, episode):
        start = np.zeros(self.num_envs)
        for i in indices:
            self.x[i] = start[i] = self._env_rngs[i].uniform(-0.5, 0.5)
        return {"start": start}

    def _advance(self, actions):
        actions, _ = clip_unit_batch(actions)
        self.x = self.x + 0.25 * actions[:, 0]
        return -np.abs(self.x), np.abs(self.x) >= 1.0, None, {"start": np.zeros(self.num_envs)}

    def _observations_and_infos(self, step_info):
        return self.x[:, None].copy(), {"start": step_info["start"].copy()}


def test_the_vector_base_is_the_sync_vector_env_of_its_single_env():
    """Seeds s + i, NEXT_STEP autoreset, truncation after max_episode_steps and the info
    masks of ``VectorEnvBase`` equal Gymnasium's own vectorisation of the single env."""
    n = 3
    toy = ToyVector(n)
    sync = gym.vector.SyncVectorEnv([lambda: gym.wrappers.TimeLimit(ToySingle(), 5)] * n)
    obs, info = toy.reset(seed=7)
    obs_ref, info_ref = sync.reset(seed=7)
    np.testing.assert_array_equal(obs, obs_ref)
    np.testing.assert_array_equal(info["start"], info_ref["start"])
    assert info["_start"].all()
    rng = np.random.default_rng(0)
    for _ in range(20):
        actions = rng.uniform(-3.0, 3.0, (n, 1))
        out, ref = toy.step(actions), sync.step(actions)
        for got, expected in zip(out[:4], ref[:4]):
            np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(out[4]["start"], ref[4]["start"])


def test_the_vector_base_refuses_bad_arguments_naming_them():
    with pytest.raises(ValueError, match="'num_envs'"):
        ToyVector(0)
    with pytest.raises(ValueError, match="'max_episode_steps'"):
        ToyVector(2, max_episode_steps=0)
    toy = ToyVector(2)
    with pytest.raises(RuntimeError, match="call reset"):
        toy.step(np.zeros((2, 1)))
    toy.reset(seed=0)
    with pytest.raises(ValueError, match=r"non-finite action components \(env, index\) "
                                         r"\[\(1, 0\)\]"):
        toy.step(np.array([[0.0], [np.nan]]))
    with pytest.raises(ValueError, match="'reset_mask'"):
        toy.reset(options={"reset_mask": [True]})


def test_rendering_leaves_the_matplotlib_backend_alone():
    """Every env draws an rgb_array frame on its own Agg canvas: the process's backend (here
    the interactive-capable default of a fresh interpreter, or whatever it was) is unchanged."""
    code = """
import matplotlib
before = matplotlib.get_backend()
import gymnasium as gym
import sc_envs
from sc_envs import areostationary_phasing_v0
for env_id in ("sc_envs/Slew-v0", "sc_envs/MultiTargetPointing-v0", "sc_envs/OrbitRaise-v0"):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype.name == "uint8", env_id
    env.close()
env = areostationary_phasing_v0.parallel_env(render_mode="rgb_array", n_satellites=3)
env.reset(seed=0)
assert env.render().shape[2] == 3
env.close()
import matplotlib.pyplot
assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())
print("ok", before)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env={"MPLBACKEND": "svg", **_environ()}, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("ok svg")


def _environ() -> dict:
    import os

    return {key: value for key, value in os.environ.items() if key != "MPLBACKEND"}

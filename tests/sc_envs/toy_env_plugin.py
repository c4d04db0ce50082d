"""A pytest plugin that adds a toy env the way every env is added: one ``register_env`` call.

Loaded only by ``test_registry`` (``pytest -p tests.sc_envs.toy_env_plugin`` in a subprocess),
so no other test sees ``sc_envs_test/DoubleIntegrator-v0``. Importing this module registers
nothing; pytest's ``pytest_configure`` hook does, before the contract test is collected.

>>> env = DoubleIntegratorEnv()
>>> obs, info = env.reset(seed=0)
>>> obs.shape, info["time_s"]
((2,), 0.0)
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sc_envs import EnvEntry, MainMetric, TrajectoryPlot, register_env

ENTRY = EnvEntry(
    id="sc_envs_test/DoubleIntegrator-v0",
    summary="1-D double integrator x'' = u, |u| <= 1, to rest at the origin",
    kind="gymnasium",
    entry_point=f"{__name__}:DoubleIntegratorEnv",
    max_episode_steps=50,
    main_metric=MainMetric("time_s", lower_is_better=True, successful_only=True),
    trajectory=TrajectoryPlot(y="position_m", x="time_s"),
)


class DoubleIntegratorEnv(gym.Env):
    """Position and velocity [m, m/s] from a random start in [-1, 1]^2; reward -0.1 (the
    step [s]); terminated within 0.05 of rest at the origin."""

    dt = 0.1

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(-10.0, 10.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = self.np_random.uniform(-1.0, 1.0, 2), 0.0
        return self.x.astype(np.float32), self._info()

    def step(self, action):
        u = np.asarray(action, dtype=np.float64)
        if u.shape != (1,) or not np.isfinite(u).all():
            problem = f"shape {u.shape}" if u.shape != (1,) else f"non-finite {u.tolist()}"
            raise ValueError(f"DoubleIntegrator-v0: action must be finite of shape (1,), "
                             f"got {problem}")
        u = float(np.clip(u[0], -1.0, 1.0))
        p, v = self.x
        self.x = np.clip([p + self.dt * v + 0.5 * self.dt**2 * u, v + self.dt * u], -10, 10)
        self.t += self.dt
        info = self._info()
        return self.x.astype(np.float32), -self.dt, info["is_success"], False, info

    def _info(self) -> dict:
        return {"time_s": self.t, "position_m": float(self.x[0]),
                "is_success": bool(np.abs(self.x).max() < 0.05)}


def pytest_configure(config) -> None:
    register_env(ENTRY)

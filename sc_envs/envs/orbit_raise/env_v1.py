"""``sc_envs/OrbitRaise-v1``: ``OrbitRaise-v0`` with a terminal-burn monitor and the a error in
units of one full-thrust step in the observation.

The v0 shell (``orbit_raise.env.OrbitRaiseEnv``) with the control step of
``orbit_raise.core_v1.monitored_transition``: the goal is tested at every RK4 sub-step end
and the episode ends at the first one where it holds, the thrust cut there. A step whose
sub-step ends all miss the goal is v0's bit for bit, so v1 differs from v0 only on the step
that reaches the goal and in the twelfth observation component. The docstring is v0's with
the v1 differences written in (``_v1_doc``), so the two cannot drift apart.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces

from sc_envs.envs.orbit_raise import core, core_v1
from sc_envs.envs.orbit_raise.env import OrbitRaiseEnv

__all__ = ["ENV_NAME_V1", "OBSERVATION_HIGH_V1", "OBSERVATION_LOW_V1", "OrbitRaiseV1Env"]

ENV_NAME_V1 = "OrbitRaise-v1"
_S_PER_H = 3600.0
#: v0's observation bounds and the step-unit a error's.
OBSERVATION_HIGH_V1 = np.append(core.OBSERVATION_HIGH,
                                np.float32(core_v1.STEP_A_ERROR_BOUND))
OBSERVATION_LOW_V1 = np.append(core.OBSERVATION_LOW,
                               np.float32(-core_v1.STEP_A_ERROR_BOUND))
_V0_DIFFERENCES = (
    ("(Sec. 4.2).\n", "(Sec. 4.2);\n    v1: the goal tested at every RK4 sub-step end, the thrust "
     "cut at the first where it holds.\n"),
    ("``Box(float32, (11,))``", "``Box(float32, (12,))``"),
    ("| 10 | t / t_limit | - | [0, 1] |\n",
     "| 10 | t / t_limit | - | [0, 1] |\n"
     "    | 11 | (a - a_des) / Δa_step, Δa_step = 2 sqrt(a³/μ) T_max dt / m: full-thrust steps "
     "to go (from (2.17)) | - | ±20 |\n"),
    ("(dt_h = 300 s = 1/12 h)", "(dt_h the time flown in the step: 300 s = 1/12 h, less on "
     "the step the goal cuts)"),
    ("tested at control-step ends; tolerances are arguments).",
     "tested at every RK4 sub-step end, 50 s by default; tolerances are arguments). The "
     "step stops at the first sub-step end where the goal holds, the thrust cut there: "
     "time, burn time and propellant count to that sub-step, so the window is not crossed "
     "between two step ends unseen (a full-thrust 300 s step moves the osculating a by up "
     "to ~2 km, as wide as the window)."),
    ("``propellant_exhausted``; on the last step",
     "``propellant_exhausted``, ``substeps_flown`` (RK4 sub-steps of the step) and "
     "``goal_cut`` (the goal stopped the step before its last sub-step); on the last step"),
    ("- v0: initial version.\n",
     "- v0: initial version.\n    - v1: terminal-burn monitor (goal at every sub-step end, thrust "
     "cut there); observation component 11, the a error in full-thrust steps.\n"),
    ('gym.make("sc_envs/OrbitRaise-v0")', 'gym.make("sc_envs/OrbitRaise-v1")'),
    ("((11,), 0.0833)", "((12,), 0.0833)"),
)


def _v1_doc(doc: str) -> str:
    """v0's docstring with the v1 differences; a v0 text that no longer holds a phrase
    replaced here fails at import, not silently."""
    for old, new in _V0_DIFFERENCES:
        if doc.count(old) != 1:
            raise RuntimeError(f"OrbitRaise-v1 docstring: {old!r} is not once in v0's")
        doc = doc.replace(old, new)
    return doc


class OrbitRaiseV1Env(OrbitRaiseEnv):
    __doc__ = _v1_doc(OrbitRaiseEnv.__doc__)

    metadata: ClassVar[dict] = OrbitRaiseEnv.metadata
    _env_name = ENV_NAME_V1

    def __init__(self, render_mode: str | None = None, **options) -> None:
        super().__init__(render_mode, **options)
        self.observation_space = spaces.Box(OBSERVATION_LOW_V1, OBSERVATION_HIGH_V1,
                                            dtype=np.float32)
        self._last_step: core_v1.MonitoredStep | None = None

    def _transition(self, state, thrust_rtn_N, params):
        state, result = core_v1.monitored_transition(state, thrust_rtn_N, params)
        self._last_step = result
        return state, result

    def _observation(self, obs: np.ndarray) -> np.ndarray:
        out = np.empty(obs.shape[0] + 1, dtype=np.float32)
        out[:-1] = obs
        out[-1] = core_v1.step_a_error(self._summary, self._state.x[6], self.params)
        return out

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = super().reset(seed=seed, options=options)
        return self._observation(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        result = self._last_step
        if result.goal_cut:  # the time cost of the sub-steps flown, not the whole step
            reward += (self.params.control_step_s - result.elapsed_s) / _S_PER_H
        info["substeps_flown"] = result.substeps_flown
        info["goal_cut"] = result.goal_cut
        return self._observation(obs), reward, terminated, truncated, info

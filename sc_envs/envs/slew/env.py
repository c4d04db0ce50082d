"""``sc_envs/Slew-v0``: rest-to-rest reaction-wheel slew of the Table 3.1 agile imager.

A thin Gymnasium shell: the options and their validation in ``slew.params``, the pure
transition, observation, reward and termination functions in ``slew.core``, the drawing in
``slew.render`` (on ``sc_envs.envs._render``); the batched env is ``slew.vector``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np

from sc_envs.dynamics.quaternion import axis_angle_to_quat, quat_multiply
from sc_envs.envs._options import (
    check_render_mode,
    clip_unit,
    finite_action_values,
    readonly_array,
    seed_or_none,
)
from sc_envs.envs._render import RenderMixin
from sc_envs.envs.slew import core
from sc_envs.envs.slew.params import ENV_NAME, make_params, parse_reset_options
from sc_envs.spacecraft import AgileImager

__all__ = ["SlewEnv", "SlewProblem", "observation_space_bounds"]


def observation_space_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation: q_e,v in [-1, 1]^3, q_e,s in [0, 1], scaled rates and
    wheel momenta in [-1, 1]; float32, shape (11,)."""
    low = -np.ones(core.N_OBS, dtype=np.float32)
    low[3] = 0.0
    return low, np.ones(core.N_OBS, dtype=np.float32)


@dataclass(frozen=True, eq=False)
class SlewProblem:
    """What a planner or tracker needs to solve the current episode (``reference_problem``).

    Attributes:
        vehicle: spacecraft parameters (J, A_r, J_r, ρ_max, τ_max).
        initial_state: x0 = [q (4), ω (3), ρ_r (4)] with q body-to-inertial (3.11), (11,)
            [-, rad/s, N m s].
        target_quaternion: q_d, final attitude (3.12), scalar-last (4,) [-].
        target_axis: unit Euler axis of the slew (3,) [-].
        target_angle_rad: Euler angle of the slew [rad].
        control_step_s: Δt, zero-order-hold step of the env [s]; action = τ_r / τ_max.
        n_substeps: RK4 sub-steps per control step.
        attitude_tol_rad: success tolerance on the attitude error angle [rad].
        rate_tol_rad_s: success tolerance on ||ω|| [rad/s].
        energy_weight_s_per_J: w_E of the objective t_f + w_E E [s/J].
        rate_obs_scale_rad_s: per-axis rate scale of the observation (3,) [rad/s].
    """

    vehicle: AgileImager
    initial_state: np.ndarray
    target_quaternion: np.ndarray
    target_axis: np.ndarray
    target_angle_rad: float
    control_step_s: float
    n_substeps: int
    attitude_tol_rad: float
    rate_tol_rad_s: float
    energy_weight_s_per_J: float
    rate_obs_scale_rad_s: np.ndarray


class SlewEnv(RenderMixin, gym.Env):
    r"""Rest-to-rest, minimum-time reorientation of an agile imager with four reaction wheels.

    ## Description
    The Minimum-Time Slew problem of the thesis (Sec. 3.2, (3.4)-(3.12)): the Table 3.1
    satellite (J = diag(8.5, 8.5, 6) kg m², four pyramid wheels, |ρ_r| <= 0.8 N m s,
    |τ_r| <= 0.06 N m, J_r = 0.01 kg m²) starts at rest at the identity attitude with idle
    wheels and must come to rest at a target attitude. The gyrostat dynamics (3.3) are
    integrated with the wheel torques held over each 0.5 s control step by RK4 with 2
    sub-steps. Over a 120 s episode the quaternion differs from ``solve_ivp`` (DOP853, rtol
    1e-12) by 6.7e-8 in ``tests/sc_envs/envs/test_env_slew.py`` (bang-coast-bang about x up to 0.23
    rad/s plus random torques; the test asserts <= 1e-6), 8.8e-8 for a bang-coast-bang at
    the 0.245 rad/s rate limit, 1e-9 to 1e-8 for slower slews; rates and wheel momenta
    agree to 1e-14.

    A wheel behaves as a real one at its momentum limit: per RK4 sub-step its momentum is
    clip(ρ + h τ, -ρ_max, ρ_max), so a wheel at +ρ_max cannot add momentum in that direction
    (it can still be braked). The thesis' reference results: its 60° example about an
    arbitrary axis takes 21.2 s; about x or y the minimum time is 14.44 s·θ^0.5 (θ in rad,
    Table 3.4), which a bang-bang action sequence reproduces here (tested).

    ## Action Space
    ``Box(-1, 1, (4,), float32)``: wheel torques τ_r = 0.06 N m × action (wheel order of
    the columns of A_r). Any real array-like of shape (4,) is accepted (``np.asarray``:
    lists, integer arrays); finite values outside [-1, 1] (up to 1.8e308) are clipped and
    counted in ``info``; NaN, inf, complex or non-numeric actions raise ``ValueError``
    naming the action.

    ## Observation Space
    ``Box(low, high, (11,), float32)``, a fresh array each call:

    | Index | Observation                                     | Unit | Range   |
    |-------|-------------------------------------------------|------|---------|
    | 0-2   | error quaternion vector part q_e,v = sin(θ/2) d | -    | [-1, 1] |
    | 3     | error quaternion scalar part q_e,s = cos(θ/2)   | -    | [0, 1]  |
    | 4-6   | body rate ω_i / ω_bound,i, ω_bound = (0.256, 0.256, 0.139) rad/s | - | [-1, 1] |
    | 7-10  | wheel momenta ρ_ri / ρ_max, ρ_max = 0.8 N m s   | -    | [-1, 1] |

    q_e = q_d^+ ⊗ q (2.65) is the rotation from the target to the body frame (its axis d has
    the same components in both), sign-fixed so q_e,s >= 0. ω_bound,i = ρ_max
    ||row_i(J^-1 A_r)||_1 is the largest rate the wheels can store at zero total momentum,
    which the rest start and the torque-free dynamics keep (the scaled rates are clipped
    into the box only against rounding). Elapsed time is not observed: the objective is
    time-invariant.

    ## Rewards
    r = -(Δt + w_E E_step) per step [s], with E_step the ADCS energy of the step
    (B.38)-(B.39), integrated exactly (no regeneration), and w_E = ``energy_weight_s_per_J``
    (default 0.01 s/J: a minimum-time 60° slew uses about 80 J, i.e. under 1 s). The return
    of an episode is therefore -(t_f + w_E E) in seconds: minus the time to reach the goal
    plus the priced energy, directly comparable with the t_f and E of a planner; an episode
    that does not reach the goal pays the whole 120 s. No terminal bonus is needed.

    ## Starting State
    q = q^I (identity), ω = 0, ρ_r = 0 (3.11). The target is a rotation by θ about d from
    the identity: d uniform on the sphere and θ uniform in [0, ``max_target_angle_deg``]
    from ``self.np_random``, unless fixed by the constructor (``target_axis``,
    ``target_angle_deg``) or per episode by ``reset(options={"axis": d, "angle_deg": θ})``.

    ## Episode End
    - Termination (success): attitude error <= ``attitude_tol_deg`` (0.1°) and ||ω|| <=
      ``rate_tol_rad_s`` (1e-3 rad/s); wheel momenta are free at the end.
    - Truncation: 240 steps (120 s) via the registration's ``max_episode_steps``.

    ``info`` on every step: ``attitude_error_deg``, ``rate_norm_rad_s``,
    ``wheel_momentum_margin_Nms`` (ρ_max - max |ρ_ri|), ``power_W`` (mean ADCS power over
    the step), ``action_clipped`` and ``action_clipped_total`` (clipped components, step and
    episode), ``wheel_saturation`` (bool (4,), wheel at ±ρ_max), ``target_angle_deg``, and
    the episode metrics so far ``final_time_s``, ``energy_J``, ``is_success`` (final on the
    last step). ``reset`` returns the same keys.

    ## Arguments
    - ``render_mode``: None, "rgb_array" or "human" (matplotlib: body vs target axes in
      3-D and the error history).
    - ``vehicle`` (``AgileImager``), ``control_step_s`` (0.5), ``n_substeps`` (2),
      ``attitude_tol_deg`` (0.1), ``rate_tol_rad_s`` (1e-3), ``energy_weight_s_per_J``
      (0.01), ``max_target_angle_deg`` (180), ``target_axis`` (None), ``target_angle_deg``
      (None); see ``SlewParams``. Invalid values raise ``ValueError`` naming the option,
      e.g. a sub-step ``control_step_s / n_substeps`` that turns the body by more than 1 rad
      at the fastest rate the wheels can hold (so ``control_step_s`` <= 3.9 s per
      sub-step for Table 3.1). Changing ``control_step_s`` does not change
      ``max_episode_steps`` (240): pass both.

    Planners and trackers get the model through ``env.unwrapped.reference_problem()``
    (``SlewProblem``) and the float64 state through ``env.unwrapped.physical_state()``.

    ## Version History
    - v0: initial version.

    ## Example
    >>> import gymnasium as gym
    >>> import sc_envs  # registers the environment ids
    >>> env = gym.make("sc_envs/Slew-v0")
    >>> obs, info = env.reset(seed=0, options={"axis": [0, 0, 1], "angle_deg": 60.0})
    >>> obs.shape, info["target_angle_deg"], round(info["attitude_error_deg"], 6)
    ((11,), 60.0, 60.0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> reward <= -0.5, terminated, truncated
    (True, False, False)
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 4}
    _env_name = ENV_NAME

    def __init__(self, render_mode: str | None = None, **options) -> None:
        self.render_mode = check_render_mode(ENV_NAME, render_mode,
                                             self.metadata["render_modes"])
        self.params = make_params(**options)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (core.N_WHEELS,), np.float32)
        low, high = observation_space_bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._state: list[float] | None = None
        self._renderer = None

    # ---- Gymnasium API ---------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed_or_none(ENV_NAME, seed))
        axis, angle_deg = parse_reset_options(options)
        axis, angle_deg = core.sample_target(self.np_random, self.params, axis, angle_deg)
        angle_rad = math.radians(angle_deg)
        self._target_axis = axis
        self._target_angle_rad = angle_rad
        self._target_angle_deg = angle_deg
        self._target_quaternion = axis_angle_to_quat(axis, angle_rad)
        self._state = core.initial_state(self._target_quaternion)
        self._elapsed_s = 0.0
        self._energy_J = 0.0
        self._clipped_total = 0
        info = self._info(0.0, 0)
        self._history = [(0.0, info["attitude_error_deg"])]
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(self, action):
        if self._state is None:
            raise RuntimeError(f"{ENV_NAME}: call reset() before step()")
        values = finite_action_values(ENV_NAME, "SlewEnv.step", action, core.N_WHEELS)
        c = self.params.coefficients
        torque, clipped = clip_unit(values, c.tau_max)
        self._state, energy = core.control_step(self._state, torque, c)
        self._elapsed_s += self.params.control_step_s
        self._energy_J += energy
        self._clipped_total += clipped
        reward = core.step_reward(energy, self.params.control_step_s,
                                  self.params.energy_weight_s_per_J)
        terminated = bool(core.is_at_goal(self._state, c))
        info = self._info(energy / self.params.control_step_s, clipped, terminated)
        if self.render_mode is not None:
            self._history.append((self._elapsed_s, info["attitude_error_deg"]))
            if self.render_mode == "human":
                self.render()
        return self._observation(), reward, terminated, False, info

    def _make_renderer(self):
        from sc_envs.envs.slew.render import SlewRenderer  # matplotlib, lazily

        return SlewRenderer(self.render_mode, self.metadata["render_fps"])

    def _draw(self, renderer):
        q = self.physical_state()[:4]
        return renderer.draw(q, self._target_quaternion, self._history,
                             self.params.attitude_tol_deg)

    # ---- model access for reference policies -----------------------------------------

    def reference_problem(self) -> SlewProblem:
        """The current episode as a ``SlewProblem`` (vehicle, x0, target, step, tolerances).

        The episode budget is not part of it: the unwrapped env cannot see the TimeLimit;
        read ``env.spec.max_episode_steps`` on the wrapped env (240 steps = 120 s).

        Raises:
            RuntimeError: before the first ``reset``.
        """
        if self._state is None:
            raise RuntimeError(f"{ENV_NAME}: call reset() before reference_problem()")
        p = self.params
        x0 = np.zeros(core.N_STATE)
        x0[3] = 1.0
        return SlewProblem(
            vehicle=p.vehicle,
            initial_state=readonly_array(x0, np.float64),
            target_quaternion=readonly_array(self._target_quaternion, np.float64),
            target_axis=readonly_array(self._target_axis, np.float64),
            target_angle_rad=float(self._target_angle_rad),
            control_step_s=float(p.control_step_s),
            n_substeps=p.n_substeps,
            attitude_tol_rad=math.radians(p.attitude_tol_deg),
            rate_tol_rad_s=float(p.rate_tol_rad_s),
            energy_weight_s_per_J=float(p.energy_weight_s_per_J),
            rate_obs_scale_rad_s=readonly_array(p.rate_bound_rad_s, np.float64),
        )

    def physical_state(self) -> np.ndarray:
        """Current state [q (body-to-inertial), ω, ρ_r], fresh float64 (11,) array
        [-, rad/s, N m s]; q = q_d ⊗ q_e."""
        if self._state is None:
            raise RuntimeError(f"{ENV_NAME}: call reset() before physical_state()")
        x = np.array(self._state, dtype=np.float64)
        x[:4] = quat_multiply(self._target_quaternion, x[:4])
        return x

    # ---- helpers ---------------------------------------------------------------------

    def _observation(self) -> np.ndarray:
        return np.array(core.observation_components(self._state, self.params.coefficients),
                        dtype=np.float32)

    def _info(self, power_W: float, clipped: int, success: bool = False) -> dict:
        state, rho_max = self._state, self.params.coefficients.rho_max
        rho_abs = [abs(r) for r in state[7:]]
        return {
            "attitude_error_deg": math.degrees(core.attitude_error_rad(state)),
            "rate_norm_rad_s": core.rate_norm_rad_s(state),
            "wheel_momentum_margin_Nms": rho_max - max(rho_abs),
            "power_W": power_W,
            "action_clipped": clipped,
            "action_clipped_total": self._clipped_total,
            "wheel_saturation": np.array([r >= rho_max for r in rho_abs]),
            "target_angle_deg": self._target_angle_deg,
            "final_time_s": self._elapsed_s,
            "energy_J": self._energy_J,
            "is_success": success,
        }

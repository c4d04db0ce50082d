"""``sc_envs/OrbitRaise-v0``: minimum-time low-thrust LEO orbit raise with J2 and drag.

A thin Gymnasium shell: the user-unit options and their validation in
``orbit_raise.options`` (into the SI ``OrbitRaiseParams`` of ``orbit_raise.params``), the
pure model and reward in ``orbit_raise.core``, the drawing in ``orbit_raise.render`` (on
``sc_envs.envs._render``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sc_envs.constants import MU_EARTH_M3_S2
from sc_envs.envs._options import (
    check_render_mode,
    finite_action_values,
    readonly_array,
    reset_options,
    seed_or_none,
    unknown_options,
)
from sc_envs.envs._render import RenderMixin
from sc_envs.envs.orbit_raise import core
from sc_envs.envs.orbit_raise import options as opts
from sc_envs.envs.orbit_raise.options import ENV_NAME
from sc_envs.envs.orbit_raise.params import potential_h
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["EMPTY_TANK_KG", "NORM_ROUNDING", "OrbitRaiseEnv", "OrbitRaiseProblem"]

_S_PER_H = 3600.0
#: Remaining propellant below which the tank counts as empty [kg] (rounding margin).
EMPTY_TANK_KG = 1e-9
#: Action norms up to this count as 1 in ``info`` (float32 rounding of unit vectors).
NORM_ROUNDING = 1.0 + 1e-6
_AXES = ("R", "T", "N")


@dataclass(frozen=True, eq=False)  # eq=False: an ndarray field has no scalar ==
class OrbitRaiseProblem:
    """What a trajectory planner needs for the current episode (SI units, ECI frame).

    The env's control is the thrust T_RTN [N] held constant in the RTN frame of the state
    over each control step; a planner whose input is the ECI thrust (C.118) converts with
    ``sc_envs.dynamics.orbit_geometry.to_rtn`` at each step start (or plans in RTN with
    :func:`sc_envs.envs.orbit_raise.core.leo_rhs_rtn`).

    Attributes:
        vehicle: spacecraft parameters (mass, propellant, T_max, Isp, C_D, S).
        initial_state: x0 = [r (m), v (m/s), m (kg)], shape (7,), read-only (C.117), (4.33).
        initial_mass_kg, dry_mass_kg: m0 and the mass floor m_min (4.30) [kg].
        initial_inclination_rad, target_inclination_rad: [rad].
        target_altitude_m, target_semi_major_axis_m: a_des - R_E and a_des (4.31) [m].
        altitude_min_m, altitude_max_m: band (4.28) [m] above R_EARTH_M.
        semi_major_axis_tol_m, eccentricity_tol, inclination_tol_rad: success tolerances.
        j2, drag: perturbations in the env's model (2.32), (2.33).
        control_step_s: control step [s]; time_limit_s: truncation time [s].
        time_lower_bound_s: Edelbaum/rocket-equation time t_lb [s].
        mu_m3_s2: gravitational parameter [m^3/s^2]; thrust_frame: "RTN".
    """

    vehicle: LowThrustSmallsat
    initial_state: np.ndarray
    initial_mass_kg: float
    dry_mass_kg: float
    initial_inclination_rad: float
    target_inclination_rad: float
    target_altitude_m: float
    target_semi_major_axis_m: float
    altitude_min_m: float
    altitude_max_m: float
    semi_major_axis_tol_m: float
    eccentricity_tol: float
    inclination_tol_rad: float
    j2: bool
    drag: bool
    control_step_s: float
    time_limit_s: float
    time_lower_bound_s: float
    mu_m3_s2: float = MU_EARTH_M3_S2
    thrust_frame: str = "RTN"


class OrbitRaiseEnv(RenderMixin, gym.Env):
    r"""Minimum-time orbit raise and circularisation with continuous low thrust (Sec. 4.2).

    ## Description
    A 100 kg smallsat with a 0.1 N, 3000 s electric thruster (20 kg propellant) starts on a
    250 km circular orbit at 28.5 deg and must reach a 550 km circular orbit as fast as
    possible, inside a 200-700 km altitude band (thesis Sec. 4.2, problem (4.24)-(4.33)).
    The dynamics are (C.119)-(C.121) in ECI: central gravity, J2 (2.32), drag (2.33) with a
    static Harris-Priester atmosphere, thrust (2.34) and mass flow (2.35); RK4 with
    ``substeps`` sub-steps per 300 s control step. With the default 6 sub-steps (50 s), a
    48.3 h full-thrust spiral from 250 km (J2 and drag on) ends 31 m in a, 8e-8 in e and
    5.2 km in position (along-track phase) from ``solve_ivp`` (DOP853, rtol 1e-10, the same
    RTN-held thrust); 10 sub-steps cut the a error ~10-fold at 5/3 the cost (tests).

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: thrust direction and throttle in the RTN frame
    [radial, tangential, normal] of the current state (2.12). The thrust is
    T_max * action / max(1, ||action||): norms above 1 are scaled to 1, direction kept. It
    is held constant in RTN (not ECI) over the control step. Any real array-like of shape
    (3,) is accepted (``np.asarray``: lists, integer arrays). Finite actions outside the
    box are accepted, scaled the same way (any magnitude up to 1.8e308: the action is
    divided by its largest component before its norm is taken) and counted in ``info``;
    NaN, inf, complex or non-numeric actions raise ``ValueError``. With the tank empty
    (m = m_dry) the thrust is zero.

    ## Observation Space
    ``Box(float32, (11,))`` with finite bounds (values are clipped to them); osculating
    elements (2.17)-(2.30) of the current state:

    | i | quantity | scale | bounds |
    |---|---|---|---|
    | 0 | a - a_des | / 500 km | ±5 |
    | 1, 2 | e . r^, e . t^ (eccentricity vector in RTN, (2.19)) | / 0.01 | ±10 |
    | 3 | altitude in the band, 2 (h - h_min)/(h_max - h_min) - 1 | - | ±2 |
    | 4 | radial speed v_R (2.9) | / 100 m/s | ±10 |
    | 5 | v_T - v_C(r) (2.10), (2.14) | / 100 m/s | ±10 |
    | 6 | i - i_des | / 10 deg | ±18 |
    | 7, 8 | cos u, sin u (argument of latitude (2.30)) | - | ±1 |
    | 9 | propellant left / propellant capacity | - | [0, 1] |
    | 10 | t / t_limit | - | [0, 1] |

    ## Rewards
    In hours. Per step r = -dt_h + gamma Phi(s') - Phi(s) (dt_h = 300 s = 1/12 h), where
    Phi = -(estimated time to go) [h]: the rocket-equation full-thrust time at the current
    mass for the Edelbaum delta-v from a to a_des (with the inclination change) plus
    0.6485 v_C(a_des) e to circularise (``orbit_raise.params.potential_h``). Potential-based
    shaping leaves the optimal policy unchanged (Ng, Harada & Russell 1999) when gamma is
    the learner's discount; the default gamma = 1 makes it telescope. At termination
    Phi(s') := 0 (absorbing state). On failure a terminal cost -(t_limit - t) [h] -
    ``failure_penalty_h`` is added. With gamma = 1 the undiscounted return is therefore

    - success at t_goal: G = -t_goal_h - Phi(s_0), so **t_goal_h = -(G + Phi(s_0))**, where
      Phi(s_0) is ``info["potential_h"]`` from ``reset`` (also ``info["final_time_h"]``);
    - truncation: G = -t_limit_h + Phi(s_T) - Phi(s_0);
    - failure: G = -t_limit_h - failure_penalty_h - Phi(s_0).

    The default penalty (-(lowest Phi over the band), ~105 h on the default task) ranks
    every failure below every truncation, and every truncation below every success.

    ## Starting State
    Circular orbit (osculating) at the initial altitude and inclination, full mass, t = 0.
    RAAN and argument of latitude are uniform in [0, 2 pi) from ``self.np_random`` unless
    fixed (``raan_deg``, ``arg_latitude_deg``).

    ## Episode End
    - Terminated, success: |a - a_des| <= 1 km, e <= 1e-3 and |i - i_des| <= 0.1 deg
      (osculating, (C.96)/(C.99), tested at control-step ends; tolerances are arguments).
      Under J2 the osculating a and e of a circular orbit oscillate by ~2 km and ~1e-3
      twice per revolution; as in the thesis' terminal constraints (4.31)-(4.32) the goal
      is met at an instant, and success comes when that oscillation is favourable.
    - Terminated, failure: altitude outside the band at any RK4 sub-step end (4.28), or the
      propellant exhausted at a step whose end does not meet the goal.
    - Truncated at t_limit = ceil(1.5 t_lb / 300 s) steps, with the Edelbaum bound
      t_lb = m0 g0 Isp (1 - exp(-dv/(g0 Isp))) / T_max, dv = sqrt(v0^2 + v1^2 - 2 v0 v1
      cos(pi/2 Δi)) (= |v_C(r0) - v_C(r1)| coplanar). Default: t_lb = 47.02 h, 847 steps
      (70.6 h); the env returns ``truncated=True`` itself at that step, and the registered
      ``max_episode_steps`` is 847. Tasks set through options may need a larger
      ``max_episode_steps`` in ``gym.make`` (``info["time_limit_steps"]`` from ``reset``).

    ``info`` per step: ``altitude_km``, ``a_error_km``, ``eccentricity``,
    ``inclination_error_deg``, ``thrust_N``, ``burn_time_s``, ``propellant_used_kg``,
    ``time_h``, ``action_out_of_bounds``, ``action_norm_scaled`` (and their episode counts
    ``n_actions_out_of_bounds``, ``n_actions_norm_scaled``), ``altitude_band_violation_km``,
    ``propellant_exhausted``; on the last step also ``final_time_h``, ``propellant_kg``,
    ``is_success`` and ``termination`` ("success", "altitude_band", "propellant",
    "time_limit").

    ## Arguments
    ``render_mode`` ("rgb_array", "human" or None); task (also ``reset`` options, for that
    episode): ``initial_altitude_km`` (250), ``target_altitude_km`` (550),
    ``initial_inclination_deg`` (28.5), ``target_inclination_deg`` (None: the initial one),
    ``raan_deg``, ``arg_latitude_deg`` (None: random); model: ``altitude_min_km`` (200),
    ``altitude_max_km`` (700), ``j2``, ``drag`` (True), ``control_step_s`` (300),
    ``substeps`` (6), ``vehicle`` (``LowThrustSmallsat()``); goal and reward:
    ``semi_major_axis_tol_km`` (1), ``eccentricity_tol`` (1e-3), ``inclination_tol_deg``
    (0.1), ``time_limit_factor`` (1.5), ``shaping_gamma`` (1), ``failure_penalty_h`` (None).
    Altitudes must lie strictly inside the band; invalid values raise ``ValueError`` naming
    the option (ranges and the model's validity limits: ``orbit_raise.options``,
    ``orbit_raise.params``), unknown options too. ``reference_problem()`` (on
    ``env.unwrapped``) returns the planner's view.

    ## Version History
    - v0: initial version.

    ## Example
    >>> import gymnasium as gym
    >>> import sc_envs  # registers the ids
    >>> env = gym.make("sc_envs/OrbitRaise-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> obs.shape, round(info["time_h"], 4)
    ((11,), 0.0833)
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
    _env_name = ENV_NAME
    #: The control step (v1 overrides it with the terminal-burn monitor).
    _transition = staticmethod(core.transition)

    def __init__(self, render_mode: str | None = None, *, initial_altitude_km: float = 250.0,
                 target_altitude_km: float = 550.0, initial_inclination_deg: float = 28.5,
                 target_inclination_deg: float | None = None, raan_deg: float | None = None,
                 arg_latitude_deg: float | None = None, altitude_min_km: float = 200.0,
                 altitude_max_km: float = 700.0, j2: bool = True, drag: bool = True,
                 control_step_s: float = 300.0, substeps: int = 6,
                 vehicle: LowThrustSmallsat | None = None, semi_major_axis_tol_km: float = 1.0,
                 eccentricity_tol: float = 1e-3, inclination_tol_deg: float = 0.1,
                 time_limit_factor: float = 1.5, shaping_gamma: float = 1.0,
                 failure_penalty_h: float | None = None, **unknown) -> None:
        self.render_mode = check_render_mode(self._env_name, render_mode,
                                             self.metadata["render_modes"])
        unknown_options(self._env_name, unknown, ["render_mode", *opts.OPTIONS])
        self._config = {
            "initial_altitude_km": initial_altitude_km, "target_altitude_km": target_altitude_km,
            "initial_inclination_deg": initial_inclination_deg,
            "target_inclination_deg": target_inclination_deg, "raan_deg": raan_deg,
            "arg_latitude_deg": arg_latitude_deg, "altitude_min_km": altitude_min_km,
            "altitude_max_km": altitude_max_km, "j2": j2, "drag": drag,
            "control_step_s": control_step_s, "substeps": substeps, "vehicle": vehicle,
            "semi_major_axis_tol_km": semi_major_axis_tol_km,
            "eccentricity_tol": eccentricity_tol, "inclination_tol_deg": inclination_tol_deg,
            "time_limit_factor": time_limit_factor, "shaping_gamma": shaping_gamma,
            "failure_penalty_h": failure_penalty_h,
        }
        self.params = opts.make_params(self._config, self._env_name)
        self._config["vehicle"] = self.params.vehicle  # one vehicle (and stepper) per env
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self.observation_space = spaces.Box(core.OBSERVATION_LOW, core.OBSERVATION_HIGH,
                                            dtype=np.float32)
        self._state: core.OrbitRaiseState | None = None
        self._renderer = None
        self._history: list[tuple[float, float, float, float, float]] = []

    # --- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed_or_none(self._env_name, seed))
        config = dict(self._config)
        config.update(reset_options(self._env_name, options, opts.RESET_OPTIONS))
        self.params = opts.make_params(config, self._env_name)
        # Draw both angles every reset so the generator advances the same way either way.
        raan, arg_latitude = self.np_random.uniform(0.0, 2.0 * math.pi, size=2)
        if config["raan_deg"] is not None:
            raan = math.radians(config["raan_deg"])
        if config["arg_latitude_deg"] is not None:
            arg_latitude = math.radians(config["arg_latitude_deg"])
        self._state = core.initial_state(self.params, float(raan), float(arg_latitude))
        self._summary = core.orbit_summary(self._state.x)
        self._potential = self._potential_of(self._state, self._summary)
        self._counts = {"n_actions_out_of_bounds": 0, "n_actions_norm_scaled": 0}
        self._history = []
        self._record()
        info = {
            "altitude_km": self._summary.altitude / 1e3,
            "a_error_km": (self._summary.a - self.params.target_semi_major_axis_m) / 1e3,
            "eccentricity": self._summary.e,
            "potential_h": self._potential,
            "time_lower_bound_h": self.params.time_lower_bound_s / _S_PER_H,
            "goal_time_lower_bound_h": self.params.goal_time_lower_bound_s / _S_PER_H,
            "time_limit_h": self.params.time_limit_s / _S_PER_H,
            "time_limit_steps": self.params.max_steps,
        }
        if self.render_mode == "human":
            self.render()
        return core.observation(self._state, self._summary, self.params), info

    def step(self, action):
        if self._state is None:
            raise RuntimeError(f"{self._env_name}: call reset() before step()")
        a_r, a_t, a_n = finite_action_values(self._env_name, "OrbitRaiseEnv.step", action, 3,
                                             _AXES)
        largest = max(abs(a_r), abs(a_t), abs(a_n))
        out_of_bounds = largest > 1.0
        if out_of_bounds:  # into the box first (direction exact), so no square can overflow
            a_r, a_t, a_n = a_r / largest, a_t / largest, a_n / largest
        norm = core.norm3(a_r, a_t, a_n)  # ||action|| / largest if out of bounds, in [1, √3]
        t_max = self.params.vehicle.thrust_max_N / max(norm, 1.0)
        # counted beyond float32 rounding of a unit vector (largest * norm = ||action||)
        scaled = (largest * norm if out_of_bounds else norm) > NORM_ROUNDING
        self._counts["n_actions_out_of_bounds"] += out_of_bounds
        self._counts["n_actions_norm_scaled"] += scaled

        params = self.params
        state, result = self._transition(self._state, (t_max * a_r, t_max * a_t, t_max * a_n),
                                         params)
        summary = core.orbit_summary(state.x)
        band_violation_m = max(params.altitude_min_m - result.altitude_min_m,
                               result.altitude_max_m - params.altitude_max_m, 0.0)
        propellant_left = state.x[6] - params.dry_mass_kg
        exhausted = propellant_left <= EMPTY_TANK_KG
        goal = (abs(summary.a - params.target_semi_major_axis_m) <= params.semi_major_axis_tol_m
                and summary.e <= params.eccentricity_tol
                and abs(summary.inclination - params.target_inclination_rad)
                <= params.inclination_tol_rad)
        success = goal and band_violation_m == 0.0
        failure = band_violation_m > 0.0 or (exhausted and not success)
        potential = self._potential_of(state, summary)
        reward = core.step_reward(self._potential, potential, success=success, failure=failure,
                                  time_after_s=state.time_s, params=params)
        n_steps = round(state.time_s / params.control_step_s)
        terminated = success or failure
        truncated = not terminated and n_steps >= params.max_steps
        self._state, self._summary, self._potential = state, summary, potential

        used = params.vehicle.wet_mass_kg - state.x[6]
        info = {
            "altitude_km": summary.altitude / 1e3,
            "a_error_km": (summary.a - params.target_semi_major_axis_m) / 1e3,
            "eccentricity": summary.e,
            "inclination_error_deg": math.degrees(summary.inclination
                                                  - params.target_inclination_rad),
            "thrust_N": params.vehicle.thrust_max_N * min(norm, 1.0)
            if result.burn_time_s > 0.0 else 0.0,
            "burn_time_s": result.burn_time_s,
            "propellant_used_kg": used,
            "time_h": state.time_s / _S_PER_H,
            "action_out_of_bounds": out_of_bounds,
            "action_norm_scaled": scaled,
            **self._counts,
            "altitude_band_violation_km": band_violation_m / 1e3,
            "propellant_exhausted": exhausted,
        }
        if terminated or truncated:
            info.update(final_time_h=state.time_s / _S_PER_H, propellant_kg=used,
                        is_success=success,
                        termination="success" if success else "altitude_band"
                        if band_violation_m > 0.0 else "propellant" if failure else "time_limit")
        self._record()
        if self.render_mode == "human":
            self.render()
        return core.observation(state, summary, params), reward, terminated, truncated, info

    def reference_problem(self) -> OrbitRaiseProblem:
        """The current episode's optimal control problem, for planners (call after reset).

        Returns:
            :class:`OrbitRaiseProblem` (frozen; SI units; ``initial_state`` read-only).
        """
        if self._state is None or not self._history:
            raise RuntimeError(f"{self._env_name}: call reset() before reference_problem()")
        p = self.params
        x0 = readonly_array(self._initial_x, np.float64)
        return OrbitRaiseProblem(
            vehicle=p.vehicle, initial_state=x0, initial_mass_kg=float(x0[6]),
            dry_mass_kg=p.dry_mass_kg, initial_inclination_rad=p.initial_inclination_rad,
            target_inclination_rad=p.target_inclination_rad,
            target_altitude_m=p.target_altitude_m,
            target_semi_major_axis_m=p.target_semi_major_axis_m,
            altitude_min_m=p.altitude_min_m, altitude_max_m=p.altitude_max_m,
            semi_major_axis_tol_m=p.semi_major_axis_tol_m, eccentricity_tol=p.eccentricity_tol,
            inclination_tol_rad=p.inclination_tol_rad, j2=p.j2, drag=p.drag,
            control_step_s=p.control_step_s, time_limit_s=p.time_limit_s,
            time_lower_bound_s=p.time_lower_bound_s)

    # --- internals --------------------------------------------------------------------------
    def _potential_of(self, state: core.OrbitRaiseState, summary: core.OrbitSummary) -> float:
        return potential_h(summary.a, summary.e, summary.inclination, state.x[6], self.params)

    def _record(self) -> None:
        if not self._history:
            self._initial_x = self._state.x
        if self.render_mode is not None or not self._history:
            x = self._state.x
            self._history.append((self._state.time_s / _S_PER_H, x[0], x[1], x[2],
                                  self._summary.altitude / 1e3))

    def _make_renderer(self):
        from sc_envs.envs.orbit_raise.render import OrbitRaiseRenderer  # matplotlib, lazily

        return OrbitRaiseRenderer(self.render_mode, self.metadata["render_fps"])

    def _draw(self, renderer):
        return renderer.draw(self._history, self.params)

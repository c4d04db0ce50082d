"""``sc_envs/MultiTargetPointing-v0``: minimum-effort multi-target pointing of the Table 3.1
agile imager over a 10-minute Earth-observation pass (thesis Sec. 3.3).

A thin Gymnasium shell: the options and their validation in ``multi_target_pointing.params``,
the tasks and the pure transition, observation and objective functions in
``multi_target_pointing.core``, the drawing in ``multi_target_pointing.render`` (on
``sc_envs.envs._render``); the batched env is ``multi_target_pointing.vector``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np

from sc_envs.dynamics.gyrostat import N_WHEELS
from sc_envs.envs._options import (
    check_render_mode,
    clip_unit,
    finite_action_values,
    readonly_array,
    seed_or_none,
)
from sc_envs.envs._render import RenderMixin
from sc_envs.envs.multi_target_pointing import core
from sc_envs.envs.multi_target_pointing.params import (
    CONTROL_STEP_S,
    ENV_NAME,
    make_params,
    parse_reset_options,
)
from sc_envs.scenarios.pointing_schedule import NodeTargets, PointingSchedule
from sc_envs.spacecraft import THESIS_MISMATCH_INERTIA_KG_M2, AgileImager

__all__ = ["MultiTargetPointingEnv", "PointingReferenceProblem", "observation_space_bounds"]


def observation_space_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation, float32 (18,): error-quaternion vector parts, scaled
    rates and wheel momenta in [-1, 1]; the five schedule entries in [0, 1]."""
    low = -np.ones(core.N_OBS, dtype=np.float32)
    low[13:] = 0.0
    return low, np.ones(core.N_OBS, dtype=np.float32)


@dataclass(frozen=True, eq=False)
class PointingReferenceProblem:
    """What a planner or tracker needs for the current episode (``reference_problem``).

    The vehicle is the *nominal* one: an inertia mismatch or a disturbance torque of the
    simulation is deliberately not revealed.

    Attributes:
        vehicle: nominal spacecraft (J, A_r, J_r, ρ_max, τ_max, m).
        initial_state: x(t_0) = [q (body-to-inertial), ω, ρ_r] of this episode (3.21), (11,).
        node_times_s: t_k = k Δt, k = 0..K-1 (K = 601) [s]; t_f = node_times_s[-1].
        node_targets: q̄, ω̄ and the node sets 𝕂_q, 𝕂_ω of (3.14) on the K nodes.
        schedule: the ``PointingSchedule`` (observation nodes, regions, grid points).
        control_step_s: Δt of the zero-order-hold actions (= node step) [s].
        n_substeps: RK4 sub-steps per control step of the simulation.
        gamma, rho, gamma_on: weights of (3.14) and which term γ weighs.
        torque_unit_Nm: τ_r0 of the designer units (2.90) used by the effort term [N m].
        objective_scale: w_q; the episode return is -J / w_q, J the objective (3.14).
        hit_tolerance: an observation is hit when e_q <= this [-].
        rate_obs_scale_rad_s: per-axis scale of ω in the observation (3,) [rad/s].
    """

    vehicle: AgileImager
    initial_state: np.ndarray
    node_times_s: np.ndarray
    node_targets: NodeTargets
    schedule: PointingSchedule
    control_step_s: float
    n_substeps: int
    gamma: float
    rho: float
    gamma_on: str
    torque_unit_Nm: float
    objective_scale: float
    hit_tolerance: float
    rate_obs_scale_rad_s: np.ndarray


class MultiTargetPointingEnv(RenderMixin, gym.Env):
    r"""Point an agile imager at a schedule of ground targets during a 10-minute pass.

    ## Description
    The Minimum-Effort Multi-Target Pointing problem of the thesis (Sec. 3.3, (3.14)-(3.22)):
    the Table 3.1 satellite (J = diag(8.5, 8.5, 6) kg m², four pyramid wheels, |ρ_r| <= 0.8
    N m s, |τ_r| <= 0.06 N m) on a 710 km sun-synchronous orbit passes over six cities of
    the Ganges-Brahmaputra delta. A heuristic scheduler following the thesis' guidelines
    (``sc_envs.scenarios.pointing_schedule``) asks for 198 observations in 6 regions at
    given seconds, each a pointing attitude (body z on the grid point, x in the orbit plane)
    with zero rate at and next to it. The gyrostat dynamics (3.3) are integrated with the
    wheel torques held over each 1 s step by RK4 with 3 sub-steps (the Slew-v0 core): over a
    600 s episode of near-rate-limit bang-coast-bang slews (0.23 rad/s) the quaternion
    differs from ``solve_ivp`` (DOP853, rtol 1e-12) by 4.8e-8, 2.6e-7 with a 3.7e-4 N m
    disturbance (``tests/sc_envs/envs/test_env_multi_target_pointing.py`` asserts <= 1e-6). A wheel
    at
    ±ρ_max cannot add momentum in that direction (per sub-step clip, as in Slew-v0).

    ## Action Space
    ``Box(-1, 1, (4,), float32)``: wheel torques τ_r = 0.06 N m × action. Any real
    array-like of shape (4,) is accepted (``np.asarray``: lists, integer arrays); finite
    values outside [-1, 1] are clipped and counted in ``info``; NaN, inf, complex or
    non-numeric actions raise ``ValueError`` naming the action.

    ## Observation Space
    ``Box(low, high, (18,), float32)``, a fresh array each call. "Upcoming" is the first
    scheduled observation after the current node, "next" the one after it (both the last
    observation once all have passed).

    | Index | Observation                                                    | Range   |
    |-------|----------------------------------------------------------------|---------|
    | 0-2   | q_e,v to the upcoming target, q_e = q̄^+ ⊗ q sign-fixed (q_e,s >= 0) | [-1, 1] |
    | 3-5   | q_e,v to the next target                                       | [-1, 1] |
    | 6-8   | ω_i / ω_bound,i, ω_bound = (0.256, 0.256, 0.139) rad/s, clipped | [-1, 1] |
    | 9-12  | ρ_ri / ρ_max, ρ_max = 0.8 N m s                                | [-1, 1] |
    | 13    | time to the upcoming observation / 60 s, clipped (0 when none) | [0, 1]  |
    | 14    | time to the next observation / 60 s, clipped (0 when none)     | [0, 1]  |
    | 15    | 1 if the next node has a rate target (ω̄ = 0), else 0           | [0, 1]  |
    | 16    | t / t_f, elapsed fraction of the window                        | [0, 1]  |
    | 17    | fraction of the observations passed                            | [0, 1]  |

    q_e,v = sin(θ/2) d is the error rotation (axis d, angle θ) from the target frame to the
    body frame. ω_bound,i is the largest rate the wheels can hold at zero total momentum;
    only a disturbance torque can push |ω_i| past it (the entry then reads ±1).

    ## Rewards
    Minus the objective (3.14) of the simulated trajectory, divided by w_q so that a
    scheduled observation costs its pointing error e_q = ||q̄^+ ⊗ q - q^I|| = 2 sin(θ/4) in
    [0, √2]. Step k (from t_{k-1} to t_k) pays, for node k:

        r_k = -[ e_q,k 1(k∈𝕂_q) + (w_ω/w_q) ||ω_k - ω̄_k|| 1(k∈𝕂_ω)
                 + (ρ/w_q) Δt ||τ_c,k / τ_r0||² ],

    τ_c,k the commanded (clipped) torque [N m], τ_r0 = m · 1 m²/s² = 110 N m and ω in rad/s:
    the thesis' designer units (2.84)-(2.93). γ = 1e5 and ρ = 1 (Table 3.2) with
    ``gamma_on="attitude"``: (w_q, w_ω) = (γ, 1), as ``baselines/ocp/pointing/solve.py``, whose
    study found that this reading reproduces Table 3.5 while the literal one ("rate": w_q =
    1, w_ω = γ) makes holding still nearly optimal. The effort term is below 1e-8 per
    episode in the default reading (the thesis' torques are bang-bang despite it). Node 0
    terms (none in the default schedule) are paid with the first step. Hence the return
    times w_q equals -J, with J = ``objective_3_14(t, x, u, node_targets, γ, ρ)`` of the
    rollout (u = actions × 0.06 N m as zero-order hold; tested to 1e-9 relative).

    ## Starting State
    The nadir pointing frame at t_0 (body z to the sub-satellite point, x along the track),
    the attitude the scheduler plans from; ω = 0, ρ_r = 0. ``initial_attitude_error_deg``
    rotates it by that angle about a random body axis (from ``self.np_random``).

    ## Episode End
    No termination. Truncation at the end of the window, 600 steps (t_f = 600 s): the env
    returns ``truncated=True`` itself at the step that reaches t_f (as the registration's
    ``max_episode_steps`` does), and that step carries the final episode metrics. The task
    ends there (no target is left and the rate bound that validates ``n_substeps`` holds
    over the window only), so a ``step`` after it raises ``RuntimeError``: call ``reset``.

    ``info`` on every step: ``time_s``, ``pointing_error_deg`` (to the upcoming target),
    ``observed`` and ``observation_error`` (e_q if node k is an observation, else 0),
    ``rate_norm_rad_s``, ``wheel_momentum_margin_Nms``, ``power_W`` (mean ADCS power of the
    step), ``action_clipped``, ``action_clipped_total``, ``wheel_saturation`` (bool (4,)),
    and the episode metrics so far: ``targets_total``, ``targets_passed``, ``targets_hit``
    (e_q <= ``hit_tolerance``), ``q_e_max``, ``q_e_avg`` (3.29)-(3.30),
    ``omega_e_max_rad_s``, ``omega_e_avg_rad_s`` (3.31)-(3.32) over the observation nodes,
    ``omega_e_max_rate_nodes_rad_s``, ``omega_e_avg_rate_nodes_rad_s`` over 𝕂_ω,
    ``energy_J`` (B.39), ``objective`` (J so far) and ``is_success`` (at t_f: every target
    hit; False before). ``reset`` returns the same keys.

    ## Arguments
    - ``render_mode``: None, "rgb_array" or "human" (matplotlib: ground track, targets and
      boresight footprints; pointing error history).
    - ``task``: "default" (the cached default schedule) or "random" (``random_task`` of
      ``self.np_random`` at each reset: random regions, points per region, crossing time
      and cross-track offset; building its schedule costs 0.2-0.5 s per reset, cached for
      repeated draws). Also per episode: ``reset(options={"task": ...})``.
    - ``initial_attitude_error_deg`` (0), also a reset option.
    - ``inertia_mismatch``: None, "thesis" (the simulated inertia is J̃ of (3.33)) or a
      relative size ε (random symmetric J̃ with ||J̃ - J||_2 = ε ||J||_2 each reset).
    - ``disturbance_torque_Nm`` (None or a constant body 3-vector [N m]) and
      ``disturbance_torque_random_Nm`` (magnitude of a random constant body torque per
      reset [N m]).
    - ``gamma`` (1e5), ``rho`` (1), ``gamma_on`` ("attitude"), ``hit_tolerance`` (0.01),
      ``n_substeps`` (3), ``vehicle`` (``AgileImager()``); see ``PointingParams``.
      Invalid values raise ``ValueError`` naming the option, e.g. a disturbance or an
      inertia mismatch whose fastest reachable body rate the RK4 sub-step of
      1 s / ``n_substeps`` cannot resolve (more than 1 rad per sub-step).

    The task that ``reset(seed=S)`` draws in the random mode is
    ``multi_target_pointing.core.seeded_random_task(S)``.

    Planners get the model through ``env.unwrapped.reference_problem()``
    (``PointingReferenceProblem``: nominal vehicle, x0, node times, targets, weights) and
    trackers the float64 state through ``env.unwrapped.physical_state()``.

    ## Version History
    - v0: initial version.
    - v1 (``multi_target_pointing.env_v1.MultiTargetPointingV1Env``): the same task with the
      next K targets in the observation, an ADCS energy term in the reward and the episode
      ending when the last target's window closes.

    ## Example
    >>> import gymnasium as gym
    >>> import sc_envs  # registers the environment ids
    >>> env = gym.make("sc_envs/MultiTargetPointing-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["targets_total"], env.spec.max_episode_steps
    ((18,), 198, 600)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> info["time_s"], terminated, truncated
    (1.0, False, False)
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
    _env_name = ENV_NAME
    _make_params = staticmethod(make_params)
    #: v1's hooks (``MultiTargetPointingV1Env``): the reward's cost per joule of ADCS energy
    #: and whether the episode ends by termination at the last target window (v0: truncation
    #: at t_f, no energy term).
    _energy_weight_per_J = 0.0
    _terminates_at_last_target = False

    def __init__(self, render_mode: str | None = None, **options) -> None:
        self.render_mode = check_render_mode(self._env_name, render_mode,
                                             self.metadata["render_modes"])
        self.params = p = self._make_params(**options)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (N_WHEELS,), np.float32)
        low, high = self._observation_bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._nominal_coefficients = p.coefficients()
        self._thesis_coefficients = (p.coefficients(
            p.vehicle.with_inertia(THESIS_MISMATCH_INERTIA_KG_M2))
            if p.inertia_mismatch == "thesis" else None)
        w_q, w_w = p.weights
        self._rate_weight = w_w / w_q
        self._effort_weight = (p.rho * CONTROL_STEP_S
                               / (w_q * p.torque_unit_Nm * p.torque_unit_Nm))
        self._rate_scale_inv = tuple((1.0 / p.rate_bound_rad_s).tolist())
        self._rho_max = p.vehicle.wheel_momentum_max_Nms
        self._rho_max_inv = 1.0 / self._rho_max
        self._tau_max = p.vehicle.wheel_torque_max_Nm
        self._state: list[float] | None = None
        self._renderer = None

    # ---- Gymnasium API ---------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed_or_none(self._env_name, seed))
        task_name, error_deg = parse_reset_options(options, self.params)
        setup = core.sample_episode(self.np_random, self.params, task_name, error_deg)
        self._task = setup.task
        self._initial_state = setup.initial_state
        self._disturbance = setup.disturbance_Nm
        if setup.true_inertia_kg_m2 is None:
            self._coefficients = self._nominal_coefficients
        elif self._thesis_coefficients is not None:
            self._coefficients = self._thesis_coefficients
        else:
            self._coefficients = self.params.coefficients(
                self.params.vehicle.with_inertia(setup.true_inertia_kg_m2))
        self._true_inertia = setup.true_inertia_kg_m2
        self._state = list(setup.initial_state)
        self._node = 0
        self._start_task(setup.task)
        self._energy_J = 0.0
        self._clipped_total = 0
        # [passed, hits, Σ e_q, max e_q, Σ e_ω, max e_ω (obs nodes), n, Σ, max (rate nodes)]
        self._metrics = [0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0]
        self._hits: list[bool] = []
        self._pending_cost, observed, obs_error = self._node_cost()
        self._objective = self._pending_cost
        obs = self._observation_list()
        info = self._info(obs, 0.0, 0, observed, obs_error)
        self._history = [(0.0, info["pointing_error_deg"], self._state[:4])]
        if self.render_mode == "human":
            self.render()
        return np.array(obs, dtype=np.float32), info

    def step(self, action):
        name = self._env_name
        if self._state is None:
            raise RuntimeError(f"{name}: call reset() before step()")
        if self._node >= self._end_node:
            at, how = (("t", "terminated") if self._terminates_at_last_target
                       else ("t_f", "truncated"))
            raise RuntimeError(f"{name}: the episode ended at {at} = "
                               f"{self._end_node * CONTROL_STEP_S:g} s ({how}); call reset()")
        values = finite_action_values(name, f"{type(self).__name__}.step", action, N_WHEELS)
        torque, clipped = clip_unit(values, self._tau_max)
        self._state, energy = core.control_step(self._state, torque, self._coefficients,
                                                self._disturbance)
        self._node += 1
        self._energy_J += energy
        self._clipped_total += clipped
        t1, t2, t3, t4 = torque
        effort = self._effort_weight * (t1 * t1 + t2 * t2 + t3 * t3 + t4 * t4)
        node_cost, observed, obs_error = self._node_cost()
        self._objective += node_cost + effort
        cost = self._pending_cost + node_cost + effort + self._energy_weight_per_J * energy
        self._pending_cost = 0.0
        obs = self._observation_list()
        info = self._info(obs, energy / CONTROL_STEP_S, clipped, observed, obs_error)
        if self.render_mode is not None:
            self._history.append((info["time_s"], info["pointing_error_deg"],
                                  self._state[:4]))
            if self.render_mode == "human":
                self.render()
        ended = self._node >= self._end_node
        terminated = ended and self._terminates_at_last_target
        return np.array(obs, dtype=np.float32), -cost, terminated, ended and not terminated, info

    def _make_renderer(self):
        from sc_envs.envs.multi_target_pointing.render import PointingRenderer  # matplotlib

        return PointingRenderer(self.render_mode, self.metadata["render_fps"])

    def _draw(self, renderer):
        return renderer.draw(self._task, self._history, self._hits, self.params.hit_tolerance)

    # ---- model access for reference policies -----------------------------------------

    def reference_problem(self) -> PointingReferenceProblem:
        """The current episode as a ``PointingReferenceProblem`` (nominal vehicle, x0, node
        times, ``NodeTargets``, schedule, weights); the window (t_f = 600 s) is its last node.

        Raises:
            RuntimeError: before the first ``reset``.
        """
        if self._state is None:
            raise RuntimeError(f"{self._env_name}: call reset() before reference_problem()")
        p, task = self.params, self._task
        return PointingReferenceProblem(
            vehicle=p.vehicle,
            initial_state=readonly_array(self._initial_state, np.float64),
            node_times_s=readonly_array(np.arange(task.n_nodes) * task.node_step_s, np.float64),
            node_targets=task.node_targets,
            schedule=task.schedule,
            control_step_s=CONTROL_STEP_S,
            n_substeps=p.n_substeps,
            gamma=p.gamma,
            rho=p.rho,
            gamma_on=p.gamma_on,
            torque_unit_Nm=p.torque_unit_Nm,
            objective_scale=p.weights[0],
            hit_tolerance=p.hit_tolerance,
            rate_obs_scale_rad_s=readonly_array(p.rate_bound_rad_s, np.float64),
        )

    def physical_state(self) -> np.ndarray:
        """Current state [q (body-to-inertial), ω, ρ_r], fresh float64 (11,) array
        [-, rad/s, N m s]."""
        if self._state is None:
            raise RuntimeError(f"{self._env_name}: call reset() before physical_state()")
        return np.array(self._state, dtype=np.float64)

    # ---- helpers (v1 overrides the first three) --------------------------------------

    def _start_task(self, task) -> None:
        """Per-task state of a new episode: the node where it ends (t_f, the window's last)."""
        self._end_node = task.n_nodes - 1

    def _observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return observation_space_bounds()

    def _observation_list(self) -> list:
        row = self._task.obs_rows[min(self._node, self._task.n_nodes - 1)]
        return core.observation_components(self._state, row, self._rate_scale_inv,
                                           self._rho_max_inv)

    def _node_cost(self) -> tuple[float, bool, float]:
        """Attitude and rate terms of the current node (divided by w_q); updates the
        episode metrics. Returns (cost, is an observation node, e_q there)."""
        if self._node >= self._task.n_nodes:
            return 0.0, False, 0.0
        has_q, qd1, qd2, qd3, qd4, has_w, wd1, wd2, wd3 = self._task.cost_rows[self._node]
        if not (has_q or has_w):
            return 0.0, False, 0.0
        cost, e_q = 0.0, 0.0
        m = self._metrics
        e_w = core.rate_error(self._state, (wd1, wd2, wd3))
        if has_w:
            cost += self._rate_weight * e_w
            m[6] += 1
            m[7] += e_w
            m[8] = max(m[8], e_w)
        if has_q:
            e_q = core.pointing_error(self._state, (qd1, qd2, qd3, qd4))
            cost += e_q
            hit = e_q <= self.params.hit_tolerance
            m[0] += 1
            m[1] += hit
            m[2] += e_q
            m[3] = max(m[3], e_q)
            m[4] += e_w
            m[5] = max(m[5], e_w)
            self._hits.append(hit)
        return cost, bool(has_q), e_q

    def _info(self, obs, power_W: float, clipped: int, observed: bool, obs_error: float):
        state, rho_max = self._state, self._rho_max
        w1, w2, w3 = state[4:7]
        a1, a2, a3, a4 = abs(state[7]), abs(state[8]), abs(state[9]), abs(state[10])
        m = self._metrics
        passed, n_rate = m[0], m[6]
        total = self._task.n_observations
        at_end = self._node >= self._end_node
        sin_half = math.sqrt(obs[0] * obs[0] + obs[1] * obs[1] + obs[2] * obs[2])
        return {
            "time_s": self._node * CONTROL_STEP_S,
            "pointing_error_deg": math.degrees(2.0 * math.asin(min(sin_half, 1.0))),
            "observed": observed,
            "observation_error": obs_error,
            "rate_norm_rad_s": math.sqrt(w1 * w1 + w2 * w2 + w3 * w3),
            "wheel_momentum_margin_Nms": rho_max - max(a1, a2, a3, a4),
            "power_W": power_W,
            "action_clipped": clipped,
            "action_clipped_total": self._clipped_total,
            "wheel_saturation": np.array((a1 >= rho_max, a2 >= rho_max, a3 >= rho_max,
                                          a4 >= rho_max)),
            "targets_total": total,
            "targets_passed": passed,
            "targets_hit": m[1],
            "q_e_max": m[3],
            "q_e_avg": m[2] / passed if passed else 0.0,
            "omega_e_max_rad_s": m[5],
            "omega_e_avg_rad_s": m[4] / passed if passed else 0.0,
            "omega_e_max_rate_nodes_rad_s": m[8],
            "omega_e_avg_rate_nodes_rad_s": m[7] / n_rate if n_rate else 0.0,
            "energy_J": self._energy_J,
            "objective": self._objective * self.params.weights[0],
            "is_success": bool(at_end and m[1] == total),
        }

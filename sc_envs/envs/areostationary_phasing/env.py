"""PettingZoo ParallelEnv shell of the areostationary phasing task: the parameters and their
validation in ``areostationary_phasing.params``, the physics, observations and rewards in
``areostationary_phasing.core``, the drawing in ``areostationary_phasing.render``; the
factory functions (``parallel_env``, ``env``) in ``sc_envs.areostationary_phasing_v0``."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from sc_envs.constants import SOL_S
from sc_envs.envs._options import check_render_mode, reset_options, seed_or_none, unknown_options
from sc_envs.envs.areostationary_phasing.core import (
    AreostationaryParams,
    as_real_array,
    global_state,
    local_observations,
    lost_satellite_cost,
    obs_dim,
    propagate_columns,
    propagate_step,
    sample_initial_conditions,
    spacing_errors,
    state_dim,
    step_rewards,
    validate_moon_phases,
    validate_states,
)
from sc_envs.envs.areostationary_phasing.gated import (
    V1_OPTIONS,
    eccentricities,
    gated_lost_cost,
    gated_step_rewards,
    in_gate,
    thrust_from_action,
)

__all__ = ["AreostationaryPhasingEnv", "AreostationaryPhasingV1Env"]

ENV_NAME = "areostationary_phasing_v0"
_PARAM_NAMES = tuple(f.name for f in fields(AreostationaryParams))
_RESET_OPTIONS = ("states", "moon_phases_rad")
#: Accepted and ignored: ``pettingzoo.test.parallel_api_test`` (1.27) checks that reset takes
#: options by passing ``{"options": 1}``; every other unknown key is refused.
_IGNORED_RESET_OPTIONS = ("options",)


class AreostationaryPhasingEnv(ParallelEnv):
    """Distributed phasing of N small satellites into an equally spaced areostationary
    constellation (thesis Ch. 6).

    ## Description
    N satellites (default 10), batch-deployed near one point of the areostationary orbit
    (r_d = 20 428.2 km), must spread out to an equal spacing of 360/N deg and stay there,
    perturbed by Phobos and Deimos (Sec. 6.5). They form an open chain of links (6.9):
    satellite i talks only to i - 1 (ahead, along the orbital motion) and i + 1 (behind); the
    chain's two ends have one link each. The plant is the planar polar model (6.7) with the
    moons' point-mass forces (6.32), integrated by RK4 with the thrust held over a step.

    ## Action Space
    Per agent ``Box(-1, 1, (2,), float32)``: [radial, tangential] thrust over the per-axis bound
    (100 mN). ``step`` takes a dict with one action per live agent (any real array-like of
    shape (2,)). Finite actions outside [-1, 1] are clipped (counted in ``infos``); NaN or
    inf, a wrong shape, strings or complex numbers, a missing or unknown agent, or a
    container that is not a dict raise ``ValueError`` naming the agent.

    ## Observation Space
    Per agent ``Box((8,), float32)``, local information only:
    0 (r - r_d)/1 km, 1 v/(1 m/s), 2 (ω - ω_d)/(1e-7 rad/s) (clipped to ±1e4),
    3 θ_{i-1} - θ_i - 2π/N [rad] (link ahead), 4 θ_i - θ_{i+1} - 2π/N [rad] (link behind)
    (both clipped to ±2π, 0 where the link does not exist), 5-6 masks of those links (0/1),
    7 elapsed fraction of the episode in [0, 1] (time-varying controllers need t).
    ``state()`` (``state_space``) gives the global state of
    ``areostationary_phasing.core.global_state``.

    ## Rewards
    Per agent and step: -(mean |spacing error| of its links [rad]) · h / sol - w · Δv_i with
    Δv_i = (|τ_r| + |τ_θ|) h / m [m/s], w = ``delta_v_weight_per_m_s`` (0.01). The spacing term
    sums to the agent's error in rad·sol over an episode.

    ## Starting State
    Sec. 6.5, uniform within the stated ± bounds: r = 20 428.0 ± 0.1 km, v = 0 ± 1e-8 m/s,
    ω = (7.0879 ± 0.0100) × 1e-5 rad/s, θ = 0 ± 5e-3 rad; moon angles uniform on [0, 2π)
    unless fixed by ``theta0_phobos_rad`` / ``theta0_deimos_rad``. ``reset(options=...)`` may
    pass ``{"states": (N, 4) array, "moon_phases_rad": (2,)}`` [m, m/s, rad/s, rad] and
    [rad]; the states must lie inside the radius band and the observation envelope
    (``areostationary_phasing.params.validate_states``). Unknown keys, bad values and a ``seed``
    that is not a non-negative integer raise ``ValueError`` naming them (the key
    ``"options"``, with which PettingZoo's ``parallel_api_test`` probes reset, is ignored).

    ## Episode End
    Formation and station-keeping have no goal state. All agents are truncated after
    ``max_cycles`` steps (default covers 355 sols: 52 526 steps of 600 s), then ``agents`` is
    empty. All agents are *terminated* (a failure) when any satellite leaves the radius band
    |r - r_d| <= ``radius_band_m`` (2000 km; the passivity controller stays within tens of
    km): each agent then also pays ``lost_satellite_cost``, its spacing cost held at
    max(its mean |e|, 2π) for the rest of the episode, which an agent cannot escape by
    losing a satellite. Final infos say ``satellite_lost``. Success (every link within
    0.5 deg of 360/N) is reported in ``infos``:
    each step ``all_within_tolerance``; on the last step ``is_success`` (at the end),
    ``time_to_tolerance_sols`` (first time, None if never), ``final_spacing_err_deg_max``,
    ``final_closing_gap_err_deg`` (the unlinked gap from satellite N to 1 minus 360/N, which
    is -Σ e_l and not regulated directly), and
    per agent ``max_thrust_N`` (peak applied |thrust| per axis) and ``delta_v_m_s``.

    ## Arguments
    ``n_satellites=10``, ``control_step_s=600.0``, ``episode_sols=355.0``, ``moons=True``,
    ``theta0_phobos_rad=None``, ``theta0_deimos_rad=None``, ``render_mode=None`` or
    ``"rgb_array"``, and any other ``AreostationaryParams`` field as a keyword; an unknown
    keyword or a bad value raises ``ValueError`` naming it.
    ``reference_problem()`` returns the ``AreostationaryParams`` a model-based controller needs.

    ## Version History
    v0: initial version. v1 (``AreostationaryPhasingV1Env``): gated reward, dead-zone cubic
    thrust map, orbit entries in the observation and the state.

    ## Example
    >>> from sc_envs import areostationary_phasing_v0
    >>> env = areostationary_phasing_v0.parallel_env(n_satellites=10)
    >>> obs, infos = env.reset(seed=0)
    >>> actions = {a: env.action_space(a).sample() for a in env.agents}
    >>> obs, rewards, terminations, truncations, infos = env.step(actions)
    >>> len(rewards), all(not done for done in terminations.values())
    (10, True)
    """

    metadata: ClassVar[dict] = {"name": ENV_NAME, "render_modes": ["rgb_array"],
                                "is_parallelizable": True, "render_fps": 10}
    #: The version's defaults of ``AreostationaryParams`` fields (a keyword overrides them).
    version_options: ClassVar[dict] = {}

    def __init__(self, render_mode: str | None = None, **param_kwargs: Any) -> None:
        name = self.metadata["name"]
        self.render_mode = check_render_mode(name, render_mode, self.metadata["render_modes"])
        unknown_options(name, param_kwargs, ("render_mode", *_PARAM_NAMES))
        self._renderer = None
        self.params = AreostationaryParams(**{**self.version_options, **param_kwargs})
        self.max_cycles = self.params.n_steps
        n = self.params.n_satellites
        self.possible_agents = [f"satellite_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._agent_set = frozenset(self.possible_agents)
        bound = np.full(obs_dim(self.params), self.params.state_bound, dtype=np.float32)
        bound[3:5] = 2.0 * math.pi
        low = -bound
        low[5:] = 0.0
        high = bound.copy()
        high[5:8] = 1.0
        high[9:] = 1.0  # the gate flag (v1; entry 8, e/gate_eccentricity, keeps the bound)
        self._observation_spaces = {
            a: spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents
        }
        self._action_spaces = {
            a: spaces.Box(-1.0, 1.0, (2,), dtype=np.float32) for a in self.possible_agents
        }
        # the public dicts of the PettingZoo API hold the same (cached) space objects
        self.observation_spaces = self._observation_spaces
        self.action_spaces = self._action_spaces
        n_state = state_dim(self.params)
        state_high = np.ones(n_state, dtype=np.float32)
        state_high[:3 * n] = self.params.state_bound
        state_high[3 * n:3 * n + self.params.n_links] = 2.0 * math.pi
        state_low = -state_high
        state_low[5 * n + self.params.n_links + 4] = 0.0  # time fraction
        state_high[5 * n + self.params.n_links + 5:] = self.params.state_bound
        state_low[5 * n + self.params.n_links + 5:] = 0.0  # eccentricities (v1)
        self.state_space = spaces.Box(state_low, state_high, dtype=np.float32)
        self.np_random, self.np_random_seed = seeding.np_random(None)
        self._states = np.zeros((n, 4))
        self._moon_phases = np.zeros(2)
        self._t_s = 0.0
        self._step_count = 0

    # --- spaces -----------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._action_spaces[agent]

    def reference_problem(self) -> AreostationaryParams:
        """The task model for controllers: masses, thrust bound, μ, r_d, ω_d, θ_d, step,
        episode duration and the observation scales (frozen)."""
        return self.params

    # --- API ----------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        states_option, phases_option = self._reset_options(options)
        seed = seed_or_none(self.metadata["name"], seed)
        if seed is not None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        # drawn even when options replace them, so the generator advances the same way
        states, phases = sample_initial_conditions(self.params, self.np_random)
        if states_option is not None:
            states = states_option
        if phases_option is not None:
            phases = phases_option
        self._states, self._moon_phases = states, phases
        self._t_s = 0.0
        self._step_count = 0
        self._abs_thrust_sum = np.zeros((self.params.n_satellites, 2))  # Σ |τ| [N]
        self._max_thrust = np.zeros((self.params.n_satellites, 2))
        self._n_clipped = [0] * self.params.n_satellites
        self._tolerance_time_s: float | None = None
        self.agents = list(self.possible_agents)
        err = spacing_errors(self.params, states)
        self._check_tolerance(err)
        link_err = self._agent_errors(err)
        infos = {a: {"spacing_error_rad": link_err[i]} for i, a in enumerate(self.agents)}
        return self._observations(), infos

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError(f"{self.metadata['name']}: step() called after the episode "
                               f"ended; reset()")
        action, clipped = self._action_array(actions)
        params = self.params
        # clipping only when needed: a within-bounds action is used as is (same values)
        scaled = np.minimum(np.maximum(action, -1.0), 1.0) if any(clipped) else action
        thrust = thrust_from_action(params, scaled)
        self._n_clipped = [n + c for n, c in zip(self._n_clipped, clipped)]
        try:
            states = propagate_step(params, self._states, thrust, self._t_s, self._moon_phases)
        except (ArithmeticError, ValueError):  # the float path on a degenerate state
            with np.errstate(all="ignore"):
                states = propagate_columns(params, self._states.T.copy(),
                                           (thrust[:, 0], thrust[:, 1]), self._t_s,
                                           self._moon_phases).T.copy()
        self._step_count += 1
        self._t_s = self._step_count * params.control_step_s
        # a sum is finite iff every entry is, short of overflow, which the exact check catches
        if not math.isfinite(states.sum()) and not np.isfinite(states).all():
            # Validated parameters, states and actions keep a step finite; should one still
            # blow up, its satellites are lost: kept at their last state, moved outside the
            # radius band, so the episode ends (below) with finite observations and rewards.
            blown = ~np.isfinite(states).all(axis=1)
            states[blown] = self._states[blown]
            states[blown, 0] = params.radius_desired_m + 2.0 * params.radius_band_m
        self._states = states
        abs_thrust = np.abs(thrust)
        self._abs_thrust_sum += abs_thrust
        np.maximum(self._max_thrust, abs_thrust, out=self._max_thrust)
        err = spacing_errors(params, states)
        within = self._check_tolerance(err)
        lost = bool(np.any(np.abs(states[:, 0] - params.radius_desired_m) > params.radius_band_m))
        gate = None
        if params.gated_reward:
            ecc = eccentricities(params, states)
            gate = in_gate(params, states, ecc).tolist()
            reward = gated_step_rewards(params, states, err, thrust, ecc)
            if lost:
                reward = reward + gated_lost_cost(params, self._t_s)
        else:
            reward = step_rewards(params, err, thrust)
            if lost:
                reward = reward + lost_satellite_cost(params, err, self._t_s)
        reward = reward.tolist()
        done = lost or self._step_count >= self.max_cycles
        agents = self.agents
        observations = self._observations(err)
        rewards = dict(zip(agents, reward))
        terminations = dict.fromkeys(agents, lost)
        truncations = dict.fromkeys(agents, done and not lost)
        infos = {
            a: {"thrust_N": thrust_i, "spacing_error_rad": link_err_i, "action_clipped": c,
                "n_actions_clipped": n, "all_within_tolerance": within}
            for a, thrust_i, link_err_i, c, n in zip(
                agents, thrust, self._agent_errors(err), clipped, self._n_clipped)
        }
        if gate is not None:
            for a, g in zip(agents, gate):
                infos[a]["in_gate"] = g
        if done:
            for i, a in enumerate(agents):
                infos[a].update(self._episode_metrics(err, i), satellite_lost=lost)
                infos[a]["is_success"] = infos[a]["is_success"] and not lost
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        values = global_state(self.params, self._states, self._t_s, self._moon_phases)
        return np.clip(values, self.state_space.low, self.state_space.high).astype(np.float32)

    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from sc_envs.envs.areostationary_phasing.render import (  # matplotlib, lazily
                ConstellationRenderer,
            )

            self._renderer = ConstellationRenderer(self.metadata["render_fps"])
        return self._renderer.draw(self.params, self._states, self._t_s, self._moon_phases)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- helpers ------------------------------------------------------------------------------
    def _observations(self, err: np.ndarray | None = None) -> dict:
        obs = local_observations(self.params, self._states, self._t_s,
                                 spacing_err_rad=err).astype(np.float32)
        # agents are always all possible agents in order while the episode runs
        return dict(zip(self.agents, obs))

    def _reset_options(self, options) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Checked ``reset`` options: (states or None, moon phases or None)."""
        name = self.metadata["name"]
        options = reset_options(name, options, _RESET_OPTIONS,
                                ignored=_IGNORED_RESET_OPTIONS)
        states = phases = None
        if "states" in options:
            states = validate_states(self.params, options["states"],
                                     f"{name}.reset: options['states']")
        if "moon_phases_rad" in options:
            phases = validate_moon_phases(options["moon_phases_rad"],
                                          f"{name}.reset: options['moon_phases_rad']")
        return states, phases

    def _action_array(self, actions) -> tuple[np.ndarray, list[bool]]:
        """(N, 2) float64 actions in agent order and, per agent, whether |a| > 1 anywhere."""
        name = self.metadata["name"]
        if not isinstance(actions, Mapping):
            raise ValueError(f"{name}: actions must be a dict {{agent: action}}, got "
                             f"{type(actions).__name__}")
        if actions.keys() != self._agent_set:
            missing = [a for a in self.agents if a not in actions]
            extra = [a for a in actions if a not in self.agents]
            raise ValueError(f"{name}: actions must have one entry per live agent; "
                             f"missing {missing}, unexpected {extra}")
        values = [actions[a] for a in self.possible_agents]
        for i, value in enumerate(values):
            # arrays of real numbers pass as they are; anything else is converted or refused
            if type(value) is not np.ndarray or value.dtype.kind not in "fiub":
                values[i] = as_real_array(value, f"{name}: action of "
                                                 f"{self.possible_agents[i]}")
        for agent, value in zip(self.possible_agents, values):
            if value.shape != (2,):
                raise ValueError(f"{name}: action of {agent} must have shape (2,) "
                                 f"[radial, tangential], got {value.shape}")
        out = np.array(values, dtype=np.float64)
        # the row maximum of |a| is NaN or inf iff the row has a non-finite entry
        peak = np.abs(out).max(axis=1).tolist()
        if not math.isfinite(sum(peak)):
            for agent, value in zip(self.possible_agents, out):
                bad = ~np.isfinite(value)
                if bad.any():
                    names = [n for n, b in zip(("radial", "tangential"), bad) if b]
                    raise ValueError(f"{name}: non-finite action for {agent}: components "
                                     f"{names} = {value[bad].tolist()}")
        return out, [p > 1.0 for p in peak]

    def _check_tolerance(self, err: np.ndarray) -> bool:
        # NaN compares False, as in np.all(|e| <= tol)
        within = bool(np.abs(err).max() <= self.params.spacing_tolerance_rad)
        if within and self._tolerance_time_s is None:
            self._tolerance_time_s = self._t_s
        return within

    @staticmethod
    def _agent_errors(err: np.ndarray) -> np.ndarray:
        """Spacing errors of each agent's links [rad], rows [ahead, behind], 0 if absent."""
        out = np.zeros((err.shape[0] + 1, 2))
        out[1:, 0] = err
        out[:-1, 1] = err
        return out

    def _episode_metrics(self, err: np.ndarray, i: int) -> dict:
        tol = self._tolerance_time_s
        return {
            "is_success": bool(np.all(np.abs(err) <= self.params.spacing_tolerance_rad)),
            "time_to_tolerance_sols": None if tol is None else tol / SOL_S,
            "final_spacing_err_deg_max": float(np.degrees(np.abs(err).max())),
            "final_closing_gap_err_deg": float(np.degrees(-err.sum())),
            "max_thrust_N": self._max_thrust[i].copy(),
            # Δv = Σ (|τ_r| + |τ_θ|) h / m over the episode
            "delta_v_m_s": float(self._abs_thrust_sum[i].sum() * self.params.control_step_s
                                 / self.params.mass_kg),
        }


class AreostationaryPhasingV1Env(AreostationaryPhasingEnv):
    """Distributed phasing of N small satellites into an equally spaced areostationary
    constellation (thesis Ch. 6), with a reward and a thrust map an agent can learn from.

    ## Description
    The v0 task (``AreostationaryPhasingEnv``: same plant (6.7) with the moons (6.32), chain
    of links (6.9), start, episode end and infos), on the v0 shell and core parametrised by
    ``V1_OPTIONS`` of ``areostationary_phasing.gated`` (each may still be passed as a keyword).
    What v0's agents learned (burn retrograde, drift, lose a satellite) is ruled out by
    rewarding the orbit first and the spacing only on the orbit.

    ## Action Space
    Per agent ``Box(-1, 1, (2,), float32)``: [radial, tangential], mapped per axis by
    ``gated.thrust_from_action``: |a| <= 0.1 is zero thrust, beyond it τ = τ_max sign(a)
    ((|a| - 0.1)/0.9)^3 with τ_max = 100 mN (zero is a region, not a point, and small thrusts
    are fine-grained). Bad actions are refused as in v0.

    ## Observation Space
    Per agent ``Box((10,), float32)``, local information only:
    0 (r - r_d)/1 km, 1 v/(1 m/s), 2 (ω - ω_d)/(1e-7 rad/s) (clipped to ±1e4),
    3 θ_{i-1} - θ_i - 2π/N [rad] (link ahead), 4 θ_i - θ_{i+1} - 2π/N [rad] (link behind)
    (both clipped to ±2π, 0 where the link does not exist), 5-6 masks of those links (0/1),
    7 elapsed fraction of the episode in [0, 1], 8 e/0.01 in [0, 1e4] (the osculating
    eccentricity (2.19)-(2.20) over the gate's), 9 the gate flag (0/1).
    ``state()`` (``state_space``) is v0's global state followed by every satellite's e/0.01.

    ## Rewards
    ``gated.gated_step_rewards``: per agent and step (h/sol) [g_i max(0, 1 - s_i/θ_d) -
    0.1 (|r - r_d|/50 km + e/0.01)] - 0.01 Δv_i, s_i the mean |spacing error| of the agent's
    links, θ_d = 2π/N, each orbit part capped at 40, the gate g_i = (|r - r_d| <= 50 km and
    e <= 0.01): the spacing score counts only inside the gate.

    ## Starting State
    As v0 (Sec. 6.5, uniform within the stated ± bounds; ``reset(options=...)`` takes
    ``states`` and ``moon_phases_rad``).

    ## Episode End
    As v0 (truncated after 355 sols; terminated when a satellite leaves the 2000 km band), but
    a lost satellite costs every agent the largest orbit term, 0.1 (40 + 40) per remaining sol
    (``gated.gated_lost_cost``). Infos as v0's, plus ``in_gate`` per agent and step.

    ## Arguments
    As v0; also ``thrust_dead_zone=0.1``, ``thrust_exponent=3.0``, ``gated_reward=True``,
    ``orbit_observation=True``, ``gate_radius_m=50e3``, ``gate_eccentricity=0.01``,
    ``orbit_cost_weight=0.1``.

    ## Version History
    v1: gated reward, dead-zone cubic thrust map, orbit entries in the observation and state.

    ## Example
    >>> from sc_envs import areostationary_phasing_v1
    >>> env = areostationary_phasing_v1.parallel_env(n_satellites=4, episode_sols=1.0)
    >>> obs, infos = env.reset(seed=0)
    >>> obs["satellite_0"].shape
    (10,)
    """

    metadata: ClassVar[dict] = {**AreostationaryPhasingEnv.metadata,
                                "name": "areostationary_phasing_v1"}
    version_options: ClassVar[dict] = V1_OPTIONS

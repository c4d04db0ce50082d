"""Simulation core of the areostationary phasing task (thesis Ch. 6): the sampled-data plant
step, local observations, the global state and the per-agent reward, with the parameters, the
Sec. 6.5 initial-condition sampler and the state checks of ``areostationary_phasing.params``
(re-exported here: planners and the passivity study build ``AreostationaryParams`` from this
module). Pure functions on float64 arrays; the PettingZoo shell (``areostationary_phasing.env``)
only converts to and from agent dictionaries.

The plant is the planar simulation model (6.7) of ``sc_envs.dynamics.planar`` with the
Phobos and Deimos point-mass forces (6.32)-(6.33) on circular equatorial orbits (Sec. 6.5),
integrated with classical RK4 while the thrust is held over a control step (zero-order hold).
The step runs on the fused kernels of ``sc_envs.dynamics.planar_chain`` (the state in column
form (4, N) inside the step), which equal the batched kernels of ``planar`` to round-off.

Notation:
    N, M = N - 1            satellites and links of the open chain (6.9)
    x_i = [r, v, ω, θ]      satellite state [m, m/s, rad/s, rad], array (N, 4)
    τ_i = [τ_r, τ_θ]        thrust [N], array (N, 2)
    r_d, ω_d = sqrt(μ/r_d^3)  areostationary radius [m] and rate [rad/s] (Sec. 6.5)
    θ_l^rel = θ_l - θ_{l+1} link angle (6.9), (6.13a); θ_d = 2π/N its desired value (6.34)
    e_l = θ_l^rel - θ_d     spacing error of link l [rad] (= the link output h_l of (6.34))
    h                       control step [s] (control_step_s)
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar import link_angles, moon_angles
from sc_envs.dynamics.planar_chain import (
    SCALAR_MAX_SATELLITES,
    moon_accel_columns,
    moon_accel_scalar,
    planar_rhs_columns,
    rk4_columns,
    rk4_held_scalar,
)
from sc_envs.envs.areostationary_phasing.gated import eccentricities, in_gate
from sc_envs.envs.areostationary_phasing.params import (
    AreostationaryParams,
    as_real_array,
    sample_initial_conditions,
    validate_moon_phases,
    validate_states,
)

__all__ = [
    "OBS_DIM",
    "OBS_ECCENTRICITY",
    "OBS_HAS_AHEAD",
    "OBS_HAS_BEHIND",
    "OBS_IN_GATE",
    "OBS_RADIAL_SPEED",
    "OBS_RADIUS_ERROR",
    "OBS_RATE_ERROR",
    "OBS_SPACING_AHEAD",
    "OBS_SPACING_BEHIND",
    "OBS_TIME_FRACTION",
    "AreostationaryParams",
    "ColumnThrustLaw",
    "as_real_array",
    "global_state",
    "local_observations",
    "lost_satellite_cost",
    "moon_specific_force",
    "obs_dim",
    "propagate_columns",
    "propagate_step",
    "sample_initial_conditions",
    "spacing_errors",
    "state_dim",
    "step_rewards",
    "validate_moon_phases",
    "validate_states",
]

# Layout of one agent's local observation (float32 in the env, float64 here).
OBS_RADIUS_ERROR = 0  # (r - r_d) / radius_scale_m
OBS_RADIAL_SPEED = 1  # v / radial_speed_scale_m_s
OBS_RATE_ERROR = 2  # (ω - ω_d) / rate_scale_rad_s
OBS_SPACING_AHEAD = 3  # e of the link to the satellite ahead, θ_{i-1} - θ_i - θ_d [rad]
OBS_SPACING_BEHIND = 4  # e of the link to the satellite behind, θ_i - θ_{i+1} - θ_d [rad]
OBS_HAS_AHEAD = 5  # 1 if that link exists (0 for the leading end of the chain)
OBS_HAS_BEHIND = 6  # 1 if that link exists (0 for the trailing end)
OBS_TIME_FRACTION = 7  # t / episode_duration_s
OBS_DIM = 8  # v0; with orbit_observation (v1) two more entries:
OBS_ECCENTRICITY = 8  # e / gate_eccentricity, e the osculating eccentricity (2.19)-(2.20)
OBS_IN_GATE = 9  # 1 inside the reward gate of areostationary_phasing.gated, else 0


def obs_dim(params: AreostationaryParams) -> int:
    """Length of one local observation: ``OBS_DIM``, + 2 with ``orbit_observation``."""
    return OBS_DIM + 2 if params.orbit_observation else OBS_DIM


def moon_specific_force(
    params: AreostationaryParams, states: np.ndarray, t_s: float, moon_phases_rad: np.ndarray
) -> np.ndarray:
    """Phobos + Deimos specific force (6.32) on each satellite, (e_r, e_θ) components [m/s^2].

    The fused kernel ``planar_chain.moon_accel_columns`` (equal to the batched
    ``planar.moon_perturbation_accel`` to round-off).

    Args:
        params: task parameters (μ for the moons' mean motion).
        states: (N, 4) [m, m/s, rad/s, rad]; t_s: time [s].
        moon_phases_rad: (2,) moon angles at t = 0 [rad].

    Returns:
        (N, 2) [m/s^2].
    """
    accel_r, accel_t = moon_accel_columns(states[:, 0], states[:, 3], t_s, moon_phases_rad,
                                          mu=params.mu_m3_s2)
    out = np.empty((states.shape[0], 2))
    out[:, 0] = accel_r
    out[:, 1] = accel_t
    return out


ThrustLaw = Callable[[np.ndarray, float], np.ndarray]
#: ``thrust(X, t) -> (τ_r, τ_θ)``: thrust [N], each (N,), from the column-form state (4, N).
ColumnThrustLaw = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray]]


def propagate_step(
    params: AreostationaryParams,
    states: np.ndarray,
    thrust_N: np.ndarray | ThrustLaw,
    t_s: float,
    moon_phases_rad: np.ndarray,
) -> np.ndarray:
    """Advance all satellites by one control step h with RK4 on (6.7) + (6.32).

    Args:
        params: task parameters.
        states: (N, 4) at time t_s [m, m/s, rad/s, rad].
        thrust_N: (N, 2) thrust held over the step [N] (sampled-data control), or a function
            ``thrust(states, t_s) -> (N, 2)`` evaluated at every RK4 stage (continuous-time
            feedback, used to simulate the thesis' closed loop).
        t_s: time at the start of the step [s].
        moon_phases_rad: (2,) moon angles at t = 0 [rad].

    Returns:
        (N, 4) states at t_s + h.
    """
    states = np.asarray(states, dtype=np.float64)
    if (not callable(thrust_N) and not params.moon_force_per_stage
            and states.shape[0] <= SCALAR_MAX_SATELLITES):
        return _propagate_held_scalar(params, states, thrust_N, t_s, moon_phases_rad)
    columns = states.T.copy()
    if callable(thrust_N):
        law = thrust_N

        def column_law(x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
            thrust = law(x.T, t)
            return thrust[:, 0], thrust[:, 1]

        thrust: tuple[np.ndarray, np.ndarray] | ColumnThrustLaw = column_law
    else:
        held = np.asarray(thrust_N, dtype=np.float64)
        thrust = (held[:, 0], held[:, 1])
    return propagate_columns(params, columns, thrust, t_s, moon_phases_rad).T.copy()


def _propagate_held_scalar(params, states, thrust_N, t_s, moon_phases_rad) -> np.ndarray:
    """``propagate_step`` with held thrust and moon force, per satellite in floats (the
    satellites are uncoupled over the step); bit for bit equal to the column path."""
    mass = params.mass_kg
    mu = params.mu_m3_s2
    rows = states.tolist()
    thrust = np.asarray(thrust_N, dtype=np.float64).tolist()
    if params.moons:
        force = moon_accel_scalar([row[0] for row in rows], [row[3] for row in rows], t_s,
                                  moon_phases_rad, mu=mu)
        accel = [(tau_r / mass + f_r, tau_t / mass + f_t)
                 for (tau_r, tau_t), (f_r, f_t) in zip(thrust, force)]
    else:
        accel = [(tau_r / mass, tau_t / mass) for tau_r, tau_t in thrust]
    step_s, n_substeps = params.control_step_s, params.n_substeps
    return np.array([rk4_held_scalar(row, accel_r, accel_t, step_s, n_substeps, mu=mu)
                     for row, (accel_r, accel_t) in zip(rows, accel)])


def propagate_columns(
    params: AreostationaryParams,
    columns: np.ndarray,
    thrust_N: tuple[np.ndarray, np.ndarray] | ColumnThrustLaw,
    t_s: float,
    moon_phases_rad: np.ndarray,
    *,
    k1: np.ndarray | None = None,
) -> np.ndarray:
    """``propagate_step`` on the column-form state (4, N), rows [r, v, ω, θ], the fast path.

    Args:
        params: task parameters.
        columns: (4, N) at t_s [m; m/s; rad/s; rad] (not modified).
        thrust_N: (τ_r, τ_θ) [N], each (N,), held over the step, or a ``ColumnThrustLaw``
            evaluated at every RK4 stage.
        t_s: time at the start of the step [s].
        moon_phases_rad: (2,) moon angles at t = 0 [rad].
        k1: dX/dt at (columns, t_s) if the caller has evaluated it already (a closed loop
            that computes its command there), passed to ``planar_chain.rk4_columns``.

    Returns:
        (4, N) at t_s + h.
    """
    mass = params.mass_kg
    mu = params.mu_m3_s2
    per_stage_moons = params.moons and params.moon_force_per_stage
    held_force = None
    if params.moons and not params.moon_force_per_stage:
        held_force = moon_accel_columns(columns[0], columns[3], t_s, moon_phases_rad, mu=mu)

    def specific_force(thrust_r, thrust_t, force):
        # thrust / m + perturbation, the order of planar.planar_rhs
        if force is None:
            return thrust_r / mass, thrust_t / mass
        return thrust_r / mass + force[0], thrust_t / mass + force[1]

    if callable(thrust_N) or per_stage_moons:
        law = thrust_N if callable(thrust_N) else None
        held_thrust = None if callable(thrust_N) else thrust_N

        def rhs(x: np.ndarray, t: float, out: np.ndarray) -> np.ndarray:
            thrust_r, thrust_t = law(x, t) if law is not None else held_thrust
            force = (moon_accel_columns(x[0], x[3], t, moon_phases_rad, mu=mu)
                     if per_stage_moons else held_force)
            accel_r, accel_t = specific_force(thrust_r, thrust_t, force)
            return planar_rhs_columns(x, accel_r, accel_t, mu=mu, out=out)
    else:
        accel_r, accel_t = specific_force(*thrust_N, held_force)

        def rhs(x: np.ndarray, t: float, out: np.ndarray) -> np.ndarray:
            return planar_rhs_columns(x, accel_r, accel_t, mu=mu, out=out)

    return rk4_columns(rhs, columns, t_s, params.control_step_s, params.n_substeps, k1=k1)


def spacing_errors(params: AreostationaryParams, states: np.ndarray) -> np.ndarray:
    """e_l = θ_l^rel - θ_d of the M links (6.9), (6.34) [rad], shape (M,)."""
    return link_angles(states[..., 3]) - params.spacing_desired_rad


def local_observations(
    params: AreostationaryParams, states: np.ndarray, t_s: float, *, clip: bool = True,
    spacing_err_rad: np.ndarray | None = None,
) -> np.ndarray:
    """Every agent's local observation, one row per agent (layout ``OBS_*``), float64.

    Row i holds satellite i's own state relative to the areostationary orbit (scaled), the
    spacing errors of its own links (0 and a 0 mask where the chain ends) and the time
    fraction. Nothing else: the coordination law (6.14) needs only this. With
    ``orbit_observation`` (v1) also its eccentricity over the gate's and its gate flag.

    Args:
        params: task parameters; states: (N, 4); t_s: time [s].
        clip: clip to the observation Box (the env does; a continuous-time simulation may not).
        spacing_err_rad: ``spacing_errors(params, states)`` if already computed, (M,) [rad].

    Returns:
        (N, OBS_DIM).
    """
    layout = _layout(params)
    err = spacing_errors(params, states) if spacing_err_rad is None else spacing_err_rad
    obs = layout["template"].copy()
    obs[:, :3] = (states[:, :3] - layout["offset"]) * layout["inverse_scale"]
    obs[1:, OBS_SPACING_AHEAD] = err
    obs[:-1, OBS_SPACING_BEHIND] = err
    obs[:, OBS_TIME_FRACTION] = t_s / params.episode_duration_s
    if params.orbit_observation:
        ecc = eccentricities(params, states)
        obs[:, OBS_ECCENTRICITY] = ecc / params.gate_eccentricity
        obs[:, OBS_IN_GATE] = in_gate(params, states, ecc)
    if clip:
        # = np.clip(obs, low, high, out=obs), without its Python-level dispatch
        np.minimum(np.maximum(obs, layout["low"], out=obs), layout["high"], out=obs)
    return obs


_last_layout: tuple = (None, None)  # (params, layout): an env asks for one params every step


def _layout(params: AreostationaryParams) -> dict:
    """``_observation_layout(params)`` without hashing the dataclass when params repeats."""
    global _last_layout
    last = _last_layout  # one read: another thread may replace the pair, never half of it
    if last[0] is params:
        return last[1]
    layout = _observation_layout(params)
    _last_layout = (params, layout)
    return layout


@functools.lru_cache(maxsize=32)
def _observation_layout(params: AreostationaryParams) -> dict:
    """Constant parts of ``local_observations`` for one parameter set (masks, scales, bounds)."""
    n = params.n_satellites
    template = np.zeros((n, obs_dim(params)))
    template[1:, OBS_HAS_AHEAD] = 1.0
    template[:-1, OBS_HAS_BEHIND] = 1.0
    high = np.full(obs_dim(params), params.state_bound)
    high[[OBS_SPACING_AHEAD, OBS_SPACING_BEHIND]] = 2.0 * math.pi
    high[[OBS_HAS_AHEAD, OBS_HAS_BEHIND, OBS_TIME_FRACTION]] = 1.0
    low = -high
    low[[OBS_HAS_AHEAD, OBS_HAS_BEHIND, OBS_TIME_FRACTION]] = 0.0
    if params.orbit_observation:
        high[OBS_IN_GATE] = 1.0
        low[[OBS_ECCENTRICITY, OBS_IN_GATE]] = 0.0
    links_per_agent = np.full(n, 2.0)
    links_per_agent[[0, -1]] = 1.0
    layout = {
        "template": template, "low": low, "high": high,
        "offset": np.array([params.radius_desired_m, 0.0, params.omega_desired_rad_s]),
        "inverse_scale": 1.0 / np.array([params.radius_scale_m, params.radial_speed_scale_m_s,
                                         params.rate_scale_rad_s]),
        "links_per_agent": links_per_agent,
        # 1 / links is exact (links are 1 or 2), so multiplying equals dividing
        "inverse_links_per_agent": 1.0 / links_per_agent,
        "zero": np.zeros(1),
    }
    for value in layout.values():
        value.flags.writeable = False  # shared between calls
    return layout


def state_dim(params: AreostationaryParams) -> int:
    """Length of ``global_state``: 3N scaled states, M errors, 2N and 4 angle cos/sin, time;
    N eccentricities more with ``orbit_observation``."""
    extra = params.n_satellites if params.orbit_observation else 0
    return 5 * params.n_satellites + params.n_links + 5 + extra


def global_state(
    params: AreostationaryParams, states: np.ndarray, t_s: float, moon_phases_rad: np.ndarray
) -> np.ndarray:
    """Global state for centralised critics, float64, shape (``state_dim``,).

    [scaled (r - r_d, v, ω - ω_d) of every satellite (3N), link errors e (M) [rad],
    cos θ_i, sin θ_i (2N), cos/sin of the Phobos and Deimos angles (4), t / duration (1)],
    with ``orbit_observation`` then e_i / gate_eccentricity of every satellite (N).
    """
    local = local_observations(params, states, t_s)
    moons = np.array(moon_angles(t_s, moon_phases_rad[0], moon_phases_rad[1], params.mu_m3_s2))
    err = np.clip(spacing_errors(params, states), -2.0 * math.pi, 2.0 * math.pi)
    theta = states[:, 3]
    parts = [local[:, :3].ravel(), err, np.cos(theta), np.sin(theta), np.cos(moons),
             np.sin(moons), [local[0, OBS_TIME_FRACTION]]]
    if params.orbit_observation:
        parts.append(local[:, OBS_ECCENTRICITY])
    return np.concatenate(parts)


def lost_satellite_cost(params: AreostationaryParams, spacing_err_rad: np.ndarray,
                        t_s: float) -> np.ndarray:
    """Per-agent terminal cost when a satellite leaves the radius band at time ``t_s`` [s]:
    -max(mean |e| of the agent's links, 2π) [rad] times the remaining episode time [sol].

    Ending the episode must not save an agent its spacing cost; 2π is the largest spacing
    error the observation shows.

    Returns:
        (N,) rewards (<= 0).
    """
    layout = _layout(params)
    zero = layout["zero"]
    padded = np.abs(np.concatenate((zero, spacing_err_rad, zero)))
    mean_err = (padded[:-1] + padded[1:]) * layout["inverse_links_per_agent"]
    remaining_sols = max(params.n_steps * params.control_step_s - t_s, 0.0) / SOL_S
    return -np.maximum(mean_err, 2.0 * math.pi) * remaining_sols


def step_rewards(
    params: AreostationaryParams, spacing_err_rad: np.ndarray, thrust_N: np.ndarray
) -> np.ndarray:
    """Per-agent reward of one step: -(mean |e| of its links)·h/sol - w·Δv_i.

    The first term integrates to the agent's spacing error in rad·sol over an episode; the
    second prices its delta-v, Δv_i = (|τ_r| + |τ_θ|) h / m [m/s] (one thruster per axis, as
    the per-axis thrust bound of Sec. 6.5 implies).

    Args:
        params: task parameters; spacing_err_rad: (M,) [rad]; thrust_N: (N, 2) applied [N].

    Returns:
        (N,) rewards.
    """
    layout = _layout(params)
    zero = layout["zero"]
    padded = np.abs(np.concatenate((zero, spacing_err_rad, zero)))
    mean_err = (padded[:-1] + padded[1:]) * layout["inverse_links_per_agent"]
    delta_v = np.abs(thrust_N).sum(axis=-1) * (params.control_step_s / params.mass_kg)
    return mean_err * (-params.control_step_s / SOL_S) - params.delta_v_weight_per_m_s * delta_v

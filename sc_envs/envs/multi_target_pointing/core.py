"""Simulation core of ``sc_envs/MultiTargetPointing-v0``: tasks and the pure transition,
observation and objective functions of multi-target pointing (thesis Sec. 3.3). They take
validated values: the options and their checks live in ``multi_target_pointing.params``
(``PointingParams``). ``seeded_random_task(seed)`` is the task the env's random mode draws
for a seed.

The integrator is the float-level RK4 of the gyrostat shared with Slew-v0 (the scalar form
``sc_envs.dynamics.gyrostat.control_step``) applied to the *inertial* attitude (q
body-to-inertial), with the disturbance as its external body torque τ_ext (2.71); with
τ_ext = 0 a step is the Slew-v0 step bit for bit (tested). As in the Slew core, every
function acts on component sequences of Python floats (one env) or (n,) float64 arrays (the
vector env), with the same arithmetic in the same order.

Objective (3.14) in the thesis' designer units (2.84)-(2.93): r_0 = 1 m, s_0 = 1 s, m_0 = m,
so q and ω [rad/s] are unchanged and τ̄_r = τ_r / τ_r0, τ_r0 = m r_0² / s_0² (110 N m for
Table 3.1). γ multiplies the attitude term by default (``gamma_on="attitude"``, rate weight
1) or, literally, the rate term (``gamma_on="rate"``); ``baselines/ocp/pointing/solve.py`` found
that only the first reading reproduces Table 3.5 (the literal one makes holding still
nearly optimal), and this module uses the same two readings with the same names.

Notation:
    s = [q (4), ω (3), ρ_r (4)]  state; q body-to-inertial (2.68) [-], ω [rad/s], ρ_r [N m s]
    q̄_k, ω̄_k                   desired attitude and rate at node k (``NodeTargets``)
    q_e = q̄^+ ⊗ q               error quaternion (2.65), sign-fixed to q_e,s >= 0
    e_q = ||q_e - q^I||_2        pointing error [-] (= 2 sin(θ/4), θ the error angle)
    e_ω = ||ω - ω̄||_2           rate error [rad/s]
    w_q, w_ω                     weights of e_q and e_ω: (γ, 1) or (1, γ) by ``gamma_on``
    τ_c, τ_ext                   commanded wheel torques (4) and body disturbance (3) [N m]
    J̃                           the "true" inertia of a mismatched simulation [kg m^2]
    Δt, h                        control step (= node step, 1 s) and RK4 sub-step [s]
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from gymnasium.utils import seeding

from sc_envs.dynamics import gyrostat
from sc_envs.dynamics.gyrostat import N_STATE, SCALAR_OPS
from sc_envs.dynamics.quaternion import (
    QUAT_IDENTITY,
    axis_angle_to_quat,
    error_quaternion,
    quat_canonical,
    quat_multiply,
    rotation_matrix_to_quat,
)
from sc_envs.envs._options import readonly_array, seed_or_none
from sc_envs.envs.multi_target_pointing.params import ENV_NAME, PointingParams
from sc_envs.scenarios.earth_observation import (
    EarthObservationPass,
    PassGeometry,
    pointing_frame,
)
from sc_envs.scenarios.pointing_schedule import (
    NodeTargets,
    PointingSchedule,
    ScheduleOptions,
    build_schedule,
    random_task,
)
from sc_envs.spacecraft import THESIS_MISMATCH_INERTIA_KG_M2

__all__ = [
    "N_OBS",
    "TIME_OBS_SCALE_S",
    "EpisodeSetup",
    "Objective",
    "PointingTask",
    "control_step",
    "default_task",
    "error_quaternion_components",
    "load_task",
    "objective_3_14",
    "observation_components",
    "pointing_error",
    "rate_error",
    "sample_episode",
    "sample_random_task",
    "seeded_random_task",
]

#: Observation: e_cur (3), e_next (3), ω / ω_bound (3), ρ_r / ρ_max (4), 5 schedule scalars.
N_OBS = 18
#: Times to the targets are observed as min(Δt / TIME_OBS_SCALE_S, 1): gaps between
#: observations in the default schedule are 2-15 s, and the first comes 21 s in.
TIME_OBS_SCALE_S = 60.0
_GAMMA_ON = ("attitude", "rate")
_RANDOM_TASK_ATTEMPTS = 20


# ---- tasks ----------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PointingTask:
    """A schedule on the node grid with the start attitude and the per-node lookup rows.

    Attributes:
        scenario: the pass (orbit, ground points), for rendering.
        schedule: the ``PointingSchedule``.
        node_targets: ``NodeTargets`` on the K nodes (q̄ canonical, q̄_s >= 0).
        n_nodes: K.
        node_step_s: Δt between nodes [s]; t_k = k Δt.
        initial_quaternion: nadir pointing frame at t = 0, body-to-inertial (4,) [-].
        obs_rows: per node k, the 13 schedule entries of the observation after node k:
            q̄ of the upcoming and the next observation (4 + 4), their times (2, scaled),
            whether node k+1 has a rate target, t_k / t_f, and the fraction of
            observations passed (K rows; see ``observation_components``).
        cost_rows: per node k: (has q target, q̄ (4), has ω target, ω̄ (3)).
        obs_table, cost_table: the same rows as float64 arrays (K, 13) and (K, 9).
    """

    scenario: EarthObservationPass
    schedule: PointingSchedule
    node_targets: NodeTargets
    n_nodes: int
    node_step_s: float
    initial_quaternion: np.ndarray
    obs_rows: tuple
    cost_rows: tuple
    obs_table: np.ndarray
    cost_table: np.ndarray

    @property
    def n_observations(self) -> int:
        return self.schedule.n_observations

    @property
    def t_final_s(self) -> float:
        return (self.n_nodes - 1) * self.node_step_s


def _lookup_tables(schedule: PointingSchedule, targets: NodeTargets, node_step_s: float):
    k_nodes = targets.q_mask.size
    nodes = np.asarray(schedule.nodes)
    n_obs = nodes.size
    quats = schedule.attitude_quat
    k = np.arange(k_nodes)
    upcoming = np.searchsorted(nodes, k, side="right")  # first observation after node k
    cur = np.minimum(upcoming, n_obs - 1)
    nxt = np.minimum(upcoming + 1, n_obs - 1)

    def time_to(idx):
        gap = np.where(upcoming < n_obs, nodes[idx] - k, 0) * node_step_s
        return np.clip(gap / TIME_OBS_SCALE_S, 0.0, 1.0)

    t_to_next = np.where(upcoming + 1 < n_obs, time_to(nxt), 0.0)
    rate_next = np.append(targets.omega_mask[1:], False).astype(np.float64)
    obs_table = np.column_stack([quats[cur], quats[nxt], time_to(cur), t_to_next, rate_next,
                                 k / (k_nodes - 1), upcoming / n_obs])
    cost_table = np.column_stack([targets.q_mask, targets.q_desired, targets.omega_mask,
                                  targets.omega_desired]).astype(np.float64)
    return obs_table, cost_table


@functools.lru_cache(maxsize=32)
def load_task(geometry: PassGeometry, options: ScheduleOptions) -> PointingTask:
    """Build (and cache: geometry and options are frozen, the result is deterministic) the
    pass, its schedule and lookup rows. Costs 0.2-0.5 s uncached (orbit propagation and
    access computation).

    Raises:
        ValueError: if the schedule has no observation.
    """
    scenario = EarthObservationPass(geometry)
    schedule = build_schedule(scenario, options)
    if schedule.n_observations == 0:
        raise ValueError(f"{ENV_NAME}: the schedule of {geometry!r} has no observation")
    targets = schedule.node_targets(geometry.n_nodes)
    targets = NodeTargets(*(readonly_array(a) for a in dataclasses.astuple(targets)))
    r0, v0 = scenario.r_eci_m[0], scenario.v_eci_m_s[0]
    nadir = r0 * (1.0 - geometry.altitude_m / np.linalg.norm(r0))
    q0 = rotation_matrix_to_quat(pointing_frame(r0, v0, nadir))
    obs_table, cost_table = _lookup_tables(schedule, targets, geometry.node_step_s)
    return PointingTask(
        scenario=scenario, schedule=schedule, node_targets=targets, n_nodes=geometry.n_nodes,
        node_step_s=float(geometry.node_step_s), initial_quaternion=readonly_array(q0),
        obs_rows=tuple(tuple(row) for row in obs_table.tolist()),
        cost_rows=tuple(tuple(row) for row in cost_table.tolist()),
        obs_table=readonly_array(obs_table), cost_table=readonly_array(cost_table))


def default_task() -> PointingTask:
    """The default pass (``PassGeometry()``) with the default schedule (cached)."""
    return load_task(PassGeometry(), ScheduleOptions())


def sample_random_task(rng: np.random.Generator) -> PointingTask:
    """``random_task(rng)`` until its schedule has an observation (at most 20 draws).

    Raises:
        RuntimeError: if 20 draws in a row give empty schedules.
    """
    for _ in range(_RANDOM_TASK_ATTEMPTS):
        geometry, options = random_task(rng)
        try:
            return load_task(geometry, options)
        except ValueError:
            continue
    raise RuntimeError(f"{ENV_NAME}: {_RANDOM_TASK_ATTEMPTS} random tasks without observation")


def seeded_random_task(seed: int) -> PointingTask:
    """The random task of seed ``seed``: exactly the task that
    ``gym.make("sc_envs/MultiTargetPointing-v0", task="random").reset(seed=seed)`` draws
    (also ``reset(seed=seed, options={"task": "random"})`` of any env of this id, and
    sub-environment i of ``MultiTargetPointingVectorEnv(n, task="random")`` after
    ``reset(seed=seed - i)``), as a pure function of the seed.

    The env's reset seeds Gymnasium's generator (``gymnasium.utils.seeding.np_random``) and
    draws the task first (``sample_episode``), through ``sample_random_task``; this function
    does the same, so the two cannot drift apart. The episode's start attitude error,
    inertia and disturbance are drawn after the task and do not change it.

    Args:
        seed: integer >= 0.

    Returns:
        The ``PointingTask`` (schedule, node targets, start attitude; cached per task).

    Raises:
        ValueError: if ``seed`` is not an integer >= 0.
    """
    if seed is None:
        raise ValueError(f"{ENV_NAME}: seeded_random_task needs an integer seed >= 0, got None")
    rng, _ = seeding.np_random(seed_or_none(ENV_NAME, seed))
    return sample_random_task(rng)


class EpisodeSetup(NamedTuple):
    """What one reset draws (in this order from the generator): the task, the start, the
    true inertia and the disturbance."""

    task: PointingTask
    initial_state: list  # 11 floats [q, ω, ρ_r]
    true_inertia_kg_m2: np.ndarray | None  # None: the nominal inertia
    disturbance_Nm: tuple | None  # (3,) body torque, or None


def sample_episode(rng: np.random.Generator, params: PointingParams, task: str,
                   attitude_error_deg: float) -> EpisodeSetup:
    """Draw an episode from ``rng``, in this order and only what is random: the task
    (``task == "random"``), the axis of the start-attitude error (angle > 0), the inertia
    perturbation (relative ``inertia_mismatch``) and the disturbance direction."""
    pointing_task = sample_random_task(rng) if task == "random" else default_task()
    q0 = np.asarray(pointing_task.initial_quaternion)
    if attitude_error_deg > 0.0:
        axis = rng.standard_normal(3)
        dq = axis_angle_to_quat(axis / np.linalg.norm(axis), math.radians(attitude_error_deg))
        q0 = quat_multiply(q0, dq)  # a rotation about a body axis
    inertia = None
    if params.inertia_mismatch == "thesis":
        inertia = THESIS_MISMATCH_INERTIA_KG_M2
    elif isinstance(params.inertia_mismatch, float) and params.inertia_mismatch > 0:
        a = rng.standard_normal((3, 3))
        sym = a + a.T
        sym /= np.abs(np.linalg.eigvalsh(sym)).max()
        nominal = np.asarray(params.vehicle.inertia_kg_m2)
        inertia = nominal + params.inertia_mismatch * np.linalg.norm(nominal, 2) * sym
        inertia = 0.5 * (inertia + inertia.T)
    disturbance = None
    if params.has_disturbance:
        torque = np.zeros(3)
        if params.disturbance_torque_Nm is not None:
            torque += params.disturbance_torque_Nm
        if params.disturbance_torque_random_Nm > 0:
            d = rng.standard_normal(3)
            torque += params.disturbance_torque_random_Nm * d / np.linalg.norm(d)
        disturbance = tuple(torque.tolist())
    state = [*q0.tolist(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    return EpisodeSetup(pointing_task, state, inertia, disturbance)


# ---- transition -----------------------------------------------------------------------------

def control_step(state, torque_cmd, c, disturbance=None, ops=SCALAR_OPS):
    """One 1 s control step with the commanded wheel torques held and a constant body
    disturbance τ_ext: ``gyrostat.control_step`` (RK4 sub-steps of (2.71), wheel
    momentum saturation per sub-step, exact ADCS energy (B.38)-(B.39)).

    Args:
        state: 11 components [q, ω, ρ_r] (floats or (n,) arrays) [-, rad/s, N m s].
        torque_cmd: 4 commanded torques, |τ_c| <= τ_max [N m].
        c: ``PointingParams.coefficients()`` of the simulated (true) vehicle.
        disturbance: 3 components of τ_ext [N m], or None for none.
        ops: ``SCALAR_OPS`` for floats, ``ARRAY_OPS`` for arrays.

    Returns:
        (next state components (list of 11), ADCS energy over the step [J]).
    """
    return gyrostat.control_step(state, torque_cmd, c, ops, torque_ext=disturbance)


# ---- observation and objective terms --------------------------------------------------------

def error_quaternion_components(q, qd):
    """q_e = q̄^+ ⊗ q (2.60), (2.65) in components, sign-fixed so that q_e,s >= 0."""
    q1, q2, q3, q4 = q
    p1, p2, p3, p4 = qd
    e1 = p4 * q1 - q4 * p1 - (p2 * q3 - p3 * q2)
    e2 = p4 * q2 - q4 * p2 - (p3 * q1 - p1 * q3)
    e3 = p4 * q3 - q4 * p3 - (p1 * q2 - p2 * q1)
    e4 = p4 * q4 + p1 * q1 + p2 * q2 + p3 * q3
    sign = (e4 >= 0.0) * 2.0 - 1.0
    return sign * e1, sign * e2, sign * e3, sign * e4


def pointing_error(state, qd, ops=SCALAR_OPS):
    """e_q = ||q̄^+ ⊗ q - q^I||_2 of (3.14), (3.29), sign-invariant (q_e,s >= 0) [-]."""
    e1, e2, e3, e4 = error_quaternion_components(state[:4], qd)
    e4m = e4 - 1.0
    return ops.sqrt(e1 * e1 + e2 * e2 + e3 * e3 + e4m * e4m)


def rate_error(state, wd, ops=SCALAR_OPS):
    """e_ω = ||ω - ω̄||_2 of (3.14), (3.31) [rad/s]."""
    w1, w2, w3 = state[4] - wd[0], state[5] - wd[1], state[6] - wd[2]
    return ops.sqrt(w1 * w1 + w2 * w2 + w3 * w3)


def observation_components(state, row, rate_scale_inv, rho_max_inv, ops=SCALAR_OPS) -> list:
    """The 18 observation entries before the float32 cast (see the env's table).

    Args:
        state: 11 state components.
        row: the task's ``obs_rows[k]`` (or ``obs_table`` columns) at the current node.
        rate_scale_inv: 1 / ω_bound per axis (3) [s/rad]; rho_max_inv: 1 / ρ_max [1/(N m s)].
    """
    e_cur = error_quaternion_components(state[:4], row[0:4])
    e_nxt = error_quaternion_components(state[:4], row[4:8])
    clip = ops.clip
    s1, s2, s3 = rate_scale_inv
    return [
        e_cur[0], e_cur[1], e_cur[2], e_nxt[0], e_nxt[1], e_nxt[2],
        clip(state[4] * s1, -1.0, 1.0), clip(state[5] * s2, -1.0, 1.0),
        clip(state[6] * s3, -1.0, 1.0),
        state[7] * rho_max_inv, state[8] * rho_max_inv, state[9] * rho_max_inv,
        state[10] * rho_max_inv, *row[8:13],
    ]


class Objective(NamedTuple):
    """(3.14) and its terms, designer units (module docstring)."""

    total: float
    attitude: float  # w_q Σ_{k∈𝕂_q} e_q,k
    rate: float  # w_ω Σ_{k∈𝕂_ω} e_ω,k
    effort: float  # ρ ∫ ||τ_r / τ_r0||² dt / s_0


def objective_3_14(t, x, u, node_targets: NodeTargets, gamma: float = 1e5, rho: float = 1.0,
                   *, gamma_on: str = "attitude", torque_unit_Nm: float = 110.0) -> Objective:
    """The multi-target pointing objective (3.14) of a trajectory on the node grid.

    J = w_q Σ_{k∈𝕂_q} ||q̄_k^+ ⊗ q_k - q^I|| + w_ω Σ_{k∈𝕂_ω} ||ω_k - ω̄_k|| + ρ ∫ ||τ̄_r||² dt,
    with (w_q, w_ω) = (γ, 1) for ``gamma_on="attitude"``, (1, γ) for "rate", τ̄_r = τ_r /
    τ_r0 and t in units of s_0 = 1 s. The quaternion error is sign-invariant (q_e,s >= 0).

    Args:
        t: node times (K,) [s].
        x: states [q, ω, ρ_r] at the nodes (K, 11) [-, rad/s, N m s].
        u: wheel torques [N m]: (K, 4) node values of a first-order hold, integrated by the
            trapezoid rule (3.23)-(3.24); or (K-1, 4) zero-order-hold values per interval
            (the env's actions × τ_max), integrated exactly.
        node_targets: desired q̄, ω̄ and masks 𝕂_q, 𝕂_ω on the K nodes.
        gamma, rho: γ, ρ of (3.14) (Table 3.2: 1e5, 1).
        gamma_on: "attitude" or "rate" (see ``PointingParams``).
        torque_unit_Nm: τ_r0 = m r_0² / s_0² (2.90) [N m] (Table 3.1: 110).

    Returns:
        ``Objective(total, attitude, rate, effort)``.
    """
    if gamma_on not in _GAMMA_ON:
        raise ValueError(f"objective_3_14: gamma_on must be one of {_GAMMA_ON}, got {gamma_on!r}")
    t, x, u = (np.asarray(a, dtype=np.float64) for a in (t, x, u))
    k_nodes = t.size
    if x.shape != (k_nodes, N_STATE) or u.ndim != 2 or u.shape[0] not in (k_nodes, k_nodes - 1):
        raise ValueError(f"objective_3_14: need t (K,), x (K, {N_STATE}), u (K or K-1, n_r); "
                         f"got {t.shape}, {x.shape}, {u.shape}")
    w_q, w_w = (gamma, 1.0) if gamma_on == "attitude" else (1.0, gamma)
    q_mask = np.asarray(node_targets.q_mask, dtype=bool)
    w_mask = np.asarray(node_targets.omega_mask, dtype=bool)
    q_e = quat_canonical(error_quaternion(np.asarray(node_targets.q_desired)[q_mask],
                                          x[q_mask, :4]))
    attitude = w_q * float(np.linalg.norm(q_e - QUAT_IDENTITY, axis=1).sum())
    omega_err = x[w_mask, 4:7] - np.asarray(node_targets.omega_desired)[w_mask]
    rate = w_w * float(np.linalg.norm(omega_err, axis=1).sum())
    sq = np.sum((u / torque_unit_Nm) ** 2, axis=1)
    dt = np.diff(t)
    integral = np.sum(dt * sq) if u.shape[0] == k_nodes - 1 else np.sum(
        0.5 * dt * (sq[1:] + sq[:-1]))
    effort = rho * float(integral)
    return Objective(attitude + rate + effort, attitude, rate, effort)

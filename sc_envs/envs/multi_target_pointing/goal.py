"""Goal-conditioned observation and episode end of ``sc_envs/MultiTargetPointing-v1``: the
next K scheduled observations (thesis Sec. 3.3, the schedule {t_k, q̄(t_k), ω̄(t_k)} of
(3.14)) as the spacecraft sees them, on the v0 task (``multi_target_pointing.core``).

Per node n of a task, ``goal_table(task, K)`` holds, for the j-th observation after node n
(j = 1..K): its attitude q̄_j (4), its boresight direction b_j = R(q̄_j) e_z in the inertial
frame (3, the unit line of sight to its ground point at its node; ``pointing_frame``), the
time to it (t_j - t_n) / ``TIME_OBS_SCALE_S`` clipped to [0, 1], and a flag that it exists;
then v0's rate-target flag of node n+1, t_n / t_f, the fraction of the observations passed,
and a flag that none is left. Observations are the rows' functions of the state
(``goal_observation_components``), on floats (one env) or (n,) arrays (the vector env) with
the same operations in the same order, as the v0 core.

Each target's window is its three rate nodes (ω̄ = 0 at t_j - Δt, t_j, t_j + Δt; Sec. 3.3),
so the time to t_j fixes it: it opens 1 s before, closes 1 s after. The task ends when the
last window closes: ``end_node`` is the last node with an attitude or rate target (no term
of (3.14) but the effort is left after it, and the terminal state (3.22) is free).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sc_envs.dynamics.gyrostat import SCALAR_OPS
from sc_envs.dynamics.quaternion import QUAT_IDENTITY
from sc_envs.envs._options import readonly_array
from sc_envs.envs.multi_target_pointing.core import (
    TIME_OBS_SCALE_S,
    PointingTask,
    error_quaternion_components,
)

__all__ = [
    "TARGET_COLUMNS",
    "GoalTable",
    "body_vector",
    "goal_observation_bounds",
    "goal_observation_components",
    "goal_observation_size",
    "goal_table",
]

#: Columns of one target in a ``GoalTable`` row: q̄ (4), b (3), time (1), exists (1).
TARGET_COLUMNS = 9
#: Observation entries of the first target and the shared ones (see ``goal_observation_size``).
_N_HEAD = 18
#: Entries of each further target: q_e,v (3), b in the body frame (3), time (1), exists (1).
_N_PER_TARGET = 8


def goal_observation_size(k: int) -> int:
    """Length of v1's observation with K observed targets: 18 + 8 (K - 1)."""
    return _N_HEAD + _N_PER_TARGET * (k - 1)


def goal_observation_bounds(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32: q_e,v, body-frame directions, rates and momenta in [-1, 1];
    times and flags in [0, 1]."""
    low = -np.ones(goal_observation_size(k), dtype=np.float32)
    low[13:_N_HEAD] = 0.0
    for j in range(1, k):
        start = _N_HEAD + _N_PER_TARGET * (j - 1)
        low[start + 6:start + 8] = 0.0
    return low, np.ones_like(low)


@dataclass(frozen=True, eq=False)
class GoalTable:
    """The per-node rows of one task for K observed targets (module docstring).

    Attributes:
        k: K.
        rows: per node, the 9 K + 4 entries as a tuple of floats (the single env).
        table: the same as a read-only float64 array (n_nodes, 9 K + 4) (the vector env).
        end_node: the last node with an attitude or rate target; the episode ends there.
    """

    k: int
    rows: tuple
    table: np.ndarray
    end_node: int


@functools.lru_cache(maxsize=32)
def goal_table(task: PointingTask, k: int) -> GoalTable:
    """``GoalTable`` of ``task`` for K observed targets (cached per task object and K)."""
    nodes = np.asarray(task.schedule.nodes)
    n_obs, n_nodes = nodes.size, task.n_nodes
    quats = task.schedule.attitude_quat
    sight = np.asarray(task.schedule.attitude_matrix)[:, :, 2]
    node = np.arange(n_nodes)
    upcoming = np.searchsorted(nodes, node, side="right")
    columns = []
    for j in range(k):
        index = upcoming + j
        exists = index < n_obs
        safe = np.minimum(index, n_obs - 1)
        time = np.clip((nodes[safe] - node) * task.node_step_s / TIME_OBS_SCALE_S, 0.0, 1.0)
        columns += [np.where(exists[:, None], quats[safe], QUAT_IDENTITY),
                    np.where(exists[:, None], sight[safe], 0.0),
                    np.where(exists, time, 0.0), exists]
    v0_rows = np.asarray(task.obs_table)
    columns += [v0_rows[:, 10:13], upcoming >= n_obs]
    table = np.column_stack(columns).astype(np.float64)
    targets = task.node_targets
    end_node = int(np.flatnonzero(np.asarray(targets.q_mask) | np.asarray(targets.omega_mask))[-1])
    return GoalTable(k=k, rows=tuple(tuple(row) for row in table.tolist()),
                     table=readonly_array(table), end_node=end_node)


def body_vector(q, v):
    """v_B = R(q)^T v of an inertial vector, q body-to-inertial (2.68) scalar-last:
    v_B = (q_s² - |q_v|²) v + 2 (q_v·v) q_v - 2 q_s (q_v × v), in components."""
    q1, q2, q3, q4 = q
    v1, v2, v3 = v
    scale = q4 * q4 - (q1 * q1 + q2 * q2 + q3 * q3)
    dot2 = 2.0 * (q1 * v1 + q2 * v2 + q3 * v3)
    c1, c2, c3 = q2 * v3 - q3 * v2, q3 * v1 - q1 * v3, q1 * v2 - q2 * v1
    s2 = 2.0 * q4
    return (scale * v1 + dot2 * q1 - s2 * c1, scale * v2 + dot2 * q2 - s2 * c2,
            scale * v3 + dot2 * q3 - s2 * c3)


def _target_entries(q, row, j: int) -> list:
    """q_e,v (zero when the target does not exist), b_B, time, exists of target j."""
    base = TARGET_COLUMNS * j
    exists = row[base + 8]
    e1, e2, e3, _ = error_quaternion_components(q, row[base:base + 4])
    b1, b2, b3 = body_vector(q, row[base + 4:base + 7])
    return [exists * e1, exists * e2, exists * e3, b1, b2, b3, row[base + 7], exists]


def goal_observation_components(state, row, k: int, rate_scale_inv, rho_max_inv,
                                ops=SCALAR_OPS) -> list:
    """v1's observation entries before the float32 cast (the env's table).

    Args:
        state: 11 state components [q, ω, ρ_r] (floats or (n,) arrays).
        row: the ``GoalTable`` row of the current node (``rows[n]``, or ``table`` columns).
        k: K; rate_scale_inv: 1 / ω_bound per axis (3) [s/rad]; rho_max_inv: 1 / ρ_max
            [1/(N m s)]; ops: ``SCALAR_OPS`` or ``ARRAY_OPS``.
    """
    q = state[:4]
    first = _target_entries(q, row, 0)
    clip = ops.clip
    s1, s2, s3 = rate_scale_inv
    shared = TARGET_COLUMNS * k
    components = [
        *first[:6],
        clip(state[4] * s1, -1.0, 1.0), clip(state[5] * s2, -1.0, 1.0),
        clip(state[6] * s3, -1.0, 1.0),
        state[7] * rho_max_inv, state[8] * rho_max_inv, state[9] * rho_max_inv,
        state[10] * rho_max_inv, first[6], *row[shared:shared + 4],
    ]
    for j in range(1, k):
        components += _target_entries(q, row, j)
    return components

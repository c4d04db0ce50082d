"""Instances of the multi-target pointing OCP (Sec. 3.3) and what a solve gives back: tasks,
the seeded random task of ``MultiTargetPointing-v0``, the schedule metrics (3.29)-(3.32) and
``PointingResult``.

A ``PointingTask`` is what the planner needs: node targets, initial state and t_f. It comes
from a schedule on a scenario's node grid (``task_from_schedule``, the thesis' default pass),
from an environment's reset, or from ``random_pointing_task(seed)``: the task that
``gym.make("sc_envs/MultiTargetPointing-v0", task="random").reset(seed=seed)`` draws.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from baselines.control.tracking import tracking_metrics
from sc_envs.dynamics.attitude import OMEGA_SLICE
from sc_envs.dynamics.quaternion import rotation_matrix_to_quat
from sc_envs.scenarios.earth_observation import EarthObservationPass, pointing_frame
from sc_envs.scenarios.pointing_schedule import NodeTargets, PointingSchedule
from sc_envs.spacecraft import AgileImager

if TYPE_CHECKING:
    from baselines.scp.results import SCPResult

__all__ = ["PointingResult", "PointingTask", "RandomPointingTask", "nadir_attitude_quat",
           "random_pointing_task", "schedule_metrics", "task_from_schedule"]


def nadir_attitude_quat(scenario: EarthObservationPass, node: int = 0) -> np.ndarray:
    """Pointing attitude at the sub-satellite point at a node, scalar-last quaternion (4,)."""
    r, v = scenario.r_eci_m[node], scenario.v_eci_m_s[node]
    nadir = r * (1.0 - scenario.geometry.altitude_m / np.linalg.norm(r))
    return rotation_matrix_to_quat(pointing_frame(r, v, nadir))


@dataclass(frozen=True, eq=False)
class PointingTask:
    """One instance of the OCP: targets on the node grid, initial state and final time.

    Attributes:
        targets: ``NodeTargets`` on K nodes (q̄ sign-aligned by ``PointingTask.aligned``).
        x_initial: initial state [q, ω, ρ_r], shape (7 + n_r,) [-, rad/s, N m s].
        t_f_s: fixed final time t_f [s]; nodes are t_k = k t_f / (K-1).
    """

    targets: NodeTargets
    x_initial: np.ndarray
    t_f_s: float

    @property
    def nodes(self) -> int:
        return int(self.targets.q_mask.size)

    @classmethod
    def aligned(cls, targets: NodeTargets, x_initial, t_f_s: float) -> PointingTask:
        """Validate and sign-align each q̄_k (k ∈ 𝕂_q) with the previous target (q_initial
        first), so that slerp and the penalty take the short way between targets."""
        x_initial = np.asarray(x_initial, dtype=np.float64)
        q_des = np.array(targets.q_desired, dtype=np.float64)
        q_mask = np.asarray(targets.q_mask, dtype=bool)
        n_nodes = q_mask.size
        if n_nodes < 3 or q_des.shape != (n_nodes, 4):
            raise ValueError(f"PointingTask: q_desired must be (K, 4) with K >= 3, "
                             f"got {q_des.shape}")
        w_mask = np.asarray(targets.omega_mask, dtype=bool)
        w_des = np.asarray(targets.omega_desired, dtype=np.float64)
        if w_mask.shape != (n_nodes,) or w_des.shape != (n_nodes, 3):
            raise ValueError("PointingTask: omega_mask (K,) and omega_desired (K, 3) must "
                             "match q_mask")
        if not (np.isfinite(t_f_s) and t_f_s > 0):
            raise ValueError(f"PointingTask: t_f_s must be positive, got {t_f_s!r}")
        if x_initial.ndim != 1 or x_initial.size < 8:
            raise ValueError(f"PointingTask: x_initial must be [q, ω, ρ_r], "
                             f"got shape {x_initial.shape}")
        prev = x_initial[:4]
        for k in np.flatnonzero(q_mask):
            if q_des[k] @ prev < 0:
                q_des[k] = -q_des[k]
            prev = q_des[k]
        return cls(NodeTargets(q_des, q_mask, w_des, w_mask), x_initial, float(t_f_s))

    def first_nodes(self, nodes: int) -> PointingTask:
        """The same task on its first ``nodes`` nodes (same node spacing, shorter t_f).

        Raises:
            ValueError: unless 3 <= nodes <= K.
        """
        if not 3 <= int(nodes) <= self.nodes:
            raise ValueError(f"PointingTask.first_nodes: nodes must be in [3, {self.nodes}], "
                             f"got {nodes!r}")
        n = int(nodes)
        targets = NodeTargets(*(np.asarray(a)[:n] for a in dataclasses.astuple(self.targets)))
        return PointingTask(targets, self.x_initial, self.t_f_s * (n - 1) / (self.nodes - 1))


def task_from_schedule(scenario: EarthObservationPass, schedule: PointingSchedule,
                       vehicle: AgileImager, horizon_nodes: int | None = None) -> PointingTask:
    """The task of a schedule on the scenario's node grid (1 node a second by default).

    Starts at rest at the nadir attitude of t_0 with zero wheel momenta. ``horizon_nodes``
    keeps only the first nodes (a shorter problem with the same targets), else all of them.
    """
    n_nodes = scenario.geometry.n_nodes
    horizon = n_nodes if horizon_nodes is None else int(horizon_nodes)
    if not 3 <= horizon <= n_nodes:
        raise ValueError(f"task_from_schedule: horizon_nodes must be in [3, {n_nodes}], "
                         f"got {horizon_nodes!r}")
    full = schedule.node_targets(n_nodes)
    targets = NodeTargets(*(np.asarray(a)[:horizon] for a in dataclasses.astuple(full)))
    x0 = np.zeros(7 + vehicle.n_wheels)
    x0[:4] = nadir_attitude_quat(scenario)
    return PointingTask.aligned(targets, x0, float(scenario.t_s[horizon - 1]))


def schedule_metrics(x, targets: NodeTargets) -> dict[str, float]:
    """Errors against the schedule, implements (3.29)-(3.32) / (B.40)-(B.43).

    q_e^max, q_e^avg over the observation nodes 𝕂_q (sign-invariant, as ``tracking_metrics``);
    ω_e^max, ω_e^avg over the rate-target nodes 𝕂_ω (at and next to each observation, where
    the schedule defines ω̄) [rad/s], and over 𝕂_q alone (``*_obs`` keys).
    """
    x = np.asarray(x, dtype=np.float64)
    x_des = np.array(x)
    x_des[:, :4] = targets.q_desired
    x_des[:, OMEGA_SLICE] = targets.omega_desired
    at_obs = tracking_metrics(x, x_des, targets.q_mask)
    at_rate = tracking_metrics(x, x_des, targets.omega_mask)
    return {"q_err_max": at_obs["q_err_max"], "q_err_avg": at_obs["q_err_avg"],
            "omega_err_max": at_rate["omega_err_max"], "omega_err_avg": at_rate["omega_err_avg"],
            "omega_err_max_obs": at_obs["omega_err_max"],
            "omega_err_avg_obs": at_obs["omega_err_avg"]}


@dataclass(frozen=True, eq=False)
class RandomPointingTask:
    """A seeded random task of ``MultiTargetPointing-v0``: the planner's ``task`` with the
    ``scenario`` (pass geometry) and ``schedule`` it was built from."""

    task: PointingTask
    scenario: EarthObservationPass
    schedule: PointingSchedule


def random_pointing_task(seed: int, vehicle: AgileImager | None = None) -> RandomPointingTask:
    """The task ``MultiTargetPointing-v0`` with ``task="random"`` draws at ``reset(seed=seed)``
    (``seeded_random_task``: random regions, points per region and crossing time), as the
    planner's ``PointingTask``: at rest at the nadir attitude of t_0 with zero wheel momenta
    (the env without an initial attitude error).

    Raises:
        ValueError: for a negative or non-integer seed (from ``seeded_random_task``).
    """
    from sc_envs.envs.multi_target_pointing.core import seeded_random_task

    vehicle = vehicle or AgileImager()
    drawn = seeded_random_task(seed)
    x0 = np.zeros(7 + vehicle.n_wheels)
    x0[:4] = drawn.initial_quaternion
    t_f = (drawn.n_nodes - 1) * drawn.node_step_s
    task = PointingTask.aligned(drawn.node_targets, x0, t_f)
    return RandomPointingTask(task, drawn.scenario, drawn.schedule)


@dataclass
class PointingResult:
    """A solved pointing OCP: the engine's result, the instance and its metrics.

    Attributes:
        scp: ``SCPResult`` (status, history, trajectory t [s], x, u [SI], max_defect).
        task: the solved ``PointingTask``.
        schedule: the ``PointingSchedule`` it came from, or None for an explicit task.
        scenario: the ``EarthObservationPass``, or None.
        metrics: ``schedule_metrics`` of the planned trajectory (empty if no trajectory).
        energy_J: ADCS energy (B.39), trapezoid over the nodes [J].
        peak_power_W: largest node value of the ADCS power (B.38) [W].
    """

    scp: SCPResult
    task: PointingTask
    schedule: PointingSchedule | None
    scenario: EarthObservationPass | None
    metrics: dict
    energy_J: float
    peak_power_W: float

    @property
    def converged(self) -> bool:
        return self.scp.converged

    @property
    def t(self) -> np.ndarray | None:
        return self.scp.t

    @property
    def x(self) -> np.ndarray | None:
        return self.scp.x

    @property
    def u(self) -> np.ndarray | None:
        return self.scp.u

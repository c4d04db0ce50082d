"""Heuristic multi-target pointing scheduler (thesis Sec. 3.3 guidelines, Fig. 3.13).

The guidelines, as implemented:

1. Regions are visited in order of first access (the first accessible region first).
2. A region is finished before the next is started; no return to a finished region.
3. Inside a region the points are swept in a serpentine ("whiskbroom") pattern over evenly
   spaced grid rows; the sweep starts at the grid edge that becomes accessible first.
4. A fixed number of points per region (default 33 = 3 rows of 11).
5. Consecutive observations are separated by at least the minimum slew time between their
   pointing attitudes (from a slew time model) plus a settling margin, and by at least
   ``min_gap_nodes`` nodes, so that the desired rate can be zero at and next to each
   observation node.
6. A region whose points cannot all be observed in the window is skipped whole (the
   thesis omits one region for the same reason).

Observations fall on schedule nodes (1 s apart by default), as in the thesis' K = 601.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics.quaternion import QUAT_IDENTITY, rotation_matrix_to_quat
from sc_envs.scenarios.earth_observation import (
    GANGES_BRAHMAPUTRA_CITIES,
    EarthObservationPass,
    PassGeometry,
    pointing_frame,
)

__all__ = [
    "THESIS_TABLE_3_4",
    "NodeTargets",
    "PointingSchedule",
    "PowerLawSlewModel",
    "ScheduleOptions",
    "build_schedule",
    "random_task",
    "rotation_angle_rad",
]

#: Table 3.4 minimum-time model T = a theta^b [s, theta in rad] about the principal axes.
THESIS_TABLE_3_4 = {"x": (14.4371, 0.5000), "y": (14.4371, 0.5000), "z": (19.7292, 0.5033)}


@dataclass(frozen=True)
class PowerLawSlewModel:
    """Minimum rest-to-rest slew time T = a theta^b [s] for a rotation angle theta [rad].

    The default is the slowest principal axis of Table 3.4 (body z), a conservative bound
    for any eigenaxis of the Table 3.1 vehicle's principal axes.
    """

    a: float = THESIS_TABLE_3_4["z"][0]
    b: float = THESIS_TABLE_3_4["z"][1]

    def __call__(self, angle_rad) -> np.ndarray:
        return self.a * np.power(np.abs(np.asarray(angle_rad, float)), self.b)


def rotation_angle_rad(rot_a, rot_b) -> np.ndarray:
    """Angle of the rotation taking attitude ``rot_a`` to ``rot_b`` (rotation matrices) [rad]."""
    cos = (np.einsum("...ij,...ij->...", rot_a, rot_b) - 1.0) / 2.0
    return np.arccos(np.clip(cos, -1.0, 1.0))


@dataclass(frozen=True)
class ScheduleOptions:
    """Scheduler settings.

    Attributes:
        points_per_region: observations per region (thesis: 33).
        settle_s: margin added to every slew time [s].
        min_gap_nodes: least number of nodes between consecutive observations.
        slew_time_s: slew time model, angle [rad] -> minimum time [s].
        region_order: explicit region indices to try in order; ``None`` = by first access.
    """

    points_per_region: int = 33
    settle_s: float = 0.0
    min_gap_nodes: int = 2
    slew_time_s: Callable[[np.ndarray], np.ndarray] = PowerLawSlewModel()
    region_order: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if int(self.points_per_region) != self.points_per_region or self.points_per_region < 1:
            raise ValueError(
                f"ScheduleOptions.points_per_region must be a positive integer, "
                f"got {self.points_per_region!r}"
            )
        if not self.settle_s >= 0:
            raise ValueError(
                f"ScheduleOptions.settle_s must be non-negative, got {self.settle_s!r}"
            )
        if int(self.min_gap_nodes) != self.min_gap_nodes or self.min_gap_nodes < 1:
            raise ValueError(
                f"ScheduleOptions.min_gap_nodes must be a positive integer, "
                f"got {self.min_gap_nodes!r}"
            )


@dataclass(frozen=True)
class PointingSchedule:
    """A pointing schedule: one row per observation, in time order.

    Attributes:
        nodes: schedule node index of each observation (n_obs,).
        t_s: observation times [s] (n_obs,).
        region: region index of each observation (n_obs,).
        grid_index: (row, col) of each observed grid point, shape (n_obs, 2).
        attitude_matrix: desired body-to-inertial attitude at each observation (n_obs, 3, 3).
        regions_visited: region indices in visiting order.
    """

    nodes: np.ndarray
    t_s: np.ndarray
    region: np.ndarray
    grid_index: np.ndarray
    attitude_matrix: np.ndarray
    regions_visited: tuple[int, ...]

    @property
    def n_observations(self) -> int:
        return int(self.nodes.size)

    @property
    def attitude_quat(self) -> np.ndarray:
        """Desired attitudes as canonical scalar-last quaternions (n_obs, 4)."""
        return rotation_matrix_to_quat(self.attitude_matrix)

    def node_targets(self, n_nodes: int) -> NodeTargets:
        """Per-node desired attitude and rate, the schedule {t_k, q_bar, w_bar} of (3.14).

        The desired rate is zero at and next to each observation node (thesis Sec. 3.3:
        w_bar(t_{k-1}) = w_bar(t_k) = w_bar(t_{k+1}) = 0), to limit motion blur.
        """
        q_des = np.tile(QUAT_IDENTITY, (n_nodes, 1))
        q_mask = np.zeros(n_nodes, dtype=bool)
        q_des[self.nodes] = self.attitude_quat
        q_mask[self.nodes] = True
        omega_mask = np.zeros(n_nodes, dtype=bool)
        for offset in (-1, 0, 1):
            idx = self.nodes + offset
            omega_mask[idx[(idx >= 0) & (idx < n_nodes)]] = True
        return NodeTargets(q_des, q_mask, np.zeros((n_nodes, 3)), omega_mask)


@dataclass(frozen=True)
class NodeTargets:
    """Desired states on the schedule's node grid.

    Attributes:
        q_desired: desired attitude at each node (K, 4); meaningful where ``q_mask``.
        q_mask: nodes with an attitude target, the set K of (3.14) (K,).
        omega_desired: desired body rate (K, 3) [rad/s]; meaningful where ``omega_mask``.
        omega_mask: nodes with a rate target (K,).
    """

    q_desired: np.ndarray
    q_mask: np.ndarray
    omega_desired: np.ndarray
    omega_mask: np.ndarray


def _sweep_order(
    grid_size: int, n_points: int, first_row_is_north: bool, first_col_is_east: bool
) -> list[tuple[int, int]]:
    """Serpentine over ceil(n/G) evenly spaced rows, starting at the given corner."""
    n_rows = min(grid_size, math.ceil(n_points / grid_size))
    rows = np.unique(np.round(np.linspace(0, grid_size - 1, n_rows)).astype(int))
    if first_row_is_north:
        rows = rows[::-1]
    order: list[tuple[int, int]] = []
    cols = np.arange(grid_size)
    if first_col_is_east:
        cols = cols[::-1]
    for k, row in enumerate(rows):
        for col in cols if k % 2 == 0 else cols[::-1]:
            order.append((int(row), int(col)))
    return order[:n_points]


def _first_access_node(access_region: np.ndarray) -> np.ndarray:
    """First node each grid point is accessible (K if never), shape (G, G)."""
    k = access_region.shape[0]
    any_access = access_region.any(axis=0)
    return np.where(any_access, access_region.argmax(axis=0), k)


def build_schedule(
    scenario: EarthObservationPass,
    options: ScheduleOptions | None = None,
    initial_attitude: np.ndarray | None = None,
) -> PointingSchedule:
    """Greedy schedule following the thesis' guidelines (module docstring).

    Args:
        scenario: the pass (satellite states, ground points, access).
        options: scheduler settings.
        initial_attitude: body-to-inertial attitude at t = 0 (3x3); default: the pointing
            frame at the sub-satellite point (nadir) at t = 0.

    Returns:
        The schedule; empty if no region can be completed.
    """
    opts = options or ScheduleOptions()
    geom = scenario.geometry
    access, r, v = scenario.access, scenario.r_eci_m, scenario.v_eci_m_s
    n_nodes, n_regions, grid = access.shape[0], access.shape[1], access.shape[2]
    dt = geom.node_step_s
    if initial_attitude is None:
        initial_attitude = pointing_frame(
            r[0], v[0], r[0] * (1 - geom.altitude_m / np.linalg.norm(r[0]))
        )

    first_access = [_first_access_node(access[:, i]) for i in range(n_regions)]
    if opts.region_order is None:
        order = sorted(range(n_regions), key=lambda i: first_access[i].min())
    else:
        order = list(opts.region_order)
    points_eci = scenario.points_eci_m(np.arange(n_nodes))  # (K, R, G, G, 3)

    rows: list[tuple[int, int, int, int, np.ndarray]] = []
    visited: list[int] = []
    last_node, last_attitude = 0, np.asarray(initial_attitude, float)
    for reg in order:
        fa = first_access[reg]
        if fa.min() >= n_nodes:
            continue
        row0, col0 = np.unravel_index(np.argmin(fa), fa.shape)
        sweep = _sweep_order(grid, opts.points_per_region, row0 >= grid / 2, col0 >= grid / 2)
        planned, node, attitude = [], last_node, last_attitude
        for row, col in sweep:
            node = _earliest_node(
                node,
                attitude,
                access[:, reg, row, col],
                r,
                v,
                points_eci[:, reg, row, col],
                opts,
                dt,
                first=not rows and not planned,
            )
            if node is None:
                break
            attitude = pointing_frame(r[node], v[node], points_eci[node, reg, row, col])
            planned.append((node, reg, row, col, attitude))
        if len(planned) == len(sweep):
            rows.extend(planned)
            visited.append(reg)
            last_node, last_attitude = planned[-1][0], planned[-1][4]

    nodes = np.array([p[0] for p in rows], dtype=int)
    return PointingSchedule(
        nodes=nodes,
        t_s=scenario.t_s[nodes] if nodes.size else np.zeros(0),
        region=np.array([p[1] for p in rows], dtype=int),
        grid_index=np.array([(p[2], p[3]) for p in rows], dtype=int).reshape(-1, 2),
        attitude_matrix=np.array([p[4] for p in rows]).reshape(-1, 3, 3),
        regions_visited=tuple(visited),
    )


def _earliest_node(prev_node, prev_attitude, access_point, r, v, point_eci, opts, dt, first: bool):
    """Earliest node after ``prev_node`` at which the point is accessible and reachable."""
    n_nodes = access_point.size
    start = prev_node + (0 if first else opts.min_gap_nodes)
    candidates = np.flatnonzero(access_point[start:]) + start
    if candidates.size == 0:
        return None
    attitudes = pointing_frame(r[candidates], v[candidates], point_eci[candidates])
    need = opts.slew_time_s(rotation_angle_rad(prev_attitude, attitudes)) + opts.settle_s
    ok = (candidates - prev_node) * dt >= need
    if not ok.any():
        return None
    node = int(candidates[np.argmax(ok)])
    return node if node < n_nodes else None


def random_task(
    rng: np.random.Generator,
    *,
    n_regions: tuple[int, int] = (3, 6),
    points_per_region: tuple[int, int] = (11, 33),
    crossing_offset_s: float = 120.0,
    cross_track_offset_m: float = 100e3,
) -> tuple[PassGeometry, ScheduleOptions]:
    """A seeded random variant of the Sec. 3.3 task, for randomised environments.

    Draws, from ``rng`` only: which regions (a random subset of the six cities, size
    uniform in ``n_regions``), the points per region (uniform in ``points_per_region``),
    the crossing time (mid-window +/- ``crossing_offset_s``) and a cross-track offset of
    the ground track from the cluster (uniform +/- ``cross_track_offset_m``, applied by
    shifting every region's centre east-west by that distance).

    Returns:
        (geometry, options) to build ``EarthObservationPass(geometry)`` and its schedule.
    """
    lo, hi = n_regions
    if not 1 <= lo <= hi <= len(GANGES_BRAHMAPUTRA_CITIES):
        raise ValueError(f"random_task: n_regions must satisfy 1 <= lo <= hi <= "
                         f"{len(GANGES_BRAHMAPUTRA_CITIES)}, got {n_regions!r}")
    p_lo, p_hi = points_per_region
    if not 1 <= p_lo <= p_hi:
        raise ValueError(f"random_task: points_per_region must satisfy 1 <= lo <= hi, "
                         f"got {points_per_region!r}")
    count = int(rng.integers(lo, hi + 1))
    chosen = np.sort(rng.choice(len(GANGES_BRAHMAPUTRA_CITIES), size=count, replace=False))
    shift_m = float(rng.uniform(-cross_track_offset_m, cross_track_offset_m))
    regions = []
    for i in chosen:
        city = GANGES_BRAHMAPUTRA_CITIES[i]
        dlon = np.degrees(shift_m / (R_EARTH_M * np.cos(np.radians(city.latitude_deg))))
        regions.append(type(city)(city.name, city.latitude_deg, city.longitude_deg + dlon))
    base = PassGeometry()
    crossing = 0.5 * base.window_s + float(rng.uniform(-crossing_offset_s, crossing_offset_s))
    geometry = PassGeometry(regions=tuple(regions), crossing_time_s=crossing)
    options = ScheduleOptions(points_per_region=int(rng.integers(p_lo, p_hi + 1)))
    return geometry, options

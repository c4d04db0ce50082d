"""The grid of Euler axis-angle rotations of the slew lookup table (thesis Sec. 3.2, Fig. 3.1).

Each instance is a rest-to-rest slew from the identity quaternion to the rotation by θ about
the body-frame unit axis n, q_f = [n sin(θ/2), cos(θ/2)] (2.58).

Notation:
    n   unit Euler rotation axis, body frame (3,) [-]
    θ   rotation magnitude about n; ``angle_deg`` [deg] here, [rad] in the fits
    N   number of axes;  M  number of magnitudes;  θ_k = 180 k / M deg, k = 1..M

Instance ids are "<axis label>-angle<k>": "axis017-angle042" for sphere axis 17 (from 0) at
θ_42, "z-angle088" for the body z axis. They depend only on (N, M), so a resumed run can
recognise what is done.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "PRINCIPAL_AXES",
    "SlewInstance",
    "axis_label",
    "fibonacci_sphere",
    "group_rows_by_axis",
    "principal_axis_grid",
    "slew_angles_deg",
    "slew_grid",
]

#: Body principal axes of the reference vehicle (its inertia is diagonal, Table 3.1).
PRINCIPAL_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

_ANGLE_SEP = "-angle"
_GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))


@dataclass(frozen=True)
class SlewInstance:
    """One rest-to-rest slew from the identity quaternion.

    Attributes:
        instance_id: stable id "<axis label>-angle<k>" (see :func:`axis_label`).
        axis: unit Euler rotation axis n in the body frame (3,) [-].
        angle_deg: rotation magnitude θ [deg].
    """

    instance_id: str
    axis: tuple[float, float, float]
    angle_deg: float


def fibonacci_sphere(n: int) -> np.ndarray:
    """Equidistributed unit vectors on the sphere: the Fibonacci (golden-angle) lattice.

    Point i has z_i = 1 - (2i + 1)/n (bands of equal area) and azimuth i times the golden
    angle π(3 - √5). The thesis (Fig. 3.1) says "equidistributed" without naming its
    construction; this one is deterministic and near-uniform.

    Args:
        n: number of points, n >= 1.

    Returns:
        (n, 3) unit vectors [-].
    """
    if n < 1:
        raise ValueError(f"fibonacci_sphere needs n >= 1, got {n!r}")
    i = np.arange(n, dtype=np.float64)
    z = 1.0 - (2.0 * i + 1.0) / n
    radius = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    azimuth = _GOLDEN_ANGLE_RAD * i
    return np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth), z], axis=-1)


def slew_angles_deg(n_angles: int) -> np.ndarray:
    """Rotation magnitudes θ_k = 180 k / M [deg], k = 1..M: M equal steps over (0, 180]."""
    if n_angles < 1:
        raise ValueError(f"the number of angles must be >= 1, got {n_angles!r}")
    return 180.0 * np.arange(1, n_angles + 1, dtype=np.float64) / n_angles


def _index_width(count: int) -> int:
    return max(3, len(str(count)))


def _instances_for_axes(labels: Sequence[str], axes: np.ndarray, n_angles: int):
    angles = slew_angles_deg(n_angles)
    width = _index_width(n_angles)
    return [
        SlewInstance(f"{label}{_ANGLE_SEP}{k:0{width}d}", tuple(float(c) for c in axis),
                     float(angle))
        for label, axis in zip(labels, axes)
        for k, angle in enumerate(angles, start=1)
    ]


def slew_grid(n_axes: int, n_angles: int) -> list[SlewInstance]:
    """The thesis grid: N Fibonacci-sphere axes x M magnitudes in (0, 180] deg.

    The thesis uses 100 x 88 = 8800 instances with θ in (-180, 180]. A rotation by -θ about
    n is the rotation by +θ about -n, and the sphere samples both hemispheres, so (0, 180]
    covers the same rotations without solving mirror images twice.

    Args:
        n_axes: number of rotation axes N >= 1.
        n_angles: number of magnitudes M >= 1.

    Returns:
        N*M instances, axis-major, ids "axis<i>-angle<k>".
    """
    if n_axes < 1:
        raise ValueError(f"the number of axes must be >= 1, got {n_axes!r}")
    width = _index_width(n_axes)
    labels = [f"axis{i:0{width}d}" for i in range(n_axes)]
    return _instances_for_axes(labels, fibonacci_sphere(n_axes), n_angles)


def principal_axis_grid(n_angles: int) -> list[SlewInstance]:
    """Rotations about the body x, y and z axes at the M magnitudes (the Table 3.4 sweep).

    Ids "x-angle<k>", "y-angle<k>", "z-angle<k>" never collide with :func:`slew_grid` ids, so
    both sets can share one CSV.
    """
    return _instances_for_axes(list(PRINCIPAL_AXES), np.array(list(PRINCIPAL_AXES.values())),
                               n_angles)


def axis_label(instance_id: str) -> str:
    """The axis part of an instance id: "axis017" for "axis017-angle042", "z" for "z-angle3"."""
    return instance_id.rsplit(_ANGLE_SEP, 1)[0]


def group_rows_by_axis(rows: Sequence[Mapping]) -> Iterator[tuple[str, list[Mapping]]]:
    """Yield (axis label, that axis' rows sorted by angle), in first-seen axis order."""
    groups: dict[str, list[Mapping]] = {}
    for row in rows:
        groups.setdefault(axis_label(row["instance_id"]), []).append(row)
    for label, group in groups.items():
        yield label, sorted(group, key=lambda row: float(row["angle_deg"]))

"""Reference vehicles of the dissertation as frozen, validated parameter dataclasses.

Every field carries its unit in its name or docstring. Construction validates the values
and raises ``ValueError`` naming the offending field and value, so a bad vehicle never
reaches a kernel. Array fields are stored as read-only float64 arrays.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sc_envs.constants import G0_M_S2

__all__ = [
    "THESIS_MISMATCH_INERTIA_KG_M2",
    "AgileImager",
    "AreostationarySmallsat",
    "LowThrustSmallsat",
    "SolarSail",
]


#: The thesis' "badly wrong" inertia model J~ of (3.33) [kg m^2], the truth in the
#: tracking experiments of Sec. 3.3 (Table 3.6) while planners assume Table 3.1's J.
THESIS_MISMATCH_INERTIA_KG_M2 = np.array(
    [[15.0, -1.0, 2.0], [-1.0, 7.0, -3.0], [2.0, -3.0, 9.0]]
)
THESIS_MISMATCH_INERTIA_KG_M2.setflags(write=False)


def _readonly(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    arr = np.array(value, dtype=np.float64, copy=True)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _positive(obj, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be positive, got {value!r}")


def _non_negative(obj, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be non-negative, got {value!r}")


def _pyramid_actuator_jacobian() -> np.ndarray:
    """Pyramid configuration of four reaction wheels, Table 3.1 (columns = wheel axes)."""
    return np.array(
        [
            [-0.68, 0.68, 0.68, -0.68],
            [-0.68, -0.68, 0.68, 0.68],
            [0.26, 0.26, 0.26, 0.26],
        ]
    )


@dataclass(frozen=True, eq=False)
class AgileImager:
    """Agile Earth-observation satellite with four reaction wheels (thesis Table 3.1).

    Attributes:
        mass_kg: satellite mass [kg].
        dimensions_m: cuboid length, width, height [m].
        inertia_kg_m2: body inertia matrix J (3x3, symmetric positive-definite) [kg m^2].
        rotor_inertia_kg_m2: inertia J_r of each wheel about its spin axis [kg m^2].
        wheel_momentum_max_Nms: per-wheel momentum bound rho_r^max [N m s].
        wheel_torque_max_Nm: per-wheel torque bound tau_r^max [N m].
        actuator_jacobian: A_r (3 x n_r), columns are wheel spin axes in the body frame [-].
    """

    mass_kg: float = 110.0
    dimensions_m: tuple[float, float, float] = (0.60, 0.60, 0.95)
    inertia_kg_m2: np.ndarray = field(default_factory=lambda: np.diag([8.5, 8.5, 6.0]))
    rotor_inertia_kg_m2: float = 0.01
    wheel_momentum_max_Nms: float = 0.80
    wheel_torque_max_Nm: float = 0.06
    actuator_jacobian: np.ndarray = field(default_factory=_pyramid_actuator_jacobian)

    def __post_init__(self) -> None:
        _positive(self, "mass_kg", "rotor_inertia_kg_m2")
        _positive(self, "wheel_momentum_max_Nms", "wheel_torque_max_Nm")
        if len(self.dimensions_m) != 3 or min(self.dimensions_m) <= 0:
            raise ValueError(f"AgileImager.dimensions_m must be 3 positive lengths, "
                             f"got {self.dimensions_m!r}")
        inertia = _readonly("AgileImager.inertia_kg_m2", self.inertia_kg_m2, (3, 3))
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * np.abs(inertia).max()):
            raise ValueError(f"AgileImager.inertia_kg_m2 must be symmetric, got {inertia.tolist()}")
        if np.linalg.eigvalsh(inertia).min() <= 0:
            raise ValueError(
                f"AgileImager.inertia_kg_m2 must be positive-definite, got {inertia.tolist()}"
            )
        jac = np.array(self.actuator_jacobian, dtype=np.float64)
        if jac.ndim != 2 or jac.shape[0] != 3:
            raise ValueError(f"AgileImager.actuator_jacobian must be 3 x n_r, got {jac.shape}")
        jac = _readonly("AgileImager.actuator_jacobian", jac, jac.shape)
        if np.linalg.matrix_rank(jac) < 3:
            raise ValueError(
                f"AgileImager.actuator_jacobian must have rank 3, got {jac.tolist()}"
            )
        object.__setattr__(self, "inertia_kg_m2", inertia)
        object.__setattr__(self, "actuator_jacobian", jac)
        object.__setattr__(self, "dimensions_m", tuple(float(d) for d in self.dimensions_m))

    @property
    def n_wheels(self) -> int:
        """Number of reaction wheels n_r."""
        return int(self.actuator_jacobian.shape[1])

    @property
    def inertia_inv(self) -> np.ndarray:
        """J^-1 [1/(kg m^2)]."""
        return np.linalg.inv(self.inertia_kg_m2)

    def with_inertia(self, inertia_kg_m2) -> AgileImager:
        """A copy with another inertia matrix (e.g. the thesis' mismatch J~ of (3.33))."""
        return dataclasses.replace(self, inertia_kg_m2=np.asarray(inertia_kg_m2))


@dataclass(frozen=True, eq=False)
class LowThrustSmallsat:
    """LEO smallsat with electric propulsion (thesis Sec. 4.2 and 5.2).

    The thesis gives mass, propellant, thrust and Isp; it does not state the drag
    coefficient or area. ``drag_coefficient`` = 2.2 is the customary value for compact
    shapes the thesis cites (Sec. 2.2); ``drag_area_m2`` = 1.0 m^2 is our choice for a
    100 kg vehicle with the ~2.5 kW of solar array a 0.1 N, 3000 s thruster needs.

    Attributes:
        wet_mass_kg: initial mass m0 [kg].
        propellant_mass_kg: usable propellant [kg]; dry mass = wet - propellant.
        thrust_max_N: maximum thrust magnitude T_max [N].
        thrust_min_N: minimum thrust magnitude T_min [N] (0 = throttle to zero).
        specific_impulse_s: Isp [s].
        drag_coefficient: C_D [-].
        drag_area_m2: reference drag area S [m^2].
    """

    wet_mass_kg: float = 100.0
    propellant_mass_kg: float = 20.0
    thrust_max_N: float = 0.1
    thrust_min_N: float = 0.0
    specific_impulse_s: float = 3000.0
    drag_coefficient: float = 2.2
    drag_area_m2: float = 1.0

    def __post_init__(self) -> None:
        _positive(self, "wet_mass_kg", "thrust_max_N", "specific_impulse_s")
        _non_negative(self, "propellant_mass_kg", "thrust_min_N")
        _non_negative(self, "drag_coefficient", "drag_area_m2")
        if self.propellant_mass_kg >= self.wet_mass_kg:
            raise ValueError(
                f"LowThrustSmallsat.propellant_mass_kg must be below wet_mass_kg "
                f"({self.wet_mass_kg!r}), got {self.propellant_mass_kg!r}"
            )
        if self.thrust_min_N > self.thrust_max_N:
            raise ValueError(
                f"LowThrustSmallsat.thrust_min_N must not exceed thrust_max_N "
                f"({self.thrust_max_N!r}), got {self.thrust_min_N!r}"
            )

    @property
    def dry_mass_kg(self) -> float:
        """m_min = wet - propellant [kg]."""
        return self.wet_mass_kg - self.propellant_mass_kg

    @property
    def exhaust_velocity_m_s(self) -> float:
        """Effective exhaust velocity g0 Isp [m/s]."""
        return G0_M_S2 * self.specific_impulse_s


@dataclass(frozen=True, eq=False)
class AreostationarySmallsat:
    """Areostationary constellation satellite (thesis Sec. 6.5).

    Attributes:
        mass_kg: satellite mass [kg].
        thrust_max_per_axis_N: thrust bound in each of the radial and tangential
            directions [N] (thesis: 100 mN).
    """

    mass_kg: float = 100.0
    thrust_max_per_axis_N: float = 0.1

    def __post_init__(self) -> None:
        _positive(self, "mass_kg", "thrust_max_per_axis_N")


@dataclass(frozen=True, eq=False)
class SolarSail:
    """Flat, perfectly reflecting solar sail (thesis App. C.4).

    The thesis does not state the characteristic acceleration of its Sec. 4.3 example;
    1.0 mm/s^2 is our documented default, in the range of near-term sail studies
    (roughly 0.1-1.5 mm/s^2). a_c = 2 G_SC A / (m c), (C.141).

    Attributes:
        characteristic_accel_m_s2: a_c, SRP acceleration at 1 AU with the sail normal to the
            Sun line [m/s^2].
    """

    characteristic_accel_m_s2: float = 1.0e-3

    def __post_init__(self) -> None:
        _positive(self, "characteristic_accel_m_s2")

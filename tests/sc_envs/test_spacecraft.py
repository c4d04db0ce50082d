"""Reference vehicles: thesis values, read-only arrays, and every validation error path."""

import numpy as np
import pytest

from sc_envs.spacecraft import AgileImager, AreostationarySmallsat, LowThrustSmallsat, SolarSail


def test_agile_imager_matches_table_3_1():
    sat = AgileImager()
    assert sat.mass_kg == 110.0
    np.testing.assert_array_equal(sat.inertia_kg_m2, np.diag([8.5, 8.5, 6.0]))
    assert sat.n_wheels == 4
    assert sat.actuator_jacobian[2].tolist() == [0.26] * 4
    np.testing.assert_allclose(sat.inertia_inv @ sat.inertia_kg_m2, np.eye(3), atol=1e-15)


def test_arrays_are_read_only_and_copied():
    inertia = np.diag([1.0, 2.0, 3.0])
    sat = AgileImager(inertia_kg_m2=inertia)
    inertia[0, 0] = -5.0  # the caller's array must not leak into the vehicle
    assert sat.inertia_kg_m2[0, 0] == 1.0
    with pytest.raises(ValueError):
        sat.inertia_kg_m2[0, 0] = 2.0


def test_with_inertia_returns_validated_copy():
    sat = AgileImager()
    other = sat.with_inertia(np.diag([9.0, 8.0, 7.0]))
    assert other.inertia_kg_m2[0, 0] == 9.0 and sat.inertia_kg_m2[0, 0] == 8.5
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        sat.with_inertia(np.diag([1.0, -1.0, 1.0]))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"mass_kg": -1.0}, "mass_kg"),
        ({"rotor_inertia_kg_m2": 0.0}, "rotor_inertia_kg_m2"),
        ({"wheel_momentum_max_Nms": -0.8}, "wheel_momentum_max_Nms"),
        ({"wheel_torque_max_Nm": float("nan")}, "wheel_torque_max_Nm"),
        ({"dimensions_m": (0.6, 0.0, 0.95)}, "dimensions_m"),
        ({"inertia_kg_m2": [[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]]}, "symmetric"),
        ({"inertia_kg_m2": np.diag([1.0, 1.0, 0.0])}, "positive-definite"),
        ({"inertia_kg_m2": np.eye(2)}, "shape"),
        ({"actuator_jacobian": np.ones((3, 4))}, "rank 3"),
        ({"actuator_jacobian": np.eye(4)}, "3 x n_r"),
        ({"actuator_jacobian": [[np.inf, 0, 0], [0, 1, 0], [0, 0, 1]]}, "finite"),
    ],
)
def test_agile_imager_rejects_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=field):
        AgileImager(**kwargs)


def test_low_thrust_smallsat_thesis_values():
    sat = LowThrustSmallsat()
    assert (sat.wet_mass_kg, sat.propellant_mass_kg, sat.thrust_max_N) == (100.0, 20.0, 0.1)
    assert sat.dry_mass_kg == 80.0
    assert sat.exhaust_velocity_m_s == pytest.approx(9.80665 * 3000.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"wet_mass_kg": 0.0}, "wet_mass_kg"),
        ({"specific_impulse_s": -3000.0}, "specific_impulse_s"),
        ({"thrust_max_N": 0.0}, "thrust_max_N"),
        ({"propellant_mass_kg": -1.0}, "propellant_mass_kg"),
        ({"propellant_mass_kg": 100.0}, "propellant_mass_kg"),
        ({"thrust_min_N": 0.2}, "thrust_min_N"),
        ({"drag_area_m2": -1.0}, "drag_area_m2"),
        ({"drag_coefficient": -2.2}, "drag_coefficient"),
    ],
)
def test_low_thrust_smallsat_rejects_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=field):
        LowThrustSmallsat(**kwargs)


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (AreostationarySmallsat, {"mass_kg": 0.0}, "mass_kg"),
        (AreostationarySmallsat, {"thrust_max_per_axis_N": -0.1}, "thrust_max_per_axis_N"),
        (SolarSail, {"characteristic_accel_m_s2": 0.0}, "characteristic_accel_m_s2"),
    ],
)
def test_other_vehicles_reject_bad_values(cls, kwargs, field):
    with pytest.raises(ValueError, match=field):
        cls(**kwargs)


def test_vehicles_are_frozen():
    with pytest.raises(AttributeError):
        LowThrustSmallsat().wet_mass_kg = 50.0  # type: ignore[misc]

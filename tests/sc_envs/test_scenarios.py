"""Earth-observation pass and pointing scheduler (thesis Sec. 3.3): geometry and rules."""

import numpy as np
import pytest

from sc_envs.constants import MU_EARTH_M3_S2, OMEGA_EARTH_RAD_S, R_EARTH_M
from sc_envs.dynamics.orbit_geometry import inclination, semi_major_axis
from sc_envs.scenarios.earth_observation import (
    EarthObservationPass,
    PassGeometry,
    ecef_to_eci,
    eci_to_ecef,
    elevation_angle_rad,
    off_nadir_angle_rad,
    pointing_frame,
    region_grid_ecef,
)
from sc_envs.scenarios.pointing_schedule import (
    PowerLawSlewModel,
    ScheduleOptions,
    build_schedule,
    rotation_angle_rad,
)


@pytest.fixture(scope="module")
def default_pass():
    return EarthObservationPass()


def test_eci_ecef_round_trip_and_rate():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(20, 3))
    t = rng.uniform(0, 1e4, 20)
    np.testing.assert_allclose(ecef_to_eci(eci_to_ecef(x, t, 0.3), t, 0.3), x, atol=1e-12)
    # A point fixed in ECEF moves eastward in ECI at the sidereal rate.
    p = ecef_to_eci(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0]))
    assert np.arctan2(p[1, 1], p[1, 0]) == pytest.approx(OMEGA_EARTH_RAD_S, rel=1e-12)


def test_region_grid_is_8_km_square(default_pass):
    points = default_pass.points_ecef_m
    assert points.shape == (6, 11, 11, 3)
    assert points.reshape(-1, 3).shape[0] == 726
    np.testing.assert_allclose(np.linalg.norm(points, axis=-1), R_EARTH_M, rtol=1e-12)
    east = np.linalg.norm(np.diff(points, axis=2), axis=-1)
    north = np.linalg.norm(np.diff(points, axis=1), axis=-1)
    # Chords of 8 km arcs, and the east spacing shrinks with cos(latitude) off the centre row.
    # Measured against the chord 2 R sin(4 km / R) (8 km - 0.52 mm): north 1.4e-13 (rounding),
    # the centre row 1.5e-8; all of east within 3.0e-3 of 8 km.
    chord = 2.0 * R_EARTH_M * np.sin(4e3 / R_EARTH_M)
    np.testing.assert_allclose(north, chord, rtol=1e-12)
    np.testing.assert_allclose(east[:, 5], chord, rtol=1e-7)
    np.testing.assert_allclose(east, 8e3, rtol=5e-3)


def test_orbit_is_710_km_sso_and_crosses_the_cluster_mid_window(default_pass):
    p = default_pass
    k_mid = int(np.argmin(np.abs(p.t_s - 300.0)))
    r, v = p.r_eci_m[k_mid], p.v_eci_m_s[k_mid]
    assert semi_major_axis(r, v, MU_EARTH_M3_S2) - R_EARTH_M == pytest.approx(710e3, abs=15e3)
    assert np.degrees(inclination(r, v)) == pytest.approx(98.5, abs=1e-9)
    lat, lon = p.subsatellite_latlon_deg()
    lat0, lon0 = np.degrees(p.cluster_centroid_rad)
    assert lat[k_mid] == pytest.approx(lat0, abs=1e-6)
    assert lon[k_mid] == pytest.approx(lon0, abs=1e-6)
    assert lat[0] > lat[-1]  # descending pass


def test_propagated_states_satisfy_the_j2_model(default_pass):
    # Energy is not conserved under J2, but |r| must stay near 710 km (circular start).
    altitude = np.linalg.norm(default_pass.r_eci_m, axis=-1) - R_EARTH_M
    assert np.all(np.abs(altitude - 710e3) < 20e3)
    speeds = np.linalg.norm(default_pass.v_eci_m_s, axis=-1)
    # measured within 3.4e-4 of the circular speed (J2's short-period terms)
    np.testing.assert_allclose(speeds, np.sqrt(MU_EARTH_M3_S2 / (R_EARTH_M + 710e3)), rtol=1e-3)


def test_off_nadir_and_elevation_geometry():
    r_sat = np.array([R_EARTH_M + 710e3, 0.0, 0.0])
    nadir = np.array([R_EARTH_M, 0.0, 0.0])
    assert off_nadir_angle_rad(r_sat, nadir) == pytest.approx(0.0, abs=1e-8)
    assert elevation_angle_rad(r_sat, nadir) == pytest.approx(np.pi / 2, abs=1e-8)
    # Law of sines: a ground point at Earth central angle lam is seen at off-nadir eta with
    # tan(eta) = R sin(lam) / (R + h - R cos(lam)).
    lam = np.radians(5.0)
    point = R_EARTH_M * np.array([np.cos(lam), np.sin(lam), 0.0])
    eta = np.arctan2(R_EARTH_M * np.sin(lam), R_EARTH_M + 710e3 - R_EARTH_M * np.cos(lam))
    assert off_nadir_angle_rad(r_sat, point) == pytest.approx(eta, rel=1e-12)
    assert elevation_angle_rad(r_sat, point) == pytest.approx(np.pi / 2 - eta - lam, rel=1e-10)


def test_pointing_frame_follows_the_thesis_definition(default_pass):
    p = default_pass
    rng = np.random.default_rng(2)
    k = rng.integers(0, p.t_s.size, 30)
    target = p.points_eci_m(k)[np.arange(30), rng.integers(0, 6, 30), 5, 5]
    rot = pointing_frame(p.r_eci_m[k], p.v_eci_m_s[k], target)
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", rot, rot), np.broadcast_to(np.eye(3), (30, 3, 3)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    los = target - p.r_eci_m[k]
    np.testing.assert_allclose(
        rot[..., 2], los / np.linalg.norm(los, axis=-1, keepdims=True), atol=1e-12
    )
    h = np.cross(p.r_eci_m[k], p.v_eci_m_s[k])
    assert np.all(np.abs(np.sum(rot[..., 0] * h, -1)) < 1e-9 * np.linalg.norm(h, axis=-1))
    assert np.all(np.sum(rot[..., 0] * p.v_eci_m_s[k], -1) > 0)


def test_access_respects_the_off_nadir_limit(default_pass):
    p = default_pass
    k = 250
    points = p.points_eci_m(k)
    off = np.degrees(off_nadir_angle_rad(p.r_eci_m[k], points))
    np.testing.assert_array_equal(p.access[k], off <= p.geometry.off_nadir_max_deg)


@pytest.mark.parametrize("limit_deg", [45.0, 62.0])
def test_schedule_obeys_the_thesis_guidelines(limit_deg):
    scenario = EarthObservationPass(PassGeometry(off_nadir_max_deg=limit_deg))
    opts = ScheduleOptions()
    s = build_schedule(scenario, opts)
    assert s.n_observations == opts.points_per_region * len(s.regions_visited)
    assert np.all(np.diff(s.nodes) >= opts.min_gap_nodes)
    # Each region is observed in one contiguous block (no return to a finished region).
    blocks = [s.region[0]] + [b for a, b in zip(s.region[:-1], s.region[1:]) if a != b]
    assert blocks == list(s.regions_visited) and len(set(blocks)) == len(blocks)
    # Every observation is accessible at its node and reachable within the slew model.
    assert np.all(scenario.access[s.nodes, s.region, s.grid_index[:, 0], s.grid_index[:, 1]])
    angles = rotation_angle_rad(s.attitude_matrix[:-1], s.attitude_matrix[1:])
    assert np.all(np.diff(s.t_s) >= PowerLawSlewModel()(angles) - 1e-9)
    # Regions in order of first access.
    first = [
        scenario.access[:, r].reshape(scenario.t_s.size, -1).any(1).argmax()
        for r in s.regions_visited
    ]
    assert first == sorted(first)


def test_wider_access_allows_more_observations():
    narrow = build_schedule(EarthObservationPass(PassGeometry(off_nadir_max_deg=45.0)))
    wide = build_schedule(EarthObservationPass(PassGeometry(off_nadir_max_deg=62.0)))
    assert wide.n_observations > narrow.n_observations
    assert wide.n_observations >= 150 and len(wide.regions_visited) >= 5


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"altitude_m": -1.0}, "altitude_m"),
        ({"off_nadir_max_deg": 95.0}, "off_nadir_max_deg"),
        ({"window_s": 600.5}, "window_s"),
        ({"grid_size": 0}, "grid_size"),
        ({"crossing_time_s": 700.0}, "crossing_time_s"),
        ({"regions": ()}, "regions"),
    ],
)
def test_pass_geometry_rejects_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PassGeometry(**kwargs)


def test_region_grid_centre_is_the_city():
    from sc_envs.scenarios.earth_observation import GroundRegion, geodetic_to_ecef

    city = GroundRegion("c", 10.0, 20.0)
    grid = region_grid_ecef(city, 11, 8e3)
    np.testing.assert_allclose(grid[5, 5], geodetic_to_ecef(np.radians(10.0), np.radians(20.0)))


def test_default_scenario_meets_the_thesis_scale(default_pass):
    s = build_schedule(default_pass)
    assert s.n_observations >= 150 and len(s.regions_visited) >= 5
    assert s.t_s[-1] <= 600.0


def test_node_targets_mark_observations_and_zero_rate_neighbours(default_pass):
    s = build_schedule(default_pass)
    targets = s.node_targets(default_pass.t_s.size)
    assert targets.q_mask.sum() == s.n_observations
    np.testing.assert_allclose(np.linalg.norm(targets.q_desired, axis=-1), 1.0, atol=1e-12)
    from sc_envs.dynamics.quaternion import quat_to_rotation_matrix
    np.testing.assert_allclose(quat_to_rotation_matrix(targets.q_desired[s.nodes]),
                               s.attitude_matrix, atol=1e-12)
    for k in s.nodes:
        assert targets.omega_mask[max(k - 1, 0):k + 2].all()
    assert targets.omega_mask.sum() <= 3 * s.n_observations


def test_random_task_is_seeded_and_schedulable():
    from sc_envs.scenarios.pointing_schedule import random_task
    a = random_task(np.random.default_rng(3))
    b = random_task(np.random.default_rng(3))
    assert a[0] == b[0] and a[1].points_per_region == b[1].points_per_region
    schedule = build_schedule(EarthObservationPass(a[0]), a[1])
    assert schedule.n_observations > 0
    with pytest.raises(ValueError, match="n_regions"):
        random_task(np.random.default_rng(0), n_regions=(0, 9))

"""Earth-observation pass over a cluster of flood-prone urban regions (thesis Sec. 3.3).

An imaging satellite on a 710 km, 98.5 deg circular sun-synchronous orbit passes over six
regions of the Ganges-Brahmaputra delta; each region is an 11 x 11 grid of ground points
at 8 km spacing centred on a city (121 points, 726 in all), as in Figs. 3.11-3.13.

Modelling choices (each stated where it is made):

- Earth is a sphere of radius ``R_EARTH_M`` for the ground points (geocentric latitude).
- ECI <-> ECEF is a rotation about z at the constant sidereal rate ``OMEGA_EARTH_RAD_S``
  with a stated Earth rotation angle at the epoch t = 0 (no precession, nutation or polar
  motion): enough for a 10-minute pass.
- The orbit is propagated with two-body + J2 ((2.3) + (2.32)) by ``solve_ivp``.
- The orbit's RAAN and phase are *computed*, not tuned: the sub-satellite point is placed
  on the cluster centroid at the crossing time (mid-window by default), on a descending
  pass, and the state is propagated backward and forward from there.

Frames: ECI unless a name says ECEF. Times in seconds from the window start.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sc_envs.constants import MU_EARTH_M3_S2, OMEGA_EARTH_RAD_S, R_EARTH_M
from sc_envs.dynamics.integrators import propagate
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = [
    "GANGES_BRAHMAPUTRA_CITIES",
    "EarthObservationPass",
    "GroundRegion",
    "PassGeometry",
    "ecef_to_eci",
    "eci_to_ecef",
    "elevation_angle_rad",
    "geodetic_to_ecef",
    "off_nadir_angle_rad",
    "pointing_frame",
]


@dataclass(frozen=True)
class GroundRegion:
    """A ground region centred on a city: geocentric latitude/longitude [deg]."""

    name: str
    latitude_deg: float
    longitude_deg: float


#: Six flood-prone cities of the Ganges-Brahmaputra-Meghna delta region. City-centre
#: coordinates from the GeoNames gazetteer (geonames.org), rounded to 0.01 deg. Patna is
#: the region "near 25 deg latitude and 85 deg longitude" that the thesis' schedule omits.
GANGES_BRAHMAPUTRA_CITIES: tuple[GroundRegion, ...] = (
    GroundRegion("Patna", 25.59, 85.14),
    GroundRegion("Kolkata", 22.57, 88.36),
    GroundRegion("Khulna", 22.85, 89.54),
    GroundRegion("Dhaka", 23.71, 90.41),
    GroundRegion("Sylhet", 24.90, 91.87),
    GroundRegion("Chattogram", 22.34, 91.83),
)


@dataclass(frozen=True)
class PassGeometry:
    """Parameters of the pass; the defaults are the thesis' Sec. 3.3 example.

    Attributes:
        altitude_m: circular orbit altitude [m] (thesis: 710 km).
        inclination_deg: orbit inclination [deg] (thesis: 98.5, sun-synchronous).
        window_s: length of the observation window [s] (thesis: 10 minutes).
        node_step_s: time between schedule nodes [s] (thesis: K = 601 nodes, 1 s apart).
        off_nadir_max_deg: access limit on the off-nadir angle [deg]. The default, 62 deg,
            reproduces the thesis' "~10-minute window from the time when one of the 726 GPs
            first becomes accessible to the time that none are accessible" for this pass
            (measured: 610 s). A 45 deg limit keeps the cluster in view for only 278 s,
            room for about 66 observations (tests/sc_envs/test_scenarios.py).
        earth_rotation_angle_at_epoch_rad: angle of ECEF x from ECI x at t = 0 [rad].
        crossing_time_s: time the ground track crosses the cluster centroid [s];
            ``None`` = mid-window.
        descending: cross the cluster on the descending (north-to-south) half of the orbit.
        grid_size: ground points per side of each region's square grid.
        grid_spacing_m: spacing of the grid points [m] (thesis: 8 km, 80 km regions).
        regions: the ground regions.
    """

    altitude_m: float = 710e3
    inclination_deg: float = 98.5
    window_s: float = 600.0
    node_step_s: float = 1.0
    off_nadir_max_deg: float = 62.0
    earth_rotation_angle_at_epoch_rad: float = 0.0
    crossing_time_s: float | None = None
    descending: bool = True
    grid_size: int = 11
    grid_spacing_m: float = 8e3
    regions: tuple[GroundRegion, ...] = field(default=GANGES_BRAHMAPUTRA_CITIES)

    def __post_init__(self) -> None:
        for name in ("altitude_m", "window_s", "node_step_s", "grid_spacing_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"PassGeometry.{name} must be positive, got {value!r}")
        if not 0 < self.off_nadir_max_deg < 90:
            raise ValueError(
                f"PassGeometry.off_nadir_max_deg must be in (0, 90), got {self.off_nadir_max_deg!r}"
            )
        if not 0 < self.inclination_deg < 180:
            raise ValueError(
                f"PassGeometry.inclination_deg must be in (0, 180), got {self.inclination_deg!r}"
            )
        if int(self.grid_size) != self.grid_size or self.grid_size < 1:
            raise ValueError(
                f"PassGeometry.grid_size must be a positive integer, got {self.grid_size!r}"
            )
        if not self.regions:
            raise ValueError("PassGeometry.regions must not be empty")
        n_nodes = self.window_s / self.node_step_s
        if abs(n_nodes - round(n_nodes)) > 1e-9:
            raise ValueError(
                f"PassGeometry.window_s ({self.window_s!r}) must be a multiple "
                f"of node_step_s ({self.node_step_s!r})"
            )
        crossing = self.crossing_time_s
        if crossing is not None and not 0 <= crossing <= self.window_s:
            raise ValueError(
                f"PassGeometry.crossing_time_s must be within the window, got {crossing!r}"
            )

    @property
    def n_nodes(self) -> int:
        """K, the number of schedule nodes including both ends."""
        return round(self.window_s / self.node_step_s) + 1


# --- frames -------------------------------------------------------------------------------
def geodetic_to_ecef(latitude_rad, longitude_rad, radius_m: float = R_EARTH_M) -> np.ndarray:
    """ECEF position of points on a sphere (geocentric latitude) [m], shape (..., 3)."""
    lat, lon = np.asarray(latitude_rad, float), np.asarray(longitude_rad, float)
    return radius_m * np.stack(
        [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1
    )


def _earth_angle(t_s, angle0_rad: float) -> np.ndarray:
    return angle0_rad + OMEGA_EARTH_RAD_S * np.asarray(t_s, float)


def eci_to_ecef(x_eci, t_s, angle0_rad: float = 0.0) -> np.ndarray:
    """Rotate ECI vectors into ECEF at times ``t_s`` [s]: x_ECEF = R_z(-θ(t)) x_ECI,
    θ(t) = θ0 + ω_E t. ``x_eci`` (..., 3) broadcasts against ``t_s`` (...)."""
    theta = _earth_angle(t_s, angle0_rad)
    c, s = np.cos(theta), np.sin(theta)
    x = np.asarray(x_eci, float)
    return np.stack(
        [
            c * x[..., 0] + s * x[..., 1],
            -s * x[..., 0] + c * x[..., 1],
            np.broadcast_to(x[..., 2], np.broadcast_shapes(x[..., 2].shape, c.shape)),
        ],
        axis=-1,
    )


def ecef_to_eci(x_ecef, t_s, angle0_rad: float = 0.0) -> np.ndarray:
    """Inverse of :func:`eci_to_ecef`."""
    theta = _earth_angle(t_s, angle0_rad)
    c, s = np.cos(theta), np.sin(theta)
    x = np.asarray(x_ecef, float)
    return np.stack(
        [
            c * x[..., 0] - s * x[..., 1],
            s * x[..., 0] + c * x[..., 1],
            np.broadcast_to(x[..., 2], np.broadcast_shapes(x[..., 2].shape, c.shape)),
        ],
        axis=-1,
    )


def region_grid_ecef(region: GroundRegion, grid_size: int, spacing_m: float) -> np.ndarray:
    """ECEF grid points of a region [m], shape (grid_size, grid_size, 3).

    Index [row, col]: row runs south to north, col west to east, offsets measured along the
    local north and east directions of the sphere and centred on the city.
    """
    offsets = (np.arange(grid_size) - (grid_size - 1) / 2.0) * spacing_m
    north, east = np.meshgrid(offsets, offsets, indexing="ij")
    lat0, lon0 = np.radians(region.latitude_deg), np.radians(region.longitude_deg)
    lat = lat0 + north / R_EARTH_M
    lon = lon0 + east / (R_EARTH_M * np.cos(lat0))
    return geodetic_to_ecef(lat, lon)


# --- geometry of pointing -------------------------------------------------------------------
def _unit(x) -> np.ndarray:
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def off_nadir_angle_rad(r_sat, p_target) -> np.ndarray:
    """Angle between nadir (-r_sat) and the line of sight to ``p_target`` [rad] (same frame)."""
    los = _unit(np.asarray(p_target) - np.asarray(r_sat))
    return np.arccos(np.clip(np.sum(los * _unit(-np.asarray(r_sat)), -1), -1.0, 1.0))


def elevation_angle_rad(r_sat, p_target) -> np.ndarray:
    """Elevation of the satellite above the target's local horizon [rad] (spherical Earth)."""
    to_sat = _unit(np.asarray(r_sat) - np.asarray(p_target))
    return np.arcsin(np.clip(np.sum(to_sat * _unit(np.asarray(p_target)), -1), -1.0, 1.0))


def pointing_frame(r_sat, v_sat, p_target) -> np.ndarray:
    """Desired pointing attitude as a body-to-inertial rotation matrix, shape (..., 3, 3).

    Thesis Sec. 3.3: body z along the line of sight to the target, body x in the orbital
    plane toward the direction of motion, y completing the right-handed triad. With h the
    orbit normal, x = unit(z x h) is orthogonal to both z and h (so it lies in the orbital
    plane) and its sign is chosen so that x . v >= 0.
    """
    r_sat, v_sat = np.asarray(r_sat, float), np.asarray(v_sat, float)
    z = _unit(np.asarray(p_target, float) - r_sat)
    h = _unit(np.cross(r_sat, v_sat))
    x = _unit(np.cross(z, h))
    x = np.where(np.sum(x * v_sat, -1, keepdims=True) < 0, -x, x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


# --- the pass -------------------------------------------------------------------------------
def _crossing_state(lat_rad, lon_rad, t_cross_s, geom: PassGeometry):
    """ECI state at ``t_cross_s`` whose sub-satellite point is (lat, lon).

    On a circular orbit, sin(lat) = sin(i) sin(u) fixes the argument of latitude u (two
    solutions: ascending, or descending u' = pi - u); the right ascension of the
    sub-satellite point, alpha = RAAN + atan2(cos i sin u, cos u), must equal the ECI
    right ascension of the ground point, lon + theta(t_cross), which fixes the RAAN.
    """
    incl = np.radians(geom.inclination_deg)
    ratio = np.sin(lat_rad) / np.sin(incl)
    if abs(ratio) > 1:
        raise ValueError(
            f"latitude {np.degrees(lat_rad):.2f} deg is not reachable at "
            f"inclination {geom.inclination_deg} deg"
        )
    u = np.arcsin(ratio)
    if geom.descending:
        u = np.pi - u
    alpha = lon_rad + _earth_angle(t_cross_s, geom.earth_rotation_angle_at_epoch_rad)
    raan = alpha - np.arctan2(np.cos(incl) * np.sin(u), np.cos(u))
    a = R_EARTH_M + geom.altitude_m
    return circular_elements_to_rv(a, incl, np.mod(raan, 2 * np.pi), u, MU_EARTH_M3_S2)


def _j2_rhs(x, u):
    # Mass is constant and thrust zero, so the vehicle only matters through drag (off).
    return leo_rhs(x, u, _NO_DRAG_VEHICLE, j2=True, drag=False)


_NO_DRAG_VEHICLE = LowThrustSmallsat(drag_area_m2=0.0)


class EarthObservationPass:
    """Satellite states, ground points and access over the observation window.

    Attributes (computed once, on first use):
        t_s: node times (K,) [s].
        r_eci_m, v_eci_m_s: satellite states at the nodes (K, 3) [m], [m/s].
        points_ecef_m: ground points (n_regions, G, G, 3) [m].
        access: (K, n_regions, G, G) bool, off-nadir within the limit and above the horizon.
    """

    def __init__(self, geometry: PassGeometry | None = None) -> None:
        self.geometry = geometry or PassGeometry()

    @cached_property
    def t_s(self) -> np.ndarray:
        g = self.geometry
        return np.linspace(0.0, g.window_s, g.n_nodes)

    @cached_property
    def points_ecef_m(self) -> np.ndarray:
        g = self.geometry
        return np.stack([region_grid_ecef(r, g.grid_size, g.grid_spacing_m) for r in g.regions])

    @cached_property
    def cluster_centroid_rad(self) -> tuple[float, float]:
        """Geocentric (latitude, longitude) of the mean of the region centres [rad]."""
        centres = geodetic_to_ecef(
            np.radians([r.latitude_deg for r in self.geometry.regions]),
            np.radians([r.longitude_deg for r in self.geometry.regions]),
        ).mean(axis=0)
        return float(np.arcsin(centres[2] / np.linalg.norm(centres))), float(
            np.arctan2(centres[1], centres[0])
        )

    @cached_property
    def crossing_time_s(self) -> float:
        g = self.geometry
        return 0.5 * g.window_s if g.crossing_time_s is None else float(g.crossing_time_s)

    @cached_property
    def _states(self) -> tuple[np.ndarray, np.ndarray]:
        lat, lon = self.cluster_centroid_rad
        t_c = self.crossing_time_s
        r_c, v_c = _crossing_state(lat, lon, t_c, self.geometry)
        x_c = np.concatenate([r_c, v_c, [_NO_DRAG_VEHICLE.wet_mass_kg]])
        t = self.t_s
        out = np.empty((t.size, 7))
        before, after = t <= t_c, t >= t_c
        for mask in (before, after):
            times = t[mask]
            if times.size == 0:
                continue
            end = times[0] if times[0] < t_c else times[-1]
            if end == t_c:
                out[mask] = x_c
                continue
            t_eval = times[::-1] if end < t_c else times
            sol = propagate(_j2_rhs, x_c, (t_c, end), lambda _t: np.zeros(3), t_eval=t_eval)
            out[mask] = sol.y.T[::-1] if end < t_c else sol.y.T
        return out[:, :3], out[:, 3:6]

    @property
    def r_eci_m(self) -> np.ndarray:
        return self._states[0]

    @property
    def v_eci_m_s(self) -> np.ndarray:
        return self._states[1]

    def points_eci_m(self, node: int | np.ndarray) -> np.ndarray:
        """Ground points in ECI at node index/indices, shape (..., n_regions, G, G, 3) [m]."""
        t = self.t_s[np.asarray(node)]
        t = np.expand_dims(t, tuple(range(t.ndim, t.ndim + 3)))
        return ecef_to_eci(self.points_ecef_m, t, self.geometry.earth_rotation_angle_at_epoch_rad)

    @cached_property
    def access(self) -> np.ndarray:
        g = self.geometry
        nodes = np.arange(self.t_s.size)
        points = self.points_eci_m(nodes)  # (K, R, G, G, 3)
        r_sat = self.r_eci_m[:, None, None, None, :]
        off_nadir = off_nadir_angle_rad(r_sat, points)
        elevation = elevation_angle_rad(r_sat, points)
        return (off_nadir <= np.radians(g.off_nadir_max_deg)) & (elevation > 0.0)

    def subsatellite_latlon_deg(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground track: geocentric latitude and longitude of the sub-satellite point [deg]."""
        r_ecef = eci_to_ecef(
            self.r_eci_m, self.t_s, self.geometry.earth_rotation_angle_at_epoch_rad
        )
        lat = np.degrees(np.arcsin(r_ecef[:, 2] / np.linalg.norm(r_ecef, axis=-1)))
        lon = np.degrees(np.arctan2(r_ecef[:, 1], r_ecef[:, 0]))
        return lat, lon

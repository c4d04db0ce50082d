"""Matplotlib rendering of ``MultiTargetPointing-v0``: ground track, scheduled targets and
boresight footprints on a latitude-longitude map, and the pointing-error history. Imported
only when an env renders (matplotlib is heavy)."""

from __future__ import annotations

import numpy as np

from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics.quaternion import quat_to_rotation_matrix
from sc_envs.envs._render import Renderer
from sc_envs.scenarios.earth_observation import eci_to_ecef

_FIGSIZE_IN = (9.0, 4.0)
_DPI = 80
# The error history uses a log axis; floor so that a perfect pointing stays visible.
_ERROR_FLOOR_DEG = 1e-3
_MAP_MARGIN_DEG = 1.5


def _latlon_deg(p_ecef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Geocentric latitude and longitude of ECEF points (..., 3) [deg]."""
    lat = np.degrees(np.arcsin(p_ecef[..., 2] / np.linalg.norm(p_ecef, axis=-1)))
    return lat, np.degrees(np.arctan2(p_ecef[..., 1], p_ecef[..., 0]))


def boresight_ground_ecef(r_eci_m, q, t_s, earth_angle0_rad: float) -> np.ndarray:
    """Where body z (the imager boresight) meets the spherical Earth, ECEF [m], (n, 3);
    NaN rows where it misses the Earth.

    With d = R(q) e_z (2.68) and the satellite at r, the near root of |r + s d| = R_E is
    s = -r·d - sqrt((r·d)² - |r|² + R_E²).
    """
    r = np.asarray(r_eci_m, dtype=np.float64)
    d = quat_to_rotation_matrix(np.asarray(q, dtype=np.float64))[..., :, 2]
    rd = np.sum(r * d, axis=-1)
    disc = rd * rd - np.sum(r * r, axis=-1) + R_EARTH_M**2
    with np.errstate(invalid="ignore"):
        s = -rd - np.sqrt(disc)
    s = np.where((disc >= 0) & (s > 0), s, np.nan)
    return eci_to_ecef(r + s[..., None] * d, t_s, earth_angle0_rad)


class PointingRenderer(Renderer):
    """Frames of ``MultiTargetPointing-v0`` (see ``Renderer`` for the modes)."""

    def __init__(self, render_mode: str, render_fps: float) -> None:
        super().__init__(render_mode, render_fps, _FIGSIZE_IN, _DPI)

    def draw(self, task, history, hits, hit_tolerance: float):
        """Redraw the map and the error history.

        Args:
            task: the episode's ``PointingTask`` (scenario and schedule).
            history: sequence of (time [s], pointing error to the upcoming target [deg],
                body-to-inertial quaternion (4,)).
            hits: per passed observation, whether it was hit.
            hit_tolerance: e_q of a hit [-], drawn as its angle 4 asin(e_q / 2) [deg].
        """
        scenario, schedule = task.scenario, task.schedule
        angle0 = scenario.geometry.earth_rotation_angle_at_epoch_rad
        fig = self.figure
        fig.clear()
        ax = fig.add_subplot(1, 2, 1)
        track_lat, track_lon = scenario.subsatellite_latlon_deg()
        targets = scenario.points_ecef_m[schedule.region, schedule.grid_index[:, 0],
                                         schedule.grid_index[:, 1]]
        t_lat, t_lon = _latlon_deg(targets)
        n_passed = len(hits)
        colours = ["tab:green" if h else "tab:red" for h in hits]
        colours += ["0.6"] * (t_lat.size - n_passed)
        ax.plot(track_lon, track_lat, "k-", lw=1, label="ground track")
        ax.scatter(t_lon, t_lat, s=6, c=colours, label="targets (hit/miss/pending)")
        times = np.array([h[0] for h in history])
        nodes = np.minimum(np.round(times / task.node_step_s).astype(int), task.n_nodes - 1)
        foot = boresight_ground_ecef(scenario.r_eci_m[nodes], [h[2] for h in history],
                                     times, angle0)
        f_lat, f_lon = _latlon_deg(foot)
        ax.plot(f_lon, f_lat, "-", color="tab:blue", lw=0.8, alpha=0.7, label="boresight")
        ax.plot(f_lon[-1:], f_lat[-1:], "o", color="tab:blue", ms=5)
        ax.plot(track_lon[nodes[-1]], track_lat[nodes[-1]], "k^", ms=6)
        ax.set(xlim=(t_lon.min() - _MAP_MARGIN_DEG, t_lon.max() + _MAP_MARGIN_DEG),
               ylim=(t_lat.min() - _MAP_MARGIN_DEG, t_lat.max() + _MAP_MARGIN_DEG),
               xlabel="longitude [deg]", ylabel="latitude [deg]")
        ax.set_title(f"t = {times[-1]:.0f} s, hit {sum(hits)}/{n_passed} of {t_lat.size}",
                     fontsize=9)
        ax.legend(loc="lower left", fontsize=7)
        ax2 = fig.add_subplot(1, 2, 2)
        errors = np.maximum([h[1] for h in history], _ERROR_FLOOR_DEG)
        ax2.semilogy(times, errors, "k-", lw=1)
        ax2.axhline(np.degrees(4.0 * np.arcsin(0.5 * hit_tolerance)), color="tab:green",
                    ls=":", label="hit tolerance")
        ax2.set(xlabel="time [s]", ylabel="error to upcoming target [deg]")
        ax2.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        return self.show()

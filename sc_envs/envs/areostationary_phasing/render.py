"""Rendering of ``areostationary_phasing_v0``: a polar view of Mars, Phobos and Deimos with
their orbits, the areostationary orbit and the satellites (like thesis Fig. 6.6).

``draw_constellation`` draws on any matplotlib polar axis (the passivity study's snapshots
use it too); ``ConstellationRenderer`` is the env's "rgb_array" frame on the ``Renderer``
base. matplotlib is imported only when a renderer is made.
"""

from __future__ import annotations

import numpy as np

from sc_envs.constants import R_DEIMOS_ORBIT_M, R_MARS_M, R_PHOBOS_ORBIT_M, SOL_S
from sc_envs.dynamics.planar import moon_angles
from sc_envs.envs._render import Renderer
from sc_envs.envs.areostationary_phasing.params import AreostationaryParams

__all__ = ["ConstellationRenderer", "draw_constellation"]

_FIGSIZE_IN = (5.0, 5.0)
_DPI = 80
_SCALE = 1e-6  # radii in thousands of km


def draw_constellation(ax, params: AreostationaryParams, states: np.ndarray, t_s: float,
                       moon_phases_rad: np.ndarray) -> None:
    """Draw Mars, the moons, their orbits, the areostationary orbit and the satellites on a
    matplotlib polar axis, radii in thousands of km (like thesis Fig. 6.6).

    Args:
        ax: a polar ``Axes``.
        params: task parameters (μ for the moons' motion, r_d).
        states: (N, 4) satellite states [m, m/s, rad/s, rad]; t_s: time [s].
        moon_phases_rad: (2,) moon angles at t = 0 [rad].
    """
    ring = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.fill(ring, np.full_like(ring, R_MARS_M * _SCALE), color="firebrick", zorder=1)
    theta_moons = moon_angles(t_s, moon_phases_rad[0], moon_phases_rad[1], params.mu_m3_s2)
    for radius, theta, size in zip((R_PHOBOS_ORBIT_M, R_DEIMOS_ORBIT_M), theta_moons, (40, 30)):
        ax.plot(ring, np.full_like(ring, radius * _SCALE), color="gray", lw=0.5, ls="--")
        ax.scatter([theta], [radius * _SCALE], s=size, color="gray", zorder=3)
    ax.plot(ring, np.full_like(ring, params.radius_desired_m * _SCALE), color="k", lw=0.5,
            ls=":")
    ax.scatter(states[:, 3], states[:, 0] * _SCALE, s=14, c=np.arange(len(states)),
               cmap="viridis", zorder=4)
    ax.set_rlim(0.0, 1.1 * R_DEIMOS_ORBIT_M * _SCALE)
    ax.set_yticklabels([])


class ConstellationRenderer(Renderer):
    """"rgb_array" frames of ``areostationary_phasing_v0``: (H, W, 3) uint8."""

    def __init__(self, render_fps: float) -> None:
        super().__init__("rgb_array", render_fps, _FIGSIZE_IN, _DPI)

    def draw(self, params: AreostationaryParams, states: np.ndarray, t_s: float,
             moon_phases_rad: np.ndarray) -> np.ndarray:
        """The constellation at time ``t_s`` (arguments of ``draw_constellation``)."""
        fig = self.figure
        fig.clear()
        ax = fig.add_subplot(projection="polar")
        draw_constellation(ax, params, states, t_s, moon_phases_rad)
        ax.set_title(f"t = {t_s / SOL_S:.1f} sol")
        return self.show()

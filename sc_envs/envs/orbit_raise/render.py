"""Matplotlib rendering of ``OrbitRaise-v0``: the ECI trajectory in 3-D (1000 km units) over
a wireframe Earth, and the altitude against time within the band. Imported only when an env
renders (matplotlib is heavy)."""

from __future__ import annotations

import numpy as np

from sc_envs.constants import R_EARTH_M
from sc_envs.envs._render import Renderer

__all__ = ["OrbitRaiseRenderer"]

_FIGSIZE_IN = (10.0, 4.5)
_DPI = 80
_S_PER_H = 3600.0
_BOX_HALF_WIDTH = 7.2  # of the 3-D axes [1000 km]
_ALTITUDE_MARGIN_KM = 20.0


class OrbitRaiseRenderer(Renderer):
    """Frames of ``OrbitRaise-v0`` (see ``Renderer`` for the modes); the axes and the Earth
    are drawn once, each frame replaces the lines."""

    def __init__(self, render_mode: str, render_fps: float) -> None:
        super().__init__(render_mode, render_fps, _FIGSIZE_IN, _DPI)
        fig = self.figure
        ax3d = fig.add_subplot(1, 2, 1, projection="3d")
        u, w = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
        radius = R_EARTH_M / 1e6
        ax3d.plot_wireframe(radius * np.cos(u) * np.sin(w), radius * np.sin(u) * np.sin(w),
                            radius * np.cos(w), color="0.7", lw=0.3)
        for setter in (ax3d.set_xlim, ax3d.set_ylim, ax3d.set_zlim):
            setter(-_BOX_HALF_WIDTH, _BOX_HALF_WIDTH)
        ax3d.set_xlabel("x [1000 km]")
        ax3d.set_ylabel("y [1000 km]")
        ax3d.set_zlabel("z [1000 km]")
        ax3d.set_title("ECI trajectory")
        ax_alt = fig.add_subplot(1, 2, 2)
        ax_alt.set_xlabel("time [h]")
        ax_alt.set_ylabel("altitude [km]")
        ax_alt.set_title("altitude")
        fig.tight_layout()
        self._axes = (ax3d, ax_alt)

    def draw(self, history, params):
        """Redraw the trajectory and the altitude history.

        Args:
            history: sequence of (time [h], x, y, z [m], altitude [km]).
            params: the episode's ``OrbitRaiseParams`` (band, target, time limit).
        """
        hist = np.array(history)
        ax3d, ax_alt = self._axes
        for ax in (ax3d, ax_alt):
            for artist in list(ax.lines):
                artist.remove()
        ax3d.plot(hist[:, 1] / 1e6, hist[:, 2] / 1e6, hist[:, 3] / 1e6, color="tab:blue", lw=0.8)
        ax3d.plot(hist[-1:, 1] / 1e6, hist[-1:, 2] / 1e6, hist[-1:, 3] / 1e6, "o",
                  color="tab:red")
        p = params
        ax_alt.plot(hist[:, 0], hist[:, 4], color="tab:blue", lw=0.8, label="altitude")
        for level, style, name in ((p.altitude_min_m, "k--", "band floor"),
                                   (p.altitude_max_m, "k--", "band ceiling"),
                                   (p.target_altitude_m, "g:", "target")):
            ax_alt.plot([0.0, p.time_limit_s / _S_PER_H], [level / 1e3] * 2, style, lw=0.8,
                        label=f"{name} {level / 1e3:g} km")
        ax_alt.legend(fontsize=7, loc="center right")
        ax_alt.set_xlim(0.0, p.time_limit_s / _S_PER_H)
        ax_alt.set_ylim(p.altitude_min_m / 1e3 - _ALTITUDE_MARGIN_KM,
                        p.altitude_max_m / 1e3 + _ALTITUDE_MARGIN_KM)
        return self.show()

"""Matplotlib rendering of ``Slew-v0``: body axes against target axes in the inertial frame,
and the attitude-error history. Imported only when an env renders (matplotlib is heavy)."""

from __future__ import annotations

import numpy as np

from sc_envs.dynamics.quaternion import quat_to_rotation_matrix
from sc_envs.envs._render import Renderer

_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
_FIGSIZE_IN = (8.0, 4.0)
_DPI = 80
# Error history plotted on a log axis; floor so that a converged slew stays visible.
_ERROR_FLOOR_DEG = 1e-4


class SlewRenderer(Renderer):
    """Frames of ``Slew-v0`` (see ``Renderer`` for the modes)."""

    def __init__(self, render_mode: str, render_fps: float) -> None:
        super().__init__(render_mode, render_fps, _FIGSIZE_IN, _DPI)

    def draw(self, q, q_target, history, attitude_tol_deg: float):
        """Redraw: body axes R(q) e_i (solid) and target axes R(q_d) e_i (dashed), unit
        length in inertial coordinates (2.68); error angle [deg] against time [s].

        Args:
            q, q_target: body and target attitudes, body-to-inertial, (4,) [-].
            history: sequence of (time [s], attitude error [deg]).
            attitude_tol_deg: success tolerance, drawn as a line [deg].
        """
        fig = self.figure
        fig.clear()
        ax3d = fig.add_subplot(1, 2, 1, projection="3d")
        body, target = quat_to_rotation_matrix(q), quat_to_rotation_matrix(q_target)
        for i, colour in enumerate(_AXIS_COLOURS):
            name = "xyz"[i]
            ax3d.plot(*np.stack([np.zeros(3), target[:, i]], axis=1), colour, ls="--", lw=1.5,
                      alpha=0.6, label=f"target {name}")
            ax3d.plot(*np.stack([np.zeros(3), body[:, i]], axis=1), colour, lw=2.5,
                      label=f"body {name}")
        ax3d.set(xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1), xlabel="x_I", ylabel="y_I",
                 zlabel="z_I")
        ax3d.set_title("body (solid) vs target (dashed)", fontsize=9)
        times = [t for t, _ in history]
        errors = [max(e, _ERROR_FLOOR_DEG) for _, e in history]
        ax = fig.add_subplot(1, 2, 2)
        ax.semilogy(times, errors, "k-")
        ax.axhline(attitude_tol_deg, color="tab:green", ls=":", label="tolerance")
        ax.set(xlabel="time [s]", ylabel="attitude error [deg]")
        ax.set_title(f"t = {times[-1]:.1f} s, error = {history[-1][1]:.3g} deg", fontsize=9)
        ax.legend(loc="lower left", fontsize=8)
        fig.tight_layout()
        return self.show()

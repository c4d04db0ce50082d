"""Figures of a solved sail rendezvous, analogues of thesis Figs. 4.10-4.18 (PNG, Agg).

Each figure is drawn on its own Agg canvas (no pyplot state, no display needed) and written
atomically (``baselines.plots.figure``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.plots.figure import new_figure, save_figure
from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.orbit_elements import rv_to_elements
from sc_envs.dynamics.orbit_geometry import to_rtn
from sc_envs.dynamics.orbital import gravity_accel
from sc_envs.dynamics.solar_sail import sail_accel

__all__ = ["write_sail_figures"]

_DAY_S = 86_400.0
_SAIL, _TARGET = "tab:blue", "tab:red"


def _save(fig, directory: Path, name: str) -> Path:
    return save_figure(fig, directory / name, dpi=120, bbox_inches="tight")


def _figure(rows: int = 1, cols: int = 1, height: float = 3.2):
    fig = new_figure(7.0, height * rows, layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    return fig, axes[:, 0] if cols == 1 else axes


def write_sail_figures(result, directory) -> list[Path]:
    """Write the trajectory, states, elements, controls and accelerations of ``result``.

    Args:
        result: a ``baselines.ocp.sail.solve.SailResult`` with a trajectory.
        directory: output directory (created if missing).

    Returns:
        The paths written.
    """
    directory = Path(directory)
    scp = result.scp
    t_days = scp.t / _DAY_S
    r, v = scp.x[:, :3], scp.x[:, 3:]
    cone, clock = scp.u[:, 0], scp.u[:, 1]
    t_dense = np.linspace(0.0, scp.t_f, 400)
    r_t, v_t, _ = result.target.state(scp.t)
    r_td, _, _ = result.target.state(t_dense)
    a_srp = sail_accel(r, v, cone, clock, result.sail.characteristic_accel_m_s2)
    a_grav = gravity_accel(r, MU_SUN_M3_S2)
    paths = []

    # Fig. 4.10: trajectory with SRP acceleration directions
    fig = new_figure(7.0, 6.0, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ax.plot(*(r.T / AU_M), color=_SAIL, label="sail")
    ax.plot(*(r_td.T / AU_M), color=_TARGET, label="target")
    ax.scatter(*(r[0] / AU_M), color=_SAIL, marker="o")
    ax.scatter(*(r_t[-1] / AU_M), color=_TARGET, marker="*", s=80)
    every = slice(None, None, max(1, len(t_days) // 25))
    direction = a_srp / np.linalg.norm(a_srp, axis=1, keepdims=True).clip(1e-30)
    ax.quiver(*(r[every].T / AU_M), *(0.25 * direction[every].T), color="k", linewidth=0.7)
    ax.set(xlabel="x [AU]", ylabel="y [AU]", zlabel="z [AU]",
           title="Sail-target rendezvous, SCI frame (SRP direction in black)")
    ax.set_zlim(-1.0, 1.0)
    ax.legend()
    paths.append(_save(fig, directory, "trajectory.png"))

    # Figs. 4.11-4.12: radius and speed
    fig, (ax_r, ax_v) = _figure(2)
    ax_r.plot(t_days, np.linalg.norm(r, axis=1) / AU_M, color=_SAIL, label="sail")
    ax_r.plot(t_days, np.linalg.norm(r_t, axis=1) / AU_M, color=_TARGET, label="target")
    ax_r.set(ylabel="radius [AU]")
    ax_r.legend()
    ax_v.plot(t_days, np.linalg.norm(v, axis=1) / 1e3, color=_SAIL)
    ax_v.plot(t_days, np.linalg.norm(v_t, axis=1) / 1e3, color=_TARGET)
    ax_v.set(xlabel="time [day]", ylabel="speed [km/s]")
    paths.append(_save(fig, directory, "radius_speed.png"))

    # Figs. 4.13-4.14: position and velocity components
    fig, axes = _figure(3, 2, height=2.2)
    for j, name in enumerate("xyz"):
        axes[j, 0].plot(t_days, r[:, j] / AU_M, color=_SAIL)
        axes[j, 0].plot(t_days, r_t[:, j] / AU_M, "--", color=_TARGET)
        axes[j, 0].set(ylabel=f"r_{name} [AU]")
        axes[j, 1].plot(t_days, v[:, j] / 1e3, color=_SAIL)
        axes[j, 1].plot(t_days, v_t[:, j] / 1e3, "--", color=_TARGET)
        axes[j, 1].set(ylabel=f"v_{name} [km/s]")
    axes[-1, 0].set(xlabel="time [day]")
    axes[-1, 1].set(xlabel="time [day]")
    paths.append(_save(fig, directory, "position_velocity.png"))

    # Fig. 4.15: semi-major axis, eccentricity, inclination
    el, el_t = rv_to_elements(r, v, MU_SUN_M3_S2), rv_to_elements(r_t, v_t, MU_SUN_M3_S2)
    fig, axes = _figure(3, height=2.2)
    for ax, (sail_value, target_value, label) in zip(axes, (
            (el.a / AU_M, el_t.a / AU_M, "a [AU]"), (el.e, el_t.e, "e [-]"),
            (np.rad2deg(el.i), np.rad2deg(el_t.i), "i [deg]")), strict=True):
        ax.plot(t_days, sail_value, color=_SAIL)
        ax.plot(t_days, target_value, "--", color=_TARGET)
        ax.set(ylabel=label)
    axes[-1].set(xlabel="time [day]")
    paths.append(_save(fig, directory, "elements.png"))

    # Fig. 4.16: sail velocity in its RTN frame
    v_rtn = to_rtn(v, r, v)
    fig, axes = _figure(3, height=2.2)
    for j, label in enumerate(("v_R [km/s]", "v_T [km/s]", "v_N [km/s]")):
        axes[j].plot(t_days, v_rtn[:, j] / 1e3, color=_SAIL)
        axes[j].set(ylabel=label)
    axes[-1].set(xlabel="time [day]")
    paths.append(_save(fig, directory, "rtn_velocity.png"))

    # Fig. 4.17: cone and clock angles
    fig, (ax_a, ax_b) = _figure(2)
    ax_a.plot(t_days, np.rad2deg(cone), ".-", color=_SAIL)
    a_opt = np.rad2deg(np.arctan(1.0 / np.sqrt(2.0)))
    ax_a.axhline(a_opt, color="0.5", linestyle=":", label=f"a-optimal {a_opt:.2f} deg")
    ax_a.axhline(-a_opt, color="0.5", linestyle=":")
    ax_a.set(ylabel="cone alpha [deg]", ylim=(-90, 90))
    ax_a.legend()
    ax_b.plot(t_days, np.rad2deg(clock), ".-", color=_SAIL)
    ax_b.set(xlabel="time [day]", ylabel="clock beta [deg]", ylim=(0, 360))
    paths.append(_save(fig, directory, "controls.png"))

    # Fig. 4.18: SRP and gravity accelerations in RTN
    srp_rtn, grav_rtn = to_rtn(a_srp, r, v), to_rtn(a_grav, r, v)
    fig, axes = _figure(3, height=2.2)
    for j, label in enumerate(("a_R [mm/s^2]", "a_T [mm/s^2]", "a_N [mm/s^2]")):
        axes[j].plot(t_days, srp_rtn[:, j] * 1e3, color=_SAIL, label="SRP")
        axes[j].plot(t_days, grav_rtn[:, j] * 1e3, color="k", label="gravity")
        axes[j].set(ylabel=label)
    axes[0].legend()
    axes[-1].set(xlabel="time [day]")
    paths.append(_save(fig, directory, "accelerations.png"))
    return paths

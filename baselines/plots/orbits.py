"""Figures of the orbit problems from their open-loop propagations (matplotlib, Agg canvas).

``orbit_raise_figures`` draws the analogues of thesis Figs. 4.2-4.8 (thrust, accelerations,
altitude, speed, RTN velocity, elements) for one or more solved orbit raises (e.g. the
unperturbed and perturbed cases overlaid); ``leo_phasing_figures`` those of Figs. 5.3-5.10
(thrust, final constellation, spacing, altitude, speed, RTN velocity, elements, mass) for a
solved phasing, the 10 coasting orbits after t_f included. Every PNG is drawn on its own Agg
canvas and written atomically (``baselines.plots.figure``).

Notation: t [h]; RTN frame (2.12) of the propagated state; accelerations [m/s^2].
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from baselines.plots.figure import save_figure, subplots
from sc_envs.constants import J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbital import drag_accel, gravity_accel, j2_accel, thrust_accel

__all__ = ["leo_phasing_figures", "orbit_raise_figures"]

MU = MU_EARTH_M3_S2
_AXES = ("radial", "tangential", "normal")


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=120, bbox_inches="tight")


def _thrust_at(t: np.ndarray, t_f: float, u_nodes: np.ndarray, thrust_max_N: float):
    """FOH ECI thrust (nodes clipped to T_max, as propagated) at times t, (n_t, 3) [N]."""
    norms = np.linalg.norm(u_nodes, axis=-1, keepdims=True)
    u = np.where(norms > thrust_max_N, u_nodes * thrust_max_N / np.maximum(norms, 1e-300),
                 u_nodes)
    t_nodes = np.linspace(0.0, t_f, len(u))
    return np.stack([np.interp(t, t_nodes, u[:, j]) for j in range(3)], axis=-1)


def orbit_raise_figures(results: dict, out_dir) -> list[Path]:
    """Figs. 4.2-4.8 for ``{label: OrbitRaiseResult}``; returns the written paths."""
    out_dir = Path(out_dir)
    series = {}
    for label, res in results.items():
        if res.check is None:
            continue
        t, x = res.check.t, res.check.x
        r, v, m = x[:, 0:3], x[:, 3:6], x[:, 6]
        veh, pert = res.problem.vehicle, res.problem.perturbed
        thrust = _thrust_at(t, res.final_time_s, res.scp.u, veh.thrust_max_N)
        acc = {"gravity": gravity_accel(r, MU), "thrust": thrust_accel(m, thrust)}
        if pert:
            acc["J2"] = j2_accel(r, MU, J2_EARTH, R_EARTH_M)
            acc["drag"] = drag_accel(r, v, m, veh.drag_coefficient, veh.drag_area_m2)
        series[label] = dict(t=t / 3600.0, r=r, v=v, m=m, thrust=geo.to_rtn(thrust, r, v),
                             acc={k: geo.to_rtn(a, r, v) for k, a in acc.items()},
                             r_des=res.problem.target_radius_m)
    paths = []
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    for label, s in series.items():
        for j, ax in enumerate(axes):
            ax.plot(s["t"], s["thrust"][:, j], label=label, lw=0.8)
            ax.set_ylabel(f"T {_AXES[j]} [N]")
    axes[0].legend()
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Optimal thrust in RTN (cf. Fig. 4.2)")
    paths.append(_save(fig, out_dir / "thrust_rtn.png"))
    for label, s in series.items():
        fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
        for name, a in s["acc"].items():
            for j, ax in enumerate(axes):
                ax.plot(s["t"], np.abs(a[:, j]), label=name, lw=0.6)
                ax.set_yscale("log")
                ax.set_ylabel(f"|a {_AXES[j]}| [m/s²]")
        axes[0].legend(ncol=4)
        axes[-1].set_xlabel("time [h]")
        fig.suptitle(f"Accelerations, {label} (cf. Figs. 4.3-4.4)")
        paths.append(_save(fig, out_dir / f"accelerations_{label}.png"))
    fig, ax = subplots(figsize=(8, 4))
    for label, s in series.items():
        ax.plot(s["t"], (np.linalg.norm(s["r"], axis=1) - R_EARTH_M) / 1e3, label=label, lw=0.8)
    ax.set(xlabel="time [h]", ylabel="altitude [km]", title="Altitude (cf. Fig. 4.5)")
    ax.legend()
    paths.append(_save(fig, out_dir / "altitude.png"))
    fig, ax = subplots(figsize=(8, 4))
    for label, s in series.items():
        ax.plot(s["t"], np.linalg.norm(s["v"], axis=1), label=label, lw=0.8)
        ax.axhline(math.sqrt(MU / s["r_des"]), color="k", ls=":", lw=0.8)
    ax.set(xlabel="time [h]", ylabel="speed [m/s]", title="Speed; dotted: v_C(r_des) "
           "(cf. Fig. 4.6)")
    ax.legend()
    paths.append(_save(fig, out_dir / "speed.png"))
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    for label, s in series.items():
        comps = (geo.radial_speed(s["r"], s["v"]), geo.tangential_speed(s["r"], s["v"]),
                 geo.normal_speed(s["r"], s["v"]))
        for j, ax in enumerate(axes):
            ax.plot(s["t"], comps[j], label=label, lw=0.8)
            ax.set_ylabel(f"v {_AXES[j]} [m/s]")
    axes[0].legend()
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Velocity in RTN (cf. Fig. 4.7)")
    paths.append(_save(fig, out_dir / "velocity_rtn.png"))
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    for label, s in series.items():
        axes[0].plot(s["t"], (geo.semi_major_axis(s["r"], s["v"], MU) - R_EARTH_M) / 1e3,
                     label=label, lw=0.8)
        axes[1].plot(s["t"], geo.eccentricity(s["r"], s["v"], MU), label=label, lw=0.8)
        axes[2].plot(s["t"], np.degrees(geo.inclination(s["r"], s["v"])), label=label, lw=0.8)
    for ax, name in zip(axes, ("a - R_E [km]", "e [-]", "i [deg]"), strict=True):
        ax.set_ylabel(name)
    axes[0].legend()
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Osculating elements (cf. Fig. 4.8)")
    paths.append(_save(fig, out_dir / "elements.png"))
    return paths


def leo_phasing_figures(result, out_dir) -> list[Path]:
    """Figs. 5.3-5.10 for a ``LeoPhasingResult``; returns the written paths."""
    from baselines.ocp.orbit.leo_phasing import spacing_history

    out_dir = Path(out_dir)
    n, prob = result.n, result.problem
    t_man = result.check.t
    t = np.concatenate([t_man, result.final_time_s + result.coast_t[1:]]) / 3600.0
    x = np.concatenate([result.check.x, result.coast_x[1:]]).reshape(-1, n, 7)
    r, v, m = x[..., 0:3], x[..., 3:6], x[..., 6]
    u = result.scp.u.reshape(-1, n, 3)
    thrust = np.stack([_thrust_at(t_man, result.final_time_s, u[:, i],
                                  prob.vehicle.thrust_max_N) for i in range(n)], axis=1)
    thrust_rtn = geo.to_rtn(thrust, r[: len(t_man)], v[: len(t_man)])
    labels = [f"sat {i + 1}" for i in range(n)]
    t_f_h = result.final_time_s / 3600.0
    paths = []
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    for i in range(n):
        for j, ax in enumerate(axes):
            ax.plot(t_man / 3600.0, thrust_rtn[:, i, j], label=labels[i], lw=0.8)
            ax.set_ylabel(f"T {_AXES[j]} [N]")
    axes[0].legend(ncol=n)
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Optimal thrust in RTN (cf. Fig. 5.3)")
    paths.append(_save(fig, out_dir / "thrust_rtn.png"))
    fig, ax = subplots(figsize=(6, 6))
    circle = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(prob.radius_m / 1e3 * np.cos(circle), prob.radius_m / 1e3 * np.sin(circle), "k:",
            lw=0.8)
    r_f = result.check.x_nodes[-1].reshape(n, 7)[:, 0:3] / 1e3
    for i in range(n):
        ax.plot(*r_f[i, 0:2], "o", label=labels[i])
    ax.set(aspect="equal", xlabel="x [km]", ylabel="y [km]",
           title="Constellation at t_f (cf. Fig. 5.4)")
    ax.legend()
    paths.append(_save(fig, out_dir / "constellation.png"))
    fig, ax = subplots(figsize=(8, 4))
    gaps = np.degrees(np.abs(spacing_history(x.reshape(len(t), -1), n, prob.h_des)))
    for i in range(n - 1):
        ax.plot(t, gaps[:, i], label=f"{labels[i]} - {labels[i + 1]}", lw=0.8)
    ax.axvline(t_f_h, color="k", ls=":", lw=0.8)
    ax.set(xlabel="time [h]", ylabel="spacing [deg]",
           title="Neighbour spacing; dotted: t_f, then 10 coasting orbits (cf. Fig. 5.5)")
    ax.legend()
    paths.append(_save(fig, out_dir / "spacing.png"))
    per_sat = {
        "altitude": ((np.linalg.norm(r, axis=-1) - R_EARTH_M) / 1e3, "altitude [km]", "5.6"),
        "speed": (np.linalg.norm(v, axis=-1), "speed [m/s]", "5.7"),
        "mass": (m, "mass [kg]", "5.10"),
    }
    for name, (values, ylabel, fig_no) in per_sat.items():
        fig, ax = subplots(figsize=(8, 4))
        for i in range(n):
            ax.plot(t, values[:, i], label=labels[i], lw=0.8)
        ax.axvline(t_f_h, color="k", ls=":", lw=0.8)
        ax.set(xlabel="time [h]", ylabel=ylabel, title=f"{name.capitalize()} (cf. Fig. {fig_no})")
        ax.legend(ncol=n)
        paths.append(_save(fig, out_dir / f"{name}.png"))
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    normal = np.einsum("tki,i->tk", v, prob.h_des)  # v . ĥ_des, (C.106)
    comps = (geo.radial_speed(r, v), geo.tangential_speed(r, v), normal)
    for j, ax in enumerate(axes):
        for i in range(n):
            ax.plot(t, comps[j][:, i], label=labels[i], lw=0.8)
        ax.axvline(t_f_h, color="k", ls=":", lw=0.8)
        ax.set_ylabel(f"v {_AXES[j]} [m/s]")
    axes[0].legend(ncol=n)
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Velocity in RTN, normal along the target-plane normal (cf. Fig. 5.8)")
    paths.append(_save(fig, out_dir / "velocity_rtn.png"))
    fig, axes = subplots(3, 1, sharex=True, figsize=(8, 7))
    elements = ((geo.semi_major_axis(r, v, MU) - R_EARTH_M) / 1e3, geo.eccentricity(r, v, MU),
                np.degrees(geo.inclination(r, v)))
    for ax, values, name in zip(axes, elements, ("a - R_E [km]", "e [-]", "i [deg]"),
                                strict=True):
        for i in range(n):
            ax.plot(t, values[:, i], label=labels[i], lw=0.8)
        ax.axvline(t_f_h, color="k", ls=":", lw=0.8)
        ax.set_ylabel(name)
    axes[0].legend(ncol=n)
    axes[-1].set_xlabel("time [h]")
    fig.suptitle("Osculating elements (cf. Fig. 5.9)")
    paths.append(_save(fig, out_dir / "elements.png"))
    return paths

"""Figures of the Minimum-Effort Multi-Target Pointing example (thesis Figs. 3.11-3.23).

Each function draws on its own Agg canvas and writes its PNGs atomically
(``baselines.plots.figure``; matplotlib imported on the first figure), so an interrupted run
leaves no half-written figure, and returns the paths.
Times on the axes are seconds from the window start; angles in degrees only on the axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.plots.figure import save_figure, subplots
from sc_envs.dynamics.attitude import OMEGA_SLICE, RHO_START, adcs_power_W
from sc_envs.dynamics.quaternion import QUAT_IDENTITY, error_quaternion, quat_canonical

__all__ = [
    "plot_convergence",
    "plot_ground_track",
    "plot_schedule",
    "plot_solution",
    "plot_tracking",
]


def _save(fig, path) -> Path:
    return save_figure(fig, path, dpi=120, bbox_inches="tight")


def _region_latlon_deg(scenario) -> tuple[np.ndarray, np.ndarray]:
    """Geocentric latitude/longitude of every grid point, shape (R, G, G) each [deg]."""
    p = scenario.points_ecef_m
    lat = np.degrees(np.arcsin(p[..., 2] / np.linalg.norm(p, axis=-1)))
    lon = np.degrees(np.arctan2(p[..., 1], p[..., 0]))
    return lat, lon


def plot_ground_track(scenario, schedule, path) -> Path:
    """Fig. 3.11 analog: sub-satellite track over the regions, chosen points in red."""
    lat_gp, lon_gp = _region_latlon_deg(scenario)
    lat, lon = scenario.subsatellite_latlon_deg()
    fig, ax = subplots(figsize=(8, 7))
    ax.plot(lon, lat, "k-", lw=1.2, label=f"ground track ({scenario.t_s[-1]:g} s)")
    ax.plot(lon[0], lat[0], "k>", ms=7, label="window start")
    ax.scatter(lon_gp.ravel(), lat_gp.ravel(), s=2, c="tab:green", label="grid points")
    if schedule.n_observations:
        rows, cols = schedule.grid_index[:, 0], schedule.grid_index[:, 1]
        ax.scatter(lon_gp[schedule.region, rows, cols], lat_gp[schedule.region, rows, cols],
                   s=6, c="tab:red", label=f"scheduled ({schedule.n_observations})")
    for i, region in enumerate(scenario.geometry.regions):
        ax.annotate(region.name, (lon_gp[i].mean(), lat_gp[i].max() + 0.08), ha="center",
                    fontsize=8)
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    ax.set_aspect(1.0 / np.cos(np.radians(np.mean(lat_gp))), adjustable="datalim")
    ax.set_title("Ground track over the six-region cluster")
    ax.legend(loc="lower left", fontsize=8)
    return _save(fig, path)


def plot_schedule(scenario, schedule, path) -> Path:
    """Fig. 3.13 analog: inter-region order and the intra-region sweep (pointing path)."""
    lat_gp, lon_gp = _region_latlon_deg(scenario)
    fig, (ax_map, ax_time) = subplots(1, 2, figsize=(12, 5))
    ax_map.scatter(lon_gp.ravel(), lat_gp.ravel(), s=2, c="tab:green")
    rows, cols = schedule.grid_index[:, 0], schedule.grid_index[:, 1]
    lon_s, lat_s = lon_gp[schedule.region, rows, cols], lat_gp[schedule.region, rows, cols]
    ax_map.plot(lon_s, lat_s, "r-", lw=0.8)
    ax_map.scatter(lon_s, lat_s, s=8, c="tab:red")
    for order, reg in enumerate(schedule.regions_visited, start=1):
        ax_map.annotate(f"{order}: {scenario.geometry.regions[reg].name}",
                        (lon_gp[reg].mean(), lat_gp[reg].max() + 0.08), ha="center", fontsize=8)
    ax_map.set_xlabel("longitude [deg]")
    ax_map.set_ylabel("latitude [deg]")
    ax_map.set_title(f"{schedule.n_observations} observations, "
                     f"{len(schedule.regions_visited)} regions")
    for reg in schedule.regions_visited:
        sel = schedule.region == reg
        ax_time.plot(schedule.t_s[sel], np.flatnonzero(sel), ".", ms=4,
                     label=scenario.geometry.regions[reg].name)
    ax_time.set_xlabel("observation time [s]")
    ax_time.set_ylabel("observation index")
    ax_time.set_title("Schedule")
    ax_time.legend(fontsize=8)
    return _save(fig, path)


def plot_convergence(scp_result, settings, path) -> Path:
    """Fig. 3.14 analog: J_vc and J_tr per PTR iteration against ε_vc and ε_tr."""
    it = [h.iteration for h in scp_result.history]
    fig, ax = subplots(figsize=(6, 4))
    ax.semilogy(it, [max(h.j_vc, 1e-300) for h in scp_result.history], "o-", label="J_vc")
    ax.semilogy(it, [max(h.j_tr, 1e-300) for h in scp_result.history], "s-", label="J_tr")
    ax.axhline(settings.eps_vc, color="tab:blue", ls="--", lw=0.8, label="ε_vc")
    ax.axhline(settings.eps_tr, color="tab:orange", ls="--", lw=0.8, label="ε_tr")
    ax.set_xlabel("PTR iteration")
    ax.set_ylabel("penalty")
    ax.set_title(f"PTR convergence ({scp_result.status}, {scp_result.iterations} iterations)")
    ax.legend()
    return _save(fig, path)


def plot_solution(t, x, u, targets, vehicle, out_dir) -> list[Path]:
    """Figs. 3.15-3.20 analogs: quaternions with targets, rates, wheel momenta and torques
    with their bounds, ADCS power (B.38) and energy (B.39)."""
    out_dir = Path(out_dir)
    paths = []
    mask = np.asarray(targets.q_mask, dtype=bool)

    fig, ax = subplots(figsize=(10, 4.5))
    for i, colour in enumerate(("tab:blue", "tab:orange", "tab:green", "tab:red")):
        ax.plot(t, x[:, i], color=colour, lw=1.0, label=f"q{i + 1}")
        ax.plot(t[mask], targets.q_desired[mask, i], "o", mfc="none", mec=colour, ms=4)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("quaternion [-]")
    ax.set_title(f"Attitude through {int(mask.sum())} scheduled attitudes (circles)")
    ax.legend(ncol=4, fontsize=8)
    paths.append(_save(fig, out_dir / "quaternions.png"))

    series = [
        ("rates.png", np.degrees(x[:, OMEGA_SLICE]), "body rate [deg/s]", "ω", None),
        ("wheel_momenta.png", x[:, RHO_START:], "wheel momentum [N m s]", "ρ",
         vehicle.wheel_momentum_max_Nms),
        ("wheel_torques.png", u, "wheel torque [N m]", "τ", vehicle.wheel_torque_max_Nm),
    ]
    for name, values, ylabel, symbol, bound in series:
        fig, ax = subplots(figsize=(10, 4))
        for j in range(values.shape[1]):
            ax.plot(t, values[:, j], lw=0.9, label=f"{symbol}{j + 1}")
        if bound is not None:
            for sign in (-1, 1):
                ax.axhline(sign * bound, color="k", ls="--", lw=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.legend(ncol=values.shape[1], fontsize=8)
        paths.append(_save(fig, out_dir / name))

    power = adcs_power_W(x[:, RHO_START:], u, vehicle.rotor_inertia_kg_m2)
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    for name, values, ylabel in (("power.png", power, "ADCS power [W]"),
                                 ("energy.png", energy, "ADCS energy [J]")):
        fig, ax = subplots(figsize=(10, 3.5))
        ax.plot(t, values, "k-", lw=1.0)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        if name == "energy.png":
            ax.set_title(f"ADCS energy {energy[-1]:.1f} J")
        paths.append(_save(fig, out_dir / name))
    return paths


def plot_tracking(t, x_ref, runs: dict, targets, out_dir) -> list[Path]:
    """Figs. 3.21-3.23 analogs: simulated quaternions and rates of each run (e.g.
    {"open loop": x, "LQR": x}) against the reference, and their attitude and rate errors."""
    out_dir = Path(out_dir)
    paths = []
    mask = np.asarray(targets.q_mask, dtype=bool)
    styles = {name: ls for name, ls in zip(runs, ("--", "-", ":", "-."))}

    fig, axes = subplots(4, 1, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, x_ref[:, i], color="0.6", lw=2.0, label="reference")
        ax.plot(t[mask], targets.q_desired[mask, i], "o", mfc="none", mec="k", ms=3)
        for name, x in runs.items():
            ax.plot(t, x[:, i], ls=styles[name], lw=1.0, label=name)
        ax.set_ylabel(f"q{i + 1}")
    axes[0].legend(ncol=3, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    paths.append(_save(fig, out_dir / "tracking_quaternions.png"))

    fig, axes = subplots(3, 1, figsize=(10, 6.5), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, np.degrees(x_ref[:, 4 + i]), color="0.6", lw=2.0, label="reference")
        for name, x in runs.items():
            ax.plot(t, np.degrees(x[:, 4 + i]), ls=styles[name], lw=1.0, label=name)
        ax.set_ylabel(f"ω{i + 1} [deg/s]")
    axes[0].legend(ncol=3, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    paths.append(_save(fig, out_dir / "tracking_rates.png"))

    fig, (ax_q, ax_w) = subplots(2, 1, figsize=(10, 6), sharex=True)
    for name, x in runs.items():
        q_e = quat_canonical(error_quaternion(x_ref[:, :4], x[:, :4]))
        ax_q.semilogy(t, np.maximum(np.linalg.norm(q_e - QUAT_IDENTITY, axis=1), 1e-12),
                      ls=styles[name], label=name)
        ax_w.semilogy(t, np.maximum(np.linalg.norm(x[:, 4:7] - x_ref[:, 4:7], axis=1), 1e-12),
                      ls=styles[name], label=name)
    ax_q.set_ylabel("||q̄⁺q - q_I|| [-]")
    ax_w.set_ylabel("||ω - ω̄|| [rad/s]")
    ax_w.set_xlabel("time [s]")
    ax_q.legend(fontsize=8)
    ax_q.set_title("Tracking error against the reference trajectory")
    paths.append(_save(fig, out_dir / "tracking_errors.png"))
    return paths

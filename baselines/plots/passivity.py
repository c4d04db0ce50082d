"""Figures of a passivity-controlled phasing run, like thesis Figs. 6.4-6.6."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.plots.figure import save_figure, subplots
from sc_envs.constants import SOL_S
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

__all__ = ["plot_areostationary"]


def plot_areostationary(history: dict, out_dir: str | Path) -> list[Path]:
    """Figures like thesis Figs. 6.4-6.6 from ``simulate_areostationary(...)["history"]``.

    Writes ``areostationary_states.png`` (r - r_d, v, ω - ω_d, link angles), ``..._thrust.png``
    (τ_r, τ_θ) and ``..._snapshots.png`` (polar views at five times), each drawn on its own
    Agg canvas and written atomically (``baselines.plots.figure``).

    Returns:
        The written paths.
    """
    from sc_envs.envs.areostationary_phasing.render import draw_constellation

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    params: AreostationaryParams = history["params"]
    t_sol = np.asarray(history["t_s"]) / SOL_S
    x = np.asarray(history["states"])
    paths = []

    fig, axes = subplots(4, 1, figsize=(8, 10), sharex=True)
    series = [(x[..., 0] - params.radius_desired_m) / 1e3, x[..., 1],
              x[..., 2] - params.omega_desired_rad_s,
              np.degrees(-np.diff(x[..., 3], axis=-1))]
    labels = [r"$r - r_d$ [km]", r"$v$ [m/s]", r"$\omega - \omega_d$ [rad/s]",
              r"$\theta_l - \theta_{l+1}$ [deg]"]
    n = x.shape[-2] if x.ndim == 3 else 1  # states: (time, satellite, 4)
    names = [f"satellite {i}" for i in range(n)]
    links = [f"link {i}-{i + 1}" for i in range(n - 1)]
    for ax, y, label, lines in zip(axes, series, labels, (names, names, names, links)):
        for line, name in zip(ax.plot(t_sol, y, lw=0.8), lines):
            line.set_label(name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    columns = min(n, 5)
    axes[0].legend(fontsize=6, ncol=columns, loc="upper right")
    axes[-1].axhline(np.degrees(params.spacing_desired_rad), color="k", ls=":",
                     label=f"desired {np.degrees(params.spacing_desired_rad):g} deg")
    axes[-1].legend(fontsize=6, ncol=columns, loc="upper right")
    axes[-1].set_xlabel("time [sol]")
    paths.append(out / "areostationary_states.png")
    fig.tight_layout()
    save_figure(fig, paths[-1], dpi=120)

    fig, axes = subplots(2, 1, figsize=(8, 6), sharex=True)
    thrust = np.asarray(history["thrust_N"]) * 1e3
    for ax, j, label in zip(axes, (0, 1), (r"$\tau_r$ [mN]", r"$\tau_\theta$ [mN]")):
        for line, name in zip(ax.plot(t_sol, thrust[..., j], lw=0.8), names):
            line.set_label(name)
        ax.axhline(params.thrust_max_N * 1e3, color="k", ls=":",
                   label=f"±{params.thrust_max_N * 1e3:g} mN limit")
        ax.axhline(-params.thrust_max_N * 1e3, color="k", ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6, ncol=min(n + 1, 6), loc="upper right")
    axes[-1].set_xlabel("time [sol]")
    paths.append(out / "areostationary_thrust.png")
    fig.tight_layout()
    save_figure(fig, paths[-1], dpi=120)

    picks = np.linspace(0, len(t_sol) - 1, 5).astype(int)
    fig, axes = subplots(1, 5, figsize=(20, 4.4), subplot_kw={"projection": "polar"})
    for ax, k in zip(axes, picks):
        draw_constellation(ax, params, x[k], float(history["t_s"][k]),
                           history["moon_phases_rad"])
        ax.set_title(f"t = {t_sol[k]:.0f} sol")
    paths.append(out / "areostationary_snapshots.png")
    fig.tight_layout()
    save_figure(fig, paths[-1], dpi=100)
    return paths


"""Slew time and energy models fitted to the slew lookup table (thesis Sec. 3.2, Table 3.4).

Per rotation axis, the thesis fits a power law to the minimum slew time and a line to the
ADCS energy, valid for |θ| > 1 deg, and reports the principal-axis coefficients in
Table 3.4; Figs. 3.9-3.10 plot both quantities against θ, one curve per axis.

Notation:
    θ      rotation magnitude [rad] (the CSV stores degrees)
    T      minimum slew time [s];  T = a θ^b,  a [s rad^-b], b [-]
    E      ADCS energy [J];        E = c θ + d, c [J/rad], d [J]

The power law is fitted by linear least squares on log T = log a + b log θ (as the thesis'
"least-squares fitting" most plausibly means; it weights relative errors equally), the line
by ordinary linear least squares. Only converged rows with θ > 1 deg and finite T > 0, E
enter a fit.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from baselines.common.jsonio import atomic_write, dumps
from baselines.ocp.slew_table.grid import PRINCIPAL_AXES, group_rows_by_axis

__all__ = [
    "THESIS_TABLE_3_4",
    "SlewModelFit",
    "fit_line",
    "fit_power_law",
    "fit_slew_models",
    "write_fit_outputs",
]

#: Thesis Table 3.4: body axis -> (a [s rad^-b], b [-], c [J/rad], d [J]).
THESIS_TABLE_3_4 = {
    "x": (14.4371, 0.5000, 78.0329, -0.0225),
    "y": (14.4371, 0.5000, 78.0329, -0.0225),
    "z": (19.7292, 0.5033, 123.1154, 12.5189),
}

#: Output file names inside the fit directory.
FIT_JSON, FIT_MARKDOWN = "slew_models.json", "slew_models.md"
TIME_PLOT, ENERGY_PLOT = "slew_time_vs_angle.png", "slew_energy_vs_angle.png"


@dataclass(frozen=True)
class SlewModelFit:
    """Fitted T = a θ^b and E = c θ + d for one rotation axis (NaN when too few points).

    Attributes:
        axis_label: "x", "y", "z" or "axis<i>" (see ``baselines.ocp.slew_table.grid.axis_label``).
        axis: unit rotation axis, body frame (3,) [-].
        n_points: rows used in the fit (converged, θ > min angle, finite values).
        n_excluded: rows of this axis left out.
        a_s: a [s rad^-b];  b: exponent [-].
        c_J_per_rad: c [J/rad];  d_J: d [J].
        time_rms_residual_s, time_max_abs_residual_s: T - a θ^b over the fitted rows [s].
        energy_rms_residual_J, energy_max_abs_residual_J: E - (c θ + d) [J].
    """

    axis_label: str
    axis: tuple[float, float, float]
    n_points: int
    n_excluded: int
    a_s: float
    b: float
    c_J_per_rad: float
    d_J: float
    time_rms_residual_s: float
    time_max_abs_residual_s: float
    energy_rms_residual_J: float
    energy_max_abs_residual_J: float

    def time_s(self, theta_rad):
        """Model slew time a θ^b [s] at θ [rad]."""
        return self.a_s * np.asarray(theta_rad, dtype=np.float64) ** self.b

    def energy_J(self, theta_rad):
        """Model energy c θ + d [J] at θ [rad]."""
        return self.c_J_per_rad * np.asarray(theta_rad, dtype=np.float64) + self.d_J


def fit_power_law(theta_rad, time_s) -> tuple[float, float]:
    """Least-squares (a, b) of log T = log a + b log θ; needs 2 distinct positive θ.

    Args:
        theta_rad: rotation magnitudes θ > 0 [rad].
        time_s: slew times T > 0 [s].

    Returns:
        a [s rad^-b], b [-].
    """
    log_theta, log_time = np.log(np.asarray(theta_rad, float)), np.log(np.asarray(time_s, float))
    design = np.stack([np.ones_like(log_theta), log_theta], axis=-1)
    (log_a, b), *_ = np.linalg.lstsq(design, log_time, rcond=None)
    return float(np.exp(log_a)), float(b)


def fit_line(theta_rad, energy_J) -> tuple[float, float]:
    """Least-squares (c, d) of E = c θ + d; needs 2 distinct θ.

    Returns:
        c [J/rad], d [J].
    """
    theta = np.asarray(theta_rad, dtype=np.float64)
    design = np.stack([theta, np.ones_like(theta)], axis=-1)
    (c, d), *_ = np.linalg.lstsq(design, np.asarray(energy_J, dtype=np.float64), rcond=None)
    return float(c), float(d)


def _rms_and_max(residual: np.ndarray) -> tuple[float, float]:
    return float(np.sqrt(np.mean(residual**2))), float(np.max(np.abs(residual)))


def _fit_axis(label: str, rows: Sequence[Mapping], min_angle_deg: float) -> SlewModelFit:
    angle_deg = np.array([float(r["angle_deg"]) for r in rows])
    time_s = np.array([float(r["final_time_s"]) for r in rows])
    energy = np.array([float(r["energy_J"]) for r in rows])
    converged = np.array([bool(r["converged"]) for r in rows])
    used = (converged & (np.abs(angle_deg) > min_angle_deg) & np.isfinite(time_s)
            & (time_s > 0) & np.isfinite(energy))
    first = rows[0]
    axis = (float(first["axis_x"]), float(first["axis_y"]), float(first["axis_z"]))
    theta = np.radians(np.abs(angle_deg[used]))
    if np.unique(theta).size < 2:
        nan = math.nan
        return SlewModelFit(label, axis, int(used.sum()), int((~used).sum()),
                            nan, nan, nan, nan, nan, nan, nan, nan)
    a, b = fit_power_law(theta, time_s[used])
    c, d = fit_line(theta, energy[used])
    time_rms, time_max = _rms_and_max(time_s[used] - a * theta**b)
    energy_rms, energy_max = _rms_and_max(energy[used] - (c * theta + d))
    return SlewModelFit(label, axis, int(used.sum()), int((~used).sum()), a, b, c, d,
                        time_rms, time_max, energy_rms, energy_max)


def fit_slew_models(rows: Sequence[Mapping], *, min_angle_deg: float = 1.0
                    ) -> dict[str, SlewModelFit]:
    """Fit T = a θ^b and E = c θ + d per rotation axis.

    Args:
        rows: slew table rows (``baselines.ocp.slew_table.table.read_slew_csv``); rows are grouped
        by
            the axis label of their instance id.
        min_angle_deg: only θ strictly above this enter the fits [deg] (thesis: 1 deg).

    Returns:
        axis label -> :class:`SlewModelFit`, in first-seen axis order.
    """
    return {label: _fit_axis(label, group, min_angle_deg)
            for label, group in group_rows_by_axis(rows)}


def _fits_json(fits: Mapping[str, SlewModelFit], min_angle_deg: float) -> bytes:
    record = {
        "model": "T = a * theta**b [s], E = c * theta + d [J], theta [rad]",
        "fit": f"log-log least squares for T, linear least squares for E; converged rows "
               f"with theta > {min_angle_deg} deg",
        "units": {"a_s": "s rad^-b", "b": "-", "c_J_per_rad": "J/rad", "d_J": "J"},
        "thesis_table_3_4": {axis: dict(zip(("a_s", "b", "c_J_per_rad", "d_J"), values))
                             for axis, values in THESIS_TABLE_3_4.items()},
        "axes": {label: asdict(fit) for label, fit in fits.items()},
    }
    return (dumps(record, indent=2) + "\n").encode("utf-8")


def _number(value: float, digits: int = 4) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{digits}f}"


def _fits_markdown(fits: Mapping[str, SlewModelFit], min_angle_deg: float) -> bytes:
    lines = [
        f"# Minimum-time and energy model coefficients (valid for θ > {min_angle_deg:g}°)",
        "",
        "T = a θ^b [s], E = c θ + d [J], θ in rad; analog of thesis Table 3.4 "
        "(ours / thesis).",
        "",
        "| Body axis | a ours | a thesis | b ours | b thesis | c ours [J/rad] | c thesis "
        "| d ours [J] | d thesis | points | T rms resid [s] | E rms resid [J] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for axis, (a_t, b_t, c_t, d_t) in THESIS_TABLE_3_4.items():
        fit = fits.get(axis)
        ours = ((fit.a_s, fit.b, fit.c_J_per_rad, fit.d_J) if fit is not None
                else (math.nan,) * 4)
        resid = ((fit.n_points, fit.time_rms_residual_s, fit.energy_rms_residual_J)
                 if fit is not None else (0, math.nan, math.nan))
        lines.append(
            f"| {axis} | {_number(ours[0])} | {a_t:.4f} | {_number(ours[1])} | {b_t:.4f} "
            f"| {_number(ours[2])} | {c_t:.4f} | {_number(ours[3])} | {d_t:.4f} "
            f"| {resid[0]} | {_number(resid[1], 3)} | {_number(resid[2], 3)} |"
        )
    if not any(axis in fits for axis in THESIS_TABLE_3_4):
        lines += ["", "No principal-axis rows in the table: run with `--principal-axes`."]
    others = [fit for label, fit in fits.items()
              if label not in PRINCIPAL_AXES and math.isfinite(fit.b)]
    if others:
        lines += ["", f"Over the {len(others)} other rotation axes of the grid:", "",
                  "| coefficient | min | median | max |", "|---|---|---|---|"]
        for name in ("a_s", "b", "c_J_per_rad", "d_J"):
            values = np.array([getattr(fit, name) for fit in others])
            lines.append(f"| {name} | {values.min():.4f} | {np.median(values):.4f} "
                         f"| {values.max():.4f} |")
    return ("\n".join(lines) + "\n").encode("utf-8")


def _plot_png(rows: Sequence[Mapping], fits: Mapping[str, SlewModelFit], column: str,
              ylabel: str, title: str, min_angle_deg: float) -> bytes:
    """One curve per axis; principal axes bold with their fitted model dashed."""
    # Figure + Agg canvas directly: no pyplot global state, no backend switch for the caller.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7.0, 4.5), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    groups = list(group_rows_by_axis(rows))
    n_grid = sum(label not in PRINCIPAL_AXES for label, _ in groups)
    fitted = False
    for label, group in groups:
        good = [r for r in group if r["converged"] and math.isfinite(float(r[column]))]
        if not good:
            continue
        angle = [float(r["angle_deg"]) for r in good]
        value = [float(r[column]) for r in good]
        if label in PRINCIPAL_AXES:
            # x and y coincide for the reference vehicle: draw x wider so both stay visible.
            width = {"x": 3.5, "y": 1.5}.get(label, 2.0)
            (line,) = ax.plot(angle, value, linewidth=width, label=f"body {label} axis",
                              zorder=3)
            fit = fits.get(label)
            if fit is not None and math.isfinite(fit.b):
                theta_deg = np.linspace(min_angle_deg, 180.0, 200)
                model = (fit.time_s if column == "final_time_s" else fit.energy_J)
                ax.plot(theta_deg, model(np.radians(theta_deg)), linestyle="--",
                        color=line.get_color(), linewidth=1.0, zorder=4)
                fitted = True
        else:
            ax.plot(angle, value, color="0.55", linewidth=0.6, alpha=0.5, zorder=1)
    if n_grid:
        ax.plot([], [], color="0.55", linewidth=0.6,
                label=f"{n_grid} grid {'axis' if n_grid == 1 else 'axes'}")
    if fitted:
        form = "a θ^b" if column == "final_time_s" else "c θ + d"
        ax.plot([], [], color="0.2", linestyle="--", linewidth=1.0,
                label=f"fitted {form} (Table 3.4 form), θ > {min_angle_deg:g} deg")
    ax.set_xlabel("eigenaxis rotation magnitude θ [deg]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.set_xlim(0.0, 180.0)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left")
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def write_fit_outputs(rows: Sequence[Mapping], out_dir, *, min_angle_deg: float = 1.0
                      ) -> dict[str, Path]:
    """Fit the models and write JSON, a Table 3.4-like Markdown table and Figs. 3.9-3.10.

    Every file is written atomically (temporary file, then rename).

    Args:
        rows: slew table rows (``baselines.ocp.slew_table.table.read_slew_csv``).
        out_dir: output directory, created if needed.
        min_angle_deg: fit threshold on θ [deg].

    Returns:
        {"json", "markdown", "time_plot", "energy_plot"} -> path written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fits = fit_slew_models(rows, min_angle_deg=min_angle_deg)
    outputs = {
        "json": (FIT_JSON, _fits_json(fits, min_angle_deg)),
        "markdown": (FIT_MARKDOWN, _fits_markdown(fits, min_angle_deg)),
        "time_plot": (TIME_PLOT, _plot_png(rows, fits, "final_time_s", "minimum slew time [s]",
                                           "Slew time vs rotation magnitude (cf. Fig. 3.9)",
                                           min_angle_deg)),
        "energy_plot": (ENERGY_PLOT, _plot_png(rows, fits, "energy_J", "ADCS energy [J]",
                                               "Energy vs rotation magnitude (cf. Fig. 3.10)",
                                               min_angle_deg)),
    }
    written = {}
    for key, (name, data) in outputs.items():
        atomic_write(out_dir / name, data)
        written[key] = out_dir / name
    return written

"""The score-distribution parts of ``sc-baselines report`` (Agarwal et al. 2021, Sec. 4):
a performance profile per env and the probability-of-improvement matrix, on the env's main
metric, with the two-stage bootstrap intervals of ``baselines.evaluation.stats``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from baselines.evaluation.stats import (
    finite_runs,
    performance_profile,
    probability_of_improvement,
)
from baselines.plots.figure import new_figure, save_figure

__all__ = ["improvement_lines", "profile_thresholds", "write_profile_plot"]

#: Thresholds per profile: enough for a smooth staircase over a few hundred episodes.
N_THRESHOLDS = 101


def profile_thresholds(values: list[list[np.ndarray]]) -> tuple[np.ndarray, bool]:
    """Thresholds spanning every policy's finite scores (log-spaced when all are positive
    and they span more than two decades), and whether they are log-spaced."""
    pooled = np.concatenate([np.concatenate(runs) for runs in values if runs])
    low, high = float(pooled.min()), float(pooled.max())
    if low > 0.0 and high / low > 100.0:
        return np.geomspace(low, high, N_THRESHOLDS), True
    if high == low:
        high = low + max(abs(low), 1.0) * 1e-3
    return np.linspace(low, high, N_THRESHOLDS), False


def write_profile_plot(path: Path, title: str, column: str, curves: list[tuple[str, list]],
                       lower_is_better: bool, n_resamples: int, seed: int) -> bool:
    """Plot each policy's performance profile with its 95 % band; False (nothing written)
    when no policy has a finite score. ``curves``: (policy name, runs of scores)."""
    curves = [(name, finite_runs(runs)) for name, runs in curves]
    curves = [(name, runs) for name, runs in curves if runs]
    if not curves:
        return False
    tau, log_x = profile_thresholds([runs for _, runs in curves])
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    for i, (name, runs) in enumerate(curves):
        fraction, low, high = performance_profile(runs, tau, lower_is_better=lower_is_better,
                                                  n_resamples=n_resamples, seed=seed)
        color = f"C{i % 10}"
        ax.step(tau, fraction, where="post", color=color, lw=1.2, label=name)
        ax.fill_between(tau, low, high, step="post", color=color, alpha=0.2, lw=0)
    if log_x:
        ax.set_xscale("log")
    sign = "≤" if lower_is_better else "≥"
    ax.set_xlabel(f"threshold τ on {column}")
    ax.set_ylabel(f"fraction of episodes with {column} {sign} τ")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{title}: performance profile, 95 % bootstrap band", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    return True


def improvement_lines(column: str, curves: list[tuple[str, list]], lower_is_better: bool,
                      n_resamples: int, seed: int) -> list[str]:
    """A Markdown table of P(row better than column) on ``column`` for every pair of the
    policies that have a score (empty when fewer than two have)."""
    curves = [(name, runs) for name, runs in curves if finite_runs(runs)]
    if len(curves) < 2:
        return []
    names = [name for name, _ in curves]
    table = ["| P(row better than column) | " + " | ".join(f"`{n}`" for n in names) + " |",
             "|" + "---|" * (len(names) + 1)]
    for name, runs in curves:
        cells = []
        for other, other_runs in curves:
            if other == name:
                cells.append("–")
                continue
            estimate = probability_of_improvement(runs, other_runs,
                                                  lower_is_better=lower_is_better,
                                                  n_resamples=n_resamples, seed=seed)
            cells.append(estimate.format(2) if math.isfinite(estimate.point) else "–")
        table.append(f"| `{name}` | " + " | ".join(cells) + " |")
    better = "lower" if lower_is_better else "higher"
    return ["## Probability of improvement", "",
            f"P(X better than Y) on `{column}` ({better} is better): the chance that an "
            "episode of the row policy scores better than one of the column policy, ties "
            "counted half (Mann-Whitney U / (n m)); 0.5 is no difference. [95 % CI] from the "
            "same two-stage bootstrap as the IQM, X and Y resampled independently.", "",
            *table, ""]

"""Aggregate statistics for comparing policies: interquartile mean, performance profiles and
probability of improvement, each with a two-stage bootstrap interval.

Follows the recommendations of Agarwal et al. (2021), "Deep reinforcement learning at the
edge of the statistical precipice" (the rliable library), on one task at a time: the
interquartile mean of the pooled scores, the score distribution (performance profile) and
P(X > Y), with percentile intervals. rliable's "stratified bootstrap" resamples runs
separately per task; a report here covers one env (one task), so that stratification does
not apply. What is resampled instead is the two levels of the data: the runs (training seeds
of an agent, episode seeds of a reference policy) and the episodes within each run.

Notation:
    x_ij   score of episode j of run i (a run is a training seed of an agent, or one episode
           seed of a deterministic reference policy; i = 1..N, j = 1..M_i)
    IQM    mean of the middle 50 % of the pooled scores {x_ij}: ``scipy.stats.trim_mean(x,
           0.25)``, which sorts the n scores and drops g = floor(0.25 n) from each end
           (n = 1..3: nothing dropped; n = 8: the 3rd..6th)
    B      number of bootstrap resamples; alpha = 1 - confidence

Bootstrap (two-stage): a resample draws N runs with replacement, then,
within each drawn run i, M_i episodes with replacement; the statistic is taken over the
pooled draw. The interval is the [alpha/2, 1 - alpha/2] percentile of the B statistics.
Randomness comes only from ``numpy.random.default_rng(seed)``: the same inputs and seed give
the same interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_RESAMPLES",
    "IntervalEstimate",
    "bootstrap_memory_bytes",
    "finite_runs",
    "iqm",
    "performance_profile",
    "probability_of_improvement",
    "trimmed_mean_rows",
    "two_stage_bootstrap_ci",
    "two_stage_resamples",
]

DEFAULT_RESAMPLES = 2000
_TRIM = {"iqm": 0.25, "mean": 0.0}


@dataclass(frozen=True)
class IntervalEstimate:
    """A point estimate with its bootstrap percentile interval (same unit as the scores)."""

    point: float
    low: float
    high: float
    n_runs: int
    n_scores: int

    def format(self, digits: int = 4) -> str:
        """'point [low, high]' with ``digits`` significant digits; '–' when undefined."""
        if not math.isfinite(self.point):
            return "–"
        if self.high - self.low <= 1e-12 * max(abs(self.point), 1e-300):
            return f"{self.point:.{digits}g}"
        return f"{self.point:.{digits}g} [{self.low:.{digits}g}, {self.high:.{digits}g}]"


def iqm(scores) -> float:
    """Interquartile mean of ``scores`` (any shape, pooled; NaN dropped), as
    ``scipy.stats.trim_mean(scores, 0.25)``; NaN when no finite score."""
    x = np.asarray(scores, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan
    return float(trimmed_mean_rows(x[None, :], 0.25)[0])


def trimmed_mean_rows(samples: np.ndarray, proportion: float) -> np.ndarray:
    """Trimmed mean of each row of ``samples`` (shape (B, n)), NaN entries meaning "absent".

    Per row with k finite values, drops floor(proportion k) from each end of the sorted
    values and averages the rest (scipy.stats.trim_mean's rule); NaN for a row with none.
    """
    if not 0.0 <= proportion < 0.5:
        raise ValueError(f"trim proportion must be in [0, 0.5), got {proportion}")
    ordered = np.sort(np.asarray(samples, dtype=float), axis=1)  # NaN sort last
    count = np.isfinite(ordered).sum(axis=1)
    cut = np.floor(proportion * count).astype(int)
    cumulative = np.concatenate([np.zeros((ordered.shape[0], 1)),
                                 np.cumsum(np.nan_to_num(ordered, nan=0.0), axis=1)], axis=1)
    rows = np.arange(ordered.shape[0])
    kept = count - 2 * cut
    total = cumulative[rows, count - cut] - cumulative[rows, cut]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(kept > 0, total / np.maximum(kept, 1), np.nan)


def finite_runs(runs: Sequence) -> list[np.ndarray]:
    """Each run as a 1-D float array of its finite scores; runs left empty are dropped."""
    cleaned = [np.asarray(r, dtype=float).ravel() for r in runs]
    cleaned = [r[np.isfinite(r)] for r in cleaned]
    return [r for r in cleaned if r.size]


def two_stage_resamples(runs: Sequence[np.ndarray], n_resamples: int,
                        rng: np.random.Generator) -> np.ndarray:
    """``n_resamples`` two-stage bootstrap draws of the pooled scores, shape (B, N W).

    Each row draws N runs with replacement, then within each drawn run i its M_i episodes with
    replacement; a drawn run contributes exactly M_i scores, the padding up to the widest run
    W is NaN (every statistic here reads NaN as absent). ``runs``: ``finite_runs`` output.
    """
    n_runs, widest = len(runs), max(r.size for r in runs)
    padded = np.full((n_runs, widest), np.nan)
    for i, r in enumerate(runs):
        padded[i, : r.size] = r
    sizes = np.array([r.size for r in runs])
    picked = rng.integers(0, n_runs, size=(n_resamples, n_runs))           # (B, N)
    draws = rng.random((n_resamples, n_runs, widest))                       # (B, N, W)
    episode = np.floor(draws * sizes[picked][..., None]).astype(int)       # < M_picked
    values = padded[picked[..., None], episode]                            # (B, N, W)
    values[np.arange(widest)[None, None, :] >= sizes[picked][..., None]] = np.nan
    return values.reshape(n_resamples, -1)


#: Peak bytes per element of the (B, N, W) resample arrays of ``two_stage_bootstrap_ci``
#: (draws, episode indices, values, then the sorted copy and cumulative sums of
#: ``trimmed_mean_rows``): 49 measured with tracemalloc (B = 2000, N = 20, W = 10), with margin.
_BOOTSTRAP_BYTES_PER_ELEMENT = 64


def bootstrap_memory_bytes(runs: Sequence, n_resamples: int) -> float:
    """Peak memory of ``two_stage_bootstrap_ci(runs, n_resamples=n_resamples)`` [bytes]:
    the resample arrays hold B x N x W elements (N runs, W the largest run)."""
    sizes = [np.asarray(r).size for r in runs]
    sizes = [n for n in sizes if n]
    if not sizes:
        return 0.0
    return float(n_resamples) * len(sizes) * max(sizes) * _BOOTSTRAP_BYTES_PER_ELEMENT


def two_stage_bootstrap_ci(runs: Sequence, statistic: str = "iqm",
                            n_resamples: int = DEFAULT_RESAMPLES, confidence: float = 0.95,
                            seed: int = 0) -> IntervalEstimate:
    """Point estimate and percentile bootstrap interval of ``statistic`` over pooled runs.

    Args:
        runs: one 1-D array of scores per run (NaN entries dropped; runs left empty are
            dropped). Scores in any unit; the result has the same unit.
        statistic: "iqm" (interquartile mean) or "mean".
        n_resamples: B >= 1 bootstrap resamples.
        confidence: interval coverage in (0, 1), e.g. 0.95.
        seed: seed of the resampling generator.

    Returns:
        The estimate on the observed pooled scores and the interval. One run: episodes are
        still resampled; one score in all: the interval is the point. No score: all NaN.
    """
    if statistic not in _TRIM:
        raise ValueError(f"statistic must be one of {sorted(_TRIM)}, got {statistic!r}")
    _check_resampling(n_resamples, confidence)
    cleaned = finite_runs(runs)
    n_scores = sum(r.size for r in cleaned)
    if not cleaned:
        return IntervalEstimate(math.nan, math.nan, math.nan, 0, 0)
    proportion = _TRIM[statistic]
    pooled = np.concatenate(cleaned)
    point = float(trimmed_mean_rows(pooled[None, :], proportion)[0])
    values = two_stage_resamples(cleaned, n_resamples, np.random.default_rng(seed))
    resampled = trimmed_mean_rows(values, proportion)
    alpha = 1.0 - confidence
    low, high = np.percentile(resampled, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return IntervalEstimate(point, float(low), float(high), len(cleaned), n_scores)


def _check_resampling(n_resamples, confidence) -> None:
    if int(n_resamples) != n_resamples or n_resamples < 1:
        raise ValueError(f"n_resamples must be an integer >= 1, got {n_resamples!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def _percentiles(samples: np.ndarray, confidence: float) -> tuple[np.ndarray, np.ndarray]:
    """The [alpha/2, 1 - alpha/2] percentiles along axis 0, ignoring NaN rows."""
    alpha = 1.0 - confidence
    low, high = np.nanpercentile(samples, [100 * alpha / 2, 100 * (1 - alpha / 2)], axis=0)
    return low, high


def _fraction_reaching(values: np.ndarray, thresholds: np.ndarray,
                       lower_is_better: bool) -> np.ndarray:
    """Per row of ``values`` (NaN = absent), the fraction of scores at or beyond each
    threshold: x <= tau (lower better) or x >= tau; shape (rows, T)."""
    count = np.isfinite(values).sum(axis=1)
    out = np.empty((values.shape[0], thresholds.size))
    with np.errstate(invalid="ignore"):
        for k, tau in enumerate(thresholds):
            reached = values <= tau if lower_is_better else values >= tau
            out[:, k] = reached.sum(axis=1) / np.where(count > 0, count, np.nan)
    return out


def performance_profile(runs: Sequence, thresholds, *, lower_is_better: bool,
                        n_resamples: int = DEFAULT_RESAMPLES, confidence: float = 0.95,
                        seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Score distribution (performance profile, Agarwal et al. 2021, Sec. 4) with intervals.

    The fraction of the pooled scores that reach each threshold tau (``x <= tau`` when lower
    is better, ``x >= tau`` otherwise), and its two-stage bootstrap percentile interval.

    Returns:
        ``(fraction, low, high)``, each of shape (T,) for T thresholds; all NaN when no score.
    """
    _check_resampling(n_resamples, confidence)
    tau = np.asarray(thresholds, dtype=float).ravel()
    cleaned = finite_runs(runs)
    if not cleaned:
        nan = np.full(tau.size, np.nan)
        return nan, nan.copy(), nan.copy()
    pooled = np.concatenate(cleaned)[None, :]
    point = _fraction_reaching(pooled, tau, lower_is_better)[0]
    values = two_stage_resamples(cleaned, n_resamples, np.random.default_rng(seed))
    low, high = _percentiles(_fraction_reaching(values, tau, lower_is_better), confidence)
    return point, low, high


def _improvement(x: np.ndarray, y: np.ndarray, lower_is_better: bool) -> float:
    """P(X better than Y) over all pairs, ties counted half (the Mann-Whitney U / (n m))."""
    x, y = x[np.isfinite(x)], np.sort(y[np.isfinite(y)])
    if not x.size or not y.size:
        return math.nan
    below = np.searchsorted(y, x, side="left")      # y < x
    at_or_below = np.searchsorted(y, x, side="right")
    ties = at_or_below - below
    wins = (y.size - at_or_below) if lower_is_better else below
    return float((wins.sum() + 0.5 * ties.sum()) / (x.size * y.size))


def probability_of_improvement(x_runs: Sequence, y_runs: Sequence, *, lower_is_better: bool,
                               n_resamples: int = DEFAULT_RESAMPLES,
                               confidence: float = 0.95, seed: int = 0) -> IntervalEstimate:
    """P(X > Y): the probability that a score of policy X is better than one of policy Y
    (Agarwal et al. 2021, Sec. 4, on one task), ties counted half, with a two-stage bootstrap
    percentile interval resampling X's and Y's runs independently.

    Returns:
        The estimate (0.5 = no difference) and interval; ``n_runs``/``n_scores`` are X's.
    """
    _check_resampling(n_resamples, confidence)
    xs, ys = finite_runs(x_runs), finite_runs(y_runs)
    if not xs or not ys:
        return IntervalEstimate(math.nan, math.nan, math.nan, len(xs), sum(r.size for r in xs))
    point = _improvement(np.concatenate(xs), np.concatenate(ys), lower_is_better)
    rng = np.random.default_rng(seed)
    x_values = two_stage_resamples(xs, n_resamples, rng)
    y_values = two_stage_resamples(ys, n_resamples, rng)
    resampled = np.array([_improvement(a, b, lower_is_better)
                          for a, b in zip(x_values, y_values)])
    low, high = _percentiles(resampled, confidence)
    return IntervalEstimate(point, float(low), float(high), len(xs), sum(r.size for r in xs))

"""IQM and the stratified bootstrap interval: hand-computed values, scipy's trim_mean,
reproducibility, resampling at the run level, and degenerate inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import trim_mean

from baselines.evaluation.stats import iqm, trimmed_mean_rows, two_stage_bootstrap_ci


def test_iqm_of_one_to_eight_is_mean_of_middle_half():
    assert iqm(np.arange(1, 9)) == pytest.approx(np.mean([3, 4, 5, 6])) == 4.5


@pytest.mark.parametrize("n", range(1, 14))
def test_iqm_matches_scipy_trim_mean_with_ties_and_odd_counts(n):
    scores = np.random.default_rng(n).integers(0, 4, size=n).astype(float)  # many ties
    assert iqm(scores) == pytest.approx(trim_mean(scores, 0.25), abs=1e-12)


def test_iqm_of_five_drops_one_each_side():
    # g = floor(0.25 * 5) = 1: mean of the 2nd..4th sorted values.
    assert iqm([10.0, -7.0, 1.0, 2.0, 3.0]) == pytest.approx(2.0)


def test_iqm_drops_nan_and_is_nan_when_empty():
    assert iqm([1.0, np.nan, 2.0, 3.0, 4.0]) == pytest.approx(trim_mean([1, 2, 3, 4], 0.25))
    assert math.isnan(iqm([])) and math.isnan(iqm([np.nan]))


def test_trimmed_mean_rows_with_padding_matches_scipy_per_row():
    rng = np.random.default_rng(0)
    rows = [rng.normal(size=k) for k in (1, 4, 7, 9)]
    padded = np.full((4, 9), np.nan)
    for i, row in enumerate(rows):
        padded[i, : row.size] = row
    expected = [trim_mean(row, 0.25) for row in rows]
    np.testing.assert_allclose(trimmed_mean_rows(padded, 0.25), expected, rtol=1e-12)
    np.testing.assert_allclose(trimmed_mean_rows(padded, 0.0), [r.mean() for r in rows])


def test_bootstrap_resamples_runs_not_pooled_episodes():
    # Two runs of constant scores 0 and 10: a resample is (0, 0), (0, 10), (10, 0) or
    # (10, 10), so its mean is 0, 5 or 10 with probabilities 1/4, 1/2, 1/4. The 95 %
    # interval is [0, 10]; the central 40 % (30th-70th percentile) is [5, 5]. Pooling the
    # four episodes instead would also give 2.5 and 7.5 (30th percentile 2.5).
    runs = [[0.0, 0.0], [10.0, 10.0]]
    wide = two_stage_bootstrap_ci(runs, "mean", 2000, 0.95, seed=1)
    assert (wide.point, wide.low, wide.high) == (5.0, 0.0, 10.0)
    central = two_stage_bootstrap_ci(runs, "mean", 2000, 0.40, seed=1)
    assert (central.low, central.high) == (5.0, 5.0)
    assert (wide.n_runs, wide.n_scores) == (2, 4)


def test_one_run_still_resamples_its_episodes():
    # Episodes 0 and 10 of one run: resampled means 0, 5, 10 with probabilities 1/4, 1/2, 1/4.
    estimate = two_stage_bootstrap_ci([[0.0, 10.0]], "iqm", 2000, seed=2)
    assert (estimate.point, estimate.low, estimate.high) == (5.0, 0.0, 10.0)


def test_bootstrap_is_reproducible_and_contains_the_point():
    rng = np.random.default_rng(7)
    runs = [rng.normal(loc=rng.normal(), size=m) for m in (10, 12, 8, 10, 11)]  # ragged
    first = two_stage_bootstrap_ci(runs, seed=5)
    again = two_stage_bootstrap_ci(runs, seed=5)
    other = two_stage_bootstrap_ci(runs, seed=6)
    assert first == again
    assert (first.low, first.high) != (other.low, other.high)
    assert first.point == pytest.approx(trim_mean(np.concatenate(runs), 0.25))
    assert first.low < first.point < first.high


def test_interval_covers_the_true_iqm_about_95_percent_of_the_time():
    # 10 runs whose offsets (between-run spread) dominate the episode noise; the true IQM of
    # the symmetric population is 0. A bootstrap ignoring the runs would cover far less.
    rng = np.random.default_rng(11)
    covered = pooled = 0
    trials = 200
    for trial in range(trials):
        runs = [rng.normal() + 0.3 * rng.normal(size=5) for _ in range(10)]
        estimate = two_stage_bootstrap_ci(runs, n_resamples=500, seed=trial)
        covered += estimate.low <= 0.0 <= estimate.high
        naive = two_stage_bootstrap_ci([np.concatenate(runs)], n_resamples=500, seed=trial)
        pooled += naive.low <= 0.0 <= naive.high
    assert 0.85 <= covered / trials <= 0.99  # measured 0.93
    assert pooled / trials < 0.8             # measured 0.64


def test_degenerate_inputs():
    single = two_stage_bootstrap_ci([[3.5]])
    assert (single.point, single.low, single.high, single.n_runs) == (3.5, 3.5, 3.5, 1)
    assert single.format() == "3.5"
    empty = two_stage_bootstrap_ci([[], [np.nan]])
    assert math.isnan(empty.point) and empty.n_runs == 0 and empty.format() == "–"
    constant = two_stage_bootstrap_ci([[2.0, 2.0], [2.0]])
    assert (constant.low, constant.high) == (2.0, 2.0)


@pytest.mark.parametrize(("kwargs", "message"), [({"statistic": "median"}, "statistic"),
                                                 ({"n_resamples": 0}, "n_resamples"),
                                                 ({"confidence": 1.0}, "confidence")])
def test_bad_arguments_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        two_stage_bootstrap_ci([[1.0, 2.0]], **kwargs)


def test_bootstrap_memory_estimate_bounds_the_measured_peak():
    import tracemalloc

    from baselines.evaluation.stats import bootstrap_memory_bytes

    rng = np.random.default_rng(0)
    runs = [rng.normal(size=n) for n in (12, 7, 12, 3, 9)]
    tracemalloc.start()
    try:
        two_stage_bootstrap_ci(runs, n_resamples=3000, seed=1)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    estimate = bootstrap_memory_bytes(runs, 3000)
    assert estimate == 3000 * 5 * 12 * 64
    assert peak <= estimate <= 2.5 * peak  # an upper bound, and not a wild one

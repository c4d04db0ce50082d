"""Performance profiles and probability of improvement (Agarwal et al. 2021, Sec. 4):
hand-computed values, scipy's Mann-Whitney U, symmetry, and the bootstrap intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from baselines.evaluation.stats import (
    performance_profile,
    probability_of_improvement,
    two_stage_bootstrap_ci,
)


def test_probability_of_improvement_hand_computed():
    # Pairs (x, y): (1,2) (1,4) (2,2)tie (2,4) (3,2) (3,4): x lower in 4, one tie.
    lower = probability_of_improvement([[1.0, 2.0, 3.0]], [[2.0, 4.0]], lower_is_better=True)
    assert lower.point == pytest.approx(4.5 / 6)
    # Higher is better: x wins only (3,2), plus the tie.
    higher = probability_of_improvement([[1.0, 2.0, 3.0]], [[2.0, 4.0]], lower_is_better=False)
    assert higher.point == pytest.approx(1.5 / 6)


def test_probability_of_improvement_is_mann_whitney_u_over_nm():
    rng = np.random.default_rng(3)
    x = np.round(rng.normal(0.0, 1.0, 23), 1)  # rounded: ties occur
    y = np.round(rng.normal(0.3, 1.0, 17), 1)
    u_x_greater = sps.mannwhitneyu(x, y, alternative="two-sided").statistic
    estimate = probability_of_improvement([x[:10], x[10:]], [y], lower_is_better=False,
                                          n_resamples=200)
    assert estimate.point == pytest.approx(u_x_greater / (x.size * y.size), rel=1e-12)
    assert estimate.low <= estimate.point <= estimate.high


def test_probability_of_improvement_is_antisymmetric_and_half_for_equal_samples():
    rng = np.random.default_rng(4)
    x, y = [rng.random(8), rng.random(5)], [rng.random(6)]
    forward = probability_of_improvement(x, y, lower_is_better=True, n_resamples=300, seed=1)
    backward = probability_of_improvement(y, x, lower_is_better=True, n_resamples=300, seed=1)
    assert forward.point + backward.point == pytest.approx(1.0, abs=1e-12)
    same = probability_of_improvement(x, x, lower_is_better=True, n_resamples=300)
    assert same.point == pytest.approx(0.5, abs=1e-12)


def test_probability_of_improvement_of_separated_samples_is_certain():
    estimate = probability_of_improvement([[1.0, 2.0], [1.5]], [[5.0, 6.0, 7.0]],
                                          lower_is_better=True, n_resamples=500)
    assert (estimate.point, estimate.low, estimate.high) == (1.0, 1.0, 1.0)
    none = probability_of_improvement([[np.nan]], [[1.0]], lower_is_better=True)
    assert math.isnan(none.point)


def test_performance_profile_hand_computed():
    runs = [[1.0, 2.0], [3.0, 4.0]]
    tau = [0.0, 1.0, 2.5, 4.0]
    lower, low, high = performance_profile(runs, tau, lower_is_better=True, n_resamples=400)
    np.testing.assert_allclose(lower, [0.0, 0.25, 0.5, 1.0])
    assert np.all(low <= lower + 1e-12) and np.all(lower <= high + 1e-12)
    higher, _, _ = performance_profile(runs, tau, lower_is_better=False, n_resamples=10)
    np.testing.assert_allclose(higher, [1.0, 1.0, 0.5, 0.25])


def test_performance_profile_is_monotone_and_its_interval_follows_the_data():
    rng = np.random.default_rng(5)
    runs = [rng.exponential(2.0, 12) for _ in range(4)]
    tau = np.linspace(0.0, 10.0, 41)
    fraction, low, high = performance_profile(runs, tau, lower_is_better=True,
                                              n_resamples=500, seed=2)
    assert np.all(np.diff(fraction) >= 0) and fraction[0] == 0.0 and fraction[-1] <= 1.0
    assert np.all(np.diff(low) >= -1e-12) and np.all(np.diff(high) >= -1e-12)
    # The resampling is the interval estimate's: at the median, the profile is about 1/2 and
    # the interval has the width of a binomial-like spread over 48 scores.
    median = np.median(np.concatenate(runs))
    at_median, lo_m, hi_m = performance_profile(runs, [median], lower_is_better=True,
                                                n_resamples=2000, seed=2)
    assert at_median[0] == pytest.approx(0.5, abs=1 / 48)
    assert 0.1 < hi_m[0] - lo_m[0] < 0.5


def test_profile_and_interval_share_the_resampling_stream():
    # Same runs and seed: the IQM interval and the profile come from the same resamples, so
    # a profile at a threshold above every score is exactly 1 in every resample.
    runs = [[1.0, 2.0, 3.0], [2.0]]
    fraction, low, high = performance_profile(runs, [10.0], lower_is_better=True, seed=7)
    assert (fraction[0], low[0], high[0]) == (1.0, 1.0, 1.0)
    assert two_stage_bootstrap_ci(runs, seed=7).n_scores == 4


def test_empty_input_gives_nan_profiles():
    fraction, low, high = performance_profile([[], [np.nan]], [1.0, 2.0], lower_is_better=True)
    assert np.isnan(fraction).all() and np.isnan(low).all() and np.isnan(high).all()
    with pytest.raises(ValueError, match="confidence"):
        performance_profile([[1.0]], [1.0], lower_is_better=True, confidence=1.0)

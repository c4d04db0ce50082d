"""Contracts of the passivity law's gains (6.10), (6.35), (6.20) that the mutation run found
unchecked: every gain is a positive finite real number, whichever way it is wrong; the
storage function (6.26) and its rate (6.30) take one state as well as a time series.
Written against the survivors of results/mutation/REPORT.md, group passivity_law."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.passivity.law import (
    THESIS_GAINS,
    PassivityGains,
    coordination_gain,
    gains_for_constellation,
    storage_function,
    storage_rate,
)
from sc_envs.constants import SOL_S
from sc_envs.envs.areostationary_phasing.core import spacing_errors
from sc_envs.envs.areostationary_phasing.params import AreostationaryParams

FIELDS = ("k_r", "k_v", "k_omega", "k_c_initial", "k_c_final", "c_decay", "formation_time_s")


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", [0, 0.0, -1.0, float("inf"), float("nan"), True, "1.0", None],
                         ids=["int0", "zero", "negative", "inf", "nan", "bool", "str", "none"])
def test_each_gain_must_be_a_positive_finite_number(name, bad):
    with pytest.raises(ValueError, match=f"PassivityGains.{name} must be a positive number"):
        PassivityGains(**{name: bad})


@pytest.mark.parametrize("name", FIELDS)
def test_each_gain_takes_an_integer_or_a_numpy_scalar(name):
    default = getattr(PassivityGains(), name)
    for value in (np.float32(default), np.float64(default)):
        assert getattr(PassivityGains(**{name: value}), name) == value
    if name not in ("k_c_initial", "k_c_final"):  # (6.20) ties the two k_c
        assert getattr(PassivityGains(**{name: 7}), name) == 7


@pytest.mark.parametrize("tolerance", [0.0, -0.01, float("inf"), float("nan")])
def test_the_size_rule_refuses_a_formation_tolerance_that_is_not_positive_and_finite(
        tolerance):
    with pytest.raises(ValueError, match="spacing_tolerance_rad must be positive"):
        gains_for_constellation(4, spacing_tolerance_rad=tolerance)


def test_the_size_rule_takes_a_tolerance_other_than_the_thesis_one():
    """A tolerance other than the thesis' 0.5 deg is accepted, and the gains keep (6.20)."""
    gains = gains_for_constellation(4, spacing_tolerance_rad=np.radians(2.0))
    assert gains.k_c_initial >= gains.k_c_final > 0


def _one_state(params, rng):
    """One (N, 4) state: radius and speed near the areostationary orbit, rate errors, and
    angles spaced by θ_d plus small spacing errors."""
    n = params.n_satellites
    theta = -params.spacing_desired_rad * np.arange(n) + 0.01 * rng.standard_normal(n)
    return np.column_stack([params.radius_desired_m + rng.normal(0.0, 100.0, n),
                            rng.normal(0.0, 0.1, n),
                            params.omega_desired_rad_s * (1.0 + 1e-3 * rng.standard_normal(n)),
                            theta])


def test_storage_function_and_its_rate_of_one_state_are_the_formulas_6_26_and_6_30():
    """Shapes (N, 4) -> scalar (the docstrings' (..., N, 4) -> (...)), values by hand."""
    params = AreostationaryParams()
    state = _one_state(params, np.random.default_rng(11))
    t = 40.0 * SOL_S
    k_c, k_c_dot = coordination_gain(t, THESIS_GAINS)
    d_omega = state[:, 2] - params.omega_desired_rad_s
    err = spacing_errors(params, state)
    expected_v = 0.5 * k_c * np.sum(d_omega**2) + 0.5 * np.sum(err**2)
    expected_rate = (-k_c * THESIS_GAINS.k_omega * np.sum(d_omega**2 / state[:, 0])
                     + 0.5 * k_c_dot * np.sum(d_omega**2))
    v = storage_function(state, t, params, THESIS_GAINS)
    rate = storage_rate(state, t, params, THESIS_GAINS)
    assert np.ndim(v) == 0 and np.ndim(rate) == 0
    np.testing.assert_allclose(v, expected_v, rtol=1e-12)
    np.testing.assert_allclose(rate, expected_rate, rtol=1e-12)
    assert rate < 0.0  # (6.30) with dk_c/dt <= 0

"""Contracts of the passivity law's gains (6.10), (6.35), (6.20) that the mutation run found
unchecked: every gain is a positive finite real number, whichever way it is wrong.
Written against the survivors of results/mutation/REPORT.md, group passivity_law."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.passivity.law import PassivityGains, gains_for_constellation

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

"""Contracts of the passivity law's gains (6.10), (6.35), (6.20) that the mutation run found
unchecked: every gain is a positive finite real number, whichever way it is wrong.
Written against the survivors of results/mutation/REPORT.md, group passivity_law."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.passivity.law import PassivityGains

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

"""The passivity law (6.10) read from an observation does not depend on the observation
scales (the same physical state observed with other scales gives the same thrust) nor on
the float width of the observation."""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.control.passivity.law import THESIS_GAINS, thrust_from_observation
from sc_envs.envs.areostationary_phasing.core import (
    OBS_DIM,
    OBS_HAS_AHEAD,
    OBS_HAS_BEHIND,
    OBS_RADIAL_SPEED,
    OBS_RADIUS_ERROR,
    OBS_RATE_ERROR,
    OBS_TIME_FRACTION,
)
from sc_envs.envs.areostationary_phasing.params import AreostationaryParams


def test_thrust_is_invariant_to_the_observation_scales():
    rng = np.random.default_rng(31)
    obs = rng.uniform(-0.5, 0.5, (6, OBS_DIM))
    obs[:, OBS_HAS_AHEAD] = [0, 1, 1, 1, 1, 1]
    obs[:, OBS_HAS_BEHIND] = [1, 1, 1, 1, 1, 0]
    obs[:, OBS_TIME_FRACTION] = np.linspace(0.1, 0.9, 6)
    base = AreostationaryParams()
    scales = {"radius_scale_m": 3.0, "radial_speed_scale_m_s": 2.5, "rate_scale_rad_s": 0.4}
    scaled = dataclasses.replace(base, **{k: getattr(base, k) * s for k, s in scales.items()})
    obs_scaled = obs.copy()
    for index, key in ((OBS_RADIUS_ERROR, "radius_scale_m"),
                       (OBS_RADIAL_SPEED, "radial_speed_scale_m_s"),
                       (OBS_RATE_ERROR, "rate_scale_rad_s")):
        obs_scaled[:, index] /= scales[key]
    np.testing.assert_allclose(thrust_from_observation(obs_scaled, scaled, THESIS_GAINS),
                               thrust_from_observation(obs, base, THESIS_GAINS),
                               rtol=1e-12, atol=1e-12 * np.abs(thrust_from_observation(
                                   obs, base, THESIS_GAINS)).max())


def test_a_float32_observation_is_computed_in_float64():
    """Env observations are float32; the law promotes them before adding r_d (~2e7 m)."""
    rng = np.random.default_rng(32)
    obs = rng.uniform(-0.5, 0.5, (6, OBS_DIM)).astype(np.float32)
    obs[:, OBS_TIME_FRACTION] = np.linspace(0.1, 0.9, 6)
    params = AreostationaryParams()
    single = thrust_from_observation(obs, params, THESIS_GAINS)
    double = thrust_from_observation(obs.astype(np.float64), params, THESIS_GAINS)
    assert single.dtype == np.float64
    np.testing.assert_allclose(single, double, rtol=1e-13, atol=1e-13 * np.abs(double).max())

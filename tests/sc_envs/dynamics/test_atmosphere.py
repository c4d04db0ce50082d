"""Static Harris-Priester density: table values, continuity, exact derivative, monotonicity."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics.atmosphere import (
    HARRIS_PRIESTER_ALTITUDE_M,
    HARRIS_PRIESTER_RHO_MAX_KG_M3,
    HARRIS_PRIESTER_RHO_MIN_KG_M3,
    density_and_derivative,
    density_kg_m3,
)

WEIGHTS = [0.0, 1.0 / 3.0, 0.5, 1.0]


def _blend(weight: float) -> np.ndarray:
    return (1 - weight) * HARRIS_PRIESTER_RHO_MIN_KG_M3 + weight * HARRIS_PRIESTER_RHO_MAX_KG_M3


def test_table_spot_values_montenbruck_gill():
    # Table 3.8 rows at 400 km and 1000 km [g/km^3] -> kg/m^3.
    i400 = np.flatnonzero(HARRIS_PRIESTER_ALTITUDE_M == 400e3)[0]
    assert HARRIS_PRIESTER_RHO_MIN_KG_M3[i400] == pytest.approx(2.249e-12, rel=1e-12)
    assert HARRIS_PRIESTER_RHO_MAX_KG_M3[i400] == pytest.approx(7.492e-12, rel=1e-12)
    assert HARRIS_PRIESTER_RHO_MIN_KG_M3[-1] == pytest.approx(1.150e-15, rel=1e-12)
    assert HARRIS_PRIESTER_RHO_MAX_KG_M3[-1] == pytest.approx(1.810e-14, rel=1e-12)
    assert HARRIS_PRIESTER_ALTITUDE_M.size == 50
    assert np.all(HARRIS_PRIESTER_RHO_MAX_KG_M3 >= HARRIS_PRIESTER_RHO_MIN_KG_M3)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_reproduces_blended_table_at_nodes(weight):
    rho = density_kg_m3(HARRIS_PRIESTER_ALTITUDE_M, max_weight=weight)
    np.testing.assert_allclose(rho, _blend(weight), rtol=1e-13)


def test_default_is_mean_of_min_and_max():
    np.testing.assert_allclose(density_kg_m3(HARRIS_PRIESTER_ALTITUDE_M), _blend(0.5), rtol=1e-13)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_continuous_at_every_table_height(weight):
    # One-sided limits at each table height, from first-order extrapolation of each side
    # (error ~ (delta/H)^2 < 1e-13 for delta = 1 mm and H >= 6.7 km); they must agree.
    delta = 1e-3  # m
    rho_lo, drho_lo = density_and_derivative(HARRIS_PRIESTER_ALTITUDE_M - delta, max_weight=weight)
    rho_hi, drho_hi = density_and_derivative(HARRIS_PRIESTER_ALTITUDE_M + delta, max_weight=weight)
    left_limit = rho_lo + delta * drho_lo
    right_limit = rho_hi - delta * drho_hi
    np.testing.assert_allclose(left_limit, right_limit, rtol=1e-11)
    np.testing.assert_allclose(right_limit, _blend(weight), rtol=1e-11)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_log_linear_between_table_heights(weight):
    mid = 0.5 * (HARRIS_PRIESTER_ALTITUDE_M[:-1] + HARRIS_PRIESTER_ALTITUDE_M[1:])
    nodes = _blend(weight)
    np.testing.assert_allclose(
        density_kg_m3(mid, max_weight=weight), np.sqrt(nodes[:-1] * nodes[1:]), rtol=1e-12
    )


@pytest.mark.parametrize("weight", WEIGHTS)
def test_derivative_matches_central_difference(weight):
    rng = np.random.default_rng(11)
    h = rng.uniform(50e3, 1500e3, 400)  # includes the continued layers outside 100-1000 km
    # Keep the FD stencil inside one layer: move points off the table heights.
    near = np.min(np.abs(h[:, None] - HARRIS_PRIESTER_ALTITUDE_M[None, :]), axis=1) < 10.0
    h = np.where(near, h + 50.0, h)
    step = 0.1  # m
    rho, drho = density_and_derivative(h, max_weight=weight)
    fd = (density_kg_m3(h + step, max_weight=weight)
          - density_kg_m3(h - step, max_weight=weight)) / (2 * step)
    rel = np.abs(fd - drho) / np.abs(drho)
    assert rel.max() < 1e-6
    assert np.all(rho > 0)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_strictly_decreasing(weight):
    h = np.linspace(50e3, 1500e3, 20001)
    rho, drho = density_and_derivative(h, max_weight=weight)
    assert np.all(np.diff(rho) < 0)
    assert np.all(drho < 0)


def test_shapes_and_batch():
    h = np.linspace(150e3, 900e3, 12).reshape(3, 4)
    rho, drho = density_and_derivative(h)
    assert rho.shape == drho.shape == (3, 4)
    loop = np.array([[density_kg_m3(hij) for hij in row] for row in h])
    np.testing.assert_array_equal(rho, loop)
    assert np.ndim(density_kg_m3(400e3)) == 0


@pytest.mark.parametrize("weight", [-0.1, 1.5])
def test_rejects_bad_weight(weight):
    with pytest.raises(ValueError, match="max_weight"):
        density_kg_m3(400e3, max_weight=weight)

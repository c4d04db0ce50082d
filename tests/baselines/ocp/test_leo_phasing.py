"""Centralised LEO constellation phasing (5.1)-(5.15) on the PTR engine.

Fast: the stacked N-satellite dynamics equal the single-satellite kernel per block, their
Jacobians match central finite differences and are block diagonal; the signed spacing
angle is right on a known configuration. Slow (one module-scoped solve per method,
separable and centralized): a 3-satellite phasing with a 0.3 N thruster (about 23 h
instead of the thesis case's ~41 h), checked by
open-loop propagation and 10 coasting orbits: every neighbour spacing within 0.5 deg of
120 deg, every e <= 1e-3, the altitude band, and uneven propellant use. The thesis case (4
satellites, 0.1 N) is in ``benchmarks/bench_orbits.py`` and ``results/orbits``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.ocp.orbit.leo_phasing import LeoPhasingProblem, solve_leo_phasing, spacing_history
from baselines.scp.engine import Guess
from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.orbital import leo_rhs
from sc_envs.spacecraft import LowThrustSmallsat

MU = MU_EARTH_M3_S2


def _problem(n: int = 3) -> LeoPhasingProblem:
    vehicle = LowThrustSmallsat()
    rng = np.random.default_rng(3)
    states = []
    for i in range(n):
        r, v = circular_elements_to_rv(R_EARTH_M + 600e3 + 10e3 * i, 0.01 * i, 0.0, 0.7 * i, MU)
        states.append(np.concatenate([r, v + rng.normal(scale=5.0, size=3), [100.0 - i]]))
    x0 = np.concatenate(states)
    guess = Guess(np.tile(x0, (5, 1)), np.zeros((5, 3 * n)), 1000.0)
    return LeoPhasingProblem(x0, n, R_EARTH_M + 600e3, R_EARTH_M + 300e3, R_EARTH_M + 900e3,
                             vehicle, 80.0, guess)


def test_stacked_dynamics_are_the_single_satellite_kernel_per_block():
    prob = _problem(3)
    u = np.random.default_rng(0).normal(scale=0.05, size=9)
    f = prob.dynamics(prob.x0, u)
    for i in range(3):
        expected = leo_rhs(prob.x0[7 * i:7 * i + 7], u[3 * i:3 * i + 3], prob.vehicle, j2=False,
                           drag=False)
        np.testing.assert_allclose(f[7 * i:7 * i + 7], expected, rtol=1e-15)


def test_stacked_jacobians_match_finite_differences_and_are_block_diagonal():
    prob = _problem(3)
    x = prob.x0
    u = np.random.default_rng(1).normal(scale=0.05, size=9)
    a, b = prob.jacobians(x[None], u[None])
    a, b = a[0], b[0]
    steps = np.tile([1.0] * 3 + [1e-3] * 3 + [1e-4], 3)
    a_fd = np.stack([(prob.dynamics(x + h * e, u) - prob.dynamics(x - h * e, u)) / (2 * h)
                     for h, e in zip(steps, np.eye(21), strict=True)], axis=1)
    b_fd = np.stack([(prob.dynamics(x, u + 1e-5 * e) - prob.dynamics(x, u - 1e-5 * e)) / 2e-5
                     for e in np.eye(9)], axis=1)
    np.testing.assert_allclose(a * steps, a_fd * steps, atol=1e-9 * np.max(np.abs(a_fd * steps)))
    np.testing.assert_allclose(b, b_fd, atol=1e-8 * np.max(np.abs(b_fd)))
    mask = np.kron(np.eye(3), np.ones((7, 7))) == 0
    assert np.all(a[mask] == 0.0)
    assert np.all(b[np.kron(np.eye(3), np.ones((7, 3))) == 0] == 0.0)


def test_spacing_history_signed_angles():
    angles = np.radians([10.0, 100.0, 220.0])
    x = np.concatenate([np.concatenate([[math.cos(a), math.sin(a), 0.0], np.zeros(4)])
                        for a in angles])[None]
    gaps = np.degrees(spacing_history(x, 3, [0.0, 0.0, 1.0]))
    np.testing.assert_allclose(gaps[0], [90.0, 120.0], atol=1e-12)
    np.testing.assert_allclose(np.degrees(spacing_history(x, 3, [0.0, 0.0, -1.0]))[0],
                               [-90.0, -120.0], atol=1e-12)


def test_invalid_arguments_raise_value_error():
    with pytest.raises(ValueError, match="n must be"):
        solve_leo_phasing(1)
    with pytest.raises(ValueError, match="altitude_km"):
        solve_leo_phasing(3, altitude_km=950.0)
    with pytest.raises(ValueError, match="method"):
        solve_leo_phasing(3, method="decentralised")


@pytest.fixture(scope="module", params=["separable", "centralized"])
def three_satellites(request):
    return solve_leo_phasing(3, vehicle=LowThrustSmallsat(thrust_max_N=0.3),
                             method=request.param)


@pytest.mark.slow
def test_three_satellite_phasing_meets_acceptance(three_satellites):
    res = three_satellites
    assert res.converged, res.scp.message
    assert res.spacing_err_deg_max <= 0.5
    assert res.e_max_coast <= 1e-3
    assert res.check.altitude_min_m >= 300e3 and res.check.altitude_max_m <= 900e3
    assert res.check.thrust_excess <= 1e-3
    # The two outer satellites travel the largest phase and spend the most propellant.
    prop = res.propellant_kg
    assert prop[1] < min(prop[0], prop[2])
    # Not faster than the bang-bang along-track drift bound for the largest offset (120 deg)
    # with the full thrust acceleration: t >= sqrt(4 dtheta a / (3 a_T)).
    radius = R_EARTH_M + 600e3
    t_bang = math.sqrt(4.0 * math.radians(120.0) * radius / (3.0 * 0.3 / 100.0))
    assert res.final_time_s >= 0.9 * t_bang

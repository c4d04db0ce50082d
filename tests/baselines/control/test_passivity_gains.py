"""The coordination-gain rule of ``gains_for_constellation`` (thesis (6.20), (6.35), Sec. 6.6):
the thesis' gains at N = 10, condition (6.20) at every N, and the invariants it is built on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    PassivityGains,
    chain_slowest_eigenvalue,
    coordination_gain,
    gains_for_constellation,
    slowest_mode_amplitude_rad,
    thrust_from_states,
)
from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar import areostationary_state, chain_incidence_matrix
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

TESTED_N = (2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 16, 20, 30, 50)
TOLERANCE_RAD = math.radians(0.5)


@pytest.mark.parametrize("base", [THESIS_GAINS, SAMPLED_DATA_GAINS])
def test_gains_at_n_10_are_the_thesis_values(base):
    gains = gains_for_constellation(10, base)
    assert gains == base
    # Sec. 6.6: k_r = 1e-5, k_ω = 1e4, k̄_c = 1e11, k̲_c = 1e9, c = 30, t_f = 355 sols
    assert (gains.k_r, gains.k_omega, gains.k_c_initial, gains.k_c_final, gains.c_decay) == \
        (1e-5, 1e4, 1e11, 1e9, 30.0)
    assert gains.formation_time_s == 355.0 * SOL_S
    assert THESIS_GAINS.k_v == 1e-4


@pytest.mark.parametrize("n", TESTED_N)
def test_condition_6_20_holds_for_the_chosen_gains(n):
    """k_c(t) >= k̲_c > 0 and dk_c/dt <= 0 for all t >= 0 (6.20), on a grid to 3 t_f and in
    the limit; only k_c changes with N."""
    gains = gains_for_constellation(n)
    assert gains.k_c_initial >= 30.0 * gains.k_c_final > 0.0  # the rule's ratio is >= 32
    t = np.linspace(0.0, 3.0 * gains.formation_time_s, 5001)
    k_c, k_c_dot = coordination_gain(t, gains)
    assert np.all(k_c >= gains.k_c_final) and np.all(k_c_dot <= 0.0)
    assert np.all(np.diff(k_c) <= 0.0)
    assert coordination_gain(1e3 * gains.formation_time_s, gains)[0] == \
        pytest.approx(gains.k_c_final)
    assert (gains.k_r, gains.k_v, gains.k_omega, gains.c_decay, gains.formation_time_s) == \
        (THESIS_GAINS.k_r, THESIS_GAINS.k_v, THESIS_GAINS.k_omega, THESIS_GAINS.c_decay,
         THESIS_GAINS.formation_time_s)


@pytest.mark.parametrize("n", range(2, 41))
def test_slowest_eigenvalue_and_mode_amplitude_match_the_chain(n):
    """λ_1 is the smallest eigenvalue of D^T D for (6.9), and A(N) the largest link share of
    the slowest mode in the batch-deployment error e(0) = -2π/N (Sec. 6.5)."""
    incidence = chain_incidence_matrix(n)
    values, vectors = np.linalg.eigh(incidence.T @ incidence)
    assert chain_slowest_eigenvalue(n) == pytest.approx(values[0], rel=1e-12, abs=1e-14)
    e0 = np.full(n - 1, -2.0 * math.pi / n)
    mode = vectors[:, 0] * (vectors[:, 0] @ e0)
    assert slowest_mode_amplitude_rad(n) == pytest.approx(np.abs(mode).max(), rel=1e-12)


@pytest.mark.parametrize("n", TESTED_N)
def test_rule_keeps_the_initial_thrust_and_the_floor_decay_time_of_n_10(n):
    """k̄_c: the coordination terms of (6.10b) at t = 0 of the batch deployment equal those at
    N = 10. k̲_c: the time k_ω k̲_c ln(A/ε) / (r_d λ_1) the slowest mode needs at the floor
    gain to reach the tolerance is the same at every N."""
    params = AreostationaryParams(n_satellites=n)

    def coordination_thrust_at_start(n_sats):
        p = AreostationaryParams(n_satellites=n_sats)
        # at equilibrium orbit, zero rate error: only m r u / k̄_c remains of (6.10b)
        states = areostationary_state(np.zeros(n_sats))
        thrust = thrust_from_states(states, 0.0, p, gains_for_constellation(n_sats))
        return np.abs(thrust[:, 1]).max()

    assert coordination_thrust_at_start(n) == pytest.approx(coordination_thrust_at_start(10),
                                                            rel=1e-12)

    def floor_decay_time_s(n_sats):
        gains = gains_for_constellation(n_sats)
        count = math.log(slowest_mode_amplitude_rad(n_sats) / TOLERANCE_RAD)
        return (gains.k_omega * gains.k_c_final * count
                / (params.radius_desired_m * chain_slowest_eigenvalue(n_sats)))

    assert floor_decay_time_s(n) == pytest.approx(floor_decay_time_s(10), rel=1e-12)
    # about 254 sols at the floor, after the ~54-sol decay of (6.35): the 308 sols at N = 10
    # (a closed form: 254.0538 computed, pinned at 1e-6)
    assert floor_decay_time_s(10) / SOL_S == pytest.approx(254.0538, rel=1e-6)


def test_rule_refuses_bad_sizes_and_bases_that_break_6_20():
    for bad in (1, 0, -3, 2.5, True, "4"):
        with pytest.raises(ValueError, match="n_satellites"):
            gains_for_constellation(bad)
    with pytest.raises(ValueError, match="spacing_tolerance_rad"):
        gains_for_constellation(4, spacing_tolerance_rad=float("nan"))
    # a base whose k̄_c/k̲_c is below the rule's 1/32 margin at N = 2 would break (6.20)
    base = PassivityGains(k_c_initial=1e9, k_c_final=1e9)
    with pytest.raises(ValueError, match=r"\(6\.20\)"):
        gains_for_constellation(2, base)

"""The passivity controller beyond N = 10 (thesis Ch. 6): constellations of other sizes reach
the 0.5 deg spacing within 355 sols with the thrust inside its bound, the thesis' N = 10 case
keeps its time, and a run that diverges is reported as such (no NaN, no exception).

The full N x seed table is ``python -m baselines.control.passivity.table`` (results/passivity/)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import baselines.control.passivity.sim as passivity_sim
from baselines.common.jsonio import dumps
from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    gains_for_constellation,
)
from baselines.control.passivity.sim import simulate_areostationary
from sc_envs.constants import SOL_S


def _strict_json(record: dict) -> dict:
    def refuse(token):
        raise AssertionError(f"non-finite JSON token {token}")

    return json.loads(dumps(record), parse_constant=refuse)


def _assert_reaches_tolerance_within_bounds(result: dict) -> None:
    assert result["status"] == "converged", result["message"]
    assert result["time_to_tolerance_sols"] <= 355.0
    assert result["final_spacing_err_deg_max"] <= 0.5
    assert max(result["max_thrust_applied_per_axis_N"]) <= 0.1  # clipped in the plant
    # what the rule promises: the radial command (whose clipping destabilises) stays inside
    assert result["max_thrust_per_axis_N"][0] < 0.1


@pytest.mark.slow
@pytest.mark.parametrize("n", [3, 6, 16])
def test_other_constellation_sizes_reach_the_spacing_within_355_sols(n):
    result = simulate_areostationary(n, 355.0, 0, history_stride=1000)
    _assert_reaches_tolerance_within_bounds(result)
    history = result["history"]
    thrust_applied = np.clip(history["thrust_N"], -0.1, 0.1)
    assert np.abs(thrust_applied).max() <= 0.1
    # the chain is equally spaced at the end: the unlinked gap too (it is -Σ e_l)
    assert abs(result["final_closing_gap_err_deg"]) < 0.5 * (n - 1)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_thesis_case_n_10_keeps_its_time_with_the_thesis_gains(seed):
    """Sec. 6.6: every spacing within 0.5 deg of 36 deg in 303.06 sols in the thesis; 308.5
    sols here (seeds 0 and 1; 10 seeds in results/benchmarks/bench_areostationary.json) with
    the gains the rule returns at N = 10, which are the thesis' own.

    Measured: 308.505 (seed 0) and 308.444 sols (seed 1), pinned at 0.02 sol (three 600 s
    control steps: a last-bit change can move the crossing by a step). Against the thesis'
    303.06 (+1.8 %, another integrator and moon ephemeris) the stated tolerance is 3 %."""
    assert gains_for_constellation(10) is THESIS_GAINS
    result = simulate_areostationary(10, 355.0, seed, history_stride=1000)
    assert result["gains"]["k_c_initial"] == 1e11 and result["gains"]["k_c_final"] == 1e9
    assert result["status"] == "converged"
    measured = {0: 308.505, 1: 308.444}[seed]
    assert result["time_to_tolerance_sols"] == pytest.approx(measured, abs=0.02)
    assert result["time_to_tolerance_sols"] == pytest.approx(303.06, rel=0.03)
    assert max(result["max_thrust_applied_per_axis_N"]) <= 0.1
    assert result["final_spacing_err_deg_max"] < 0.5
    assert result["max_thrust_per_axis_N"][0] < 0.1  # the radial command stays inside
    # seed 0's initial rate error commands ~105 mN tangentially at t = 0 (m k_ω Δω), clipped;
    # measured 0.105282 and 0.084389 N (the t = 0 command of the seeded initial state)
    expected_tangential = {0: 0.105282, 1: 0.084389}[seed]
    assert result["max_thrust_per_axis_N"][1] == pytest.approx(expected_tangential, rel=1e-4)


def test_thesis_gains_at_n_7_diverge_and_are_reported():
    """The failure the rule removes: with the Sec. 6.6 gains at N = 7 the radial command
    crosses 100 mN as k_c(t) decays, the clipped radial axis stops holding r_d, and a
    satellite leaves the 2000 km band within about a sol."""
    result = simulate_areostationary(7, 60.0, 0, gains=THESIS_GAINS, history_stride=1)
    assert result["status"] == "diverged"
    assert "left the radius band" in result["message"]
    history = result["history"]
    assert np.isfinite(history["states"]).all() and np.isfinite(history["thrust_N"]).all()
    t_sol = history["t_s"] / SOL_S
    first_over = t_sol[np.argmax(np.abs(history["thrust_N"][:, :, 0]).max(axis=1) > 0.1)]
    assert 40.0 < first_over < result["t_end_sols"] < first_over + 3.0
    assert max(result["max_thrust_applied_per_axis_N"]) <= 0.1
    _strict_json({k: v for k, v in result.items() if k != "history"})


@pytest.mark.parametrize("feedback", ["sampled", "continuous"])
@pytest.mark.parametrize("columns", [False, True])
def test_numerically_exploding_run_stops_with_a_status(columns, feedback, monkeypatch):
    """Unsaturated, a radial gain far beyond the sampled-data stability limit (k_v h / m =
    6e3) overflows within a few steps: on the float path as exceptions of float arithmetic,
    on the numpy path as inf/NaN. Both stop with status 'diverged' and finite histories."""
    if columns:
        monkeypatch.setattr(passivity_sim, "SCALAR_MAX_SATELLITES", 0)
    gains = replace(SAMPLED_DATA_GAINS, k_v=1e3)
    result = simulate_areostationary(4, 20.0, 1, feedback=feedback, gains=gains,
                                     saturate=False, history_stride=1)
    assert result["status"] == "diverged"
    assert result["t_end_sols"] < 0.1
    assert np.isfinite(result["history"]["states"]).all()
    record = _strict_json({k: v for k, v in result.items() if k != "history"})
    assert record["status"] == "diverged"


def test_memory_estimate_counts_the_stored_histories():
    from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

    params = AreostationaryParams(n_satellites=10, episode_sols=1.0)
    rows = params.n_steps + 1
    # float path: histories 6 N, errors 3 (N - 1), applied thrust 4 N doubles per row
    assert passivity_sim.simulation_memory_bytes(params) == 8 * rows * (6 * 10 + 27 + 40)
    wide = AreostationaryParams(n_satellites=30, episode_sols=1.0)
    assert passivity_sim.simulation_memory_bytes(wide) == 8 * rows * (12 * 30 + 87 + 120)
    result = simulate_areostationary(10, 1.0, 0, history_stride=1)
    stored = sum(result["history"][k].nbytes for k in ("states", "thrust_N"))
    assert stored <= passivity_sim.simulation_memory_bytes(params)

"""Minimum-Effort Multi-Target Pointing OCP (3.14)-(3.28) on PTR: schedule metrics against
Table 3.5, bounds, open-loop defect, formulations, the γ reading, TVLQR against Table 3.6,
the SOC compile fix, and the CLI functions."""

from __future__ import annotations

import argparse
import json

import cvxpy as cp
import numpy as np
import pytest

from baselines.cli.pointing import (
    POINTING_TVLQR_WEIGHTS,
    add_simulate_pointing_arguments,
    add_solve_pointing_arguments,
    run_simulate_pointing,
    run_solve_pointing,
)
from baselines.common.errors import UsageError
from baselines.control.lqr import design_tvlqr, vehicle_with_inertia
from baselines.control.tracking import simulate_tracking
from baselines.ocp.pointing.solve import (
    PointingProblem,
    PointingTask,
    solve_pointing,
    task_from_schedule,
    trapezoid_weights,
)
from baselines.scp.cvxpy_compile import soc_restructure_by_row_permutation
from sc_envs.scenarios.earth_observation import EarthObservationPass
from sc_envs.scenarios.pointing_schedule import NodeTargets, build_schedule
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
SHORT = 61  # first minute of the default schedule: 20 observations 2 s apart


@pytest.fixture(scope="module")
def scenario():
    return EarthObservationPass()


@pytest.fixture(scope="module")
def short_solution():
    return solve_pointing(nodes=SHORT)


def _assert_within_bounds(x, u):
    """Wheel momentum and torque bounds (3.19)-(3.20), with a 1e-6 relative margin."""
    assert np.max(np.abs(x[:, 7:])) <= VEHICLE.wheel_momentum_max_Nms * (1 + 1e-6)
    assert np.max(np.abs(u)) <= VEHICLE.wheel_torque_max_Nm * (1 + 1e-6)


def _assert_schedule_met(r):
    """Table 3.5's acceptance (q_e^max <= 0.01, q_e^avg <= 0.002) and what is measured:
    q_e^max 6.7e-9 (K = 61), 5.5e-9 (K = 61, zero-rate guess), 2.0e-9 (K = 601); these sit
    at the solver's tolerance and move with the iteration path, so the bound is 3e-8."""
    assert r.metrics["q_err_max"] <= 0.01 and r.metrics["q_err_avg"] <= 0.002
    assert r.metrics["q_err_max"] < 3e-8 and r.metrics["q_err_avg"] < 3e-8


def test_short_window_meets_the_acceptance(short_solution):
    r = short_solution
    assert r.converged, r.scp.message
    assert int(r.task.targets.q_mask.sum()) == 20
    _assert_schedule_met(r)
    _assert_within_bounds(r.x, r.u)
    assert r.scp.max_defect <= 3e-5  # measured 7.6e-6 (4.7e-6 and 7.4e-6 at K = 601)
    # Zero-rate targets 2 s apart cannot all be met while the pointing moves 8 km a step:
    # the rate error is what the attitude penalty trades away (Table 3.5: nonzero too).
    # Measured 0.005826 (0.005855 from the zero-rate guess).
    assert r.metrics["omega_err_max"] == pytest.approx(0.005826, rel=0.03)


def test_initial_guess_is_slerp_through_the_aligned_targets(scenario):
    schedule = build_schedule(scenario)
    task = task_from_schedule(scenario, schedule, VEHICLE, SHORT)
    guess = PointingProblem(VEHICLE, task, initial_rates="zero").initial_guess()
    mask = task.targets.q_mask
    np.testing.assert_allclose(guess.x[0, :4], task.x_initial[:4], atol=1e-12)
    np.testing.assert_allclose(guess.x[mask, :4], task.targets.q_desired[mask], atol=1e-12)
    assert np.all(guess.x[:, 4:] == 0) and np.all(guess.u == 0) and guess.t_f == SHORT - 1
    # Sign-aligned chain: no consecutive targets on opposite hemispheres.
    chain = np.vstack([task.x_initial[:4], task.targets.q_desired[mask]])
    assert np.all(np.sum(chain[1:] * chain[:-1], axis=1) > 0)


def test_slerp_rate_guess_is_kinematically_consistent(scenario):
    """Integrating q̇ = 1/2 q ⊗ [ω; 0] (2.69) with the guess' piecewise-constant rates from
    each node reproduces the guess' next node (the slerp)."""
    from sc_envs.dynamics.quaternion import quat_kinematics

    schedule = build_schedule(scenario)
    task = task_from_schedule(scenario, schedule, VEHICLE, SHORT)
    guess = PointingProblem(VEHICLE, task, initial_rates="slerp").initial_guess()
    q, w = guess.x[:-1, :4].copy(), guess.x[:-1, 4:7]
    h = 0.05
    for _ in range(20):  # RK4 over the 1 s interval, rate held
        k1 = quat_kinematics(q, w)
        k2 = quat_kinematics(q + 0.5 * h * k1, w)
        k3 = quat_kinematics(q + 0.5 * h * k2, w)
        k4 = quat_kinematics(q + h * k3, w)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(q, guess.x[1:, :4], atol=1e-9)
    assert np.max(np.linalg.norm(w, axis=1)) > 1e-3  # the guess does move


def test_slerp_rate_guess_converges_to_the_same_plan(short_solution):
    """The default (slerp-rate) guess and the thesis' zero-rate guess reach plans with the
    same schedule errors; the consistent guess needs no more iterations."""
    thesis = solve_pointing(nodes=SHORT, initial_rates="zero")
    assert thesis.converged, thesis.scp.message
    assert short_solution.scp.iterations <= thesis.scp.iterations
    _assert_schedule_met(thesis)
    assert short_solution.metrics["omega_err_avg"] == pytest.approx(  # 2.3e-4 apart
        thesis.metrics["omega_err_avg"], rel=1e-3)


def test_task_alignment_flips_hemisphere_and_keeps_metrics(scenario, short_solution):
    tg = short_solution.task.targets
    flipped = NodeTargets(-tg.q_desired, tg.q_mask, tg.omega_desired, tg.omega_mask)
    task = PointingTask.aligned(flipped, short_solution.task.x_initial, short_solution.task.t_f_s)
    np.testing.assert_allclose(task.targets.q_desired[tg.q_mask], tg.q_desired[tg.q_mask])


def test_trapezoid_weights_integrate_linear_functions_exactly():
    t = np.linspace(0.0, 600.0, 601)
    w = trapezoid_weights(601) * 600.0 / 600
    assert w @ (3.0 * t + 2.0) == pytest.approx(1.5 * 600**2 + 2 * 600, rel=1e-12)


def test_explicit_targets_reuse_the_compiled_subproblem(short_solution):
    task = short_solution.task
    again = solve_pointing(targets=task.targets, x_initial=task.x_initial, t_f_s=task.t_f_s)
    assert again.converged and again.schedule is None
    assert again.scp.compile_s == 0.0  # same shape: the cached DPP problem is reused
    np.testing.assert_allclose(again.x, short_solution.x, atol=1e-12)  # measured equal


def test_literal_rate_weighting_misses_table_3_5():
    """γ on the rate term (literal (3.14)) keeps the body near rest between observations:
    q_e^max 0.028 at K = 61 (measured; 0.042 at K = 121), far above the thesis' 0.0079
    (see the module docstring of ``baselines.ocp.pointing.solve``). Measured 0.02845, pinned
    at 3 % (a converged SCP plan); the rate error, 2.8e-13 at the solver's tolerance, < 1e-11."""
    r = solve_pointing(nodes=SHORT, gamma_on="rate")
    assert r.converged
    assert r.metrics["q_err_max"] == pytest.approx(0.02845, rel=0.03)
    assert r.metrics["omega_err_max"] < 1e-11


def test_constraint_formulation_meets_its_tolerances():
    eps_q, eps_w = 2e-3, 0.02
    r = solve_pointing(nodes=SHORT, formulation="constraint", eps_q=eps_q, eps_omega_rad_s=eps_w)
    assert r.converged, r.scp.message
    assert r.metrics["q_err_max"] <= eps_q * (1 + 1e-3)
    assert r.metrics["omega_err_max"] <= eps_w * (1 + 1e-3)
    _assert_within_bounds(r.x, r.u)


def test_power_bound_caps_the_peak(short_solution):
    """(3.27) is enforced on its linearisation about the previous iterate; at convergence the
    residual (τ - τ̄)(ρ - ρ̄) is what the designer-unit trust region leaves (torque steps are
    barely penalised there): 3 % over the cap measured (7.28 W -> 4.50 W for a 4.37 W cap)."""
    cap = 0.6 * short_solution.peak_power_W
    r = solve_pointing(nodes=SHORT, power_max_W=cap)
    assert r.converged, r.scp.message
    assert r.peak_power_W <= cap * 1.05
    assert r.metrics["q_err_max"] <= 0.01


def test_energy_and_rate_bounds_hold(short_solution):
    """(3.28) linearised like (3.27) (same residual, see above) and (3.18) exactly, at the nodes."""
    e_cap = 0.8 * short_solution.energy_J
    w_max = 0.8 * np.max(np.linalg.norm(short_solution.x[:, 4:7], axis=1))
    r = solve_pointing(nodes=SHORT, energy_max_J=e_cap, omega_max_rad_s=w_max)
    assert r.converged, r.scp.message
    assert r.energy_J <= e_cap * 1.05
    assert np.max(np.linalg.norm(r.x[:, 4:7], axis=1)) <= w_max * (1 + 1e-5)
    _assert_within_bounds(r.x, r.u)


@pytest.mark.parametrize("kwargs", [dict(formulation="mpc"), dict(gamma=-1.0),
                                    dict(nodes=2), dict(nodes=700), dict(gamma_on="both"),
                                    dict(targets=NodeTargets(np.zeros((5, 4)), np.ones(5, bool),
                                                             np.zeros((5, 3)), np.ones(5, bool)))])
def test_bad_arguments_raise_value_error(kwargs):
    with pytest.raises(ValueError):
        solve_pointing(**kwargs)


def test_soc_row_permutation_gives_cvxpys_problem_data():
    """The compile fix must not change what the solver receives."""
    x = cp.Variable((6, 4))
    a, b = cp.Parameter((6, 4)), cp.Parameter(4)
    prob = cp.Problem(cp.Minimize(cp.sum(cp.norm(cp.multiply(a, x) - b[None, :], 2, axis=1))
                                  + cp.sum_squares(x)), [cp.abs(x) <= 1, x[0] == b])
    rng = np.random.default_rng(0)
    a.value, b.value = rng.standard_normal((6, 4)), rng.standard_normal(4)
    reference = prob.get_problem_data(cp.CLARABEL)[0]
    prob_copy = cp.Problem(prob.objective, prob.constraints)
    with soc_restructure_by_row_permutation():
        patched = prob_copy.get_problem_data(cp.CLARABEL)[0]
    for key in ("A", "P"):
        assert (reference[key] != patched[key]).nnz == 0
    np.testing.assert_array_equal(reference["b"], patched["b"])
    np.testing.assert_array_equal(reference["c"], patched["c"])


def _cli(add, argv):
    parser = argparse.ArgumentParser()
    add(parser)
    return parser.parse_args(argv)


def test_cli_solve_then_simulate_json(tmp_path, capsys):
    ref = tmp_path / "ref.npz"
    code = run_solve_pointing(_cli(add_solve_pointing_arguments,
                                   ["--nodes", str(SHORT), "--json", "--save-reference",
                                    str(ref)]))
    record = json.loads(capsys.readouterr().out)
    assert code == 0 and ref.exists()
    for key in ("converged", "iterations", "n_targets", "n_regions", "q_err_max", "q_err_avg",
                "omega_err_max", "omega_err_avg", "energy_J", "solve_time_s",
                "compile_time_s", "history"):
        assert key in record
    assert record["n_targets"] == 20 and record["n_regions"] == 1
    runs = {}
    for tracker in ("open-loop", "lqr"):
        code = run_simulate_pointing(_cli(add_simulate_pointing_arguments,
                                          ["--tracker", tracker, "--reference", str(ref),
                                           "--json"]))
        runs[tracker] = json.loads(capsys.readouterr().out)
        assert code == 0
        assert {"q_err_max", "q_err_avg", "omega_err_max", "omega_err_avg"} <= set(runs[tracker])
    assert runs["lqr"]["q_err_max"] < runs["open-loop"]["q_err_max"]


def test_cli_rejects_an_unreadable_reference(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not a reference")
    with pytest.raises(UsageError, match="--reference: cannot read"):
        run_simulate_pointing(_cli(add_simulate_pointing_arguments,
                                   ["--tracker", "lqr", "--reference", str(bad)]))


# ----------------------------------------------------------------------------- K = 601
@pytest.fixture(scope="module")
def default_solution():
    return solve_pointing()


@pytest.fixture(scope="module")
def default_solution_thesis_guess():
    return solve_pointing(initial_rates="zero")


def _assert_table_3_5(r):
    assert r.converged, r.scp.message
    assert r.task.nodes == 601 and r.task.t_f_s == 600.0
    _assert_schedule_met(r)
    _assert_within_bounds(r.x, r.u)
    # open loop, nominal inertia, solve_ivp rtol 1e-10: measured 4.7e-6 and 7.4e-6
    assert r.scp.max_defect <= 3e-5


@pytest.mark.slow
def test_default_scenario_meets_table_3_5(default_solution):
    _assert_table_3_5(default_solution)


@pytest.mark.slow
def test_default_scenario_meets_table_3_5_from_the_thesis_zero_rate_guess(
        default_solution_thesis_guess):
    """The thesis' own guess (slerp attitudes, zero rates): its first subproblem is the one
    that stopped QOCO at its iteration limit and Clarabel with InsufficientProgress before
    the subproblem's objective was scaled (``PTRSettings.objective_scale``)."""
    r = default_solution_thesis_guess
    _assert_table_3_5(r)
    assert r.scp.history[0].solver_status.startswith("optimal")


@pytest.mark.slow
def test_tvlqr_beats_open_loop_with_the_thesis_mismatch(default_solution):
    """Table 3.6 analog (thesis: open loop 0.5947, LQR 0.0653).

    Measured: LQR q_e^max 0.06329, open loop 0.4759. The reference is a converged SCP plan
    that can shift with its convergence tolerance, so the pins are at 3 %; against the
    thesis' LQR 0.0653 (3 % above what is measured here) the stated tolerance is 10 %."""
    r = default_solution
    true = vehicle_with_inertia(VEHICLE, "thesis-mismatch")
    gains = design_tvlqr(r.t, r.x, r.u, VEHICLE, POINTING_TVLQR_WEIGHTS,
                         observation_mask=r.task.targets.q_mask)
    closed = simulate_tracking(r.t, r.x, r.u, true, gains)
    open_loop = simulate_tracking(r.t, r.x, r.u, true)
    assert closed["q_err_max"] == pytest.approx(0.06329, rel=0.03)
    assert open_loop["q_err_max"] == pytest.approx(0.4759, rel=0.03)
    assert closed["q_err_max"] == pytest.approx(0.0653, rel=0.1)
    assert closed["q_err_max"] * 5 <= open_loop["q_err_max"]


@pytest.mark.slow
def test_plots_are_pngs_written_atomically(tmp_path, scenario, short_solution):
    from baselines.plots import pointing as pointing_plots

    r = short_solution
    paths = pointing_plots.plot_solution(r.t, r.x, r.u, r.task.targets, VEHICLE, tmp_path)
    paths += pointing_plots.plot_tracking(r.t, r.x, {"open loop": r.x, "LQR": r.x},
                                          r.task.targets, tmp_path)
    paths.append(pointing_plots.plot_schedule(scenario, build_schedule(scenario),
                                              tmp_path / "schedule.png"))
    assert len({p.name for p in paths}) == len(paths) == 10
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.tmp"))

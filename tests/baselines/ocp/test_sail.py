"""Minimum-time solar-sail rendezvous (4.34)-(4.41) on the PTR engine (baselines.ocp.sail.solve)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.ocp.sail.solve import (
    DEFAULT_POSITION_TOL_M,
    DEFAULT_VELOCITY_TOL_M_S,
    SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD,
    CircularTarget,
    SailRendezvousProblem,
    angular_momentum_time_bound_s,
    phasing_target_phase_deg,
    solve_sail_rendezvous,
    steering_guess,
)
from baselines.scp.engine import SCPProblem
from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.integrators import rk4_step
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.solar_sail import sail_rhs
from sc_envs.spacecraft import SolarSail

YEAR_S = 2.0 * np.pi * np.sqrt(AU_M**3 / MU_SUN_M3_S2)
THESIS_TARGET = CircularTarget(2.0 * AU_M, np.deg2rad(5.0), 0.0, np.deg2rad(84.0))
GUESS = steering_guess(SolarSail(), THESIS_TARGET.radius_m, 10)


def _problem(**kwargs) -> SailRendezvousProblem:
    return SailRendezvousProblem(SolarSail(), THESIS_TARGET, 10, guess=GUESS, **kwargs)


def _states():
    r1, v1 = circular_elements_to_rv(AU_M, 0.0, 0.0, 0.3, MU_SUN_M3_S2)
    r2, v2 = circular_elements_to_rv(1.7 * AU_M, np.deg2rad(4.0), 0.5, 2.0, MU_SUN_M3_S2)
    return [np.concatenate([r1, v1]), np.concatenate([r2, 1.05 * v2 + [300.0, -200.0, 80.0]])]


def test_problem_satisfies_engine_protocol():
    assert isinstance(_problem(), SCPProblem)


@pytest.mark.parametrize("x", _states())
@pytest.mark.parametrize("u_deg", [(35.26, 90.0), (-50.0, 200.0), (10.0, 5.0)])
def test_scaled_dynamics_jacobians_match_finite_differences(x, u_deg):
    """The engine's scaled model f̄ = s_t S_x⁻¹ f(S_x x̄ + c_x, S_u ū + c_u) and its Jacobians
    s_t S_x⁻¹ A S_x, s_t S_x⁻¹ B S_u (what ``ConvexSubproblem.set_model`` forms) match central
    differences in scaled coordinates."""
    p = _problem()
    s = p.scaling
    u = np.deg2rad(np.array(u_deg))

    def f_bar(x_bar, u_bar):
        return s.time_scale_s * p.dynamics(s.unscale_x(x_bar), s.unscale_u(u_bar)) / s.x_scale

    a, b = p.jacobians(x, u)
    a_bar = s.time_scale_s * a * s.x_scale[None, :] / s.x_scale[:, None]
    b_bar = s.time_scale_s * b * s.u_scale[None, :] / s.x_scale[:, None]
    x_bar, u_bar = s.scale_x(x), s.scale_u(u)
    h = 1e-6
    a_fd = np.stack([(f_bar(x_bar + h * e, u_bar) - f_bar(x_bar - h * e, u_bar)) / (2 * h)
                     for e in np.eye(6)], axis=1)
    b_fd = np.stack([(f_bar(x_bar, u_bar + h * e) - f_bar(x_bar, u_bar - h * e)) / (2 * h)
                     for e in np.eye(2)], axis=1)
    np.testing.assert_allclose(a_bar, a_fd, rtol=1e-6, atol=1e-7 * np.abs(a_bar).max())
    np.testing.assert_allclose(b_bar, b_fd, rtol=1e-6, atol=1e-7 * np.abs(b_bar).max())


def test_scaling_is_the_designer_units_and_input_box_is_the_thesis_range():
    s = _problem().scaling
    assert s.time_scale_s == pytest.approx(YEAR_S, rel=1e-12)  # (2.75) at 1 AU
    np.testing.assert_allclose(s.x_scale, [AU_M] * 3 + [AU_M / YEAR_S] * 3, rtol=1e-12)
    from baselines.ocp.sail.solve import INPUT_BOUND_RAD, INPUT_SCALE_RAD
    bound_bar = INPUT_BOUND_RAD / INPUT_SCALE_RAD
    np.testing.assert_allclose(s.unscale_u(-bound_bar), [-np.pi / 2, 0.0], atol=1e-15)  # (4.37)
    np.testing.assert_allclose(s.unscale_u(bound_bar), [np.pi / 2, 2 * np.pi], atol=1e-15)


@pytest.mark.parametrize("t_ref_days", [300.0, 698.5, 1200.0])
def test_terminal_linearisation_in_tf_is_the_target_ephemeris_derivative(t_ref_days):
    p = _problem()
    s = p.scaling
    t_ref = t_ref_days * 86_400.0
    offset, slope, _ = p.target_linearisation(t_ref)

    def target_bar(t):
        r, v, _ = THESIS_TARGET.state(t)
        return s.scale_x(np.concatenate([r, v]))

    dt = 60.0
    slope_fd = (target_bar(t_ref + dt) - target_bar(t_ref - dt)) / (2 * dt / s.time_scale_s)
    np.testing.assert_allclose(slope, slope_fd, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(offset + slope * t_ref / s.time_scale_s, target_bar(t_ref),
                               rtol=1e-13, atol=1e-13)
    # the ephemeris' acceleration is the two-body one of a circular orbit
    r, _, acc = THESIS_TARGET.state(t_ref)
    np.testing.assert_allclose(acc, -MU_SUN_M3_S2 * r / np.linalg.norm(r) ** 3, rtol=1e-12)


def test_terminal_linearisation_in_phase_is_the_ephemeris_phase_derivative():
    p = _problem(free_phase=True)
    s = p.scaling
    t_ref = 500.0 * 86_400.0
    offset, slope, phase_slope = p.target_linearisation(t_ref)
    dphi = 1e-6

    def target_bar(phase):
        target = CircularTarget(THESIS_TARGET.radius_m, THESIS_TARGET.inclination_rad, 0.0, phase)
        r, v, _ = target.state(t_ref)
        return s.scale_x(np.concatenate([r, v]))

    phi = THESIS_TARGET.phase_rad
    fd = (target_bar(phi + dphi) - target_bar(phi - dphi)) / (2 * dphi)
    np.testing.assert_allclose(phase_slope, fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(offset + slope * t_ref / s.time_scale_s + phase_slope * phi,
                               target_bar(phi), rtol=1e-13, atol=1e-13)


def test_guess_reaches_target_radius_with_the_a_optimal_cone():
    assert np.degrees(SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD) == pytest.approx(35.2644, abs=1e-4)
    np.testing.assert_allclose(np.linalg.norm(GUESS.x[-1, :3]), THESIS_TARGET.radius_m,
                               rtol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(GUESS.x[0, :3]), AU_M, rtol=1e-15)
    # the target phase rule puts the target at the guess' arrival point (in plane)
    phase = np.deg2rad(phasing_target_phase_deg(SolarSail(), THESIS_TARGET.radius_m, GUESS))
    target = CircularTarget(THESIS_TARGET.radius_m, 0.0, 0.0, phase)
    r_t, _, _ = target.state(GUESS.t_f)
    assert np.linalg.norm(r_t - GUESS.x[-1, :3]) < 1e-3 * AU_M
    assert np.degrees(phase) == pytest.approx(83.896, abs=1e-3)  # the documented default


def test_angular_momentum_rate_bound_holds_for_arbitrary_steering():
    """|dh/dt| = |r × a_S| <= (2/(3√3)) a_c r_AU^2 / |r|, the inequality behind the t_f bound:
    check it along a propagation with random cone and clock angles."""
    sail = SolarSail()
    rng = np.random.default_rng(7)
    x = _states()[0]
    h0, t, r_min = np.cross(x[:3], x[3:]), 0.0, np.inf
    for _ in range(60):
        u = np.array([rng.uniform(-np.pi / 2, np.pi / 2), rng.uniform(0, 2 * np.pi)])
        x = rk4_step(lambda y, w: sail_rhs(y, w, sail), x, u, 2 * 86_400.0)
        t += 2 * 86_400.0
        r_min = min(r_min, np.linalg.norm(x[:3]))
        dh = np.linalg.norm(np.cross(x[:3], x[3:]) - h0)
        rate_max = 2 / (3 * np.sqrt(3)) * sail.characteristic_accel_m_s2 * AU_M**2 / r_min
        assert dh <= rate_max * t
    # and the bound is tight for the a-optimal push on a circular orbit over a short time
    x0 = _states()[0]
    u = np.array([SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD, np.pi / 2])
    x1 = rk4_step(lambda y, w: sail_rhs(y, w, sail), x0, u, 3600.0)
    rate = np.linalg.norm(np.cross(x1[:3], x1[3:]) - np.cross(x0[:3], x0[3:])) / 3600.0
    rate_max = 2 / (3 * np.sqrt(3)) * sail.characteristic_accel_m_s2 * AU_M**2 / AU_M
    assert rate == pytest.approx(rate_max, rel=1e-5)
    # t_f bound: |h_T - h_0| / rate_max, less the tolerance slack; 1/a_c and r_min scaling
    bound = angular_momentum_time_bound_s(1e-3, THESIS_TARGET, AU_M)
    h_0 = np.sqrt(MU_SUN_M3_S2 * AU_M)
    h_t = np.sqrt(MU_SUN_M3_S2 * THESIS_TARGET.radius_m)
    dh = np.sqrt(h_0**2 + h_t**2 - 2 * h_0 * h_t * np.cos(THESIS_TARGET.inclination_rad))
    assert bound == pytest.approx(dh / rate_max, rel=1e-4)
    assert angular_momentum_time_bound_s(2e-3, THESIS_TARGET, 1.5 * AU_M) == pytest.approx(
        0.75 * bound, rel=1e-12)


@pytest.mark.parametrize("kwargs", [{"char_accel_m_s2": 0.0}, {"target_radius_au": 0.9},
                                    {"target_inclination_deg": 95.0},
                                    {"target_phase_deg": float("nan")}, {"nodes": 2}])
def test_invalid_arguments_raise(kwargs):
    with pytest.raises(ValueError):
        solve_sail_rendezvous(**kwargs)


# ---------------------------------------------------------------- full solves (slow, ~30 s)
@pytest.fixture(scope="module")
def solved():
    return {a_c: solve_sail_rendezvous(char_accel_m_s2=a_c, nodes=60) for a_c in (1e-3, 1.5e-3)}


@pytest.mark.slow
def test_rendezvous_converges_and_open_loop_meets_tolerances(solved):
    res = solved[1e-3]
    assert res.converged, res.scp.message
    assert res.pos_err_m <= DEFAULT_POSITION_TOL_M
    assert res.vel_err_m_s <= DEFAULT_VELOCITY_TOL_M_S
    # scaled (AU, AU/yr): 1e-6 is < 150 km anywhere en route; measured 4.9e-10 after 26
    # iterations, bound 5e-9 (the defect moves with the last step of the iteration path)
    assert res.scp.max_defect < 5e-9
    # inputs inside (4.37)-(4.38)
    assert np.all(np.abs(res.scp.u[:, 0]) <= np.pi / 2 + 1e-9)
    assert np.all((res.scp.u[:, 1] >= -1e-9) & (res.scp.u[:, 1] <= 2 * np.pi + 1e-9))


@pytest.mark.slow
def test_final_time_respects_physical_bounds_and_decreases_with_char_accel(solved):
    for res in solved.values():
        assert res.converged, res.scp.message
        assert res.final_time_s > res.time_bound_s > 0.0
    # measured: 698.43 d at 1 mm/s^2 (about two years, as in Fig. 4.11), 605.60 d at
    # 1.5 mm/s^2; converged SCP plans, pinned at 1e-3 (0.7 d)
    assert solved[1e-3].final_time_days == pytest.approx(698.43, rel=1e-3)
    assert solved[1.5e-3].final_time_days == pytest.approx(605.60, rel=1e-3)


@pytest.mark.slow
def test_cone_angle_in_the_outward_spiral(solved):
    """The thesis notes the cone angle stays near the a-optimal 35.26°. Measured here: the
    mid-transfer median |α| is 45.8° at a_c = 1 mm/s^2 with a spread (IQR) of 0.8°, and it
    grows with a_c (55° at 1.5 mm/s^2; 32.7° at 0.5 mm/s^2, results/sail): the larger the
    lightness, the larger the radial SRP cos^3 α, which the time-optimal steering trims by
    raising α above the circular-orbit a-optimum."""
    low, high = solved[1e-3], solved[1.5e-3]
    assert low.cone_mid_median_deg == pytest.approx(45.78, abs=0.3)  # 45.779 measured
    assert low.cone_mid_iqr_deg < 1.5  # 0.76 measured
    assert high.cone_mid_median_deg > low.cone_mid_median_deg > np.degrees(
        SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD)


# ---------------------------------------------------------------- CLI functions
@pytest.mark.parametrize("argv", [["--char-accel-mm-s2", "-1"], ["--nodes", "2"],
                                  ["--target-radius-au", "0.5"],
                                  ["--target-inclination-deg", "120"],
                                  ["--max-iterations", "0"]])
def test_cli_rejects_bad_values_with_value_error(argv):
    import argparse

    from baselines.cli.sail import add_solve_sail_arguments, run_solve_sail

    args = add_solve_sail_arguments(argparse.ArgumentParser()).parse_args(argv)
    with pytest.raises(ValueError, match=argv[0]):
        run_solve_sail(args)


def test_cli_rejects_plots_path_that_is_a_file(tmp_path):
    import argparse

    from baselines.cli.sail import add_solve_sail_arguments, run_solve_sail

    path = tmp_path / "file"
    path.write_text("x")
    args = add_solve_sail_arguments(argparse.ArgumentParser()).parse_args(["--plots", str(path)])
    with pytest.raises(ValueError, match="--plots"):
        run_solve_sail(args)


@pytest.mark.slow
def test_json_record_has_the_contract_keys(solved):
    import json

    from baselines.cli.sail import sail_record

    record = json.loads(json.dumps(sail_record(solved[1e-3], 60, "qoco")))
    for key in ("converged", "final_time_s", "final_time_days", "pos_err_m", "vel_err_m_s",
                "solve_time_s", "iterations", "cone_mid_median_deg", "cone_mid_iqr_deg"):
        assert key in record
    assert record["converged"] is True
    assert record["final_time_days"] == pytest.approx(record["final_time_s"] / 86_400.0)

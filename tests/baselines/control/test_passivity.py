"""Tests of the distributed passivity controller of thesis Ch. 6: the law, the fused closed
loop and the simulation (baselines/control/passivity/); its policies are tested in
tests/baselines/policies/test_passivity_policy.py."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.passivity.closed_loop import closed_loop_rhs, closed_loop_step_scalar
from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    PassivityGains,
    coordination_gain,
    storage_function,
    storage_rate,
    thrust_from_observation,
    thrust_from_states,
)
from baselines.control.passivity.sim import simulate_areostationary
from baselines.plots.passivity import plot_areostationary
from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar import areostationary_state, moon_perturbation_accel, planar_rhs
from sc_envs.dynamics.planar_chain import rk4_columns
from sc_envs.envs.areostationary_phasing.core import (
    AreostationaryParams,
    local_observations,
    sample_initial_conditions,
    spacing_errors,
)

PARAMS = AreostationaryParams()


def _random_states(seed, n=10):
    rng = np.random.default_rng(seed)
    states, _ = sample_initial_conditions(AreostationaryParams(n_satellites=n), rng)
    states[:, 0] += rng.uniform(-5e3, 5e3, n)
    states[:, 1] += rng.uniform(-0.5, 0.5, n)
    states[:, 2] += rng.uniform(-1e-6, 1e-6, n)
    states[:, 3] = -np.sort(rng.uniform(0, 5.5, n))
    return states


def test_coordination_gain_is_6_35_and_its_derivative_6_36():
    t = np.linspace(0.0, 400 * SOL_S, 2001)
    k_c, k_c_dot = coordination_gain(t, THESIS_GAINS)
    assert k_c[0] == pytest.approx(1e11)
    assert k_c[-1] == pytest.approx(1e9, rel=1e-3)
    assert np.all(np.diff(k_c) < 0) and np.all(k_c >= 1e9) and np.all(k_c_dot < 0)  # (6.20)
    step = 100.0
    fd = (coordination_gain(t + step, THESIS_GAINS)[0]
          - coordination_gain(t - step, THESIS_GAINS)[0]) / (2 * step)
    # central difference over ±100 s: measured 1.5e-9 relative
    np.testing.assert_allclose(k_c_dot, fd, rtol=5e-9, atol=1e-9 * abs(k_c_dot[0]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_thrust_law_6_10_yields_the_closed_loop_6_11(seed):
    """Substituting (6.10) into (6.8): radial loop -(k_v/m) v - (k_r/m)(r - r_d) and
    dω/dt = -k_ω (ω - ω_d)/r + u/k_c with u = -D h of (6.13b)."""
    states = _random_states(seed)
    t = 37.0 * SOL_S
    thrust = thrust_from_states(states, t, PARAMS, THESIS_GAINS)
    rates = planar_rhs(states, thrust, mass_kg=100.0)
    k_c, _ = coordination_gain(t, THESIS_GAINS)
    u = -PARAMS.incidence_matrix() @ spacing_errors(PARAMS, states)
    m, g = 100.0, THESIS_GAINS
    r_err = states[:, 0] - PARAMS.radius_desired_m
    w_err = states[:, 2] - PARAMS.omega_desired_rad_s
    np.testing.assert_allclose(rates[:, 1], -(g.k_v / m) * states[:, 1] - (g.k_r / m) * r_err,
                               rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(rates[:, 2], -g.k_omega * w_err / states[:, 0] + u / k_c,
                               rtol=1e-7, atol=1e-19)
    assert abs(u.sum()) < 1e-12  # 1^T D = 0: the coordination inputs cancel


def test_equilibrium_needs_no_thrust_and_law_is_local():
    n = 10
    theta = -np.arange(n) * 2 * np.pi / n + 0.3
    equilibrium = areostationary_state(theta)
    thrust = thrust_from_states(equilibrium, 5 * SOL_S, PARAMS, THESIS_GAINS)
    assert np.abs(thrust).max() < 1e-12
    # the observation path (what an agent sees) gives the same thrust as the global form
    states = _random_states(4)
    obs = local_observations(PARAMS, states, 12.0 * SOL_S)
    np.testing.assert_allclose(thrust_from_observation(obs, PARAMS, THESIS_GAINS),
                               thrust_from_states(states, 12.0 * SOL_S, PARAMS, THESIS_GAINS),
                               rtol=1e-9, atol=1e-12)
    # moving satellite 7 changes only its own thrust and that of its neighbours 6 and 8
    moved = states.copy()
    moved[7, 3] += 0.01
    changed = np.any(thrust_from_states(moved, 0.0, PARAMS, THESIS_GAINS)
                     != thrust_from_states(states, 0.0, PARAMS, THESIS_GAINS), axis=1)
    assert np.flatnonzero(changed).tolist() == [6, 7, 8]


def _closed_loop_without_moons(sols, gains, feedback, saturate=False):
    return simulate_areostationary(10, sols, 3, moons=False, feedback=feedback, gains=gains,
                                   saturate=saturate, history_stride=1)


def test_storage_function_6_26_is_non_increasing_without_moons():
    result = _closed_loop_without_moons(12.0, THESIS_GAINS, "continuous")
    history = result["history"]
    params = history["params"]
    storage = history["storage"]
    assert storage[0] > 1.0  # ½ Σ (θ_d)^2 dominates at the start
    assert np.all(np.diff(storage) < 0.0)
    # and it decreases at the rate (6.30)
    t, states = history["t_s"], history["states"]
    numeric = (storage[2:] - storage[:-2]) / (t[2:] - t[:-2])
    analytic = storage_rate(states[1:-1], t[1:-1], params, THESIS_GAINS)
    late = t[1:-1] > 0.5 * SOL_S  # after the initial rate transient (time constant ~2000 s)
    np.testing.assert_allclose(numeric[late], analytic[late], rtol=1e-5)
    np.testing.assert_allclose(storage, storage_function(states, t, params, THESIS_GAINS))


def test_thesis_gains_need_continuous_feedback_sampled_gains_hold_the_orbit():
    """Holding the thrust 600 s destabilises the lightly damped radial loop of the thesis'
    k_v; the sampled-data k_v keeps |r - r_d| within its initial 300 m."""
    diverging = _closed_loop_without_moons(5.0, THESIS_GAINS, "sampled", saturate=True)
    held = _closed_loop_without_moons(5.0, SAMPLED_DATA_GAINS, "sampled", saturate=True)
    r_d = held["history"]["params"].radius_desired_m
    assert np.abs(diverging["history"]["states"][-1, :, 0] - r_d).max() > 10e3
    assert np.abs(held["history"]["states"][-1, :, 0] - r_d).max() < 300.0


def test_gain_and_simulation_argument_errors():
    with pytest.raises(ValueError, match="k_c_initial"):
        PassivityGains(k_c_initial=1e8)
    with pytest.raises(ValueError, match="feedback"):
        simulate_areostationary(feedback="zoh")


def test_simulation_outputs_and_plots(tmp_path):
    result = simulate_areostationary(4, 2.0, 0, control_step_s=1200.0)
    assert result["time_to_tolerance_sols"] is None  # 2 sols are far too short
    assert len(result["delta_v_m_s"]) == 4 and min(result["delta_v_m_s"]) > 0
    assert result["final_spacing_err_deg_max"] > 80.0
    assert result["max_thrust_N"] == max(result["max_thrust_per_axis_N"])
    paths = plot_areostationary(result["history"], tmp_path)
    assert [p.name for p in paths] == ["areostationary_states.png", "areostationary_thrust.png",
                                       "areostationary_snapshots.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


@pytest.mark.parametrize("saturate", [True, False])
@pytest.mark.parametrize("per_stage", [False, True])
def test_fused_closed_loop_rhs_equals_law_and_reference_plant(saturate, per_stage):
    """closed_loop_rhs = planar_rhs(x, clip(thrust_from_states(x, t))) + moon force (6.32)."""
    params = AreostationaryParams(moon_force_per_stage=per_stage)
    phases = np.array([0.4, 2.9])
    rhs, io = closed_loop_rhs(params, THESIS_GAINS, phases, saturate=saturate)
    for seed in range(3):
        states = _random_states(seed)
        t = (seed + 0.5) * 40.0 * SOL_S
        force = moon_perturbation_accel(states[:, 0], states[:, 3], t,
                                        theta0_phobos_rad=phases[0],
                                        theta0_deimos_rad=phases[1])
        if not per_stage:
            io["held_force"] = (force[:, 0], force[:, 1])
        command = thrust_from_states(states, t, PARAMS, THESIS_GAINS)
        applied = np.clip(command, -0.1, 0.1) if saturate else command
        assert np.any(np.abs(command) > 0.1)  # the bound is exercised
        reference = planar_rhs(states, applied, mass_kg=100.0, accel_pert=force)
        fused = rhs(np.ascontiguousarray(states.T), t, np.empty((4, 10))).T
        np.testing.assert_allclose(np.column_stack(io["thrust"]), command, rtol=1e-13,
                                   atol=1e-13 * np.abs(command).max())
        np.testing.assert_allclose(fused, reference, rtol=1e-13, atol=0)


@pytest.mark.parametrize("feedback", ["continuous", "sampled"])
def test_fused_simulation_equals_reference_loop_over_a_sol(feedback):
    """simulate_areostationary reproduces the loop on the reference pieces (thrust_from_states,
    planar_rhs, moon_perturbation_accel, RK4 with the moon force held per step)."""
    result = simulate_areostationary(10, 1.0, 2, feedback=feedback, history_stride=1)
    params, phases = result["history"]["params"], result["history"]["moon_phases_rad"]
    gains = THESIS_GAINS if feedback == "continuous" else SAMPLED_DATA_GAINS
    x = result["history"]["states"][0]
    h = params.control_step_s

    def law(y, t):
        return np.clip(thrust_from_states(y, t, params, gains), -0.1, 0.1)

    for k in range(params.n_steps):
        t = k * h
        pert = moon_perturbation_accel(x[:, 0], x[:, 3], t, theta0_phobos_rad=phases[0],
                                       theta0_deimos_rad=phases[1])
        held = law(x, t)
        np.testing.assert_allclose(result["history"]["thrust_N"][k],
                                   thrust_from_states(x, t, params, gains), rtol=1e-9,
                                   atol=1e-12)

        def f(y, time_s, held=held, pert=pert):
            thrust = law(y, time_s) if feedback == "continuous" else held
            return planar_rhs(y, thrust, mass_kg=100.0, accel_pert=pert)

        k1 = f(x, t)
        k2 = f(x + (0.5 * h) * k1, t + 0.5 * h)
        k3 = f(x + (0.5 * h) * k2, t + 0.5 * h)
        k4 = f(x + h * k3, t + h)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    final = result["history"]["states"][-1]
    np.testing.assert_allclose(final[:, 0], x[:, 0], rtol=1e-13)
    np.testing.assert_allclose(final[:, 3], x[:, 3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(final[:, 2], x[:, 2], rtol=1e-12)


@pytest.mark.parametrize("saturate", [True, False])
def test_scalar_closed_loop_step_equals_column_step_bit_for_bit(saturate):
    params = AreostationaryParams(n_substeps=2)
    phases = np.array([1.1, 5.0])
    rhs, io = closed_loop_rhs(params, THESIS_GAINS, phases, saturate=saturate)
    for seed in range(3):
        states = _random_states(seed)
        t = 3.0 * SOL_S * seed
        force = moon_perturbation_accel(states[:, 0], states[:, 3], t,
                                        theta0_phobos_rad=phases[0],
                                        theta0_deimos_rad=phases[1])
        io["held_force"] = (force[:, 0], force[:, 1])
        columns = rk4_columns(rhs, np.ascontiguousarray(states.T), t, 600.0, 2).T
        rows, commanded = closed_loop_step_scalar(params, THESIS_GAINS, states.tolist(), t,
                                                  force.tolist(), saturate=saturate)
        np.testing.assert_array_equal(np.array(rows), columns)
        rhs(np.ascontiguousarray(states.T), t, np.empty((4, 10)))
        np.testing.assert_array_equal(np.array(commanded), np.column_stack(io["thrust"]))


@pytest.mark.parametrize("feedback", ["continuous", "sampled"])
def test_simulation_paths_agree_for_long_and_short_chains(feedback, monkeypatch):
    """N = 10 runs on the float loop, N > SCALAR_MAX_SATELLITES on numpy columns; a chain of
    10 forced onto the column path gives the same run to round-off."""
    import baselines.control.passivity.sim as passivity_sim

    short = simulate_areostationary(10, 0.5, 4, feedback=feedback, history_stride=1)
    monkeypatch.setattr(passivity_sim, "SCALAR_MAX_SATELLITES", 0)
    columns = simulate_areostationary(10, 0.5, 4, feedback=feedback, history_stride=1)
    np.testing.assert_allclose(short["history"]["states"], columns["history"]["states"],
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(short["history"]["thrust_N"], columns["history"]["thrust_N"],
                               rtol=1e-9, atol=1e-15)
    assert short["delta_v_m_s"] == pytest.approx(columns["delta_v_m_s"], rel=1e-9)

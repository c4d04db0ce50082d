"""Tests of the distributed passivity controller of thesis Ch. 6 (baselines/passivity.py)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.passivity import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    PassivityController,
    PassivityGains,
    PassivityTeam,
    coordination_gain,
    plot_areostationary,
    simulate_areostationary,
    storage_function,
    storage_rate,
    thrust_from_observation,
    thrust_from_states,
)
from baselines.policy import Policy
from sc_envs import areostationary_phasing_v0
from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar import areostationary_state, planar_rhs
from sc_envs.envs.areostationary_core import (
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
    np.testing.assert_allclose(k_c_dot, fd, rtol=1e-6, atol=1e-9 * abs(k_c_dot[0]))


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


def test_policies_on_the_env_match_each_other_and_the_core_simulation():
    env = areostationary_phasing_v0.parallel_env(episode_sols=1.0)
    observations, _ = env.reset(seed=5)
    controllers = {a: PassivityController() for a in env.agents}
    team = PassivityTeam()
    for policy in [*controllers.values(), team]:
        assert isinstance(policy, Policy)
        policy.reset(env)
    while env.agents:
        actions = {a: controllers[a].predict(observations[a])[0] for a in env.agents}
        team_actions, _ = team.predict(observations)
        for a in actions:
            assert actions[a].dtype == np.float32 and np.all(np.abs(actions[a]) <= 1)
            np.testing.assert_array_equal(actions[a], team_actions[a])
        observations, *_ = env.step(actions)
    final_env = env.unwrapped._states
    core = simulate_areostationary(10, 1.0, 5, feedback="sampled", history_stride=1)
    final_core = core["history"]["states"][-1]
    np.testing.assert_allclose(final_env[:, 0], final_core[:, 0], atol=1e-3)
    np.testing.assert_allclose(final_env[:, 3], final_core[:, 3], atol=1e-9)
    assert team.peak_command_N.max() == pytest.approx(core["max_thrust_N"], rel=1e-6)


def test_controller_contract_errors():
    with pytest.raises(RuntimeError, match="before reset"):
        PassivityController().predict(np.zeros(8, dtype=np.float32))
    with pytest.raises(TypeError, match="reference_problem"):
        PassivityController().reset(object())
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


@pytest.mark.slow
def test_thesis_closed_loop_reaches_tolerance_near_303_sols():
    """Sec. 6.6: every spacing within 0.5 deg of 36 deg before 355 sols, in 303.06 sols.
    One seed (~30-50 s); the 10-seed distribution is ``bench_areostationary.py --seeds 10``."""
    result = simulate_areostationary(10, 355.0, 1, history_stride=1000)
    assert result["time_to_tolerance_sols"] is not None
    assert result["time_to_tolerance_sols"] == pytest.approx(303.06, rel=0.15)
    assert result["final_spacing_err_deg_max"] < 0.5
    assert result["max_thrust_N"] < 0.1  # seed 1 stays within 100 mN (seed 0 does not)

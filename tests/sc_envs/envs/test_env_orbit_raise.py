"""Tests of ``sc_envs/OrbitRaise-v0``: options and infos, the scalar model against the batched
kernels and solve_ivp, mass flow, goal/failure/truncation semantics and the reward identity.
The contract every registered env keeps is ``tests/test_env_contract.py``; option and action
boundaries shared with the other envs are ``test_env_boundaries.py``."""

from __future__ import annotations

import dataclasses
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import sc_envs
from sc_envs.constants import G0_M_S2, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import leo_rtn, low_thrust
from sc_envs.dynamics.integrators import propagate, rk4_step
from sc_envs.dynamics.orbit_geometry import eccentricity, semi_major_axis
from sc_envs.envs.orbit_raise import core
from sc_envs.envs.orbit_raise.env import OrbitRaiseEnv
from sc_envs.spacecraft import LowThrustSmallsat

ENV_ID = "sc_envs/OrbitRaise-v0"
MAX_EPISODE_STEPS = 847
VEHICLE = LowThrustSmallsat()
DT = 300.0


def tangential_then_circularise(obs: np.ndarray) -> np.ndarray:
    """Full tangential thrust until a >= a_des, then steer down e with the a error trimmed.

    Circularising: Gauss' equation for the eccentricity vector of a near-circular orbit gives
    d|e|/dt ∝ -f_R e_T + 2 f_T e_R, so f ∝ (e_T, -2 e_R) is the steepest descent; a small
    tangential term holds a at a_des.
    """
    a_err_km = float(obs[0]) * 500.0
    e_r, e_t = float(obs[1]) * 0.01, float(obs[2]) * 0.01
    if a_err_km < 0.0 and math.hypot(e_r, e_t) < 5e-3:
        return np.array([0.0, 1.0, 0.0], dtype=np.float32)
    direction = np.array([e_t, -2.0 * e_r - 2e-3 * a_err_km, 0.0])
    norm = float(np.linalg.norm(direction))
    return (direction / norm * min(1.0, norm / 2e-4)).astype(np.float32)


def run_episode(env, policy, seed=0, options=None):
    obs, info0 = env.reset(seed=seed, options=options)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        steps += 1
        if terminated or truncated:
            return info0, info, total, steps, terminated, truncated


# ---- options and infos -------------------------------------------------------------

def test_registered_limit_matches_default_task():
    params = core.OrbitRaiseParams()
    assert sc_envs.env_entry(ENV_ID).max_episode_steps == MAX_EPISODE_STEPS
    assert params.max_steps == MAX_EPISODE_STEPS == math.ceil(1.5 * params.time_lower_bound_s
                                                              / DT)
    assert params.time_lower_bound_s / 3600 == pytest.approx(47.0, abs=0.05)
    v0 = math.sqrt(MU_EARTH_M3_S2 / (R_EARTH_M + 250e3))
    v1 = math.sqrt(MU_EARTH_M3_S2 / (R_EARTH_M + 550e3))
    assert params.transfer_delta_v_m_s == pytest.approx(v0 - v1, rel=1e-12)
    # Edelbaum plane change at constant radius: 2 v sin(pi Δi / 4), -> (pi/2) v Δi for small Δi.
    v = math.sqrt(MU_EARTH_M3_S2 / 7e6)
    assert low_thrust.edelbaum_delta_v(7e6, 7e6, math.pi / 2) == pytest.approx(
        2.0 * v * math.sin(math.pi**2 / 8.0), rel=1e-12)
    assert low_thrust.edelbaum_delta_v(7e6, 7e6, 1e-4) == pytest.approx(math.pi / 2 * v * 1e-4,
                                                                  rel=1e-6)


def test_the_seed_draws_the_angles_unless_fixed_and_options_last_one_episode():
    env = OrbitRaiseEnv()
    assert env.reset(seed=7)[0].tobytes() != env.reset(seed=8)[0].tobytes()
    fixed = {"raan_deg": 40.0, "arg_latitude_deg": 100.0}
    a, _ = env.reset(seed=1, options=fixed)
    b, _ = env.reset(seed=2, options=fixed)
    assert a.tobytes() == b.tobytes()
    env.reset(seed=3, options={"target_altitude_km": 600.0})
    assert env.reference_problem().target_altitude_m == 600e3
    env.reset(seed=3)
    assert env.reference_problem().target_altitude_m == 550e3


def test_norm_above_one_is_scaled_and_out_of_bounds_counted():
    def next_obs(action):
        env = OrbitRaiseEnv(arg_latitude_deg=0.0, raan_deg=0.0)
        env.reset(seed=0)
        obs, *_, info = env.step(np.asarray(action, dtype=np.float32))
        return obs, info

    unit = np.array([1.0, 1.0, 0.5]) / 1.5
    obs_scaled, info_scaled = next_obs([1.0, 1.0, 0.5])
    obs_unit, info_unit = next_obs(unit)
    np.testing.assert_allclose(obs_scaled, obs_unit, rtol=1e-6, atol=1e-6)
    assert info_scaled["action_norm_scaled"] and not info_scaled["action_out_of_bounds"]
    assert info_scaled["thrust_N"] == pytest.approx(VEHICLE.thrust_max_N)
    obs_big, info_big = next_obs([0.0, 3.0, 0.0])
    obs_one, _ = next_obs([0.0, 1.0, 0.0])
    np.testing.assert_array_equal(obs_big, obs_one)
    assert info_big["action_out_of_bounds"] and info_big["n_actions_out_of_bounds"] == 1
    assert not info_unit["action_norm_scaled"]


def test_info_and_reference_problem_are_picklable_and_frozen():
    env = gym.make(ENV_ID, target_altitude_km=260.0)
    _info0, info, *_ = run_episode(env, tangential_then_circularise)
    assert pickle.loads(pickle.dumps(info)) == info
    assert {"final_time_h", "propellant_kg", "is_success"} <= set(info)
    problem = env.unwrapped.reference_problem()
    restored = pickle.loads(pickle.dumps(problem))
    np.testing.assert_array_equal(restored.initial_state, problem.initial_state)
    assert problem.initial_mass_kg == VEHICLE.wet_mass_kg and problem.thrust_frame == "RTN"
    assert problem.time_limit_s == env.unwrapped.params.time_limit_s
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.j2 = False
    with pytest.raises(ValueError):
        problem.initial_state[0] = 0.0


# ---- Model: scalar fast path vs the batched kernels and solve_ivp --------------------

@pytest.mark.parametrize(("j2", "drag"), [(True, True), (False, True), (True, False)])
def test_scalar_model_equals_leo_rhs(j2, drag):
    rng = np.random.default_rng(5)
    make_accel, step = leo_rtn.rtn_rk4_stepper(VEHICLE, j2, drag)
    for altitude_km in (120.0, 200.0, 250.0, 333.3, 550.0, 700.0, 1100.0):
        r = rng.normal(size=3)
        r *= (R_EARTH_M + altitude_km * 1e3) / np.linalg.norm(r)
        v = np.cross(rng.normal(size=3), r)
        v *= 7.6e3 / np.linalg.norm(v)
        v += rng.normal(size=3) * 50.0
        x = np.r_[r, v, 93.0]
        thrust = rng.uniform(-0.06, 0.06, size=3)
        reference = core.leo_rhs_rtn(x, thrust, VEHICLE, j2=j2, drag=drag)
        got = make_accel(*map(float, thrust))(*map(float, x))
        np.testing.assert_allclose(got, reference[3:6], rtol=1e-12, atol=0.0)
        # one RK4 step with the RTN-held thrust equals rk4_step of the batched model
        mdot = float(reference[6])
        stepped, *_ = step(tuple(map(float, x)), *map(float, thrust), mdot, 50.0, 1)
        expected = rk4_step(lambda xx, uu: core.leo_rhs_rtn(xx, uu, VEHICLE, j2=j2, drag=drag),
                            x, thrust, 50.0)
        np.testing.assert_allclose(stepped, expected, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(("n_steps", "a_tol_m", "e_tol"), [
    (160, 15.0, 2e-7),
    pytest.param(580, 60.0, 1e-6, marks=pytest.mark.slow),
])
def test_rk4_stepping_matches_solve_ivp(n_steps, a_tol_m, e_tol):
    """Full thrust, steered 0.9 T + 0.3 R + 0.3 N (norm ~1) in RTN, J2 and drag on, for
    n_steps * 300 s (160: 13.3 h; 580: 48.3 h, a whole default transfer) from 250 km.
    Measured with the default 6 sub-steps (50 s): |da| = 10.9 m and 31 m, |de| = 7e-8 and
    8e-8 (position error 0.6 km and 5.2 km, along-track phase)."""
    params = core.OrbitRaiseParams()
    thrust = (0.03, 0.09, 0.03)  # (T_R, T_T, T_N) [N], ||T|| = 0.0995 N
    state = core.initial_state(params, 0.3, 0.7)
    x0 = np.array(state.x)
    for _ in range(n_steps):
        state, _ = core.transition(state, thrust, params)
    reference = propagate(lambda x, u: core.leo_rhs_rtn(x, u, VEHICLE), x0,
                          (0.0, n_steps * DT), lambda t: np.array(thrust)).y[:, -1]
    got = np.array(state.x)
    da = semi_major_axis(got[:3], got[3:6], MU_EARTH_M3_S2) - semi_major_axis(
        reference[:3], reference[3:6], MU_EARTH_M3_S2)
    de = eccentricity(got[:3], got[3:6], MU_EARTH_M3_S2) - eccentricity(
        reference[:3], reference[3:6], MU_EARTH_M3_S2)
    assert abs(da) < a_tol_m and abs(de) < e_tol
    assert got[6] == pytest.approx(reference[6], rel=1e-12)
    print(f"n_steps={n_steps}: da={da:.3g} m, de={de:.3g}, "
          f"dr={np.linalg.norm(got[:3] - reference[:3]):.3g} m")


def test_longest_accepted_substep_keeps_a_kepler_orbit_within_metres():
    """At the longest control step the sub-step limit accepts (h n = 0.075 rad at the 200 km
    floor, 6 sub-steps), a coast without J2 or drag keeps the semi-major axis within 10 m
    over one orbit (RK4's drift there: 2.7 m per orbit at 200 km, less at 250 km); one step
    longer is refused naming ``substeps``. At the old limit (0.5 rad) the drift was 41 km."""
    radius = R_EARTH_M + 200e3
    h_max = 0.075 / math.sqrt(MU_EARTH_M3_S2 / radius**3)
    step_s = math.floor(6 * h_max)
    with pytest.raises(ValueError, match="substeps"):
        OrbitRaiseEnv(control_step_s=step_s + 1.0)
    env = OrbitRaiseEnv(control_step_s=float(step_s), j2=False, drag=False)
    _, info = env.reset(seed=0)
    a0_km = info["a_error_km"]
    period_s = 2 * math.pi * math.sqrt((R_EARTH_M + 250e3) ** 3 / MU_EARTH_M3_S2)  # default
    for _ in range(math.ceil(period_s / step_s)):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        assert not (terminated or truncated)
    assert abs(info["a_error_km"] - a0_km) * 1e3 < 10.0


# ---- Mass flow, goal, failures, time limit, reward ----------------------------------

def test_full_thrust_burns_exactly_t_dt_over_g0_isp():
    env = OrbitRaiseEnv()
    env.reset(seed=0)
    expected = VEHICLE.thrust_max_N * DT / (G0_M_S2 * VEHICLE.specific_impulse_s)
    used = 0.0
    for _ in range(20):
        *_, info = env.step(np.array([0.3, 0.8, -0.52], dtype=np.float32) / 0.999)
        assert info["propellant_used_kg"] - used == pytest.approx(expected, rel=1e-10)
        used = info["propellant_used_kg"]
    assert used == pytest.approx(20 * expected, rel=1e-12)


def test_empty_tank_stops_thrust_and_fails_unless_goal_met():
    vehicle = dataclasses.replace(VEHICLE, propellant_mass_kg=0.05)  # 49.03 full steps
    env = OrbitRaiseEnv(vehicle=vehicle, target_altitude_km=270.0)
    assert env.params.max_steps > 50
    info0, info, total, steps, terminated, truncated = run_episode(
        env, lambda obs: np.array([1.0, 0.0, 0.0], dtype=np.float32))  # radial: no a gain
    assert terminated and not truncated and steps == 50
    assert info["termination"] == "propellant" and not info["is_success"]
    assert 0.0 < info["burn_time_s"] < DT and info["propellant_exhausted"]
    assert info["propellant_kg"] == pytest.approx(0.05, rel=1e-12)
    assert env.unwrapped._state.x[6] == vehicle.wet_mass_kg - 0.05
    expected = -env.params.time_limit_s / 3600 - env.params.failure_cost_h - info0["potential_h"]
    assert total == pytest.approx(expected, rel=1e-10)


def test_retrograde_thrust_leaves_the_band_and_fails():
    env = gym.make(ENV_ID)
    info0, info, total, _steps, terminated, truncated = run_episode(
        env, lambda obs: np.array([0.0, -1.0, 0.0], dtype=np.float32))
    assert terminated and not truncated and info["termination"] == "altitude_band"
    assert not info["is_success"] and info["altitude_band_violation_km"] > 0.0
    params = env.unwrapped.params
    # failure return: -t_limit - failure cost - Phi(s0), exactly (gamma = 1)
    expected = -params.time_limit_s / 3600 - params.failure_cost_h - info0["potential_h"]
    assert total == pytest.approx(expected, rel=1e-10)
    assert params.failure_cost_h > -info0["potential_h"]


@pytest.mark.parametrize("model", [{}, {"j2": False, "drag": False}])
def test_tangential_heuristic_succeeds_no_faster_than_edelbaum(model):
    env = gym.make(ENV_ID, **model)
    info0, info, total, _steps, terminated, _truncated = run_episode(
        env, tangential_then_circularise, seed=3)
    assert terminated and info["is_success"] and info["termination"] == "success"
    assert abs(info["a_error_km"]) <= 1.0 and info["eccentricity"] <= 1e-3
    # No success can beat the Edelbaum time to the near edge of the goal window (46.86 h);
    # t_lb = 47.02 h to a_des itself can be beaten by up to the window's crossing time
    # (1 km at ~6 km/h): measured 46.92 h unperturbed, 47.50 h with J2 and drag.
    t_lb_h, goal_lb_h = info0["time_lower_bound_h"], info0["goal_time_lower_bound_h"]
    assert goal_lb_h <= info["final_time_h"] <= info0["time_limit_h"]
    assert t_lb_h - goal_lb_h < 0.2
    if model == {}:
        assert info["final_time_h"] >= t_lb_h
    assert info["final_time_h"] < 1.05 * t_lb_h  # near-optimal: within 5 % of the bound
    # time to goal from the return: t_goal = -(G + Phi(s0))
    assert -(total + info0["potential_h"]) == pytest.approx(info["final_time_h"], rel=1e-12)
    assert info["propellant_kg"] == pytest.approx(
        info["final_time_h"] * 3600 * VEHICLE.thrust_max_N
        / (G0_M_S2 * VEHICLE.specific_impulse_s), rel=1e-9)  # full thrust: 7.6e-11 measured


def test_coasting_is_truncated_by_the_env_at_the_time_limit():
    env = OrbitRaiseEnv(initial_altitude_km=500.0, target_altitude_km=510.0, drag=False)
    limit = env.params.max_steps
    info0, info, total, steps, terminated, truncated = run_episode(
        env, lambda obs: np.zeros(3, dtype=np.float32))
    assert truncated and not terminated and steps == limit
    assert info["termination"] == "time_limit" and not info["is_success"]
    assert info["final_time_h"] == pytest.approx(limit * DT / 3600)
    assert info["propellant_kg"] == 0.0 and info["thrust_N"] == 0.0
    assert info["burn_time_s"] == 0.0
    # truncation return: -t_limit + Phi(s_T) - Phi(s0)
    final_potential = env._potential
    assert total == pytest.approx(-limit * DT / 3600 + final_potential - info0["potential_h"],
                                  rel=1e-12)


def test_thrust_is_held_in_rtn_over_the_step():
    """Tangential thrust raises a at Gauss' rate da/dt = 2 sqrt(a^3/mu) T/m on a circular
    orbit for the whole 300 s step (the orbit turns 20 deg in it: a thrust held in ECI
    would lose 1 - sin(θ)/θ = 2 %)."""
    env = OrbitRaiseEnv(j2=False, drag=False)
    _, info0 = env.reset(seed=0)
    *_, info = env.step(np.array([0.0, 1.0, 0.0], dtype=np.float32))
    a0 = R_EARTH_M + 250e3
    expected_km = 2.0 * math.sqrt(a0**3 / MU_EARTH_M3_S2) * VEHICLE.thrust_max_N / 100.0 * DT
    # measured 1.45e-5 off Gauss' rate (the mass and radius change within the step)
    assert (info["a_error_km"] - info0["a_error_km"]) * 1e3 == pytest.approx(expected_km,
                                                                               rel=1e-4)


def test_plane_change_enters_bound_and_observation():
    coplanar = OrbitRaiseEnv()
    inclined = OrbitRaiseEnv(target_inclination_deg=29.5)
    obs_c, info_c = coplanar.reset(seed=0)
    obs_i, info_i = inclined.reset(seed=0)
    assert info_i["time_lower_bound_h"] > info_c["time_lower_bound_h"] + 1.0
    assert abs(obs_c[6]) < 1e-12 and obs_i[6] == pytest.approx(-0.1, rel=1e-6)  # -1/10 deg
    # di/dt = r cos(u) f_N / h (Gauss): normal thrust signed by cos(u) raises i
    obs = obs_i
    for _ in range(24):
        obs, *_ = inclined.step(np.array([0.0, 0.0, float(np.sign(obs[7]))], dtype=np.float32))
    assert obs[6] > obs_i[6]

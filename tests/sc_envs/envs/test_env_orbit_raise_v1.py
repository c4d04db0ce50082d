"""Tests of ``sc_envs/OrbitRaise-v1``: the terminal-burn monitor against v0's step (one
sub-step at a time equals n at once; v1 equals v0 step for step until the goal), a v0
overshoot that v1 ends at the right sub-step, the reward identity with the cut, the
observation's a error in full-thrust steps, the registry and the option errors. The
contract every registered env keeps is ``tests/test_env_contract.py``."""

from __future__ import annotations

import dataclasses
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import sc_envs
from baselines.policies.registry import available_policies
from sc_envs.constants import G0_M_S2, R_EARTH_M
from sc_envs.dynamics.leo_rtn import rtn_rk4_stepper
from sc_envs.envs.orbit_raise import core, core_v1
from sc_envs.envs.orbit_raise.env import OrbitRaiseEnv
from sc_envs.envs.orbit_raise.env_v1 import OrbitRaiseV1Env
from sc_envs.spacecraft import LowThrustSmallsat
from tests.conftest import superseded_notice

V0, V1 = "sc_envs/OrbitRaise-v0", "sc_envs/OrbitRaise-v1"
TANGENTIAL = np.array([0.0, 1.0, 0.0], dtype=np.float32)
#: Full tangential thrust without J2 or drag from 545 km raises a by ~0.55 km per 300 s
#: step (~0.09 km per 50 s sub-step); a 0.15 km tolerance centred between the step ends 9
#: and 10 leaves both ~0.12 km outside it, while the second sub-step of step 10 is inside.
OVERSHOOT = {"initial_altitude_km": 545.0, "target_altitude_km": 550.204, "j2": False,
             "drag": False, "raan_deg": 0.0, "arg_latitude_deg": 0.0,
             "semi_major_axis_tol_km": 0.15}


def run(env, policy, seed=0, steps=None):
    """(reset info, [(obs, reward, terminated, truncated, info) per step])."""
    obs, info0 = env.reset(seed=seed)
    out = []
    while steps is None or len(out) < steps:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return info0, out


def test_one_substep_at_a_time_equals_n_substeps_bit_for_bit():
    _, step = rtn_rk4_stepper(LowThrustSmallsat(), True, True)
    x0 = core.initial_state(core.OrbitRaiseParams(), 0.3, 1.1).x
    args = (0.02, 0.09, -0.03, -3.4e-6, 50.0)
    whole = step(x0, *args, 6)
    x, r_lo, r_hi = x0, math.inf, -math.inf
    for _ in range(6):
        x, lo, hi = step(x, *args, 1)
        r_lo, r_hi = min(r_lo, lo), max(r_hi, hi)
    assert (x, r_lo, r_hi) == whole


@pytest.mark.parametrize("thrust, propellant_kg", [
    ((0.02, 0.09, -0.03), 20.0),   # a burn the tank feeds
    ((0.0, 0.0, 0.0), 20.0),       # a coast
    ((0.0, 0.1, 0.0), 4e-4),       # a burn that empties the tank, then the coast
    ((0.0, 0.1, 0.0), 0.0),        # an empty tank: all coast
])
def test_monitored_step_away_from_the_goal_is_v0s_step_bit_for_bit(thrust, propellant_kg):
    params = core.OrbitRaiseParams()
    state = core.initial_state(params, 0.3, 1.1)
    state = core.OrbitRaiseState((*state.x[:6], params.dry_mass_kg + propellant_kg), 600.0)
    v0_state, v0_result = core.transition(state, thrust, params)
    v1_state, v1_result = core_v1.monitored_transition(state, thrust, params)
    assert v1_state == v0_state
    assert tuple(v1_result[:3]) == tuple(v0_result)
    assert v1_result.substeps_flown == params.substeps
    assert not v1_result.goal_cut and v1_result.elapsed_s == params.control_step_s


def test_v1_equals_v0_step_for_step_until_the_goal():
    policy_rng = np.random.default_rng(3)
    actions = [TANGENTIAL if k % 3 else policy_rng.uniform(-1, 1, 3).astype(np.float32)
               for k in range(40)]

    def replay(env):
        replay.k = -1

        def policy(obs):
            replay.k += 1
            return actions[replay.k]
        return run(env, policy, seed=5, steps=40)

    (info0_v0, steps_v0), (info0_v1, steps_v1) = replay(OrbitRaiseEnv()), replay(OrbitRaiseV1Env())
    assert info0_v1 == info0_v0 and len(steps_v1) == len(steps_v0) == 40
    for (o0, r0, te0, tr0, i0), (o1, r1, te1, tr1, i1) in zip(steps_v0, steps_v1):
        assert o1[:11].tobytes() == o0.tobytes() and (r1, te1, tr1) == (r0, te0, tr0)
        assert {k: v for k, v in i1.items() if k not in ("substeps_flown", "goal_cut")} == i0
        assert i1["substeps_flown"] == 6 and not i1["goal_cut"]


def test_a_v0_overshoot_succeeds_in_v1_at_the_first_substep_inside_the_window():
    _, v0 = run(OrbitRaiseEnv(**OVERSHOOT), lambda obs: TANGENTIAL)
    tol_km = OVERSHOOT["semi_major_axis_tol_km"]
    a_errors = [info["a_error_km"] for *_, info in v0]
    crossing = next(k for k, a in enumerate(a_errors) if a > 0.0)
    assert a_errors[crossing - 1] < -tol_km - 0.1 and a_errors[crossing] > tol_km + 0.1
    assert v0[-1][3] and not v0[-1][4]["is_success"] and a_errors[-1] > 2.0  # overshot

    env = OrbitRaiseV1Env(**OVERSHOOT)
    info0_v1, v1 = run(env, lambda obs: TANGENTIAL)
    assert len(v1) == crossing + 1
    *_, terminated, truncated, info = v1[-1]
    assert terminated and not truncated and info["is_success"] and info["goal_cut"]
    assert abs(info["a_error_km"]) <= tol_km and info["eccentricity"] <= 1e-3
    # The cut is the first sub-step end inside the window, from v0's state at the last
    # step end before the crossing, stepped by v0's stepper n sub-steps at once.
    params = env.params
    v0_env = OrbitRaiseEnv(**OVERSHOOT)
    v0_env.reset(seed=0)
    for _ in range(crossing):
        v0_env.step(TANGENTIAL)
    x, time_s = v0_env.unwrapped._state
    _, step = rtn_rk4_stepper(params.vehicle, params.j2, params.drag)
    mdot = -params.vehicle.thrust_max_N / (G0_M_S2 * params.vehicle.specific_impulse_s)
    thrust = (0.0, params.vehicle.thrust_max_N, 0.0)
    inside = [abs(core.orbit_summary(step(x, *thrust, mdot, 50.0, j)[0]).a
                  - params.target_semi_major_axis_m) <= params.semi_major_axis_tol_m
              for j in range(1, 7)]
    assert inside.index(True) + 1 == info["substeps_flown"] == 2
    flown_s = time_s + 2 * 50.0
    assert info["time_h"] == info["final_time_h"] == pytest.approx(flown_s / 3600, rel=1e-12)
    assert info["burn_time_s"] == pytest.approx(100.0, rel=1e-12)
    assert info["propellant_kg"] == pytest.approx(-mdot * flown_s, rel=1e-9)
    # The reward identity: t_goal_h = -(G + Phi(s_0)) with the time flown.
    total = sum(reward for _, reward, *_ in v1)
    assert -(total + info0_v1["potential_h"]) == pytest.approx(flown_s / 3600, abs=1e-9)


def test_a_goal_first_met_at_the_step_end_is_v0s_success_bit_for_bit():
    _, v0 = run(OrbitRaiseEnv(**OVERSHOOT), lambda obs: TANGENTIAL, steps=10)
    # The window (0.05 km) around the 10th step end: its 5th sub-step end, ~0.09 km
    # before, is outside.
    a_m = (OVERSHOOT["target_altitude_km"] + v0[-1][4]["a_error_km"]) * 1e3
    options = {**OVERSHOOT, "target_altitude_km": a_m / 1e3, "semi_major_axis_tol_km": 0.05}
    _, v0 = run(OrbitRaiseEnv(**options), lambda obs: TANGENTIAL)
    _, v1 = run(OrbitRaiseV1Env(**options), lambda obs: TANGENTIAL)
    assert len(v0) == len(v1) == 10 and v0[-1][4]["is_success"]
    for (o0, r0, te0, tr0, i0), (o1, r1, te1, tr1, i1) in zip(v0, v1):
        assert o1[:11].tobytes() == o0.tobytes() and (r1, te1, tr1) == (r0, te0, tr0)
        assert {k: v for k, v in i1.items() if k not in ("substeps_flown", "goal_cut")} == i0
        assert i1["substeps_flown"] == 6 and not i1["goal_cut"]


def test_step_a_error_is_the_a_error_over_one_full_thrust_steps_gain():
    env = OrbitRaiseV1Env(j2=False, drag=False, raan_deg=0.0, arg_latitude_deg=0.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (12,) and obs[11] == -core_v1.STEP_A_ERROR_BOUND  # 300 km to go
    # Gauss, from the energy (2.16)-(2.17): the change of a over one full tangential step
    # without J2 or drag.
    a_before = env.unwrapped._summary.a
    predicted = core_v1.full_thrust_step_delta_a_m(a_before, env.unwrapped._state.x[6],
                                                   env.params)
    env.step(TANGENTIAL)
    assert env.unwrapped._summary.a - a_before == pytest.approx(predicted, rel=2e-3)
    env = OrbitRaiseV1Env(**OVERSHOOT)
    obs, _ = env.reset(seed=0)
    expected = -5.204e3 / core_v1.full_thrust_step_delta_a_m(
        R_EARTH_M + 545e3, env.params.vehicle.wet_mass_kg, env.params)
    assert obs[11] == pytest.approx(expected, rel=1e-6) and -10.0 < obs[11] < -9.0


def test_registry_entry_policies_and_gymnasiums_version_notice():
    v0, v1 = sc_envs.env_entry(V0), sc_envs.env_entry(V1)
    assert v1.main_metric == v0.main_metric and v1.max_episode_steps == v0.max_episode_steps
    assert v1.vector_entry_point is None  # gymnasium.make_vec falls back to SyncVectorEnv
    assert available_policies(V1) == available_policies(V0)
    env = gym.make_vec(V1, 2)
    assert isinstance(env, gym.vector.SyncVectorEnv) and env.observation_space.shape == (2, 12)
    env.close()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym.make(V0).close()
    assert [superseded_notice(str(w.message), V0) for w in caught] == [True]


@pytest.mark.parametrize("options", [
    {"substeps": 0}, {"substeps": 2.5}, {"semi_major_axis_tol_km": -1.0},
    {"eccentricity_tol": 1.0}, {"target_altitude_km": 800.0}, {"j2": 1},
    {"control_step_s": 3600.0, "substeps": 1}, {"no_such_option": 1},
    {"target_inclination_deg": 120.0},
])
def test_option_errors_are_v0s_naming_v1(options):
    with pytest.raises(ValueError) as v0_error:
        OrbitRaiseEnv(**options)
    with pytest.raises(ValueError) as v1_error:
        OrbitRaiseV1Env(**options)
    message = str(v0_error.value)
    assert message.startswith("OrbitRaise-v0: ")
    assert str(v1_error.value) == message.replace("OrbitRaise-v0", "OrbitRaise-v1")


def test_reset_option_and_action_errors_name_v1():
    env = OrbitRaiseV1Env()
    with pytest.raises(ValueError, match=r"^OrbitRaise-v1: unknown reset option"):
        env.reset(seed=0, options={"substeps": 3})
    with pytest.raises(ValueError, match=r"^OrbitRaise-v1: option 'target_altitude_km'"):
        env.reset(seed=0, options={"target_altitude_km": 100.0})
    with pytest.raises(RuntimeError, match=r"^OrbitRaise-v1: call reset\(\)"):
        env.step(TANGENTIAL)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="OrbitRaise-v1"):
        env.step(np.array([np.nan, 0.0, 0.0]))


def test_empty_tank_burn_is_monitored_too():
    vehicle = dataclasses.replace(LowThrustSmallsat(), propellant_mass_kg=0.05)
    env = OrbitRaiseV1Env(vehicle=vehicle, target_altitude_km=270.0)
    _, steps = run(env, lambda obs: np.array([1.0, 0.0, 0.0], dtype=np.float32))
    *_, terminated, _, info = steps[-1]
    assert terminated and info["termination"] == "propellant" and len(steps) == 50
    assert info["substeps_flown"] == 6 and not info["goal_cut"]
    assert env.unwrapped._state.x[6] == vehicle.wet_mass_kg - 0.05


@pytest.mark.parametrize("burn_left_s, substeps, cut_in_step_s", [
    (130.0, 2, 2 * 130.0 / 3),  # 3 burn sub-steps of 43.3 s: cut inside the burn
    (80.0, 2, 80.0),            # 2 of 40 s: cut at the burn's end, the mass set to m_dry
])
def test_a_cut_in_the_step_that_empties_the_tank(burn_left_s, substeps, cut_in_step_s):
    """The overshoot case's crossing step flown with the tank emptying within it (a state
    the options' feasibility check would not let a task start towards): the cut comes at
    the first sub-step end inside the window, the burn time and the propellant counted to
    there, the elapsed time the cut's."""
    v0_env = OrbitRaiseEnv(**OVERSHOOT)
    _, v0 = run(v0_env, lambda obs: TANGENTIAL)
    crossing = next(k for k, (*_, info) in enumerate(v0) if info["a_error_km"] > 0.0)
    v0_env.reset(seed=0)
    for _ in range(crossing):
        v0_env.step(TANGENTIAL)
    x, time_s = v0_env.unwrapped._state
    params = OrbitRaiseV1Env(**OVERSHOOT).params
    vehicle = params.vehicle
    mdot = vehicle.thrust_max_N / (G0_M_S2 * vehicle.specific_impulse_s)  # [kg/s]
    state = core.OrbitRaiseState((*x[:6], params.dry_mass_kg + burn_left_s * mdot), time_s)
    new, diag = core_v1.monitored_transition(state, (0.0, vehicle.thrust_max_N, 0.0), params)
    assert diag.goal_cut and diag.substeps_flown == substeps
    assert core_v1.goal_met(core.orbit_summary(new.x), params)
    # The burn the tank feeds, propellant / mdot, is known to ~1e-11 (m_dry + m_p - m_dry).
    assert diag.burn_time_s == pytest.approx(cut_in_step_s, rel=1e-9)
    assert diag.elapsed_s == pytest.approx(cut_in_step_s, rel=1e-9)
    assert new.time_s == pytest.approx(time_s + cut_in_step_s, rel=1e-12)
    left_kg = new.x[6] - params.dry_mass_kg
    assert left_kg == pytest.approx((burn_left_s - cut_in_step_s) * mdot, rel=1e-9, abs=1e-15)
    if burn_left_s == cut_in_step_s:
        assert new.x[6] == params.dry_mass_kg  # set at the burn's end, as v0 sets it

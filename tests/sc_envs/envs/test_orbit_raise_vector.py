"""The natively batched ``OrbitRaise-v0`` (``orbit_raise.vector``) equals ``SyncVectorEnv`` of
the single env bit for bit: observations, rewards, flags and infos (keys in order, dtypes,
values and ``_key`` masks), through every kind of episode end and its autoreset, reset
options, masked resets and seed lists; and the batched core functions equal the scalar
ones. ``tests/test_env_contract.py`` checks the registry-wide clause on a short run."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sc_envs
from sc_envs.constants import R_EARTH_M
from sc_envs.envs.orbit_raise import core
from sc_envs.envs.orbit_raise.params import OrbitRaiseParams, potential_h, potential_h_batch
from sc_envs.envs.orbit_raise.vector import OrbitRaiseVectorEnv
from sc_envs.spacecraft import LowThrustSmallsat

ENV_ID = "sc_envs/OrbitRaise-v0"
N_ENVS = 5
#: Tasks whose episodes end within a few steps, one per kind of end (and the default task,
#: cut by max_episode_steps), with the end they reach.
QUICK_GOAL = {"initial_altitude_km": 250.0, "target_altitude_km": 252.0,
              "semi_major_axis_tol_km": 5.0, "eccentricity_tol": 0.5, "inclination_tol_deg": 10}
TASKS = {
    "time_limit_wrapper": ({"max_episode_steps": 4}, None),
    "success": (QUICK_GOAL, "success"),
    "propellant": ({"initial_altitude_km": 250.0, "target_altitude_km": 251.0,
                    "vehicle": LowThrustSmallsat(propellant_mass_kg=0.0025)}, "propellant"),
    "altitude_band": ({"altitude_min_km": 249.0}, "altitude_band"),
    "time_limit": ({"time_limit_factor": 0.003, "j2": False}, "time_limit"),
    "no_drag": ({"drag": False, "time_limit_factor": 0.01}, "time_limit"),
}


def assert_identical(got, want, where: str) -> None:
    """Equal bit for bit: arrays by dtype and bytes (object arrays by value), dicts by key
    order and entries, tuples entry by entry."""
    if isinstance(want, tuple):
        assert len(got) == len(want), where
        for k, (a, b) in enumerate(zip(got, want)):
            assert_identical(a, b, f"{where}[{k}]")
    elif isinstance(want, dict):
        assert list(got) == list(want), (where, list(got), list(want))
        for key in want:
            assert_identical(got[key], want[key], f"{where}[{key!r}]")
    else:
        assert got.dtype == want.dtype, (where, got.dtype, want.dtype)
        if want.dtype == object:
            assert got.tolist() == want.tolist(), where
        else:
            assert got.shape == want.shape and got.tobytes() == want.tobytes(), (where, got,
                                                                                 want)


def make_pair(**kwargs):
    vec = gym.make_vec(ENV_ID, N_ENVS, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec(ENV_ID, N_ENVS, vectorization_mode="sync", **kwargs)
    return vec, sync


def random_actions(rng, n: int) -> np.ndarray:
    """Inside and outside the box, exact zeros (a coast) and tiny ones (norm3's rescaling)."""
    actions = rng.uniform(-1.6, 1.6, (n, 3)).astype(np.float32)
    actions[rng.random(n) < 0.15] = 0.0
    actions[rng.random(n) < 0.1] *= np.float32(1e-30)
    actions[rng.random(n) < 0.1, 2] = 0.0
    return actions


@pytest.mark.parametrize("name", list(TASKS))
def test_vector_env_equals_sync_vector_env_bit_for_bit(name):
    kwargs, end = TASKS[name]
    vec, sync = make_pair(**kwargs)
    assert isinstance(vec, OrbitRaiseVectorEnv)
    assert_identical(vec.reset(seed=7), sync.reset(seed=7), "reset")
    rng = np.random.default_rng(len(name))
    ends = set()
    n_done = 0
    for k in range(24):
        actions = random_actions(rng, N_ENVS)
        got, want = vec.step(actions), sync.step(actions.copy())
        assert_identical(got, want, f"step {k}")
        n_done += int(np.sum(want[2] | want[3]))
        if "termination" in want[4]:
            ends.update(t for t in want[4]["termination"].tolist() if t is not None)
        if k == 11:  # a masked reset with a task option, mid-run
            options = {"reset_mask": np.array([True, False, True, False, False]),
                       "raan_deg": 30.0, "arg_latitude_deg": 45.0}
            assert_identical(vec.reset(options=dict(options)), sync.reset(options=dict(options)),
                             "masked reset")
    assert n_done >= N_ENVS
    if end is not None:
        assert end in ends, ends
    vec.close()
    sync.close()


def test_reset_options_seed_lists_and_the_burn_to_empty_step():
    """Per-episode tasks from reset options (each row keeps its own target and limits until
    its autoreset restores the constructor's), a seed list with None, and the rare step that
    empties the tank (the scalar burn-then-coast for that row)."""
    vehicle = LowThrustSmallsat(propellant_mass_kg=0.0031)
    vec, sync = make_pair(vehicle=vehicle, initial_altitude_km=250.0, target_altitude_km=251.0)
    seeds = [3, None, 5, 0, 11]
    options = {"target_altitude_km": 251.5, "initial_inclination_deg": 30.0}
    got, want = vec.reset(seed=seeds, options=dict(options)), sync.reset(seed=seeds,
                                                                         options=dict(options))
    seeded = np.array([True, False, True, True, True])  # row 1 draws from fresh entropy
    assert got[0][seeded].tobytes() == want[0][seeded].tobytes()
    assert list(got[1]) == list(want[1])
    for key, value in want[1].items():
        assert got[1][key][seeded].tobytes() == value[seeded].tobytes(), key
    seeds[1] = 8
    assert_identical(vec.reset(seed=seeds, options=dict(options)),
                     sync.reset(seed=seeds, options=dict(options)), "reset")
    full = np.tile(np.array([0.0, 1.0, 0.0], dtype=np.float32), (N_ENVS, 1))
    burns = []
    for k in range(8):
        got, want = vec.step(full), sync.step(full)
        assert_identical(got, want, f"step {k}")
        burns.extend(want[4]["burn_time_s"][want[4]["_burn_time_s"]].tolist())
    assert any(0.0 < b < 300.0 for b in burns)  # a partial burn happened


def test_registry_entry_and_errors():
    assert sc_envs.ENVS[ENV_ID].vector_entry_point.endswith(":OrbitRaiseVectorEnv")
    with pytest.raises(ValueError, match=r"OrbitRaise-v0.*unknown"):
        OrbitRaiseVectorEnv(2, bogus=1)
    with pytest.raises(ValueError, match=r"OrbitRaise-v0.*'target_altitude_km'"):
        OrbitRaiseVectorEnv(2, target_altitude_km=5000.0)
    env = OrbitRaiseVectorEnv(2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 3)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"OrbitRaise-v0.*'initial_altitude_km'"):
        env.reset(options={"initial_altitude_km": 100.0})
    with pytest.raises(ValueError, match=r"OrbitRaise-v0.*\(0, 2\)"):
        env.step(np.array([[0.0, 0.0, np.inf], [0.0, 0.0, 0.0]]))


def test_batched_core_functions_equal_the_scalar_ones():
    rng = np.random.default_rng(4)
    params = OrbitRaiseParams()
    n = 64
    states = [core.initial_state(params, *rng.uniform(0.0, 2.0 * math.pi, 2)) for _ in range(n)]
    x = np.array([s.x for s in states])
    thrust = rng.uniform(-0.057, 0.057, (3, n))
    thrust[:, 0] = 0.0
    y = np.ascontiguousarray(x[:, :6].T.reshape(2, 3, n))
    y_next, m_next, burn, low, high = core.transition_batch(y, x[:, 6], thrust, params)
    summary = core.orbit_summary_batch(y_next)
    target_altitudes = rng.uniform(400e3, 650e3, n)
    targets = R_EARTH_M + target_altitudes
    inclinations = rng.uniform(0.4, 0.6, n)
    potential = potential_h_batch(summary.a, summary.e, summary.inclination, m_next, targets,
                                  inclinations, params.vehicle)
    for i, state in enumerate(states):
        nxt, result = core.transition(state, thrust[:, i].tolist(), params)
        assert (*y_next[:, :, i].ravel().tolist(), float(m_next[i])) == nxt.x
        assert (burn[i], low[i], high[i]) == result
        scalar = core.orbit_summary(nxt.x)
        assert tuple(float(field[i]) for field in summary) == scalar
        task = OrbitRaiseParams(target_altitude_m=float(target_altitudes[i]),
                                target_inclination_rad=inclinations[i])
        assert float(potential[i]) == potential_h(scalar.a, scalar.e, scalar.inclination,
                                                  nxt.x[6], task)
    obs = core.observation_batch(summary, m_next, np.full(n, 300.0),
                                 np.full(n, params.target_semi_major_axis_m),
                                 np.full(n, params.target_inclination_rad),
                                 np.full(n, params.time_limit_s), params)
    for i in range(n):
        state = core.OrbitRaiseState(tuple(float(v) for v in (*y_next[:, :, i].ravel(),
                                                              m_next[i])), 300.0)
        assert obs[i].tobytes() == core.observation(
            state, core.orbit_summary(state.x), params).tobytes()
    extremes = np.array([0.0, 1e-300, 3e-160, 1e200, 1.0])
    assert core.norm3_batch(extremes, extremes[::-1], extremes).tolist() == [
        core.norm3(a, b, a) for a, b in zip(extremes.tolist(), extremes[::-1].tolist())]

"""Boundary cases of the Gymnasium environments that used to fail (a NaN state, an
overflow, a traceback other than a ValueError naming the field, or silent coercion) and
how each behaves now. One table per boundary: actions, constructor options, reset options
and seeds, vector-env arguments, and the numerical helpers at the root of the overflows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sc_envs.dynamics.low_thrust import edelbaum_delta_v, rocket_burn_time_s
from sc_envs.envs._options import unit_vector
from sc_envs.envs.multi_target_pointing.env import MultiTargetPointingEnv
from sc_envs.envs.multi_target_pointing.vector import MultiTargetPointingVectorEnv
from sc_envs.envs.orbit_raise import core as orbit_raise_core
from sc_envs.envs.orbit_raise.env import OrbitRaiseEnv
from sc_envs.envs.slew.env import SlewEnv
from sc_envs.envs.slew.vector import SlewVectorEnv
from sc_envs.spacecraft import AgileImager, LowThrustSmallsat

ENVS = {
    "slew": (SlewEnv, 4),
    "pointing": (MultiTargetPointingEnv, 4),
    "orbit": (lambda **kw: OrbitRaiseEnv(raan_deg=0.0, arg_latitude_deg=0.0, **kw), 3),
}


def first_step(name: str, action):
    make, _ = ENVS[name]
    env = make()
    env.reset(seed=0)
    return env.step(action)


# ---- actions ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(ENVS))
@pytest.mark.parametrize("convert", [list, tuple, lambda a: np.asarray(a, np.float32),
                                     lambda a: np.asarray(a).astype(np.int64),
                                     lambda a: np.asarray(a).astype(bool)],
                         ids=["list", "tuple", "float32", "int64", "bool"])
def test_array_likes_are_accepted_as_numpy_would_convert_them(name, convert):
    action = np.array([1.0, 0.0, 1.0, 1.0])[:ENVS[name][1]]
    obs, reward, *_ = first_step(name, convert(action))
    obs_ref, reward_ref, *_ = first_step(name, action)
    np.testing.assert_array_equal(obs, obs_ref)
    assert reward == reward_ref


BAD_ACTIONS = {
    "complex": lambda n: np.ones(n, dtype=complex),
    "strings": lambda n: ["a"] * n,
    "numeric strings": lambda n: ["0.5"] * n,
    "None": lambda n: None,
    "dict": lambda n: {"a": 1},
    "ragged": lambda n: [[1.0], [1.0, 2.0]],
    "objects": lambda n: np.array([None] * n),
    "scalar": lambda n: 0.5,
    "2-D": lambda n: np.zeros((1, n)),
    "too long": lambda n: np.zeros(n + 1),
    "too short": lambda n: np.zeros(n - 1),
}


@pytest.mark.parametrize("name", sorted(ENVS))
@pytest.mark.parametrize("bad", sorted(BAD_ACTIONS))
def test_non_numeric_or_misshaped_actions_raise_naming_the_action(name, bad):
    with pytest.raises(ValueError, match=r"action must be a real array of shape"):
        first_step(name, BAD_ACTIONS[bad](ENVS[name][1]))


@pytest.mark.parametrize("name, action, pattern", [
    ("slew", [np.nan, 0.0, 0.0, 0.0], r"Slew-v0.*indices \[0\]"),
    ("slew", [0.0, np.inf, 0.0, -np.inf], r"Slew-v0.*indices \[1, 3\]"),
    ("pointing", [np.nan, 0.0, 0.0, 0.0], r"MultiTargetPointing-v0.*indices \[0\]"),
    ("pointing", [0.0, np.inf, 0.0, -np.inf], r"MultiTargetPointing-v0.*indices \[1, 3\]"),
    ("orbit", [np.nan, 0.1, np.inf], r"OrbitRaiseEnv.*0 \(R\), 2 \(N\)"),
])
def test_non_finite_actions_raise_naming_the_components(name, action, pattern):
    with pytest.raises(ValueError, match=pattern):
        first_step(name, np.array(action, dtype=np.float32))


@pytest.mark.skipif(np.finfo(np.longdouble).max <= np.finfo(np.float64).max,
                    reason="long double is float64 here")
@pytest.mark.parametrize("name", sorted(ENVS))
def test_long_double_actions_beyond_the_float64_range_are_refused(name):
    action = np.zeros(ENVS[name][1], dtype=np.longdouble)
    action[0] = np.longdouble("1e400")
    with pytest.raises(ValueError, match="beyond the float64 range"):
        first_step(name, action)
    action[0] = 0.5
    np.testing.assert_array_equal(first_step(name, action)[0],
                                  first_step(name, action.astype(np.float64))[0])


@pytest.mark.parametrize("name", ["slew", "pointing"])
@pytest.mark.parametrize("raw, dtype, n_clipped", [
    ([2.0, -3.0, 0.5, 1.0], np.float32, 2),
    *[([huge, -huge, 0.5, huge], np.float64, 3) for huge in (1e154, 1e308, -1.7e308)],
])
def test_out_of_box_wheel_actions_act_as_the_clipped_action_and_are_counted(name, raw, dtype,
                                                                           n_clipped):
    make, _ = ENVS[name]
    env, reference = make(), make()
    env.reset(seed=3)
    reference.reset(seed=3)
    action = np.array(raw, dtype=dtype)
    for step in (1, 2):
        obs, reward, *_, info = env.step(action)
        obs_ref, reward_ref, *_, info_ref = reference.step(np.clip(action, -1.0, 1.0))
        assert info["action_clipped"] == n_clipped
        assert info["action_clipped_total"] == n_clipped * step
        assert info_ref["action_clipped"] == 0
        np.testing.assert_array_equal(obs, obs_ref)
        assert reward == reward_ref


@pytest.mark.parametrize("action", [
    [0.0, 1e154, 0.0], [1e154, 1e154, 1e154], [1e308, 1e308, 1e308], [0.0, -1e200, 1e200],
    [1.7e308, -1.7e308, 5e-324], [3.0, 1.5, 0.0],
])
def test_huge_finite_thrust_actions_give_full_thrust_along_their_direction(action):
    """Used to be zero thrust from 1e154 up: ||action||² overflowed to inf."""
    obs, reward, *_, info = first_step("orbit", np.array(action))
    unit = np.array(action) / np.abs(action).max()
    obs_ref, reward_ref, *_ = first_step("orbit", unit)
    assert info["thrust_N"] == pytest.approx(LowThrustSmallsat().thrust_max_N, rel=1e-15)
    assert info["burn_time_s"] == 300.0 and info["action_norm_scaled"]
    np.testing.assert_array_equal(obs, obs_ref)
    assert reward == reward_ref


def test_tiny_thrust_actions_do_not_underflow_to_a_different_thrust():
    *_, info = first_step("orbit", np.array([0.0, 1e-170, 0.0]))
    assert info["thrust_N"] == pytest.approx(1e-171, rel=1e-12) and info["burn_time_s"] == 300.0


# ---- constructor options ---------------------------------------------------------------

@pytest.mark.parametrize("make, kwargs, name", [
    # Slew-v0: NaN states (1/h = inf; quaternion overflow), OverflowError, infinite energy
    (SlewEnv, {"control_step_s": 1e-320}, "control_step_s"),
    (SlewEnv, {"control_step_s": 1e40}, "control_step_s"),
    (SlewEnv, {"control_step_s": 100.0}, "n_substeps"),  # 25.6 rad per RK4 sub-step
    (SlewEnv, {"rate_tol_rad_s": 1e300}, "rate_tol_rad_s"),
    (SlewEnv, {"energy_weight_s_per_J": 1e308}, "energy_weight_s_per_J"),
    (SlewEnv, {"n_substeps": 10**7}, "n_substeps"),
    (SlewEnv, {"vehicle": AgileImager(rotor_inertia_kg_m2=1e-320)}, "vehicle"),
    (SlewEnv, {"vehicle": AgileImager(inertia_kg_m2=np.diag([1e-300] * 3))}, "n_substeps"),
    (SlewEnv, {"target_axis": np.array([1.0, 0.0, 0.0], dtype=complex)}, "target_axis"),
    (SlewEnv, {"target_axis": [True, False, False]}, "target_axis"),
    # MultiTargetPointing-v0: infinite rewards, NaN states, ambiguous truth values
    (MultiTargetPointingEnv, {"gamma": 1e-320}, "gamma"),
    (MultiTargetPointingEnv, {"rho": 1e308}, "rho"),
    (MultiTargetPointingEnv, {"disturbance_torque_Nm": [1e300, 0, 0]}, "disturbance_torque_Nm"),
    (MultiTargetPointingEnv, {"disturbance_torque_random_Nm": 1e300},
     "disturbance_torque_random_Nm"),
    (MultiTargetPointingEnv, {"inertia_mismatch": 0.7}, "inertia_mismatch"),
    (MultiTargetPointingEnv, {"task": np.array([1, 2])}, "task"),
    (MultiTargetPointingEnv, {"gamma_on": np.array([1, 2])}, "gamma_on"),
    (MultiTargetPointingEnv, {"vehicle": AgileImager(mass_kg=1e-300)}, "vehicle"),
    # OrbitRaise-v0: OverflowError, TypeError, a wrong 'infeasible' message, NaN observations
    (OrbitRaiseEnv, {"control_step_s": 1e-320}, "control_step_s"),
    (OrbitRaiseEnv, {"time_limit_factor": 1e306}, "time_limit_factor"),
    (OrbitRaiseEnv, {"semi_major_axis_tol_km": 1e306}, "semi_major_axis_tol_km"),
    (OrbitRaiseEnv, {"eccentricity_tol": 2.0}, "eccentricity_tol"),
    (OrbitRaiseEnv, {"failure_penalty_h": 1e308}, "failure_penalty_h"),
    (OrbitRaiseEnv, {"control_step_s": 3600.0, "substeps": 1}, "substeps"),
    (OrbitRaiseEnv, {"control_step_s": 2384.0}, "substeps"),  # 0.40 rad: crashed in RK4
    (OrbitRaiseEnv, {"vehicle": LowThrustSmallsat(thrust_max_N=1e4)}, "vehicle.s thrust"),
    (OrbitRaiseEnv, {"vehicle": LowThrustSmallsat(specific_impulse_s=1e300)}, "vehicle"),
    (OrbitRaiseEnv, {"vehicle": LowThrustSmallsat(thrust_max_N=1e-300)}, "time_limit_factor"),
    (OrbitRaiseEnv, {"not_an_option": 1}, "not_an_option"),
    (OrbitRaiseEnv, {"altitude_max_km": 500.0}, "altitude_max_km"),
    (OrbitRaiseEnv, {"initial_altitude_km": 150.0}, "initial_altitude_km"),
    (OrbitRaiseEnv, {"target_altitude_km": 700.0}, "target_altitude_km"),
    (OrbitRaiseEnv, {"initial_inclination_deg": -1.0}, "initial_inclination_deg"),
    (OrbitRaiseEnv, {"target_inclination_deg": 181.0}, "target_inclination_deg"),
    (OrbitRaiseEnv, {"target_inclination_deg": 100.0}, "target_inclination_deg"),  # propellant
    (OrbitRaiseEnv, {"substeps": 0}, "substeps"),
    (OrbitRaiseEnv, {"control_step_s": -300.0}, "control_step_s"),
    (OrbitRaiseEnv, {"eccentricity_tol": 0.0}, "eccentricity_tol"),
    (OrbitRaiseEnv, {"altitude_min_km": 600.0, "altitude_max_km": 500.0}, "altitude_min_km"),
    (OrbitRaiseEnv, {"j2": "yes"}, "j2"),
    (OrbitRaiseEnv, {"target_altitude_km": float("nan")}, "target_altitude_km"),
])
def test_invalid_options_raise_a_value_error_naming_the_field(make, kwargs, name):
    with pytest.raises(ValueError, match=name):
        make(**kwargs)


WHEEL_ENVS = {"slew": (SlewEnv, SlewVectorEnv),
              "pointing": (MultiTargetPointingEnv, MultiTargetPointingVectorEnv)}
REFUSED_WHEEL_OPTIONS = {
    "slew": [
        ("control_step_s", 0.0), ("control_step_s", -0.5), ("control_step_s", math.nan),
        ("n_substeps", 0), ("n_substeps", 1.5), ("attitude_tol_deg", -0.1),
        ("attitude_tol_deg", 0.0), ("rate_tol_rad_s", -1e-3), ("energy_weight_s_per_J", -1.0),
        ("max_target_angle_deg", 200.0), ("target_axis", [0.0, 0.0, 0.0]),
        ("target_axis", [1.0, 0.0]), ("target_angle_deg", 181.0), ("render_mode", "ansi"),
        ("vehicle", "AgileImager"), ("not_an_option", 1),
    ],
    "pointing": [
        ("task", "hard"), ("n_substeps", 0), ("n_substeps", 2.5),
        ("initial_attitude_error_deg", -1.0), ("initial_attitude_error_deg", math.nan),
        ("initial_attitude_error_deg", 181.0), ("inertia_mismatch", "large"),
        ("inertia_mismatch", 0.8), ("inertia_mismatch", -0.1),
        ("disturbance_torque_Nm", [1e-4, 0.0]), ("disturbance_torque_Nm", [math.inf, 0, 0]),
        ("disturbance_torque_random_Nm", -1e-4), ("gamma", 0.0), ("rho", -1.0),
        ("gamma_on", "both"), ("hit_tolerance", 0.0), ("vehicle", "AgileImager"),
        ("render_mode", "ansi"), ("not_an_option", 1),
    ],
}


@pytest.mark.parametrize("name, option, value", [
    (name, option, value) for name, cases in REFUSED_WHEEL_OPTIONS.items()
    for option, value in cases])
def test_invalid_option_is_refused_by_the_env_and_its_vector_env_naming_it(name, option,
                                                                            value):
    single, vector = WHEEL_ENVS[name]
    with pytest.raises(ValueError, match=option):
        single(**{option: value})
    if option != "render_mode":
        with pytest.raises(ValueError, match=option):
            vector(2, **{option: value})


@pytest.mark.parametrize("name", sorted(WHEEL_ENVS))
def test_wheel_env_infos_keep_the_reset_keys_and_hold_python_scalars_or_arrays(name):
    env = WHEEL_ENVS[name][0]()
    _, info0 = env.reset(seed=1)
    info = env.step(env.action_space.sample())[-1]
    assert info0.keys() == info.keys()
    for value in info.values():
        assert isinstance(value, (bool, int, float, np.ndarray))


@pytest.mark.parametrize("axis", [[1e-200, 0, 0], [5e-324, -5e-324, 0], [1e200, 1e200, 0],
                                  [1.7e308, 1.7e308, 1.7e308]])
def test_extreme_target_axes_are_normalised_without_underflow_or_overflow(axis):
    env = SlewEnv(target_axis=axis, target_angle_deg=30.0)
    obs, _ = env.reset(seed=0)
    problem = env.reference_problem()
    expected = np.sign(axis) * (np.abs(axis) == np.abs(axis).max())
    np.testing.assert_allclose(problem.target_axis, expected / np.linalg.norm(expected),
                               rtol=1e-15)
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)


def test_a_start_on_the_goal_orbit_succeeds_at_the_first_step():
    """t_lb = 0 used to give max_steps = 0 and a ZeroDivisionError in reset."""
    env = OrbitRaiseEnv(initial_altitude_km=550.0, target_altitude_km=550.0, j2=False)
    obs, info = env.reset(seed=0)
    assert info["time_limit_steps"] == 1 and np.isfinite(obs).all()
    *_, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["termination"] == "success"


# ---- reset arguments -------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(ENVS))
@pytest.mark.parametrize("seed", [-1, 1.5, "a", True])
def test_invalid_seeds_raise_naming_the_seed(name, seed):
    env = ENVS[name][0]()
    with pytest.raises(ValueError, match="'seed'"):
        env.reset(seed=seed)


@pytest.mark.parametrize("name", sorted(ENVS))
def test_numpy_integer_seeds_equal_python_ints(name):
    make = ENVS[name][0]
    obs_np, _ = make().reset(seed=np.int64(5))
    obs_int, _ = make().reset(seed=5)
    np.testing.assert_array_equal(obs_np, obs_int)


@pytest.mark.parametrize("name, options, field", [
    ("slew", {"axis": [0, 0, 0]}, "axis"), ("slew", {"angle_deg": "ninety"}, "angle_deg"),
    ("slew", {"angle_deg": -200.0}, "angle_deg"), ("slew", {"target": 1}, "target"),
    ("pointing", {"task": "easy"}, "task"), ("pointing", {"target": 1}, "target"),
    ("pointing", {"initial_attitude_error_deg": "ten"}, "initial_attitude_error_deg"),
    ("orbit", {"initial_altitude_km": 710.0}, "initial_altitude_km"),
    ("orbit", {"arg_latitude_deg": float("inf")}, "arg_latitude_deg"),
    ("orbit", {"thrust_N": 1.0}, "thrust_N"),
])
def test_invalid_reset_options_raise_naming_the_option(name, options, field):
    with pytest.raises(ValueError, match=field):
        ENVS[name][0]().reset(seed=0, options=options)


@pytest.mark.parametrize("name", sorted(ENVS))
@pytest.mark.parametrize("options", [[("axis", 1)], "axis", 5])
def test_reset_options_must_be_a_dict(name, options):
    with pytest.raises(ValueError, match="'options' must be None or a dict"):
        ENVS[name][0]().reset(seed=0, options=options)


def test_pointing_episode_ends_at_the_window_end():
    """The env truncates itself at t_f (the registered TimeLimit does too) and refuses a
    step past it: a disturbance spun the state up to NaN after about 9,600 steps."""
    env = MultiTargetPointingEnv(disturbance_torque_Nm=[0.004, 0.0, 0.0])
    env.reset(seed=0)
    flags = [env.step(np.zeros(4))[3] for _ in range(600)]
    assert flags == [False] * 599 + [True]
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(4))
    env.reset()
    assert not env.step(np.zeros(4))[3]


# ---- vector envs -----------------------------------------------------------------------

VECTORS = [SlewVectorEnv, MultiTargetPointingVectorEnv]


@pytest.mark.parametrize("make", VECTORS)
@pytest.mark.parametrize("mask", [[1, 0], np.array([0.5, 1.0]), "ab", None, [True]])
def test_vector_reset_mask_must_be_bool_of_the_batch_shape(make, mask):
    env = make(2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="'reset_mask' must be a bool array"):
        env.reset(options={"reset_mask": mask})


@pytest.mark.parametrize("make, clock, step_s", [(SlewVectorEnv, "final_time_s", 0.5),
                                                  (MultiTargetPointingVectorEnv, "time_s", 1.0)])
def test_vector_reset_mask_resets_only_the_masked_envs(make, clock, step_s):
    vec = make(3, **({"max_target_angle_deg": 20.0} if make is SlewVectorEnv else {}))
    vec.reset(seed=0)
    for _ in range(3):
        obs, *_ = vec.step(np.full((3, 4), 0.5, dtype=np.float32))
    options = {"angle_deg": 10.0} if make is SlewVectorEnv else {}
    obs_reset, info = vec.reset(options={"reset_mask": np.array([False, True, False]),
                                         **options})
    np.testing.assert_array_equal(obs_reset[[0, 2]], obs[[0, 2]])
    assert info[clock].tolist() == [3 * step_s, 0.0, 3 * step_s]
    if make is SlewVectorEnv:  # the reset options apply to the masked env: at rest, 10 deg
        assert info["target_angle_deg"][1] == 10.0 and np.all(obs_reset[1, 4:] == 0.0)


@pytest.mark.parametrize("make", VECTORS)
def test_vector_first_reset_must_reset_every_sub_environment(make):
    """Rows left unreset on the first reset had a zero quaternion and went NaN."""
    env = make(2)
    with pytest.raises(ValueError, match="all true on the first reset"):
        env.reset(seed=0, options={"reset_mask": np.array([True, False])})


@pytest.mark.parametrize("make", VECTORS)
@pytest.mark.parametrize("seed", [[-1, 2], [1.0, 2], 1.5, "ab", [1]])
def test_vector_seeds_are_validated(make, seed):
    with pytest.raises(ValueError, match="'seed'"):
        make(2).reset(seed=seed)


@pytest.mark.parametrize("make", VECTORS)
def test_vector_num_envs_beyond_memory_is_refused_with_the_estimate(make):
    with pytest.raises(ValueError, match=r"'num_envs' = 1000000000000 needs about .* GiB"):
        make(10**12)


@pytest.mark.parametrize("make", VECTORS)
@pytest.mark.parametrize("actions", [np.ones((2, 4), dtype=complex), "x", None, np.ones(4),
                                     [[0.1] * 4, [0.1] * 3]])
def test_vector_actions_must_be_real_of_the_batch_shape(make, actions):
    env = make(2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must be a real array of shape \(2, 4\)"):
        env.step(actions)


def test_pointing_vector_env_ends_episodes_at_the_window():
    with pytest.raises(ValueError, match="max_episode_steps"):
        MultiTargetPointingVectorEnv(2, max_episode_steps=601)
    env = MultiTargetPointingVectorEnv(2, max_episode_steps=600)
    env.reset(seed=0)
    truncated = [env.step(np.zeros((2, 4)))[3].copy() for _ in range(601)]
    assert [t.all() for t in truncated[598:]] == [False, True, False]


# ---- numerical helpers -----------------------------------------------------------------

def test_unit_vector_is_plain_normalisation_in_the_normal_range():
    rng = np.random.default_rng(0)
    for v in rng.standard_normal((200, 3)) * 10.0 ** rng.uniform(-100, 100, (200, 1)):
        np.testing.assert_array_equal(unit_vector(v), v / np.linalg.norm(v))
    for v in ([5e-324, 0, 0], [1.7e308, -1.7e308, 1e308], [1e-200, 2e-200, 2e-200]):
        u = unit_vector(np.array(v))
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=4e-16)


def test_norm3_matches_the_plain_norm_and_survives_extreme_magnitudes():
    rng = np.random.default_rng(1)
    for x, y, z in rng.standard_normal((200, 3)) * 10.0 ** rng.uniform(-140, 140, (200, 1)):
        assert orbit_raise_core.norm3(x, y, z) == math.sqrt(x * x + y * y + z * z)
    assert orbit_raise_core.norm3(1e308, 1e308, 1e308) == pytest.approx(math.sqrt(3) * 1e308)
    assert orbit_raise_core.norm3(3e-300, 4e-300, 0.0) == pytest.approx(5e-300, rel=1e-15)
    assert orbit_raise_core.norm3(0.0, 0.0, 0.0) == 0.0


@pytest.mark.parametrize("args", [(0.0, 7e6, 0.0), (-7e6, 7e6, 0.0), (math.nan, 7e6, 0.0),
                                  (7e6, 7e6, math.inf)])
def test_edelbaum_refuses_non_physical_radii(args):
    with pytest.raises(ValueError, match="edelbaum_delta_v"):
        edelbaum_delta_v(*args)


@pytest.mark.parametrize("args", [(-1e8, 100.0), (math.nan, 100.0), (100.0, 0.0),
                                  (100.0, math.inf)])
def test_rocket_burn_time_refuses_negative_delta_v_and_bad_mass(args):
    """A delta-v of -1e8 m/s used to be an OverflowError in exp."""
    with pytest.raises(ValueError, match="rocket_burn_time_s"):
        rocket_burn_time_s(*args, LowThrustSmallsat())


@pytest.mark.parametrize("thrust", [(0.2, 0.0, 0.0), (math.nan, 0.0, 0.0), (0.0, math.inf, 0.0)])
def test_transition_refuses_thrust_beyond_t_max_or_non_finite(thrust):
    params = orbit_raise_core.OrbitRaiseParams()
    state = orbit_raise_core.initial_state(params, 0.0, 0.0)
    with pytest.raises(ValueError, match="thrust_rtn_N"):
        orbit_raise_core.transition(state, thrust, params)


# ---- API checkers under valid options, their edges included ---------------------------

VALID_OPTIONS = [
    ("sc_envs/Slew-v0", {"control_step_s": 0.25, "n_substeps": 1, "max_target_angle_deg": 30.0}),
    ("sc_envs/Slew-v0", {"target_axis": [0.0, 0.0, 1.0], "target_angle_deg": 60.0,
                         "energy_weight_s_per_J": 0.0}),
    ("sc_envs/Slew-v0", {"render_mode": "rgb_array", "attitude_tol_deg": 1.0,
                         "rate_tol_rad_s": 1e-2}),
    ("sc_envs/Slew-v0", {"control_step_s": 3.9, "n_substeps": 1}),  # h ω_max = 0.998 rad
    ("sc_envs/Slew-v0", {"control_step_s": 1e-3, "energy_weight_s_per_J": 1e6}),
    ("sc_envs/MultiTargetPointing-v0", {"task": "random"}),
    ("sc_envs/MultiTargetPointing-v0", {"inertia_mismatch": "thesis",
                                        "disturbance_torque_Nm": [1e-4, -2e-4, 5e-5],
                                        "disturbance_torque_random_Nm": 1e-4,
                                        "initial_attitude_error_deg": 10.0}),
    ("sc_envs/MultiTargetPointing-v0", {"n_substeps": 1, "inertia_mismatch": 0.35,
                                        "disturbance_torque_random_Nm": 1e-3}),
    ("sc_envs/MultiTargetPointing-v0", {"gamma": 1e-12, "rho": 1e12, "gamma_on": "rate"}),
    ("sc_envs/OrbitRaise-v0", {"j2": False, "drag": False, "target_altitude_km": 400.0,
                               "arg_latitude_deg": 10.0}),
    ("sc_envs/OrbitRaise-v0", {"initial_altitude_km": 300.0, "target_altitude_km": 350.0,
                               "initial_inclination_deg": 51.6, "target_inclination_deg": 52.0,
                               "substeps": 10, "render_mode": "rgb_array"}),
    ("sc_envs/OrbitRaise-v0", {"control_step_s": 63.0, "substeps": 1}),  # 0.0748 rad at 200 km
    ("sc_envs/OrbitRaise-v0", {"altitude_min_km": 100.0, "altitude_max_km": 1000.0,
                               "initial_altitude_km": 999.0, "target_altitude_km": 101.0,
                               "failure_penalty_h": 1e6}),
]


@pytest.mark.parametrize("env_id, kwargs", VALID_OPTIONS)
def test_api_checkers_pass_without_warnings_under_valid_options(env_id, kwargs, check_api):
    """Gymnasium's and SB3's checkers (``tests/conftest.py``); the registered defaults are
    checked by ``tests/test_env_contract.py``."""
    check_api(env_id, **kwargs)

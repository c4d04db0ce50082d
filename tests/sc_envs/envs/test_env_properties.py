"""Property-based tests of the Gymnasium environments' boundaries (hypothesis).

For constructor options, reset options and actions drawn from valid ranges, their edges
and junk (NaN, inf, 1e308, denormals, wrong types and shapes), each env either refuses the
input with a ``ValueError`` whose message names the offending field, or every observation
it returns is finite and inside its observation space and every reward is finite. Out-of-box
finite actions behave exactly as the clipped (Slew, pointing) or norm-scaled (orbit raise)
action. Derandomised, so CI sees the same examples every run; episodes are a few steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from sc_envs.envs.multi_target_pointing.env import MultiTargetPointingEnv
from sc_envs.envs.multi_target_pointing.vector import MultiTargetPointingVectorEnv
from sc_envs.envs.orbit_raise.env import OrbitRaiseEnv
from sc_envs.envs.slew.env import SlewEnv
from sc_envs.envs.slew.vector import SlewVectorEnv
from sc_envs.spacecraft import AgileImager, LowThrustSmallsat

SETTINGS = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

# ---- value strategies ------------------------------------------------------------------

EDGE_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-300, 1e300,
               1.7e308, -1.7e308]
junk = st.one_of(st.sampled_from(EDGE_FLOATS), st.none(), st.booleans(), st.text(max_size=3),
                 st.lists(st.floats(), max_size=3), st.integers(-10**30, 10**30),
                 st.complex_numbers(max_magnitude=2.0))


def mostly(valid, rare=junk, one_in: int = 8):
    """``valid``, except about once in ``one_in`` draws ``rare`` (identical branches of
    ``st.one_of`` would be merged, so the weight is drawn explicitly)."""
    return st.integers(1, one_in).flatmap(lambda i: rare if i == one_in else valid)


def real(low: float, high: float):
    """Mostly valid reals (including both edges), sometimes junk."""
    return mostly(st.one_of(st.floats(low, high), st.sampled_from([low, high])))


def vector3(scale: float):
    """Mostly finite 3-vectors over many magnitudes, sometimes junk or a wrong length."""
    entries = st.one_of(st.floats(-scale, scale), st.sampled_from([0.0, 1e-200, -1e-310]))
    tiny_or_huge = st.lists(st.sampled_from([1e-300, -5e-324, 1e200, -1.7e308, 0.0]),
                            min_size=3, max_size=3)
    return st.one_of(st.lists(entries, min_size=3, max_size=3), tiny_or_huge, junk,
                     st.lists(st.floats(allow_nan=True), min_size=2, max_size=4))


def options(specs: dict):
    """A dict of up to 3 options drawn from ``specs`` (name -> value strategy), plus
    sometimes an unknown option."""
    keys = st.lists(st.sampled_from(sorted(specs)), max_size=3, unique=True)
    unknown = mostly(st.just({}), st.just({"not_an_option": 1}), one_in=12)

    @st.composite
    def build(draw):
        out = {k: draw(specs[k]) for k in draw(keys)}
        out.update(draw(unknown))
        return out

    return build()


def actions(n: int):
    """Actions: mostly float64/float32 arrays in and out of the box (up to 1.7e308), and
    sometimes NaN/inf entries, lists, integer arrays, junk and a wrong length."""
    in_box = hnp.arrays(np.float64, (n,), elements=st.floats(-1.0, 1.0))
    huge = st.one_of(st.floats(-1.7e308, 1.7e308),
                     st.sampled_from([1e154, -1e154, 1.7e308, -1e200, 5e-324, 1e-170]))
    rare = st.one_of(
        hnp.arrays(np.float64, (n,), elements=st.one_of(
            st.floats(-1.0, 1.0), st.sampled_from([math.nan, math.inf, -math.inf]))),
        junk, st.lists(st.floats(-1, 1), min_size=n + 1, max_size=n + 1))
    return mostly(st.one_of(
        in_box,
        hnp.arrays(np.float32, (n,), elements=st.floats(-3.0, 3.0, width=32)),
        hnp.arrays(np.float64, (n,), elements=huge),
        st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n),
        hnp.arrays(np.int64, (n,), elements=st.integers(-5, 5))), rare, one_in=5)


def names_one_of(err: ValueError, names) -> bool:
    return any(name in str(err) for name in names)


def check_step_output(env, obs, reward, space=None) -> None:
    space = env.observation_space if space is None else space
    assert np.isfinite(obs).all(), obs
    assert space.contains(obs), obs
    assert np.isfinite(reward).all(), reward


def run_steps(env, step_actions, reference=None, equivalent=None) -> None:
    """Step with each action: a ValueError must name the action; otherwise the output must
    be finite and inside the space, and equal the ``reference`` env's output for the
    ``equivalent`` in-box action."""
    for action in step_actions:
        try:
            obs, reward, terminated, truncated, _ = env.step(action)
        except ValueError as err:
            assert "action" in str(err), err
            continue
        check_step_output(env, obs, reward)
        if reference is not None:
            obs_ref, reward_ref, *_ = reference.step(equivalent(action))
            np.testing.assert_array_equal(obs, obs_ref)
            assert reward == reward_ref
        if terminated or truncated:
            env.reset()
            if reference is not None:
                reference.reset()


def check_env_inputs(make, prefix, kwargs, reset, seed, step_actions, equivalent,
                     reset_reward=lambda info: 0.0) -> None:
    """The property for one single env: ``make(**kwargs)`` (an env and a reference) and its
    ``reset`` either refuse the input with a ValueError naming the field (the constructor's
    message starting with ``prefix``), or every output is finite and in the space and an
    out-of-box finite action acts as its ``equivalent`` in-box action, bit for bit."""
    try:
        env, reference = make(**kwargs), make(**kwargs)
    except ValueError as err:
        assert err.args[0].startswith(prefix), err
        assert names_one_of(err, kwargs), (kwargs, err)
        return
    try:
        obs, info = env.reset(seed=seed, options=reset)
    except ValueError as err:
        assert names_one_of(err, reset), (reset, err)
        return
    reference.reset(seed=seed, options=reset)
    check_step_output(env, obs, reset_reward(info))
    finite = [a for a in step_actions if in_box_equivalent(a)]
    run_steps(env, finite, reference, equivalent)
    run_steps(env, step_actions)


def check_vector_env_inputs(make, kwargs, seed, draw_batch) -> None:
    """The property for a vector env: ``make(max_episode_steps=4, **kwargs)`` refuses the
    options naming the field, or its outputs under six drawn action batches are finite and in
    the space unless ``step`` refuses the batch with a ValueError naming the actions."""
    try:
        env = make(max_episode_steps=4, **kwargs)
    except ValueError as err:
        assert names_one_of(err, kwargs), (kwargs, err)
        return
    obs, _ = env.reset(seed=seed)
    check_step_output(env, obs, 0.0)
    for _ in range(6):
        try:
            obs, rewards, *_ = env.step(draw_batch())
        except ValueError as err:
            assert "action" in str(err), err
            continue
        check_step_output(env, obs, rewards)


# ---- Slew-v0 ---------------------------------------------------------------------------

TILTED = AgileImager(actuator_jacobian=np.array([[1.0, 0, 0, 0.577], [0, 1.0, 0, 0.577],
                                                  [0, 0, 1.0, 0.577]]))
SLEW_OPTIONS = {
    "control_step_s": mostly(real(1e-3, 8.0), real(1e-3, 3600.0), one_in=3),
    "n_substeps": mostly(st.integers(1, 8), st.one_of(st.integers(-2, 20000), junk), 4),
    "attitude_tol_deg": real(1e-6, 179.0),
    "rate_tol_rad_s": real(1e-9, 10.0),
    "energy_weight_s_per_J": real(0.0, 1e6),
    "max_target_angle_deg": real(1e-9, 180.0),
    "target_axis": vector3(1e3),
    "target_angle_deg": real(-180.0, 180.0),
    "vehicle": st.sampled_from([None, AgileImager(), TILTED,
                                AgileImager(rotor_inertia_kg_m2=1e-320),
                                AgileImager(inertia_kg_m2=np.diag([1e-9, 1e-9, 1e-9])),
                                "AgileImager"]),
}
SLEW_RESET = {"axis": vector3(10.0), "angle_deg": real(-180.0, 180.0)}


def clip_box(action):
    return np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)


def in_box_equivalent(action) -> bool:
    arr = np.asarray(action)
    return arr.dtype.kind in "fiu" and arr.shape in ((3,), (4,)) and np.isfinite(arr).all()


@SETTINGS
@given(kwargs=options(SLEW_OPTIONS), reset=options(SLEW_RESET), seed=st.integers(0, 2**32),
       step_actions=st.lists(actions(4), min_size=1, max_size=6))
def test_slew_options_and_actions_give_finite_in_space_output_or_name_the_field(
        kwargs, reset, seed, step_actions):
    check_env_inputs(SlewEnv, "Slew-v0", kwargs, reset, seed, step_actions, clip_box)


@SETTINGS
@given(kwargs=options(SLEW_OPTIONS), n=st.integers(1, 3), seed=st.integers(0, 2**32),
       data=st.data())
def test_slew_vector_env_gives_finite_in_space_output_or_names_the_field(kwargs, n, seed,
                                                                          data):
    element = st.floats(width=64, allow_nan=True, allow_infinity=True)
    batches = st.one_of(hnp.arrays(np.float64, (n, 4), elements=element),
                        hnp.arrays(np.float32, (n, 4), elements=st.floats(-2, 2, width=32)),
                        junk)
    check_vector_env_inputs(lambda **kw: SlewVectorEnv(n, **kw), kwargs, seed,
                            lambda: data.draw(batches))


# ---- MultiTargetPointing-v0 ------------------------------------------------------------

POINTING_OPTIONS = {
    "n_substeps": mostly(st.integers(1, 8), st.one_of(st.integers(-1, 20000), junk), 4),
    "initial_attitude_error_deg": real(0.0, 180.0),
    "inertia_mismatch": st.one_of(st.none(), st.just("thesis"), real(0.0, 0.75)),
    "disturbance_torque_Nm": vector3(0.1),
    "disturbance_torque_random_Nm": real(0.0, 0.1),
    "gamma": real(1e-12, 1e12),
    "rho": real(0.0, 1e12),
    "gamma_on": st.sampled_from(["attitude", "rate", "both", None]),
    "hit_tolerance": real(1e-9, 1.41),
    "task": st.sampled_from(["default", "hard", None]),
    "vehicle": st.sampled_from([None, AgileImager(), TILTED, AgileImager(mass_kg=1e-300),
                                AgileImager(inertia_kg_m2=np.diag([1e-9, 1e-9, 1e-9]))]),
}
POINTING_RESET = {"task": st.sampled_from(["default", "easy", 3]),
                  "initial_attitude_error_deg": real(0.0, 180.0)}


@SETTINGS
@given(kwargs=options(POINTING_OPTIONS), reset=options(POINTING_RESET),
       seed=st.integers(0, 2**32), step_actions=st.lists(actions(4), min_size=1, max_size=6))
def test_pointing_options_and_actions_give_finite_in_space_output_or_name_the_field(
        kwargs, reset, seed, step_actions):
    check_env_inputs(MultiTargetPointingEnv, "MultiTargetPointing-v0", kwargs, reset, seed,
                     step_actions, clip_box)


@SETTINGS
@given(kwargs=options({k: v for k, v in POINTING_OPTIONS.items() if k != "vehicle"}),
       seed=st.integers(0, 2**32), data=st.data())
def test_pointing_vector_env_gives_finite_in_space_output_or_names_the_field(kwargs, seed,
                                                                             data):
    element = st.floats(width=64, allow_nan=True, allow_infinity=True)
    batches = st.one_of(hnp.arrays(np.float64, (2, 4), elements=element), junk)
    check_vector_env_inputs(lambda **kw: MultiTargetPointingVectorEnv(2, **kw), kwargs, seed,
                            lambda: data.draw(batches))


def largest_accepted(direction, **kwargs) -> float:
    """Bisect the largest constant disturbance magnitude along ``direction`` accepted."""
    low, high = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (low + high)
        try:
            MultiTargetPointingEnv(disturbance_torque_Nm=mid * np.asarray(direction), **kwargs)
            low = mid
        except ValueError:
            high = mid
    return low


@pytest.mark.parametrize("mismatch", [None, "thesis"])
def test_pointing_body_rate_stays_under_the_bound_that_validates_the_substep(mismatch):
    """At the edge of the sub-step rule (h ω_max = 1 rad with h = 1 s) a constant
    disturbance about a non-principal axis, under random wheel torques, keeps ||ω|| below
    the proven bound over the whole window and every output finite and in the space."""
    direction = np.array([1.0, 0.6, 0.3]) / np.linalg.norm([1.0, 0.6, 0.3])
    kwargs = {"n_substeps": 1, "inertia_mismatch": mismatch}
    env = MultiTargetPointingEnv(disturbance_torque_Nm=largest_accepted(direction, **kwargs)
                                 * direction, **kwargs)
    bound = env.params.body_rate_bound_rad_s
    assert bound == pytest.approx(1.0, rel=1e-6)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    truncated, steps, fastest = False, 0, 0.0
    while not truncated:
        obs, reward, _, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        check_step_output(env, obs, reward)
        fastest = max(fastest, float(np.linalg.norm(env.physical_state()[4:7])))
        steps += 1
    assert steps == 600 and 0.0 < fastest <= bound
    with pytest.raises(RuntimeError, match="t_f"):
        env.step(np.zeros(4))


def test_pointing_spin_up_about_a_principal_axis_reaches_the_analytic_rate():
    """With idle wheels a constant torque τ about the principal axis z spins the body up as
    ω_z = τ t / J_zz (no gyroscopic term): at the largest τ the rule accepts for one sub-step
    per second the body ends the window at ω_max - (wheel term), in the space throughout."""
    env = MultiTargetPointingEnv(n_substeps=1,
                                 disturbance_torque_Nm=(0.0, 0.0, largest_accepted((0, 0, 1),
                                                                                   n_substeps=1)))
    torque = env.params.disturbance_torque_Nm[2]
    env.reset(seed=0)
    for _ in range(600):
        obs, reward, _, truncated, _ = env.step(np.zeros(4))
        check_step_output(env, obs, reward)
    omega = env.physical_state()[4:7]
    assert truncated
    np.testing.assert_allclose(omega, [0.0, 0.0, torque * 600.0 / 6.0], rtol=1e-9, atol=1e-12)
    wheel_term = 0.256  # σ_max(J^-1 A_r) 2 ρ_max of Table 3.1
    assert omega[2] == pytest.approx(1.0 - wheel_term, rel=1e-9)  # 8e-11 measured


# ---- OrbitRaise-v0 ---------------------------------------------------------------------

ORBIT_OPTIONS = {
    "initial_altitude_km": mostly(real(201.0, 699.0), real(100.0, 1000.0), 4),
    "target_altitude_km": mostly(real(201.0, 699.0), real(100.0, 1000.0), 4),
    "initial_inclination_deg": real(0.0, 180.0),
    "target_inclination_deg": st.one_of(st.none(), real(25.0, 32.0)),
    "raan_deg": st.one_of(st.none(), real(-1e6, 1e6)),
    "arg_latitude_deg": st.one_of(st.none(), real(-1e6, 1e6)),
    "altitude_min_km": mostly(real(100.0, 200.0), real(100.0, 600.0), 4),
    "altitude_max_km": mostly(real(700.0, 1000.0), real(300.0, 1000.0), 4),
    "j2": mostly(st.booleans()),
    "drag": mostly(st.booleans()),
    "control_step_s": mostly(real(1.0, 600.0), real(1.0, 86400.0), one_in=3),
    "substeps": mostly(st.integers(1, 12), st.one_of(st.integers(-1, 20000), junk), 4),
    "semi_major_axis_tol_km": real(1e-3, 500.0),
    "eccentricity_tol": real(1e-9, 0.999),
    "inclination_tol_deg": real(1e-9, 180.0),
    "time_limit_factor": real(1e-6, 100.0),
    "shaping_gamma": real(1e-9, 1.0),
    "failure_penalty_h": st.one_of(st.none(), real(0.0, 1e6)),
    "vehicle": st.sampled_from([None, LowThrustSmallsat(), LowThrustSmallsat(thrust_max_N=1.0),
                                LowThrustSmallsat(thrust_max_N=1e4),
                                LowThrustSmallsat(specific_impulse_s=1e300),
                                LowThrustSmallsat(thrust_max_N=1e-300), "smallsat"]),
}
ORBIT_RESET = {k: ORBIT_OPTIONS[k] for k in (
    "initial_altitude_km", "target_altitude_km", "initial_inclination_deg",
    "target_inclination_deg", "raan_deg", "arg_latitude_deg")}


def scale_into_box(action):
    """The in-box action with the same thrust: a / max|a_i| when outside the box."""
    arr = np.asarray(action, dtype=np.float64)
    largest = np.abs(arr).max()
    return arr / largest if largest > 1.0 else arr


@SETTINGS
@given(kwargs=options(ORBIT_OPTIONS), reset=options(ORBIT_RESET), seed=st.integers(0, 2**32),
       step_actions=st.lists(actions(3), min_size=1, max_size=8))
def test_orbit_raise_options_and_actions_give_finite_in_space_output_or_name_the_field(
        kwargs, reset, seed, step_actions):
    # huge == norm-scaled, bit for bit; the reset "reward" checked is the potential
    check_env_inputs(OrbitRaiseEnv, "OrbitRaise-v0", kwargs, reset, seed, step_actions,
                     scale_into_box, reset_reward=lambda info: info["potential_h"])

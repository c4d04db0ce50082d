"""Contracts of the dynamics kernels that the mutation run found unchecked (results/mutation/
REPORT.md, group dynamics_other): every orbit-geometry function and Jacobian takes any
leading batch shape (the module docstring's (..., 3)), not only one axis of states; the
planar design model (6.8) takes one state or a grid and its own μ; the scalar moon kernel
has the thesis' default (no indirect term) of the array kernels; the batched low-thrust
bounds accept and refuse exactly what their scalar forms do; the column RK4 evaluates its
stages at their times and uses a given first derivative; the element angles wrap into
[0, 2π) at the rounding edge."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from sc_envs.constants import (
    MU_DEIMOS_M3_S2,
    MU_EARTH_M3_S2,
    MU_MARS_M3_S2,
    MU_PHOBOS_M3_S2,
    R_AREOSTATIONARY_M,
    R_DEIMOS_ORBIT_M,
    R_EARTH_M,
    R_PHOBOS_ORBIT_M,
    SOL_S,
)
from sc_envs.dynamics import orbit_geometry as og
from sc_envs.dynamics import planar as pl
from sc_envs.dynamics import planar_chain as chain
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_and_derivative
from sc_envs.dynamics.integrators import propagate, rk4, rk4_step
from sc_envs.dynamics.low_thrust import (
    edelbaum_delta_v,
    edelbaum_delta_v_batch,
    rocket_burn_time_s,
    rocket_burn_time_s_batch,
)
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv, elements_to_rv, rv_to_elements
from sc_envs.spacecraft import LowThrustSmallsat

MU = MU_EARTH_M3_S2


def _states(shape, seed=3):
    rng = np.random.default_rng(seed)
    n = int(np.prod(shape))
    e = rng.uniform(0.001, 0.3, n)
    a = (R_EARTH_M + rng.uniform(300e3, 2000e3, n)) / (1.0 - e)
    i = np.deg2rad(rng.uniform(1.0, 179.0, n))
    raan, argp, nu = (rng.uniform(0.0, 2.0 * np.pi, n) for _ in range(3))
    r, v = elements_to_rv(a, e, i, raan, argp, nu, MU)
    return r.reshape(*shape, 3), v.reshape(*shape, 3)


def _call(name, r, v):
    """og.<name> with r, v (or the semi-major axis, or a vector to rotate) and μ."""
    func = getattr(og, name)
    args = []
    for param in inspect.signature(func).parameters:
        if param == "a":
            args.append(og.semi_major_axis(r, v, MU))
        elif param in ("x_inertial", "x_rtn"):
            args.append(v - 0.5 * r / og.radius(r)[..., None] * og.radius(v)[..., None])
        else:
            args.append({"r": r, "v": v, "mu": MU}[param])
    return func(*args)


@pytest.mark.parametrize("name", og.__all__)
def test_every_orbit_geometry_function_takes_a_grid_of_states(name):
    r, v = _states((3, 4))
    batched = _call(name, r, v)
    assert batched.shape[:2] == (3, 4)
    for idx in np.ndindex(3, 4):
        np.testing.assert_allclose(batched[idx], _call(name, r[idx], v[idx]),
                                   rtol=1e-13, atol=1e-300)


def test_the_scalar_moon_kernel_defaults_to_the_thesis_force_like_the_array_kernels():
    """(6.32) without the indirect term is the thesis' model and the default of every form."""
    rng = np.random.default_rng(8)
    r = R_AREOSTATIONARY_M + rng.normal(0.0, 1e4, 5)
    theta = rng.uniform(0.0, 2.0 * np.pi, 5)
    phases, t = (0.4, 2.9), 3.3e5
    scalar = np.array(chain.moon_accel_scalar(r.tolist(), theta.tolist(), t, phases))
    columns = np.column_stack(chain.moon_accel_columns(r, theta, t, phases))
    array = pl.moon_perturbation_accel(r, theta, t, theta0_phobos_rad=phases[0],
                                    theta0_deimos_rad=phases[1])
    indirect = np.array(chain.moon_accel_scalar(r.tolist(), theta.tolist(), t, phases,
                                          include_indirect=True))
    np.testing.assert_allclose(scalar, columns, rtol=1e-12)
    np.testing.assert_allclose(scalar, array, rtol=1e-12)
    assert np.abs(indirect - scalar).max() > 1e-3 * np.abs(scalar).max()


@pytest.mark.parametrize("shape", [(), (2, 3)])
def test_the_reduced_planar_model_takes_one_state_or_a_grid_and_its_own_mu(shape):
    """(6.8) is the planar model (6.4) without θ: for any leading shape and a μ other than
    Mars', its rows are those of planar_rhs on [r, v, ω, 0]."""
    rng = np.random.default_rng(9)
    x3 = np.stack([7e6 + rng.normal(0.0, 1e4, shape), rng.normal(0.0, 5.0, shape),
                   1e-3 + rng.normal(0.0, 1e-5, shape)], axis=-1)
    thrust = rng.normal(0.0, 0.05, (*shape, 2))
    got = pl.reduced_planar_rhs(x3, thrust, mass_kg=90.0, mu=MU_EARTH_M3_S2)
    x4 = np.concatenate([x3, np.zeros((*shape, 1))], axis=-1)
    expected = pl.planar_rhs(x4, thrust, mass_kg=90.0, mu=MU_EARTH_M3_S2)[..., :3]
    assert got.shape == (*shape, 3)
    np.testing.assert_array_equal(got, expected)


def _scalar_or_error(func, *args):
    try:
        return func(*args)
    except ValueError:
        return "ValueError"


def _batch_or_error(func, *args):
    try:
        return func(*args).tolist()
    except ValueError:
        return "ValueError"


@pytest.mark.parametrize(("r0", "r1", "di"), [
    (7e6, 7e6, 0.0), (0.5, 7e6, 0.1), (7e6, 0.5, 0.1), (0.0, 7e6, 0.0), (7e6, 0.0, 0.0),
    (-1.0, 7e6, 0.0), (np.nan, 7e6, 0.0), (7e6, np.inf, 0.0), (7e6, 8e6, np.inf)])
def test_batched_edelbaum_accepts_and_refuses_what_the_scalar_form_does(r0, r1, di):
    """Element for element the scalar Edelbaum delta-v (2.14), including at the edges of
    its domain (a zero delta-v for equal orbits, tiny radii, the r = +inf limit)."""
    expected = _scalar_or_error(edelbaum_delta_v, r0, r1, di)
    got = _batch_or_error(edelbaum_delta_v_batch, np.array([r0]), np.array([r1]),
                          np.array([di]))
    assert got == (expected if expected == "ValueError" else [expected])
    if (r0, r1, di) == (7e6, 7e6, 0.0):
        assert got == [0.0]


@pytest.mark.parametrize(("dv", "mass"), [
    (0.0, 90.0), (0.5, 90.0), (np.inf, 90.0), (10.0, 0.5), (-0.1, 90.0), (10.0, 0.0),
    (10.0, np.inf), (np.nan, 90.0), (10.0, np.nan)])
def test_batched_burn_time_accepts_and_refuses_what_the_scalar_form_does(dv, mass):
    """Element for element the scalar burn time of the rocket equation with (2.35)."""
    vehicle = LowThrustSmallsat()
    expected = _scalar_or_error(rocket_burn_time_s, dv, mass, vehicle)
    got = _batch_or_error(rocket_burn_time_s_batch, np.array([dv]), np.array([mass]), vehicle)
    assert got == (expected if expected == "ValueError" else [expected])
    if dv == 0.0:
        assert got == [0.0]


def test_the_held_force_scalar_step_defaults_to_one_rk4_step_like_the_column_form():
    """rk4_held_scalar equals rk4_columns on planar_rhs_columns bit for bit, defaults included
    (one RK4 step over the whole step)."""
    state = np.array([R_AREOSTATIONARY_M + 300.0, 0.2, 7.09e-5, 0.3])
    a_r, a_t = 2e-4, -3e-4

    def rhs(x, t, out):
        return chain.planar_rhs_columns(x, a_r, a_t, out=out)

    columns = chain.rk4_columns(rhs, state[:, None].copy(), 0.0, 600.0)[:, 0]
    assert list(chain.rk4_held_scalar(tuple(state.tolist()), a_r, a_t, 600.0)) == columns.tolist()


def _time_dependent_rhs(calls=None):
    """x' = -x + cos t, a (4, N) rhs that writes into ``out`` as the protocol says; exact
    x(t) = C e^{-t} + (cos t + sin t)/2."""
    def rhs(x, t, out):
        if calls is not None:
            calls.append(t)
        np.multiply(x, -1.0, out=out)
        out += np.cos(t)
        return out
    return rhs


def _exact(x0, t0, t1):
    part = lambda t: 0.5 * (np.cos(t) + np.sin(t))  # noqa: E731
    return (x0 - part(t0)) * np.exp(-(t1 - t0)) + part(t1)


def test_column_rk4_follows_a_time_dependent_field_over_substeps():
    """Stage times t, t + h/2, t + h/2, t + h of every sub-step: against the exact solution
    of x' = -x + cos t from t_s = 1 (RK4 error ~h^5/120 a sub-step, 5e-7 over six of
    h = 0.1; a stage at the wrong time is off by ~1e-3)."""
    x0 = np.array([[0.3, -0.2], [1.0, 0.0], [0.5, 0.5], [-1.0, 2.0]])
    got = chain.rk4_columns(_time_dependent_rhs(), x0, 1.0, 0.6, 6)
    np.testing.assert_allclose(got, _exact(x0, 1.0, 1.6), rtol=0, atol=2e-6)
    assert np.array_equal(x0[0], [0.3, -0.2])  # not modified


def test_column_rk4_uses_a_given_first_derivative_once_and_defaults_to_one_step():
    x0 = np.array([[0.3], [1.0], [0.5], [-1.0]])
    calls = []
    k1 = _time_dependent_rhs()(x0, 1.0, np.empty_like(x0))
    with_k1 = chain.rk4_columns(_time_dependent_rhs(calls), x0, 1.0, 0.6, 3, k1=k1)
    assert len(calls) == 3 * 4 - 1  # k1 of the first sub-step is the one given
    def plain(*n):
        return chain.rk4_columns(_time_dependent_rhs(), x0, 1.0, 0.6, *n)

    np.testing.assert_array_equal(with_k1, plain(3))
    np.testing.assert_array_equal(plain(), plain(1))
    assert not np.array_equal(plain(), plain(2))


def test_orbital_angles_of_a_tiny_negative_value_wrap_to_zero_not_two_pi():
    """A node direction a hair below the x axis (atan2 = -1e-296): mod 2π of it rounds to
    exactly 2π, which must be reported as 0, inside [0, 2π)."""
    r = np.array([7e6, 0.0, 1e-290])
    v = np.array([0.0, 7.5e3, 1e3])
    raan = rv_to_elements(r, v, MU).raan
    assert 0.0 <= raan < 1e-12


def test_the_default_areostationary_state_is_the_equilibrium_at_zero_angle():
    omega = np.sqrt(MU_MARS_M3_S2 / R_AREOSTATIONARY_M**3)
    np.testing.assert_array_equal(pl.areostationary_state(), [R_AREOSTATIONARY_M, 0.0, omega, 0.0])


def test_a_circular_orbit_has_zero_argument_of_periapsis_and_nu_equal_to_u():
    """The convention of the module docstring for e = 0: ω = 0, ν = u (the eccentricity
    vector of a circular state is rounding noise, ~1e-16, and no direction)."""
    r, v = elements_to_rv(7.1e6, 0.0, 0.9, 0.4, 1.0, 0.5, MU)
    el = rv_to_elements(r, v, MU)
    assert el.e < 1e-11
    assert el.argp == 0.0
    assert el.nu == el.u
    np.testing.assert_allclose([el.raan, el.u], [0.4, 1.5], rtol=0, atol=1e-12)


@pytest.mark.parametrize("include_indirect", [False, True])
def test_the_simulation_model_is_the_planar_model_plus_the_moon_forces(include_indirect):
    """Sec. 6.6's model (6.7) + (6.32), with its own μ (which also sets the moons' phase
    rates) and the indirect term only when asked (the default is the thesis' model)."""
    rng = np.random.default_rng(12)
    x = np.column_stack([R_AREOSTATIONARY_M + rng.normal(0.0, 1e4, 6), rng.normal(0.0, 1.0, 6),
                         np.full(6, 7.09e-5), rng.uniform(0.0, 2.0 * np.pi, 6)])
    thrust = rng.normal(0.0, 0.05, (6, 2))
    mu, t = 1.05 * MU_MARS_M3_S2, 7.7e5
    kwargs = dict(theta0_phobos_rad=0.4, theta0_deimos_rad=2.9)
    moons = pl.moon_perturbation_accel(x[:, 0], x[:, 3], t, mu=mu,
                                    include_indirect=include_indirect, **kwargs)
    expected = pl.planar_rhs(x, thrust, mass_kg=100.0, mu=mu, accel_pert=moons)
    got = pl.planar_rhs_with_moons(t, x, thrust, mass_kg=100.0, mu=mu,
                                include_indirect=include_indirect, **kwargs)
    np.testing.assert_array_equal(got, expected)
    without = pl.planar_rhs(x, thrust, mass_kg=100.0, mu=mu)
    assert np.abs(got - without).max() > 1e-9  # the moons are in
    if not include_indirect:
        np.testing.assert_array_equal(
            pl.planar_rhs_with_moons(t, x, thrust, mass_kg=100.0, mu=mu, **kwargs), got)
    # and its Jacobians are those of the planar model with the moon force and its Jacobian
    moons_jac = pl.moon_perturbation_jacobian(x[:, 0], x[:, 3], t, mu=mu,
                                           include_indirect=include_indirect, **kwargs)
    expected_jac = pl.planar_jacobians(x, thrust, mass_kg=100.0, mu=mu, accel_pert=moons,
                                    accel_pert_jac=moons_jac)
    got_jac = pl.planar_jacobians_with_moons(t, x, thrust, mass_kg=100.0, mu=mu,
                                          include_indirect=include_indirect, **kwargs)
    default_jac = pl.planar_jacobians_with_moons(t, x, thrust, mass_kg=100.0, mu=mu, **kwargs)
    bare_a, _ = pl.planar_jacobians(x, thrust, mass_kg=100.0, mu=mu)
    for got_m, expected_m in zip(got_jac, expected_jac):
        np.testing.assert_array_equal(got_m, expected_m)
    assert np.abs(got_jac[0] - bare_a).max() > 0.0
    assert np.array_equal(default_jac[0], got_jac[0]) == (not include_indirect)


def test_the_rk4_stepper_defaults_to_one_step_of_the_whole_interval():
    def f(x, u):
        return -x * x + u

    x, u = np.array([0.9, -0.3]), np.array([0.2, 0.1])
    np.testing.assert_array_equal(rk4(f, 0.5)(x, u), rk4_step(f, x, u, 0.5))
    assert not np.array_equal(rk4(f, 0.5, 2)(x, u), rk4_step(f, x, u, 0.5))


def _moon_case(seed=21):
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.8, 1.1, 7) * R_AREOSTATIONARY_M
    theta = rng.uniform(0.0, 2.0 * np.pi, 7)
    return r, theta, rng.uniform(0.0, 4.0 * SOL_S, 7)


@pytest.mark.parametrize("include_indirect", [False, True])
def test_the_moon_force_is_phobos_plus_deimos_on_their_circular_orbits(include_indirect):
    """(6.32) with θ_p(t) = θ_p(0) + sqrt(μ/r_p^3) t, for a μ other than Mars' (the moons'
    mean motions follow it)."""
    r, theta, t = _moon_case()
    mu = 1.05 * MU_MARS_M3_S2
    expected = sum(pl.point_mass_perturbation_accel(
        r, theta, r_p, th0 + np.sqrt(mu / r_p**3) * t, mu_p, include_indirect=include_indirect)
        for r_p, th0, mu_p in ((R_PHOBOS_ORBIT_M, 0.4, MU_PHOBOS_M3_S2),
                               (R_DEIMOS_ORBIT_M, 2.9, MU_DEIMOS_M3_S2)))
    got = pl.moon_perturbation_accel(r, theta, t, theta0_phobos_rad=0.4, theta0_deimos_rad=2.9,
                                  mu=mu, include_indirect=include_indirect)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("include_indirect", [None, False, True])
def test_the_moon_force_jacobian_is_its_central_difference(include_indirect):
    """∂[a_r, a_θ]/∂[r, θ] against central differences (steps 10 m, 1e-6 rad), NaN-safe,
    with a μ other than Mars'; ``None`` is the default (False, the thesis' model)."""
    r, theta, t = _moon_case(22)
    kwargs = dict(theta0_phobos_rad=0.4, theta0_deimos_rad=2.9, mu=1.05 * MU_MARS_M3_S2)
    flag = {} if include_indirect is None else {"include_indirect": include_indirect}
    jac = pl.moon_perturbation_jacobian(r, theta, t, **kwargs, **flag)
    if include_indirect is None:
        np.testing.assert_array_equal(jac, pl.moon_perturbation_jacobian(
            r, theta, t, **kwargs, include_indirect=False))
    for column, (dr, dth) in enumerate(((10.0, 0.0), (0.0, 1e-6))):
        plus = pl.moon_perturbation_accel(r + dr, theta + dth, t, **kwargs, **flag)
        minus = pl.moon_perturbation_accel(r - dr, theta - dth, t, **kwargs, **flag)
        fd = (plus - minus) / (2.0 * (dr + dth))
        scale = np.abs(fd).max()
        np.testing.assert_allclose(jac[:, :, column], fd, rtol=0.0, atol=1e-5 * scale)


@pytest.mark.parametrize("batched", ["state", "thrust", "mass"])
def test_planar_jacobians_broadcast_state_thrust_and_mass(batched):
    """A and B over the broadcast of x, the thrust and the mass (as planar_rhs does): one of
    them batched (5,), the others single, equals the explicitly broadcast batch."""
    rng = np.random.default_rng(14)
    x = np.column_stack([7e6 + rng.normal(0.0, 1e4, 5), rng.normal(0.0, 5.0, 5),
                         1e-3 + rng.normal(0.0, 1e-5, 5), rng.uniform(0.0, 6.0, 5)])
    thrust, mass = rng.normal(0.0, 0.05, (5, 2)), rng.uniform(80.0, 100.0, 5)
    single = {"state": x[0], "thrust": thrust[0], "mass": mass[0]}
    args = {k: (full if k == batched else single[k])
            for k, full in (("state", x), ("thrust", thrust), ("mass", mass))}
    A, B = pl.planar_jacobians(args["state"], args["thrust"], mass_kg=args["mass"])
    full = {k: np.broadcast_to(v, (5, *np.shape(v)[int(k == batched):]))
            for k, v in args.items()}
    A_full, B_full = pl.planar_jacobians(full["state"], full["thrust"], mass_kg=full["mass"])
    assert A.shape == (5, 4, 4) and B.shape == (5, 4, 2)
    np.testing.assert_array_equal(A, A_full)
    np.testing.assert_array_equal(B, B_full)


def _fd_check(jacobian, f, z, steps):
    """Every column of ``jacobian`` (n_f, n_z) times its step against the central difference
    of f, each row against the largest change of that row: NaN fails, unlike a max()."""
    deltas = []
    for j, h in enumerate(steps):
        dz = np.zeros_like(z)
        dz[j] = h
        deltas.append(0.5 * (f(z + dz) - f(z - dz)))
    deltas = np.stack(deltas, axis=-1)
    predicted = jacobian * np.asarray(steps)
    bound = 1e-6 * np.abs(deltas).max(axis=-1, keepdims=True)
    assert np.all(np.abs(predicted - deltas) <= bound), (predicted, deltas)


@pytest.mark.parametrize("moons", [False, True])
def test_planar_jacobians_are_the_central_differences_of_the_model(moons):
    """A = ∂f/∂x and B = ∂f/∂τ of (6.7), with or without the moon force (6.32), at states
    near the areostationary orbit, for a μ other than Mars'."""
    rng = np.random.default_rng(15)
    mu = 1.05 * MU_MARS_M3_S2
    kwargs = dict(theta0_phobos_rad=0.4, theta0_deimos_rad=2.9, mu=mu, include_indirect=True)
    for _ in range(4):
        x = np.array([R_AREOSTATIONARY_M * rng.uniform(0.9, 1.1), rng.normal(0.0, 3.0),
                      7.09e-5 * rng.uniform(0.9, 1.1), rng.uniform(0.0, 2.0 * np.pi)])
        thrust, t = rng.normal(0.0, 0.05, 2), rng.uniform(0.0, 3.0 * SOL_S)

        def rhs(x_, u_, t=t):
            if moons:
                return pl.planar_rhs_with_moons(t, x_, u_, mass_kg=95.0, **kwargs)
            return pl.planar_rhs(x_, u_, mass_kg=95.0, mu=mu)

        A, B = (pl.planar_jacobians_with_moons(t, x, thrust, mass_kg=95.0, **kwargs) if moons
                else pl.planar_jacobians(x, thrust, mass_kg=95.0, mu=mu))
        _fd_check(A, lambda z, u=thrust: rhs(z, u), x, [10.0, 1e-3, 1e-9, 1e-6])
        _fd_check(B, lambda z, x0=x: rhs(x0, z), thrust, [1e-4, 1e-4])


def test_a_circular_orbit_from_its_argument_of_latitude():
    """circular_elements_to_rv puts the state at argument of latitude u from the node."""
    r, v = circular_elements_to_rv(7.1e6, 0.9, 0.4, 1.3, MU)
    el = rv_to_elements(r, v, MU)
    np.testing.assert_allclose([el.a, el.i, el.raan, el.u], [7.1e6, 0.9, 0.4, 1.3],
                               rtol=1e-12, atol=1e-12)
    assert el.e < 1e-11


@pytest.mark.parametrize(("r0", "r1", "di"), [(0.0, 7e6, 0.0), (7e6, 0.0, 0.0), (-1.0, 7e6, 0.0),
                                             (7e6, -1.0, 0.0), (7e6, 8e6, np.nan),
                                             (7e6, 8e6, np.inf)])
def test_edelbaum_refuses_a_radius_that_is_not_positive_or_a_plane_change_that_is_not_finite(
        r0, r1, di):
    with pytest.raises(ValueError, match="radii must be positive and delta_i finite"):
        edelbaum_delta_v(r0, r1, di)


def test_edelbaum_takes_any_positive_radii():
    """(2.14) for radii of 0.5 m and 7000 km (any positive radius is in the domain)."""
    v0, v1 = np.sqrt(MU / 0.5), np.sqrt(MU / 7e6)
    assert edelbaum_delta_v(0.5, 7e6, 0.0) == pytest.approx(v0 - v1, rel=1e-12)
    assert edelbaum_delta_v(7e6, 0.5, 0.0) == pytest.approx(v0 - v1, rel=1e-12)


def test_the_point_mass_force_and_its_jacobian_default_to_the_thesis_model():
    """The indirect term is off by default in the point-mass kernels too."""
    r, theta = np.array([2.0e7, 2.1e7]), np.array([0.3, 2.0])
    args = (r, theta, R_PHOBOS_ORBIT_M, 0.5, MU_PHOBOS_M3_S2)
    np.testing.assert_array_equal(pl.point_mass_perturbation_accel(*args),
                                  pl.point_mass_perturbation_accel(*args, include_indirect=False))
    jacobian = pl.point_mass_perturbation_jacobian
    np.testing.assert_array_equal(jacobian(*args), jacobian(*args, include_indirect=False))
    assert not np.array_equal(jacobian(*args), jacobian(*args, include_indirect=True))


def test_at_a_table_height_the_density_derivative_is_that_of_the_layer_above():
    """As the docstring says: at h_i the derivative is -ρ_i/H_i of layer [h_i, h_i+1), the
    limit from above (leo_rtn reads the scale heights from it)."""
    inner = HARRIS_PRIESTER_ALTITUDE_M[1:-1]
    drho = density_and_derivative(inner)[1]
    above = density_and_derivative(inner + 1e-3)[1]
    below = density_and_derivative(inner - 1e-3)[1]
    np.testing.assert_allclose(drho, above, rtol=1e-6)
    assert np.all(np.abs(drho - below) > 1e-3 * np.abs(drho))  # the layer below differs


def test_propagate_evaluates_the_input_at_the_solver_time():
    """x' = u(t) = cos t from 0: x(t) = sin t (DOP853 at the default tolerances)."""
    sol = propagate(lambda x, u: u, np.array([0.0]), (0.0, 2.0),
                    lambda t: np.array([np.cos(t)]), t_eval=np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(sol.y[0], np.sin([0.5, 1.0, 2.0]), rtol=0, atol=1e-9)

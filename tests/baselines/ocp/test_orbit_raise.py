"""Orbit raise (4.12)-(4.33) on the PTR engine and the App. C.2 constraint linearisations.

Fast: every ``constraints`` map equals its nonlinear function at the reference and
its coefficients match central finite differences; the thrust polytope contains the ball
and is tight along the reference direction. Slow (one module-scoped solve each): a
250 -> 300 km transfer (unperturbed, and with J2 + drag) checked by open-loop solve_ivp
propagation against the acceptance of the thesis case: the altitude band at every
propagated instant, |a - a_des| <= 2 km and e <= 2e-3; unperturbed t_f / t_lb in [1.00,
1.03] (t_lb of this transfer); perturbed t_f above the unperturbed one (not bracketed: drag
near 250 km and the half-period steps of the perturbed minimum-time search, ~45 min on an
8 h transfer, put it at 1.18 t_lb). The thesis
case itself (250 -> 550 km) is left to ``benchmarks/bench_orbits.py`` and the committed
``results/orbits`` outputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.ocp.orbit import constraints as oc
from baselines.ocp.orbit.orbit_raise import solve_orbit_raise
from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo

MU = MU_EARTH_M3_S2
RNG = np.random.default_rng(7)


def _states(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Random near-circular LEO states (n, 3), (n, 3) [m, m/s], inclined and eccentric."""
    r = RNG.normal(size=(n, 3))
    r *= (R_EARTH_M + RNG.uniform(300e3, 900e3, (n, 1))) / np.linalg.norm(r, axis=1,
                                                                         keepdims=True)
    t = np.cross(RNG.normal(size=(n, 3)), r)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    speed = np.sqrt(MU / np.linalg.norm(r, axis=1, keepdims=True))
    v = speed * (t * RNG.uniform(0.99, 1.01, (n, 1)) + RNG.uniform(-0.01, 0.01, (n, 1))
                 * r / np.linalg.norm(r, axis=1, keepdims=True))
    return r, v


def _fd_gradient(fun, z: np.ndarray, steps: np.ndarray) -> np.ndarray:
    grad = np.zeros_like(z)
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = steps[i]
        grad[i] = (fun(z + dz) - fun(z - dz)) / (2.0 * steps[i])
    return grad


_RV_STEPS = np.array([1.0] * 3 + [1e-3] * 3)  # [m], [m/s]

# (name, map(r, v), nonlinear g(z) for z = [r; v])
_SCALAR_MAPS = [
    ("radius (C.88)/(C.94)",
     lambda r, v: oc.AffineMap(np.concatenate([oc.radius_map(r).coef, np.zeros(3)]), 0.0),
     lambda z: np.linalg.norm(z[:3])),
    ("semi-major axis (C.97)", lambda r, v: oc.semi_major_axis_map(r, v, MU),
     lambda z: geo.semi_major_axis(z[:3], z[3:], MU)),
    ("eccentricity (C.100)", lambda r, v: oc.eccentricity_map(r, v, MU),
     lambda z: geo.eccentricity(z[:3], z[3:], MU)),
    ("radial speed (C.103)", lambda r, v: oc.radial_speed_map(r, v),
     lambda z: geo.radial_speed(z[:3], z[3:])),
    ("v_T - v_C (C.109)", lambda r, v: oc.circularity_tangential_speed(r, v, MU),
     lambda z: geo.tangential_speed(z[:3], z[3:]) - geo.circular_speed(z[:3], MU)),
    ("orbit normal (C.112)", lambda r, v: oc.orbit_normal_alignment(r, v, [0.1, -0.2, 1.0]),
     lambda z: np.dot(np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0]),
                      geo.normal_unit(z[:3], z[3:]))),
    ("normal speed in a fixed plane (C.106)",
     lambda r, v: oc.normal_speed_in_plane([0.0, 0.3, 1.0]),
     lambda z: np.dot(z[3:], np.array([0.0, 0.3, 1.0]) / np.linalg.norm([0.0, 0.3, 1.0]))),
]


@pytest.mark.parametrize("name,make_map,fun", _SCALAR_MAPS, ids=[m[0] for m in _SCALAR_MAPS])
def test_linearisation_matches_function_and_finite_differences(name, make_map, fun):
    r, v = _states(4)
    for k in range(4):
        z = np.concatenate([r[k], v[k]])
        amap = make_map(r[k], v[k])
        value = float(fun(z))
        assert amap(z) == pytest.approx(value, rel=1e-12, abs=1e-9 * max(1.0, abs(value)))
        grad = _fd_gradient(fun, z, _RV_STEPS)
        scale = np.abs(grad) * _RV_STEPS  # compare sensitivities per step, unit-free
        err = np.abs(np.asarray(amap.coef) - grad) * _RV_STEPS
        assert np.max(err) <= 1e-6 * max(np.max(scale), 1e-300), name


def test_eccentricity_vector_map_matches_function_and_finite_differences():
    r, v = _states(3)
    for k in range(3):
        z = np.concatenate([r[k], v[k]])
        amap = oc.eccentricity_vector_map(r[k], v[k], MU)
        np.testing.assert_allclose(amap.coef @ z + amap.offset,
                                   geo.eccentricity_vector(r[k], v[k], MU), atol=1e-12)
        for j in range(3):
            grad = _fd_gradient(lambda zz, j=j: geo.eccentricity_vector(zz[:3], zz[3:], MU)[j],
                                z, _RV_STEPS)
            np.testing.assert_allclose(amap.coef[j] * _RV_STEPS, grad * _RV_STEPS,
                                       atol=1e-9 * np.max(np.abs(grad * _RV_STEPS)))


def test_angular_spacing_matches_function_and_finite_differences():
    r, _ = _states(2)
    z = np.concatenate([r[0], r[1]])
    amap = oc.angular_spacing(r[0], r[1])

    def cosine(zz):
        return np.dot(zz[:3], zz[3:]) / (np.linalg.norm(zz[:3]) * np.linalg.norm(zz[3:]))

    assert amap(z) == pytest.approx(cosine(z), abs=1e-14)
    grad = _fd_gradient(cosine, z, np.full(6, 1.0))
    np.testing.assert_allclose(amap.coef, grad, rtol=1e-6, atol=1e-15)


def test_radius_and_thrust_lower_bounds_are_conservative():
    """r̂(r̄) · r <= ||r|| (C.88) and T̂(T̄) · T <= ||T|| (C.91), equal at the reference."""
    r_ref, _ = _states(50)
    r = r_ref + RNG.normal(scale=50e3, size=r_ref.shape)
    assert np.all(oc.radius_lower_bound(r_ref)(r) <= np.linalg.norm(r, axis=1) + 1e-6)
    np.testing.assert_allclose(oc.radius_lower_bound(r_ref)(r_ref),
                               np.linalg.norm(r_ref, axis=1), rtol=1e-14)
    thrust_ref = RNG.normal(size=(50, 3))
    thrust = RNG.normal(size=(50, 3))
    amap = oc.thrust_lower_bound(thrust_ref)
    assert np.all(amap(thrust) <= np.linalg.norm(thrust, axis=1) + 1e-12)
    np.testing.assert_allclose(amap(thrust_ref), np.linalg.norm(thrust_ref, axis=1))


def test_thrust_polytope_contains_ball_and_is_tight_along_reference():
    direction = RNG.normal(size=(20, 3))
    facets = oc.thrust_direction_facets(direction)
    np.testing.assert_allclose(np.linalg.norm(facets, axis=-1), 1.0, atol=1e-12)
    # Every unit vector satisfies n_j . u <= 1 (outer approximation of the unit ball).
    units = RNG.normal(size=(2000, 3))
    units /= np.linalg.norm(units, axis=1, keepdims=True)
    assert np.max(np.einsum("kfi,ni->kfn", facets, units)) <= 1.0 + 1e-12
    # Along d the polytope reaches exactly 1; its largest overshoot within 5 deg of d is the
    # documented 0.18 % (DEFAULT_FACET_RINGS), sampled here on a cone of half-angle 4 deg.
    d = direction / np.linalg.norm(direction, axis=1, keepdims=True)
    reach = 1.0 / np.max(np.einsum("kfi,ki->kf", facets, d), axis=1)
    np.testing.assert_allclose(reach, 1.0, atol=1e-12)
    p, q = oc.normal_plane_basis(d[0])
    tilt = math.radians(4.0)
    ring = np.array([math.cos(tilt) * d[0] + math.sin(tilt) * (math.cos(a) * p + math.sin(a) * q)
                     for a in np.linspace(0.0, 2.0 * math.pi, 360)])
    reach = 1.0 / np.max(ring @ facets[0].T, axis=1)
    assert 1.0 <= np.max(reach) <= 1.0018


def test_scaled_map_is_the_same_function_of_scaled_variables():
    r, v = _states(1)
    z = np.concatenate([r[0], v[0]])
    amap = oc.semi_major_axis_map(r[0], v[0], MU)
    s, c = np.array([7e6] * 3 + [1e3] * 3), np.array([1.0] * 6)
    scaled = oc.scaled(amap, s, c, unit=7e6)
    assert scaled((z - c) / s) == pytest.approx(amap(z) / 7e6, rel=1e-12)


# --- Solves ------------------------------------------------------------------------------
def _acceptance(result, h1_km: float) -> None:
    check = result.check
    assert result.converged, result.scp.message
    assert check.altitude_min_m >= 200e3 and check.altitude_max_m <= 700e3
    # measured 137 m (unperturbed) and 50 m (perturbed) off the target radius
    assert abs(check.a_final_m - (R_EARTH_M + h1_km * 1e3)) <= 500.0
    assert check.e_final <= 2e-3
    assert check.thrust_excess <= 1e-3  # planned ||T|| within 0.1 % of T_max before clipping


@pytest.fixture(scope="module")
def short_unperturbed():
    return solve_orbit_raise(250.0, 300.0, 28.5)


@pytest.fixture(scope="module")
def short_perturbed():
    return solve_orbit_raise(250.0, 300.0, 28.5, perturbed=True)


@pytest.mark.slow
def test_short_unperturbed_transfer_meets_acceptance(short_unperturbed):
    _acceptance(short_unperturbed, 300.0)
    assert 1.00 <= short_unperturbed.final_time_s / short_unperturbed.lower_bound_s <= 1.03
    # measured 29 536.05 s (1.6 % above the bound), a converged SCP plan: pinned at 1e-3
    assert short_unperturbed.final_time_s == pytest.approx(29_536.05, rel=1e-3)
    # Lower bound of this transfer: coplanar Edelbaum dv from 250 to 300 km circular (a
    # closed form: 29 070.893 s computed).
    assert short_unperturbed.lower_bound_s == pytest.approx(29_070.893, rel=1e-6)
    # Circular at the end: terminal radial speed and circularity from the propagation
    # (measured 0.050 m/s and e = 1.45e-5).
    xf = short_unperturbed.check.x_nodes[-1]
    assert abs(geo.radial_speed(xf[:3], xf[3:6])) <= 0.2
    assert short_unperturbed.check.e_final <= 6e-5
    assert short_unperturbed.propellant_kg == pytest.approx(
        0.1 * short_unperturbed.final_time_s / (9.80665 * 3000.0), rel=1e-2)


@pytest.mark.slow
def test_short_perturbed_transfer_meets_acceptance_and_takes_longer(short_unperturbed,
                                                                     short_perturbed):
    _acceptance(short_perturbed, 300.0)
    assert short_perturbed.final_time_s > short_unperturbed.final_time_s


def test_env_reference_problem_with_a_plane_change_is_refused():
    import gymnasium as gym

    import sc_envs  # noqa: F401  (registers the ids)
    from baselines.ocp.orbit.orbit_raise import solve_orbit_raise_from_problem

    env = gym.make("sc_envs/OrbitRaise-v0", target_inclination_deg=30.0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="plane changes"):
        solve_orbit_raise_from_problem(env.unwrapped.reference_problem())


@pytest.mark.parametrize("kwargs,match", [
    ({"h1_km": 750.0}, "h1_km"), ({"h0_km": 550.0}, "h0_km"), ({"inc_deg": 200.0}, "inc_deg"),
    ({"nodes": 2}, "nodes")])
def test_invalid_arguments_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        solve_orbit_raise(**{"h0_km": 250.0, "h1_km": 550.0, **kwargs})


@pytest.mark.parametrize("problem,argv,match", [
    ("orbit-raise", ["--h1-km", "900"], "h1_km"),
    ("orbit-raise", ["--nodes", "2"], "--nodes"),
    ("leo-phasing", ["--n", "1"], "--n"),
    ("leo-phasing", ["--altitude-km", "1000"], "--altitude-km")])
def test_cli_user_errors_are_one_line_value_errors(problem, argv, match):
    import argparse

    from baselines.cli import orbits as orbits_cli

    parser = argparse.ArgumentParser()
    if problem == "orbit-raise":
        orbits_cli.add_solve_orbit_raise_arguments(parser)
        run = orbits_cli.run_solve_orbit_raise
    else:
        orbits_cli.add_solve_leo_phasing_arguments(parser)
        run = orbits_cli.run_solve_leo_phasing
    with pytest.raises(ValueError, match=match) as info:
        run(parser.parse_args(argv))
    assert "\n" not in str(info.value)

"""Orbit geometry (thesis (2.4)-(2.31)) and its App. C.1 Jacobians.

Jacobian error measure: the central finite difference J_fd is taken with a step per state
variable proportional to its scale (2e-6 ||r|| for positions, 2e-6 ||v|| for velocities).
Both Jacobians are multiplied on the right by S = diag(||r|| I3, ||v|| I3), i.e. taken with
respect to the scale-free variables r/||r||, v/||v||, and each output row is compared as
||(J - J_fd) S||_row / ||J_fd S||_row.
"""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import orbit_geometry as og
from sc_envs.dynamics.integrators import propagate
from sc_envs.dynamics.orbit_elements import (
    circular_elements_to_rv,
    elements_to_rv,
    rv_to_elements,
)
from sc_envs.dynamics.orbital import gravity_accel

MU = MU_EARTH_M3_S2
N_STATES = 120
FD_REL_STEP = 2e-6
JAC_RTOL = 1e-6


def random_leo_elements(rng: np.random.Generator, n: int):
    """Elements with e in [0.001, 0.3], i in [1, 179] deg, perigee 300-2000 km altitude."""
    e = rng.uniform(0.001, 0.3, n)
    perigee = R_EARTH_M + rng.uniform(300e3, 2000e3, n)
    a = perigee / (1.0 - e)
    i = np.deg2rad(rng.uniform(1.0, 179.0, n))
    raan, argp, nu = (rng.uniform(0.0, 2.0 * np.pi, n) for _ in range(3))
    return a, e, i, raan, argp, nu


@pytest.fixture(scope="module")
def leo_states():
    rng = np.random.default_rng(20210501)
    return elements_to_rv(*random_leo_elements(rng, N_STATES), MU)


def angle_diff(a, b):
    """Smallest signed difference of two angles [rad]."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


def central_difference(func, r, v):
    """J_fd of func(r, v) w.r.t. [r; v], shape (N, m, 6), and the scale vector (N, 6)."""
    x = np.concatenate([r, v], axis=-1)
    scale = np.repeat(np.stack([og.radius(r), og.radius(v)], axis=-1), 3, axis=-1)
    columns = []
    for j in range(6):
        step = FD_REL_STEP * scale[:, j]
        dx = np.zeros_like(x)
        dx[:, j] = step
        xp, xm = x + dx, x - dx
        diff = np.asarray(func(xp[:, :3], xp[:, 3:])) - np.asarray(func(xm[:, :3], xm[:, 3:]))
        columns.append(diff / (2.0 * step.reshape((-1,) + (1,) * (diff.ndim - 1))))
    jac = np.stack(columns, axis=-1)
    return (jac[:, None, :] if jac.ndim == 2 else jac), scale


def jacobian_rel_error(jac, jac_fd, scale):
    """Per-row relative error of scale-free Jacobians, shape (N, m)."""
    jac = jac[:, None, :] if jac.ndim == 2 else jac
    diff = np.linalg.norm((jac - jac_fd) * scale[:, None, :], axis=-1)
    return diff / np.linalg.norm(jac_fd * scale[:, None, :], axis=-1)


def with_mu(name: str):
    """(value, Jacobian) of ``og.<name>(r, v, mu)`` and ``og.<name>_jacobian(r, v, mu)`` as
    functions of (r, v) at the Earth's mu."""
    value, jacobian = getattr(og, name), getattr(og, f"{name}_jacobian")
    return (lambda r, v: value(r, v, MU)), (lambda r, v: jacobian(r, v, MU))


JACOBIAN_CASES = {
    "radius": (lambda r, v: og.radius(r), og.radius_jacobian),
    "angular_momentum": (og.angular_momentum, og.angular_momentum_jacobian),
    "radial_unit": (lambda r, v: og.radial_unit(r), og.radial_unit_jacobian),
    "tangential_unit": (og.tangential_unit, og.tangential_unit_jacobian),
    "normal_unit": (og.normal_unit, og.normal_unit_jacobian),
    "radial_speed": (og.radial_speed, og.radial_speed_jacobian),
    "tangential_speed": (og.tangential_speed, og.tangential_speed_jacobian),
    "circular_speed": (
        lambda r, v: og.circular_speed(r, MU),
        lambda r, v: og.circular_speed_jacobian(r, v, MU),
    ),
    **{name: with_mu(name) for name in ("specific_energy", "semi_major_axis",
                                        "eccentricity_vector", "eccentricity",
                                        "semi_latus_rectum")},
    "inclination": (og.inclination, og.inclination_jacobian),
}


@pytest.mark.parametrize("name", sorted(JACOBIAN_CASES))
def test_jacobian_matches_central_difference(name, leo_states):
    func, jac_func = JACOBIAN_CASES[name]
    r, v = leo_states
    jac_fd, scale = central_difference(func, r, v)
    err = jacobian_rel_error(jac_func(r, v), jac_fd, scale)
    assert err.max() <= JAC_RTOL, f"{name}: max rel error {err.max():.2e}"


def test_normal_speed_and_its_jacobian_vanish(leo_states):
    """v . h^(r, v) = 0 identically, so (C.64)-(C.65) must sum to zero."""
    r, v = leo_states
    speed = og.radius(v)
    assert np.abs(og.normal_speed(r, v)).max() <= 1e-12 * speed.max()
    jac = og.normal_speed_jacobian(r, v)
    tangential = og.tangential_speed_jacobian(r, v)
    scale = np.repeat(np.stack([og.radius(r), speed], axis=-1), 3, axis=-1)
    ratio = np.linalg.norm(jac * scale, axis=-1) / np.linalg.norm(tangential * scale, axis=-1)
    assert ratio.max() <= 1e-12


def test_rtn_matrix_is_a_proper_rotation(leo_states):
    r, v = leo_states
    frame = og.rtn_matrix(r, v)
    gram = np.swapaxes(frame, -1, -2) @ frame
    assert np.abs(gram - np.eye(3)).max() <= 1e-14
    assert np.abs(np.linalg.det(frame) - 1.0).max() <= 1e-14


def test_velocity_in_rtn_is_radial_tangential_only(leo_states):
    r, v = leo_states
    v_rtn = og.to_rtn(v, r, v)
    expected = np.stack([og.radial_speed(r, v), og.tangential_speed(r, v),
                         np.zeros(len(r))], axis=-1)
    speed = og.radius(v)[:, None]
    assert np.abs(v_rtn - expected).max() <= 1e-12 * speed.max()
    assert np.abs(v_rtn[:, 2]).max() <= 1e-12 * speed.max()
    # v_T = ||h|| / ||r|| and position in RTN is [||r||, 0, 0]
    h_norm = og.radius(og.angular_momentum(r, v))
    np.testing.assert_allclose(og.tangential_speed(r, v), h_norm / og.radius(r), rtol=1e-13)
    r_rtn = og.to_rtn(r, r, v)
    np.testing.assert_allclose(r_rtn[:, 0], og.radius(r), rtol=1e-14)
    assert np.abs(r_rtn[:, 1:]).max() <= 1e-14 * og.radius(r).max()
    np.testing.assert_allclose(og.from_rtn(v_rtn, r, v), v, rtol=0, atol=1e-11 * speed.max())


def test_scalar_identities(leo_states):
    r, v = leo_states
    a = og.semi_major_axis(r, v, MU)
    e = og.eccentricity(r, v, MU)
    p = og.semi_latus_rectum(r, v, MU)
    np.testing.assert_allclose(og.specific_energy(r, v, MU), -MU / (2.0 * a), rtol=1e-12)
    np.testing.assert_allclose(p, a * (1.0 - e**2), rtol=1e-12)  # (2.22)
    np.testing.assert_allclose(e, np.sqrt(1.0 - p / a), rtol=1e-6)  # cancellation-limited
    # the node vector is orthogonal to h and lies in the equatorial plane (2.24)
    node = og.node_vector(r, v)
    h = og.angular_momentum(r, v)
    assert np.abs(np.sum(node * h, axis=-1)).max() <= 1e-12 * np.max(og.radius(h) ** 2)
    assert np.all(node[:, 2] == 0.0)


def test_circular_orbit_speeds_and_rate():
    rng = np.random.default_rng(7)
    a = R_EARTH_M + rng.uniform(300e3, 2000e3, 20)
    r, v = circular_elements_to_rv(a, rng.uniform(0, np.pi, 20), rng.uniform(0, 6, 20),
                                   rng.uniform(0, 6, 20), MU)
    np.testing.assert_allclose(og.circular_speed(r, MU), og.radius(v), rtol=1e-13)
    np.testing.assert_allclose(og.tangential_speed(r, v), og.circular_speed(r, MU), rtol=1e-13)
    np.testing.assert_allclose(og.circular_angular_rate(r, MU) * og.orbital_period(a, MU),
                               2.0 * np.pi, rtol=1e-13)
    assert og.eccentricity(r, v, MU).max() <= 1e-14


def _thesis_arccos_angles(r, v):
    """Omega, omega, nu, u by the thesis' arccos-and-sign-test forms (2.26)-(2.30)."""
    e_vec = og.eccentricity_vector(r, v, MU)
    node = og.node_vector(r, v)
    n_hat = node / og.radius(node)[:, None]
    e_hat = e_vec / og.radius(e_vec)[:, None]
    r_hat = og.radial_unit(r)

    def branch(cos_angle, positive):
        angle = np.arccos(np.clip(cos_angle, -1.0, 1.0))
        return np.where(positive, angle, 2.0 * np.pi - angle)

    raan = branch(n_hat[:, 0], node[:, 1] >= 0)
    argp = branch(np.sum(n_hat * e_hat, -1), e_vec[:, 2] >= 0)
    nu = branch(np.sum(e_hat * r_hat, -1), np.sum(r * v, -1) >= 0)
    arg_lat = branch(np.sum(n_hat * r_hat, -1), r[:, 2] >= 0)
    return raan, argp, nu, arg_lat


def test_atan2_angles_equal_thesis_arccos_forms(leo_states):
    r, v = leo_states
    elements = rv_to_elements(r, v, MU)
    for ours, thesis in zip(
        (elements.raan, elements.argp, elements.nu, elements.u), _thesis_arccos_angles(r, v)
    ):
        assert np.abs(angle_diff(ours, thesis)).max() <= 1e-7


def test_elements_to_rv_to_elements_round_trip():
    rng = np.random.default_rng(11)
    a, e, i, raan, argp, nu = random_leo_elements(rng, N_STATES)
    elements = rv_to_elements(*elements_to_rv(a, e, i, raan, argp, nu, MU), MU)
    np.testing.assert_allclose(elements.a, a, rtol=1e-12)
    np.testing.assert_allclose(elements.e, e, rtol=1e-9)
    np.testing.assert_allclose(elements.i, i, rtol=0, atol=1e-12)
    for ours, ref in ((elements.raan, raan), (elements.argp, argp), (elements.nu, nu),
                      (elements.u, argp + nu), (elements.l, raan + argp + nu)):
        assert np.abs(angle_diff(ours, ref)).max() <= 1e-10
    for angle in elements[3:]:
        assert np.all((angle >= 0.0) & (angle < 2.0 * np.pi))


def test_rv_to_elements_to_rv_round_trip(leo_states):
    r, v = leo_states
    el = rv_to_elements(r, v, MU)
    r2, v2 = elements_to_rv(el.a, el.e, el.i, el.raan, el.argp, el.nu, MU)
    assert np.max(og.radius(r2 - r) / og.radius(r)) <= 1e-12
    assert np.max(og.radius(v2 - v) / og.radius(v)) <= 1e-12


# (name, e, i [rad], raan, argp, nu) for the special cases of (2.26)-(2.31)
SPECIAL_CASES = [
    ("near_circular", 1e-8, 0.9, 1.0, 2.0, 3.0),
    ("circular", 0.0, 0.9, 1.0, 0.0, 3.0),
    ("equatorial_prograde", 0.1, 0.0, 0.0, 2.0, 4.0),
    ("equatorial_retrograde", 0.1, np.pi, 0.0, 2.0, 4.0),
    ("circular_equatorial", 0.0, 0.0, 0.0, 0.0, 5.0),
    ("circular_equatorial_retrograde", 0.0, np.pi, 0.0, 0.0, 5.0),
    ("near_equatorial", 0.05, 1e-9, 1.0, 2.0, 3.0),
    ("retrograde_inclined", 0.2, np.deg2rad(150.0), 4.0, 5.0, 0.5),
    ("hyperbolic", 1.5, 0.7, 1.0, 2.0, 0.5),
]


@pytest.mark.parametrize("case", SPECIAL_CASES, ids=[c[0] for c in SPECIAL_CASES])
def test_special_case_round_trips(case):
    name, e, i, raan, argp, nu = case
    a = 7.0e6 if e < 1 else -7.0e6
    r, v = elements_to_rv(a, e, i, raan, argp, nu, MU)
    el = rv_to_elements(r, v, MU)
    r2, v2 = elements_to_rv(el.a, el.e, el.i, el.raan, el.argp, el.nu, MU)
    assert og.radius(r2 - r) / og.radius(r) <= 1e-12
    assert og.radius(v2 - v) / og.radius(v) <= 1e-12
    # angles that stay well defined in each case
    assert abs(angle_diff(el.u, argp + nu)) <= 1e-9
    assert abs(el.i - i) <= 1e-12
    if e == 0.0:
        assert el.argp == 0.0 and el.nu == el.u  # circular convention
    if np.sin(i) < 1e-11:
        assert el.raan == 0.0  # equatorial convention
        assert abs(angle_diff(el.l, argp + nu)) <= 1e-12
        sense = 1.0 if np.cos(i) > 0 else -1.0  # l is measured about h^ = sense * z^
        assert abs(angle_diff(el.l, np.arctan2(sense * r[1], r[0]))) <= 1e-12
    if name.startswith("equatorial"):
        e_vec = og.eccentricity_vector(r, v, MU)
        lon_peri = np.arctan2(e_vec[1], e_vec[0])  # (2.28)
        expected = lon_peri if np.cos(i) > 0 else 2.0 * np.pi - lon_peri
        assert abs(angle_diff(el.argp, expected)) <= 1e-12


def test_retrograde_equatorial_folds_raan_into_argp():
    """At i = pi, R3(O) R1(pi) R3(w) = R3(0) R1(pi) R3(w - O): only w - O is observable."""
    r, v = elements_to_rv(7.2e6, 0.1, np.pi, 1.3, 2.0, 0.4, MU)
    el = rv_to_elements(r, v, MU)
    assert el.raan == 0.0
    assert abs(angle_diff(el.argp, 2.0 - 1.3)) <= 1e-12


def _two_body_rhs(x, u):
    return np.concatenate([x[3:], gravity_accel(x[:3], MU)])  # (2.1)-(2.3)


@pytest.mark.parametrize("e", [0.001, 0.1, 0.3])
def test_period_matches_propagation(e):
    a = (R_EARTH_M + 500e3) / (1.0 - e)
    r0, v0 = elements_to_rv(a, e, 0.9, 0.3, 1.2, 2.5, MU)
    x0 = np.concatenate([r0, v0])
    period = og.orbital_period(og.semi_major_axis(r0, v0, MU), MU)
    sol = propagate(_two_body_rhs, x0, (0.0, float(period)))  # DOP853, rtol 1e-10
    xf = sol.y[:, -1]
    assert np.linalg.norm(xf[:3] - r0) / np.linalg.norm(r0) <= 1e-8
    assert np.linalg.norm(xf[3:] - v0) / np.linalg.norm(v0) <= 1e-8


def test_batched_equals_looped():
    rng = np.random.default_rng(3)
    r, v = elements_to_rv(*random_leo_elements(rng, 12), MU)
    r, v = r.reshape(3, 4, 3), v.reshape(3, 4, 3)
    funcs = [
        og.rtn_matrix,
        og.tangential_unit_jacobian,
        og.normal_unit_jacobian,
        og.tangential_speed_jacobian,
        lambda r, v: og.eccentricity_jacobian(r, v, MU),
        lambda r, v: og.semi_major_axis_jacobian(r, v, MU),
        lambda r, v: np.stack(rv_to_elements(r, v, MU), axis=-1),
    ]
    for func in funcs:
        batched = func(r, v)
        for idx in np.ndindex(3, 4):
            np.testing.assert_allclose(batched[idx], func(r[idx], v[idx]), rtol=0, atol=0)
    # broadcasting one velocity against many positions
    np.testing.assert_array_equal(og.rtn_matrix(r, v[0, 0]),
                                  og.rtn_matrix(r, np.broadcast_to(v[0, 0], r.shape)))

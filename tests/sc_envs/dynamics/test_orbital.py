"""ECI orbital accelerations and the LEO right-hand side: Jacobians, invariants, thesis physics.

Jacobian error measure: for every sample and every block (a Jacobian of one acceleration
with respect to one of r, v, m, T), the relative Frobenius error
||J_analytic - J_fd||_F / ||J_analytic||_F, maximised over the samples. J_fd is a central
difference with a step scaled to each variable: 1 m in r, 1e-3 m/s in v (1 m/s for the
assembled A, see there), 1e-2 kg in m and 1e-4 ||T|| in T.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sc_envs.constants import G0_M_S2, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_kg_m3
from sc_envs.dynamics.integrators import propagate, rk4
from sc_envs.dynamics.orbital import (
    drag_accel,
    drag_accel_jacobians,
    gravity_accel,
    gravity_accel_jacobian,
    j2_accel,
    j2_accel_jacobian,
    leo_jacobians,
    leo_rhs,
    mass_flow_jacobian,
    mass_flow_kg_s,
    thrust_accel,
    thrust_accel_jacobians,
)
from sc_envs.spacecraft import LowThrustSmallsat

VEHICLE = LowThrustSmallsat()
CD, AREA, ISP = VEHICLE.drag_coefficient, VEHICLE.drag_area_m2, VEHICLE.specific_impulse_s
N_SAMPLES = 128
TOL = 1e-6


def random_leo(n: int, seed: int = 0):
    """States in 200-1000 km, random directions, near-circular speeds with spread.

    Returns r (n,3) [m], v (n,3) [m/s], m (n,) [kg], T (n,3) [N] with 0.01 <= ||T|| <= 0.1.
    """
    rng = np.random.default_rng(seed)
    altitude = rng.uniform(200e3, 1000e3, n)
    # Keep the 1 m FD stencil off the density table heights (where drho/dh jumps).
    near = np.min(np.abs(altitude[:, None] - HARRIS_PRIESTER_ALTITUDE_M), axis=1) < 10.0
    altitude = np.where(near, altitude + 50.0, altitude)
    r_hat = rng.normal(size=(n, 3))
    r_hat /= np.linalg.norm(r_hat, axis=1, keepdims=True)
    r = (R_EARTH_M + altitude)[:, None] * r_hat
    t_hat = np.cross(r_hat, rng.normal(size=(n, 3)))
    t_hat /= np.linalg.norm(t_hat, axis=1, keepdims=True)
    speed = np.sqrt(MU_EARTH_M3_S2 / np.linalg.norm(r, axis=1)) * rng.uniform(0.97, 1.03, n)
    v = speed[:, None] * t_hat + rng.normal(scale=50.0, size=(n, 3))
    m = rng.uniform(80.0, 100.0, n)
    thrust = rng.normal(size=(n, 3))
    thrust *= (rng.uniform(0.01, 0.1, n) / np.linalg.norm(thrust, axis=1))[:, None]
    return r, v, m, thrust


def fd_jacobian(f, y: np.ndarray, step) -> np.ndarray:
    """Central-difference Jacobian of a row-wise f at y (n, k); step scalar or (n,) or (k,)."""
    step = np.broadcast_to(np.asarray(step, dtype=float), y.shape)
    cols = []
    for j in range(y.shape[-1]):
        dy = np.zeros_like(y)
        dy[:, j] = step[:, j]
        diff = f(y + dy) - f(y - dy)
        cols.append(diff / (2 * step[:, j]).reshape((-1,) + (1,) * (diff.ndim - 1)))
    return np.stack(cols, axis=-1)


def rel_err(analytic: np.ndarray, fd: np.ndarray) -> float:
    """Max over samples of the per-block relative Frobenius error."""
    axes = tuple(range(1, analytic.ndim))
    num = np.sqrt(np.sum((analytic - fd) ** 2, axis=axes))
    return float(np.max(num / np.sqrt(np.sum(analytic**2, axis=axes))))


R, V, M, THRUST = random_leo(N_SAMPLES)


# --- Component Jacobians vs finite differences ------------------------------------------
def test_gravity_jacobian_fd_and_symmetric():
    jac = gravity_accel_jacobian(R, MU_EARTH_M3_S2)
    assert rel_err(jac, fd_jacobian(lambda r: gravity_accel(r, MU_EARTH_M3_S2), R, 1.0)) < TOL
    np.testing.assert_allclose(jac, np.swapaxes(jac, -1, -2), rtol=0, atol=1e-20)


def test_j2_jacobian_fd_and_symmetric():
    args = (MU_EARTH_M3_S2, J2_EARTH, R_EARTH_M)
    jac = j2_accel_jacobian(R, *args)
    assert rel_err(jac, fd_jacobian(lambda r: j2_accel(r, *args), R, 1.0)) < TOL
    # a_J2 is a gradient field, so its Jacobian (a Hessian) is symmetric.
    np.testing.assert_allclose(jac, np.swapaxes(jac, -1, -2), rtol=0,
                               atol=1e-12 * np.abs(jac).max())


def test_j2_is_gradient_of_zonal_potential():
    # V_J2 = mu J2 r_E^2 / (2 ||r||^3) (3 z^2/||r||^2 - 1); a_J2 = -grad V_J2 checks (2.32).
    def potential(r):
        rn = np.linalg.norm(r, axis=-1)
        return (MU_EARTH_M3_S2 * J2_EARTH * R_EARTH_M**2 / (2 * rn**3)
                * (3 * r[..., 2] ** 2 / rn**2 - 1))

    grad = fd_jacobian(lambda r: potential(r), R, 1.0)
    assert rel_err(j2_accel(R)[:, None, :], -grad[:, None, :]) < TOL


def test_j2_equator_and_pole_magnitudes():
    rn = R_EARTH_M + 500e3
    k = 1.5 * J2_EARTH * MU_EARTH_M3_S2 * R_EARTH_M**2 / rn**4
    np.testing.assert_allclose(j2_accel([rn, 0, 0]), [-k, 0, 0], rtol=1e-14)
    np.testing.assert_allclose(j2_accel([0, 0, rn]), [0, 0, 2 * k], rtol=1e-14)


def test_drag_jacobians_fd():
    d_r, d_v, d_m = drag_accel_jacobians(R, V, M, CD, AREA)
    assert rel_err(d_r, fd_jacobian(lambda r: drag_accel(r, V, M, CD, AREA), R, 1.0)) < TOL
    assert rel_err(d_v, fd_jacobian(lambda v: drag_accel(R, v, M, CD, AREA), V, 1e-3)) < TOL
    fd_m = fd_jacobian(lambda m: drag_accel(R, V, m[:, 0], CD, AREA), M[:, None], 1e-2)
    assert rel_err(d_m, fd_m[..., 0]) < TOL


def test_drag_opposes_velocity_and_matches_formula():
    a = drag_accel(R, V, M, CD, AREA)
    rho = density_kg_m3(np.linalg.norm(R, axis=1) - R_EARTH_M)
    vn = np.linalg.norm(V, axis=1)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 0.5 * rho / M * CD * AREA * vn**2,
                               rtol=1e-13)
    np.testing.assert_allclose(np.einsum("ij,ij->i", a, V) / (np.linalg.norm(a, axis=1) * vn), -1)


def test_drag_jacobian_at_zero_velocity_is_zero():
    d_r, d_v, d_m = drag_accel_jacobians(R[:3], np.zeros((3, 3)), M[:3], CD, AREA)
    for block in (d_r, d_v, d_m):
        assert np.all(np.isfinite(block)) and np.all(block == 0)


def test_thrust_and_mass_flow_jacobians_fd():
    d_m, d_t = thrust_accel_jacobians(M, THRUST)
    fd_m = fd_jacobian(lambda m: thrust_accel(m[:, 0], THRUST), M[:, None], 1e-2)[..., 0]
    assert rel_err(d_m, fd_m) < TOL
    t_step = 1e-4 * np.linalg.norm(THRUST, axis=1)[:, None]
    assert rel_err(d_t, fd_jacobian(lambda t: thrust_accel(M, t), THRUST, t_step)) < TOL
    fd_flow = fd_jacobian(lambda t: mass_flow_kg_s(t, ISP)[:, None], THRUST, t_step)[:, 0]
    assert rel_err(mass_flow_jacobian(THRUST, ISP), fd_flow) < TOL


def test_mass_flow_value_and_zero_thrust_subgradient():
    np.testing.assert_allclose(mass_flow_kg_s(THRUST, ISP),
                               -np.linalg.norm(THRUST, axis=1) / (G0_M_S2 * ISP), rtol=1e-15)
    zero = np.zeros((2, 3))
    assert np.all(mass_flow_kg_s(zero, ISP) == 0)
    assert np.all(mass_flow_jacobian(zero, ISP) == 0)  # documented choice at T = 0


# --- Assembled LEO Jacobians (C.123)-(C.124) ---------------------------------------------
# The drag blocks of A are tiny next to gravity in the summed v-rows (down to 1e-13 1/s vs
# a gravity ulp of 2e-15 m/s^2 at 1000 km), so an FD of the sum cannot resolve them for the
# real vehicle (the drag Jacobians are checked alone above). The assembly is checked with a
# 1e5 m^2 drag area, which lifts the drag terms above FD round-off, and a 1 m/s v step.
HEAVY_DRAG = dataclasses.replace(VEHICLE, drag_area_m2=1e5)
BLOCKS = {"r": slice(0, 3), "v": slice(3, 6), "m": slice(6, 7)}


@pytest.mark.parametrize(("j2", "drag"), [(True, True), (False, False), (True, False),
                                          (False, True)])
def test_leo_jacobians_fd(j2, drag):
    x = np.concatenate([R, V, M[:, None]], axis=1)
    a_mat, b_mat = leo_jacobians(x, THRUST, HEAVY_DRAG, j2=j2, drag=drag)
    x_step = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1e-2])
    a_fd = fd_jacobian(lambda y: leo_rhs(y, THRUST, HEAVY_DRAG, j2=j2, drag=drag), x, x_step)
    t_step = 1e-4 * np.linalg.norm(THRUST, axis=1)[:, None]
    b_fd = fd_jacobian(lambda t: leo_rhs(x, t, HEAVY_DRAG, j2=j2, drag=drag), THRUST, t_step)
    for row, rows in BLOCKS.items():
        for col, cols in BLOCKS.items():
            analytic, fd = a_mat[:, rows, cols], a_fd[:, rows, cols]
            if np.any(analytic != 0):
                assert rel_err(analytic, fd) < TOL, (row, col)
            else:
                assert np.all(fd == 0), (row, col)
        if np.any(b_mat[:, rows] != 0):
            assert rel_err(b_mat[:, rows], b_fd[:, rows]) < TOL, row
        else:
            assert np.all(b_fd[:, rows] == 0), row
    np.testing.assert_array_equal(a_mat[:, 0:3, 3:6], np.broadcast_to(np.eye(3), (N_SAMPLES, 3, 3)))
    assert np.any(a_mat[:, 3:6, 3:6] != 0) == drag


# --- Batching ----------------------------------------------------------------------------
def test_batched_equals_loop():
    x = np.concatenate([R, V, M[:, None]], axis=1)[:12].reshape(3, 4, 7)
    u = THRUST[:12].reshape(3, 4, 3)
    xdot = leo_rhs(x, u, VEHICLE)
    a_mat, b_mat = leo_jacobians(x, u, VEHICLE)
    assert xdot.shape == (3, 4, 7) and a_mat.shape == (3, 4, 7, 7) and b_mat.shape == (3, 4, 7, 3)
    for i in range(3):
        for j in range(4):
            xi, ui = x[i, j], u[i, j]
            np.testing.assert_array_equal(xdot[i, j], leo_rhs(xi, ui, VEHICLE))
            a_ij, b_ij = leo_jacobians(xi, ui, VEHICLE)
            np.testing.assert_array_equal(a_mat[i, j], a_ij)
            np.testing.assert_array_equal(b_mat[i, j], b_ij)
            r, v, m, t = xi[:3], xi[3:6], xi[6], ui
            np.testing.assert_array_equal(gravity_accel(x[..., :3])[i, j], gravity_accel(r))
            np.testing.assert_array_equal(j2_accel_jacobian(x[..., :3])[i, j], j2_accel_jacobian(r))
            for batched, single in zip(
                drag_accel_jacobians(x[..., :3], x[..., 3:6], x[..., 6], CD, AREA),
                drag_accel_jacobians(r, v, m, CD, AREA),
            ):
                np.testing.assert_array_equal(batched[i, j], single)
            np.testing.assert_array_equal(mass_flow_jacobian(u, ISP)[i, j],
                                          mass_flow_jacobian(t, ISP))


def test_input_broadcasts_against_state_batch():
    x = np.concatenate([R, V, M[:, None]], axis=1)[:5]
    xdot = leo_rhs(x, THRUST[0], VEHICLE)
    np.testing.assert_array_equal(xdot, leo_rhs(x, np.tile(THRUST[0], (5, 1)), VEHICLE))
    with pytest.raises(ValueError, match="x must be"):
        leo_rhs(x[:, :6], THRUST[0], VEHICLE)


# --- Propagation: invariants and thesis physics ------------------------------------------
def _elliptic_state(a_m: float, ecc: float, inc_rad: float, mass_kg: float = 100.0):
    """Periapsis state of an orbit with node on +x [m, m/s, kg] and its period [s]."""
    rp = a_m * (1 - ecc)
    vp = np.sqrt(MU_EARTH_M3_S2 * (1 + ecc) / rp)
    x0 = np.array([rp, 0, 0, 0, vp * np.cos(inc_rad), vp * np.sin(inc_rad), mass_kg])
    return x0, 2 * np.pi * np.sqrt(a_m**3 / MU_EARTH_M3_S2)


def _energy_and_momentum(states: np.ndarray):
    r, v = states[..., 0:3], states[..., 3:6]
    energy = 0.5 * np.sum(v * v, -1) - MU_EARTH_M3_S2 / np.linalg.norm(r, axis=-1)
    return energy, np.cross(r, v)


def _invariant_drift(states: np.ndarray) -> tuple[float, float]:
    energy, h = _energy_and_momentum(states)
    return (float(np.max(np.abs(energy / energy[0] - 1))),
            float(np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0])))


def two_body(x, u):
    return leo_rhs(x, np.zeros(3), VEHICLE, j2=False, drag=False)


def test_two_body_invariants_100_orbits_reference():
    # Measured: energy 3.8e-10, angular momentum 1.9e-10 (DOP853, rtol 1e-10, atol 1e-12).
    x0, period = _elliptic_state(7000e3, 0.01, np.radians(40.0))
    sol = propagate(two_body, x0, (0.0, 100 * period))
    energy_drift, momentum_drift = _invariant_drift(sol.y.T)
    assert energy_drift < 1e-9 and momentum_drift < 1e-9


@pytest.mark.parametrize(("n_substeps", "energy_tol", "momentum_tol"),
                         [(10, 1.5e-7, 7.5e-8), (5, 4e-6, 2e-6)])
def test_two_body_rk4_at_env_step(n_substeps, energy_tol, momentum_tol):
    # OrbitRaise control step 300 s, a = 7000 km, e = 0.01. Measured maximum relative drift
    # over 10 orbits (this test): h = 30 s: energy 6.2e-8, |h| 3.1e-8; h = 60 s: energy
    # 2.0e-6, |h| 9.9e-7. The drift grows linearly: over 100 orbits h = 30 s gave 6.2e-7 /
    # 3.1e-7 and h = 60 s gave 2.0e-5 / 9.9e-6.
    x0, period = _elliptic_state(7000e3, 0.01, np.radians(40.0))
    step = rk4(two_body, 300.0, n_substeps)
    states = [x0]
    for _ in range(round(10 * period / 300.0)):
        states.append(step(states[-1], np.zeros(3)))
    energy_drift, momentum_drift = _invariant_drift(np.array(states))
    assert energy_drift < energy_tol and momentum_drift < momentum_tol


def test_j2_raan_drift_sun_synchronous_orbit():
    a_m, inc = R_EARTH_M + 710e3, np.radians(98.5)
    x0, _ = _elliptic_state(a_m, 0.0, inc)
    duration = 10 * 86400.0
    t = np.linspace(0.0, duration, 2001)
    sol = propagate(lambda x, u: leo_rhs(x, np.zeros(3), VEHICLE, drag=False), x0,
                    (0.0, duration), t_eval=t, rtol=1e-8, atol=1e-3)
    h = np.cross(sol.y[0:3].T, sol.y[3:6].T)
    raan = np.unwrap(np.arctan2(h[:, 0], -h[:, 1]))
    rate = np.polyfit(t, raan, 1)[0]  # the linear fit averages the short-period terms
    mean_motion = np.sqrt(MU_EARTH_M3_S2 / a_m**3)
    expected = -1.5 * mean_motion * J2_EARTH * (R_EARTH_M / a_m) ** 2 * np.cos(inc)
    # Measured: +1.0223 deg/day vs +1.0179 deg/day predicted (0.44 %: the osculating
    # elements' short-period J2 terms the fit does not fully average); bound 1 %.
    assert rate == pytest.approx(expected, rel=0.01)
    assert np.degrees(expected) * 86400 == pytest.approx(0.9856, abs=0.05)  # sun-synchronous


def test_drag_decreases_energy_monotonically_300km():
    x0, period = _elliptic_state(R_EARTH_M + 300e3, 0.0, np.radians(51.6))
    t = np.linspace(0.0, 3 * period, 3 * 600 + 1)
    sol = propagate(lambda x, u: leo_rhs(x, np.zeros(3), VEHICLE, j2=False), x0,
                    (0.0, t[-1]), t_eval=t)
    energy, _ = _energy_and_momentum(sol.y.T)
    assert np.all(np.diff(energy) < 0)
    # The energy lost equals the drag work, the integral of v . a_D.
    r, v, m = sol.y[0:3].T, sol.y[3:6].T, sol.y[6]
    power = np.einsum("ij,ij->i", v, drag_accel(r, v, m, CD, AREA))
    work = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t))
    assert energy[-1] - energy[0] == pytest.approx(work, rel=1e-6)  # measured 1.5e-7


def test_constant_thrust_mass_drop():
    x0, _ = _elliptic_state(R_EARTH_M + 500e3, 0.001, np.radians(30.0))
    thrust = np.array([0.03, -0.06, 0.07])  # ||T|| = 0.0969 N, fixed in ECI
    duration = 6 * 3600.0
    sol = propagate(lambda x, u: leo_rhs(x, u, VEHICLE), x0, (0.0, duration),
                    u_of_t=lambda _t: thrust)
    expected = np.linalg.norm(thrust) * duration / (G0_M_S2 * ISP)
    assert x0[6] - sol.y[6, -1] == pytest.approx(expected, rel=1e-12)
    step = rk4(lambda x, u: leo_rhs(x, u, VEHICLE), 300.0, 10)
    x = x0
    for _ in range(int(duration / 300.0)):
        x = step(x, thrust)
    # 720 RK4 steps on a 100 kg mass: round-off ~1e-14 kg a step, nothing else (measured
    # 4.5e-12 kg; at most 7e-12 if every step rounds the same way).
    assert x0[6] - x[6] == pytest.approx(expected, abs=2e-11)

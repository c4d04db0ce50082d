"""The batched RTN-thrust RK4 stepper and the batched low-thrust bounds equal their scalar
twins bit for bit, row by row (``sc_envs.dynamics.leo_rtn``, ``low_thrust``,
``elementwise``): equality, not closeness, since the vector OrbitRaise-v0 must reproduce the
single env exactly. Both sides run on this machine, so the check holds on any IEEE 754
machine (numpy's +, -, *, / and sqrt round as Python's; the ``math`` functions are the same
calls; the compiled stepper against its Python source: ``test_leo_rtn_compiled``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import low_thrust
from sc_envs.dynamics.elementwise import math_map
from sc_envs.dynamics.leo_rtn import rtn_rk4_batch_stepper, rtn_rk4_stepper
from sc_envs.spacecraft import LowThrustSmallsat

VEHICLE = LowThrustSmallsat()


def random_states(rng, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(2, 3, n) near-circular LEO states [r; v] from 90 to 1100 km (both sides of the
    atmosphere table and its layer nodes) and (n,) masses [kg]."""
    altitude = rng.uniform(90e3, 1100e3, n)
    altitude[:4] = (100e3, 150e3, 500e3, 1000e3)  # exactly on table nodes
    r = rng.normal(size=(3, n))
    r *= (R_EARTH_M + altitude) / np.linalg.norm(r, axis=0)
    v = np.cross(rng.normal(size=(3, n)), r, axis=0)
    v *= np.sqrt(MU_EARTH_M3_S2 / np.linalg.norm(r, axis=0)) / np.linalg.norm(v, axis=0)
    v += rng.normal(size=(3, n)) * 30.0
    return np.stack([r, v]), rng.uniform(80.0, 100.0, n)


@pytest.mark.parametrize(("j2", "drag"), [(True, True), (False, True), (True, False),
                                          (False, False)])
def test_batched_stepper_equals_the_scalar_stepper_bit_for_bit(j2, drag):
    rng = np.random.default_rng(11)
    n = 40
    y, m = random_states(rng, n)
    thrust = rng.uniform(-0.06, 0.06, (3, n))
    thrust[2, ::3] = 0.0  # rows without normal thrust skip its term, as the scalar form
    thrust[:, 5] = 0.0  # a coast
    thrust[2, 7] = -0.0
    mdot = -np.sqrt((thrust * thrust).sum(axis=0)) / 29419.95
    make_accel, scalar_step = rtn_rk4_stepper(VEHICLE, j2, drag)
    batch_accel, batch_step = rtn_rk4_batch_stepper(VEHICLE, j2, drag)
    a = batch_accel(y, m, *thrust)
    for i in range(n):
        accel = make_accel(*thrust[:, i].tolist())
        assert tuple(a[:, i].tolist()) == accel(*y[:, :, i].ravel().tolist(), float(m[i])), i
    for h, substeps in ((50.0, 6), (7.5, 1), (120.0, 3)):
        y_before = y.copy()
        got_y, got_m, got_lo, got_hi = batch_step(y, m, *thrust, mdot, h, substeps)
        assert np.array_equal(y, y_before)  # the input is not modified
        for i in range(n):
            x = (*y[:, :, i].ravel().tolist(), float(m[i]))
            want, lo, hi = scalar_step(x, *thrust[:, i].tolist(), float(mdot[i]), h, substeps)
            got = (*got_y[:, :, i].ravel().tolist(), float(got_m[i]))
            assert got == want, (i, h, substeps)
            assert (float(got_lo[i]), float(got_hi[i])) == (lo, hi), i


def test_all_normal_thrust_rows_and_none_take_their_own_paths():
    rng = np.random.default_rng(3)
    y, m = random_states(rng, 6)
    _, scalar_step = rtn_rk4_stepper(VEHICLE)
    _, batch_step = rtn_rk4_batch_stepper(VEHICLE)
    for t_n in (np.full(6, 0.03), np.zeros(6)):
        t_r, t_t = np.full(6, 0.01), np.full(6, 0.05)
        mdot = np.full(6, -2e-6)
        got_y, *_ = batch_step(y, m, t_r, t_t, t_n, mdot, 50.0, 2)
        for i in range(6):
            want, *_ = scalar_step((*y[:, :, i].ravel().tolist(), float(m[i])), 0.01, 0.05,
                                   float(t_n[i]), -2e-6, 50.0, 2)
            assert tuple(got_y[:, :, i].ravel().tolist()) == want[:6]


def test_math_map_is_the_math_function_elementwise():
    rng = np.random.default_rng(0)
    x = rng.uniform(-30.0, 5.0, (4, 50))
    got = math_map(math.exp, x)
    assert got.shape == x.shape and got.dtype == np.float64
    assert got.ravel().tolist() == [math.exp(v) for v in x.ravel().tolist()]
    a, b = rng.normal(size=64), rng.normal(size=64)
    assert math_map(math.hypot, a, b).tolist() == list(map(math.hypot, a.tolist(), b.tolist()))


def test_batched_low_thrust_bounds_equal_the_scalar_ones():
    rng = np.random.default_rng(2)
    r0 = R_EARTH_M + rng.uniform(150e3, 900e3, 200)
    r1 = R_EARTH_M + rng.uniform(150e3, 900e3, 200)
    r1[0] = r0[0]  # no transfer: a zero delta-v
    di = rng.normal(scale=0.05, size=200)
    dv = low_thrust.edelbaum_delta_v_batch(r0, r1, di)
    assert dv.tolist() == [low_thrust.edelbaum_delta_v(*args)
                           for args in zip(r0.tolist(), r1.tolist(), di.tolist())]
    mass = rng.uniform(80.0, 100.0, 200)
    t = low_thrust.rocket_burn_time_s_batch(dv, mass, VEHICLE)
    assert t.tolist() == [low_thrust.rocket_burn_time_s(d, mm, VEHICLE)
                          for d, mm in zip(dv.tolist(), mass.tolist())]
    with pytest.raises(ValueError, match="radii must be positive"):
        low_thrust.edelbaum_delta_v_batch(r0, -r1, di)
    with pytest.raises(ValueError, match="positive finite"):
        low_thrust.rocket_burn_time_s_batch(dv, np.full(200, np.inf), VEHICLE)


def test_drag_dominated_accelerations_are_exact_too():
    """Low and draggy: an ulp of the density (``np.exp`` for ``math.exp``) would show."""
    rng = np.random.default_rng(8)
    vehicle = LowThrustSmallsat(drag_area_m2=80.0)
    n = 400
    y, m = random_states(rng, n)
    y[0] *= (R_EARTH_M + rng.uniform(90e3, 160e3, n)) / np.linalg.norm(y[0], axis=0)
    zero = np.zeros(n)
    make_accel, _ = rtn_rk4_stepper(vehicle, False, True)
    batch_accel, _ = rtn_rk4_batch_stepper(vehicle, False, True)
    got = batch_accel(y, m, zero, zero, zero)
    accel = make_accel(0.0, 0.0, 0.0)
    for i in range(n):
        assert tuple(got[:, i].tolist()) == accel(*y[:, :, i].ravel().tolist(), float(m[i])), i

"""The RTN-thrust RK4 kernels of ``sc_envs.dynamics.leo_rtn`` give the same bits compiled by
numba as run as plain Python (their one source): the Harris-Priester layer search equals
``bisect``, the compiled accelerations and steps equal their Python source on random states
(J2 and drag on and off, with and without normal thrust, altitudes below, inside and above
the atmosphere table), and the compiled code has no fast-math flags or fused multiply-adds
and calls the C library's exp. Both sides run on this machine, so the checks hold on any
IEEE 754 machine."""

from __future__ import annotations

import itertools
import math
import os
import re
import subprocess
import sys
import types
from bisect import bisect_right

import numpy as np
import pytest

from sc_envs.constants import MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics import jit, leo_rtn
from sc_envs.spacecraft import LowThrustSmallsat

VEHICLE = LowThrustSmallsat()
KERNELS = ("layer_index", "rtn_accel", "rtn_rk4_step", "rtn_accel_rows", "rtn_rk4_rows")
CONFIGS = [(True, True), (False, True), (True, False), (False, False)]


def python_kernels() -> types.SimpleNamespace:
    """The kernels as plain Python calling each other: what runs without numba."""
    namespace = dict(vars(leo_rtn))
    for name in KERNELS:
        kernel = getattr(leo_rtn, name)
        source = getattr(kernel, "py_func", kernel)
        namespace[name] = types.FunctionType(source.__code__, namespace, name)
    return types.SimpleNamespace(**{name: namespace[name] for name in KERNELS})


def python_model(j2: bool, drag: bool):
    """``rtn_model``'s constants with the layers as tuples of floats (the plain-Python form)."""
    consts, layers = leo_rtn.rtn_model(VEHICLE, j2, drag)
    return consts, tuple(tuple(map(float, row)) for row in np.asarray(layers).tolist())


def random_states(rng, n: int, lowest_m: float = 40e3) -> list[tuple[float, ...]]:
    """n states from ``lowest_m`` to 1600 km (below the first node at 100 km, through every
    layer, above the last at 1000 km; a few exactly on nodes), eccentric and inclined."""
    heights = leo_rtn.harris_priester_layers()[0]
    altitude = rng.uniform(lowest_m, 1600e3, n)
    k = min(n, len(heights))
    altitude[:k] = heights[:k]
    r = rng.normal(size=(n, 3))
    r *= (R_EARTH_M + altitude)[:, None] / np.linalg.norm(r, axis=1)[:, None]
    v = np.cross(rng.normal(size=(n, 3)), r)
    v *= (np.sqrt(MU_EARTH_M3_S2 / np.linalg.norm(r, axis=1))
          * rng.uniform(0.9, 1.1, n))[:, None] / np.linalg.norm(v, axis=1)[:, None]
    v += rng.normal(size=(n, 3)) * 200.0
    m = rng.uniform(80.0, 100.0, n)
    return [tuple(row) for row in np.column_stack([r, v, m]).tolist()]


def random_thrusts(rng, n: int) -> list[tuple[float, float, float]]:
    """(T_R, T_T, T_N) [N]; every third without normal thrust, one -0.0, one coast."""
    thrust = rng.uniform(-0.08, 0.08, (n, 3))
    thrust[::3, 2] = 0.0
    thrust[1, 2] = -0.0
    thrust[2] = 0.0
    return [tuple(row) for row in thrust.tolist()]


def test_layer_search_equals_bisect_at_and_between_every_node():
    heights, *_, last_layer = leo_rtn.harris_priester_layers()
    probes = [-math.inf, -1e6, 0.0, math.inf, 2e6, math.nan]
    for a in heights:
        probes += [a, math.nextafter(a, -math.inf), math.nextafter(a, math.inf)]
    probes += [0.5 * (a + b) for a, b in itertools.pairwise(heights)]
    python, (table, *_) = python_kernels(), leo_rtn.rtn_model(VEHICLE)[1]  # the kernels' form
    for h in probes:
        want = min(max(bisect_right(heights, h) - 1, 0), last_layer)
        assert leo_rtn.layer_index(table, h, last_layer) == want, h
        assert python.layer_index(heights, h, last_layer) == want, h


@pytest.mark.parametrize(("j2", "drag"), CONFIGS)
def test_compiled_kernels_equal_their_python_source(j2, drag):
    pytest.importorskip("numba")
    assert jit.ENABLED, "numba is installed: the kernels should be compiled"
    rng = np.random.default_rng(17)
    python = python_kernels()
    consts, layers = leo_rtn.rtn_model(VEHICLE, j2, drag)
    py_consts, py_layers = python_model(j2, drag)
    states, thrusts = random_states(rng, 6000), random_thrusts(rng, 6000)
    for x, t in zip(states, thrusts):
        want = python.rtn_accel(*x, *t, py_consts, py_layers)
        assert leo_rtn.rtn_accel(*x, *t, consts, layers) == want, (x, t)
    # Steps from 80 km up and of at most 100 s (longer sub-steps of these eccentric states
    # may diverge: outside the model, see ``rtn_accel``).
    for k, (x, t) in enumerate(zip(random_states(rng, 300, 80e3), thrusts[:300])):
        mdot = -math.sqrt(sum(c * c for c in t)) / 29419.95
        h, n = ((50.0, 6), (7.5, 1), (100.0, 3))[k % 3]
        want = python.rtn_rk4_step(x, *t, mdot, h, n, py_consts, py_layers)
        assert leo_rtn.rtn_rk4_step(x, *t, mdot, h, n, consts, layers) == want, (x, t, h, n)


def test_python_row_loop_equals_the_compiled_one():
    rng = np.random.default_rng(4)
    consts, layers = leo_rtn.rtn_model(VEHICLE)
    py_consts, py_layers = python_model(True, True)
    x = np.array(random_states(rng, 30)).T
    y, m = np.ascontiguousarray(x[:6].reshape(2, 3, 30)), x[6].copy()
    t_r, t_t, t_n = np.array(random_thrusts(rng, 30)).T.copy()
    mdot = -np.sqrt(t_r * t_r + t_t * t_t + t_n * t_n) / 29419.95
    outputs = []
    for rows, args in ((leo_rtn.rtn_rk4_rows, (consts, layers)),
                       (python_kernels().rtn_rk4_rows, (py_consts, py_layers))):
        out = (np.empty_like(y), np.empty_like(m), np.empty_like(m), np.empty_like(m))
        rows(y, m, t_r, t_t, t_n, mdot, 50.0, 6, *args, *out)
        outputs.append(out)
    for got, want in zip(*outputs):
        assert got.tolist() == want.tolist()


def test_stepper_takes_any_seven_sequence_and_returns_floats():
    _, step = leo_rtn.rtn_rk4_stepper(VEHICLE)
    x = random_states(np.random.default_rng(2), 1)[0]
    want, lo, hi = step(x, 0.01, 0.05, 0.0, -2e-6, 50.0, 6)
    assert all(type(c) is float for c in (*want, lo, hi)) and lo <= hi
    for same in (list(x), np.array(x)):
        got, got_lo, got_hi = step(same, 0.01, 0.05, 0.0, -2e-6, 50.0, 6)
        assert (tuple(map(float, got)), float(got_lo), float(got_hi)) == (want, lo, hi)


#: LLVM fast-math flags on a floating-point instruction, and the fused multiply-add intrinsics.
FAST_MATH = re.compile(r"\b(?:fadd|fsub|fmul|fdiv|call)\s+(?:fast|contract|reassoc|nnan|ninf|"
                       r"nsz|arcp|afn)\b|@llvm\.fma|@llvm\.fmuladd")
#: Fused multiply-add instructions of x86-64 (FMA3/FMA4) and AArch64.
FMA_INSTRUCTIONS = re.compile(r"\bv?f(?:n)?m(?:add|sub)[0-9a-z]*\b|\bfml[as]\b", re.IGNORECASE)


def test_compiled_code_has_no_fast_math_or_fused_multiply_add():
    numba = pytest.importorskip("numba")
    consts, layers = leo_rtn.rtn_model(VEHICLE)
    x = random_states(np.random.default_rng(1), 1)[0]
    # Fresh, uncached compilations of the sources (numba does not inspect cached code).
    accel, step = numba.njit(leo_rtn.rtn_accel.py_func), numba.njit(leo_rtn.rtn_rk4_step.py_func)
    accel(*x, 0.01, 0.05, 0.03, consts, layers)
    step(x, 0.01, 0.05, 0.03, -2e-6, 50.0, 6, consts, layers)
    for kernel in (accel, step):
        (signature,) = kernel.signatures
        ir, asm = kernel.inspect_llvm(signature), kernel.inspect_asm(signature)
        assert "@llvm.exp.f64" in ir  # lowered to a call of the C library's exp
        assert not FAST_MATH.findall(ir)
        assert not FMA_INSTRUCTIONS.findall(asm)


def test_tables_take_the_form_their_mode_reads():
    layers = jit.table(((1.0, 2.0), (3.0, 4.5)))
    if jit.ENABLED:
        assert isinstance(layers, np.ndarray) and not layers.flags.writeable
        assert layers.tolist() == [[1.0, 2.0], [3.0, 4.5]]
    else:
        assert layers == ((1.0, 2.0), (3.0, 4.5))


def test_kernels_compile_without_a_writable_cache_directory(tmp_path):
    """No cache location (a read-only install, no writable home): numba refuses to cache;
    the kernels are compiled in the process instead, with the same results."""
    pytest.importorskip("numba")
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    x = random_states(np.random.default_rng(3), 1)[0]
    code = ("from sc_envs.dynamics import leo_rtn; from sc_envs.spacecraft import "
            f"LowThrustSmallsat; print(leo_rtn.rtn_rk4_stepper(LowThrustSmallsat())[1]({x!r}, "
            "0.01, 0.05, 0.03, -2e-6, 50.0, 6))")
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": "UserProvidedCacheLocator",
           "NUMBA_CACHE_DIR": str(blocked / "cache")}  # a directory that cannot be made
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    _, step = leo_rtn.rtn_rk4_stepper(VEHICLE)
    assert done.stdout.strip() == repr(step(x, 0.01, 0.05, 0.03, -2e-6, 50.0, 6))

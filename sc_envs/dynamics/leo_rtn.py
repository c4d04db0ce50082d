"""LEO dynamics with the thrust held in the RTN frame, for fixed-step RK4 control steps:
the float-level stepper the single ``OrbitRaise-v0`` runs, and its batched form for
``OrbitRaise-v0``'s vector env, a loop over rows calling that same step, so that row i
equals the single-state step bit for bit (``tests/sc_envs/dynamics/test_leo_rtn.py``).

Model: (2.36)-(2.38)/(C.119)-(C.121) with J2 (2.32) and drag (2.33, Harris-Priester from
``sc_envs.dynamics.atmosphere``) switchable, thrust T_RTN [N] held in the RTN frame of the
current state (2.12), constant mass flow (2.35) over a step. ``leo_rhs`` of
``sc_envs.dynamics.orbital`` is the batched numpy reference of the same model (tested to
1e-12 relative); the steppers here exist because array overhead dominates that form for a
7-element state and because bit-equality needs one operation order.

One source, compiled or not: :func:`rtn_accel`, :func:`rtn_rk4_step` and the row loops are
module-level functions in the subset of Python numba compiles, taking the model's constants
as arguments (:func:`rtn_model`), and ``sc_envs.dynamics.jit.jit`` compiles them with
``numba.njit(cache=True)`` when numba imports (a dependency of the package). Exactness: the
kernels use only IEEE 754 + - * / and sqrt (correctly rounded, compiled or not) and
``math.exp`` (libm's ``exp`` either way); numba compiles without fast-math, so nothing is
reassociated or contracted into fused multiply-adds. Without numba the same functions run
as plain Python: the single env's step is then ~40 us and the batched loop about as slow per
row as ``SyncVectorEnv`` (no speed-up, same bits).

Notation: r [m], v [m/s], m [kg] (C.117); h the RK4 sub-step [s]; mdot [kg/s].
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from sc_envs.constants import J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_and_derivative
from sc_envs.dynamics.jit import jit, table
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["harris_priester_layers", "layer_index", "rtn_accel", "rtn_accel_rows",
           "rtn_model", "rtn_rk4_batch_stepper", "rtn_rk4_rows", "rtn_rk4_step",
           "rtn_rk4_stepper"]


@lru_cache(maxsize=1)
def harris_priester_layers() -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], int]:
    """Harris-Priester node heights [m], densities [kg/m^3] and layer scale heights [m].

    Read from the public ``density_and_derivative`` (at a node it returns the layer above:
    H_i = -rho_i / rho'_i), so the scalar lookup below reproduces it exactly.
    """
    rho, drho_dh = density_and_derivative(HARRIS_PRIESTER_ALTITUDE_M)
    return (tuple(map(float, HARRIS_PRIESTER_ALTITUDE_M)), tuple(map(float, rho)),
            tuple(float(-p / d) for p, d in zip(rho, drho_dh)), len(rho) - 2)


@lru_cache(maxsize=32)
def rtn_model(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True) -> tuple:
    """The constants the kernels take: ``(consts, layers)``.

    ``consts = (mu [m^3/s^2], R_E [m], k_J2 = 1.5 J2 mu R_E^2 or 0, C_D A / 2 [m^2] or 0)``
    (a zero switches the term off); ``layers`` (``sc_envs.dynamics.jit.table``): rows of
    Harris-Priester node heights [m], densities [kg/m^3] and layer scale heights [m] (the
    last node has no layer of its own: the one below it is continued).
    """
    k_j2 = 1.5 * J2_EARTH * MU_EARTH_M3_S2 * R_EARTH_M**2 if j2 else 0.0
    half_cds = 0.5 * vehicle.drag_coefficient * vehicle.drag_area_m2 if drag else 0.0
    heights, rho_nodes, scale_heights, _ = harris_priester_layers()
    return ((MU_EARTH_M3_S2, R_EARTH_M, k_j2, half_cds),
            table((heights, rho_nodes, scale_heights)))


@jit
def layer_index(heights, h, last_layer):
    """``bisect_right(heights, h) - 1`` clipped to [0, last_layer]: the Harris-Priester layer
    of altitude h [m] (``heights`` ascending; the end layers continue outside the table).

    The binary search of ``bisect.bisect_right`` (same comparison, so a NaN goes to the last
    layer as there) over the inner nodes heights[1..last_layer].
    """
    lo, hi = 1, last_layer + 1
    while lo < hi:
        mid = (lo + hi) // 2
        if h < heights[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo - 1


@jit
def rtn_accel(x, y, z, vx, vy, vz, m, t_r, t_t, t_n, consts, layers):
    """(ax, ay, az) [m/s^2]: the velocity part of (C.121) at one state with the thrust
    (t_r, t_t, t_n) [N] in its RTN frame (the other parts are rdot = v and a constant mdot
    over a step); ``consts, layers`` from :func:`rtn_model`.

    Outside the model (r x v = 0, e.g. a diverged sub-step) both forms raise
    ZeroDivisionError, except where rounding leaves r^2 v^2 - (r.v)^2 < 0: plain Python
    raises ValueError (``math.sqrt``), compiled code gives NaN.
    """
    mu, r_e, k_j2, half_cds = consts
    r2 = x * x + y * y + z * z
    rn = math.sqrt(r2)
    g_xy = g_z = -mu / (r2 * rn)
    if k_j2:  # (2.32): k/r^5 diag(5 z^2/r^2 - [1, 1, 3]) r
        kr = k_j2 / (r2 * r2 * rn)
        s = 5.0 * z * z / r2
        g_xy += kr * (s - 1.0)
        g_z += kr * (s - 3.0)
    rv = x * vx + y * vy + z * vz
    v2 = vx * vx + vy * vy + vz * vz
    inv_h = 1.0 / math.sqrt(r2 * v2 - rv * rv)
    inv_m = 1.0 / m
    # RTN -> ECI (2.12) without forming the frame: t^ = (r^2 v - (r.v) r)/(|h| |r|).
    c_r = (t_r - t_t * rv * inv_h) / rn * inv_m
    c_v = t_t * rn * inv_h * inv_m
    if half_cds:  # (2.33), the Harris-Priester layer lookup of the atmosphere module
        heights, rho_nodes, scale_heights = layers[0], layers[1], layers[2]
        h = rn - r_e
        i = layer_index(heights, h, len(heights) - 2)
        rho = rho_nodes[i] * math.exp(-(h - heights[i]) / scale_heights[i])
        c_v -= half_cds * rho * inv_m * math.sqrt(v2)
    g_xy += c_r
    ax, ay, az = g_xy * x + c_v * vx, g_xy * y + c_v * vy, (g_z + c_r) * z + c_v * vz
    if t_n:
        c_n = t_n * inv_h * inv_m
        ax += c_n * (y * vz - z * vy)
        ay += c_n * (z * vx - x * vz)
        az += c_n * (x * vy - y * vx)
    return ax, ay, az


@jit
def rtn_rk4_step(state, t_r, t_t, t_n, mdot, h, n, consts, layers):
    """n classical RK4 steps of h [s] from ``state`` (x, y, z, vx, vy, vz, m) with the RTN
    thrust held and dm/dt = mdot [kg/s]; returns (state, r_min, r_max), the min/max radius
    at the sub-step ends, the start included [m]."""
    x, y, z, vx, vy, vz, m = state
    hh, h6 = 0.5 * h, h / 6.0
    r_min = r_max = math.sqrt(x * x + y * y + z * z)
    for _ in range(n):
        a1x, a1y, a1z = rtn_accel(x, y, z, vx, vy, vz, m, t_r, t_t, t_n, consts, layers)
        m2 = m + hh * mdot
        v2x, v2y, v2z = vx + hh * a1x, vy + hh * a1y, vz + hh * a1z
        a2x, a2y, a2z = rtn_accel(x + hh * vx, y + hh * vy, z + hh * vz, v2x, v2y, v2z, m2,
                                  t_r, t_t, t_n, consts, layers)
        v3x, v3y, v3z = vx + hh * a2x, vy + hh * a2y, vz + hh * a2z
        a3x, a3y, a3z = rtn_accel(x + hh * v2x, y + hh * v2y, z + hh * v2z, v3x, v3y, v3z,
                                  m2, t_r, t_t, t_n, consts, layers)
        m4 = m + h * mdot
        v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
        a4x, a4y, a4z = rtn_accel(x + h * v3x, y + h * v3y, z + h * v3z, v4x, v4y, v4z, m4,
                                  t_r, t_t, t_n, consts, layers)
        x += h6 * (vx + 2.0 * (v2x + v3x) + v4x)
        y += h6 * (vy + 2.0 * (v2y + v3y) + v4y)
        z += h6 * (vz + 2.0 * (v2z + v3z) + v4z)
        vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
        vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
        vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
        m = m4  # RK4 is exact for the constant mass rate
        rn = math.sqrt(x * x + y * y + z * z)
        if rn < r_min:
            r_min = rn
        elif rn > r_max:
            r_max = rn
    return (x, y, z, vx, vy, vz, m), r_min, r_max


@jit
def rtn_accel_rows(y, m, t_r, t_t, t_n, consts, layers, out):
    """:func:`rtn_accel` of each row: y (2, 3, N) [r; v], m, t_r, t_t, t_n (N,); writes
    (3, N) ``out`` [m/s^2]."""
    for i in range(m.shape[0]):
        out[0, i], out[1, i], out[2, i] = rtn_accel(
            y[0, 0, i], y[0, 1, i], y[0, 2, i], y[1, 0, i], y[1, 1, i], y[1, 2, i], m[i],
            t_r[i], t_t[i], t_n[i], consts, layers)


@jit
def rtn_rk4_rows(y, m, t_r, t_t, t_n, mdot, h, n, consts, layers, y_out, m_out, r_min,
                 r_max):
    """:func:`rtn_rk4_step` of each row: y (2, 3, N) [r; v], m, t_r, t_t, t_n, mdot (N,),
    h and n shared; writes y_out (2, 3, N), m_out, r_min and r_max (N,)."""
    for i in range(m.shape[0]):
        state = (y[0, 0, i], y[0, 1, i], y[0, 2, i], y[1, 0, i], y[1, 1, i], y[1, 2, i], m[i])
        (y_out[0, 0, i], y_out[0, 1, i], y_out[0, 2, i], y_out[1, 0, i], y_out[1, 1, i],
         y_out[1, 2, i], m_out[i]), r_min[i], r_max[i] = rtn_rk4_step(
            state, t_r[i], t_t[i], t_n[i], mdot[i], h, n, consts, layers)


@lru_cache(maxsize=32)
def rtn_rk4_stepper(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True):
    """Single-state model and RK4 stepper of ``vehicle`` with thrust held in RTN.

    Returns ``(make_accel, step)``:
      ``make_accel(T_R, T_T, T_N)`` [N] gives ``accel(x, y, z, vx, vy, vz, m) -> (ax, ay,
      az)`` [m/s^2] (:func:`rtn_accel`, equal to ``leo_rhs_rtn``'s velocity part);
      ``step(x7, T_R, T_T, T_N, mdot, h, n) -> (x7, r_min, r_max)``: n RK4 steps of h [s]
      with dm/dt = mdot [kg/s], plus the min/max radius at sub-step ends [m]
      (:func:`rtn_rk4_step`); x7 any 7-sequence of floats, returned as a tuple of floats.
    """
    consts, layers = rtn_model(vehicle, j2, drag)

    def make_accel(t_r: float, t_t: float, t_n: float):
        def accel(x, y, z, vx, vy, vz, m):
            return rtn_accel(x, y, z, vx, vy, vz, m, t_r, t_t, t_n, consts, layers)
        return accel

    def step(state, t_r, t_t, t_n, mdot, h, n):
        return rtn_rk4_step(tuple(state), t_r, t_t, t_n, mdot, h, n, consts, layers)

    return make_accel, step


@lru_cache(maxsize=32)
def rtn_rk4_batch_stepper(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True):
    """The ``step`` of :func:`rtn_rk4_stepper` on N states at once, row i equal to the
    single-state ``step`` of row i bit for bit (it calls the same :func:`rtn_rk4_step`).

    Returns ``(accel, step)``:
      ``accel(y, m, t_r, t_t, t_n) -> a``: (3, N) [m/s^2], the single-state ``accel`` of
      each row;
      ``step(y, m, t_r, t_t, t_n, mdot, h, n) -> (y, m, r_min, r_max)``: y (2, 3, N)
      float64, [r; v] in ECI [m, m/s] (not modified); m: (N,) mass [kg]; t_r, t_t, t_n:
      (N,) thrust in RTN [N]; mdot: (N,) dm/dt [kg/s]; h [s] and n sub-steps shared by the
      rows; returns new arrays: y, m and the min/max radius at sub-step ends [m] (the
      start included).

    Compiled, a row costs about what the single-state step does; without numba the row
    loop is Python (about ``SyncVectorEnv``'s speed).
    """
    consts, layers = rtn_model(vehicle, j2, drag)

    def rows(*arrays):
        return [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]

    def accel(y, m, t_r, t_t, t_n):
        out = np.empty((3, len(m)))
        rtn_accel_rows(*rows(y, m, t_r, t_t, t_n), consts, layers, out)
        return out

    def step(y, m, t_r, t_t, t_n, mdot, h, n):
        y, m, t_r, t_t, t_n, mdot = rows(y, m, t_r, t_t, t_n, mdot)
        y_out, m_out = np.empty_like(y), np.empty_like(m)
        r_min, r_max = np.empty_like(m), np.empty_like(m)
        rtn_rk4_rows(y, m, t_r, t_t, t_n, mdot, float(h), int(n), consts, layers, y_out,
                     m_out, r_min, r_max)
        return y_out, m_out, r_min, r_max

    return accel, step

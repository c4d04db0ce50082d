"""LEO dynamics with the thrust held in the RTN frame, for fixed-step RK4 control steps:
the float-level scalar stepper the single ``OrbitRaise-v0`` runs and its batched twin on
(n,) float64 arrays, which does the same floating-point operations in the same order per
row, so that row i equals the scalar stepper bit for bit (``tests/sc_envs/dynamics/
test_leo_rtn.py``).

Model: (2.36)-(2.38)/(C.119)-(C.121) with J2 (2.32) and drag (2.33, Harris-Priester from
``sc_envs.dynamics.atmosphere``) switchable, thrust T_RTN [N] held in the RTN frame of the
current state (2.12), constant mass flow (2.35) over a step. ``leo_rhs`` of
``sc_envs.dynamics.orbital`` is the batched numpy reference of the same model (tested to
1e-12 relative); the steppers here exist because array overhead dominates that form for a
7-element state and because bit-equality needs one operation order.

Exactness of the batched form: + - * / and sqrt on float64 arrays round as on Python floats
(IEEE 754, correctly rounded); ``exp`` is not (numpy's SIMD exp may differ from the C
library's by an ulp), so the batched stepper evaluates ``math.exp`` per element
(``sc_envs.dynamics.elementwise.math_map``). Reordered additions or products (a + b for
b + a) are exact; regrouped ones are not, and none is.

Notation: r [m], v [m/s], m [kg] (C.117); h the RK4 sub-step [s]; mdot [kg/s].
"""

from __future__ import annotations

import math
from bisect import bisect_right
from functools import lru_cache

import numpy as np

from sc_envs.constants import J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from sc_envs.dynamics.atmosphere import HARRIS_PRIESTER_ALTITUDE_M, density_and_derivative
from sc_envs.dynamics.elementwise import math_map
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["harris_priester_layers", "rtn_rk4_batch_stepper", "rtn_rk4_stepper"]

_MU = MU_EARTH_M3_S2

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
def rtn_rk4_stepper(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True):
    """Scalar single-state model and RK4 stepper with thrust held in RTN.

    Returns ``(make_accel, step)``:
      ``make_accel(T_R, T_T, T_N)`` [N] gives ``accel(x, y, z, vx, vy, vz, m) -> (ax, ay,
      az)`` [m/s^2], the velocity part of (C.121), equal to :func:`leo_rhs_rtn` (the other
      parts are rdot = v and a constant mdot over a step);
      ``step(x7, T_R, T_T, T_N, mdot, h, n) -> (x7, r_min, r_max)``: n RK4 steps of h [s]
      with dm/dt = mdot [kg/s], plus the min/max radius at sub-step ends [m].
    """
    mu, r_e, sqrt, exp = _MU, R_EARTH_M, math.sqrt, math.exp
    k_j2 = 1.5 * J2_EARTH * _MU * R_EARTH_M**2 if j2 else 0.0
    half_cds = 0.5 * vehicle.drag_coefficient * vehicle.drag_area_m2 if drag else 0.0
    heights, rho_nodes, scale_heights, last_layer = harris_priester_layers()

    def make_accel(t_r: float, t_t: float, t_n: float):
        def accel(x, y, z, vx, vy, vz, m):
            r2 = x * x + y * y + z * z
            rn = sqrt(r2)
            g_xy = g_z = -mu / (r2 * rn)
            if k_j2:  # (2.32): k/r^5 diag(5 z^2/r^2 - [1, 1, 3]) r
                kr = k_j2 / (r2 * r2 * rn)
                s = 5.0 * z * z / r2
                g_xy += kr * (s - 1.0)
                g_z += kr * (s - 3.0)
            rv = x * vx + y * vy + z * vz
            v2 = vx * vx + vy * vy + vz * vz
            inv_h = 1.0 / sqrt(r2 * v2 - rv * rv)
            inv_m = 1.0 / m
            # RTN -> ECI (2.12) without forming the frame: t^ = (r^2 v - (r.v) r)/(|h| |r|).
            c_r = (t_r - t_t * rv * inv_h) / rn * inv_m
            c_v = t_t * rn * inv_h * inv_m
            if half_cds:  # (2.33), the Harris-Priester layer lookup of the atmosphere module
                h = rn - r_e
                i = bisect_right(heights, h) - 1
                i = 0 if i < 0 else (last_layer if i > last_layer else i)
                rho = rho_nodes[i] * exp(-(h - heights[i]) / scale_heights[i])
                c_v -= half_cds * rho * inv_m * sqrt(v2)
            g_xy += c_r
            ax, ay, az = g_xy * x + c_v * vx, g_xy * y + c_v * vy, (g_z + c_r) * z + c_v * vz
            if t_n:
                c_n = t_n * inv_h * inv_m
                ax += c_n * (y * vz - z * vy)
                ay += c_n * (z * vx - x * vz)
                az += c_n * (x * vy - y * vx)
            return ax, ay, az

        return accel

    def step(state, t_r, t_t, t_n, mdot, h, n):
        accel = make_accel(t_r, t_t, t_n)
        x, y, z, vx, vy, vz, m = state
        hh, h6 = 0.5 * h, h / 6.0
        r_min = r_max = sqrt(x * x + y * y + z * z)
        for _ in range(n):
            a1x, a1y, a1z = accel(x, y, z, vx, vy, vz, m)
            m2 = m + hh * mdot
            v2x, v2y, v2z = vx + hh * a1x, vy + hh * a1y, vz + hh * a1z
            a2x, a2y, a2z = accel(x + hh * vx, y + hh * vy, z + hh * vz, v2x, v2y, v2z, m2)
            v3x, v3y, v3z = vx + hh * a2x, vy + hh * a2y, vz + hh * a2z
            a3x, a3y, a3z = accel(x + hh * v2x, y + hh * v2y, z + hh * v2z, v3x, v3y, v3z, m2)
            m4 = m + h * mdot
            v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
            a4x, a4y, a4z = accel(x + h * v3x, y + h * v3y, z + h * v3z, v4x, v4y, v4z, m4)
            x += h6 * (vx + 2.0 * (v2x + v3x) + v4x)
            y += h6 * (vy + 2.0 * (v2y + v3y) + v4y)
            z += h6 * (vz + 2.0 * (v2z + v3z) + v4z)
            vx += h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
            vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
            vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
            m = m4  # RK4 is exact for the constant mass rate
            rn = sqrt(x * x + y * y + z * z)
            if rn < r_min:
                r_min = rn
            elif rn > r_max:
                r_max = rn
        return (x, y, z, vx, vy, vz, m), r_min, r_max

    return make_accel, step



#: (s - 1, s - 1, s - 3) of the J2 terms (2.32) for x, y, z, as a column for (3, N) rows.
_J2_OFFSETS = np.array([[1.0], [1.0], [3.0]])
#: Index orders for the cross product r x v: (y, z, x) and (z, x, y).
_ROLL_1, _ROLL_2 = [1, 2, 0], [2, 0, 1]


@lru_cache(maxsize=32)
def rtn_rk4_batch_stepper(vehicle: LowThrustSmallsat, j2: bool = True, drag: bool = True):
    """Batched twin of the ``step`` of :func:`rtn_rk4_stepper`: N states at once, row i
    equal to the scalar ``step`` of row i bit for bit.

    Returns ``(accel, step)``:
      ``accel(y, m, t_r, t_t, t_n) -> a``: (3, N) [m/s^2], the scalar ``accel`` of each row;
      ``step(y, m, t_r, t_t, t_n, mdot, h, n) -> (y, m, r_min, r_max)``: y (2, 3, N)
      float64, [r; v] in ECI [m, m/s] (not modified); m: (N,) mass [kg]; t_r, t_t, t_n:
      (N,) thrust in RTN [N]; mdot: (N,) dm/dt [kg/s]; h [s] and n sub-steps shared by the
      rows; returns the new y and m and the min/max radius at sub-step ends [m] (the start
      included).

    Operations are grouped into (k, N) arrays where the scalar form does the same operation
    on k quantities (e.g. c_r, c_v, c_n are each multiplied by 1/m), never reassociated.
    One rewrite is exact by IEEE symmetry: (H_i - h) / S_i for -(h - H_i) / S_i (the two
    differ at most in the sign of a zero, whose exp is 1 either way).
    """
    mu, r_e, exp = _MU, R_EARTH_M, math.exp
    k_j2 = 1.5 * J2_EARTH * _MU * R_EARTH_M**2 if j2 else 0.0
    half_cds = 0.5 * vehicle.drag_coefficient * vehicle.drag_area_m2 if drag else 0.0
    heights, rho_nodes, scale_heights, last_layer = harris_priester_layers()
    # bisect_right(heights, h) - 1 clipped to [0, last_layer] is the count of inner nodes
    # heights[1..last_layer] at or below h.
    inner = np.array(heights[1:last_layer + 1])
    layers = np.array([rho_nodes, heights, scale_heights])
    numerators = np.array([[-mu], [k_j2]])

    def accel(y, inv_m, t_r, t_t, t_n, normal, work, out):
        """The scalar ``accel`` on rows: writes (ax, ay, az) into out (3, N); leaves
        (r2, rv, v2, ||r||) in work["s"]."""
        q, s, w = work
        p, v = y[0], y[1]
        np.multiply(p, y, q[:2])  # r*r, r*v
        np.multiply(v, v, q[2])
        np.add(q[:, 0], q[:, 1], s[:3])
        s[:3] += q[:, 2]
        r2, rv, v2, rn = s
        np.sqrt(r2, rn)
        if k_j2:  # (2.32): g = -mu/(r2 rn), kr = k/(r2 r2 rn), g + kr (5 z^2/r2 - [1, 3])
            g_kr = r2 * s[[3, 0]]
            g_kr[1] *= rn
            np.divide(numerators, g_kr, g_kr)
            s5 = 5.0 * p[2]
            s5 *= p[2]
            s5 /= r2
            gg = s5 - _J2_OFFSETS
            gg *= g_kr[1]
            gg += g_kr[0]  # (g_xy, g_xy, g_z)
        else:
            g = np.divide(-mu, r2 * rn)
            gg = np.array([g, g, g])
        inv_h = r2 * v2
        inv_h -= rv * rv
        np.sqrt(inv_h, inv_h)
        np.divide(1.0, inv_h, inv_h)
        np.multiply(t_t, s[1::2], w[:2])  # t_t rv, t_t rn
        if normal is not None:
            w[2] = t_n
        w *= inv_h
        np.subtract(t_r, w[0], w[0])
        w[0] /= rn
        w *= inv_m  # (c_r, c_v, c_n)
        if half_cds:  # (2.33)
            altitude = rn - r_e
            rho_i, h_i, scale_i = layers.take(inner.searchsorted(altitude, "right"), axis=1)
            arg = h_i - altitude
            arg /= scale_i
            drag_term = rho_i * math_map(exp, arg)
            drag_term *= half_cds
            drag_term *= inv_m
            drag_term *= np.sqrt(v2)
            w[1] -= drag_term
        gg += w[0]
        np.multiply(gg, p, out)
        out += w[1] * v
        if normal is not None:
            y1, y2 = y[:, _ROLL_1], y[:, _ROLL_2]
            cross = y1[0] * y2[1]
            cross -= y2[0] * y1[1]
            cross *= w[2]
            if normal is True:
                out += cross
            else:  # rows with t_n == 0 skip the term, as the scalar form does
                np.add(out, cross, out=out, where=normal)

    def normal_rows(t_n):
        """True (every row has normal thrust), None (none has) or the rows' mask."""
        nonzero = t_n != 0.0
        return True if nonzero.all() else (nonzero if nonzero.any() else None)

    def workspace(rows):
        return np.empty((3, 3, *rows)), np.empty((4, *rows)), np.empty((3, *rows))

    def accel_rows(y, m, t_r, t_t, t_n):
        out = np.empty(y.shape[1:])
        accel(y, 1.0 / m, t_r, t_t, t_n, normal_rows(t_n), workspace(y.shape[2:]), out)
        return out

    def step(y, m, t_r, t_t, t_n, mdot, h, n):
        normal = normal_rows(t_n)
        hh, h6 = 0.5 * h, h / 6.0
        dm_half, dm_full = hh * mdot, h * mdot
        rows = y.shape[2:]
        z1, z2, z3, z4 = (np.empty((3, 3, *rows)) for _ in range(4))
        work = workspace(rows)
        rn = work[1][3]
        z1[:2] = y
        inv_m = 1.0 / m
        r_min = r_max = None
        for _ in range(n):
            accel(z1[:2], inv_m, t_r, t_t, t_n, normal, work, z1[2])
            if r_min is None:  # the radius of the start, then of each sub-step's end
                r_min, r_max = rn.copy(), rn.copy()
            else:
                np.minimum(r_min, rn, out=r_min)
                np.maximum(r_max, rn, out=r_max)
            inv_m2 = 1.0 / (m + dm_half)
            for stage, prev in ((z2, z1), (z3, z2)):
                np.multiply(prev[1:], hh, stage[:2])
                stage[:2] += z1[:2]
                accel(stage[:2], inv_m2, t_r, t_t, t_n, normal, work, stage[2])
            m = m + dm_full  # RK4 is exact for the constant mass rate
            inv_m = 1.0 / m
            np.multiply(z3[1:], h, z4[:2])
            z4[:2] += z1[:2]
            accel(z4[:2], inv_m, t_r, t_t, t_n, normal, work, z4[2])
            total = z2[1:] + z3[1:]
            total *= 2.0
            total += z1[1:]
            total += z4[1:]
            total *= h6
            z1[:2] += total
        squares = z1[0] * z1[0]
        rn = squares[0] + squares[1]
        rn += squares[2]
        np.sqrt(rn, rn)
        np.minimum(r_min, rn, out=r_min)
        np.maximum(r_max, rn, out=r_max)
        return z1[:2].copy(), m, r_min, r_max

    return accel_rows, step

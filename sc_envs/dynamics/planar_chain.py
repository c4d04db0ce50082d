"""Fused kernels of the planar Ch. 6 model for one chain of N satellites: the Phobos + Deimos
specific force (6.32)-(6.33) and the RK4 step of (6.7), written with few numpy calls.

The batched kernels of ``sc_envs.dynamics.planar`` are the reference; these compute the same
quantities (tests compare them to round-off) for the single case the env and the closed-loop
simulation need: N satellites at one scalar time. For N ~ 10 a kernel's cost is its number of
numpy calls, not its arithmetic, so the state is kept in column form, a (4, N) array whose
rows [r, v, ω, θ] are contiguous (N,) arrays; the moons' angles are scalars (``math``); no
stacking or broadcasting helpers run in the loop.

Notation (as in ``planar``):
    X = [r; v; ω; θ]        column-form state, (4, N) [m; m/s; rad/s; rad]
    a_r, a_θ                non-gravitational specific force along e_r, e_θ, (N,) [m/s^2]
                            (thrust / m plus perturbations), constant or per RK4 stage
    μ                       Mars' gravitational parameter [m^3/s^2]
    μ_p, r_p, θ_p(t)        a moon's gravitational parameter [m^3/s^2], orbit radius [m] and
                            angle θ_p(0) + sqrt(μ / r_p^3) t [rad] (Sec. 6.5)
    h                       RK4 step [s]
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable

import numpy as np

from sc_envs.constants import (
    MU_DEIMOS_M3_S2,
    MU_MARS_M3_S2,
    MU_PHOBOS_M3_S2,
    R_DEIMOS_ORBIT_M,
    R_PHOBOS_ORBIT_M,
)

__all__ = [
    "SCALAR_MAX_SATELLITES",
    "ColumnRHS",
    "moon_accel_columns",
    "moon_accel_scalar",
    "planar_rhs_columns",
    "rk4_columns",
    "rk4_held_scalar",
]

_MOONS = ((R_PHOBOS_ORBIT_M, MU_PHOBOS_M3_S2), (R_DEIMOS_ORBIT_M, MU_DEIMOS_M3_S2))

#: ``rhs(X, t, out) -> out``: writes dX/dt, (4, N), at the (4, N) state X and time t [s].
ColumnRHS = Callable[[np.ndarray, float, np.ndarray], np.ndarray]


def moon_accel_columns(
    r: np.ndarray, theta: np.ndarray, t_s: float, moon_phases_rad, *,
    mu: float = MU_MARS_M3_S2, include_indirect: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Phobos + Deimos specific force on N satellites in (e_r, e_θ) components, implements
    (6.32)-(6.33) on circular equatorial moon orbits (Sec. 6.5).

    Equal to ``planar.moon_perturbation_accel(r, theta, t_s, theta0_phobos_rad=p[0],
    theta0_deimos_rad=p[1], mu=mu, include_indirect=...)`` to round-off, for (N,) r, θ and a
    scalar time. Positions are complex numbers x + i y, and the inertial force of both moons
    is summed before the one rotation R(θ).

    Args:
        r: satellite radii [m], (N,); theta: satellite angles [rad], (N,).
        t_s: time [s], scalar.
        moon_phases_rad: [θ_Phobos(0), θ_Deimos(0)] [rad].
        mu: Mars' gravitational parameter, for the moons' mean motion [m^3/s^2].
        include_indirect: add the indirect (tidal) term, see
            ``planar.point_mass_perturbation_accel``; default False = thesis.

    Returns:
        (a_r, a_θ), each (N,) [m/s^2].
    """
    # positions as complex numbers x + i y: one numpy call per vector operation
    unit = np.exp(1j * np.asarray(theta, dtype=np.float64))  # e^{iθ}
    position = r * unit
    accel = None
    for (r_p, mu_p), phase in zip(_MOONS, moon_phases_rad):
        moon = cmath.rect(r_p, float(phase) + math.sqrt(mu / r_p**3) * t_s)
        rho = position - moon  # (6.33a)
        dist = np.abs(rho)
        term = (-mu_p / (dist * dist * dist)) * rho  # (6.32) before the rotation R(θ)
        accel = term if accel is None else accel + term
        if include_indirect:
            accel -= (mu_p / r_p**3) * moon
    # R(θ) a = a e^{-iθ}: real part along e_r, imaginary part along e_θ
    polar = accel * unit.conj()
    return polar.real, polar.imag


def planar_rhs_columns(
    columns: np.ndarray, accel_r, accel_t, *, mu: float = MU_MARS_M3_S2, out=None
) -> np.ndarray:
    """dX/dt of (6.7) in column form: [v; r ω^2 - μ/r^2 + a_r; (a_θ - 2 v ω)/r; ω].

    The same arithmetic, in the same order, as ``planar.planar_rhs`` with
    a = thrust / m + accel_pert, so the two agree bit for bit.

    Args:
        columns: X, (4, N) [m; m/s; rad/s; rad].
        accel_r, accel_t: a_r, a_θ [m/s^2], (N,) or scalars.
        mu: μ [m^3/s^2].
        out: optional (4, N) array to write into.

    Returns:
        dX/dt, (4, N) [m/s; m/s^2; rad/s^2; rad/s] (``out`` if given).
    """
    r, v, omega = columns[0], columns[1], columns[2]
    if out is None:
        out = np.empty(columns.shape)
    out[0] = v
    np.add(r * (omega * omega) - mu / (r * r), accel_r, out=out[1])
    np.divide(accel_t - 2.0 * v * omega, r, out=out[2])
    out[3] = omega
    return out


def rk4_columns(
    rhs: ColumnRHS,
    columns: np.ndarray,
    t_s: float,
    step_s: float,
    n_substeps: int = 1,
    *,
    k1: np.ndarray | None = None,
) -> np.ndarray:
    """Classical RK4 over ``n_substeps`` steps of h = step_s / n_substeps, column form.

    Stages and update, in this order of operations: k2 = f(X + (h/2) k1, t + h/2),
    k3 = f(X + (h/2) k2, t + h/2), k4 = f(X + h k3, t + h), X + (h/6) (k1 + 2 (k2 + k3) + k4).

    Args:
        rhs: ``rhs(X, t, out) -> out``, writes dX/dt at (X, t) into the (4, N) ``out``
            (e.g. ``planar_rhs_columns`` with the specific force bound in).
        columns: X at t_s, (4, N) [m; m/s; rad/s; rad] (not modified).
        t_s: time at the start of the step [s]; step_s: total step [s].
        n_substeps: RK4 sub-steps.
        k1: dX/dt at (X, t_s) if the caller has already evaluated it (used, not modified).

    Returns:
        X at t_s + step_s, (4, N).
    """
    h = step_s / n_substeps
    half = 0.5 * h
    k_first, k2, k3, k4 = np.empty((4, *columns.shape))
    x = columns
    t = t_s
    for substep in range(n_substeps):
        k_1 = k1 if substep == 0 and k1 is not None else rhs(x, t, k_first)
        rhs(x + half * k_1, t + half, k2)
        rhs(x + half * k2, t + half, k3)
        rhs(x + h * k3, t + h, k4)
        x = x + (h / 6.0) * (k_1 + 2.0 * (k2 + k3) + k4)
        t = t + h
    return x


# --- Scalar kernels: per satellite, Python floats ------------------------------------------
# A numpy call costs ~1 µs whatever its length; a float operation ~30 ns. For a chain of up to
# a few tens of satellites, a loop over satellites with floats is faster than the (N,) numpy
# calls above, with the same IEEE arithmetic in the same order (so the same bits).

#: Largest chain for which the scalar kernels are used: a held-thrust env step costs the same
#: both ways at N ~ 24 (measured), and the scalar cost grows with N, the numpy cost hardly.
SCALAR_MAX_SATELLITES = 20


def moon_accel_scalar(
    r: list[float], theta: list[float], t_s: float, moon_phases_rad, *,
    mu: float = MU_MARS_M3_S2, include_indirect: bool = False,
) -> list[tuple[float, float]]:
    """``moon_accel_columns`` on lists of floats: [(a_r, a_θ)] per satellite [m/s^2].

    Args and units as ``moon_accel_columns`` (r [m], θ [rad] as sequences of floats).
    """
    moons = []
    for (r_p, mu_p), phase in zip(_MOONS, moon_phases_rad):
        angle = float(phase) + math.sqrt(mu / r_p**3) * t_s
        moons.append((mu_p, r_p * math.cos(angle), r_p * math.sin(angle)))
    (mu_1, x_1, y_1), (mu_2, x_2, y_2) = moons
    indirect_x = indirect_y = 0.0
    if include_indirect:  # -μ_p q / |q|^3, q the moon position
        for (r_p, _), (mu_p, x_p, y_p) in zip(_MOONS, moons):
            indirect_x -= mu_p / r_p**3 * x_p
            indirect_y -= mu_p / r_p**3 * y_p
    out = []
    for radius, angle in zip(r, theta):
        cos_theta, sin_theta = math.cos(angle), math.sin(angle)
        x, y = radius * cos_theta, radius * sin_theta
        dx_1, dy_1, dx_2, dy_2 = x - x_1, y - y_1, x - x_2, y - y_2  # ρ of (6.33a)
        dist_1 = math.sqrt(dx_1 * dx_1 + dy_1 * dy_1)
        dist_2 = math.sqrt(dx_2 * dx_2 + dy_2 * dy_2)
        factor_1 = -mu_1 / (dist_1 * dist_1 * dist_1)
        factor_2 = -mu_2 / (dist_2 * dist_2 * dist_2)
        accel_x = factor_1 * dx_1 + factor_2 * dx_2 + indirect_x
        accel_y = factor_1 * dy_1 + factor_2 * dy_2 + indirect_y
        out.append((cos_theta * accel_x + sin_theta * accel_y,
                    cos_theta * accel_y - sin_theta * accel_x))
    return out


def rk4_held_scalar(
    state, accel_r: float, accel_t: float, step_s: float, n_substeps: int = 1, *,
    mu: float = MU_MARS_M3_S2,
) -> tuple[float, float, float, float]:
    """``rk4_columns`` with ``planar_rhs_columns`` for one satellite and a held specific force.

    With the thrust and the perturbation held over the step, the satellites of (6.7) are
    uncoupled; this is one of them, in floats, with the arithmetic of ``planar_rhs_columns``
    and ``rk4_columns`` in the same order (so equal to them bit for bit).

    Args:
        state: [r, v, ω, θ] [m, m/s, rad/s, rad]; accel_r, accel_t: a_r, a_θ [m/s^2].
        step_s: total step [s]; n_substeps: RK4 sub-steps; mu: μ [m^3/s^2].

    Returns:
        (r, v, ω, θ) after ``step_s``.
    """
    r, v, w, theta = state
    h = step_s / n_substeps
    half = 0.5 * h
    sixth = h / 6.0
    for _ in range(n_substeps):
        dv_1 = r * (w * w) - mu / (r * r) + accel_r
        dw_1 = (accel_t - 2.0 * v * w) / r
        r_2, v_2, w_2 = r + half * v, v + half * dv_1, w + half * dw_1
        dv_2 = r_2 * (w_2 * w_2) - mu / (r_2 * r_2) + accel_r
        dw_2 = (accel_t - 2.0 * v_2 * w_2) / r_2
        r_3, v_3, w_3 = r + half * v_2, v + half * dv_2, w + half * dw_2
        dv_3 = r_3 * (w_3 * w_3) - mu / (r_3 * r_3) + accel_r
        dw_3 = (accel_t - 2.0 * v_3 * w_3) / r_3
        r_4, v_4, w_4 = r + h * v_3, v + h * dv_3, w + h * dw_3
        dv_4 = r_4 * (w_4 * w_4) - mu / (r_4 * r_4) + accel_r
        dw_4 = (accel_t - 2.0 * v_4 * w_4) / r_4
        r, v, w, theta = (r + sixth * (v + 2.0 * (v_2 + v_3) + v_4),
                          v + sixth * (dv_1 + 2.0 * (dv_2 + dv_3) + dv_4),
                          w + sixth * (dw_1 + 2.0 * (dw_2 + dw_3) + dw_4),
                          theta + sixth * (w + 2.0 * (w_2 + w_3) + w_4))
    return r, v, w, theta

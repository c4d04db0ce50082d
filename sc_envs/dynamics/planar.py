"""Planar polar orbit model of thesis Ch. 6: satellites in Mars' equatorial plane, perturbed by
Phobos and Deimos, and the chain of inter-satellite links.

Implements the simulation model (6.7), the control-design model (6.8), their analytic
Jacobians, the moons' point-mass perturbation (6.32)-(6.33) on circular equatorial orbits
(Sec. 6.5) and the relative angles of the links of the incidence matrix (6.9), (6.13a).
All kernels are pure functions on float64 arrays, batched over leading axes (e.g. (..., N, 4)
for N satellites). ``planar_chain`` has fused versions for one chain of N satellites at one
time (the env's and the closed-loop simulation's hot path); these kernels are its reference.

Frame: Mars-centred "inertial" (thesis Sec. 6.5), planar; θ measured from a fixed reference
line in the equatorial plane, prograde positive.

Notation:
    x = [r, v, ω, θ]        state of one satellite, the ordering of (6.8) with θ appended:
                            r radius [m], v = dr/dt [m/s], ω = dθ/dt [rad/s], θ angle [rad]
    τ = [τ_r, τ_θ]          thrust force along e_r, e_θ [N] (thrust_N)
    m                       satellite mass [kg] (mass_kg)
    a = [a_r, a_θ]          perturbing specific force along e_r, e_θ [m/s^2]
    μ                       Mars' gravitational parameter [m^3/s^2]
    μ_p, r_p, θ_p           a moon's gravitational parameter [m^3/s^2], orbit radius [m],
                            angle [rad]
    ρ = p - q               satellite position p relative to the moon position q, inertial [m]
    R(θ) = [[cos θ, sin θ], [-sin θ, cos θ]]   inertial -> (e_r, e_θ) components, (6.32)
"""

from __future__ import annotations

import numpy as np

from sc_envs.constants import (
    MU_DEIMOS_M3_S2,
    MU_MARS_M3_S2,
    MU_PHOBOS_M3_S2,
    R_AREOSTATIONARY_M,
    R_DEIMOS_ORBIT_M,
    R_PHOBOS_ORBIT_M,
)

__all__ = [
    "areostationary_state",
    "chain_incidence_matrix",
    "link_angles",
    "moon_angles",
    "moon_perturbation_accel",
    "moon_perturbation_jacobian",
    "planar_jacobians",
    "planar_jacobians_with_moons",
    "planar_rhs",
    "planar_rhs_with_moons",
    "point_mass_perturbation_accel",
    "point_mass_perturbation_jacobian",
    "reduced_planar_rhs",
]


def _split(x: np.ndarray) -> tuple[np.ndarray, ...]:
    x = np.asarray(x, dtype=np.float64)
    if x.shape[-1:] != (4,):
        raise ValueError(f"planar state must have last axis 4 [r, v, ω, θ], got {x.shape}")
    return x[..., 0], x[..., 1], x[..., 2], x[..., 3]


def areostationary_state(
    theta_rad=0.0, r_m: float = R_AREOSTATIONARY_M, mu: float = MU_MARS_M3_S2
) -> np.ndarray:
    """Circular-orbit state [r_d, 0, sqrt(μ/r_d^3), θ], the equilibrium of Sec. 6.4-6.5.

    Args:
        theta_rad: angle(s) θ [rad], scalar or shape (...,).
        r_m: orbit radius r_d [m] (default: areostationary, 20 428.2 km).
        mu: gravitational parameter [m^3/s^2].

    Returns:
        State(s), shape (..., 4).
    """
    theta = np.asarray(theta_rad, dtype=np.float64)
    omega = np.sqrt(mu / r_m**3)
    out = np.zeros((*theta.shape, 4))
    out[..., 0] = r_m
    out[..., 2] = omega
    out[..., 3] = theta
    return out


def planar_rhs(x, thrust_N, *, mass_kg, mu: float = MU_MARS_M3_S2, accel_pert=None):
    """Planar polar equations of motion, implements (6.7) in the first-order form of (6.8).

        dr/dt = v,  dv/dt = r ω^2 - μ/r^2 + τ_r/m + a_r,
        dω/dt = -2 v ω / r + τ_θ/(m r) + a_θ / r,  dθ/dt = ω.

    Args:
        x: state [r, v, ω, θ], shape (..., 4) [m, m/s, rad/s, rad].
        thrust_N: thrust [τ_r, τ_θ], shape (..., 2) [N] (force; divided by mass as in (6.7)).
        mass_kg: satellite mass m [kg], scalar or broadcastable to x[..., 0].
        mu: central gravitational parameter μ [m^3/s^2].
        accel_pert: perturbing specific force [a_r, a_θ], shape (..., 2) [m/s^2], e.g. from
            ``moon_perturbation_accel``; ``None`` means none.

    Returns:
        dx/dt, shape (..., 4) [m/s, m/s^2, rad/s^2, rad/s].
    """
    r, v, omega, _ = _split(x)
    thrust = np.asarray(thrust_N, dtype=np.float64)
    acc_r = thrust[..., 0] / mass_kg
    acc_t = thrust[..., 1] / mass_kg
    if accel_pert is not None:
        accel_pert = np.asarray(accel_pert, dtype=np.float64)
        acc_r = acc_r + accel_pert[..., 0]
        acc_t = acc_t + accel_pert[..., 1]
    r_dot, v_dot, omega_dot, theta_dot = np.broadcast_arrays(
        v, r * omega**2 - mu / r**2 + acc_r, (acc_t - 2.0 * v * omega) / r, omega
    )
    return np.stack([r_dot, v_dot, omega_dot, theta_dot], axis=-1)


def planar_jacobians(
    x, thrust_N, *, mass_kg, mu: float = MU_MARS_M3_S2, accel_pert=None, accel_pert_jac=None
):
    """Analytic Jacobians A = ∂f/∂x (..., 4, 4) and B = ∂f/∂τ (..., 4, 2) of ``planar_rhs`` (6.7).

    Args:
        x, thrust_N, mass_kg, mu, accel_pert: as in ``planar_rhs``.
        accel_pert_jac: ∂[a_r, a_θ]/∂[r, θ], shape (..., 2, 2) [1/s^2, m/(s^2 rad)], e.g. from
            ``moon_perturbation_jacobian``; ``None`` treats the perturbation as independent of
            the state. Pass ``accel_pert`` with it: a_θ also enters ∂(a_θ/r)/∂r = -a_θ/r^2.

    Returns:
        (A, B): A [SI units of dx/dt per unit of x], B [(m/s^2)/N, (rad/s^2)/N].
    """
    r, v, omega, _ = _split(x)
    thrust = np.asarray(thrust_N, dtype=np.float64)
    shape = np.broadcast_shapes(r.shape, thrust.shape[:-1], np.shape(mass_kg))
    acc_t = thrust[..., 1] / mass_kg
    if accel_pert is not None:
        acc_t = acc_t + np.asarray(accel_pert, dtype=np.float64)[..., 1]
    A = np.zeros((*shape, 4, 4))
    A[..., 0, 1] = 1.0
    A[..., 1, 0] = omega**2 + 2.0 * mu / r**3
    A[..., 1, 2] = 2.0 * r * omega
    A[..., 2, 0] = (2.0 * v * omega - acc_t) / r**2
    A[..., 2, 1] = -2.0 * omega / r
    A[..., 2, 2] = -2.0 * v / r
    A[..., 3, 2] = 1.0
    if accel_pert_jac is not None:
        jac = np.asarray(accel_pert_jac, dtype=np.float64)
        A[..., 1, 0] += jac[..., 0, 0]
        A[..., 1, 3] += jac[..., 0, 1]
        A[..., 2, 0] += jac[..., 1, 0] / r
        A[..., 2, 3] += jac[..., 1, 1] / r
    B = np.zeros((*shape, 4, 2))
    B[..., 1, 0] = 1.0 / mass_kg
    B[..., 2, 1] = 1.0 / (mass_kg * r)
    return A, B


def reduced_planar_rhs(x3, thrust_N, *, mass_kg, mu: float = MU_MARS_M3_S2):
    """Control-design model (6.8): state [r, v, ω] without θ and without perturbations.

    This is the nonlinear model the Ch. 6 feedback laws are designed on (not a
    linearisation); its Jacobians are ``planar_jacobians(...)[0][..., :3, :3]`` and
    ``planar_jacobians(...)[1][..., :3, :]`` with no perturbation.

    Args: x3 = [r, v, ω], shape (..., 3) [m, m/s, rad/s]; thrust_N (..., 2) [N]; mass_kg [kg];
    mu [m^3/s^2]. Returns d[r, v, ω]/dt, shape (..., 3) [m/s, m/s^2, rad/s^2].
    """
    x3 = np.asarray(x3, dtype=np.float64)
    if x3.shape[-1:] != (3,):
        raise ValueError(f"reduced planar state must have last axis 3 [r, v, ω], got {x3.shape}")
    x4 = np.concatenate([x3, np.zeros((*x3.shape[:-1], 1))], axis=-1)
    return planar_rhs(x4, thrust_N, mass_kg=mass_kg, mu=mu)[..., :3]


# --- Moons: point-mass perturbation (6.32)-(6.33) ------------------------------------------


def _relative_position(r, theta, r_body, theta_body):
    """ρ = p - q, (6.33a) with its typo r_m read as r_p, stacked on the last axis [m]."""
    r, theta, r_body, theta_body = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (r, theta, r_body, theta_body))
    )
    rho = np.stack(
        [r * np.cos(theta) - r_body * np.cos(theta_body),
         r * np.sin(theta) - r_body * np.sin(theta_body)], axis=-1
    )
    return rho, theta, r_body, theta_body


def _to_polar(theta, vec):
    """R(θ) vec: inertial components -> (e_r, e_θ) components, the rotation of (6.32)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * vec[..., 0] + s * vec[..., 1], -s * vec[..., 0] + c * vec[..., 1]], -1)


def point_mass_perturbation_accel(
    r, theta, r_body, theta_body, mu_body, *, include_indirect: bool = False
):
    """Specific force of a point mass on a satellite in (e_r, e_θ) components, implements (6.32).

    Thesis (default): a = -μ_p / |ρ|^3 R(θ) ρ, the direct attraction toward the moon, with
    ρ from (6.33a) (printed with r_m where r_p is meant; r_p is used here).

    ``include_indirect=True`` adds -μ_p R(θ) q / |q|^3. A Mars-centred frame is not inertial:
    Mars itself accelerates toward the moon at μ_p q/|q|^3, and the satellite's motion relative
    to Mars feels the difference of the two accelerations (the tidal acceleration). The thesis
    calls the frame inertial and omits this term. Its size is not small relative to the direct
    term: for Phobos, μ_p/r_p^2 = 8.4e-9 m/s^2 exceeds the direct term at closest approach to an
    areostationary satellite (5.7e-9 m/s^2); for Deimos it is 1.9e-10 m/s^2 against up to
    1.1e-8 m/s^2. Both are ~1e-5 of the 1e-3 m/s^2 thrust authority of Sec. 6.5.

    Args:
        r: satellite radius [m], shape (...,).
        theta: satellite angle [rad], shape (...,).
        r_body: moon orbit radius r_p [m]; theta_body: moon angle θ_p [rad] (broadcast).
        mu_body: moon gravitational parameter μ_p [m^3/s^2].
        include_indirect: add the indirect term (see above); default False = thesis.

    Returns:
        [a_r, a_θ], shape (..., 2) [m/s^2].
    """
    rho, theta, r_body, theta_body = _relative_position(r, theta, r_body, theta_body)
    dist = np.linalg.norm(rho, axis=-1)
    accel = -mu_body * rho / dist[..., None] ** 3
    if include_indirect:
        accel = accel - mu_body / r_body[..., None] ** 2 * np.stack(
            [np.cos(theta_body), np.sin(theta_body)], axis=-1
        )
    return _to_polar(theta, accel)


def point_mass_perturbation_jacobian(
    r, theta, r_body, theta_body, mu_body, *, include_indirect: bool = False
):
    """∂[a_r, a_θ]/∂[r, θ] of ``point_mass_perturbation_accel``, shape (..., 2, 2).

    With G = -μ_p (I/|ρ|^3 - 3 ρ ρ^T/|ρ|^5) the inertial gravity gradient and
    Γ = R(θ) G R(θ)^T its polar components: ∂a/∂r = Γ e_r, ∂a/∂θ = r Γ e_θ + [a_θ, -a_r]
    (the last term from dR/dθ; it includes the indirect term when that is on).

    Args as ``point_mass_perturbation_accel``. Returns the Jacobian, shape (..., 2, 2), rows
    (a_r, a_θ), columns (r, θ) [1/s^2, m/(s^2 rad)].
    """
    rho, theta_b, _, _ = _relative_position(r, theta, r_body, theta_body)
    r = np.broadcast_to(np.asarray(r, dtype=np.float64), theta_b.shape)
    accel = point_mass_perturbation_accel(
        r, theta_b, r_body, theta_body, mu_body, include_indirect=include_indirect
    )
    dist = np.linalg.norm(rho, axis=-1)[..., None, None]
    rho_polar = _to_polar(theta_b, rho)
    gradient = -mu_body * (
        np.eye(2) / dist**3 - 3.0 * rho_polar[..., :, None] * rho_polar[..., None, :] / dist**5
    )
    jac = np.empty((*theta_b.shape, 2, 2))
    jac[..., :, 0] = gradient[..., :, 0]
    jac[..., 0, 1] = r * gradient[..., 0, 1] + accel[..., 1]
    jac[..., 1, 1] = r * gradient[..., 1, 1] - accel[..., 0]
    return jac


def moon_angles(t_s, theta0_phobos_rad, theta0_deimos_rad, mu: float = MU_MARS_M3_S2):
    """Angles of Phobos and Deimos on circular equatorial orbits (Sec. 6.5) [rad].

    θ_p(t) = θ_p(0) + n_p t with mean motion n_p = sqrt(μ / r_p^3) and r_p the periapsis
    radius the thesis uses (Phobos period 7.48 h here, vs 7.65 h for the real a = 9376 km).

    Args:
        t_s: time [s], scalar or array (...,).
        theta0_phobos_rad, theta0_deimos_rad: angles at t = 0 [rad] (the thesis does not
            state them).
        mu: Mars' gravitational parameter [m^3/s^2].

    Returns:
        (θ_Phobos, θ_Deimos) [rad], each shaped like t_s.
    """
    t = np.asarray(t_s, dtype=np.float64)
    n_phobos = np.sqrt(mu / R_PHOBOS_ORBIT_M**3)
    n_deimos = np.sqrt(mu / R_DEIMOS_ORBIT_M**3)
    return theta0_phobos_rad + n_phobos * t, theta0_deimos_rad + n_deimos * t


def _moons(t_s, theta0_phobos_rad, theta0_deimos_rad, mu):
    theta_phobos, theta_deimos = moon_angles(t_s, theta0_phobos_rad, theta0_deimos_rad, mu)
    return (
        (R_PHOBOS_ORBIT_M, theta_phobos, MU_PHOBOS_M3_S2),
        (R_DEIMOS_ORBIT_M, theta_deimos, MU_DEIMOS_M3_S2),
    )


def moon_perturbation_accel(
    r, theta, t_s, *, theta0_phobos_rad, theta0_deimos_rad, mu: float = MU_MARS_M3_S2,
    include_indirect: bool = False,
):
    """Sum of the Phobos and Deimos specific forces (6.32) at time t, (e_r, e_θ) components.

    Args:
        r: satellite radius [m], shape (...,); theta: satellite angle [rad], shape (...,).
        t_s: time [s], broadcastable to r.
        theta0_phobos_rad, theta0_deimos_rad: moon angles at t = 0 [rad].
        mu: Mars' gravitational parameter, for the moons' mean motion [m^3/s^2].
        include_indirect: see ``point_mass_perturbation_accel`` (default False = thesis).

    Returns:
        [a_r, a_θ], shape (..., 2) [m/s^2].
    """
    return sum(
        point_mass_perturbation_accel(r, theta, r_p, th_p, mu_p, include_indirect=include_indirect)
        for r_p, th_p, mu_p in _moons(t_s, theta0_phobos_rad, theta0_deimos_rad, mu)
    )


def moon_perturbation_jacobian(
    r, theta, t_s, *, theta0_phobos_rad, theta0_deimos_rad, mu: float = MU_MARS_M3_S2,
    include_indirect: bool = False,
):
    """∂[a_r, a_θ]/∂[r, θ] of ``moon_perturbation_accel``, shape (..., 2, 2).

    Args and units as ``moon_perturbation_accel`` / ``point_mass_perturbation_jacobian``.
    """
    return sum(
        point_mass_perturbation_jacobian(
            r, theta, r_p, th_p, mu_p, include_indirect=include_indirect
        )
        for r_p, th_p, mu_p in _moons(t_s, theta0_phobos_rad, theta0_deimos_rad, mu)
    )


def planar_rhs_with_moons(
    t_s, x, thrust_N, *, mass_kg, theta0_phobos_rad, theta0_deimos_rad,
    mu: float = MU_MARS_M3_S2, include_indirect: bool = False,
):
    """Simulation model of Sec. 6.6: (6.7) with the Phobos and Deimos forces (6.32).

    Args:
        t_s: time [s]; x: (..., 4); thrust_N: (..., 2) [N]; mass_kg [kg];
        theta0_phobos_rad, theta0_deimos_rad, mu, include_indirect: as
        ``moon_perturbation_accel``.

    Returns:
        dx/dt, shape (..., 4).
    """
    r, _, _, theta = _split(x)
    accel = moon_perturbation_accel(
        r, theta, t_s, theta0_phobos_rad=theta0_phobos_rad,
        theta0_deimos_rad=theta0_deimos_rad, mu=mu, include_indirect=include_indirect,
    )
    return planar_rhs(x, thrust_N, mass_kg=mass_kg, mu=mu, accel_pert=accel)


def planar_jacobians_with_moons(
    t_s, x, thrust_N, *, mass_kg, theta0_phobos_rad, theta0_deimos_rad,
    mu: float = MU_MARS_M3_S2, include_indirect: bool = False,
):
    """(A, B) of ``planar_rhs_with_moons`` w.r.t. x and thrust, shapes (..., 4, 4), (..., 4, 2)."""
    r, _, _, theta = _split(x)
    kwargs = dict(
        theta0_phobos_rad=theta0_phobos_rad, theta0_deimos_rad=theta0_deimos_rad, mu=mu,
        include_indirect=include_indirect,
    )
    return planar_jacobians(
        x, thrust_N, mass_kg=mass_kg, mu=mu,
        accel_pert=moon_perturbation_accel(r, theta, t_s, **kwargs),
        accel_pert_jac=moon_perturbation_jacobian(r, theta, t_s, **kwargs),
    )


# --- Links (6.9), (6.13a) ----------------------------------------------------------------


def chain_incidence_matrix(n_satellites: int) -> np.ndarray:
    """Incidence matrix D (N x M), M = N - 1, of the open chain of links, implements (6.9).

    Link l (0-based here; l + 1 in the thesis) joins satellites l and l + 1; its positive end is
    satellite l (the link points along the orbital motion): D[l, l] = +1, D[l + 1, l] = -1.
    Satellites 0 and N - 1 (1 and N in the thesis) are not linked, so the ends of the chain
    have one link each and all others two.
    """
    if int(n_satellites) != n_satellites or n_satellites < 2:
        raise ValueError(f"chain_incidence_matrix: n_satellites must be >= 2, got {n_satellites!r}")
    n = int(n_satellites)
    incidence = np.zeros((n, n - 1))
    links = np.arange(n - 1)
    incidence[links, links] = 1.0
    incidence[links + 1, links] = -1.0
    return incidence


def link_angles(theta) -> np.ndarray:
    """Relative angles of the chain links, θ^rel = D^T θ, (6.9), (6.13a): θ_l - θ_{l+1}.

    Angles are used as given (continuous, not wrapped): the thesis integrates θ^rel from
    ω_l - ω_{l+1}, (6.12a), so wrapping here would break the equilibrium spacing 2π/N.

    Args:
        theta: satellite angles [rad], shape (..., N), N >= 2, ordered along the chain.

    Returns:
        θ^rel, shape (..., N - 1) [rad].
    """
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape[-1] < 2:
        raise ValueError(f"link_angles: need at least 2 satellites, got shape {theta.shape}")
    return theta[..., :-1] - theta[..., 1:]

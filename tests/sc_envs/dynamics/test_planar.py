"""Tests for the Ch. 6 planar polar model, moon perturbations and link angles."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from sc_envs.constants import (
    MU_DEIMOS_M3_S2,
    MU_MARS_M3_S2,
    MU_PHOBOS_M3_S2,
    OMEGA_AREOSTATIONARY_RAD_S,
    R_AREOSTATIONARY_M,
    R_DEIMOS_ORBIT_M,
    R_PHOBOS_ORBIT_M,
    SOL_S,
)
from sc_envs.dynamics.integrators import propagate
from sc_envs.dynamics.planar import (
    areostationary_state,
    chain_incidence_matrix,
    link_angles,
    moon_angles,
    moon_perturbation_accel,
    moon_perturbation_jacobian,
    planar_jacobians,
    planar_jacobians_with_moons,
    planar_rhs,
    planar_rhs_with_moons,
    point_mass_perturbation_accel,
    point_mass_perturbation_jacobian,
    reduced_planar_rhs,
)
from sc_envs.dynamics.planar_chain import (
    moon_accel_columns,
    moon_accel_scalar,
    planar_rhs_columns,
    rk4_columns,
    rk4_held_scalar,
)

MASS_KG = 100.0
R_D, W_D = R_AREOSTATIONARY_M, OMEGA_AREOSTATIONARY_RAD_S
# Natural scales of [r, v, ω, θ], so that Jacobian entries compare on an O(1) footing.
STATE_SCALE = np.array([R_D, R_D * W_D, W_D, 1.0])
MOON_PHASES = {"theta0_phobos_rad": 0.7, "theta0_deimos_rad": -2.1}


def _random_states(rng, n):
    """States near the areostationary orbit, thrusts within the Sec. 6.5 100 mN bound."""
    x = np.column_stack([
        R_D * (1.0 + 0.01 * rng.standard_normal(n)),
        rng.normal(0.0, 1.0, n),
        W_D * (1.0 + 0.01 * rng.standard_normal(n)),
        rng.uniform(0.0, 2.0 * np.pi, n),
    ])
    thrust = rng.uniform(-0.1, 0.1, (n, 2))
    return x, thrust


def _central_difference(f, x, steps):
    """∂f/∂x by central differences, x shape (n,), steps shape (n,)."""
    cols = []
    for j, h in enumerate(steps):
        dx = np.zeros_like(x)
        dx[j] = h
        cols.append((f(x + dx) - f(x - dx)) / (2.0 * h))
    return np.stack(cols, axis=-1)


def _scaled_row_error(A, A_fd, row_scale, col_scale):
    """Max over rows of |ΔÃ_row|_inf / |Ã_row|_inf for Ã = diag(1/row_scale) A diag(col_scale)."""
    S = col_scale[None, :] / row_scale[:, None]
    diff, ref = np.abs((A - A_fd) * S), np.abs(A_fd * S)
    return max(diff[i].max() / ref[i].max() for i in range(A.shape[0]) if ref[i].max() > 0)


def test_areostationary_rate_matches_thesis():
    # Sec. 6.5: ω_d = sqrt(μ / r_d^3) with r_d = 20 428.2 km; initial ω about 7.0879e-5 rad/s.
    assert W_D == pytest.approx(np.sqrt(MU_MARS_M3_S2 / R_D**3), rel=1e-15)
    assert W_D == pytest.approx(7.088e-5, abs=0.5e-8)


def test_areostationary_orbit_is_equilibrium_and_holds_over_one_sol():
    x_eq = areostationary_state(0.3)
    xdot = planar_rhs(x_eq, np.zeros(2), mass_kg=MASS_KG)
    gravity = MU_MARS_M3_S2 / R_D**2
    np.testing.assert_allclose(xdot[:3], 0.0, atol=1e-15 * gravity)
    assert xdot[3] == W_D
    f = partial(planar_rhs, mass_kg=MASS_KG)
    sol = propagate(f, x_eq, (0.0, SOL_S), lambda t: np.zeros(2), t_eval=np.linspace(0, SOL_S, 50))
    r_drift = np.max(np.abs(sol.y[0] / R_D - 1.0))
    omega_drift = np.max(np.abs(sol.y[2] / W_D - 1.0))
    assert r_drift < 1e-6
    assert omega_drift < 1e-9
    np.testing.assert_allclose(sol.y[3], 0.3 + W_D * sol.t, rtol=1e-9)


def test_conservation_two_body_eccentric_orbit():
    # ω0 = 1.01 ω_d at periapsis: e ≈ 0.02; energy and angular momentum over 10 sols.
    x0 = np.array([R_D, 0.0, 1.01 * W_D, 0.0])

    def energy(y):
        return 0.5 * y[1] ** 2 + 0.5 * (y[0] * y[2]) ** 2 - MU_MARS_M3_S2 / y[0]

    def momentum(y):
        return y[0] ** 2 * y[2]

    f = partial(planar_rhs, mass_kg=MASS_KG)
    t_eval = np.linspace(0.0, 10 * SOL_S, 400)
    sol = propagate(f, x0, (0.0, 10 * SOL_S), lambda t: np.zeros(2), t_eval=t_eval)
    assert np.ptp(sol.y[0]) > 0.03 * R_D  # the orbit is genuinely eccentric
    assert np.max(np.abs(energy(sol.y) / energy(x0) - 1.0)) < 1e-9
    assert np.max(np.abs(momentum(sol.y) / momentum(x0) - 1.0)) < 1e-9


@pytest.mark.parametrize(
    ("with_moons", "include_indirect"), [(False, False), (True, False), (True, True)]
)
def test_planar_jacobians_match_central_differences(with_moons, include_indirect):
    rng = np.random.default_rng(1234)
    x, thrust = _random_states(rng, 120)
    times = rng.uniform(0.0, 10 * SOL_S, 120)
    kwargs = dict(mass_kg=MASS_KG, **MOON_PHASES, include_indirect=include_indirect)
    if with_moons:
        A, B = planar_jacobians_with_moons(times, x, thrust, **kwargs)
    else:
        A, B = planar_jacobians(x, thrust, mass_kg=MASS_KG)
    row_scale = STATE_SCALE * W_D
    worst = 0.0
    for k in range(len(x)):
        if with_moons:
            def fx(xk, k=k):
                return planar_rhs_with_moons(times[k], xk, thrust[k], **kwargs)

            def fu(uk, k=k):
                return planar_rhs_with_moons(times[k], x[k], uk, **kwargs)
        else:
            def fx(xk, k=k):
                return planar_rhs(xk, thrust[k], mass_kg=MASS_KG)

            def fu(uk, k=k):
                return planar_rhs(x[k], uk, mass_kg=MASS_KG)
        A_fd = _central_difference(fx, x[k], 1e-5 * STATE_SCALE)
        B_fd = _central_difference(fu, thrust[k], np.full(2, 1e-4))
        worst = max(worst, _scaled_row_error(A[k], A_fd, row_scale, STATE_SCALE))
        worst = max(worst, _scaled_row_error(B[k], B_fd, row_scale, np.full(2, 0.1)))
    assert worst < 1e-6


@pytest.mark.parametrize("include_indirect", [False, True])
def test_perturbation_enters_jacobians_through_r_and_theta(include_indirect):
    # The real moons change A by < 1e-6 of its rows, below what the test above resolves, so
    # the composition of accel_pert / accel_pert_jac into A is checked with a body 1e6 times
    # heavier than Phobos (μ_b ≈ 1.7 % of Mars), whose gradient rivals ω^2.
    mu_body, r_body, theta_body = 1e6 * MU_PHOBOS_M3_S2, R_DEIMOS_ORBIT_M, 0.4
    rng = np.random.default_rng(5)
    x, thrust = _random_states(rng, 100)
    x[:, 3] = theta_body + rng.uniform(-0.3, 0.3, 100)  # keep the body near: strong gradient
    pert = partial(
        point_mass_perturbation_accel, r_body=r_body, theta_body=theta_body, mu_body=mu_body,
        include_indirect=include_indirect,
    )
    pert_jac = partial(
        point_mass_perturbation_jacobian, r_body=r_body, theta_body=theta_body,
        mu_body=mu_body, include_indirect=include_indirect,
    )
    A, _ = planar_jacobians(
        x, thrust, mass_kg=MASS_KG, accel_pert=pert(x[:, 0], x[:, 3]),
        accel_pert_jac=pert_jac(x[:, 0], x[:, 3]),
    )
    worst = 0.0
    for k in range(len(x)):
        def f(xk, k=k):
            return planar_rhs(xk, thrust[k], mass_kg=MASS_KG, accel_pert=pert(xk[0], xk[3]))

        A_fd = _central_difference(f, x[k], 1e-5 * STATE_SCALE)
        worst = max(worst, _scaled_row_error(A[k], A_fd, STATE_SCALE * W_D, STATE_SCALE))
    assert worst < 1e-6


@pytest.mark.parametrize("include_indirect", [False, True])
def test_moon_perturbation_jacobian_matches_central_differences(include_indirect):
    rng = np.random.default_rng(99)
    n = 150
    r = rng.uniform(0.8 * R_D, 1.1 * R_D, n)  # reaches within ~1000 km of Deimos' orbit
    theta = rng.uniform(0.0, 2 * np.pi, n)
    t = rng.uniform(0.0, 5 * SOL_S, n)
    kwargs = dict(**MOON_PHASES, include_indirect=include_indirect)
    jac = moon_perturbation_jacobian(r, theta, t, **kwargs)
    worst = 0.0
    for k in range(n):
        def accel(q, k=k):
            return moon_perturbation_accel(q[0], q[1], t[k], **kwargs)

        jac_fd = _central_difference(accel, np.array([r[k], theta[k]]), np.array([10.0, 1e-6]))
        # Compare per unit length in both directions: ∂/∂r and (1/r) ∂/∂θ.
        scale = np.array([1.0, 1.0 / r[k]])
        err = np.linalg.norm((jac[k] - jac_fd) * scale) / np.linalg.norm(jac_fd * scale)
        worst = max(worst, err)
    assert worst < 1e-6


@pytest.mark.parametrize(
    ("mu_body", "r_body"),
    [(MU_PHOBOS_M3_S2, R_PHOBOS_ORBIT_M), (MU_DEIMOS_M3_S2, R_DEIMOS_ORBIT_M)],
)
@pytest.mark.parametrize("theta_body", [0.0, 1.9, -2.6])
def test_point_mass_attraction_collinear_magnitude_and_direction(mu_body, r_body, theta_body):
    accel = point_mass_perturbation_accel(R_D, theta_body, r_body, theta_body, mu_body)
    distance = abs(R_D - r_body)
    toward_moon = np.sign(r_body - R_D)  # +e_r if the moon is farther out than the satellite
    assert accel[0] == pytest.approx(toward_moon * mu_body / distance**2, rel=1e-12)
    assert abs(accel[1]) < 1e-12 * abs(accel[0])
    # The indirect term adds Mars' acceleration toward the moon, reversed: -μ_p/r_p^2 e_r here.
    with_indirect = point_mass_perturbation_accel(
        R_D, theta_body, r_body, theta_body, mu_body, include_indirect=True
    )
    assert with_indirect[0] - accel[0] == pytest.approx(-mu_body / r_body**2, rel=1e-9)


def test_point_mass_tangential_component_leads_toward_moon():
    # A moon slightly ahead (prograde) pulls the satellite forward: a_θ > 0.
    accel = point_mass_perturbation_accel(R_D, 0.0, R_DEIMOS_ORBIT_M, 0.05, MU_DEIMOS_M3_S2)
    assert accel[1] > 0.0


def test_indirect_term_makes_tidal_acceleration_vanish_at_mars_centre():
    accel = point_mass_perturbation_accel(
        0.0, 0.4, R_PHOBOS_ORBIT_M, 1.3, MU_PHOBOS_M3_S2, include_indirect=True
    )
    np.testing.assert_allclose(accel, 0.0, atol=1e-24)
    direct = point_mass_perturbation_accel(0.0, 0.4, R_PHOBOS_ORBIT_M, 1.3, MU_PHOBOS_M3_S2)
    assert np.linalg.norm(direct) == pytest.approx(MU_PHOBOS_M3_S2 / R_PHOBOS_ORBIT_M**2)


def test_moon_angles_mean_motion():
    t = np.array([0.0, 1000.0])
    phobos, deimos = moon_angles(t, 0.2, -1.0)
    n_phobos = np.sqrt(MU_MARS_M3_S2 / R_PHOBOS_ORBIT_M**3)
    n_deimos = np.sqrt(MU_MARS_M3_S2 / R_DEIMOS_ORBIT_M**3)
    np.testing.assert_allclose(phobos, 0.2 + n_phobos * t, rtol=1e-15)
    np.testing.assert_allclose(deimos, -1.0 + n_deimos * t, rtol=1e-15)
    # Periods on the thesis' periapsis radii: 7.48 h and 30.30 h.
    assert 2 * np.pi / n_phobos / 3600 == pytest.approx(7.484, abs=1e-3)
    assert 2 * np.pi / n_deimos / 3600 == pytest.approx(30.296, abs=1e-3)


@pytest.mark.parametrize("batch_shape", [(7,), (3, 5)])
def test_batched_equals_looped(batch_shape):
    rng = np.random.default_rng(7)
    n = int(np.prod(batch_shape))
    x, thrust = _random_states(rng, n)
    x, thrust = x.reshape(*batch_shape, 4), thrust.reshape(*batch_shape, 2)
    mass = rng.uniform(50.0, 150.0, batch_shape)
    t = 1234.5
    kwargs = dict(**MOON_PHASES)
    f = planar_rhs_with_moons(t, x, thrust, mass_kg=mass, **kwargs)
    A, B = planar_jacobians_with_moons(t, x, thrust, mass_kg=mass, **kwargs)
    assert f.shape == (*batch_shape, 4)
    assert A.shape == (*batch_shape, 4, 4)
    assert B.shape == (*batch_shape, 4, 2)
    for idx in np.ndindex(*batch_shape):
        f_k = planar_rhs_with_moons(t, x[idx], thrust[idx], mass_kg=mass[idx], **kwargs)
        A_k, B_k = planar_jacobians_with_moons(t, x[idx], thrust[idx], mass_kg=mass[idx], **kwargs)
        np.testing.assert_array_equal(f[idx], f_k)
        np.testing.assert_array_equal(A[idx], A_k)
        np.testing.assert_array_equal(B[idx], B_k)


def test_reduced_model_is_unperturbed_planar_model_without_theta():
    rng = np.random.default_rng(3)
    x, thrust = _random_states(rng, 10)
    np.testing.assert_array_equal(
        reduced_planar_rhs(x[:, :3], thrust, mass_kg=MASS_KG),
        planar_rhs(x, thrust, mass_kg=MASS_KG)[:, :3],
    )


def test_thrust_enters_as_force_over_mass():
    # (6.7): τ_r/m adds to dv/dt, τ_θ/(m r) to dω/dt.
    x = areostationary_state(0.0)
    f0 = planar_rhs(x, np.zeros(2), mass_kg=MASS_KG)
    f1 = planar_rhs(x, np.array([0.1, 0.05]), mass_kg=MASS_KG)
    assert f1[1] - f0[1] == pytest.approx(0.1 / MASS_KG, rel=1e-9)
    assert f1[2] - f0[2] == pytest.approx(0.05 / (MASS_KG * R_D), rel=1e-12)


@pytest.mark.parametrize("n_satellites", [2, 3, 10])
def test_chain_incidence_and_link_angles(n_satellites):
    D = chain_incidence_matrix(n_satellites)
    assert D.shape == (n_satellites, n_satellites - 1)
    np.testing.assert_array_equal(D.sum(axis=0), 0.0)  # 1^T D = 0
    links_per_node = np.abs(D).sum(axis=1)
    assert links_per_node[0] == links_per_node[-1] == 1  # ends of the open chain
    np.testing.assert_array_equal(links_per_node[1:-1], 2)
    assert np.linalg.matrix_rank(D.T) == n_satellites - 1  # nullity(D^T) = 1
    rng = np.random.default_rng(n_satellites)
    theta = rng.uniform(-3.0, 3.0, (4, n_satellites))
    np.testing.assert_allclose(link_angles(theta), theta @ D, rtol=0, atol=1e-15)
    np.testing.assert_allclose(link_angles(theta)[:, 0], theta[:, 0] - theta[:, 1])


def test_equal_spacing_is_link_equilibrium():
    # Satellite i leads i+1 by 2π/N (links point along the orbit): θ^rel = θ_d^rel, (6.34).
    n = 10
    theta = -2 * np.pi / n * np.arange(n)
    np.testing.assert_allclose(link_angles(theta), 2 * np.pi / n, rtol=1e-14)


def test_invalid_inputs_raise():
    with pytest.raises(ValueError, match="last axis 4"):
        planar_rhs(np.zeros(3), np.zeros(2), mass_kg=MASS_KG)
    with pytest.raises(ValueError, match="n_satellites"):
        chain_incidence_matrix(1)


# --- Fused chain kernels (planar_chain) against the batched reference kernels -------------


def _reference_rk4(x, thrust, accel_pert, step_s, n_substeps):
    """RK4 of the batched planar_rhs with held thrust and perturbation, (N, 4) layout."""
    h = step_s / n_substeps
    f = partial(planar_rhs, thrust_N=thrust, mass_kg=MASS_KG, accel_pert=accel_pert)
    for _ in range(n_substeps):
        k1 = f(x)
        k2 = f(x + (0.5 * h) * k1)
        k3 = f(x + (0.5 * h) * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return x


@pytest.mark.parametrize("include_indirect", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fused_moon_force_equals_batched_kernel(seed, include_indirect):
    rng = np.random.default_rng(seed)
    x, _ = _random_states(rng, 10)
    t = rng.uniform(0.0, 355 * SOL_S)
    phases = rng.uniform(0.0, 2 * np.pi, 2)
    reference = moon_perturbation_accel(
        x[:, 0], x[:, 3], t, theta0_phobos_rad=phases[0], theta0_deimos_rad=phases[1],
        include_indirect=include_indirect)
    accel_r, accel_t = moon_accel_columns(x[:, 0], x[:, 3], t, phases,
                                          include_indirect=include_indirect)
    fused = np.column_stack([accel_r, accel_t])
    # relative to the size of the force: components can cancel between the two moons
    assert np.abs(fused - reference).max() <= 1e-13 * np.abs(reference).max()


@pytest.mark.parametrize("seed", [0, 1])
def test_fused_rhs_and_rk4_step_equal_batched_reference(seed):
    rng = np.random.default_rng(seed)
    x, thrust = _random_states(rng, 10)
    t = rng.uniform(0.0, 100 * SOL_S)
    phases = rng.uniform(0.0, 2 * np.pi, 2)
    pert = moon_perturbation_accel(x[:, 0], x[:, 3], t, theta0_phobos_rad=phases[0],
                                   theta0_deimos_rad=phases[1])
    reference = planar_rhs(x, thrust, mass_kg=MASS_KG, accel_pert=pert)
    accel_r = thrust[:, 0] / MASS_KG + pert[:, 0]
    accel_t = thrust[:, 1] / MASS_KG + pert[:, 1]
    fused = planar_rhs_columns(np.ascontiguousarray(x.T), accel_r, accel_t).T
    np.testing.assert_allclose(fused, reference, rtol=1e-13, atol=0)

    def rhs(columns, time_s, out):
        return planar_rhs_columns(columns, accel_r, accel_t, out=out)

    for n_substeps in (1, 3):
        stepped = rk4_columns(rhs, np.ascontiguousarray(x.T), t, 600.0, n_substeps).T
        expected = _reference_rk4(x, thrust, pert, 600.0, n_substeps)
        np.testing.assert_allclose(stepped, expected, rtol=1e-13, atol=0)


@pytest.mark.parametrize("include_indirect", [False, True])
def test_scalar_moon_force_equals_batched_kernel(include_indirect):
    rng = np.random.default_rng(4)
    x, _ = _random_states(rng, 12)
    t, phases = 3.3e6, [1.9, -0.4]
    reference = moon_perturbation_accel(
        x[:, 0], x[:, 3], t, theta0_phobos_rad=phases[0], theta0_deimos_rad=phases[1],
        include_indirect=include_indirect)
    scalar = np.array(moon_accel_scalar(x[:, 0].tolist(), x[:, 3].tolist(), t, phases,
                                        include_indirect=include_indirect))
    assert np.abs(scalar - reference).max() <= 1e-13 * np.abs(reference).max()


@pytest.mark.parametrize("n_substeps", [1, 4])
def test_scalar_rk4_equals_column_rk4_bit_for_bit(n_substeps):
    """Same IEEE operations in the same order: the float loop and the numpy columns agree
    exactly, and both agree with the batched reference to round-off."""
    rng = np.random.default_rng(8)
    x, thrust = _random_states(rng, 10)
    accel_r, accel_t = thrust[:, 0] / MASS_KG, thrust[:, 1] / MASS_KG

    def rhs(columns, time_s, out):
        return planar_rhs_columns(columns, accel_r, accel_t, out=out)

    columns = rk4_columns(rhs, np.ascontiguousarray(x.T), 0.0, 600.0, n_substeps).T
    scalar = np.array([rk4_held_scalar(row, a_r, a_t, 600.0, n_substeps)
                       for row, a_r, a_t in zip(x.tolist(), accel_r, accel_t)])
    np.testing.assert_array_equal(scalar, columns)
    np.testing.assert_allclose(scalar, _reference_rk4(x, thrust, None, 600.0, n_substeps),
                               rtol=1e-13, atol=0)

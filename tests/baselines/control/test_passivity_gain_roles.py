"""Each gain of the passivity controller does the job the thesis gives it (Ch. 6, Sec. 6.4-6.6).

Substituting (6.10) into the plant (6.8) makes every loop of one satellite linear (the law
cancels μ/r^2 - r ω^2 and 2 v ω with the satellite's own state), so the closed loop has a
closed form to compare the simulated one with:

- radial loop (6.11a)-(6.11b), (6.19): r̈_e + (k_v/m) ṙ_e + (k_r/m) r_e = 0 (the printed
  (6.11b) drops the 1/m of (6.10a); ``baselines.control.passivity.law`` keeps it), poles
  s² + (k_v/m) s + k_r/m = 0: natural frequency sqrt(k_r/m), decay rate k_v/(2m);
- rate loop (6.11c) with u = 0: δω̇ = -(k_ω/r_d) δω, decay rate k_ω/r_d;
- spacing loop (6.11c), (6.12)-(6.14), (6.34) at a constant k_c: for each eigenpair (λ_j, φ_j)
  of the chain's D^T D (6.9), ë_j + (k_ω/r_d) ė_j + (λ_j/k_c) e_j = 0.

The simulations run the production kernels (``simulate_areostationary``, the fused closed loop
in floats and in columns) with moons off and no axis at its thrust bound, where these forms are
exact up to the integrator: classical RK4 with step h maps x_k -> R(A h) x_k with
R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, so the simulated loop is compared with R(A h) of the
linear closed loop at 1e-6, and with the continuous poles at the RK4 truncation error (stated
per test). A gain multiplied by 10, or by 1.1, fails these tests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.control.passivity.closed_loop import closed_loop_rhs, closed_loop_step_scalar
from baselines.control.passivity.law import THESIS_GAINS, PassivityGains
from baselines.control.passivity.sim import simulate_areostationary
from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar_chain import rk4_columns
from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

#: Thesis Sec. 6.6 gains, as printed: k_r = 1e-5, k_v = 1e-4, k_ω = 1e4 (text before (6.35));
#: k_c(t) of (6.35) with k̄_c = 1e11, k̲_c = 1e9, c = 30, t_f = 355 sols (Sec. 6.5-6.6).
THESIS_SEC_6_6 = {"k_r": 1e-5, "k_v": 1e-4, "k_omega": 1e4, "k_c_initial": 1e11,
                  "k_c_final": 1e9, "c_decay": 30.0, "formation_time_s": 355.0 * SOL_S}
#: Sec. 6.5: m = 100 kg, τ_max = 100 mN per axis, r_d = 20 428.2 km.
MASS_KG, THRUST_MAX_N, RADIUS_DESIRED_M = 100.0, 0.1, 20_428.2e3


def _rk4_factor(z):
    """R(z) of classical RK4: one step of x' = λ x with z = λ h maps x to R(z) x."""
    return 1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0


def _rk4_poles(a_matrix: np.ndarray, step_s: float) -> np.ndarray:
    """Continuous-time poles equivalent to RK4 on x' = A x: log(eig R(A h)) / h."""
    ah = a_matrix * step_s
    eye = np.eye(a_matrix.shape[0])
    propagator = eye + ah + ah @ ah / 2.0 + ah @ ah @ ah / 6.0 + ah @ ah @ ah @ ah / 24.0
    return np.log(np.linalg.eigvals(propagator).astype(complex)) / step_s


def _sorted(poles: np.ndarray) -> np.ndarray:
    return poles[np.argsort(poles.imag)]


@pytest.mark.parametrize("name", sorted(THESIS_SEC_6_6))
def test_default_gains_are_the_thesis_sec_6_6_values(name):
    assert getattr(THESIS_GAINS, name) == THESIS_SEC_6_6[name]
    assert getattr(PassivityGains(), name) == THESIS_SEC_6_6[name]


def test_plant_defaults_are_the_thesis_sec_6_5_values():
    params = AreostationaryParams()
    assert (params.mass_kg, params.thrust_max_N, params.radius_desired_m) == \
        (MASS_KG, THRUST_MAX_N, RADIUS_DESIRED_M)
    assert params.n_satellites == 10


def _two_satellite_params() -> AreostationaryParams:
    return AreostationaryParams(n_satellites=2, moons=False)


def _step_floats(params, gains, rows, n_steps):
    """``closed_loop_step_scalar`` n times; the states at every step (K + 1, N, 4)."""
    out = [rows]
    for k in range(n_steps):
        rows, _ = closed_loop_step_scalar(params, gains, rows, k * params.control_step_s, None)
        out.append(rows)
    return np.array(out)


def _step_columns(params, gains, rows, n_steps):
    """``closed_loop_rhs`` + ``rk4_columns`` n times, as ``simulate_areostationary``'s column
    path; the states at every step (K + 1, N, 4)."""
    rhs, _ = closed_loop_rhs(params, gains, np.zeros(2))
    columns = np.array(rows, dtype=np.float64).T
    out = [columns.T.copy()]
    for k in range(n_steps):
        columns = rk4_columns(rhs, columns, k * params.control_step_s, params.control_step_s,
                              params.n_substeps)
        out.append(columns.T.copy())
    return np.array(out)


STEPPERS = {"floats": _step_floats, "columns": _step_columns}


def _radial_history_simulated(gains):
    """``simulate_areostationary`` from the Sec. 6.5 deployment (r_i(0) = r_d - 200 ± 100 m),
    N = 2 (its float path), moons off: the states at every step (K + 1, N, 4)."""
    result = simulate_areostationary(n=2, sols=8.0, moons=False, gains=gains,
                                     history_stride=1)
    assert result["max_thrust_per_axis_N"][0] < THRUST_MAX_N  # the radial axis never clipped
    return result["history"]["states"]


def _radial_history_columns(gains):
    """The column-form closed loop (``simulate_areostationary``'s path for long chains) from
    radial errors of -200 m and +150 m at the desired rate and spacing, 8 sols."""
    params = AreostationaryParams(n_satellites=2, moons=False)
    rows = [[RADIUS_DESIRED_M - 200.0, 0.0, params.omega_desired_rad_s, math.pi],
            [RADIUS_DESIRED_M + 150.0, 0.0, params.omega_desired_rad_s, 0.0]]
    return _step_columns(params, gains, rows, int(8.0 * SOL_S / params.control_step_s))


@pytest.mark.parametrize("path", ["simulated", "columns"])
@pytest.mark.parametrize("scale", [None, 1.1, 10.0])
def test_radial_loop_has_the_poles_of_6_19_from_k_r_and_k_v(path, scale):
    """The radial errors under the default gains (scale None), and with k_r and k_v scaled
    together (same damping ratio, other frequency), of both satellites follow x_{k+1} = Φ x_k
    with Φ fitted by least squares, whose poles are those of (6.19) with 1/m,
    s² + (k_v/m) s + k_r/m = 0.

    Measured at the defaults: fitted against RK4's R(A h) to 5e-13 (frequency) and 3.5e-11
    (decay rate), compared at 1e-10 and 1e-9; against the continuous poles, frequency -1.1e-5
    and decay rate +1.0e-3 (RK4's numerical damping at ω_n h = 0.19, (ω_n h)^6/144 per step),
    compared at 1e-4 and 3e-3."""
    gains = THESIS_GAINS if scale is None else PassivityGains(k_r=THESIS_GAINS.k_r * scale,
                                                               k_v=THESIS_GAINS.k_v * scale)
    history = _radial_history_simulated if path == "simulated" else _radial_history_columns
    states = history(None if path == "simulated" and scale is None else gains)
    step = AreostationaryParams().control_step_s
    x = np.stack([states[..., 0] - RADIUS_DESIRED_M, states[..., 1]], axis=-1)  # (K, N, 2)
    assert np.abs(x[0, :, 0]).min() > 50.0  # a radial error to decay
    before, after = np.concatenate(x[:-1]), np.concatenate(x[1:])
    phi = np.linalg.lstsq(before, after, rcond=None)[0].T
    fitted = _sorted(np.log(np.linalg.eigvals(phi).astype(complex)) / step)

    k_r = THESIS_SEC_6_6["k_r"] * (scale or 1.0)
    k_v = THESIS_SEC_6_6["k_v"] * (scale or 1.0)
    radial = np.array([[0.0, 1.0], [-k_r / MASS_KG, -k_v / MASS_KG]])
    np.testing.assert_allclose(fitted.imag, _sorted(_rk4_poles(radial, step)).imag, rtol=1e-10)
    np.testing.assert_allclose(fitted.real, _sorted(_rk4_poles(radial, step)).real, rtol=1e-9)
    if scale is not None:  # RK4's own error grows as (ω_n h)^4: compared with R(A h) only
        return
    natural_frequency = math.sqrt(k_r / MASS_KG)
    damping_ratio = k_v / (2.0 * math.sqrt(k_r * MASS_KG))  # 1.58e-3 at the thesis' gains
    assert np.abs(fitted).mean() == pytest.approx(natural_frequency, rel=1e-4)
    assert -fitted.real.mean() / np.abs(fitted).mean() == pytest.approx(damping_ratio,
                                                                         rel=3e-3)


@pytest.mark.parametrize("stepper", sorted(STEPPERS))
@pytest.mark.parametrize("k_omega_scale", [1.0, 1.1])
def test_rate_loop_decays_at_k_omega_over_r_d(stepper, k_omega_scale):
    """Both satellites on r_d at the desired spacing with the same rate error δω(0) = 5e-8
    rad/s (u = 0 throughout, tangential command m k_ω δω = 50 mN, unclipped): (6.11c) gives
    δω(t) = δω(0) exp(-k_ω t / r_d). The fitted per-step ratio is RK4's R(-k_ω h / r_d) to
    7e-10; against the continuous rate the difference is RK4's (k_ω h/r_d)^4/120, 8e-5."""
    params = _two_satellite_params()
    gains = PassivityGains(k_omega=THESIS_GAINS.k_omega * k_omega_scale)
    omega_d, step = params.omega_desired_rad_s, params.control_step_s
    rows = [[RADIUS_DESIRED_M, 0.0, omega_d + 5e-8, math.pi],
            [RADIUS_DESIRED_M, 0.0, omega_d + 5e-8, 0.0]]
    states = STEPPERS[stepper](params, gains, rows, 30)
    rate_err = states[:, :, 2] - omega_d
    ratios = rate_err[1:] / rate_err[:-1]
    decay = THESIS_SEC_6_6["k_omega"] * k_omega_scale / RADIUS_DESIRED_M
    np.testing.assert_allclose(ratios, _rk4_factor(-decay * step), rtol=5e-9)
    fitted_rate = -np.log(ratios).mean() / step
    assert fitted_rate == pytest.approx(decay, rel=2e-4)
    np.testing.assert_allclose(states[:, :, 0], RADIUS_DESIRED_M, rtol=0, atol=1e-6)


@pytest.mark.parametrize(("stepper", "n", "k_c"), [("floats", 2, 1e9), ("floats", 2, 2e9),
                                                   ("columns", 2, 1e9), ("columns", 4, 1e9)])
def test_spacing_mode_decays_with_the_poles_set_by_k_c(stepper, n, k_c):
    """On r_d at the desired rate, the link errors started along the slowest eigenvector φ_1
    of D^T D (amplitude 0.05 rad), with k_c held constant (k̄_c = k̲_c): e(t) = φ_1 (c_1 e^{s_1
    t} + c_2 e^{s_2 t}), s_1,2 the roots of s² + (k_ω/r_d) s + λ_1/k_c, ė(0) = 0. The slow
    pole s_1 ≈ -λ_1 r_d/(k_ω k_c) is the spacing time constant (2.7 sols at N = 2, k_c = 1e9).
    Measured: the simulated errors match the closed form to 8.3e-6 of the amplitude (RK4 on
    the fast pole, k_ω h/r_d = 0.29), compared at 2e-5; the fitted slow pole to 1e-12,
    compared at 1e-8; the singular-perturbation estimate to 0.85 %, compared at 2 %."""
    params = AreostationaryParams(n_satellites=n, moons=False)
    gains = PassivityGains(k_c_initial=k_c, k_c_final=k_c)
    omega_d, theta_d = params.omega_desired_rad_s, params.spacing_desired_rad
    incidence = params.incidence_matrix()
    lam, vectors = np.linalg.eigh(incidence.T @ incidence)
    lam_1, phi_1 = lam[0], vectors[:, 0]
    assert lam_1 == pytest.approx(2.0 - 2.0 * math.cos(math.pi / n), rel=1e-12)
    amplitude = 0.05
    link_angles = theta_d + amplitude * phi_1
    theta = np.concatenate([[0.0], -np.cumsum(link_angles)])
    rows = [[RADIUS_DESIRED_M, 0.0, omega_d, float(angle)] for angle in theta]
    a = THESIS_SEC_6_6["k_omega"] / RADIUS_DESIRED_M
    s_slow, s_fast = sorted(np.roots([1.0, a, lam_1 / k_c]).real, reverse=True)
    n_steps = int(3.0 / -s_slow / params.control_step_s)  # three slow time constants
    states = STEPPERS[stepper](params, gains, rows, n_steps)
    errors = -np.diff(states[:, :, 3], axis=1) - theta_d  # e_l = θ_l - θ_{l+1} - θ_d
    t = np.arange(n_steps + 1) * params.control_step_s
    c_slow = amplitude * s_fast / (s_fast - s_slow)
    c_fast = amplitude - c_slow
    expected = np.outer(c_slow * np.exp(s_slow * t) + c_fast * np.exp(s_fast * t), phi_1)
    np.testing.assert_allclose(errors, expected, rtol=0, atol=2e-5 * amplitude)
    tail = t > 20.0 / a  # the fast pole gone
    projected = errors[tail] @ phi_1
    fitted_slow = np.polyfit(t[tail], np.log(projected), 1)[0]
    assert fitted_slow == pytest.approx(s_slow, rel=1e-8)
    assert s_slow == pytest.approx(-lam_1 * RADIUS_DESIRED_M
                                   / (THESIS_SEC_6_6["k_omega"] * k_c), rel=0.02)

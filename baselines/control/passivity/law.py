"""Distributed passivity-based formation and station-keeping control law (thesis Ch. 6).

Each satellite applies the internal feedback laws (6.10) with the coordination input (6.14),
built from the link outputs (6.34) of its own links only, and the decreasing coordination gain
(6.35)-(6.36); gains of Sec. 6.6, scaled to the constellation size by
``gains_for_constellation`` (the thesis' values at N = 10). The law is written once,
vectorised over agents, on the local observation layout of
``sc_envs.envs.areostationary_phasing.core``: row i of the input produces row i of the
output, so the per-agent and the team-level policies of ``baselines.policies.passivity`` are
the same computation.

Notation:
    r, v, ω                 own radius [m], radial speed [m/s], angular rate [rad/s]
    r_d, ω_d                areostationary radius [m] and rate sqrt(μ/r_d^3) [rad/s]
    e_ahead, e_behind       spacing errors θ_{i-1} - θ_i - θ_d and θ_i - θ_{i+1} - θ_d of
                            the satellite's links [rad]; h_l(θ_l^rel) = e_l, (6.34)
    u_i = -Σ_l D_il h_l     coordination input (6.14) = e_ahead - e_behind for the chain (6.9)
    k_r [N/m], k_v [N s/m]  radial gains of (6.10a) as printed (not multiplied by m, so the
                            closed loop (6.11b) reads -(k_v/m) v - (k_r/m)(r - r_d))
    k_ω [m/s per rad]       rate gain of (6.10b); (6.11c) then has -k_ω (ω - ω_d) / r
    k_c(t) [s^2 per rad]    coordination gain (6.35), decreasing from k̄_c to k̲_c, rate c/t_f
    λ_1(N)                  slowest eigenvalue 2 - 2 cos(π/N) of the chain's D^T D
    V                       storage function (6.26), V = Σ k_c/2 (ω_i - ω_d)^2 + Σ T_l with
                            T_l = (θ_l^rel - θ_d)^2 / 2 from (6.24) and (6.34)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sc_envs.constants import SOL_S
from sc_envs.envs.areostationary_phasing.core import (
    OBS_HAS_AHEAD,
    OBS_HAS_BEHIND,
    OBS_RADIAL_SPEED,
    OBS_RADIUS_ERROR,
    OBS_RATE_ERROR,
    OBS_SPACING_AHEAD,
    OBS_SPACING_BEHIND,
    OBS_TIME_FRACTION,
    AreostationaryParams,
    spacing_errors,
)

__all__ = [
    "REFERENCE_N_SATELLITES",
    "SAMPLED_DATA_GAINS",
    "THESIS_GAINS",
    "PassivityGains",
    "chain_slowest_eigenvalue",
    "coordination_gain",
    "gains_for_constellation",
    "slowest_mode_amplitude_rad",
    "storage_function",
    "storage_rate",
    "thrust_from_observation",
    "thrust_from_states",
]


@dataclass(frozen=True)
class PassivityGains:
    """Gains of (6.10), (6.35); defaults are the thesis' Sec. 6.6 values (N = 10).

    Attributes:
        k_r: radial position gain [N/m]; k_v: radial speed gain [N s/m]; k_omega: rate gain
        [m/s per rad]; k_c_initial, k_c_final: k̄_c >= k̲_c > 0 [s^2 per rad], condition
        (6.20); c_decay: c > 0; formation_time_s: t_f of (6.35) [s] (thesis: 355 sols).
    """

    k_r: float = 1.0e-5
    k_v: float = 1.0e-4
    k_omega: float = 1.0e4
    k_c_initial: float = 1.0e11
    k_c_final: float = 1.0e9
    c_decay: float = 30.0
    formation_time_s: float = 355.0 * SOL_S

    def __post_init__(self) -> None:
        for name in ("k_r", "k_v", "k_omega", "k_c_initial", "k_c_final", "c_decay",
                     "formation_time_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number) \
                    or not (math.isfinite(value) and value > 0):
                raise ValueError(f"PassivityGains.{name} must be a positive number, "
                                 f"got {value!r}")
        if not self.k_c_initial >= self.k_c_final:
            raise ValueError(
                f"PassivityGains: k_c_initial ({self.k_c_initial!r}) must be >= k_c_final "
                f"({self.k_c_final!r}), condition (6.20)"
            )


#: Sec. 6.6 gains, for the continuous-time closed loop the thesis simulates (N = 10).
THESIS_GAINS = PassivityGains()
#: Sec. 6.6 gains with k_v raised for a zero-order-hold implementation at h = 600 s. Holding
#: the thrust delays the radial feedback by about h/2, which removes damping of about
#: (k_r + 3 m ω_d^2) h / 2 = 3.5e-3 N s/m from the radial loop (6.19); the thesis'
#: k_v = 1e-4 N s/m is far below that and the sampled loop diverges within a few sols.
#: k_v = 0.05 N s/m gives (6.19) a damping ratio of 0.79 and leaves k_r, k_ω and k_c as printed.
SAMPLED_DATA_GAINS = replace(THESIS_GAINS, k_v=5.0e-2)
#: The constellation size the Sec. 6.6 gains were chosen for.
REFERENCE_N_SATELLITES = 10


def chain_slowest_eigenvalue(n_satellites: int) -> float:
    """λ_1 = 2 - 2 cos(π/N), the smallest eigenvalue of D^T D for the chain (6.9).

    D^T D is the (N-1) x (N-1) tridiagonal matrix [-1, 2, -1] (the path graph's edge
    Laplacian), with eigenvalues λ_j = 2 - 2 cos(jπ/N), j = 1..N-1, and sine eigenvectors.
    """
    return 2.0 - 2.0 * math.cos(math.pi / n_satellites)


def slowest_mode_amplitude_rad(n_satellites: int) -> float:
    """A(N): the slowest mode's share of the Sec. 6.5 initial error, on its worst link [rad].

    A batch deployment (all θ_i within ±5 mrad) starts every link at e_l(0) = -θ_d,
    θ_d = 2π/N. Projected on the unit eigenvector φ_1(l) = sqrt(2/N) sin(πl/N) of D^T D,
    the amplitude is θ_d sqrt(2/N) Σ_l sin(πl/N) = θ_d sqrt(2/N) cot(π/(2N)); on the link
    where φ_1 is largest (l = ⌊N/2⌋) that gives A = θ_d (2/N) cot(π/(2N)) sin(π⌊N/2⌋/N).
    """
    n = n_satellites
    theta_d = 2.0 * math.pi / n
    return theta_d * (2.0 / n) / math.tan(math.pi / (2 * n)) * math.sin(math.pi * (n // 2) / n)


def _floor_scale(n_satellites: int, tolerance_rad: float) -> float:
    """λ_1(N) / ln(A(N)/ε): inversely proportional to the floor gain that brings the slowest
    mode from A(N) to the tolerance ε in a fixed time (at least one time constant)."""
    decay_count = max(math.log(slowest_mode_amplitude_rad(n_satellites) / tolerance_rad), 1.0)
    return chain_slowest_eigenvalue(n_satellites) / decay_count


def gains_for_constellation(
    n_satellites: int, base: PassivityGains = THESIS_GAINS, *,
    spacing_tolerance_rad: float = math.radians(0.5),
) -> PassivityGains:
    """The coordination gain (6.35) for a chain of N satellites; ``base`` itself at N = 10.

    The thesis chose k̄_c = 1e11, k̲_c = 1e9 s^2/rad and c = 30 for N = 10 (Sec. 6.6). Those
    values do not carry over: for N <= 8 the commanded radial thrust crosses the 100 mN
    bound while k_c(t) decays, the clipped radial axis can no longer cancel the centripetal
    excess, and r - r_d grows with the unstable pole ~sqrt(3) ω_d of the rate-held orbit;
    for N >= 12 the slowest spacing mode is too slow to reach 0.5 deg within 355 sols. The
    rule below keeps the thesis' thrust margins and formation time invariant in N, and
    leaves k_r, k_v, k_ω (per-satellite loops) and c, t_f unchanged.

    Derivation (a singular-perturbation reduction of the closed loop (6.11), (6.13)):

    * The rate loop (6.11c) has the time constant r_d/k_ω ~ 2e3 s, short against the
      coordination, so ω_i - ω_d ~ r_d u_i/(k_ω k_c), and with (6.13a) the link errors obey
      de/dt = -g(t) D^T D e with g = r_d/(k_ω k_c(t)). In the eigenvectors of D^T D the modes
      decay as exp(-λ_j ∫g dt), the slowest at λ_1(N) = 2 - 2 cos(π/N).
    * Holding r = r_d while ω ≠ ω_d, (6.10a) commands τ_r,i ~ -2 m r_d ω_d (ω_i - ω_d)
      = -(2 m ω_d r_d^2/k_ω) u_i/k_c, and (6.10b) carries m r_i u_i/k_c: the per-axis thrust
      bound is a bound on |u_i|/k_c(t).
    * Initial gain, from the thrust bound at t = 0: the Sec. 6.5 deployment starts every
      link at e_l = -θ_d, so the chain's ends see |u_i(0)| = θ_d = 2π/N. k̄_c(N) =
      k̄_c^base θ_d(N)/θ_d(10) = k̄_c^base 10/N keeps both coordination terms at t = 0 at the
      fraction of τ_max they have at N = 10 (3.7 mN radial, 6.4 mN tangential for 100 kg).
    * Final gain, from the formation time: after the decay of (6.35) the slowest mode needs
      ln(A(N)/ε) time constants k_ω k̲_c/(r_d λ_1) to fall from its initial amplitude A(N)
      (``slowest_mode_amplitude_rad``) to the tolerance ε. Equal duration at every N:
      k̲_c(N) = k̲_c^base [λ_1(N)/ln(A(N)/ε)] / [λ_1(10)/ln(A(10)/ε)], i.e. k̲_c ∝ 1/N^2 for
      large N (the count is floored at one time constant where A <= e ε).
    * The decay (c, t_f) is kept: along it the end satellites' |u| falls like
      θ_d/sqrt(π ∫g dt) (diffusion of a uniform error on a chain with fixed ends), so the
      peak radial command is ~ 2 m ω_d r_d θ_d sqrt(c g(k̲_c)/(π κ t_f)), κ = O(1) (2.5 fits
      N = 10). With the floor above, θ_d^2 g(k̲_c) ∝ ln(A/ε) θ_d^2/λ_1 ~ 4 ln(A/ε), and the
      estimate moves by -20 % to +15 % from its N = 10 value over N = 3..50 (measured:
      79-91 mN for N = 3..20 against 90 mN at N = 10; 62 mN at N = 2).
    * Condition (6.20): (6.35) with k̄_c >= k̲_c > 0 and c > 0 is non-increasing and bounded
      below by k̲_c > 0. The rule gives k̄_c/k̲_c = 100 (10/N) Λ(10)/Λ(N), Λ = λ_1/ln(A/ε),
      which is 32 at N = 2 and grows with N (Λ(N) ~ π^2/(N^2 ln) decreases faster than 1/N),
      so (6.20) holds for every N >= 2 with the thesis' base; ``PassivityGains`` refuses any
      base for which it would not.

    The reduction is an estimate; what it promises (0.5 deg within 355 sols, commanded
    radial thrust under 100 mN) is measured for N = 2..20, seeds 0-2, by
    ``baselines.control.passivity.table`` (295-315 sols, radial command <= 92 mN); N = 30 and 50
    reach the tolerance at 318 and 322 sols (seed 0). The tangential command at t = 0,
    m k_ω |ω_i(0) - ω_d| + m r_d θ_d/k̄_c, is set by the Sec. 6.5 rate spread (up to 105 mN
    with the thesis' k_ω at any N) and is clipped; the radial law does not depend on the
    tangential thrust, so that clip only slows the rate loop (every seed-0 row of the table
    clips it at t = 0 and converges).

    Args:
        n_satellites: N >= 2.
        base: gains at N = 10 (``THESIS_GAINS`` or ``SAMPLED_DATA_GAINS``).
        spacing_tolerance_rad: the formation tolerance ε [rad] (thesis: 0.5 deg).

    Returns:
        ``base`` with k_c_initial and k_c_final scaled (``base`` itself at N = 10).
    """
    if isinstance(n_satellites, bool) or int(n_satellites) != n_satellites \
            or n_satellites < 2:
        raise ValueError(f"gains_for_constellation: n_satellites must be an integer >= 2, "
                         f"got {n_satellites!r}")
    if not (math.isfinite(spacing_tolerance_rad) and spacing_tolerance_rad > 0):
        raise ValueError(f"gains_for_constellation: spacing_tolerance_rad must be positive, "
                         f"got {spacing_tolerance_rad!r}")
    n = int(n_satellites)
    if n == REFERENCE_N_SATELLITES:
        return base
    reference = REFERENCE_N_SATELLITES
    k_c_initial = base.k_c_initial * reference / n
    k_c_final = base.k_c_final * (_floor_scale(n, spacing_tolerance_rad)
                                  / _floor_scale(reference, spacing_tolerance_rad))
    return replace(base, k_c_initial=k_c_initial, k_c_final=k_c_final)


def coordination_gain(t_s, gains: PassivityGains) -> tuple[np.ndarray, np.ndarray]:
    """k_c(t) and its derivative, implements (6.35)-(6.36).

    Args:
        t_s: time since the start of formation [s], scalar or array.
        gains: controller gains.

    Returns:
        (k_c [s^2/rad], dk_c/dt [s/rad]).
    """
    span = gains.k_c_initial - gains.k_c_final
    decay = np.exp(-gains.c_decay * np.asarray(t_s, dtype=np.float64) / gains.formation_time_s)
    return span * decay + gains.k_c_final, -gains.c_decay / gains.formation_time_s * span * decay


def thrust_from_observation(
    observation: np.ndarray, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """Commanded thrust of (6.10) with (6.14), (6.34), (6.35), before saturation.

    Args:
        observation: local observation(s), shape (..., OBS_DIM) in the layout of
            ``sc_envs.envs.areostationary_phasing.core`` (float32 or float64); each row is
            one agent.
        params: the task model (scales, m, μ, r_d, ω_d, episode duration).
        gains: controller gains.

    Returns:
        [τ_r, τ_θ] [N], shape (..., 2); row i depends on row i of ``observation`` only.
    """
    obs = np.asarray(observation, dtype=np.float64)
    radius_err = obs[..., OBS_RADIUS_ERROR] * params.radius_scale_m
    radius = params.radius_desired_m + radius_err
    speed = obs[..., OBS_RADIAL_SPEED] * params.radial_speed_scale_m_s
    rate_err = obs[..., OBS_RATE_ERROR] * params.rate_scale_rad_s
    rate = params.omega_desired_rad_s + rate_err
    t_s = obs[..., OBS_TIME_FRACTION] * params.episode_duration_s
    u = (obs[..., OBS_HAS_AHEAD] * obs[..., OBS_SPACING_AHEAD]
         - obs[..., OBS_HAS_BEHIND] * obs[..., OBS_SPACING_BEHIND])
    k_c, _ = coordination_gain(t_s, gains)
    m = params.mass_kg
    thrust = np.empty((*obs.shape[:-1], 2))
    thrust[..., 0] = (m * (params.mu_m3_s2 / radius**2 - radius * rate**2)
                      - gains.k_v * speed - gains.k_r * radius_err)
    thrust[..., 1] = m * (2.0 * speed * rate - gains.k_omega * rate_err + radius * u / k_c)
    return thrust


def thrust_from_states(
    states: np.ndarray, t_s: float, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """The same law as ``thrust_from_observation`` evaluated on the exact states (float64, no
    observation scaling or clipping), for continuous-time closed-loop simulation.

    Args:
        states: (N, 4) [m, m/s, rad/s, rad] ordered along the chain; t_s: time [s].
        params, gains: task model and gains.

    Returns:
        (N, 2) commanded thrust [N] before saturation.
    """
    radius, speed, rate = states[:, 0], states[:, 1], states[:, 2]
    err = spacing_errors(params, states)
    u = np.zeros(params.n_satellites)
    u[1:] += err
    u[:-1] -= err
    k_c, _ = coordination_gain(t_s, gains)
    m = params.mass_kg
    thrust = np.empty((params.n_satellites, 2))
    thrust[:, 0] = (m * (params.mu_m3_s2 / radius**2 - radius * rate**2) - gains.k_v * speed
                    - gains.k_r * (radius - params.radius_desired_m))
    thrust[:, 1] = m * (2.0 * speed * rate - gains.k_omega * (rate - params.omega_desired_rad_s)
                        + radius * u / k_c)
    return thrust


def storage_function(
    states: np.ndarray, t_s, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """V(t, x, x̄) of (6.26) at the equilibrium ω̄ = ω_d, θ̄^rel = θ_d (6.18) [rad^2].

    Args:
        states: (..., N, 4) [m, m/s, rad/s, rad]; t_s: time [s], broadcast with (...).
        params, gains: task model and gains.

    Returns:
        V, shape (...).
    """
    states = np.asarray(states, dtype=np.float64)
    k_c, _ = coordination_gain(t_s, gains)
    rate_err = states[..., 2] - params.omega_desired_rad_s
    err = spacing_errors(params, states)
    return 0.5 * k_c * np.sum(rate_err**2, axis=-1) + 0.5 * np.sum(err**2, axis=-1)


def storage_rate(
    states: np.ndarray, t_s, params: AreostationaryParams, gains: PassivityGains
) -> np.ndarray:
    """dV/dt along the unsaturated closed loop (6.11), implements (6.30) [rad^2/s]:
    -k_c k_ω Σ (ω_i - ω_d)^2 / r_i + (dk_c/dt)/2 Σ (ω_i - ω_d)^2 <= 0."""
    states = np.asarray(states, dtype=np.float64)
    k_c, k_c_dot = coordination_gain(t_s, gains)
    rate_err_sq = (states[..., 2] - params.omega_desired_rad_s) ** 2
    return (-k_c * gains.k_omega * np.sum(rate_err_sq / states[..., 0], axis=-1)
            + 0.5 * k_c_dot * np.sum(rate_err_sq, axis=-1))

"""Time-varying LQR attitude tracking of a reference gyrostat trajectory, implements App. B.4.

The tracker regulates the deviation δx from a reference {t_k, x̄_k, ū_k} (e.g. an SCP
solution) with the feedback δτ_k = -K_k δx_k of the finite-horizon discrete LQR problem
(B.30)-(B.34), added to the feedforward ū: τ = ū + δτ (Sec. 3.3, "LQR tracker").

The error dynamics (B.27)-(B.29) are discretised exactly along the reference: on each
interval the nominal x̄ is propagated from node k under the interpolated (FOH) reference
torque while the state-transition matrix Φ and the ZOH input matrix Γ = ∫ Φ(t_{k+1}, s) B̂ ds
are integrated with it, by one fixed-step RK4 batched over all K-1 intervals (multiple
shooting). For a constant Â this is the matrix exponential of [[Â, B̂], [0, 0]].

Wheel torques are internal, so the total angular momentum deviation J δω + A_r δρ_r (in
inertial axes) is uncontrollable: the error system always has three uncontrollable modes
on the unit circle. The finite-horizon recursion needs no stabilisability (an infinite-
horizon DARE would), and the momentum weight is kept loose so that the wheels may absorb
the momentum a mismatched inertia demands.

Notation (shapes):
    K            number of nodes; N = K - 1 intervals; n_r wheels; n = 6 + n_r
    x = [q (4), ω (3), ρ_r (n_r)]   gyrostat state (B.44) [-, rad/s, N m s]
    δx = [φ (3), δω (3), δρ_r (n_r)]   error state (B.25): φ = h(q̄^+ ⊗ q) rotation vector
                 [rad], δω = ω - ω̄ [rad/s], δρ_r = ρ_r - ρ̄_r [N m s]
    δu = τ_r - τ̄_r   wheel-torque deviation (B.26) [N m]
    Â(t), B̂(t)   error-dynamics matrices (B.28)-(B.29), (n, n) and (n, n_r)
    A_k, B_k     ZOH discretisation over [t_k, t_{k+1}], (N, n, n) and (N, n, n_r)
    Q, R, α      state and input weights and observation-node scale (B.30)-(B.32)
    𝕂            observation nodes (boolean mask over the K nodes)
    K_k, P_k     gains (N, n_r, n) and cost-to-go matrices (K, n, n) (B.33)-(B.34)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sc_envs.dynamics.attitude import OMEGA_SLICE, RHO_START, gyrostat_jacobians, gyrostat_rhs
from sc_envs.dynamics.integrators import rk4_step
from sc_envs.dynamics.quaternion import (
    error_quaternion,
    error_to_rotation_vector,
    quat_multiply,
    rotation_vector_to_quat,
)
from sc_envs.dynamics.vectors import skew
from sc_envs.spacecraft import THESIS_MISMATCH_INERTIA_KG_M2, AgileImager

__all__ = [
    "THESIS_MISMATCH_INERTIA_KG_M2",
    "TVLQRGains",
    "TVLQRWeights",
    "compose_error_state",
    "design_tvlqr",
    "discretize_error_dynamics",
    "error_jacobians",
    "error_state",
    "feedback_torque",
    "limit_wheel_torque",
    "riccati_gains",
    "thesis_mismatch_inertia",
    "tvlqr_torque",
    "vehicle_with_inertia",
]

def thesis_mismatch_inertia() -> np.ndarray:
    """A fresh copy of the thesis' mismatched inertia J~ of (3.33), shape (3, 3) [kg m^2]."""
    return THESIS_MISMATCH_INERTIA_KG_M2.copy()


def vehicle_with_inertia(vehicle: AgileImager, inertia="nominal") -> AgileImager:
    """The "true" vehicle of a tracking simulation: ``vehicle`` with another inertia.

    Args:
        vehicle: nominal vehicle (the one the reference and the gains were designed for).
        inertia: ``"nominal"`` (returns ``vehicle``), ``"thesis-mismatch"`` (J~ of (3.33)),
            or a (3, 3) symmetric positive-definite matrix [kg m^2].

    Raises:
        ValueError: for an unknown name (or, from ``AgileImager``, a bad matrix).
    """
    if isinstance(inertia, str):
        if inertia == "nominal":
            return vehicle
        if inertia == "thesis-mismatch":
            return vehicle.with_inertia(thesis_mismatch_inertia())
        raise ValueError(
            f"inertia must be 'nominal', 'thesis-mismatch' or a 3x3 matrix, got {inertia!r}"
        )
    return vehicle.with_inertia(inertia)


@dataclass(frozen=True)
class TVLQRWeights:
    """Weights of the tracking cost (B.30)-(B.32), set by Bryson's rule from error scales.

    Q = diag(1/φ_s², 1/δω_s², 1/δρ_s²) and R = I/τ_s²: an error of one scale in one
    component costs as much as a torque deviation of one scale in one wheel. The thesis
    does not state its Q, R or α (Sec. 3.3 only says they can be tuned); these defaults
    are our choice: 0.01 rad attitude error, 0.01 rad/s rate error, the full momentum
    range ρ_max (wheel momentum is held loosely: with a wrong inertia the wheels must leave
    the reference momenta for the body to follow the reference rates), the full torque
    range τ_max, and α = 10 at observation nodes. In a sweep of φ_s and δω_s over
    0.003-0.03 on a 300 s agile reference with the J~ mismatch of (3.33), q_e^max ranged
    0.002-0.014 (0.0044 for the defaults); φ_s = 0.003 with δω_s >= 0.01 drove the wheels
    into torque saturation 20 % of the time and quadrupled the energy, so the defaults keep
    a margin from that regime.

    Attributes:
        attitude_error_scale_rad: φ_s [rad].
        rate_error_scale_rad_s: δω_s [rad/s].
        wheel_momentum_error_scale_Nms: δρ_s [N m s].
        wheel_torque_scale_Nm: τ_s [N m].
        observation_weight_scale: α >= 1 of (B.32) [-].
    """

    attitude_error_scale_rad: float = 0.01
    rate_error_scale_rad_s: float = 0.01
    wheel_momentum_error_scale_Nms: float = 0.8
    wheel_torque_scale_Nm: float = 0.06
    observation_weight_scale: float = 10.0

    def __post_init__(self) -> None:
        for name in ("attitude_error_scale_rad", "rate_error_scale_rad_s",
                     "wheel_momentum_error_scale_Nms", "wheel_torque_scale_Nm"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"TVLQRWeights.{name} must be positive, got {value!r}")
        alpha = self.observation_weight_scale
        if not (np.isfinite(alpha) and alpha >= 1):
            raise ValueError(f"TVLQRWeights.observation_weight_scale must be >= 1, got {alpha!r}")

    def state_weight(self, n_wheels: int) -> np.ndarray:
        """Q, shape (6 + n_wheels, 6 + n_wheels) [1/error unit^2]."""
        scales = np.r_[np.full(3, self.attitude_error_scale_rad),
                       np.full(3, self.rate_error_scale_rad_s),
                       np.full(n_wheels, self.wheel_momentum_error_scale_Nms)]
        return np.diag(scales**-2)

    def input_weight(self, n_wheels: int) -> np.ndarray:
        """R, shape (n_wheels, n_wheels) [1/(N m)^2]."""
        return np.eye(n_wheels) / self.wheel_torque_scale_Nm**2


@dataclass(frozen=True, eq=False)
class TVLQRGains:
    """A time-varying LQR tracking law designed along one reference trajectory.

    Attributes:
        t_s: node times t_k, shape (K,) [s].
        gains: K_k of (B.33), shape (K-1, n_r, n) [N m per error unit]; δτ_k = -K_k δx_k.
        cost_to_go: P_k of (B.34), shape (K, n, n).
        state_transition: A_k, shape (K-1, n, n) [-].
        input_matrix: B_k (ZOH), shape (K-1, n, n_r).
        observation_mask: 𝕂 as a boolean mask, shape (K,).
        weights: the weights used.
    """

    t_s: np.ndarray
    gains: np.ndarray
    cost_to_go: np.ndarray
    state_transition: np.ndarray
    input_matrix: np.ndarray
    observation_mask: np.ndarray
    weights: TVLQRWeights


def error_state(x, x_ref) -> np.ndarray:
    """Error state δx = [φ, ω - ω̄, ρ_r - ρ̄_r] of (B.25), φ = h(q̄^+ ⊗ q).

    Args:
        x, x_ref: actual and reference states, shape (..., 7 + n_r), broadcasting.

    Returns:
        δx, shape (..., 6 + n_r) [rad, rad/s, N m s].
    """
    x, x_ref = np.asarray(x, dtype=np.float64), np.asarray(x_ref, dtype=np.float64)
    phi = error_to_rotation_vector(error_quaternion(x_ref[..., :4], x[..., :4]))
    rest = x[..., 4:] - x_ref[..., 4:]
    lead = np.broadcast_shapes(phi.shape[:-1], rest.shape[:-1])
    return np.concatenate([np.broadcast_to(phi, (*lead, 3)),
                           np.broadcast_to(rest, (*lead, rest.shape[-1]))], axis=-1)


def compose_error_state(x_ref, dx) -> np.ndarray:
    """The state at error δx from x_ref, the inverse of ``error_state``: q = q̄ ⊗ exp(φ).

    Args:
        x_ref: reference states, shape (..., 7 + n_r).
        dx: error states, shape (..., 6 + n_r) [rad, rad/s, N m s].

    Returns:
        x, shape (..., 7 + n_r).
    """
    x_ref, dx = np.asarray(x_ref, dtype=np.float64), np.asarray(dx, dtype=np.float64)
    q = quat_multiply(x_ref[..., :4], rotation_vector_to_quat(dx[..., :3]))
    rest = x_ref[..., 4:] + dx[..., 3:]
    lead = np.broadcast_shapes(q.shape[:-1], rest.shape[:-1])
    return np.concatenate([np.broadcast_to(q, (*lead, 4)),
                           np.broadcast_to(rest, (*lead, rest.shape[-1]))], axis=-1)


def error_jacobians(x_ref, u_ref, vehicle: AgileImager) -> tuple[np.ndarray, np.ndarray]:
    """Error-dynamics matrices Â, B̂ along the reference, implements (B.28)-(B.29).

    φ̇ = -ω̄^× φ + δω (first-order error-quaternion kinematics); the ω and ρ_r rows are the
    gyrostat Jacobians (B.52)-(B.54). Â depends on ω̄ and ρ̄_r only, affinely.

    Args:
        x_ref: reference states, shape (..., 7 + n_r); u_ref: torques, shape (..., n_r) [N m].
        vehicle: the design (nominal) vehicle.

    Returns:
        (Â, B̂), shapes (..., n, n) and (..., n, n_r), n = 6 + n_r.
    """
    A_full, B_full = gyrostat_jacobians(x_ref, u_ref, vehicle)
    n = A_full.shape[-1] - 1
    A_hat = np.zeros((*A_full.shape[:-2], n, n))
    A_hat[..., :3, :3] = -skew(np.asarray(x_ref, dtype=np.float64)[..., OMEGA_SLICE])
    A_hat[..., :3, 3:6] = np.eye(3)
    A_hat[..., 3:, 3:] = A_full[..., OMEGA_SLICE.start:, OMEGA_SLICE.start:]
    B_hat = np.zeros((*B_full.shape[:-2], n, B_full.shape[-1]))
    B_hat[..., 3:, :] = B_full[..., OMEGA_SLICE.start:, :]  # the q rows of B_full are zero
    return A_hat, B_hat


def discretize_error_dynamics(t_s, x_ref, u_ref, vehicle: AgileImager, substeps: int = 10):
    """ZOH discretisation δx_{k+1} = A_k δx_k + B_k δu_k of (B.27) along the reference.

    Each interval integrates, in normalised time s ∈ [0, 1] with Δt_k = t_{k+1} - t_k,
    x̄' = Δt_k f(x̄, ū(s)), Φ' = Δt_k Â Φ, Γ' = Δt_k (Â Γ + B̂), from x̄(0) = x̄_k, Φ(0) = I,
    Γ(0) = 0, with ū linearly interpolated between ū_k and ū_{k+1} (the feedforward the
    simulator applies). All intervals are advanced together by ``substeps`` RK4 steps.
    The RK4 error is O((‖Â‖ Δt / substeps)^4): for the agile imager spinning at
    0.05 rad/s, A_k and B_k match ``scipy.linalg.expm`` of the constant Â to 4e-12 at
    Δt = 1 s and 10 substeps (3e-13 with 20). At K = 601 the whole discretisation takes
    ~0.1 s, about what a loop of 600 ``expm`` calls on a piecewise-constant Â costs.

    Args:
        t_s: node times, shape (K,), increasing [s].
        x_ref: reference states, shape (K, 7 + n_r); u_ref: torques, shape (K, n_r) [N m].
        vehicle: the design vehicle.
        substeps: RK4 steps per interval, >= 1.

    Returns:
        (A_k, B_k), shapes (K-1, n, n) and (K-1, n, n_r).
    """
    t_s, x_ref, u_ref = (np.asarray(a, dtype=np.float64) for a in (t_s, x_ref, u_ref))
    dt = np.diff(t_s)
    if t_s.ndim != 1 or t_s.size < 2 or np.any(dt <= 0):
        raise ValueError("discretize_error_dynamics: t_s must be increasing with >= 2 nodes")
    if x_ref.shape[0] != t_s.size or u_ref.shape[0] != t_s.size:
        raise ValueError(f"discretize_error_dynamics: {t_s.size} times, {x_ref.shape[0]} "
                         f"states and {u_ref.shape[0]} inputs")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"discretize_error_dynamics: substeps must be a positive integer, "
                         f"got {substeps!r}")
    nx, n_r = x_ref.shape[1], u_ref.shape[1]
    n = nx - 1
    n_int = t_s.size - 1
    # Packed state per interval: [x̄ (nx), s (1), Φ (n*n), Γ (n*n_r)]; input: [ū_k, ū_k+1, Δt].
    sizes = np.cumsum([nx, 1, n * n, n * n_r])

    def rhs(z, v):
        x_bar, s = z[:, : sizes[0]], z[:, sizes[0] : sizes[1]]
        phi = z[:, sizes[1] : sizes[2]].reshape(-1, n, n)
        gamma = z[:, sizes[2] :].reshape(-1, n, n_r)
        u0, u1, step = v[:, :n_r], v[:, n_r : 2 * n_r], v[:, 2 * n_r :]
        u = u0 + s * (u1 - u0)
        A_hat, B_hat = error_jacobians(x_bar, u, vehicle)
        out = np.concatenate([
            gyrostat_rhs(x_bar, u, vehicle), np.ones_like(s),
            (A_hat @ phi).reshape(-1, n * n), (A_hat @ gamma + B_hat).reshape(-1, n * n_r),
        ], axis=1)
        return step * out

    z = np.concatenate([x_ref[:-1], np.zeros((n_int, 1)),
                        np.broadcast_to(np.eye(n).ravel(), (n_int, n * n)),
                        np.zeros((n_int, n * n_r))], axis=1)
    v = np.concatenate([u_ref[:-1], u_ref[1:], dt[:, None]], axis=1)
    for _ in range(int(substeps)):
        z = rk4_step(rhs, z, v, 1.0 / substeps)
    return (z[:, sizes[1] : sizes[2]].reshape(-1, n, n),
            z[:, sizes[2] :].reshape(-1, n, n_r))


def riccati_gains(A_d, B_d, Q_nodes, R) -> tuple[np.ndarray, np.ndarray]:
    """Finite-horizon discrete LQR by the backward Riccati recursion, implements (B.33)-(B.34).

    From P_{N} = Q_{N}: K_k = (R + B_k^T P_{k+1} B_k)^{-1} B_k^T P_{k+1} A_k and
    P_k = K_k^T R K_k + (A_k - B_k K_k)^T P_{k+1} (A_k - B_k K_k) + Q_k (Joseph form, which
    keeps P_k symmetric positive semidefinite in floating point). Minimises (B.30) subject
    to (B.31) with δu_k = -K_k δx_k.

    Args:
        A_d: (N, n, n); B_d: (N, n, m); Q_nodes: (N + 1, n, n), Q_k >= 0; R: (m, m), R > 0.

    Returns:
        (gains (N, m, n), cost_to_go P (N + 1, n, n)).
    """
    A_d, B_d, Q_nodes, R = (np.asarray(a, dtype=np.float64) for a in (A_d, B_d, Q_nodes, R))
    n_int, n, m = B_d.shape
    if A_d.shape != (n_int, n, n) or Q_nodes.shape != (n_int + 1, n, n) or R.shape != (m, m):
        raise ValueError(f"riccati_gains: inconsistent shapes A {A_d.shape}, B {B_d.shape}, "
                         f"Q {Q_nodes.shape}, R {R.shape}")
    gains = np.empty((n_int, m, n))
    P = np.empty((n_int + 1, n, n))
    P[-1] = Q_nodes[-1]
    for k in range(n_int - 1, -1, -1):
        A, B, P_next = A_d[k], B_d[k], P[k + 1]
        PB = P_next @ B
        gain = np.linalg.solve(R + B.T @ PB, PB.T @ A)
        closed = A - B @ gain
        P_k = gain.T @ R @ gain + closed.T @ P_next @ closed + Q_nodes[k]
        P[k] = 0.5 * (P_k + P_k.T)
        gains[k] = gain
    return gains, P


def design_tvlqr(t_s, x_ref, u_ref, vehicle: AgileImager, weights: TVLQRWeights | None = None,
                 observation_mask=None, *, substeps: int = 10) -> TVLQRGains:
    """Design the time-varying LQR tracker of App. B.4 along a reference trajectory.

    Discretises (B.27)-(B.29) with ``discretize_error_dynamics``, weights node k by Q, or
    α Q at observation nodes (B.32), and solves (B.30)-(B.34) with ``riccati_gains``.

    Args:
        t_s: node times, shape (K,) [s].
        x_ref: reference states, shape (K, 7 + n_r); u_ref: torques, shape (K, n_r) [N m].
        vehicle: the design (nominal) vehicle.
        weights: Q, R, α; default ``TVLQRWeights()``.
        observation_mask: boolean mask of the observation nodes 𝕂, shape (K,); None: none.
        substeps: RK4 steps per interval of the discretisation.

    Returns:
        The gains and the discrete model they were computed from.
    """
    weights = TVLQRWeights() if weights is None else weights
    t_s = np.asarray(t_s, dtype=np.float64)
    mask = (np.zeros(t_s.size, dtype=bool) if observation_mask is None
            else np.asarray(observation_mask, dtype=bool))
    if mask.shape != t_s.shape:
        raise ValueError(f"design_tvlqr: observation_mask has shape {mask.shape}, "
                         f"expected {t_s.shape}")
    A_d, B_d = discretize_error_dynamics(t_s, x_ref, u_ref, vehicle, substeps)
    n_r = B_d.shape[-1]
    scale = np.where(mask, weights.observation_weight_scale, 1.0)
    Q_nodes = scale[:, None, None] * weights.state_weight(n_r)
    gains, P = riccati_gains(A_d, B_d, Q_nodes, weights.input_weight(n_r))
    mask.setflags(write=False)
    return TVLQRGains(t_s=t_s, gains=gains, cost_to_go=P, state_transition=A_d,
                      input_matrix=B_d, observation_mask=mask, weights=weights)


def limit_wheel_torque(tau_r, rho_r, vehicle: AgileImager) -> np.ndarray:
    """Apply the wheel limits (B.36)-(B.37) to a torque command.

    Each wheel torque is clipped to ±τ_max; a wheel at its momentum limit (|ρ_ri| >= ρ_max)
    delivers no torque that would push its momentum further out (it can still unload).

    Args:
        tau_r: commanded torques, shape (..., n_r) [N m].
        rho_r: wheel momenta, shape (..., n_r) [N m s].
        vehicle: parameters (τ_max, ρ_max).

    Returns:
        Delivered torques, shape (..., n_r) [N m].
    """
    tau_max = vehicle.wheel_torque_max_Nm
    tau = np.minimum(np.maximum(np.asarray(tau_r, dtype=np.float64), -tau_max), tau_max)
    rho = np.asarray(rho_r, dtype=np.float64)
    rho_max = vehicle.wheel_momentum_max_Nms
    blocked = ((rho >= rho_max) & (tau > 0)) | ((rho <= -rho_max) & (tau < 0))
    return np.where(blocked, 0.0, tau)


def feedback_torque(k: int, x, x_ref_k, gains: TVLQRGains) -> np.ndarray:
    """TVLQR feedback δτ_k = -K_k δx_k (B.33) at node k (0 <= k < K-1) [N m], shape (..., n_r)."""
    return -np.einsum("ij,...j->...i", gains.gains[k], error_state(x, x_ref_k))


def tvlqr_torque(k: int, x, x_ref_k, u_ref_k, gains: TVLQRGains,
                 vehicle: AgileImager) -> np.ndarray:
    """Closed-loop wheel torque τ = τ̄_k - K_k δx_k at node k, within the wheel limits.

    Args:
        k: node index, 0 <= k < K-1.
        x: actual state, shape (..., 7 + n_r); x_ref_k, u_ref_k: reference at node k.
        gains: the tracker.
        vehicle: the vehicle whose wheel limits apply.

    Returns:
        τ_r, shape (..., n_r) [N m].
    """
    tau = np.asarray(u_ref_k, dtype=np.float64) + feedback_torque(k, x, x_ref_k, gains)
    return limit_wheel_torque(tau, np.asarray(x, dtype=np.float64)[..., RHO_START:], vehicle)

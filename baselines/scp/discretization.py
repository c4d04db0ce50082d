"""First-order-hold (FOH) exact discretisation of linearised dynamics, implements (2.103)-(2.113).

All K-1 intervals are integrated at once, each from its own nominal node (multiple shooting),
by one batched fixed-step RK4 over the augmented system

    x' = t_f f(x, u),                       x(τ_k) = x̄_k
    M' = A(τ) M + [0 | λ⁻ B(τ) | λ⁺ B(τ) | f],   M(τ_k) = [I | 0 | 0 | 0]

with M = [Φ | B⁻ | B⁺ | Σ]. Propagating B⁻, B⁺ and Σ directly as forced linear systems gives
(2.109)-(2.111) without inverting Φ. The offset ξ_k of (2.112) is recovered as the defect of the
affine model at the nominal, so the discrete model reproduces the propagated nominal exactly.

Notation (shapes):
    K            number of nodes; N = K - 1 intervals
    τ ∈ [0, 1]   normalised time (2.95), nodes τ_k = k / (K - 1)
    x̄ (K, nx), ū (K, nu), t̄_f   nominal states, inputs and final time [problem units, s]
    f(x, u)      continuous dynamics in physical time [state units / s]
    A(τ) = t_f ∂f/∂x,  B(τ) = t_f ∂f/∂u,  Σ(τ) = f     (2.99)-(2.101)
    λ⁻ = (τ_{k+1} - τ) / Δτ,  λ⁺ = (τ - τ_k) / Δτ       (2.106)
    A_k (N, nx, nx), B⁻_k, B⁺_k (N, nx, nu), Σ_k (N, nx), ξ_k (N, nx)   (2.107)-(2.112)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from sc_envs.dynamics.integrators import propagate

__all__ = ["FOHModel", "foh_discretize", "foh_input", "propagate_foh"]

Dynamics = Callable[[np.ndarray, np.ndarray], np.ndarray]
Jacobians = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


class FOHModel(NamedTuple):
    """Discrete affine model x_{k+1} = A_k x_k + B⁻_k u_k + B⁺_k u_{k+1} + Σ_k t_f + ξ_k (2.107).

    Attributes:
        A: state transition matrices Φ(τ_{k+1}, τ_k), shape (N, nx, nx) [-].
        B_minus, B_plus: FOH input matrices, shape (N, nx, nu) [state units / input units].
        Sigma: sensitivity of x_{k+1} to t_f, shape (N, nx) [state units / s].
        xi: affine offset, shape (N, nx) [state units].
        x_end: nominal node k propagated to τ_{k+1}, shape (N, nx) [state units].
    """

    A: np.ndarray
    B_minus: np.ndarray
    B_plus: np.ndarray
    Sigma: np.ndarray
    xi: np.ndarray
    x_end: np.ndarray


def foh_discretize(
    dynamics: Dynamics,
    jacobians: Jacobians,
    x_ref: np.ndarray,
    u_ref: np.ndarray,
    t_f: float,
    n_substeps: int = 10,
) -> FOHModel:
    """Discretise the dynamics linearised about a nominal with an FOH input, (2.105)-(2.113).

    Args:
        dynamics: f(x, u) -> ẋ, batched over a leading axis [state units / s].
        jacobians: (x, u) -> (∂f/∂x (..., nx, nx), ∂f/∂u (..., nx, nu)), batched.
        x_ref: nominal states at the K nodes, shape (K, nx).
        u_ref: nominal inputs at the K nodes, shape (K, nu).
        t_f: nominal final time t̄_f [s], > 0.
        n_substeps: RK4 steps per interval, >= 1.

    Returns:
        The ``FOHModel`` of the K-1 intervals.
    """
    x_ref = np.asarray(x_ref, dtype=np.float64)
    u_ref = np.asarray(u_ref, dtype=np.float64)
    n_nodes, nx = x_ref.shape
    nu = u_ref.shape[1]
    if n_nodes < 2 or u_ref.shape[0] != n_nodes:
        raise ValueError(f"foh_discretize: need K >= 2 nodes of x and u, got {x_ref.shape}, "
                         f"{u_ref.shape}")
    if int(n_substeps) != n_substeps or n_substeps < 1:
        raise ValueError(f"foh_discretize: n_substeps must be a positive integer, got {n_substeps}")
    n_int = n_nodes - 1
    u_lo, u_hi = u_ref[:-1], u_ref[1:]
    h = 1.0 / (n_int * n_substeps)  # RK4 step in normalised time

    def rhs(x, m, frac):
        # frac = λ⁺ in [0, 1] within every interval (all intervals share the same phase).
        u = (1.0 - frac) * u_lo + frac * u_hi
        fx = dynamics(x, u)
        a_c, b_c = jacobians(x, u)
        a = t_f * a_c
        b = t_f * b_c
        dm = a @ m
        dm[:, :, nx:nx + nu] += (1.0 - frac) * b
        dm[:, :, nx + nu:nx + 2 * nu] += frac * b
        dm[:, :, -1] += fx
        return t_f * fx, dm

    x = x_ref[:-1].copy()
    m = np.zeros((n_int, nx, nx + 2 * nu + 1))
    m[:, :, :nx] = np.eye(nx)
    for step in range(n_substeps):
        s0 = step / n_substeps
        ds = 1.0 / n_substeps
        k1x, k1m = rhs(x, m, s0)
        k2x, k2m = rhs(x + 0.5 * h * k1x, m + 0.5 * h * k1m, s0 + 0.5 * ds)
        k3x, k3m = rhs(x + 0.5 * h * k2x, m + 0.5 * h * k2m, s0 + 0.5 * ds)
        k4x, k4m = rhs(x + h * k3x, m + h * k3m, s0 + ds)
        x = x + (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        m = m + (h / 6.0) * (k1m + 2.0 * k2m + 2.0 * k3m + k4m)

    a_k = m[:, :, :nx]
    b_minus = m[:, :, nx:nx + nu]
    b_plus = m[:, :, nx + nu:nx + 2 * nu]
    sigma = m[:, :, -1]
    xi = (x - np.einsum("kij,kj->ki", a_k, x_ref[:-1]) - np.einsum("kij,kj->ki", b_minus, u_lo)
          - np.einsum("kij,kj->ki", b_plus, u_hi) - sigma * t_f)
    return FOHModel(a_k, b_minus, b_plus, sigma, xi, x)


def foh_input(u_nodes: np.ndarray, t_f: float) -> Callable[[float], np.ndarray]:
    """The FOH input (2.105) of node values on K equally spaced nodes over [0, t_f] as u(t).

    Args:
        u_nodes: inputs at the nodes, shape (K, nu) [input units].
        t_f: final time [s].

    Returns:
        u(t) for t in [0, t_f] [s], clipped to the end values outside.
    """
    u_nodes = np.asarray(u_nodes, dtype=np.float64)
    t_nodes = np.linspace(0.0, t_f, u_nodes.shape[0])

    def u_of_t(t: float) -> np.ndarray:
        return np.array([np.interp(t, t_nodes, col) for col in u_nodes.T])

    return u_of_t


def propagate_foh(
    dynamics: Dynamics,
    x0: np.ndarray,
    u_nodes: np.ndarray,
    t_f: float,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> np.ndarray:
    """Propagate an FOH input open loop through the nonlinear dynamics with ``solve_ivp``.

    The integration runs interval by interval (the FOH input has a kink at every node, which
    a single adaptive integration would straddle), each interval starting from the end of
    the previous one, so the result is a true open-loop propagation from ``x0``.

    Args:
        dynamics: f(x, u) -> ẋ for one state (nx,) [state units / s].
        x0: initial state (nx,).
        u_nodes: FOH input node values, shape (K, nu).
        t_f: final time [s].
        rtol, atol: ``solve_ivp`` tolerances.

    Returns:
        States at the K nodes, shape (K, nx).
    """
    u_nodes = np.asarray(u_nodes, dtype=np.float64)
    n_nodes = u_nodes.shape[0]
    t_nodes = np.linspace(0.0, t_f, n_nodes)
    states = [np.asarray(x0, dtype=np.float64)]
    for k in range(n_nodes - 1):
        t0, t1 = t_nodes[k], t_nodes[k + 1]
        u0, u1 = u_nodes[k], u_nodes[k + 1]
        dt = t1 - t0

        def u_of_t(t, t0=t0, dt=dt, u0=u0, u1=u1):
            frac = (t - t0) / dt
            return (1.0 - frac) * u0 + frac * u1

        sol = propagate(dynamics, states[-1], (t0, t1), u_of_t, rtol=rtol, atol=atol)
        states.append(sol.y[:, -1])
    return np.stack(states)

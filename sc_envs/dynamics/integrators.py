"""Integrators: fixed-step RK4 (batched, for environments and discretisation) and a thin
``scipy.integrate.solve_ivp`` wrapper used as the accurate reference.

Right-hand sides follow the kernel convention ``f(x, u) -> xdot`` on float64 arrays with a
leading batch axis allowed; bind parameters with a closure or ``functools.partial``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["propagate", "rk4", "rk4_step"]

RHS = Callable[[np.ndarray, np.ndarray], np.ndarray]


def rk4_step(f: RHS, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of ``x' = f(x, u)`` with ``u`` held constant (ZOH).

    Args:
        f: right-hand side, ``f(x, u) -> xdot``, batched over leading axes.
        x: state, shape (..., nx) [state units].
        u: input, shape (..., nu), held over the step [input units].
        dt: step [s].

    Returns:
        State after ``dt``, same shape as ``x``.
    """
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4(f: RHS, dt: float, n_substeps: int = 1) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Return ``step(x, u)`` advancing ``x' = f(x, u)`` by ``dt`` in ``n_substeps`` RK4 steps.

    Args:
        f: right-hand side, ``f(x, u) -> xdot``.
        dt: total step [s], > 0.
        n_substeps: RK4 sub-steps per call, >= 1.
    """
    if not dt > 0:
        raise ValueError(f"rk4: dt must be positive, got {dt!r}")
    if int(n_substeps) != n_substeps or n_substeps < 1:
        raise ValueError(f"rk4: n_substeps must be a positive integer, got {n_substeps!r}")
    h = dt / n_substeps
    n = int(n_substeps)

    def step(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        for _ in range(n):
            x = rk4_step(f, x, u, h)
        return x

    return step


def propagate(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: np.ndarray,
    t_span: tuple[float, float],
    u_of_t: Callable[[float], np.ndarray] | None = None,
    *,
    t_eval: np.ndarray | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
    max_step: float = np.inf,
):
    """Accurate reference propagation of ``x' = f(x, u(t))`` with ``solve_ivp``.

    Args:
        f: right-hand side ``f(x, u) -> xdot`` for a single state (nx,).
        x0: initial state (nx,).
        t_span: (t0, tf) [s].
        u_of_t: input as a function of time [s]; ``None`` means an empty input.
        t_eval: output times [s]; default: solver steps.
        rtol, atol: tolerances (default tight, for reference solutions).
        method: any ``solve_ivp`` method; DOP853 suits smooth problems at tight tolerance.
        max_step: largest step [s]; set it below the input's breakpoints spacing for
            piecewise inputs.

    Returns:
        The ``scipy.integrate.OdeResult`` (``t``, ``y`` with shape (nx, n_t), ``success``).

    Raises:
        RuntimeError: if the integration fails.
    """
    empty = np.zeros(0)

    def rhs(t, x):
        u = empty if u_of_t is None else u_of_t(t)
        return f(x, u)

    sol = solve_ivp(
        rhs, t_span, np.asarray(x0, dtype=np.float64), method=method, t_eval=t_eval,
        rtol=rtol, atol=atol, max_step=max_step,
    )
    if not sol.success:
        raise RuntimeError(f"propagate: solve_ivp failed: {sol.message}")
    return sol

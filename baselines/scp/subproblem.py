"""The PTR convex subproblem (2.136)-(2.139) as a parametrised (DPP) cvxpy problem.

The problem is built once per problem shape and reused: every quantity that changes between
iterations or between instances of the same shape (discrete dynamics, reference trajectory,
penalty weights, boundary values) is a ``cp.Parameter``. Scaling products are formed in numpy
before they become parameter values, because a parameter times a parameter is not DPP.

Cones: the trust region is the squared 2-norm (a quadratic objective, which QOCO and Clarabel
take directly) and the virtual-control penalty an L1 norm (linear inequalities), so the engine
itself adds no second-order cone. cvxpy's DPP compile of a large problem with cones grows in
memory with (variables × parameters); problems solved with large K should keep their own
constraints cone-free as well. The dynamics are written in chunks of nodes, one parameter
matrix per column of [A_k | B⁻_k | B⁺_k | Σ_k | ξ_k] and chunk, which compiles quickly.

Notation (shapes, all in scaled units, see ``Scaling``):
    X̄ (K, nx), Ū (K, nu), t̄_f     decision variables (rows are nodes)
    ν̄ (K-1, nx)                    virtual controls (2.114)
    x = s_x ⊙ x̄ + c_x,  u = s_u ⊙ ū + c_u,  t_f = s_t t̄_f      (2.84)-(2.94)
    Ā_k = S_x⁻¹ A_k S_x, B̄±_k = S_x⁻¹ B±_k S_u, Σ̄_k = S_x⁻¹ Σ_k s_t,
    ξ̄_k = S_x⁻¹ (ξ_k + A_k c_x + (B⁻_k + B⁺_k) c_u - c_x)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from baselines.scp.discretization import FOHModel

__all__ = ["ConvexSubproblem", "Scaling", "SubproblemVariables"]


@dataclass(frozen=True, eq=False)
class Scaling:
    """Affine scaling of states, inputs and time, x = s_x ⊙ x̄ + c_x, in the spirit of (2.84)-(2.94).

    Attributes:
        x_scale, x_offset: s_x > 0 and c_x, shape (nx,) [state units].
        u_scale, u_offset: s_u > 0 and c_u, shape (nu,) [input units].
        time_scale_s: s_t > 0, t_f = s_t t̄_f [s].
    """

    x_scale: np.ndarray
    x_offset: np.ndarray
    u_scale: np.ndarray
    u_offset: np.ndarray
    time_scale_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("x_scale", "x_offset", "u_scale", "u_offset"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or not np.all(np.isfinite(arr)):
                raise ValueError(f"Scaling.{name} must be a finite 1-D array, got {arr!r}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("x_scale", "u_scale"):
            if np.any(getattr(self, name) <= 0):
                raise ValueError(f"Scaling.{name} must be positive, got {getattr(self, name)!r}")
        if not self.time_scale_s > 0:
            raise ValueError(f"Scaling.time_scale_s must be positive, got {self.time_scale_s!r}")

    @classmethod
    def identity(cls, nx: int, nu: int) -> Scaling:
        """No scaling: unit scales, zero offsets."""
        return cls(np.ones(nx), np.zeros(nx), np.ones(nu), np.zeros(nu), 1.0)

    def scale_x(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x) - self.x_offset) / self.x_scale

    def unscale_x(self, x_bar: np.ndarray) -> np.ndarray:
        return np.asarray(x_bar) * self.x_scale + self.x_offset

    def scale_u(self, u: np.ndarray) -> np.ndarray:
        return (np.asarray(u) - self.u_offset) / self.u_scale

    def unscale_u(self, u_bar: np.ndarray) -> np.ndarray:
        return np.asarray(u_bar) * self.u_scale + self.u_offset


@dataclass(eq=False)
class SubproblemVariables:
    """Decision variables handed to a problem's ``build`` (scaled units, rows are nodes).

    Attributes:
        x: X̄, cp.Variable (K, nx).
        u: Ū, cp.Variable (K, nu).
        tf: t̄_f, scalar cp.Variable; the physical final time is ``scaling.time_scale_s * tf``.
        scaling: the problem's ``Scaling``, to write constraints in physical units.
    """

    x: cp.Variable
    u: cp.Variable
    tf: cp.Variable
    scaling: Scaling

    def x_physical(self, rows=slice(None), cols=slice(None)) -> cp.Expression:
        """Affine expression of the physical states x[rows, cols] [state units]."""
        s = self.scaling
        return cp.multiply(self.x[rows, cols], s.x_scale[cols]) + s.x_offset[cols]

    def u_physical(self, rows=slice(None), cols=slice(None)) -> cp.Expression:
        """Affine expression of the physical inputs u[rows, cols] [input units]."""
        s = self.scaling
        return cp.multiply(self.u[rows, cols], s.u_scale[cols]) + s.u_offset[cols]

    def tf_physical(self) -> cp.Expression:
        """Affine expression of the physical final time [s]."""
        return self.scaling.time_scale_s * self.tf


@dataclass(eq=False)
class _Chunk:
    start: int  # first interval k of the chunk
    stop: int  # one past the last interval
    columns: list[cp.Parameter] = field(default_factory=list)  # (n, nx) each


class ConvexSubproblem:
    """The parametrised convex subproblem of one problem shape, (2.136)-(2.139).

    Args:
        problem: an ``SCPProblem`` (see ``baselines.scp.engine``) providing dimensions, scaling,
            ``free_final_time`` and ``build``.
        chunk_nodes: intervals per dynamics parameter block.
    """

    def __init__(self, problem, chunk_nodes: int = 50, objective_scale: float = 1.0) -> None:
        if not (np.isfinite(objective_scale) and objective_scale > 0):
            raise ValueError(f"ConvexSubproblem: objective_scale must be positive, "
                             f"got {objective_scale!r}")
        self.objective_scale = float(objective_scale)
        nx, nu, n_nodes = problem.nx, problem.nu, problem.nodes
        self.nx, self.nu, self.nodes = nx, nu, n_nodes
        self.x = cp.Variable((n_nodes, nx), name="x_bar")
        self.u = cp.Variable((n_nodes, nu), name="u_bar")
        self.tf = cp.Variable(name="tf_bar")
        self.nu_vc = cp.Variable((n_nodes - 1, nx), name="virtual_control")
        self.x_ref = cp.Parameter((n_nodes, nx), name="x_ref")
        self.u_ref = cp.Parameter((n_nodes, nu), name="u_ref")
        self.tf_ref = cp.Parameter(name="tf_ref")
        self.w_vc = cp.Parameter(nonneg=True, name="w_vc")
        self.w_tr = cp.Parameter(nonneg=True, name="w_tr")

        # Dynamics (2.137), one row per interval k:
        #   x̄_{k+1} = Σ_j P_j[k] ⊙ w_k[j] + ν̄_k,  w_k = [x̄_k, ū_k, ū_{k+1}, t̄_f, 1].
        self.chunks: list[_Chunk] = []
        constraints: list[cp.Constraint] = []
        n_int = n_nodes - 1
        for start in range(0, n_int, chunk_nodes):
            stop = min(start + chunk_nodes, n_int)
            n = stop - start
            chunk = _Chunk(start, stop)
            factors = [self.x[start:stop, j:j + 1] for j in range(nx)]
            factors += [self.u[start:stop, j:j + 1] for j in range(nu)]
            factors += [self.u[start + 1:stop + 1, j:j + 1] for j in range(nu)]
            rhs = self.nu_vc[start:stop, :]
            for factor in factors:
                param = cp.Parameter((n, nx))
                chunk.columns.append(param)
                rhs = rhs + cp.multiply(param, factor)
            sigma, offset = cp.Parameter((n, nx)), cp.Parameter((n, nx))
            chunk.columns += [sigma, offset]
            rhs = rhs + sigma * self.tf + offset
            constraints.append(self.x[start + 1:stop + 1, :] == rhs)
            self.chunks.append(chunk)

        self.variables = SubproblemVariables(self.x, self.u, self.tf, problem.scaling)
        objective, problem_constraints, self.handles = problem.build(self.variables)
        constraints += list(problem_constraints)
        self.tf_fixed = cp.Parameter(name="tf_fixed_bar")
        if not problem.free_final_time:  # t_f a variable pinned to the guess (Sec. 2.3)
            constraints.append(self.tf == self.tf_fixed)

        self.objective = objective
        self.j_vc = self.w_vc * cp.sum(cp.abs(self.nu_vc))  # (2.115), times objective_scale
        # (2.116) with squared norms: cone-free and smooth; see the module docstring. The
        # deviations are variables tied to the reference by equalities, so the objective holds
        # no large parameter: cvxpy's quadratic-coefficient extraction densifies an
        # (objective variables × objective parameter entries) array, ~1.4 GB at K = 601.
        self.dx = cp.Variable((n_nodes, nx), name="x_deviation")
        self.du = cp.Variable((n_nodes, nu), name="u_deviation")
        self.dtf = cp.Variable(name="tf_deviation")
        constraints += [self.dx == self.x - self.x_ref, self.du == self.u - self.u_ref,
                        self.dtf == self.tf - self.tf_ref]
        self.j_tr = self.w_tr * (cp.sum_squares(self.dx) + cp.sum_squares(self.du)
                                 + cp.square(self.dtf))
        # The solver sees c (J_obj + J_vc + J_tr) with c = ``objective_scale``: the same
        # minimiser, data of order one (see ``set_weights``, which stores c w_vc and c w_tr).
        self.problem = cp.Problem(cp.Minimize(self.objective_scale * objective + self.j_vc
                                              + self.j_tr), constraints)
        if not self.problem.is_dpp():
            raise ValueError("ConvexSubproblem: the problem's build() must return DPP expressions")
        self.compiled_for: set[str] = set()

    def set_model(self, model: FOHModel, scaling: Scaling) -> None:
        """Write the scaled discrete dynamics of an ``FOHModel`` into the parameters."""
        sx, cx, su, cu = scaling.x_scale, scaling.x_offset, scaling.u_scale, scaling.u_offset
        inv_sx = 1.0 / sx
        a_bar = inv_sx[None, :, None] * model.A * sx[None, None, :]
        bm_bar = inv_sx[None, :, None] * model.B_minus * su[None, None, :]
        bp_bar = inv_sx[None, :, None] * model.B_plus * su[None, None, :]
        sigma_bar = model.Sigma * inv_sx * scaling.time_scale_s
        xi_bar = (model.xi + model.A @ cx + (model.B_minus + model.B_plus) @ cu - cx) * inv_sx
        nx, nu = self.nx, self.nu
        # project_and_assign skips the ``.value`` setter's attribute check (~70 µs a parameter,
        # 2 ms an iteration at K = 30): these parameters have no attributes and the slices
        # have their shapes by construction.
        for chunk in self.chunks:
            ks = slice(chunk.start, chunk.stop)
            cols = chunk.columns
            for j in range(nx):
                cols[j].project_and_assign(a_bar[ks, :, j])
            for j in range(nu):
                cols[nx + j].project_and_assign(bm_bar[ks, :, j])
                cols[nx + nu + j].project_and_assign(bp_bar[ks, :, j])
            cols[-2].project_and_assign(sigma_bar[ks])
            cols[-1].project_and_assign(xi_bar[ks])

    def set_reference(self, x_bar: np.ndarray, u_bar: np.ndarray, tf_bar: float) -> None:
        """Set the trust-region reference (scaled)."""
        self.x_ref.value = x_bar
        self.u_ref.value = u_bar
        self.tf_ref.value = float(tf_bar)

    def set_weights(self, w_vc: float, w_tr: float) -> None:
        """Set the penalty weights w_vc (2.115) and w_tr (2.116), times ``objective_scale``."""
        self.w_vc.value = self.objective_scale * float(w_vc)
        self.w_tr.value = self.objective_scale * float(w_tr)

    def compile(self, solver: str) -> None:
        """Run cvxpy's DPP compilation for ``solver`` (cached by cvxpy for later solves)."""
        self.problem.get_problem_data(solver=solver)
        self.compiled_for.add(solver)

    def solve(self, solver: str, solver_options: dict[str, Any] | None = None) -> str:
        """Solve with the current parameter values; return the cvxpy status string.

        ``warm_start`` stays off: cvxpy's QOCO path then reuses the solver object and only
        overwrites its matrix values, which gave wrong solutions once parameter values changed
        between instances of the same shape (seen with cvxpy 1.9.3, QOCO 0.3.2). The status
        ("optimal_inaccurate" included) is returned, so cvxpy's accuracy warning is muted.
        """
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            self.problem.solve(solver=solver, warm_start=False, **(solver_options or {}))
        return self.problem.status

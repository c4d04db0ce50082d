"""Memory estimates of building and compiling one PTR subproblem with cvxpy, from its size.

Used by the CLIs to refuse, before any work, a discretisation that cannot fit in memory.
What the engine builds per node: the discrete dynamics as parameters, nx (nx + 2 nu + 2)
entries per interval (columns of [A_k | B-_k | B+_k | Σ_k | ξ_k]), the reference x̄_k, ū_k
(nx + nu), and the problem's own per-node parameters.

Measured (cvxpy 1.9, QOCO 0.3, numpy 2; ``ru_maxrss`` after a two-iteration ``solve_ptr``,
build and DPP compile included; one process per size):

    orbit raise (139 entries/node):  K = 100 / 400 / 800 / 1600 -> 122 / 156 / 198 / 318 MB
    sail (82 entries/node):          K = 80 / 300 / 1000         -> 117 / 135 / 190 MB
    stacked phasing, N = 2 (460/node): K = 40 / 400 -> 122 / 218 MB; N = 3 (963/node):
                                       K = 40 / 80 -> 131 / 150 MB

A fit with margin: resident ≈ 110 MB + 1 kB per parameter entry (the largest of these runs
is 1.3x below it). Beyond that, cvxpy's coefficient extraction of the quadratic objective
(``extract_quadratic_coeffs``, for the trust-region term (2.116) on the deviation
variables) densifies a coefficient matrix of (nx K - 2) rows by (all parameter entries + 1)
columns of float64 although nearly all of it is zero: 74.2 GiB (22398 x 444734) for the
orbit raise at K = 3200, 58.6 GiB (23998 x 327954) for the sail at K = 4000, 32.5 GiB for
the stacked N = 4 phasing at K = 307, each exactly that product (cvxpy pull request #3170
would keep it sparse). Linux's default overcommit hands such an array out lazily while it
fits in memory (the K = 1600 orbit raise asked for ~20 GB and peaked at 318 MB) and
refuses it beyond, so the dense array is compared with the whole available memory
(``check_ptr_memory``). Both terms follow the engine's current subproblem; re-measure
when it changes.
"""

from __future__ import annotations

from baselines.common.preflight import check_memory

__all__ = ["check_ptr_memory", "ptr_memory_bytes", "ptr_parameters_per_node"]

#: Resident base (Python, numpy, scipy, cvxpy imported) and bytes per parameter entry.
_BASE_BYTES, _BYTES_PER_ENTRY = 110e6, 1.0e3


def ptr_parameters_per_node(nx: int, nu: int, problem_entries: int) -> int:
    """Parameter entries per node: dynamics nx (nx + 2 nu + 2), reference nx + nu, and the
    problem's own ``problem_entries`` [-]."""
    return nx * (nx + 2 * nu + 2) + nx + nu + int(problem_entries)


def ptr_memory_bytes(nodes: int, nx: int, nu: int, problem_entries: int) -> tuple[float, float]:
    """(resident, dense) bytes of one subproblem of K = ``nodes`` (module docstring): the
    fitted resident peak, and the dense coefficient array cvxpy asks numpy for."""
    entries = float(nodes) * ptr_parameters_per_node(nx, nu, problem_entries)
    return _BASE_BYTES + _BYTES_PER_ENTRY * entries, 8.0 * nx * float(nodes) * (entries + 1.0)


def check_ptr_memory(nodes: int, nx: int, nu: int, problem_entries: int, what: str,
                     extra_bytes: float = 0.0) -> None:
    """Refuse (``UsageError``) a subproblem that cannot fit: the resident estimate (plus
    ``extra_bytes`` of the caller's own arrays) against 80 % of the available memory, the
    dense array against all of it."""
    resident, dense = ptr_memory_bytes(nodes, nx, nu, problem_entries)
    check_memory(resident + extra_bytes, what)
    check_memory(dense, f"{what} (cvxpy's dense coefficient array of the objective, "
                 f"{nx * int(nodes)} x {int(dense / (8.0 * nx * nodes))})", fraction=1.0)

"""Linearised ADCS power of reaction wheels, (3.27)-(3.28) via (2.118), for attitude OCPs.

The wheel power |τ_i ρ_i| / J_r (B.38) is bilinear. Each wheel's power is bounded by a
slack p_i >= |b̃_i| / J_r, where b̃ = τ̄ ρ + ρ̄ τ - τ̄ ρ̄ is the first-order expansion of
τ_i ρ_i about the reference (τ̄, ρ̄); at a converged solution (zero trust-region step)
b̃ = τ ρ. Problems add their own power and energy bounds on the returned node power.
"""

from __future__ import annotations

import cvxpy as cp

from baselines.scp.engine import Reference
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.dynamics.attitude import RHO_START

__all__ = ["update_wheel_power", "wheel_power_constraints"]


def wheel_power_constraints(v: SubproblemVariables, n_nodes: int, n_wheels: int,
                            handles: dict) -> tuple[list, cp.Expression]:
    """Slack constraints of the linearised wheel power; returns (constraints, P_k [W] (K,)).

    Adds the parameters ``coef_rho`` (τ̄ s_ρ / J_r), ``coef_tau`` (ρ̄ s_τ / J_r) and
    ``offset`` (τ̄ ρ̄ / J_r [W]) to ``handles``; :func:`update_wheel_power` sets them.
    """
    coef_rho = cp.Parameter((n_nodes, n_wheels), name="power_coef_rho")
    coef_tau = cp.Parameter((n_nodes, n_wheels), name="power_coef_tau")
    offset = cp.Parameter((n_nodes, n_wheels), name="power_offset")
    wheel_power = cp.Variable((n_nodes, n_wheels), name="wheel_power_W")
    linear = cp.multiply(coef_rho, v.x[:, RHO_START:]) + cp.multiply(coef_tau, v.u) - offset
    handles.update(coef_rho=coef_rho, coef_tau=coef_tau, offset=offset)
    return [wheel_power >= linear, wheel_power >= -linear], cp.sum(wheel_power, axis=1)


def update_wheel_power(handles: dict, reference: Reference, scaling: Scaling,
                       rotor_inertia_kg_m2: float) -> None:
    """Set the linearisation parameters of :func:`wheel_power_constraints` at ``reference``."""
    rho, tau = reference.x[:, RHO_START:], reference.u
    handles["coef_rho"].value = tau * scaling.x_scale[RHO_START:] / rotor_inertia_kg_m2
    handles["coef_tau"].value = rho * scaling.u_scale / rotor_inertia_kg_m2
    handles["offset"].value = tau * rho / rotor_inertia_kg_m2

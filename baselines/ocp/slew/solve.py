"""Minimum-Time Slew OCP of a reaction-wheel gyrostat, implements (3.4)-(3.13), solved with PTR.

Rest-to-rest from the identity attitude to an Euler axis-angle target (Sec. 3.2): initial
rotor momenta zero, final momenta free, |ρ_r|_∞ <= ρ_max (3.9), |τ_r|_∞ <= τ_max (3.10), an
optional slew-rate bound ||ω||_2 <= ω_max (3.8), optional ADCS power and energy bounds
(3.27)-(3.28). Objective t_f (3.13) plus a small control regularisation. The problem
(``baselines.ocp.slew.problem``) is scaled by the instance's own time and size, so that slews
from 1e-7 deg to 180 deg converge alike; the bounds hold between the nodes, not only at them
(``baselines.ocp.slew.bounds``).

What "converged" means here. PTR's test (2.141) judges the convex subproblems; a GNC engineer
judges the command profile. ``solve_min_time_slew`` reports ``converged`` only when, in
addition, (a) t_f is not held at its floor (a floor-bound t_f is an artefact of the first
linearisation, not a minimum), (b) the open-loop propagation of the FOH torques meets the
plan to ``DEFECT_TOLERANCE`` relative to the slew's size (quaternion defect / sin(θ/2)), and
(c) every bound holds in continuous time (``baselines.ocp.slew.continuous``) to
``BOUND_TOLERANCE``. Otherwise the status names what failed: "tf_at_floor",
"defect_above_tolerance" or "converged_at_nodes" (the bounds hold at the nodes only).

Both ways round. PTR is a local method and the OCP is not convex: near 180 deg the rotation
the other way round (2π - θ about -d, the same attitude) can be faster, and at 180 deg both
are the shortest; from ``BOTH_WAYS_MIN_DEG`` on both are solved and the faster converged
plan is kept (``SlewResult.long_way``; the message gives the other's time).

Angles. A rotation by θ about d is the rotation by -θ about -d and by θ ± 360° about d;
the OCP is between attitudes, so the angle is reduced to (0°, 180°] about ±d (359.9999° is
1e-4° about -d, the short way round). Angles beyond one turn, |θ| > 360°, are refused rather
than wrapped: a number of turns cannot be flown by an attitude-to-attitude OCP, and for large
inputs the remainder is not even determined (1e20 has a float spacing of 16,384°). A multiple
of 360° is the identity (nothing to slew) and is refused, as is a remainder below
``MIN_ANGLE_DEG`` = 1e-12 deg (3.6e-9 arcsec, far below any attitude sensor). The scaled
problem converges alike down to 1e-18 deg; at 1e-20 deg the rounding of the quaternion's
scalar part (1 to 1.1e-16) is no longer small against sin(θ/2) and PTR stops at N_max, so the
floor keeps a margin of 10^6.

Notation as ``baselines.ocp.slew.problem``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from baselines.ocp.slew.continuous import ContinuousProfile, continuous_profile
from baselines.ocp.slew.kernels import (
    eigenaxis_manoeuvre,
    eigenaxis_time_s,
    principal_axis_min_time_s,
)
from baselines.ocp.slew.problem import (
    CONTROL_REGULARISATION,
    TF_MIN_FRACTION,
    MinTimeSlewProblem,
    slew_time_estimate_s,
)
from baselines.scp.engine import PTRSettings, SCPResult, SCPResultView, solve_ptr
from sc_envs.dynamics.attitude import RHO_START, adcs_energy_J, adcs_power_W
from sc_envs.dynamics.quaternion import axis_angle_to_quat
from sc_envs.spacecraft import AgileImager

__all__ = [
    "BOTH_WAYS_MIN_DEG",
    "BOUNDED_PARAMETER_ENTRIES_PER_NODE",
    "BOUNDED_SLEW_SETTINGS",
    "BOUND_TOLERANCE",
    "CONTROL_REGULARISATION",
    "DEFECT_TOLERANCE",
    "MIN_ANGLE_DEG",
    "PARAMETER_ENTRIES_PER_NODE",
    "SLEW_SETTINGS",
    "MinTimeSlewProblem",
    "SlewResult",
    "check_slew_memory",
    "eigenaxis_manoeuvre",
    "eigenaxis_time_s",
    "judge_convergence",
    "normalize_slew",
    "principal_axis_min_time_s",
    "slew_settings",
    "slew_time_estimate_s",
    "solve_min_time_slew",
]

#: Smallest slew angle solved [deg]; below it the target is refused (module docstring).
MIN_ANGLE_DEG = 1e-12
#: From this slew angle on, ``solve_min_time_slew`` also solves from the rotation the other
#: way round and keeps the faster plan [deg] (module docstring). Measured on 200 grid
#: instances of 120-180 deg: the other way was faster for none below 170 deg, for 1 of 27
#: at 170-176 deg (by 4.4 %) and 3 of 5 at 180 deg.
BOTH_WAYS_MIN_DEG = 170.0
#: Largest open-loop quaternion defect accepted, relative to sin(θ/2) [-].
DEFECT_TOLERANCE = 1e-4
#: Largest relative excess of a bound in continuous time accepted [-] (the Bernstein
#: constraints are exact at a zero trust-region step; this absorbs the last step).
BOUND_TOLERANCE = 1e-3

#: PTR settings of the slew: Table 3.3 except w_tr = 0.003, ε_tr = 3e-7 and N_max = 100.
#: In the instance's own units (``baselines.ocp.slew.problem``) Table 3.3's w_tr = 0.1 lets
#: t_f creep down by ~1e-3 an iteration while J_tr hovers just above ε_tr (switch points hop
#: one node per iteration). Measured on 88 grid instances (24 that stopped at N_max in the
#: thesis' units, 24 that stopped at N_max with w_tr = 0.01, 40 that converged), N_max = 60:
#: w_tr = 0.1 converged 27 of 64 within 20 iterations; 0.01 all, up to 45 iterations on the
#: hard 24, ending up to 2.3 % above the best t_f found (another local minimum); 0.003 all,
#: within 1.2e-5 of the best t_f; 0.001 lost 4 of 88 to open-loop defects (steps past the
#: model's validity). ε_tr keeps Table 3.3's bound on the last step, Σ||Δz̄||² <= ε_tr / w_tr
#: = 1e-4: with ε_tr = 1e-5 the last step may reach 0.06 in scaled units, and on 3 grid
#: instances its second-order defect was 1.3e-4 of the rotation. With both, 111 of 111
#: instances (the 88 and the 23 slowest of a grid run) converged in 6 median, 44 at most
#: iterations; N_max = 100 leaves margin for the slow tails, which cost only time.
SLEW_SETTINGS = PTRSettings(w_tr=0.003, eps_tr=3e-7, max_iterations=100)

#: PTR settings with a power or energy bound: ``SLEW_SETTINGS`` with Clarabel first (QOCO as
#: fallback) and the engine's adaptive trust region. The linearised products τ ρ of
#: ``baselines.ocp.slew.bounds`` make these problems 2-cycle (a wheel's switch hops between
#: two nodes) and give QOCO inaccurate solves. Measured on 5 axes x 6 bound cases (60 deg
#: with 4 W, 60 J, 7 W + 80 J or 0.02 rad/s; 120 deg with 2 W or 100 J): QOCO fixed 18 of 30
#: converged, QOCO adaptive 21, Clarabel fixed 20, Clarabel adaptive 26 (the other 4, 2 W at
#: 120 deg, stop at N_max with t_f steady to 1e-6 while the stiffened trust region's test
#: value stays above ε_tr). Without such bounds the adaptive rule costs: on the 111
#: instances above 94 converged adaptive, 111 fixed (its ratio test stiffens w_tr in the
#: slow tails, where the model's predictions are right but small).
BOUNDED_SLEW_SETTINGS = dataclasses.replace(SLEW_SETTINGS, solver="CLARABEL",
                                            fallback_solver="QOCO",
                                            trust_region_update="adaptive")


def slew_settings(*, power_or_energy_bound: bool) -> PTRSettings:
    """The default PTR settings of a slew (``SLEW_SETTINGS`` or ``BOUNDED_SLEW_SETTINGS``)."""
    return BOUNDED_SLEW_SETTINGS if power_or_energy_bound else SLEW_SETTINGS

#: The slew problem's own parameter entries per node (``baselines.scp.ptr_memory``), counted
#: on built subproblems at K = 30 to 1920: 12 (the Bernstein momentum points), 48 with a
#: power or energy bound (the power control points).
PARAMETER_ENTRIES_PER_NODE, BOUNDED_PARAMETER_ENTRIES_PER_NODE = 12, 48


def check_slew_memory(nodes: int, *, bounded: bool, what: str, processes: int = 1) -> None:
    """Refuse (``UsageError``) a slew of K = ``nodes`` whose subproblem cannot be built and
    compiled in memory by ``processes`` processes at once (``check_ptr_memory``; at
    K = 1920 cvxpy asks for a dense 78 GiB array)."""
    from baselines.scp.ptr_memory import check_ptr_memory, ptr_memory_bytes

    entries = BOUNDED_PARAMETER_ENTRIES_PER_NODE if bounded else PARAMETER_ENTRIES_PER_NODE
    resident, _ = ptr_memory_bytes(nodes, 11, 4, entries)
    check_ptr_memory(nodes, 11, 4, entries, what, extra_bytes=(processes - 1) * resident)


def normalize_slew(axis, angle_deg: float) -> tuple[np.ndarray, float]:
    """(unit axis, angle in (0, 180] deg) of the same rotation (module docstring).

    Raises:
        ValueError: for a zero or non-finite axis, a non-finite angle, |angle| > 360 deg, a
            multiple of 360 deg, or a reduced angle below ``MIN_ANGLE_DEG``.
    """
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis) if axis.shape == (3,) else 0.0
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f"axis must be a nonzero finite 3-vector, got {axis.tolist()}")
    angle_deg = float(angle_deg)
    if not math.isfinite(angle_deg):
        raise ValueError(f"angle_deg must be finite, got {angle_deg!r}")
    if abs(angle_deg) > 360.0:
        raise ValueError(f"angle_deg must lie in [-360, 360] (one turn; the OCP is between "
                         f"attitudes, so turns cannot be flown), got {angle_deg!r}")
    reduced = math.remainder(angle_deg, 360.0)  # exact, in [-180, 180]
    if reduced == 0.0:
        raise ValueError(f"angle_deg {angle_deg!r} is a multiple of 360 deg: the target is the "
                         f"initial attitude, there is nothing to slew")
    axis = axis / norm
    if reduced < 0.0:
        axis, reduced = -axis, -reduced
    if reduced < MIN_ANGLE_DEG:
        raise ValueError(f"angle_deg {angle_deg!r} is {reduced:.3g} deg from the initial "
                         f"attitude, below the {MIN_ANGLE_DEG:g} deg floor (double-precision "
                         f"quaternions resolve no smaller slew reliably)")
    return axis, reduced


@dataclass
class SlewResult(SCPResultView):
    """A solved min-time slew: the engine's ``SCPResult`` and slew metrics.

    Attributes:
        scp: the ``SCPResult`` (status and message as described in the module docstring,
            history, trajectory t [s], x, u [SI]).
        axis: unit Euler axis (3,) solved about [-]; angle_deg: slew angle, in (0, 180] [deg]
            (``normalize_slew``).
        final_time_s: t_f [s].
        energy_J: ADCS energy (B.39) of the FOH torques in continuous time [J].
        peak_power_W: largest ADCS power (B.38) in continuous time [W].
        peak_rate_rad_s, peak_momentum_Nms: largest ||ω||_2 [rad/s] and |ρ_i| [N m s] in
            continuous time.
        energy_nodes_J, peak_power_nodes_W: the same from the node values (trapezoid rule,
            node maximum), as the thesis evaluates them [J], [W].
        bounds_hold_between_nodes: every bound holds in continuous time (to
            ``BOUND_TOLERANCE``); None without a trajectory.
        bound_excess: bound name -> relative excess of its continuous-time peak (only the
            violated ones).
        relative_defect: ``max_defect`` / sin(θ/2) [-].
        eigenaxis_time_s: the fastest eigenaxis manoeuvre's time [s]; an upper bound on the
            minimum time without power or energy bounds.
        time_estimate_s: t̂, the t_f guess and time scale [s].
        long_way: the plan goes the other way round (2π - θ about -axis; ``both_ways``).
    """

    scp: SCPResult
    axis: np.ndarray
    angle_deg: float
    final_time_s: float
    energy_J: float
    peak_power_W: float
    eigenaxis_time_s: float
    time_estimate_s: float = math.nan
    peak_rate_rad_s: float = math.nan
    peak_momentum_Nms: float = math.nan
    energy_nodes_J: float = math.nan
    peak_power_nodes_W: float = math.nan
    relative_defect: float = math.nan
    bounds_hold_between_nodes: bool | None = None
    bound_excess: dict = dataclasses.field(default_factory=dict)
    long_way: bool = False


def _bound_excess(profile: ContinuousProfile, vehicle: AgileImager, omega_max_rad_s,
                  power_max_W, energy_max_J) -> dict:
    pairs = {"momentum": (profile.peak_momentum_Nms, vehicle.wheel_momentum_max_Nms),
             "rate": (profile.peak_rate_rad_s, omega_max_rad_s),
             "power": (profile.peak_power_W, power_max_W),
             "energy": (profile.energy_J, energy_max_J)}
    return {name: value / bound - 1.0 for name, (value, bound) in pairs.items()
            if bound is not None and value > bound * (1.0 + BOUND_TOLERANCE)}


def judge_convergence(scp: SCPResult, problem: MinTimeSlewProblem, relative_defect: float,
                      excess: dict) -> SCPResult:
    """Downgrade a PTR convergence that the plan itself does not bear out (what "converged"
    means here, module docstring): ``scp`` itself, or a copy with ``converged`` false and the
    status "tf_at_floor", "defect_above_tolerance" or "converged_at_nodes".

    Args:
        scp: the PTR result; problem: the problem it solved (its t_f guess sets the floor).
        relative_defect: open-loop quaternion defect / sin(θ/2) [-].
        excess: {bound name: relative excess} of the bounds exceeded between the nodes.
    """
    if not scp.converged:
        return scp
    floor = TF_MIN_FRACTION * problem.t_f_guess_s
    if scp.t_f <= floor * (1.0 + 1e-6):
        status, why = "tf_at_floor", f"t_f = {scp.t_f:.6g} s is held at its floor {floor:.6g} s"
    elif not relative_defect <= DEFECT_TOLERANCE:
        status, why = "defect_above_tolerance", (
            f"open-loop defect {relative_defect:.2e} of the rotation exceeds "
            f"{DEFECT_TOLERANCE:g}")
    elif excess:
        status, why = "converged_at_nodes", "bounds hold at the nodes only: " + ", ".join(
            f"{name} exceeds its bound by {100 * e:.3g} % between nodes"
            for name, e in excess.items())
    else:
        return scp
    return dataclasses.replace(scp, status=status, converged=False,
                               message=f"PTR {scp.message}, but {why}")


def solve_min_time_slew(
    axis,
    angle_deg: float,
    *,
    vehicle: AgileImager | None = None,
    nodes: int = 30,
    omega_max_rad_s: float | None = None,
    power_max_W: float | None = None,
    energy_max_J: float | None = None,
    settings: PTRSettings | None = None,
    solver: str | None = None,
    continuous_bounds: bool = True,
    both_ways: bool | None = None,
) -> SlewResult:
    """Solve the rest-to-rest Minimum-Time Slew OCP from the identity to (axis, angle).

    Args:
        axis: Euler axis (3,), any nonzero length [-].
        angle_deg: rotation angle in [-360, 360] [deg]; reduced to (0, 180] about ±axis
            (``normalize_slew``), so the shorter way round is solved.
        vehicle: gyrostat; default ``AgileImager()`` (Table 3.1).
        nodes: K, >= 3.
        omega_max_rad_s: optional slew-rate bound (3.8) [rad/s].
        power_max_W: optional ADCS power bound (3.27) [W].
        energy_max_J: optional ADCS energy bound (3.28) [J].
        settings: ``PTRSettings``; default ``slew_settings`` (``SLEW_SETTINGS``, or
            ``BOUNDED_SLEW_SETTINGS`` with a power or energy bound).
        solver: "QOCO" or "CLARABEL"; overrides ``settings.solver`` when given.
        continuous_bounds: impose the bounds between the nodes (default) or, as the thesis,
            at the nodes only; either way they are checked in continuous time.
        both_ways: also solve from the rotation the other way round (2π - θ about -d, the
            same attitude) and keep the faster converged plan; None (default) does so from
            ``BOTH_WAYS_MIN_DEG`` on.

    Returns:
        A ``SlewResult``; check ``converged`` / ``status``.

    Raises:
        ValueError: for a bad axis or angle (``normalize_slew``) or nodes < 3.
    """
    vehicle = vehicle or AgileImager()
    try:
        axis, reduced_deg = normalize_slew(axis, angle_deg)
    except ValueError as exc:
        raise ValueError(f"solve_min_time_slew: {exc}") from None
    settings = settings or slew_settings(
        power_or_energy_bound=power_max_W is not None or energy_max_J is not None)
    if solver is not None:
        settings = dataclasses.replace(settings, solver=solver)
    angle_rad = math.radians(reduced_deg)
    q_final = axis_angle_to_quat(axis, angle_rad)
    if both_ways is None:
        both_ways = reduced_deg >= BOTH_WAYS_MIN_DEG
    attempts = []
    for long_way in ((False, True) if both_ways else (False,)):
        problem = MinTimeSlewProblem(vehicle, q_final, nodes, omega_max_rad_s,
                                     power_max_W=power_max_W, energy_max_J=energy_max_J,
                                     continuous_bounds=continuous_bounds, long_way=long_way)
        attempts.append(_evaluate(problem, solve_ptr(problem, settings), axis, reduced_deg))
    best = min(attempts, key=lambda a: (not a.converged, a.final_time_s
                                        if math.isfinite(a.final_time_s) else math.inf))
    if len(attempts) > 1:
        other = attempts[1] if best is attempts[0] else attempts[0]
        way = {False: "the short way", True: "the other way round"}
        best.scp = dataclasses.replace(
            best.scp, total_s=best.scp.total_s + other.scp.total_s,
            compile_s=best.scp.compile_s + other.scp.compile_s,
            defect_s=best.scp.defect_s + other.scp.defect_s,
            message=f"{best.scp.message}; {way[best.long_way]}, t_f {best.final_time_s:.6g} s, "
                    f"against {way[other.long_way]}: {other.status}, t_f "
                    f"{other.final_time_s:.6g} s")
    return best


def _evaluate(problem: MinTimeSlewProblem, result: SCPResult, axis, reduced_deg: float
              ) -> SlewResult:
    """The ``SlewResult`` of one PTR solve: continuous-time profile, defect and verdict."""
    vehicle, angle_rad = problem.vehicle, math.radians(reduced_deg)
    slew = SlewResult(result, axis, reduced_deg, result.t_f, math.nan, math.nan,
                      eigenaxis_time_s(vehicle, axis, angle_rad, problem.omega_max_rad_s),
                      problem.t_f_guess_s, long_way=problem.long_way)
    if result.x is None:
        return slew
    rho, tau, j_r = result.x[:, RHO_START:], result.u, vehicle.rotor_inertia_kg_m2
    profile = continuous_profile(result.t_f, tau, vehicle)
    excess = _bound_excess(profile, vehicle, problem.omega_max_rad_s, problem.power_max_W,
                           problem.energy_max_J)
    relative_defect = result.max_defect / math.sin(angle_rad / 2.0)
    slew.scp = judge_convergence(result, problem, relative_defect, excess)
    slew.energy_J, slew.peak_power_W = profile.energy_J, profile.peak_power_W
    slew.peak_rate_rad_s, slew.peak_momentum_Nms = (profile.peak_rate_rad_s,
                                                    profile.peak_momentum_Nms)
    slew.energy_nodes_J = float(adcs_energy_J(result.t, rho, tau, j_r))
    slew.peak_power_nodes_W = float(np.max(adcs_power_W(rho, tau, j_r)))
    slew.relative_defect = float(relative_defect)
    slew.bounds_hold_between_nodes, slew.bound_excess = not excess, excess
    return slew

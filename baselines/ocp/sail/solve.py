"""Minimum-time solar-sail rendezvous with a body on a circular orbit, implements (4.34)-(4.41).

Sun gravity plus the SRP of an ideal flat sail (C.145)-(C.151), inputs cone α and clock β with
the box bounds (4.37)-(4.38), rendezvous tolerances (4.39)-(4.40) as two second-order cones on
the terminal state, free t_f; solved with the PTR engine. The mission model (target
ephemeris, initial guess, target-phase rule, a lower bound on t_f) is
``baselines.ocp.sail.model``.

Choices where the thesis is silent (measured numbers: ``results/sail/README.md``):
    * The dynamics do not depend on time; the target only enters the terminal constraints, so
      no time state is added. Its ephemeris r_T(t_f), v_T(t_f) depends on the decision variable
      t_f and is linearised about the reference t̄_f with the circular orbit's own derivatives,
      r_T(t_f) ≈ r_T(t̄_f) + v_T(t̄_f)(t_f - t̄_f), v_T(t_f) ≈ v_T(t̄_f) + a_T(t̄_f)(t_f - t̄_f),
      a_T = -n_T^2 r_T; exact at a converged solution (zero step in t_f).
    * Designer units (2.74)-(2.77): r_0 = 1 AU, s_0 = 1 yr (the 1 AU orbital period), v_0 = r_0
      / s_0; the angles stay in radians (dimensionless), β centred on π: ū = [α, β - π], and
      (4.37)-(4.38) are the box |ᾱ| <= π/2, |β̄| <= π (the thesis' ranges, although (-α, β)
      and (α, β + π) give the same acceleration, so the clock range could be halved).
    * Tolerances ε_r = 1000 km and ε_v = 0.1 m/s (not stated in the thesis): on the 2 AU orbit
      n_T ε_r ≈ 0.07 m/s, so the two are of matched size. The subproblem enforces them with a
      1 % margin (``TOLERANCE_MARGIN``, 10 km) so that the open-loop propagation of the
      optimal inputs, which differs from the plan by the remaining defect (1e-10 to 4e-8 AU,
      i.e. up to ~6 km, after the polish below), still meets them.
    * Globalisation: the final position is very sensitive to the inputs (along-track drift:
      1° of cone angle held over the transfer moves the arrival point by ~0.16 AU), so the
      engine's quadratic trust-region penalty alone let early steps leave the linearisation's
      range and the iterates cycled on virtual control (w_tr from 1 to 1000 tried). An added
      hard trust region of 5° on every input and 5 % on t_f per iteration (box constraints,
      cone-free) made every case tried converge (a_c = 0.5-2 mm/s^2, 20-90 iterations).
    * Polish: the PTR test (2.141) at ε_tr = 1e-4 still allows a last step whose linearisation
      error, the solver's equality residuals and the RK4 error, all amplified along track,
      show up as ~1e-6 AU (150 km) of open-loop defect; a second ``solve_ptr`` from the
      converged solution with a 1000x trust-region weight, 1000x tighter tests ε_vc, ε_tr,
      30 RK4 steps per interval and Clarabel at 1e-12 tolerances (one to three iterations)
      brings it to ~1e-8 AU.
    * The sail starts at r = [1 AU, 0, 0] on a prograde circular ecliptic orbit; the target's
      ascending node is on the +x axis (Ω = 0) and its phase is its argument of latitude u_T0 at
      t = 0. The default phase (``phasing_target_phase_deg``) puts the target where the initial
      guess reaches the target radius, the sail counterpart of Hohmann phasing. With
      ``optimise_phase`` u_T0 becomes a decision variable (the optimal departure phase).
    * Initial guess: the locally semi-major-axis-optimal steering (α = atan(1/√2) ≈ 35.26°,
      β = 90°, the SRP's transverse part all tangential) propagated with RK4 until |r| reaches
      the target radius; that time is the t_f guess (short of the optimum: the guess arrives on
      an eccentric orbit).

Notation (SI units unless stated):
    x = [r, v] (6) SCI [m, m/s], u = [α, β] (2) [rad]                (C.146)-(C.147)
    a_c         characteristic acceleration [m/s^2] (C.141)
    r_T, v_T    target position and velocity, circular orbit of radius R_T, inclination i_T
    n_T         target mean motion sqrt(μ / R_T^3) [rad/s]
    ε_r, ε_v    rendezvous tolerances (4.39)-(4.40) [m], [m/s]
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from baselines.ocp.sail.model import (
    DEFAULT_POSITION_TOL_M,
    DEFAULT_VELOCITY_TOL_M_S,
    SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD,
    CircularTarget,
    angular_momentum_time_bound_s,
    initial_state,
    phasing_target_phase_deg,
    steering_guess,
)
from baselines.scp.engine import Guess, PTRSettings, Reference, SCPResult, SCPResultView, solve_ptr
from baselines.scp.subproblem import Scaling, SubproblemVariables
from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.solar_sail import sail_jacobians, sail_rhs
from sc_envs.spacecraft import SolarSail

__all__ = [
    "DEFAULT_POSITION_TOL_M",
    "DEFAULT_VELOCITY_TOL_M_S",
    "INPUT_BOUND_RAD",
    "INPUT_SCALE_RAD",
    "SAIL_PTR_SETTINGS",
    "SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD",
    "TOLERANCE_MARGIN",
    "CircularTarget",
    "SailRendezvousProblem",
    "SailResult",
    "angular_momentum_time_bound_s",
    "phasing_target_phase_deg",
    "solve_sail_rendezvous",
    "steering_guess",
]

#: PTR settings of the first stage (measured at K = 80: 23-32 iterations for a_c = 0.5, 1-2
#: mm/s^2, 84 at 0.75 mm/s^2).
SAIL_PTR_SETTINGS = PTRSettings(max_iterations=100, w_vc=1e4, w_tr=1.0, eps_vc=1e-4,
                                eps_tr=1e-4, compute_defect=False)
#: Relative margin by which the subproblem tightens ε_r and ε_v [-].
TOLERANCE_MARGIN = 0.01
#: Polish stage: trust-region weight factor, tighter convergence tests, iteration limit, and
#: Clarabel at tight tolerances (measured: its equality residuals are ~10x below QOCO's at
#: 1e-10, which matters because along-track drift amplifies them over the transfer).
_POLISH_TRUST_FACTOR = 1e3
_POLISH_TEST_FACTOR = 1e-3
_POLISH_ITERATIONS = 10
#: RK4 steps per interval of the polish discretisation: at 10 the RK4 error, amplified along
#: track, reached ~80 km of open-loop defect at a_c = 1.25 mm/s^2; at 30 it is ~1 km.
_POLISH_RK4_SUBSTEPS = 30
_POLISH_SOLVER = "CLARABEL"
_POLISH_SOLVER_OPTIONS = {"tol_feas": 1e-12, "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12}
#: Lower bound on t_f as a fraction of the guess (keeps early iterates positive).
_TF_MIN_FRACTION = 0.2
#: Hard trust region: largest input change [rad] and relative t_f change per iteration.
_INPUT_STEP_RAD = float(np.deg2rad(5.0))
_TF_STEP_FRACTION = 0.05
#: Input scale [rad] and half-ranges of (4.37)-(4.38) about their centres (0, π) [rad].
INPUT_SCALE_RAD = 1.0
INPUT_BOUND_RAD = np.array([0.5 * np.pi, np.pi])
#: Trust-region weight on the target phase u_T0 [1/rad^2] when it is a decision variable.
_PHASE_TRUST_WEIGHT = 1.0
_DAY_S = 86_400.0


def _sail_scaling() -> Scaling:
    """Designer units (2.74)-(2.77) with r_0 = 1 AU; angles in rad, β centred on π."""
    s0 = 2.0 * np.pi * np.sqrt(AU_M**3 / MU_SUN_M3_S2)  # (2.75): one year [s]
    v0 = AU_M / s0  # (2.76)
    return Scaling(np.array([AU_M] * 3 + [v0] * 3), np.zeros(6),
                   np.full(2, INPUT_SCALE_RAD), np.array([0.0, np.pi]), s0)


class SailRendezvousProblem:
    """``SCPProblem`` of the minimum-time sail rendezvous (4.34)-(4.41).

    Args:
        sail: sail parameters (characteristic acceleration).
        target: the ``CircularTarget``.
        nodes: K >= 3.
        position_tol_m, velocity_tol_m_s: ε_r, ε_v of (4.39)-(4.40) [m], [m/s].
        guess: S^0; default ``steering_guess``.
        free_phase: make the target phase u_T0 a decision variable (with a trust-region
            penalty of weight ``_PHASE_TRUST_WEIGHT``); ``phase_rad`` holds its last value.
    """

    free_final_time = True
    nx = 6
    nu = 2

    def __init__(self, sail: SolarSail, target: CircularTarget, nodes: int = 80,
                 position_tol_m: float = DEFAULT_POSITION_TOL_M,
                 velocity_tol_m_s: float = DEFAULT_VELOCITY_TOL_M_S,
                 guess: Guess | None = None, free_phase: bool = False) -> None:
        if int(nodes) != nodes or nodes < 3:
            raise ValueError(f"SailRendezvousProblem: nodes must be an integer >= 3, "
                             f"got {nodes!r}")
        for name, value in (("position_tol_m", position_tol_m),
                            ("velocity_tol_m_s", velocity_tol_m_s)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"SailRendezvousProblem: {name} must be positive, "
                                 f"got {value!r}")
        self.sail, self.target, self.nodes = sail, target, int(nodes)
        self.position_tol_m, self.velocity_tol_m_s = float(position_tol_m), float(velocity_tol_m_s)
        self.scaling = _sail_scaling()
        self.x_initial = initial_state()
        self.guess = guess or steering_guess(sail, target.radius_m, self.nodes)
        self.free_phase = bool(free_phase)
        self.phase_rad = target.phase_rad  # the reference u_T0 of the current iteration

    def dynamics(self, x, u):
        return sail_rhs(x, u, self.sail)  # (4.35)-(4.36)

    def jacobians(self, x, u):
        return sail_jacobians(x, u, self.sail)

    def cache_key(self) -> tuple:
        return (self.free_phase,)  # everything else instance-specific is a parameter

    def build(self, v: SubproblemVariables):
        n = self.nodes
        x_initial = cp.Parameter(6, name="x_initial_bar")
        # target at t_f, linear in t̄_f (and u_T0): X̄_T ≈ offset + slope t̄_f + slope_φ u_T0
        target_offset = cp.Parameter(6, name="target_offset_bar")
        target_slope = cp.Parameter(6, name="target_slope_bar")
        tol_r = cp.Parameter(nonneg=True, name="eps_r_bar")
        tol_v = cp.Parameter(nonneg=True, name="eps_v_bar")
        tf_min = cp.Parameter(nonneg=True, name="tf_min_bar")
        u_ref = cp.Parameter((n, 2), name="u_ref_bar")
        tf_ref = cp.Parameter(nonneg=True, name="tf_ref_bar")
        target = target_offset + cp.multiply(target_slope, v.tf)
        handles = {"x_initial": x_initial, "target_offset": target_offset,
                   "target_slope": target_slope, "tol_r": tol_r, "tol_v": tol_v,
                   "tf_min": tf_min, "u_ref": u_ref, "tf_ref": tf_ref}
        objective = v.tf  # (4.34): t_f in years
        if self.free_phase:
            phase = cp.Variable(name="target_phase_rad")
            phase_slope = cp.Parameter(6, name="target_phase_slope_bar")
            phase_ref = cp.Parameter(name="target_phase_ref_rad")
            target = target + phase_slope * phase
            objective = objective + _PHASE_TRUST_WEIGHT * cp.square(phase - phase_ref)
            handles.update(phase=phase, phase_slope=phase_slope, phase_ref=phase_ref)
        terminal = v.x[n - 1, :] - target
        constraints = [
            v.x[0, :] == x_initial,                       # (4.41)
            cp.abs(v.u) <= INPUT_BOUND_RAD / INPUT_SCALE_RAD,  # (4.37)-(4.38), scaled box
            cp.norm(terminal[0:3], 2) <= tol_r,           # (4.39)
            cp.norm(terminal[3:6], 2) <= tol_v,           # (4.40)
            v.tf >= tf_min,
            cp.abs(v.u - u_ref) <= _INPUT_STEP_RAD / INPUT_SCALE_RAD,   # hard trust region
            cp.abs(v.tf - tf_ref) <= _TF_STEP_FRACTION * tf_ref,
        ]
        return objective, constraints, handles

    def target_linearisation(self, t_f_ref_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Scaled target state about (t̄_f, u_T0): X̄_T ≈ offset + slope t̄_f + slope_φ u_T0.

        slope = dX̄_T/dt̄_f = s_t S_x⁻¹ [v_T; a_T], slope_φ = dX̄_T/du_T0 = S_x⁻¹ [v_T; a_T] / n_T
        (the phase enters as u_T0 + n_T t); offset makes the expansion exact at the reference.
        With a fixed phase the u_T0 term is a constant and folded into the offset.
        """
        s = self.scaling
        target = dataclasses.replace(self.target, phase_rad=self.phase_rad)
        r, vel, acc = target.state(t_f_ref_s)
        value = s.scale_x(np.concatenate([r, vel]))
        rate = np.concatenate([vel, acc]) / s.x_scale
        slope = rate * s.time_scale_s
        phase_slope = rate / target.mean_motion_rad_s
        offset = value - slope * (t_f_ref_s / s.time_scale_s)
        if self.free_phase:
            offset = offset - phase_slope * self.phase_rad
        return offset, slope, phase_slope

    def update(self, handles, reference: Reference) -> None:
        s = self.scaling
        if self.free_phase and not self._first_update:
            self.phase_rad = float(handles["phase"].value)
        self._first_update = False
        handles["x_initial"].value = s.scale_x(self.x_initial)
        offset, slope, phase_slope = self.target_linearisation(reference.t_f)
        handles["target_offset"].value = offset
        handles["target_slope"].value = slope
        if self.free_phase:
            handles["phase_slope"].value = phase_slope
            handles["phase_ref"].value = self.phase_rad
        keep = 1.0 - TOLERANCE_MARGIN
        handles["tol_r"].value = keep * self.position_tol_m / s.x_scale[0]
        handles["tol_v"].value = keep * self.velocity_tol_m_s / s.x_scale[3]
        handles["u_ref"].value = reference.u_bar
        handles["tf_ref"].value = reference.tf_bar
        handles["tf_min"].value = _TF_MIN_FRACTION * self.guess.t_f / s.time_scale_s

    def initial_guess(self) -> Guess:
        self.phase_rad = self.target.phase_rad
        self._first_update = True
        return self.guess


@dataclass
class SailResult(SCPResultView):
    """A solved sail rendezvous: the engine's ``SCPResult`` and rendezvous metrics.

    Attributes:
        scp: the combined ``SCPResult`` of both stages (trajectory t [s], x [m, m/s], u [rad];
            ``max_defect`` and ``x_propagated`` from the open-loop solve_ivp propagation).
        target: the ``CircularTarget`` (its phase the optimised one with ``optimise_phase``).
        sail: the ``SolarSail``.
        final_time_s: t_f [s].
        pos_err_m, vel_err_m_s: |r - r_T|, |v - v_T| at t_f of the open-loop propagation of
            the optimal FOH inputs [m], [m/s] (NaN if not propagated).
        guess_time_s: t_f of the initial guess [s].
        cone_mid_median_deg, cone_mid_iqr_deg: median and interquartile range of |α| over the
            nodes of the middle half of the transfer (0.25 <= t / t_f <= 0.75) [deg].
        time_bound_s: ``angular_momentum_time_bound_s`` with the propagated r_min [s].
        position_tol_m, velocity_tol_m_s: ε_r, ε_v [m], [m/s].
        polish_iterations: iterations of the polish stage (included in ``scp.iterations``).
    """

    scp: SCPResult
    target: CircularTarget
    sail: SolarSail
    final_time_s: float
    pos_err_m: float
    vel_err_m_s: float
    guess_time_s: float
    cone_mid_median_deg: float
    cone_mid_iqr_deg: float
    time_bound_s: float
    position_tol_m: float
    velocity_tol_m_s: float
    polish_iterations: int


    @property
    def final_time_days(self) -> float:
        return self.final_time_s / _DAY_S

    @property
    def target_phase_deg(self) -> float:
        return float(np.rad2deg(self.target.phase_rad) % 360.0)


def _cone_statistics(t: np.ndarray, cone_rad: np.ndarray) -> tuple[float, float]:
    tau = t / t[-1]
    mid = np.abs(np.rad2deg(cone_rad[(tau >= 0.25) & (tau <= 0.75)]))
    q1, med, q3 = np.percentile(mid, [25, 50, 75])
    return float(med), float(q3 - q1)


def _polish_settings(settings: PTRSettings) -> PTRSettings:
    return dataclasses.replace(
        settings, w_tr=settings.w_tr * _POLISH_TRUST_FACTOR,
        eps_vc=settings.eps_vc * _POLISH_TEST_FACTOR,
        eps_tr=settings.eps_tr * _POLISH_TEST_FACTOR, max_iterations=_POLISH_ITERATIONS,
        rk4_substeps=max(settings.rk4_substeps, _POLISH_RK4_SUBSTEPS), solver=_POLISH_SOLVER,
        fallback_solver="QOCO", solver_options=_POLISH_SOLVER_OPTIONS, compute_defect=True)


def _combine(first: SCPResult, polish: SCPResult) -> SCPResult:
    """One ``SCPResult`` of both stages: converged only if both are; histories concatenated."""
    history = list(first.history) + [
        dataclasses.replace(rec, iteration=first.iterations + rec.iteration)
        for rec in polish.history]
    if not first.converged:
        status, message = first.status, f"stage 1: {first.message}; polish: {polish.message}"
    else:
        status, message = polish.status, f"stage 1: {first.message}; polish: {polish.message}"
    return dataclasses.replace(
        polish, status=status, converged=first.converged and polish.converged, message=message,
        iterations=len(history), history=history, compile_s=first.compile_s + polish.compile_s,
        total_s=first.total_s + polish.total_s)


def solve_sail_rendezvous(
    *,
    char_accel_m_s2: float = SolarSail().characteristic_accel_m_s2,
    target_radius_au: float = 2.0,
    target_inclination_deg: float = 5.0,
    target_phase_deg: float | None = None,
    optimise_phase: bool = False,
    nodes: int = 80,
    position_tol_m: float = DEFAULT_POSITION_TOL_M,
    velocity_tol_m_s: float = DEFAULT_VELOCITY_TOL_M_S,
    settings: PTRSettings | None = None,
    solver: str | None = None,
) -> SailResult:
    """Solve the minimum-time rendezvous (4.34)-(4.41) from a 1 AU circular ecliptic orbit.

    Two ``solve_ptr`` stages: ``settings`` (default ``SAIL_PTR_SETTINGS``), then the polish
    stage from its solution (see the module docstring).

    Args:
        char_accel_m_s2: a_c [m/s^2], > 0 (default ``SolarSail``'s 1 mm/s^2).
        target_radius_au: target orbit radius [AU], > 1 (an outward transfer).
        target_inclination_deg: target inclination to the ecliptic [deg], |i| < 90.
        target_phase_deg: target argument of latitude at t = 0 [deg] (node on the sail's
            start direction); None for ``phasing_target_phase_deg``. With ``optimise_phase``
            the starting value of the phase.
        optimise_phase: make the phase a decision variable (optimal departure phase).
        nodes: K, >= 3.
        position_tol_m, velocity_tol_m_s: ε_r [m], ε_v [m/s].
        settings: ``PTRSettings`` of the first stage.
        solver: "QOCO" or "CLARABEL"; overrides ``settings.solver`` when given.

    Returns:
        A ``SailResult``; check ``converged``.

    Raises:
        ValueError: for non-physical arguments, or when the guess cannot reach the target.
    """
    for name, value in (("char_accel_m_s2", char_accel_m_s2),
                        ("target_radius_au", target_radius_au)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"solve_sail_rendezvous: {name} must be positive, got {value!r}")
    if not target_radius_au > 1.0:
        raise ValueError(f"solve_sail_rendezvous: target_radius_au must exceed 1 (outward "
                         f"transfer), got {target_radius_au!r}")
    if not (np.isfinite(target_inclination_deg) and abs(target_inclination_deg) < 90.0):
        raise ValueError(f"solve_sail_rendezvous: target_inclination_deg must be in (-90, 90), "
                         f"got {target_inclination_deg!r}")
    if int(nodes) != nodes or nodes < 3:
        raise ValueError(f"solve_sail_rendezvous: nodes must be an integer >= 3, got {nodes!r}")
    if target_phase_deg is not None and not np.isfinite(target_phase_deg):
        raise ValueError(f"solve_sail_rendezvous: target_phase_deg must be finite, "
                         f"got {target_phase_deg!r}")
    sail = SolarSail(characteristic_accel_m_s2=float(char_accel_m_s2))
    radius_m = float(target_radius_au) * AU_M
    guess = steering_guess(sail, radius_m, int(nodes))
    if target_phase_deg is None:
        target_phase_deg = phasing_target_phase_deg(sail, radius_m, guess)
    target = CircularTarget(radius_m, np.deg2rad(target_inclination_deg), 0.0,
                            np.deg2rad(target_phase_deg))
    settings = settings or SAIL_PTR_SETTINGS
    if solver is not None:
        settings = dataclasses.replace(settings, solver=solver)
    problem = SailRendezvousProblem(sail, target, nodes, position_tol_m, velocity_tol_m_s,
                                    guess=guess, free_phase=optimise_phase)
    first = solve_ptr(problem, dataclasses.replace(settings, compute_defect=False))
    guess_time_s = problem.guess.t_f
    if first.x is None:  # no subproblem solved
        scp, polish_iterations = first, 0
    else:
        target = dataclasses.replace(target, phase_rad=problem.phase_rad)
        polish_problem = SailRendezvousProblem(
            sail, target, nodes, position_tol_m, velocity_tol_m_s,
            guess=Guess(first.x, first.u, first.t_f))
        polish = solve_ptr(polish_problem, _polish_settings(settings))
        scp, polish_iterations = _combine(first, polish), polish.iterations
    pos_err = vel_err = median = iqr = bound = float("nan")
    if scp.x is not None:
        median, iqr = _cone_statistics(scp.t, scp.u[:, 0])
        states = scp.x_propagated if scp.x_propagated is not None else scp.x
        if scp.x_propagated is not None:
            r_t, v_t, _ = target.state(scp.t_f)
            pos_err = float(np.linalg.norm(states[-1, :3] - r_t))
            vel_err = float(np.linalg.norm(states[-1, 3:] - v_t))
        r_min = float(np.min(np.linalg.norm(states[:, :3], axis=1)))
        bound = angular_momentum_time_bound_s(char_accel_m_s2, target, r_min, position_tol_m,
                                              velocity_tol_m_s)
    return SailResult(scp, target, sail, scp.t_f, pos_err, vel_err, guess_time_s, median, iqr,
                      bound, position_tol_m, velocity_tol_m_s, polish_iterations)

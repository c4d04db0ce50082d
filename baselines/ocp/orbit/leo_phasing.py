"""Centralised minimum-time phasing of a LEO constellation, implements (5.1)-(5.15), with PTR.

N satellites start from one state on a circular equatorial orbit (Sec. 5.2 example: N = 4,
600 km, 300-900 km band, the Sec. 4.2 propulsion) and must end equally spaced by 2π/N on
that circular orbit, in one plane, in minimum time. Two-body dynamics and thrust (5.2)-(5.4);
bands (5.5)-(5.7); per satellite terminal radius, circularity and radial speed (5.8)-(5.10)
as in ``orbit_raise``; (5.11) read with the fixed target-plane normal (C.106); plane (5.12)
as (C.112) with eps_h = 0.01 deg; spacing (5.13) as (C.115) with slacks d penalised by
w_d ||d||_1 (C.116). Satellites are coupled only through (5.13) and the objective.

Minimum time uses the fixed-t_f minimum-peak-thrust iteration of ``orbit_raise`` (its
module docstring explains why): σ = max over satellites and nodes of ||T|| / T_max is
minimised at fixed t_f, then t_f <- t_f σ^(1/2) (a phase change grows as thrust × t_f², so
σ t_f² is nearly invariant), until |σ - 1| <= SIGMA_TOLERANCE.

Two solution methods (``solve_leo_phasing(method=...)``): "centralized", one PTR problem
over the stacked 7N-state exactly as (5.1)-(5.15) (``LeoPhasingProblem``); "separable"
(default), the same problem with one more constraint, the constellation's mean along-track
phase equal to that of a coasting satellite: (5.13) then splits into one final-direction
constraint per satellite and the problem into N 7-state problems sharing t_f
(``SatellitePhaseProblem``). Why: the engine writes the dynamics as dense (7N x 7N)
parameter blocks, and cvxpy's compile of the centralized thesis case (N = 4, K = 307) asked
for a 32.5 GiB array (measured; ``baselines.scp.ptr_memory`` gives the formula the CLI
checks before any work); the centralized form is used for small cases (the tests solve N = 3
both ways: t_f 22.59 h centralized, 22.70 h separable). Both subproblems are in
``leo_phasing_problems``.

Choices where the thesis is silent:
    * Initial guess (Fig. 5.2 style): zero radial and normal thrust, a bang-bang tangential
      profile per satellite, +-T_max |Δθ_i| / Δθ_max, reversing at t_f / 2, with target
      phase offsets Δθ_i = (i - (N - 1)/2) 2π/N about the mean (satellites behind thrust
      forward first: a higher orbit is slower). Guess t_f = sqrt(4 Δθ_max a / (3 a_T)), the
      bang-bang time of the linearised along-track drift θ'' = -3 a_T / a.
    * (5.13) constrains cos θ, which does not tell θ from -θ; the guess fixes the order.
    * The altitude band is any 0 < LOW < HIGH [km] (``transfer.validate_band_km``),
      default the thesis' 300-900 km, with the orbit strictly inside.
    * Nodes: 12 per revolution (an FOH chord of 30 deg keeps 98.9 % of the mean thrust, and
      the subproblem of the 28-state stack stays small enough to solve in seconds).

Notation:
    x = [x_1, ..., x_N], x_i = [r_i, v_i, m_i] ECI (7N,); u = [T_1, ..., T_N] ECI (3N,) [N]
    θ_des = 2π/N; ĥ_des = initial orbit normal; σ peak thrust fraction [-]
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from baselines.ocp.orbit.blocks import MU
from baselines.ocp.orbit.check import OpenLoopCheck, open_loop_check
from baselines.ocp.orbit.guess import rtn_profile_guess
from baselines.ocp.orbit.leo_phasing_problems import (
    PHASING_PTR_SETTINGS,
    LeoPhasingProblem,
    SatellitePhaseProblem,
)
from baselines.ocp.orbit.min_time import MinimumTimeResult, minimum_time_iteration
from baselines.ocp.orbit.transfer import validate_band_km
from baselines.scp.engine import Guess, PTRSettings, SCPResult, solve_ptr
from sc_envs.constants import R_EARTH_M
from sc_envs.dynamics import orbit_geometry as geo
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["DEFAULT_PHASING_BAND_KM", "PHASING_BYTES_PER_SATELLITE_NODE",
           "PHASING_PTR_SETTINGS", "LeoPhasingProblem", "LeoPhasingResult",
           "SatellitePhaseProblem", "default_phasing_nodes", "phasing_guess_time_s",
           "solve_leo_phasing", "spacing_history"]

#: The thesis' altitude band (5.5) of the Sec. 5.2 example [km].
DEFAULT_PHASING_BAND_KM = (300.0, 900.0)
#: Memory of the solve's own per-satellite arrays (guesses, results, the stacked open-loop
#: check and coast) per satellite and node [bytes]: measured ru_maxrss of two-iteration
#: separable solves at K = 100, N = 3 / 12 / 48: 122.6 / 125.2 / 140.4 MB, i.e. 4.2 kB per
#: satellite and node from N = 12 to 48; twice that for margin.
PHASING_BYTES_PER_SATELLITE_NODE = 8.0e3


def _offsets(n: int) -> np.ndarray:
    """Target phase offsets Δθ_i = (i - (N - 1)/2) 2π/N about the mean [rad] (N,)."""
    return (np.arange(n) - 0.5 * (n - 1)) * 2.0 * math.pi / n


def phasing_guess_time_s(n: int, radius_m: float, vehicle: LowThrustSmallsat) -> float:
    """Guess t_f = sqrt(4 Δθ_max a / (3 a_T)), the bang-bang time of the linearised
    along-track drift θ'' = -3 a_T / a for the largest offset (module docstring) [s]."""
    accel = 3.0 * vehicle.thrust_max_N / vehicle.wet_mass_kg / radius_m
    return math.sqrt(4.0 * float(np.max(np.abs(_offsets(n)))) / accel)


def default_phasing_nodes(n: int, altitude_km: float, vehicle: LowThrustSmallsat | None = None,
                          nodes_per_revolution: int = 12) -> int:
    """K of ``solve_leo_phasing`` without ``nodes``: ``nodes_per_revolution`` x the guess'
    revolutions, + 1."""
    radius = R_EARTH_M + altitude_km * 1e3
    t_f = phasing_guess_time_s(n, radius, vehicle or LowThrustSmallsat())
    revolutions = t_f / (2.0 * math.pi * math.sqrt(radius**3 / MU))
    return math.ceil(revolutions * nodes_per_revolution) + 1

def _combine(results: list[SCPResult]) -> SCPResult:
    """The satellites' ``SCPResult``s as one over the stacked state (no history)."""
    ok = all(r.converged for r in results)
    worst = next((r for r in results if not r.converged), results[0])
    combined = SCPResult(worst.status, ok, "; ".join(f"sat {i + 1}: {r.message}"
                                                     for i, r in enumerate(results)),
                         sum(r.iterations for r in results), [],
                         sum(r.compile_s for r in results), sum(r.total_s for r in results))
    if all(r.x is not None for r in results):
        combined.t, combined.t_f = results[0].t, results[0].t_f
        combined.x = np.concatenate([r.x for r in results], axis=1)
        combined.u = np.concatenate([r.u for r in results], axis=1)
    return combined


def spacing_history(x: np.ndarray, n: int, h_des) -> np.ndarray:
    """Signed angle from satellite i to i+1 about ĥ_des, (n_t, N-1) [rad]."""
    xs = np.asarray(x).reshape(len(x), n, 7)
    r_i, r_j = xs[:, :-1, 0:3], xs[:, 1:, 0:3]
    sin = np.einsum("i,tki->tk", np.asarray(h_des), np.cross(r_i, r_j))
    cos = np.einsum("tki,tki->tk", r_i, r_j)
    return np.arctan2(sin, cos)


@dataclass
class LeoPhasingResult(MinimumTimeResult):
    """A solved phasing: ``scp`` (``SCPResult``) and the acceptance figures (totals and
    defect: ``MinimumTimeResult``).

    Attributes:
        n: N; final_time_s: t_f [s]; propellant_kg: per satellite, from the propagation (N,).
        spacing_err_deg_max: max over neighbours and over 10 coasting orbits after t_f of
            | |θ_i| - 360/N | [deg]; e_max_coast: largest e over that coast [-].
        check: ``OpenLoopCheck`` of the manoeuvre; coast_t, coast_x: the coast propagation.
        time_updates: one dict per fixed-t_f solve (see ``orbit_raise``); wall_time_s [s].
    """

    scp: SCPResult
    problem: LeoPhasingProblem
    n: int
    final_time_s: float
    propellant_kg: np.ndarray
    spacing_err_deg_max: float
    e_max_coast: float
    check: OpenLoopCheck | None
    coast_t: np.ndarray | None
    coast_x: np.ndarray | None
    time_updates: list
    wall_time_s: float = math.nan
    method: str = "separable"


def _coast(problem: LeoPhasingProblem, x_f: np.ndarray, orbits: float = 10.0):
    """Zero-thrust propagation of all satellites for ``orbits`` periods at r_des."""
    period = 2.0 * math.pi * math.sqrt(problem.radius_m**3 / MU)
    t = np.linspace(0.0, orbits * period, int(orbits * 48) + 1)

    def rhs(_t, x):
        return problem.dynamics(x, np.zeros(problem.nu))

    sol = solve_ivp(rhs, (0.0, t[-1]), x_f, method="DOP853", rtol=1e-10, atol=1e-6, t_eval=t)
    return sol.t, sol.y.T


def solve_leo_phasing(n: int = 4, *, altitude_km: float = 600.0, nodes: int | None = None,
                      settings: PTRSettings | None = None,
                      band_km: tuple[float, float] = DEFAULT_PHASING_BAND_KM,
                      vehicle: LowThrustSmallsat | None = None,
                      nodes_per_revolution: int = 12,
                      method: str = "separable") -> LeoPhasingResult:
    """Solve the minimum-time phasing of N satellites on a circular equatorial orbit.

    Args:
        n: N >= 2; altitude_km: circular altitude [km]; band_km: (5.5) [km].
        nodes: K (default ``nodes_per_revolution`` x revolutions of the guess).
        settings: default ``PHASING_PTR_SETTINGS``; vehicle: default ``LowThrustSmallsat()``.
        method: "centralized", one PTR problem over the stacked 7N-state (5.1)-(5.15), or
            "separable" (default): the same problem with the constellation's mean
            along-track phase fixed to that of a coasting satellite, which splits it into N
            7-state problems (``SatellitePhaseProblem``) sharing t_f. Reason: the engine
            writes dense (7N x 7N) dynamics parameters, and cvxpy's compile of the
            centralized N = 4 thesis case (K = 307) asked for a 32.5 GiB array (measured).

    Raises:
        ValueError: for N < 2, a bad band (``transfer.validate_band_km``), an
            altitude outside it, nodes < 3 or an unknown method.
    """
    if method not in ("centralized", "separable"):
        raise ValueError(f"method must be 'centralized' or 'separable', got {method!r}")
    if int(n) != n or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    band_km = validate_band_km(band_km)
    if not (math.isfinite(altitude_km) and band_km[0] < altitude_km < band_km[1]):
        raise ValueError(f"altitude_km must lie strictly inside band_km {band_km}, "
                         f"got {altitude_km!r}")
    if nodes is not None and (int(nodes) != nodes or nodes < 3):
        raise ValueError(f"nodes must be an integer >= 3, got {nodes!r}")
    wall_start = time.perf_counter()
    n, vehicle = int(n), vehicle or LowThrustSmallsat()
    settings = settings or PHASING_PTR_SETTINGS
    radius = R_EARTH_M + altitude_km * 1e3
    r, v = circular_elements_to_rv(radius, 0.0, 0.0, 0.0, MU)
    x0_one = np.concatenate([r, v, [vehicle.wet_mass_kg]])
    x0 = np.tile(x0_one, n)
    offsets = _offsets(n)
    t_f = phasing_guess_time_s(n, radius, vehicle)
    nodes = int(nodes or default_phasing_nodes(n, altitude_km, vehicle, nodes_per_revolution))
    tau = np.linspace(0.0, 1.0, nodes)
    profiles = []
    for offset in offsets:
        level = -np.sign(offset) * abs(offset) / np.max(np.abs(offsets)) * vehicle.thrust_max_N
        tangential = np.where(tau < 0.5, level, -level)
        profiles.append(np.stack([np.zeros(nodes), tangential, np.zeros(nodes)], axis=1))
    dry = vehicle.wet_mass_kg - vehicle.propellant_mass_kg
    base_time = t_f

    r_min, r_max = R_EARTH_M + band_km[0] * 1e3, R_EARTH_M + band_km[1] * 1e3
    h_des = geo.normal_unit(r, v)
    r_hat0 = r / np.linalg.norm(r)
    mean_motion = math.sqrt(MU / radius**3)

    def solve_at(t_f):
        scale = (base_time / t_f) ** 2  # the guess' phase change is ∝ thrust × t_f²
        guesses = [rtn_profile_guess(x0_one, t_f, prof * scale, vehicle, False, nodes)
                   for prof in profiles]
        guess = Guess(np.concatenate([g.x for g in guesses], axis=1),
                      np.concatenate([g.u for g in guesses], axis=1), t_f)
        problem = LeoPhasingProblem(x0, n, radius, r_min, r_max, vehicle, dry, guess)
        if method == "centralized":
            result = solve_ptr(problem, settings)
        else:
            parts = []
            for g, offset in zip(guesses, offsets, strict=True):
                angle = mean_motion * t_f + offset  # coasting reference, then Δθ_i
                target = math.cos(angle) * r_hat0 + math.sin(angle) * np.cross(h_des, r_hat0)
                parts.append(solve_ptr(SatellitePhaseProblem(
                    x0_one, radius, r_min, r_max, vehicle, dry, g, target, h_des), settings))
            result = _combine(parts)
        if result.u is None:
            return result, problem, math.nan
        peak = np.max(np.linalg.norm(result.u.reshape(nodes, n, 3), axis=-1))
        return result, problem, float(peak / vehicle.thrust_max_N)

    result, problem, updates = minimum_time_iteration(solve_at, t_f, exponent=0.5)
    check = coast_t = coast_x = None
    spacing_err = e_max = math.nan
    propellant = np.full(n, math.nan)
    if result.x is not None:
        check = open_loop_check(problem.dynamics, x0, result.u, result.t_f,
                                vehicle.thrust_max_N, n_sat=n)
        x_f = check.x_nodes[-1]
        propellant = vehicle.wet_mass_kg - x_f.reshape(n, 7)[:, 6]
        coast_t, coast_x = _coast(problem, x_f)
        gaps = np.abs(spacing_history(coast_x, n, problem.h_des))
        spacing_err = float(np.degrees(np.max(np.abs(gaps - 2.0 * math.pi / n))))
        cx = coast_x.reshape(len(coast_x), n, 7)
        e_max = float(np.max(geo.eccentricity(cx[..., 0:3], cx[..., 3:6], MU)))
    return LeoPhasingResult(result, problem, n, result.t_f, propellant, spacing_err, e_max,
                            check, coast_t, coast_x, updates, time.perf_counter() - wall_start,
                            method)

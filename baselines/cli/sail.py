"""``sc-baselines solve sail``: the minimum-time solar-sail rendezvous (4.34)-(4.41).

    sc-baselines solve sail [--char-accel-mm-s2 1.0] [--nodes 80] [--target-phase-deg DEG]
                            [--optimise-phase] [--solver qoco|clarabel] [--max-iterations N]
                            [--plots DIR] [--out FILE.json] [--json] [--verbose]

``--out`` writes the record with the trajectory (node times, states, cone and clock angles);
``--verbose`` prints the PTR iterations and the solver's log on stderr.

``add_solve_sail_arguments`` adds the options to a subcommand parser and ``run_solve_sail``
runs it (``COMMANDS``). Exit codes (``baselines.cli.outcome``): 2 for a mistake the user can
fix (a ``UsageError`` raised before any work: flag values, output paths, a K that cannot fit
in memory), 1 for a solve that failed or did not converge (one stderr line, ``status`` and
``message`` in the record), 0 otherwise.
"""

from __future__ import annotations

import argparse

from baselines.cli.command import Command, add_result_flags, add_solver_flag
from baselines.cli.outcome import check_outputs, number_text, solve_and_finish, trajectory_record
from baselines.common.argtypes import finite_float
from baselines.common.errors import UsageError
from baselines.common.jsonio import finite_or_none

__all__ = ["COMMANDS", "add_solve_sail_arguments", "run_solve_sail", "sail_record"]

#: The sail problem's own parameters per node besides the engine's: ū_ref of the hard
#: trust region (2) (see ``baselines.scp.ptr_memory``).
_SAIL_ENTRIES_PER_NODE = 2


def add_solve_sail_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``solve sail`` options to ``parser``; defaults are the thesis example."""
    parser.add_argument("--char-accel-mm-s2", type=finite_float, default=1.0, metavar="X",
                        help="characteristic acceleration a_c > 0 [mm/s^2] (default 1.0; the "
                        "thesis does not state it)")
    parser.add_argument("--nodes", type=int, default=80, metavar="K",
                        help="temporal nodes K >= 3 (default 80)")
    parser.add_argument("--target-radius-au", type=finite_float, default=2.0, metavar="AU",
                        help="target circular orbit radius > 1 [AU] (default 2.0)")
    parser.add_argument("--target-inclination-deg", type=finite_float, default=5.0,
                        metavar="DEG", help="target inclination to the ecliptic in (-90, 90) "
                        "[deg] (default 5.0)")
    parser.add_argument("--target-phase-deg", type=finite_float, default=None, metavar="DEG",
                        help="target argument of latitude at t = 0 [deg] (default: where the "
                        "initial guess reaches the target radius)")
    parser.add_argument("--optimise-phase", action="store_true",
                        help="make the target phase a decision variable (optimal departure)")
    add_solver_flag(parser, "qoco")
    parser.add_argument("--max-iterations", type=int, default=100, metavar="N",
                        help="N_max >= 1 of the first PTR stage (default 100)")
    add_result_flags(parser, "write Figs. 4.10-4.18 analogues (PNG) into DIR")
    return parser


def sail_record(result, nodes: int, solver: str) -> dict:
    """The JSON record of a ``SailResult`` (SI units in the key names)."""
    import numpy as np

    from baselines.ocp.sail.solve import SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD

    scp = result.scp
    history = scp.history
    return {
        "problem": "sail",
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "iterations": scp.iterations,
        "polish_iterations": result.polish_iterations,
        "char_accel_m_s2": result.sail.characteristic_accel_m_s2,
        "nodes": nodes,
        "solver": solver,
        "target_radius_au": result.target.radius_m / 149_597_870_700.0,
        "target_inclination_deg": float(np.rad2deg(result.target.inclination_rad)),
        "target_phase_deg": result.target_phase_deg,
        "final_time_s": finite_or_none(result.final_time_s),
        "final_time_days": finite_or_none(result.final_time_days),
        "guess_time_days": finite_or_none(result.guess_time_s / 86_400.0),
        "time_lower_bound_days": finite_or_none(result.time_bound_s / 86_400.0),
        "pos_err_m": finite_or_none(result.pos_err_m),
        "vel_err_m_s": finite_or_none(result.vel_err_m_s),
        "position_tol_m": result.position_tol_m,
        "velocity_tol_m_s": result.velocity_tol_m_s,
        "max_defect": finite_or_none(scp.max_defect),
        "cone_mid_median_deg": finite_or_none(result.cone_mid_median_deg),
        "cone_mid_iqr_deg": finite_or_none(result.cone_mid_iqr_deg),
        "cone_a_optimal_deg": float(np.rad2deg(SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD)),
        "solve_time_s": scp.solve_s,
        "discretize_time_s": float(sum(rec.discretize_s for rec in history)),
        "subproblem_time_s": float(sum(rec.solve_s for rec in history)),
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
    }


def _check_args(args: argparse.Namespace) -> None:
    """Every flag a user can get wrong, before any work (``UsageError``)."""
    from baselines.scp.ptr_memory import check_ptr_memory

    if not args.char_accel_mm_s2 > 0:
        raise UsageError(f"--char-accel-mm-s2 must be positive, got {args.char_accel_mm_s2}")
    if args.nodes < 3:
        raise UsageError(f"--nodes must be >= 3, got {args.nodes}")
    if args.max_iterations < 1:
        raise UsageError(f"--max-iterations must be >= 1, got {args.max_iterations}")
    if not args.target_radius_au > 1:
        raise UsageError(f"--target-radius-au must exceed 1 (an outward transfer), "
                         f"got {args.target_radius_au}")
    if not abs(args.target_inclination_deg) < 90:
        raise UsageError(f"--target-inclination-deg must be in (-90, 90), "
                         f"got {args.target_inclination_deg}")
    _check_reachable(args)
    check_outputs(args)
    check_ptr_memory(args.nodes, 6, 2, _SAIL_ENTRIES_PER_NODE,
                     f"solve sail with K = {args.nodes} nodes")


def _check_reachable(args: argparse.Namespace) -> None:
    """Refuse a rendezvous that needs more than the initial guess' horizon: the angular-
    momentum bound (``angular_momentum_time_bound_s``, r_min = 1 AU, where the outward
    guess stays) is cheap, the guess' propagation to its horizon takes ~40 s."""
    import numpy as np

    from baselines.ocp.sail.model import (
        GUESS_HORIZON_DAYS,
        CircularTarget,
        angular_momentum_time_bound_s,
    )
    from sc_envs.constants import AU_M

    target = CircularTarget(args.target_radius_au * AU_M,
                            float(np.deg2rad(args.target_inclination_deg)))
    bound_days = angular_momentum_time_bound_s(args.char_accel_mm_s2 * 1e-3, target,
                                               AU_M) / 86_400.0
    if bound_days > GUESS_HORIZON_DAYS:
        raise UsageError(f"--char-accel-mm-s2 {args.char_accel_mm_s2:g} cannot reach a "
                         f"{args.target_radius_au:g} AU orbit: the rendezvous needs at least "
                         f"{bound_days:.3g} days (angular-momentum bound), more than the "
                         f"{GUESS_HORIZON_DAYS:g}-day horizon of the initial guess")


def run_solve_sail(args: argparse.Namespace) -> int:
    """Run ``solve sail``: 0 converged, 1 failed or not converged; bad options raise
    ``UsageError`` (a ValueError) before any work."""
    _check_args(args)
    import dataclasses

    from baselines.ocp.sail.solve import SAIL_PTR_SETTINGS, solve_sail_rendezvous

    settings = dataclasses.replace(SAIL_PTR_SETTINGS, max_iterations=args.max_iterations,
                                   solver=args.solver.upper(), verbose=args.verbose)
    fields = {"char_accel_m_s2": args.char_accel_mm_s2 * 1e-3, "nodes": args.nodes,
              "solver": args.solver, "target_radius_au": args.target_radius_au,
              "target_inclination_deg": args.target_inclination_deg}
    return solve_and_finish(
        args, "sc-baselines solve sail", "sail", lambda: solve_sail_rendezvous(
            char_accel_m_s2=args.char_accel_mm_s2 * 1e-3,
            target_radius_au=args.target_radius_au,
            target_inclination_deg=args.target_inclination_deg,
            target_phase_deg=args.target_phase_deg, optimise_phase=args.optimise_phase,
            nodes=args.nodes, settings=settings),
        lambda result: sail_record(result, args.nodes, args.solver), fields,
        lambda result, record: _text(args, result, record), figures=_figures,
        can_draw=lambda result: result.scp.x is not None, figures_key="figures",
        merge_fields=False, trajectory=_trajectory)


def _trajectory(result) -> dict | None:
    scp = result.scp
    return trajectory_record(scp.t, scp.x, scp.u, "x = [r (3) SCI [m], v (3) SCI [m/s]]",
                             "u = [alpha cone angle, beta clock angle] [rad]")


def _figures(result, directory) -> list:
    from baselines.plots.sail import write_sail_figures

    return write_sail_figures(result, directory)


def _text(args: argparse.Namespace, result, record: dict) -> list[str]:
    return [
        f"Minimum-time sail rendezvous, a_c = {args.char_accel_mm_s2:g} mm/s^2, "
        f"K = {args.nodes} ({args.solver})",
        f"  status          {record['status']}: {record['message']}",
        f"  final time      {number_text(result.final_time_days, '.2f', ' d')} "
        f"(guess {number_text(record['guess_time_days'], '.1f', ' d')}, lower bound "
        f"{number_text(record['time_lower_bound_days'], '.1f', ' d')})",
        f"  target phase    {number_text(result.target_phase_deg, '.2f', ' deg')}",
        f"  open-loop error {number_text(result.pos_err_m / 1e3, '.1f', ' km')}, "
        f"{number_text(result.vel_err_m_s, '.4f', ' m/s')} (tolerances "
        f"{result.position_tol_m / 1e3:g} km, {result.velocity_tol_m_s:g} m/s)",
        f"  cone angle      median |alpha| "
        f"{number_text(result.cone_mid_median_deg, '.2f', ' deg')} mid-transfer (IQR "
        f"{number_text(result.cone_mid_iqr_deg, '.2f')}; a-optimal "
        f"{record['cone_a_optimal_deg']:.2f})",
        f"  time            solve {record['solve_time_s']:.2f} s, compile "
        f"{record['compile_time_s']:.2f} s, defect check "
        f"{record['defect_check_time_s']:.2f} s",
    ]


COMMANDS = (
    Command("sail", "minimum-time solar-sail rendezvous (thesis Sec. 4.3): 1 AU circular "
            "ecliptic orbit to a 2 AU circular orbit inclined 5 deg", add_solve_sail_arguments,
            run_solve_sail, group="solve"),
)

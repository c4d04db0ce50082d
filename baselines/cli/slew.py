"""``sc-baselines solve slew``: the Minimum-Time Slew OCP of thesis Sec. 3.2 from the shell.

    sc-baselines solve slew --axis X,Y,Z --angle DEG [--nodes K] [--omega-max RAD_S]
                            [--power-max W] [--energy-max J] [--bounds continuous|nodes]
                            [--solver qoco|clarabel] [--max-iterations N] [--json]
                            [--out FILE] [--plots DIR] [--verbose]

``--out FILE`` writes the record and the trajectory (node times, states, inputs and the
open-loop propagated states) as strict JSON, atomically.

Exit codes (``baselines.common.errors``): 0 converged (in the sense of
``baselines.ocp.slew.solve``: PTR's test, the open-loop defect and every bound in continuous
time); 1 not converged or a solver failure, with one line on stderr and ``status``/``message``
in the JSON; 2 a usage error, one line on stderr before any work starts.

Negative numbers as values: ``--axis -1,0,0`` and ``--angle -1e-5`` work (the dispatcher's
parser, ``baselines.cli.main.Parser``, reads a negative number after a flag as its value);
``--axis=-1,0,0`` works everywhere.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from baselines.cli.command import Command, add_result_flags, add_solver_flag
from baselines.cli.outcome import check_outputs, number_text, solve_and_finish, trajectory_record
from baselines.common.argtypes import finite_float, int_at_least, positive_float, vector3
from baselines.common.errors import UsageError
from baselines.common.jsonio import finite_or_none

__all__ = ["COMMANDS", "DEFAULT_MAX_ITERATIONS", "add_solve_slew_arguments", "run_solve_slew"]

#: Default --max-iterations: ``baselines.ocp.slew.solve.SLEW_SETTINGS.max_iterations`` (not
#: imported here, so that parsing the command line does not load the solver).
DEFAULT_MAX_ITERATIONS = 100


def add_solve_slew_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``solve slew``."""
    p.add_argument("--axis", type=vector3, required=True, metavar="X,Y,Z",
                   help="Euler axis in the body frame (any nonzero length; --axis -1,0,0 "
                   "works)")
    p.add_argument("--angle", type=finite_float, required=True, metavar="DEG",
                   help="slew angle in [-360, 360] deg, not a multiple of 360; reduced to "
                   "(0, 180] about +-axis (359.9999 is 1e-4 about -axis)")
    p.add_argument("--nodes", type=int_at_least(3), default=30, metavar="K",
                   help="temporal nodes K (default 30); sizes whose compile cannot fit in "
                   "memory are refused")
    p.add_argument("--omega-max", type=positive_float, default=None, metavar="RAD_S",
                   help="slew-rate bound ||omega||_2 <= RAD_S (3.8) [rad/s] (default none)")
    p.add_argument("--power-max", type=positive_float, default=None, metavar="W",
                   help="ADCS power bound (3.27) [W] (default none)")
    p.add_argument("--energy-max", type=positive_float, default=None, metavar="J",
                   help="ADCS energy bound (3.28) [J] (default none)")
    p.add_argument("--bounds", choices=("continuous", "nodes"), default="continuous",
                   help="impose the bounds for all time (default) or, as the thesis, at the "
                   "nodes only; either way they are checked in continuous time")
    add_solver_flag(p, None, "convex solver (default: qoco, or clarabel with a power or "
                    "energy bound; the other one is the fallback)")
    p.add_argument("--max-iterations", type=int_at_least(1), default=DEFAULT_MAX_ITERATIONS,
                   metavar="N", help=f"N_max of the PTR algorithm (default "
                   f"{DEFAULT_MAX_ITERATIONS}, baselines.ocp.slew.solve.SLEW_SETTINGS)")
    add_result_flags(p, "write the solution figures (attitude, rates, wheel momenta and "
                     "torques, ADCS power and energy; PNG) into DIR")


def _preflight(args: argparse.Namespace):
    """Usage checks before any work: the angle's range and the compile's memory."""
    from baselines.ocp.slew.solve import check_slew_memory, normalize_slew

    try:
        axis, angle = normalize_slew(args.axis, args.angle)
    except ValueError as exc:
        flag = "--axis" if str(exc).startswith("axis") else "--angle"
        raise UsageError(f"{flag}: {exc}") from None
    bounded = any(v is not None for v in (args.omega_max, args.power_max, args.energy_max))
    check_slew_memory(args.nodes, bounded=bounded,
                      what=f"--nodes {args.nodes}: building the convex subproblem")
    return axis, angle


def _record(args: argparse.Namespace, result, settings) -> dict:
    scp = result.scp
    return {
        "problem": "slew",
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "iterations": scp.iterations,
        "axis_input": list(args.axis),
        "angle_input_deg": args.angle,
        "axis": [float(a) for a in result.axis],
        "angle_deg": result.angle_deg,
        "nodes": args.nodes,
        "omega_max_rad_s": args.omega_max,
        "power_max_W": args.power_max,
        "energy_max_J": args.energy_max,
        "bounds_imposed": args.bounds,
        "solver": settings.solver.lower(),
        "fallback_solver": (settings.fallback_solver or "").lower() or None,
        "trust_region_update": settings.trust_region_update,
        "final_time_s": finite_or_none(result.final_time_s),
        "eigenaxis_time_s": finite_or_none(result.eigenaxis_time_s),
        "time_estimate_s": finite_or_none(result.time_estimate_s),
        "energy_J": finite_or_none(result.energy_J),
        "peak_power_W": finite_or_none(result.peak_power_W),
        "peak_rate_rad_s": finite_or_none(result.peak_rate_rad_s),
        "peak_momentum_Nms": finite_or_none(result.peak_momentum_Nms),
        "energy_nodes_J": finite_or_none(result.energy_nodes_J),
        "peak_power_nodes_W": finite_or_none(result.peak_power_nodes_W),
        "bounds_hold_between_nodes": result.bounds_hold_between_nodes,
        "bound_excess": result.bound_excess,
        "solve_time_s": scp.solve_s,
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
        "max_defect": finite_or_none(scp.max_defect),
        "relative_defect": finite_or_none(result.relative_defect),
    }


def _text(args: argparse.Namespace, result, record: dict) -> list[str]:
    scp = result.scp
    axis = ", ".join(f"{a:.4f}" for a in result.axis)
    return [
        f"Minimum-time slew of {result.angle_deg:g} deg about [{axis}] (K={args.nodes}, "
        f"{record['solver']})",
        f"  status          {scp.status}: {scp.message}",
        f"  final time      {number_text(result.final_time_s, '.6g', ' s')} "
        f"(eigenaxis manoeuvre {number_text(result.eigenaxis_time_s, '.6g', ' s')})",
        f"  ADCS energy     {number_text(result.energy_J, '.4g', ' J')}, peak power "
        f"{number_text(result.peak_power_W, '.4g', ' W')} (continuous time; nodes "
        f"{number_text(result.energy_nodes_J, '.4g', ' J')}, "
        f"{number_text(result.peak_power_nodes_W, '.4g', ' W')})",
        f"  peak rate       {number_text(result.peak_rate_rad_s, '.4g', ' rad/s')}, wheel "
        f"momentum {number_text(result.peak_momentum_Nms, '.4g', ' N m s')}; bounds hold "
        f"between nodes: {result.bounds_hold_between_nodes}",
        f"  max defect      {number_text(scp.max_defect, '.2e')} (quaternion error, open-loop "
        f"solve_ivp; {number_text(result.relative_defect, '.2e')} of the rotation)",
        f"  time            solve {record['solve_time_s']:.3f} s, compile "
        f"{scp.compile_s:.3f} s, defect check {scp.defect_s:.3f} s",
    ]


def _trajectory(result) -> dict | None:
    scp = result.scp
    return trajectory_record(
        scp.t, scp.x, scp.u, "x = [q (4, scalar last, body to inertial), omega (3) [rad/s], "
        "rho_r wheel momenta [N m s]]", "u = tau_r wheel torques [N m]",
        x_propagated=getattr(scp, "x_propagated", None))


def _figures(result, directory) -> list:
    """The ``solve pointing`` solution figures (attitude, rates, wheel momenta and torques,
    ADCS power and energy), with the target attitude as the one circled attitude."""
    import numpy as np

    from baselines.plots.pointing import plot_solution
    from sc_envs.scenarios.pointing_schedule import NodeTargets
    from sc_envs.spacecraft import AgileImager

    scp = result.scp
    half = np.radians(result.angle_deg) / 2.0
    q_desired = np.zeros((scp.t.size, 4))
    q_desired[-1] = [*(np.sin(half) * np.asarray(result.axis, float)), np.cos(half)]
    mask = np.zeros(scp.t.size, bool)
    mask[-1] = True
    targets = NodeTargets(q_desired, mask, np.zeros((scp.t.size, 3)), np.zeros_like(mask))
    Path(directory).mkdir(parents=True, exist_ok=True)
    return plot_solution(scp.t, scp.x, scp.u, targets, AgileImager(), directory)


def run_solve_slew(args: argparse.Namespace) -> int:
    """Run ``solve slew``; exit 0 converged, 1 not (one stderr line), 2 usage error."""
    axis, angle = _preflight(args)
    check_outputs(args)
    from baselines.ocp.slew.solve import slew_settings, solve_min_time_slew

    settings = slew_settings(power_or_energy_bound=args.power_max is not None
                             or args.energy_max is not None)
    settings = dataclasses.replace(settings, max_iterations=args.max_iterations,
                                   verbose=args.verbose)
    if args.solver is not None and args.solver.upper() != settings.solver:
        settings = dataclasses.replace(settings, solver=args.solver.upper(),
                                       fallback_solver=settings.solver)
    fields = {"axis_input": list(args.axis), "angle_input_deg": args.angle,
              "nodes": args.nodes}
    return solve_and_finish(
        args, "sc-baselines solve slew", "slew", lambda: solve_min_time_slew(
            axis, angle, nodes=args.nodes, omega_max_rad_s=args.omega_max,
            power_max_W=args.power_max, energy_max_J=args.energy_max, settings=settings,
            continuous_bounds=args.bounds == "continuous"),
        lambda result: _record(args, result, settings), fields, lambda result, record: _text(
            args, result, record), figures=_figures,
        can_draw=lambda result: result.scp.x is not None, trajectory=_trajectory)


COMMANDS = (
    Command("slew", "Minimum-Time Slew OCP (thesis Sec. 3.2): rest-to-rest from the identity "
            "attitude to an Euler axis-angle target, Table 3.1 vehicle",
            add_solve_slew_arguments, run_solve_slew, group="solve",
            summary="Minimum-Time Slew OCP (thesis Sec. 3.2), rest to rest about an Euler axis"),
)

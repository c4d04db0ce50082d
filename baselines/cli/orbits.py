"""``sc-baselines solve orbit-raise`` and ``solve leo-phasing``: parsers and handlers.

``COMMANDS`` registers ``add_*_arguments(parser)`` and ``run_*(args) -> int`` with
``baselines.cli.main``; ``python -m baselines.cli.orbits {orbit-raise,leo-phasing} ...`` takes
the same flags. The exit codes follow ``baselines.cli.outcome``: 2 for a mistake the user can
fix (a ``UsageError``, raised before any work: flag values, the altitude band, output paths, a
discretisation that cannot fit in memory), 1 for a computation that failed or did not
converge (one stderr line; ``status`` and ``message`` in the record), 0 otherwise.
``--json`` prints one strict-JSON object (SI units in the key names); ``--out FILE`` writes
it with the trajectory (node times, states, thrust) atomically; ``--plots DIR`` writes the
figures; ``--verbose`` prints the PTR iterations and the solver's log on stderr.

    sc-baselines solve orbit-raise --h0-km 250 --h1-km 550 --inc-deg 28.5 [--perturbed]
                                   [--band-km 200,700] [--nodes K] [--plots DIR]
                                   [--out FILE] [--json] [--verbose]
    sc-baselines solve leo-phasing --n 4 [--altitude-km 600] [--band-km 300,900]
                                   [--nodes K] [--plots DIR] [--out FILE] [--json]
                                   [--verbose]

``--h1-km`` below ``--h0-km`` is a lowering (thrust against the velocity).
"""

from __future__ import annotations

import argparse
import re
import sys

from baselines.cli.command import Command, add_result_flags
from baselines.cli.outcome import check_outputs, number_text, solve_and_finish, trajectory_record
from baselines.common.argtypes import finite_float, finite_numbers
from baselines.common.errors import EXIT_USAGE, UsageError, one_line
from sc_envs.constants import R_EARTH_M

__all__ = [
    "COMMANDS",
    "add_solve_leo_phasing_arguments",
    "add_solve_orbit_raise_arguments",
    "band_km",
    "leo_phasing_record",
    "main",
    "orbit_raise_record",
    "run_solve_leo_phasing",
    "run_solve_orbit_raise",
]

_PROG = "sc-baselines solve"
#: Problem parameters per node of the orbit subproblems besides the engine's: r̂ (3) and
#: the thrust facets (3 per facet), per satellite (see ``baselines.scp.ptr_memory``).
_ORBIT_ENTRIES_PER_NODE = 3 + 3 * 7

#: argparse type of ``--band-km LOW,HIGH``: two numbers [km] (checked in the handler).
band_km = finite_numbers("LOW,HIGH", "altitudes", " [km]")


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--nodes", type=int, default=None, metavar="K",
                        help="temporal nodes K >= 3 (default: from the revolutions flown)")
    parser.add_argument("--max-iterations", type=int, default=None, metavar="N",
                        help="N_max >= 1 of each PTR solve (default 40)")
    add_result_flags(parser, "write the figures (PNG) into DIR")


def _settings(args, default):
    """PTR settings: ``default`` (the problem's) with --max-iterations and --verbose,
    validated (``UsageError``); None when no flag changes them."""
    from baselines.ocp.orbit.orbit_raise import with_settings

    if args.nodes is not None and args.nodes < 3:
        raise UsageError(f"--nodes must be an integer >= 3, got {args.nodes}")
    changes = {"verbose": True} if getattr(args, "verbose", False) else {}
    if args.max_iterations is not None:
        if args.max_iterations < 1:
            raise UsageError(f"--max-iterations must be an integer >= 1, "
                             f"got {args.max_iterations}")
        changes["max_iterations"] = args.max_iterations
    return with_settings(default, **changes) if changes else None


def _trajectory(result, blocks: str) -> dict | None:
    """The ``--out`` trajectory of an orbit solve: ``blocks`` names the satellites."""
    scp = result.scp
    return trajectory_record(scp.t, scp.x, scp.u, f"x = {blocks}[r (3) ECI [m], v (3) ECI "
                             "[m/s], m [kg]]", f"u = {blocks}[T (3) ECI thrust [N]]")


# ----------------------------------------------------------------------------- orbit raise
#: OrbitTransfer fields and the flags that set them (for the usage-error messages).
_TRANSFER_FLAGS = {"h0_km": "--h0-km", "h1_km": "--h1-km", "inc_deg": "--inc-deg",
                   "band_km": "--band-km"}


def add_solve_orbit_raise_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``solve orbit-raise`` (thesis Sec. 4.2, (4.12)-(4.33), either direction)."""
    parser.add_argument("--h0-km", type=finite_float, default=250.0,
                        help="initial circular altitude [km] (default 250)")
    parser.add_argument("--h1-km", type=finite_float, default=550.0,
                        help="target circular altitude [km] (default 550); below --h0-km "
                        "is a lowering")
    parser.add_argument("--inc-deg", type=finite_float, default=28.5,
                        help="inclination [deg] (default 28.5; no plane change)")
    parser.add_argument("--band-km", type=band_km, default=None, metavar="LOW,HIGH",
                        help="altitude band (4.16) [km], 0 < LOW < HIGH, containing both "
                        "altitudes (default 200,700, the thesis')")
    parser.add_argument("--perturbed", action="store_true",
                        help="J2 and drag, terminal a and e (4.24)-(4.33)")
    _common(parser)


def _transfer(args):
    """The ``OrbitTransfer`` of the flags; its ValueErrors become UsageErrors naming flags."""
    from baselines.ocp.orbit.transfer import DEFAULT_BAND_KM, OrbitTransfer

    try:
        return OrbitTransfer(args.h0_km, args.h1_km, args.inc_deg,
                             args.band_km or DEFAULT_BAND_KM, bool(args.perturbed))
    except ValueError as exc:
        message = str(exc).replace("OrbitTransfer.", "")
        subject = message.split(" ", 1)[0]
        for name, flag in _TRANSFER_FLAGS.items():
            message = re.sub(rf"\b{name}\b", flag, message)
        if subject in _TRANSFER_FLAGS:  # name the flag and the library field it sets
            message = message.replace(_TRANSFER_FLAGS[subject], f"{_TRANSFER_FLAGS[subject]} "
                                      f"({subject})", 1)
        raise UsageError(message) from None


def _orbit_raise_nodes(transfer, nodes: int | None) -> int:
    """K of the solve: --nodes, or the default estimated from t_lb before any work (the
    spiral guess is within a few % of t_lb two-body, up to ~1.2 t_lb with drag)."""
    from baselines.ocp.orbit.orbit_raise import MIN_NODES, nodes_for

    if nodes is not None:
        return int(nodes)
    t_est = transfer.lower_bound_s * (1.5 if transfer.perturbed else 1.05)
    return nodes_for([transfer.initial_radius_m, 0.0, 0.0], transfer.target_radius_m, t_est,
                     24, MIN_NODES)


def _solve_effort(result) -> dict:
    """The tail of an orbit record: the plan's defect, the PTR iterations and the times."""
    return {"max_defect_m": result.max_defect_m, "iterations": result.scp.iterations,
            "iterations_total": result.total_iterations, "time_updates": result.time_updates,
            "solve_time_s": result.solve_time_s, "wall_time_s": result.wall_time_s}


def orbit_raise_record(result) -> dict:
    """The JSON record of an ``OrbitRaiseResult``."""
    scp, check = result.scp, result.check
    return {
        "problem": "orbit-raise",
        "direction": result.direction,
        "perturbed": result.problem.perturbed,
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "nodes": result.problem.nodes,
        "band_km": [(result.problem.radius_min_m - R_EARTH_M) / 1e3,
                    (result.problem.radius_max_m - R_EARTH_M) / 1e3],
        "final_time_s": result.final_time_s,
        "final_time_h": result.final_time_s / 3600.0,
        "lower_bound_s": result.lower_bound_s,
        "strict_lower_bound_s": result.strict_lower_bound_s,
        "time_ratio": result.final_time_s / result.lower_bound_s,
        "propellant_kg": result.propellant_kg,
        "a_err_m": result.a_err_m,
        "e_final": result.e_final,
        "min_altitude_km": check.altitude_min_m / 1e3 if check else None,
        "max_altitude_km": check.altitude_max_m / 1e3 if check else None,
        "thrust_excess": check.thrust_excess if check else None,
        **_solve_effort(result),
    }


def run_solve_orbit_raise(args: argparse.Namespace) -> int:
    from baselines.ocp.orbit.blocks import ORBIT_PTR_SETTINGS
    from baselines.scp.ptr_memory import check_ptr_memory

    transfer = _transfer(args)
    settings = _settings(args, ORBIT_PTR_SETTINGS)
    check_outputs(args)
    nodes = _orbit_raise_nodes(transfer, args.nodes)
    check_ptr_memory(nodes, 7, 3, _ORBIT_ENTRIES_PER_NODE,
                     f"solve orbit-raise with K = {nodes} nodes")
    fields = {"direction": transfer.direction, "h0_km": transfer.h0_km,
              "h1_km": transfer.h1_km, "inc_deg": transfer.inc_deg,
              "band_km": list(transfer.band_km), "perturbed": transfer.perturbed}
    from baselines.ocp.orbit.orbit_raise import solve_orbit_transfer

    return solve_and_finish(
        args, f"{_PROG} orbit-raise", "orbit-raise",
        lambda: solve_orbit_transfer(transfer, nodes=args.nodes, settings=settings),
        orbit_raise_record, fields, lambda result, record: _orbit_raise_text(
            transfer, result, record),
        figures=lambda result, directory: _orbit_raise_figures(result, directory,
                                                               args.perturbed),
        can_draw=lambda result: result.check is not None,
        trajectory=lambda result: _trajectory(result, ""))


def _orbit_raise_figures(result, directory, perturbed: bool) -> list:
    from baselines.plots.orbits import orbit_raise_figures

    return orbit_raise_figures({"perturbed" if perturbed else "unperturbed": result}, directory)


def _orbit_raise_text(transfer, result, record: dict) -> list[str]:
    case = "J2 + drag" if transfer.perturbed else "two-body"
    return [
        f"Minimum-time orbit {transfer.direction} {transfer.h0_km:g} -> {transfer.h1_km:g} km "
        f"at {transfer.inc_deg:g} deg ({case}, band {transfer.band_km[0]:g}-"
        f"{transfer.band_km[1]:g} km, K={result.problem.nodes})",
        f"  status        {result.scp.status}: {result.scp.message}",
        f"  final time    {number_text(record['final_time_h'], '.3f', ' h')} (t_lb "
        f"{number_text(result.lower_bound_s / 3600, '.3f', ' h')}, ratio "
        f"{number_text(record['time_ratio'], '.4f')})",
        f"  propellant    {number_text(result.propellant_kg, '.3f', ' kg')}",
        f"  terminal      |a - a_des| {number_text(result.a_err_m, '.1f', ' m')}, e "
        f"{number_text(result.e_final, '.2e')} (open loop)",
        f"  altitude      {number_text(record['min_altitude_km'], '.2f')} .. "
        f"{number_text(record['max_altitude_km'], '.2f', ' km')}",
        f"  time          solve {result.solve_time_s:.1f} s, {result.total_iterations} iterations",
    ]


# ----------------------------------------------------------------------------- phasing
def add_solve_leo_phasing_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``solve leo-phasing`` (thesis Sec. 5.2, (5.1)-(5.15))."""
    parser.add_argument("--n", type=int, default=4, help="number of satellites >= 2 "
                        "(default 4)")
    parser.add_argument("--altitude-km", type=finite_float, default=600.0,
                        help="circular equatorial altitude [km] inside --band-km (default 600)")
    parser.add_argument("--band-km", type=band_km, default=None, metavar="LOW,HIGH",
                        help="altitude band (5.5) [km], 0 < LOW < HIGH (default 300,900, "
                        "the thesis')")
    parser.add_argument("--method", choices=("separable", "centralized"), default="separable",
                        help="one stacked PTR problem, or N problems with the mean phase "
                        "fixed to a coasting satellite's (default separable; see "
                        "baselines.ocp.orbit.leo_phasing)")
    _common(parser)


def leo_phasing_record(result) -> dict:
    """The JSON record of a ``LeoPhasingResult``."""
    scp = result.scp
    return {
        "problem": "leo-phasing",
        "n": result.n,
        "method": result.method,
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "nodes": result.problem.nodes,
        "final_time_s": result.final_time_s,
        "final_time_h": result.final_time_s / 3600.0,
        "spacing_err_deg_max": result.spacing_err_deg_max,
        "e_max_coast": result.e_max_coast,
        "propellant_kg": list(result.propellant_kg),
        "thrust_excess": result.check.thrust_excess if result.check else None,
        **_solve_effort(result),
    }


def _check_phasing_memory(n: int, nodes: int, method: str) -> None:
    from baselines.ocp.orbit.leo_phasing import PHASING_BYTES_PER_SATELLITE_NODE
    from baselines.scp.ptr_memory import check_ptr_memory

    what = f"solve leo-phasing --n {n} --method {method} with K = {nodes} nodes"
    # The solve's own arrays (guesses, open-loop check, coast) grow with N x K.
    extra = PHASING_BYTES_PER_SATELLITE_NODE * n * nodes
    sats = n if method == "centralized" else 1  # separable: one 7-state subproblem reused
    check_ptr_memory(nodes, 7 * sats, 3 * sats, _ORBIT_ENTRIES_PER_NODE * sats, what, extra)


def run_solve_leo_phasing(args: argparse.Namespace) -> int:
    from baselines.ocp.orbit.leo_phasing import (
        DEFAULT_PHASING_BAND_KM,
        default_phasing_nodes,
        solve_leo_phasing,
    )
    from baselines.ocp.orbit.leo_phasing_problems import PHASING_PTR_SETTINGS
    from baselines.ocp.orbit.transfer import validate_band_km

    if args.n < 2:
        raise UsageError(f"--n must be an integer >= 2, got {args.n}")
    try:
        band = validate_band_km(args.band_km or DEFAULT_PHASING_BAND_KM, "--band-km")
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if not band[0] < args.altitude_km < band[1]:
        raise UsageError(f"--altitude-km must lie strictly inside --band-km ({band[0]:g}, "
                         f"{band[1]:g}), got {args.altitude_km:g}")
    settings = _settings(args, PHASING_PTR_SETTINGS)
    check_outputs(args)
    nodes = args.nodes or default_phasing_nodes(args.n, args.altitude_km)
    _check_phasing_memory(args.n, nodes, args.method)
    fields = {"n": args.n, "method": args.method, "altitude_km": args.altitude_km,
              "band_km": list(band)}
    return solve_and_finish(
        args, f"{_PROG} leo-phasing", "leo-phasing",
        lambda: solve_leo_phasing(args.n, altitude_km=args.altitude_km, nodes=args.nodes,
                                  settings=settings, band_km=band, method=args.method),
        leo_phasing_record, fields, lambda result, record: _leo_phasing_text(
            args, result, record),
        figures=_leo_phasing_figures, can_draw=lambda result: result.check is not None,
        trajectory=lambda result: _trajectory(result, f"{args.n} blocks of "))


def _leo_phasing_figures(result, directory) -> list:
    from baselines.plots.orbits import leo_phasing_figures

    return leo_phasing_figures(result, directory)


def _leo_phasing_text(args: argparse.Namespace, result, record: dict) -> list[str]:
    props = ", ".join(number_text(p, ".3f") for p in result.propellant_kg)
    return [
        f"Minimum-time phasing of {args.n} satellites at {args.altitude_km:g} km "
        f"(K={result.problem.nodes})",
        f"  status        {result.scp.status}: {result.scp.message}",
        f"  final time    {number_text(record['final_time_h'], '.3f', ' h')}",
        f"  spacing       max error {number_text(result.spacing_err_deg_max, '.3f', ' deg')} "
        f"over 10 coasting orbits; max e {number_text(result.e_max_coast, '.2e')}",
        f"  propellant    [{props}] kg",
        f"  time          solve {result.solve_time_s:.1f} s, {result.total_iterations} iterations",
    ]


COMMANDS = (
    Command("orbit-raise", "minimum-time low-thrust orbit raise or lowering and "
            "circularization (thesis Sec. 4.2), with or without J2 and drag, in a "
            "configurable altitude band", add_solve_orbit_raise_arguments,
            run_solve_orbit_raise, group="solve",
            summary="minimum-time low-thrust orbit raise or lowering (thesis Sec. 4.2)"),
    Command("leo-phasing", "minimum-time phasing of N satellites to equal spacing on a 600 km "
            "circular orbit (thesis Sec. 5.2)", add_solve_leo_phasing_arguments,
            run_solve_leo_phasing, group="solve",
            summary="minimum-time phasing of N satellites on a circular LEO (thesis Sec. 5.2)"),
)


def main(argv=None) -> int:
    """Standalone entry: ``python -m baselines.cli.orbits {orbit-raise,leo-phasing} ...``
    (the same flags as ``sc-baselines solve ...``)."""
    parser = argparse.ArgumentParser(prog="python -m baselines.cli.orbits")
    problems = parser.add_subparsers(dest="problem", required=True)
    for command in COMMANDS:
        sub = problems.add_parser(command.name)
        command.add_arguments(sub)
        sub.set_defaults(run=command.run)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except UsageError as exc:
        print(f"{parser.prog}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    raise SystemExit(main())

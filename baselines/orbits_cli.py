"""``sc-baselines solve orbit-raise`` and ``solve leo-phasing``: parsers and handlers.

The lead's ``baselines.cli`` wires ``add_*_arguments(parser)`` and ``run_*(args) -> int``.
A mistake a user can fix raises ``ValueError`` with a one-line message; the exit code is 0
on a converged solve, 1 otherwise. ``--json`` prints one JSON object (SI units in the key
names); ``--out FILE`` also writes it atomically; ``--plots DIR`` writes the figures.

    sc-baselines solve orbit-raise --h0-km 250 --h1-km 550 --inc-deg 28.5 [--perturbed]
                                   [--nodes K] [--plots DIR] [--out FILE] [--json]
    sc-baselines solve leo-phasing --n 4 [--altitude-km 600] [--nodes K] [--plots DIR]
                                   [--out FILE] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

__all__ = [
    "add_solve_leo_phasing_arguments",
    "add_solve_orbit_raise_arguments",
    "leo_phasing_record",
    "main",
    "orbit_raise_record",
    "run_solve_leo_phasing",
    "run_solve_orbit_raise",
]


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _write_json(path, record: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(record, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--nodes", type=int, default=None, metavar="K",
                        help="temporal nodes K (default: from the revolutions flown)")
    parser.add_argument("--max-iterations", type=int, default=None, metavar="N",
                        help="N_max of each PTR solve (default 40)")
    parser.add_argument("--plots", default=None, metavar="DIR", help="write the figures to DIR")
    parser.add_argument("--out", default=None, metavar="FILE", help="also write the JSON to FILE")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _settings(args):
    from baselines.scp.orbit_raise import with_settings

    if args.nodes is not None and args.nodes < 3:
        raise ValueError(f"--nodes must be an integer >= 3, got {args.nodes}")
    if args.max_iterations is None:
        return None
    if args.max_iterations < 1:
        raise ValueError(f"--max-iterations must be >= 1, got {args.max_iterations}")
    return with_settings(None, max_iterations=args.max_iterations)


def _emit(args, record: dict, lines: list[str]) -> None:
    if args.out:
        _write_json(args.out, record)
    if args.json:
        print(json.dumps(record))
    else:
        print("\n".join(lines))


# ----------------------------------------------------------------------------- orbit raise
def add_solve_orbit_raise_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``solve orbit-raise`` (thesis Sec. 4.2, (4.12)-(4.33))."""
    parser.add_argument("--h0-km", type=float, default=250.0, help="initial circular altitude "
                        "[km] (default 250)")
    parser.add_argument("--h1-km", type=float, default=550.0, help="target circular altitude "
                        "[km] (default 550)")
    parser.add_argument("--inc-deg", type=float, default=28.5, help="inclination [deg] "
                        "(default 28.5)")
    parser.add_argument("--perturbed", action="store_true",
                        help="J2 and drag, terminal a and e (4.24)-(4.33)")
    _common(parser)


def orbit_raise_record(result) -> dict:
    """The JSON record of an ``OrbitRaiseResult``."""
    scp, check = result.scp, result.check
    return {
        "problem": "orbit-raise",
        "perturbed": result.problem.perturbed,
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "nodes": result.problem.nodes,
        "final_time_s": _number(result.final_time_s),
        "final_time_h": _number(result.final_time_s / 3600.0),
        "lower_bound_s": _number(result.lower_bound_s),
        "time_ratio": _number(result.final_time_s / result.lower_bound_s),
        "propellant_kg": _number(result.propellant_kg),
        "a_err_m": _number(result.a_err_m),
        "e_final": _number(result.e_final),
        "min_altitude_km": _number(check.altitude_min_m / 1e3) if check else None,
        "max_altitude_km": _number(check.altitude_max_m / 1e3) if check else None,
        "thrust_excess": _number(check.thrust_excess) if check else None,
        "max_defect_m": _number(result.max_defect_m),
        "iterations": scp.iterations,
        "iterations_total": result.total_iterations,
        "time_updates": result.time_updates,
        "solve_time_s": result.solve_time_s,
        "wall_time_s": result.wall_time_s,
    }


def run_solve_orbit_raise(args: argparse.Namespace) -> int:
    from baselines.scp.orbit_raise import solve_orbit_raise

    for name in ("h0_km", "h1_km", "inc_deg"):
        if not math.isfinite(getattr(args, name)):
            raise ValueError(f"--{name.replace('_', '-')} must be finite")
    result = solve_orbit_raise(args.h0_km, args.h1_km, args.inc_deg, perturbed=args.perturbed,
                               nodes=args.nodes, settings=_settings(args))
    record = orbit_raise_record(result)
    if args.plots:
        from baselines.orbits_plots import orbit_raise_figures

        label = "perturbed" if args.perturbed else "unperturbed"
        record["plots"] = [str(p) for p in orbit_raise_figures({label: result}, args.plots)]
    case = "J2 + drag" if args.perturbed else "two-body"
    _emit(args, record, [
        f"Minimum-time orbit raise {args.h0_km:g} -> {args.h1_km:g} km at {args.inc_deg:g} deg "
        f"({case}, K={result.problem.nodes})",
        f"  status        {result.scp.status}: {result.scp.message}",
        f"  final time    {record['final_time_h']:.3f} h (t_lb {result.lower_bound_s / 3600:.3f} h,"
        f" ratio {record['time_ratio']:.4f})",
        f"  propellant    {result.propellant_kg:.3f} kg",
        f"  terminal      |a - a_des| {result.a_err_m:.1f} m, e {result.e_final:.2e} (open loop)",
        f"  altitude      {record['min_altitude_km']:.2f} .. {record['max_altitude_km']:.2f} km",
        f"  time          solve {result.solve_time_s:.1f} s, {result.total_iterations} iterations",
    ])
    return 0 if result.converged else 1


# ----------------------------------------------------------------------------- phasing
def add_solve_leo_phasing_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``solve leo-phasing`` (thesis Sec. 5.2, (5.1)-(5.15))."""
    parser.add_argument("--n", type=int, default=4, help="number of satellites (default 4)")
    parser.add_argument("--altitude-km", type=float, default=600.0,
                        help="circular equatorial altitude [km] (default 600)")
    parser.add_argument("--method", choices=("separable", "centralized"), default="separable",
                        help="one stacked PTR problem, or N problems with the mean phase "
                        "fixed to a coasting satellite's (default separable; see "
                        "baselines.scp.leo_phasing)")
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
        "final_time_s": _number(result.final_time_s),
        "final_time_h": _number(result.final_time_s / 3600.0),
        "spacing_err_deg_max": _number(result.spacing_err_deg_max),
        "e_max_coast": _number(result.e_max_coast),
        "propellant_kg": [_number(p) for p in result.propellant_kg],
        "thrust_excess": _number(result.check.thrust_excess) if result.check else None,
        "max_defect_m": _number(result.max_defect_m),
        "iterations": scp.iterations,
        "iterations_total": result.total_iterations,
        "time_updates": result.time_updates,
        "solve_time_s": result.solve_time_s,
        "wall_time_s": result.wall_time_s,
    }


def run_solve_leo_phasing(args: argparse.Namespace) -> int:
    from baselines.scp.leo_phasing import solve_leo_phasing

    if args.n < 2:
        raise ValueError(f"--n must be an integer >= 2, got {args.n}")
    if not 300.0 < args.altitude_km < 900.0:
        raise ValueError(f"--altitude-km must lie inside (300, 900), got {args.altitude_km}")
    result = solve_leo_phasing(args.n, altitude_km=args.altitude_km, nodes=args.nodes,
                               settings=_settings(args), method=args.method)
    record = leo_phasing_record(result)
    if args.plots:
        from baselines.orbits_plots import leo_phasing_figures

        record["plots"] = [str(p) for p in leo_phasing_figures(result, args.plots)]
    props = ", ".join(f"{p:.3f}" for p in result.propellant_kg)
    _emit(args, record, [
        f"Minimum-time phasing of {args.n} satellites at {args.altitude_km:g} km "
        f"(K={result.problem.nodes})",
        f"  status        {result.scp.status}: {result.scp.message}",
        f"  final time    {record['final_time_h']:.3f} h",
        f"  spacing       max error {result.spacing_err_deg_max:.3f} deg over 10 coasting "
        f"orbits; max e {result.e_max_coast:.2e}",
        f"  propellant    [{props}] kg",
        f"  time          solve {result.solve_time_s:.1f} s, {result.total_iterations} iterations",
    ])
    return 0 if result.converged else 1


def main(argv=None) -> int:
    """Standalone entry: ``python -m baselines.orbits_cli {orbit-raise,leo-phasing} ...``
    (the same flags as ``sc-baselines solve ...``)."""
    import sys

    parser = argparse.ArgumentParser(prog="python -m baselines.orbits_cli")
    problems = parser.add_subparsers(dest="problem", required=True)
    add_solve_orbit_raise_arguments(problems.add_parser("orbit-raise"))
    add_solve_leo_phasing_arguments(problems.add_parser("leo-phasing"))
    args = parser.parse_args(argv)
    run = run_solve_orbit_raise if args.problem == "orbit-raise" else run_solve_leo_phasing
    try:
        return run(args)
    except ValueError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())

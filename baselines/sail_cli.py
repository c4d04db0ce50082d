"""``sc-baselines solve sail``: the minimum-time solar-sail rendezvous (4.34)-(4.41).

    sc-baselines solve sail [--char-accel-mm-s2 1.0] [--nodes 80] [--target-phase-deg DEG]
                            [--optimise-phase] [--solver qoco|clarabel] [--max-iterations N]
                            [--plots DIR] [--out FILE.json] [--json]

``add_solve_sail_arguments`` adds the options to a subcommand parser and ``run_solve_sail``
runs it; a mistake the user can fix raises ``ValueError`` with a one-line message.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

__all__ = ["add_solve_sail_arguments", "run_solve_sail", "sail_record"]


def add_solve_sail_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``solve sail`` options to ``parser``; defaults are the thesis example."""
    parser.add_argument("--char-accel-mm-s2", type=float, default=1.0, metavar="X",
                        help="characteristic acceleration a_c [mm/s^2] (default 1.0; the "
                        "thesis does not state it)")
    parser.add_argument("--nodes", type=int, default=80, metavar="K",
                        help="temporal nodes K >= 3 (default 80)")
    parser.add_argument("--target-radius-au", type=float, default=2.0, metavar="AU",
                        help="target circular orbit radius [AU] (default 2.0)")
    parser.add_argument("--target-inclination-deg", type=float, default=5.0, metavar="DEG",
                        help="target inclination to the ecliptic [deg] (default 5.0)")
    parser.add_argument("--target-phase-deg", type=float, default=None, metavar="DEG",
                        help="target argument of latitude at t = 0 [deg] (default: where the "
                        "initial guess reaches the target radius)")
    parser.add_argument("--optimise-phase", action="store_true",
                        help="make the target phase a decision variable (optimal departure)")
    parser.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"),
                        default="qoco", help="convex solver (default qoco)")
    parser.add_argument("--max-iterations", type=int, default=100, metavar="N",
                        help="N_max of the first PTR stage (default 100)")
    parser.add_argument("--plots", type=Path, default=None, metavar="DIR",
                        help="write Figs. 4.10-4.18 analogues (PNG) into DIR")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE.json",
                        help="also write the JSON record to FILE.json (atomically)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return parser


def _number(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def sail_record(result, nodes: int, solver: str) -> dict:
    """The JSON record of a ``SailResult`` (SI units in the key names)."""
    import numpy as np

    from baselines.scp.sail import SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD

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
        "final_time_s": _number(result.final_time_s),
        "final_time_days": _number(result.final_time_days),
        "guess_time_days": _number(result.guess_time_s / 86_400.0),
        "time_lower_bound_days": _number(result.time_bound_s / 86_400.0),
        "pos_err_m": _number(result.pos_err_m),
        "vel_err_m_s": _number(result.vel_err_m_s),
        "position_tol_m": result.position_tol_m,
        "velocity_tol_m_s": result.velocity_tol_m_s,
        "max_defect": _number(scp.max_defect),
        "cone_mid_median_deg": _number(result.cone_mid_median_deg),
        "cone_mid_iqr_deg": _number(result.cone_mid_iqr_deg),
        "cone_a_optimal_deg": float(np.rad2deg(SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD)),
        "solve_time_s": scp.solve_s,
        "discretize_time_s": float(sum(rec.discretize_s for rec in history)),
        "subproblem_time_s": float(sum(rec.solve_s for rec in history)),
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
    }


def _write_text_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _check_args(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.char_accel_mm_s2) and args.char_accel_mm_s2 > 0):
        raise ValueError(f"--char-accel-mm-s2 must be positive, got {args.char_accel_mm_s2}")
    if args.nodes < 3:
        raise ValueError(f"--nodes must be >= 3, got {args.nodes}")
    if args.max_iterations < 1:
        raise ValueError(f"--max-iterations must be >= 1, got {args.max_iterations}")
    if not (math.isfinite(args.target_radius_au) and args.target_radius_au > 1):
        raise ValueError(f"--target-radius-au must exceed 1, got {args.target_radius_au}")
    if not (math.isfinite(args.target_inclination_deg)
            and abs(args.target_inclination_deg) < 90):
        raise ValueError(f"--target-inclination-deg must be in (-90, 90), "
                         f"got {args.target_inclination_deg}")
    if args.target_phase_deg is not None and not math.isfinite(args.target_phase_deg):
        raise ValueError(f"--target-phase-deg must be finite, got {args.target_phase_deg}")
    for flag, path in (("--plots", args.plots), ("--out", args.out and args.out.parent)):
        if path is not None and path.exists() and not path.is_dir():
            raise ValueError(f"{flag}: {path} exists and is not a directory")


def run_solve_sail(args: argparse.Namespace) -> int:
    """Run ``solve sail``; return 0 if converged, 1 otherwise. Bad options raise ValueError."""
    _check_args(args)
    import dataclasses

    from baselines.scp.sail import SAIL_PTR_SETTINGS, solve_sail_rendezvous

    settings = dataclasses.replace(SAIL_PTR_SETTINGS, max_iterations=args.max_iterations,
                                   solver=args.solver.upper())
    result = solve_sail_rendezvous(
        char_accel_m_s2=args.char_accel_mm_s2 * 1e-3, target_radius_au=args.target_radius_au,
        target_inclination_deg=args.target_inclination_deg,
        target_phase_deg=args.target_phase_deg, optimise_phase=args.optimise_phase,
        nodes=args.nodes, settings=settings)
    record = sail_record(result, args.nodes, args.solver)
    if args.plots is not None and result.scp.x is not None:
        from baselines.sail_plots import write_sail_figures

        record["figures"] = [str(p) for p in write_sail_figures(result, args.plots)]
    if args.out is not None:
        _write_text_atomic(args.out, json.dumps(record, indent=2) + "\n")
    if args.json:
        print(json.dumps(record))
    else:
        print(f"Minimum-time sail rendezvous, a_c = {args.char_accel_mm_s2:g} mm/s^2, "
              f"K = {args.nodes} ({args.solver})")
        print(f"  status          {record['status']}: {record['message']}")
        print(f"  final time      {result.final_time_days:.2f} d "
              f"(guess {record['guess_time_days']:.1f} d, lower bound "
              f"{record['time_lower_bound_days']:.1f} d)")
        print(f"  target phase    {result.target_phase_deg:.2f} deg")
        print(f"  open-loop error {result.pos_err_m / 1e3:.1f} km, {result.vel_err_m_s:.4f} m/s "
              f"(tolerances {result.position_tol_m / 1e3:g} km, {result.velocity_tol_m_s:g} m/s)")
        print(f"  cone angle      median |alpha| {result.cone_mid_median_deg:.2f} deg mid-transfer "
              f"(IQR {result.cone_mid_iqr_deg:.2f}; a-optimal "
              f"{record['cone_a_optimal_deg']:.2f})")
        print(f"  time            solve {record['solve_time_s']:.2f} s, compile "
              f"{record['compile_time_s']:.2f} s, defect check "
              f"{record['defect_check_time_s']:.2f} s")
    return 0 if result.converged else 1

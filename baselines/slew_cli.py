"""``sc-baselines solve slew``: the Minimum-Time Slew OCP of thesis Sec. 3.2 from the shell."""

from __future__ import annotations

import argparse

from baselines.common.argtypes import finite_float, int_at_least, positive_float, vector3
from baselines.common.errors import UsageError
from baselines.common.jsonio import dumps, finite_or_none

__all__ = ["add_solve_slew_arguments", "run_solve_slew"]


def add_solve_slew_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``solve slew``."""
    p.add_argument("--axis", type=vector3, required=True, metavar="X,Y,Z",
                   help="Euler axis in the body frame (any nonzero length)")
    p.add_argument("--angle", type=finite_float, required=True, metavar="DEG",
                   help="slew angle [deg], nonzero")
    p.add_argument("--nodes", type=int_at_least(3), default=30, metavar="K",
                   help="temporal nodes K (default 30)")
    p.add_argument("--omega-max", type=positive_float, default=None, metavar="RAD_S",
                   help="slew-rate bound ||omega||_2 <= RAD_S (3.8) [rad/s] (default none)")
    p.add_argument("--power-max", type=positive_float, default=None, metavar="W",
                   help="ADCS power bound (3.27) at the nodes [W] (default none)")
    p.add_argument("--energy-max", type=positive_float, default=None, metavar="J",
                   help="ADCS energy bound (3.28) [J] (default none)")
    p.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"), default="qoco",
                   help="convex solver (default qoco)")
    p.add_argument("--max-iterations", type=int_at_least(1), default=20, metavar="N",
                   help="N_max of the PTR algorithm (default 20)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run_solve_slew(args: argparse.Namespace) -> int:
    """Run ``solve slew``; exit 0 converged, 1 not."""
    import numpy as np

    from baselines.scp.engine import PTRSettings
    from baselines.scp.slew import solve_min_time_slew

    if not np.linalg.norm(args.axis) > 0:
        raise UsageError(f"--axis must be a nonzero vector, got {','.join(map(str, args.axis))}")
    if 180.0 - (180.0 - args.angle) % 360.0 == 0.0:
        raise UsageError(f"--angle must not be a multiple of 360 degrees, got {args.angle}")
    settings = PTRSettings(max_iterations=args.max_iterations, solver=args.solver.upper())
    result = solve_min_time_slew(args.axis, args.angle, nodes=args.nodes,
                                 omega_max_rad_s=args.omega_max, power_max_W=args.power_max,
                                 energy_max_J=args.energy_max, settings=settings)
    scp = result.scp
    record = {
        "problem": "slew",
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "iterations": scp.iterations,
        "axis": [float(a) for a in result.axis],
        "angle_deg": result.angle_deg,
        "nodes": args.nodes,
        "omega_max_rad_s": args.omega_max,
        "power_max_W": args.power_max,
        "energy_max_J": args.energy_max,
        "solver": args.solver,
        "final_time_s": finite_or_none(result.final_time_s),
        "eigenaxis_time_s": finite_or_none(result.eigenaxis_time_s),
        "energy_J": finite_or_none(result.energy_J),
        "peak_power_W": finite_or_none(result.peak_power_W),
        "solve_time_s": scp.solve_s,
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
        "max_defect": finite_or_none(scp.max_defect),
    }
    if args.json:
        print(dumps(record))
    else:
        axis = ", ".join(f"{a:.4f}" for a in result.axis)
        print(f"Minimum-time slew of {result.angle_deg:g} deg about [{axis}] (K={args.nodes}, "
              f"{args.solver})")
        print(f"  status          {scp.status}: {scp.message}")
        print(f"  final time      {result.final_time_s:.4f} s "
              f"(eigenaxis manoeuvre {result.eigenaxis_time_s:.4f} s)")
        print(f"  ADCS energy     {result.energy_J:.2f} J, peak power {result.peak_power_W:.2f} W")
        print(f"  max defect      {scp.max_defect:.2e} (quaternion error, open-loop solve_ivp)")
        print(f"  time            solve {record['solve_time_s']:.3f} s, compile "
              f"{scp.compile_s:.3f} s, defect check {scp.defect_s:.3f} s")
    return 0 if scp.converged else 1

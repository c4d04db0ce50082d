"""The ``sc-baselines`` command: one subcommand per job, each a small function.

    sc-baselines solve slew --axis 1,1,1 --angle 60 [--nodes 30] [--omega-max 0.05]
                            [--power-max W] [--energy-max J] [--solver qoco|clarabel]
                            [--max-iterations 20] [--json]
    sc-baselines simulate areostationary --n 10 --sols 355 --seed 0 [--plots DIR] [--json]
    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR [--jobs J]
    sc-baselines bench [--quick] [--suite FILE.yaml] [--out DIR] [--resume]
    sc-baselines report --runs DIR... --out DIR [--training-runs DIR...]
    sc-baselines slew-table --axes N --angles M --workers W --out FILE.csv [--resume]
                            [--principal-axes] [--fit] [--fit-dir DIR]

Adding a subcommand: write ``_add_<name>(subparsers)`` that creates its parser and sets
``handler=`` to a function ``(args) -> exit code``, and list it in ``_COMMANDS``. Problems of
``solve`` are registered the same way in ``_SOLVE_PROBLEMS``.

Exit codes: 0 success; 1 the job ran but did not succeed (e.g. the SCP did not converge);
2 a usage error (bad flag value, unknown subcommand or problem), reported as one line on
stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence

__all__ = ["main"]

PROG = "sc-baselines"


class UsageError(Exception):
    """A mistake the user can fix: printed as one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single stderr line and exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


# ----------------------------------------------------------------------------- value parsers
def _vector3(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z numbers, got {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z, got {text!r}")
    return values


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _int_at_least(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def _json_number(value: float) -> float | None:
    """JSON has no NaN/Infinity: non-finite numbers become null."""
    value = float(value)
    return value if math.isfinite(value) else None


# ----------------------------------------------------------------------------- solve slew
def _add_solve_slew(problems) -> None:
    p = problems.add_parser("slew", help="Minimum-Time Slew OCP (thesis Sec. 3.2)",
                            description="Rest-to-rest minimum-time slew from the identity "
                            "attitude to an Euler axis-angle target, Table 3.1 vehicle.")
    p.add_argument("--axis", type=_vector3, required=True, metavar="X,Y,Z",
                   help="Euler axis in the body frame (any nonzero length)")
    p.add_argument("--angle", type=_finite_float, required=True, metavar="DEG",
                   help="slew angle [deg], nonzero")
    p.add_argument("--nodes", type=_int_at_least(3), default=30, metavar="K",
                   help="temporal nodes K (default 30)")
    p.add_argument("--omega-max", type=_positive_float, default=None, metavar="RAD_S",
                   help="slew-rate bound ||omega||_2 <= RAD_S (3.8) [rad/s] (default none)")
    p.add_argument("--power-max", type=_positive_float, default=None, metavar="W",
                   help="ADCS power bound (3.27) at the nodes [W] (default none)")
    p.add_argument("--energy-max", type=_positive_float, default=None, metavar="J",
                   help="ADCS energy bound (3.28) [J] (default none)")
    p.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"), default="qoco",
                   help="convex solver (default qoco)")
    p.add_argument("--max-iterations", type=_int_at_least(1), default=20, metavar="N",
                   help="N_max of the PTR algorithm (default 20)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(handler=_run_solve_slew)


def _run_solve_slew(args: argparse.Namespace) -> int:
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
        "final_time_s": _json_number(result.final_time_s),
        "eigenaxis_time_s": _json_number(result.eigenaxis_time_s),
        "energy_J": _json_number(result.energy_J),
        "peak_power_W": _json_number(result.peak_power_W),
        "solve_time_s": scp.solve_s,
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
        "max_defect": _json_number(scp.max_defect),
    }
    if args.json:
        print(json.dumps(record))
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


# ----------------------------------------------------------------------------- delegated jobs
def _delegate(module: str, function: str) -> Callable[[argparse.Namespace], int]:
    """Handler running ``module.function(args)``; its ValueErrors are usage errors."""

    def run(args: argparse.Namespace) -> int:
        import importlib

        try:
            return getattr(importlib.import_module(module), function)(args)
        except ValueError as exc:
            raise UsageError(str(exc)) from None

    return run


def _add_delegated(subparsers, name: str, help_text: str, module: str, add: str,
                   run: str) -> None:
    import importlib

    p = subparsers.add_parser(name, help=help_text, description=help_text)
    getattr(importlib.import_module(module), add)(p)
    p.set_defaults(handler=_delegate(module, run))


def _add_solve_pointing(problems) -> None:
    _add_delegated(problems, "pointing", "Minimum-Effort Multi-Target Pointing OCP (thesis "
                   "Sec. 3.3) on the default Earth-observation pass, K = 601",
                   "baselines.pointing_cli", "add_solve_pointing_arguments",
                   "run_solve_pointing")


def _add_solve_orbit_raise(problems) -> None:
    _add_delegated(problems, "orbit-raise", "minimum-time low-thrust orbit raise and "
                   "circularization (thesis Sec. 4.2), with or without J2 and drag",
                   "baselines.orbits_cli", "add_solve_orbit_raise_arguments",
                   "run_solve_orbit_raise")


def _add_solve_leo_phasing(problems) -> None:
    _add_delegated(problems, "leo-phasing", "minimum-time phasing of N satellites to equal "
                   "spacing on a 600 km circular orbit (thesis Sec. 5.2)",
                   "baselines.orbits_cli", "add_solve_leo_phasing_arguments",
                   "run_solve_leo_phasing")


def _add_solve_sail(problems) -> None:
    _add_delegated(problems, "sail", "minimum-time solar-sail rendezvous (thesis Sec. 4.3): "
                   "1 AU circular ecliptic orbit to a 2 AU circular orbit inclined 5 deg",
                   "baselines.sail_cli", "add_solve_sail_arguments", "run_solve_sail")


def _add_simulate_pointing(scenarios) -> None:
    _add_delegated(scenarios, "pointing", "track the planned pointing trajectory with TVLQR or "
                   "open loop, optionally with the thesis' inertia mismatch (3.33)",
                   "baselines.pointing_cli", "add_simulate_pointing_arguments",
                   "run_simulate_pointing")


def _add_evaluate(commands) -> None:
    _add_delegated(commands, "evaluate", "run a policy on an environment over seeded episodes "
                   "(seeds S..S+N-1); writes episodes.csv, summary.json, config.json",
                   "baselines.evaluate", "add_evaluate_arguments", "run_evaluate_command")


def _add_bench(commands) -> None:
    _add_delegated(commands, "bench", "the benchmark: every environment with every applicable "
                   "reference policy and heuristic; writes evaluations, REPORT.md and plots",
                   "baselines.bench", "add_bench_arguments", "run_bench_command")


def _add_report(commands) -> None:
    _add_delegated(commands, "report", "comparison reports from evaluate/bench outputs: per-env "
                   "tables with IQM and 95 % stratified-bootstrap intervals, ratios to the best "
                   "reference policy, learning curves", "baselines.rl_report",
                   "add_report_arguments", "run_report_command")


# ----------------------------------------------------------------------------- slew-table
def _add_slew_table(commands) -> None:
    from baselines.slew_table import add_slew_table_arguments

    p = commands.add_parser("slew-table", help="slew time/energy table over axes x angles "
                            "(thesis Figs. 3.9-3.10, Table 3.4)",
                            description="Solve the Minimum-Time Slew OCP over N equidistributed "
                            "axes times M magnitudes in a process pool; rows are appended as "
                            "they finish, --resume skips finished rows, --fit writes the "
                            "T = a theta^b and E = c theta + d models.")
    add_slew_table_arguments(p)
    p.set_defaults(handler=_run_slew_table)


def _run_slew_table(args: argparse.Namespace) -> int:
    from baselines.slew_table import run_slew_table_command

    try:
        return run_slew_table_command(args)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


# ----------------------------------------------------------------------------- simulate
def _add_simulate_areostationary(scenarios) -> None:
    p = scenarios.add_parser("areostationary", help="distributed passivity-based phasing of an "
                             "areostationary constellation (thesis Ch. 6)",
                             description="Closed-loop phasing of N satellites under the "
                             "passivity controller (6.10), (6.14), (6.34)-(6.36), with Phobos "
                             "and Deimos perturbations, from the Sec. 6.5 initial conditions.")
    p.add_argument("--n", type=_int_at_least(2), default=10, metavar="N",
                   help="number of satellites (default 10)")
    p.add_argument("--sols", type=_positive_float, default=355.0, metavar="S",
                   help="simulated time [sol] (default 355)")
    p.add_argument("--seed", type=_int_at_least(0), default=0, metavar="K",
                   help="initial-condition seed (default 0)")
    p.add_argument("--feedback", choices=("continuous", "sampled"), default="continuous",
                   help="continuous: the thesis' closed loop with its gains; sampled: thrust "
                   "held over each control step, as in the env (default continuous)")
    p.add_argument("--control-step-s", type=_positive_float, default=600.0, metavar="S",
                   help="integration (and hold) step [s] (default 600)")
    p.add_argument("--no-moons", action="store_true", help="omit Phobos and Deimos")
    p.add_argument("--plots", type=str, default=None, metavar="DIR",
                   help="write figures like thesis Figs. 6.4-6.6 into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(handler=_run_simulate_areostationary)


def _run_simulate_areostationary(args: argparse.Namespace) -> int:
    from baselines.passivity import plot_areostationary, simulate_areostationary

    result = simulate_areostationary(args.n, args.sols, args.seed, moons=not args.no_moons,
                                     control_step_s=args.control_step_s,
                                     feedback=args.feedback)
    history = result.pop("history")
    plots = [str(p) for p in plot_areostationary(history, args.plots)] if args.plots else []
    record = {"scenario": "areostationary", **result, "plots": plots}
    if args.json:
        print(json.dumps(record))
    else:
        ttt = record["time_to_tolerance_sols"]
        print(f"Passivity-based phasing of {args.n} areostationary satellites, seed {args.seed}, "
              f"{args.sols:g} sols ({args.feedback} feedback, moons {not args.no_moons})")
        print("  time to 0.5 deg spacing  " + ("never" if ttt is None else f"{ttt:.2f} sols"))
        print(f"  final spacing error      {record['final_spacing_err_deg_max']:.3f} deg (max)")
        print(f"  peak commanded thrust    {record['max_thrust_N'] * 1e3:.1f} mN per axis")
        dv = record["delta_v_m_s"]
        print(f"  delta-v                  {min(dv):.0f}-{max(dv):.0f} m/s per satellite")
        for path in plots:
            print(f"  wrote {path}")
    return 0 if record["time_to_tolerance_sols"] is not None else 1


_SIMULATE_SCENARIOS: tuple[Callable, ...] = (_add_simulate_areostationary,
                                             _add_simulate_pointing)


def _add_simulate(commands) -> None:
    p = commands.add_parser("simulate", help="closed-loop simulations (tracking, passivity)")
    scenarios = p.add_subparsers(dest="scenario", metavar="SCENARIO", required=True,
                                 parser_class=_Parser)
    for add in _SIMULATE_SCENARIOS:
        add(scenarios)


# ----------------------------------------------------------------------------- registry
_SOLVE_PROBLEMS: tuple[Callable, ...] = (_add_solve_slew, _add_solve_pointing,
                                         _add_solve_orbit_raise, _add_solve_leo_phasing,
                                         _add_solve_sail)


def _add_solve(commands) -> None:
    p = commands.add_parser("solve", help="solve one of the thesis' optimal control problems")
    problems = p.add_subparsers(dest="problem", metavar="PROBLEM", required=True,
                                parser_class=_Parser)
    for add in _SOLVE_PROBLEMS:
        add(problems)


_COMMANDS: tuple[Callable, ...] = (_add_solve, _add_simulate, _add_evaluate, _add_bench,
                                   _add_report, _add_slew_table)


def build_parser() -> argparse.ArgumentParser:
    """The full ``sc-baselines`` argument parser."""
    parser = _Parser(prog=PROG, description="Classical baselines for the sc-envs benchmark.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True,
                                     parser_class=_Parser)
    for add in _COMMANDS:
        add(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sc-baselines`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except UsageError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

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
import sys
from collections.abc import Callable, Sequence

from baselines.common.errors import UsageError

__all__ = ["main"]

PROG = "sc-baselines"


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single stderr line and exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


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


def _add_solve_slew(problems) -> None:
    _add_delegated(problems, "slew", "Minimum-Time Slew OCP (thesis Sec. 3.2): rest-to-rest "
                   "from the identity attitude to an Euler axis-angle target, Table 3.1 vehicle",
                   "baselines.slew_cli", "add_solve_slew_arguments", "run_solve_slew")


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


def _add_simulate_areostationary(scenarios) -> None:
    _add_delegated(scenarios, "areostationary", "distributed passivity-based phasing of an "
                   "areostationary constellation (thesis Ch. 6): the controller (6.10), (6.14), "
                   "(6.34)-(6.36) with Phobos and Deimos perturbations, from the Sec. 6.5 "
                   "initial conditions", "baselines.passivity_cli",
                   "add_simulate_areostationary_arguments", "run_simulate_areostationary")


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

"""The ``sc-baselines`` command: one subcommand per job, each a small function.

    sc-baselines solve slew --axis 1,1,1 --angle 60 [--nodes 30] [--omega-max 0.05]
                            [--power-max W] [--energy-max J] [--bounds continuous|nodes]
                            [--solver qoco|clarabel] [--max-iterations 100] [--json]
    sc-baselines solve pointing [--random-task SEED] [--initial-rates slerp|zero] [--json]
    sc-baselines solve orbit-raise --h0-km 250 --h1-km 550 [--band-km LOW,HIGH] [--json]
    sc-baselines simulate areostationary --n 10 --sols 355 --seed 0 [--gains scaled|thesis]
                                         [--plots DIR] [--json]
    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR [--jobs J]
                          [--strict] [--force]
    sc-baselines bench [--quick] [--suite FILE.yaml] [--out DIR] [--resume|--force] [--strict]
    sc-baselines report --runs DIR... --out DIR [--training-runs DIR...]
    sc-baselines slew-table --axes N --angles M --workers W --out FILE.csv [--resume]
                            [--principal-axes] [--fit] [--fit-dir DIR]

Adding a subcommand: write ``_add_<name>(subparsers)`` that creates its parser and sets
``handler=`` to a function ``(args) -> exit code``, and list it in ``_COMMANDS``. Problems of
``solve`` are registered the same way in ``_SOLVE_PROBLEMS``.

Exit codes, the same for every subcommand (``baselines.common.errors``):

- 0: the job was done;
- 1: the computation failed: the handler raised ``ComputationFailed`` (one line on stderr,
  ``sc-baselines: error: <command>: <reason>``), or returned 1 after reporting the failure;
  any other exception escaping a handler is reported the same way with its type,
  ``sc-baselines: error: <command>: <ExceptionType>: <message>``, without a traceback
  (set ``SC_BASELINES_DEBUG=1`` to let it propagate with its traceback);
- 2: a usage error: argparse's (``sc-baselines <command>: error: ...``) or a
  ``UsageError`` raised by the handler before any work (``sc-baselines: error: <command>:
  ...``); a bare ``sc-baselines`` (or ``solve``/``simulate`` without a problem) names the
  choices;
- 130: interrupted (Ctrl-C).

Each is one line on stderr. A negative number after a flag (``--axis -1,0,0``,
``--angle -30``) is read as the flag's value, not as an unknown option.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Callable, Sequence

from baselines.common.errors import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    ComputationFailed,
    UsageError,
    one_line,
)

__all__ = ["DEBUG_ENV", "build_parser", "main"]

PROG = "sc-baselines"
#: Set to 1 to let an exception escaping a handler propagate with its traceback.
DEBUG_ENV = "SC_BASELINES_DEBUG"
# A flag value that argparse would take for an option: a negative number or a list of
# numbers starting with one ("-1", "-1,0,0", "-.5", "-1e-3", "-inf", "-nan").
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _attach_negative_values(argv: Sequence[str]) -> list[str]:
    """``--flag -1,0,0`` -> ``--flag=-1,0,0``, so that argparse reads the value as the flag's
    (it takes any token starting with "-" that is not a plain negative number for an
    option, and "--axis -1,0,0" would be "expected one argument")."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if (token.startswith("--") and len(token) > 2 and "=" not in token
                and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1])):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
            continue
        out.append(token)
        i += 1
    return out


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single stderr line and exit code 2, and which reads
    a negative number after a flag as its value."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {one_line(message)}\n")

    def parse_known_args(self, args=None, namespace=None):
        args = sys.argv[1:] if args is None else list(args)
        return super().parse_known_args(_attach_negative_values(args), namespace)


def _choose(what: str, choices: list[str], usage: str) -> Callable[[argparse.Namespace], int]:
    """Handler of a command given without its required choice: a usage error naming them."""

    def run(args: argparse.Namespace) -> int:
        raise UsageError(f"{what} is required: one of {', '.join(choices)} ({one_line(usage)}; "
                         "add --help for more)")

    return run


# ----------------------------------------------------------------------------- delegated jobs
def _delegate(module: str, function: str) -> Callable[[argparse.Namespace], int]:
    """Handler running ``module.function(args)`` (imported when the command runs)."""

    def run(args: argparse.Namespace) -> int:
        import importlib

        return getattr(importlib.import_module(module), function)(args)

    return run


def _add_delegated(subparsers, name: str, help_text: str, module: str, add: str,
                   run: str) -> None:
    import importlib

    p = subparsers.add_parser(name, help=help_text, description=help_text)
    getattr(importlib.import_module(module), add)(p)
    p.set_defaults(handler=_delegate(module, run), command_name=p.prog[len(PROG) + 1:])


def _add_solve_slew(problems) -> None:
    _add_delegated(problems, "slew", "Minimum-Time Slew OCP (thesis Sec. 3.2): rest-to-rest "
                   "from the identity attitude to an Euler axis-angle target, Table 3.1 vehicle",
                   "baselines.cli.slew", "add_solve_slew_arguments", "run_solve_slew")


def _add_solve_pointing(problems) -> None:
    _add_delegated(problems, "pointing", "Minimum-Effort Multi-Target Pointing OCP (thesis "
                   "Sec. 3.3) on the default Earth-observation pass, K = 601",
                   "baselines.cli.pointing", "add_solve_pointing_arguments",
                   "run_solve_pointing")


def _add_solve_orbit_raise(problems) -> None:
    _add_delegated(problems, "orbit-raise", "minimum-time low-thrust orbit raise or lowering "
                   "and circularization (thesis Sec. 4.2), with or without J2 and drag, in a "
                   "configurable altitude band",
                   "baselines.cli.orbits", "add_solve_orbit_raise_arguments",
                   "run_solve_orbit_raise")


def _add_solve_leo_phasing(problems) -> None:
    _add_delegated(problems, "leo-phasing", "minimum-time phasing of N satellites to equal "
                   "spacing on a 600 km circular orbit (thesis Sec. 5.2)",
                   "baselines.cli.orbits", "add_solve_leo_phasing_arguments",
                   "run_solve_leo_phasing")


def _add_solve_sail(problems) -> None:
    _add_delegated(problems, "sail", "minimum-time solar-sail rendezvous (thesis Sec. 4.3): "
                   "1 AU circular ecliptic orbit to a 2 AU circular orbit inclined 5 deg",
                   "baselines.cli.sail", "add_solve_sail_arguments", "run_solve_sail")


def _add_simulate_areostationary(scenarios) -> None:
    _add_delegated(scenarios, "areostationary", "distributed passivity-based phasing of an "
                   "areostationary constellation (thesis Ch. 6): the controller (6.10), (6.14), "
                   "(6.34)-(6.36) with Phobos and Deimos perturbations, from the Sec. 6.5 "
                   "initial conditions", "baselines.cli.passivity",
                   "add_simulate_areostationary_arguments", "run_simulate_areostationary")


def _add_simulate_pointing(scenarios) -> None:
    _add_delegated(scenarios, "pointing", "track the planned pointing trajectory with TVLQR or "
                   "open loop, optionally with the thesis' inertia mismatch (3.33)",
                   "baselines.cli.pointing", "add_simulate_pointing_arguments",
                   "run_simulate_pointing")


def _add_evaluate(commands) -> None:
    _add_delegated(commands, "evaluate", "run a policy on an environment over seeded episodes "
                   "(seeds S..S+N-1); writes episodes.csv, summary.json, config.json",
                   "baselines.cli.evaluate", "add_evaluate_arguments", "run_evaluate_command")


def _add_bench(commands) -> None:
    _add_delegated(commands, "bench", "the benchmark: every environment with every applicable "
                   "reference policy and heuristic; writes evaluations, REPORT.md and plots",
                   "baselines.evaluation.bench", "add_bench_arguments", "run_bench_command")


def _add_report(commands) -> None:
    _add_delegated(commands, "report", "comparison reports from evaluate/bench outputs: per-env "
                   "tables with IQM and 95 % stratified-bootstrap intervals, ratios to the best "
                   "reference policy, learning curves", "baselines.evaluation.report",
                   "add_report_arguments", "run_report_command")


# ----------------------------------------------------------------------------- slew-table
def _add_slew_table(commands) -> None:
    from baselines.ocp.slew_table.table import add_slew_table_arguments

    p = commands.add_parser("slew-table", help="slew time/energy table over axes x angles "
                            "(thesis Figs. 3.9-3.10, Table 3.4)",
                            description="Solve the Minimum-Time Slew OCP over N equidistributed "
                            "axes times M magnitudes in a process pool; rows are appended as "
                            "they finish, --resume skips finished rows, --fit writes the "
                            "T = a theta^b and E = c theta + d models.")
    add_slew_table_arguments(p)
    p.set_defaults(handler=_delegate("baselines.ocp.slew_table.table", "run_slew_table_command"),
                   command_name="slew-table")


# ----------------------------------------------------------------------------- simulate
_SIMULATE_SCENARIOS: tuple[Callable, ...] = (_add_simulate_areostationary,
                                             _add_simulate_pointing)


def _add_group(commands, name: str, help_text: str, dest: str, metavar: str,
               members: tuple[Callable, ...]) -> None:
    """A command whose subcommands are ``members`` (``solve PROBLEM``, ``simulate SCENARIO``)."""
    p = commands.add_parser(name, help=help_text, description=help_text)
    choices = p.add_subparsers(dest=dest, metavar=metavar, parser_class=_Parser)
    for add in members:
        add(choices)
    p.set_defaults(handler=_choose(metavar, list(choices.choices),
                                   p.format_usage()), command_name=name)


def _add_simulate(commands) -> None:
    _add_group(commands, "simulate", "closed-loop simulations (tracking, passivity)",
               "scenario", "SCENARIO", _SIMULATE_SCENARIOS)


# ----------------------------------------------------------------------------- registry
_SOLVE_PROBLEMS: tuple[Callable, ...] = (_add_solve_slew, _add_solve_pointing,
                                         _add_solve_orbit_raise, _add_solve_leo_phasing,
                                         _add_solve_sail)


def _add_solve(commands) -> None:
    _add_group(commands, "solve", "solve one of the thesis' optimal control problems",
               "problem", "PROBLEM", _SOLVE_PROBLEMS)


_COMMANDS: tuple[Callable, ...] = (_add_solve, _add_simulate, _add_evaluate, _add_bench,
                                   _add_report, _add_slew_table)


def build_parser() -> argparse.ArgumentParser:
    """The full ``sc-baselines`` argument parser."""
    parser = _Parser(prog=PROG, description="Classical baselines for the sc-envs benchmark. "
                     "Exit codes: 0 done, 1 the computation failed, 2 usage error.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in _COMMANDS:
        add(commands)
    parser.set_defaults(handler=_choose("COMMAND", list(commands.choices),
                                        parser.format_usage()), command_name="")
    return parser


def _say(line: str) -> None:
    print(one_line(line), file=sys.stderr, flush=True)


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


def _unexpected(where: str, exc: BaseException) -> int:
    detail = one_line(exc)
    _say(f"{PROG}: error: {where}{type(exc).__name__}" + (f": {detail}" if detail else ""))
    return EXIT_FAILED


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sc-baselines`` console script; returns the exit code (see the
    module docstring) instead of raising, argparse's own exits included."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2), already printed
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    except KeyboardInterrupt:
        _say(f"{PROG}: interrupted")
        return EXIT_INTERRUPTED
    except Exception as exc:  # e.g. a subcommand module that fails to import
        if _debug():
            raise
        return _unexpected("startup: ", exc)
    where = f"{args.command_name}: " if args.command_name else ""
    try:
        code = args.handler(args)
    except KeyboardInterrupt:
        _say(f"{PROG}: interrupted: {args.command_name or PROG}")
        return EXIT_INTERRUPTED
    except Exception as exc:
        if _debug():
            raise
        if isinstance(exc, UsageError):
            _say(f"{PROG}: error: {where}{exc}")
            return EXIT_USAGE
        if isinstance(exc, ComputationFailed):
            _say(f"{PROG}: error: {where}{exc}")
            return EXIT_FAILED
        return _unexpected(where, exc)
    return 0 if code is None else int(code)


if __name__ == "__main__":
    sys.exit(main())

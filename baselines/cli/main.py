"""The ``sc-baselines`` command: the dispatcher of the commands of ``baselines.cli``.

    sc-baselines --version
    sc-baselines solve slew --axis 1,1,1 --angle 60 [--nodes 30] [--omega-max 0.05]
                            [--power-max W] [--energy-max J] [--bounds continuous|nodes]
                            [--solver qoco|clarabel] [--max-iterations 100]
    sc-baselines solve pointing [--random-task SEED] [--initial-rates slerp|zero]
    sc-baselines solve orbit-raise --h0-km 250 --h1-km 550 [--band-km LOW,HIGH]
    sc-baselines simulate areostationary --n 10 --sols 355 --seed 0 [--gains scaled|thesis]

Every ``solve`` and ``simulate`` command also takes the result flags
(``baselines.cli.command.add_result_flags``): ``--json`` (the record as one strict-JSON
object on stdout), ``--out FILE`` (the record with the trajectory, strict JSON, written
atomically), ``--plots DIR`` (the figures) and ``--verbose`` (the PTR iterations and the
conic solver's log on stderr).

    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR [--jobs J]
                          [--strict] [--force]
    sc-baselines demos --env ID --policy NAME --episodes N --seed S --out DATASET_ID
                       [--data-path DIR] [--force] [--json]
    sc-baselines bench [--quick] [--suite FILE.yaml] [--out DIR] [--resume|--force] [--strict]
    sc-baselines report --runs DIR... --out DIR [--training-runs DIR...]
    sc-baselines slew-table --axes N --angles M --workers W --out FILE.csv [--resume]
                            [--principal-axes] [--fit] [--fit-dir DIR]

Adding a command: a module whose ``COMMANDS`` tuple holds its ``baselines.cli.command.Command``
(name, help, ``add_arguments(parser)``, ``run(args) -> exit code``, and the group for a
``solve`` problem or a ``simulate`` scenario), and its line in ``COMMAND_MODULES``. The order
of ``COMMAND_MODULES`` is the order of ``--help``.

Exit codes, the same for every subcommand (``baselines.common.errors``):

- 0: the job was done;
- 1: the computation failed: the handler raised ``ComputationFailed`` (one line on stderr,
  ``sc-baselines: error: <command>: <reason>``), or returned 1 after reporting the failure;
  any other exception escaping a handler is reported the same way with its type,
  ``sc-baselines: error: <command>: <ExceptionType>: <message>``, without a traceback
  (set ``SC_BASELINES_DEBUG=1`` to let it propagate with its traceback);
- 2: a usage error: argparse's (``sc-baselines <command>: error: ...``) or a
  ``UsageError`` raised by the handler before any work (``sc-baselines: error: <command>:
  ...``); ``solve``/``simulate`` without a problem names the choices; a bare
  ``sc-baselines`` prints the help (the list of commands) on stdout and that one line on
  stderr, and exits 2 as argparse does for a missing required argument (a script that calls
  it bare learns that nothing ran);
- 130: interrupted (Ctrl-C).

``sc-baselines --version`` prints the package version. Each error is one line on stderr.
A negative number after a flag (``--axis -1,0,0``,
``--angle -30``) is read as the flag's value, not as an unknown option.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import shutil
import sys
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from baselines.cli.command import Command
from baselines.common.errors import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    ComputationFailed,
    UsageError,
    one_line,
)
from sc_envs import __version__

__all__ = ["COMMAND_MODULES", "DEBUG_ENV", "GROUPS", "Parser", "attach_negative_values",
           "build_parser", "command_listing", "main"]

PROG = "sc-baselines"
#: Set to 1 to let an exception escaping a handler propagate with its traceback.
DEBUG_ENV = "SC_BASELINES_DEBUG"
#: The modules whose ``COMMANDS`` make up ``sc-baselines``, in the order of ``--help``.
COMMAND_MODULES = (
    "baselines.cli.slew",           # solve slew
    "baselines.cli.passivity",      # simulate areostationary
    "baselines.cli.pointing",       # solve pointing, simulate pointing
    "baselines.cli.orbits",         # solve orbit-raise, solve leo-phasing
    "baselines.cli.sail",           # solve sail
    "baselines.cli.evaluate",       # evaluate
    "baselines.cli.demos",          # demos
    "baselines.cli.bench",          # bench
    "baselines.cli.report",         # report
    "baselines.cli.slew_table",     # slew-table
)


@dataclass(frozen=True)
class Group:
    """A command whose subcommands are the ``Command``s naming it as their ``group``."""

    help: str
    dest: str
    metavar: str


GROUPS = {
    "solve": Group("solve one of the thesis' optimal control problems", "problem", "PROBLEM"),
    "simulate": Group("closed-loop simulations (tracking, passivity)", "scenario", "SCENARIO"),
}
# A flag value that argparse would take for an option: a negative number or a list of
# numbers starting with one ("-1", "-1,0,0", "-.5", "-1e-3", "-inf", "-nan").
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def attach_negative_values(argv: Sequence[str]) -> list[str]:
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


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single stderr line and exit code 2, and which reads
    a negative number after a flag as its value."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {one_line(message)}\n")

    def parse_known_args(self, args=None, namespace=None):
        args = sys.argv[1:] if args is None else list(args)
        return super().parse_known_args(attach_negative_values(args), namespace)


def _choose(what: str, choices: list[str], usage: str) -> Callable[[argparse.Namespace], int]:
    """Handler of a command given without its required choice: a usage error naming them."""

    def run(args: argparse.Namespace) -> int:
        raise UsageError(f"{what} is required: one of {', '.join(choices)} ({one_line(usage)}; "
                         "add --help for more)")

    return run


def _add_command(subparsers, command: Command) -> None:
    # argparse %-formats a help string (not a description): a literal "%" is "%%" there.
    p = subparsers.add_parser(command.name, help=command.help.replace("%", "%%"),
                              description=command.description or command.help)
    command.add_arguments(p)
    p.set_defaults(handler=command.run, command_name=p.prog[len(PROG) + 1:])


def _one_line(text: str, width: int) -> str:
    """``text`` on one line of at most ``width`` characters: whole if it fits, else cut
    before its first clause that does not ("; ", ": ", " ("), else at a word."""
    text = " ".join(text.split())
    if len(text) <= width:
        return text
    cuts = [i for sep in ("; ", ": ", " (") for i in [text.find(sep)] if width // 2 <= i <= width]
    if cuts:
        return text[:max(cuts)]
    return textwrap.shorten(text, width, placeholder=" ...")


def command_listing(entries: list[tuple[str, str]], width: int | None = None) -> str:
    """The ``commands:`` block of ``sc-baselines --help``: one line per (name, summary)."""
    width = width or max(60, min(shutil.get_terminal_size((100, 24)).columns, 120))
    column = max(len(name) for name, _ in entries) + 4
    lines = [f"  {name:<{column - 2}}{_one_line(text, width - column)}"
             for name, text in entries]
    return "commands (sc-baselines COMMAND --help for its flags):\n" + "\n".join(lines)


class _ListingFormatter(argparse.RawDescriptionHelpFormatter):
    """The top-level help: the commands are listed once, in the epilog, one line each."""

    def _iter_indented_subactions(self, action):
        return iter(())


def build_parser() -> argparse.ArgumentParser:
    """The full ``sc-baselines`` argument parser (imports every module of
    ``COMMAND_MODULES``)."""
    parser = Parser(prog=PROG, formatter_class=_ListingFormatter, description=textwrap.fill(
        "Classical baselines for the sc-envs benchmark: the thesis' optimal control problems, "
        "closed-loop simulations, evaluation of any policy on the environments, the benchmark "
        "suite and its reports. Exit codes: 0 done, 1 the computation failed, 2 usage error.",
        88))
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}",
                        help="print the sc-envs version and exit")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser,
                                     help="one of the commands listed below")
    groups: dict[str, tuple] = {}  # group name -> (its parser, its subparsers)
    listing: list[tuple[str, str]] = []
    for module in COMMAND_MODULES:
        for command in importlib.import_module(module).COMMANDS:
            listing.append((f"{command.group or ''} {command.name}".strip(),
                            command.summary or command.help))
            if command.group is None:
                _add_command(commands, command)
                continue
            if command.group not in groups:
                spec = GROUPS[command.group]
                p = commands.add_parser(command.group, help=spec.help, description=spec.help)
                groups[command.group] = p, p.add_subparsers(
                    dest=spec.dest, metavar=spec.metavar, parser_class=Parser)
            _add_command(groups[command.group][1], command)
    order = [*GROUPS, ""]  # solve's problems, simulate's scenarios, then the commands
    parser.epilog = command_listing(sorted(listing, key=lambda row: order.index(
        row[0].split()[0] if row[0].split()[0] in GROUPS else "")))
    for name, (p, choices) in groups.items():
        choices.help = f"one of: {', '.join(choices.choices)}"
        p.set_defaults(handler=_choose(GROUPS[name].metavar, list(choices.choices),
                                       p.format_usage()), command_name=name)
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
        parser = build_parser()
        args = parser.parse_args(argv)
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
    if args.command is None:  # bare ``sc-baselines``: the help, then the usage error
        print(parser.format_help(), end="", flush=True)
    try:
        code = args.handler(args)
    except KeyboardInterrupt:
        _say(f"{PROG}: interrupted: {args.command_name or PROG}")
        return EXIT_INTERRUPTED
    except Exception as exc:
        if _debug():
            raise
        if isinstance(exc, (UsageError, ComputationFailed)):
            _say(f"{PROG}: error: {where}{exc}")
            return EXIT_USAGE if isinstance(exc, UsageError) else EXIT_FAILED
        return _unexpected(where, exc)
    return 0 if code is None else int(code)


if __name__ == "__main__":
    sys.exit(main())

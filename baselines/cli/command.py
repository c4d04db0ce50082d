"""How a command of ``sc-baselines`` is declared, and the flags several commands share.

Each command module (``baselines.cli.slew``, ``.orbits``, ``.evaluate``, ...) ends with
``COMMANDS``, a tuple of ``Command``s; ``baselines.cli.main`` lists the modules and builds
the parser from them, in that order. A command is a parser hook ``add_arguments(parser)``
and a handler ``run(args) -> exit code`` that follows the contract of
``baselines.common.errors`` (``UsageError`` before any work, ``ComputationFailed`` for a
failed computation; the dispatcher turns them into exit codes 2 and 1).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Command", "add_json_flag", "add_solver_flag"]


@dataclass(frozen=True)
class Command:
    """One command: ``sc-baselines [group] name``.

    Attributes:
        name: its word on the command line ("slew", "evaluate").
        help: its line in the parent's list of commands (plain text: a "%" is a percent sign).
        add_arguments: adds its flags to the parser made for it.
        run: its handler, ``(args) -> exit code``.
        group: the command it is a choice of ("solve", "simulate"), None for a top-level one.
        description: its ``--help`` text (default: ``help``).
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], object]
    run: Callable[[argparse.Namespace], int]
    group: str | None = None
    description: str | None = None


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """``--json``: print the command's record as one strict-JSON object on stdout."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def add_solver_flag(parser: argparse.ArgumentParser, default: str | None,
                    help_text: str = "convex solver (default qoco)") -> None:
    """``--solver qoco|clarabel`` (case-insensitive), the convex solver of the PTR engine."""
    parser.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"),
                        default=default, help=help_text)

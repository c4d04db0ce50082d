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
import contextlib
import ctypes
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from baselines.common.argtypes import int_at_least

__all__ = ["Command", "add_episode_flags", "add_json_flag", "add_kwargs_flags", "add_result_flags",
           "add_solver_flag", "solver_logs"]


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
        summary: its line in ``sc-baselines --help`` (default: ``help``, cut to one line).
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], object]
    run: Callable[[argparse.Namespace], int]
    group: str | None = None
    description: str | None = None
    summary: str | None = None


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """``--json``: print the command's record as one strict-JSON object on stdout."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def add_episode_flags(parser: argparse.ArgumentParser) -> None:
    """``--episodes N`` and ``--seed S`` of the commands that run seeded episodes of a
    policy (``evaluate``, ``demos``): episode k is seeded S + k."""
    parser.add_argument("--episodes", type=int_at_least(1), default=10, metavar="N",
                        help="number of episodes (default 10)")
    parser.add_argument("--seed", type=int_at_least(0), default=0, metavar="S",
                        help="first seed, >= 0; episodes use S..S+N-1 (default 0)")


def add_kwargs_flags(parser: argparse.ArgumentParser, env_note: str = "") -> None:
    """``--env-kwargs JSON`` and ``--policy-kwargs JSON`` (parsed and checked by the
    command); ``env_note`` is appended to the first's help."""
    parser.add_argument("--env-kwargs", default="", metavar="JSON",
                        help=f"JSON object of env keyword arguments{env_note}")
    parser.add_argument("--policy-kwargs", default="", metavar="JSON",
                        help="JSON object of policy keyword arguments")


def add_result_flags(parser: argparse.ArgumentParser, plots_help: str) -> None:
    """The flags every ``solve`` / ``simulate`` command shares: ``--json``, ``--out FILE``
    (the full record, trajectory included, strict JSON written atomically), ``--plots DIR``
    (``plots_help`` says which figures) and ``--verbose`` (the solver's log on stderr)."""
    add_json_flag(parser)
    parser.add_argument("--out", type=Path, default=None, metavar="FILE",
                        help="write the full result, trajectory included, to FILE as strict "
                        "JSON (atomically)")
    parser.add_argument("--plots", type=Path, default=None, metavar="DIR", help=plots_help)
    parser.add_argument("--verbose", action="store_true",
                        help="print the PTR iterations and the conic solver's own log on "
                        "stderr (stdout keeps the result)")


@contextlib.contextmanager
def solver_logs(args: argparse.Namespace) -> Iterator[bool]:
    """Yield whether ``--verbose`` was given; while it runs with ``--verbose``, file
    descriptor 1 points at stderr, so that what QOCO (C ``printf``) and Clarabel (Rust
    ``println``) print goes to stderr and stdout keeps only the result (one JSON object
    with ``--json``). C's stdio buffer is flushed before stdout is given back."""
    if not getattr(args, "verbose", False):
        yield False
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield True
    finally:
        sys.stdout.flush()
        with contextlib.suppress(OSError, AttributeError, TypeError):
            ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


def add_solver_flag(parser: argparse.ArgumentParser, default: str | None,
                    help_text: str = "convex solver (default qoco)") -> None:
    """``--solver qoco|clarabel`` (case-insensitive), the convex solver of the PTR engine."""
    parser.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"),
                        default=default, help=help_text)

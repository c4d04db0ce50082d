"""The two kinds of failure a command reports, and their exit codes.

One contract for every ``sc-baselines`` subcommand and ``python -m training.train``:

* exit 0: the job was done;
* exit 1: the computation failed (not converged, solver error, simulation diverged): a
  one-line reason on stderr, and a ``status``/``message`` in the JSON where there is one
  (``ComputationFailed``);
* exit 2: a usage error, one line on stderr, before any work starts (``UsageError``);
* exit 130: interrupted (Ctrl-C), one line on stderr.

Any other exception escaping a command is a bug or an unforeseen failure: the command line
reports it as exit 1 with one line naming its type (``baselines.cli.main``).
"""

from __future__ import annotations

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_USAGE", "ComputationFailed",
           "UsageError", "one_line"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, the shell's convention


class UsageError(ValueError):
    """A mistake the user can fix (a bad flag, option or file): exit code 2, one line.

    A ``ValueError`` so that library functions raising it read naturally to Python callers.
    """


class ComputationFailed(RuntimeError):
    """The job ran and failed (solver error, divergence, ...): exit code 1, one line."""


def one_line(text: object, limit: int | None = None) -> str:
    """``str(text)`` with every run of whitespace (newlines included) made one space; cut to
    at most ``limit`` characters (ending "...") if given."""
    line = " ".join(str(text).split())
    if limit is None or len(line) <= limit:
        return line
    return line[:limit - 3] + "..."

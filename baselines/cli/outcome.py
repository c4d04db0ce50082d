"""How a command that computes one record ends: ``solve orbit-raise``, ``solve leo-phasing``
and ``solve sail``.

Every handler (``run_solve_*``) does, in this order:

1. validate the flags (``UsageError``: exit 2, one stderr line, from the dispatcher) and
   check the output paths (``check_outputs``) and the memory estimate, before any work;
2. run the computation and build its record (through ``compute``): any exception it
   raises (solver, integrator, a ``ValueError`` from inside cvxpy) is a failed
   computation, not a usage error; then write the ``--plots`` figures;
3. ``finish``: write ``--out`` atomically (the record and, under ``"trajectory"``, the
   solved trajectory: ``trajectory_record``) and print the record (strict JSON with
   ``--json``, text otherwise); exit 0 if converged, else 1 with one stderr line naming the
   status and the reason. The record always carries ``status`` and ``message``.

With ``--verbose`` the computation runs inside ``baselines.cli.command.solver_logs``: the
PTR iterations and the solvers' logs go to stderr, stdout keeps the result.

``solve_and_finish`` does steps 2 and 3.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Callable
from typing import Any

from baselines.cli.command import solver_logs
from baselines.common.errors import EXIT_FAILED, EXIT_OK, one_line
from baselines.common.jsonio import dumps, finite_or_none, write_json
from baselines.common.preflight import check_output_dir, check_output_file

__all__ = ["MAX_LINE", "ComputationError", "check_outputs", "cli_message", "compute",
           "failure_record", "finish", "number_text", "solve_and_finish", "trajectory_record",
           "write_figures", "write_out"]

#: Longest stderr line [characters] (a message joining N satellites' reasons can be long).
MAX_LINE = 600


def number_text(value: Any, spec: str, unit: str = "") -> str:
    """``value`` formatted with ``spec`` and ``unit``, "n/a" when None or not finite."""
    value = finite_or_none(value)
    return "n/a" if value is None else f"{value:{spec}}{unit}"


def trajectory_record(t, x, u, x_layout: str, u_layout: str, **more: Any) -> dict | None:
    """The ``"trajectory"`` of an ``--out`` file: node times ``t_s`` [s], states ``x`` (one
    row per node) and inputs ``u``, with their layouts in words (units included); ``more``
    adds named arrays (e.g. a propagated state). None without a trajectory."""
    if x is None:
        return None
    return {"t_s": t, "x": x, "u": u, "x_layout": x_layout, "u_layout": u_layout, **more}


class ComputationError(Exception):
    """A computation that raised: carries the failure record for ``finish``."""

    def __init__(self, record: dict) -> None:
        super().__init__(record["message"])
        self.record = record


def check_outputs(args: argparse.Namespace) -> None:
    """``--out FILE`` and ``--plots DIR`` usable (``UsageError`` otherwise), before work."""
    if getattr(args, "out", None) is not None:
        check_output_file(args.out, "--out")
    if getattr(args, "plots", None) is not None:
        check_output_dir(args.plots, "--plots")


#: cvxpy's advice in a solver error, and what it means on this command line.
_CVXPY_ADVICE = ("solve with verbose=True", "rerun with --verbose")


def cli_message(message: str) -> str:
    """A solver's message as a CLI user can act on it: cvxpy's "solve with verbose=True" is
    "rerun with --verbose" (the flag that shows the solver's log here)."""
    return str(message).replace(*_CVXPY_ADVICE)


def failure_record(problem: str, status: str, message: str, **fields: Any) -> dict:
    """The record of a computation that produced no result."""
    return {"problem": problem, "converged": False, "status": status,
            "message": one_line(cli_message(message), MAX_LINE), **fields}


def compute(problem: str, fn: Callable[[], Any], captured: list | None = None,
            **fields: Any) -> Any:
    """``fn()``; any ``Exception`` becomes a ``ComputationError`` whose record has status
    "error" and the exception's type and message. Warnings raised inside (e.g. cvxpy's
    backend notices) are appended to ``captured`` as one-line strings instead of being
    printed, so stderr keeps one line; the handler puts them in the record."""
    captured = [] if captured is None else captured
    try:
        with warnings.catch_warnings(record=True) as caught:
            try:
                return fn()
            finally:
                for w in caught:
                    line = one_line(f"{w.category.__name__}: {w.message}", MAX_LINE)
                    if line not in captured:
                        captured.append(line)
    except Exception as exc:  # every failure inside the computation is exit 1, not 2
        raise ComputationError(failure_record(
            problem, "error", f"{type(exc).__name__}: {exc}", **fields,
            **({"warnings": captured} if captured else {}))) from exc


def write_figures(make: Callable[[], list], record: dict, key: str = "plots") -> str | None:
    """Write the figures (``make()`` returns their paths) into ``record[key]``; on failure
    return the reason and keep it as ``record["plots_error"]`` (the solve stays in the
    record; the command then exits 1). Warnings go to ``record["warnings"]``."""
    captured = record.setdefault("warnings", [])
    try:
        record[key] = [str(p) for p in compute(record.get("problem", ""), make, captured)]
    except ComputationError as exc:
        record["plots_error"] = exc.record["message"]
        return f"plots: {record['plots_error']}"
    return None


def write_out(args: argparse.Namespace, record: dict, trajectory: dict | None = None
              ) -> str | None:
    """Write ``--out`` if given (strict JSON, atomically): ``record``, with ``trajectory``
    under ``"trajectory"``. Returns None, or the reason it could not be written (the path
    was checked before the work, but the disk can still fail)."""
    if getattr(args, "out", None) is None:
        return None
    try:
        write_json(args.out, record if trajectory is None else
                   {**record, "trajectory": trajectory})
    except OSError as exc:
        return one_line(f"--out: cannot write {str(args.out)!r}: {exc}", MAX_LINE)
    return None


def finish(args: argparse.Namespace, prog: str, record: dict, lines: list[str],
           error: str | None = None, trajectory: dict | None = None) -> int:
    """Write ``--out`` (strict JSON, atomically: the record, with ``trajectory`` under
    ``"trajectory"`` if given), print the record, return the exit code: 0 if
    ``record["converged"]`` and no ``error`` (e.g. a figure that could not be written), else
    1 with ``prog: status: message`` (and the error) on one stderr line."""
    if isinstance(record.get("message"), str):
        record = {**record, "message": cli_message(record["message"])}
    reasons = [] if record.get("converged") else [f"{record.get('status')}: "
                                                  f"{record.get('message')}"]
    if error:
        reasons.append(error)
    out_error = write_out(args, record, trajectory)
    if out_error:
        record = {**record, "out_error": out_error}
        reasons.append(out_error)
    if getattr(args, "json", False):
        print(dumps(record))
    elif lines:
        print("\n".join(lines))
    if not reasons:
        return EXIT_OK
    print(one_line(f"{prog}: {'; '.join(reasons)}", MAX_LINE), file=sys.stderr)
    return EXIT_FAILED


def solve_and_finish(args: argparse.Namespace, prog: str, problem: str,
                     solve: Callable[[], Any], make_record: Callable[[Any], dict],
                     fields: dict, describe: Callable[[Any, dict], list[str]], *,
                     figures: Callable[[Any, Any], list] | None = None,
                     can_draw: Callable[[Any], bool] = lambda result: True,
                     figures_key: str = "plots", merge_fields: bool = True,
                     trajectory: Callable[[Any], dict | None] | None = None) -> int:
    """Steps 2 and 3 of the module docstring; returns the exit code.

    ``result = solve()`` and ``record = make_record(result)``, both through ``compute`` (one
    list of captured warnings, kept as ``record["warnings"]``); ``fields`` (the request: the
    flags as the problem read them) go into a failure record, which goes to ``finish``, and,
    with ``merge_fields``, over the record. Then, with ``--plots DIR`` and
    ``can_draw(result)``, ``figures(result, DIR)`` (the paths written, into
    ``record[figures_key]``; see ``write_figures``), and ``finish`` with
    ``describe(result, record)`` as the text output; ``trajectory(result)`` (a
    ``trajectory_record``) goes into the ``--out`` file.
    """
    captured: list[str] = []
    try:
        with solver_logs(args):
            result = compute(problem, solve, captured, **fields)
        record = compute(problem, lambda: make_record(result), captured, **fields)
        path = None if trajectory is None else compute(problem, lambda: trajectory(result),
                                                       captured, **fields)
    except ComputationError as exc:
        return finish(args, prog, exc.record, [])
    record = {**record, **(fields if merge_fields else {}), "warnings": captured}
    error = None
    if figures is not None and getattr(args, "plots", None) and can_draw(result):
        error = write_figures(lambda: figures(result, args.plots), record, figures_key)
    return finish(args, prog, record, describe(result, record), error, path)

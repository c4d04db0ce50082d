"""Minimum-time slew lookup table over a grid of Euler axis-angle rotations (thesis Sec. 3.2).

The thesis solves the Minimum-Time Slew OCP (3.4)-(3.12), rest to rest from the identity
quaternion, for 100 equidistributed rotation axes (Fig. 3.1) times 88 rotation magnitudes,
and records the minimum slew time and the ADCS energy of each instance (Figs. 3.9-3.10).
This module runs such instances (the grid is ``baselines.ocp.slew_table.grid``) in parallel
processes, or one Ray task each (``--backend ray``, ``baselines.common.backend``), and streams
one CSV row per solved instance in grid order, so that an interrupted run can be resumed (the
file and its sidecar: ``baselines.ocp.slew_table.csv_file``); it also holds the
``sc-baselines`` hook. Fits and their figures are in
``baselines.ocp.slew_table.fit``.

CSV columns (SI, degrees only in ``angle_deg``): instance id, unit axis n (body frame),
rotation magnitude [deg], minimum slew time t_f of (3.13) [s], ADCS energy of the FOH torques
in continuous time (B.39) [J], converged flag and status (``baselines.ocp.slew.solve``: PTR's
test, the open-loop defect and the bounds between nodes), SCP iterations, wall-clock solve time
[s]. The CSV is streamed, not written atomically: each row is appended and fsync'ed, and a
partial last line left by a kill is dropped on ``--resume``.

A solve function has the signature ``solve_fn(axis, angle_deg, *, nodes) -> result`` where
``result`` has the attributes (or mapping keys) ``converged``, ``status``, ``iterations``,
``final_time_s``, ``energy_J`` and optionally ``solve_time_s``. It must be a module-level
function so that it pickles into spawned worker processes. The default,
:func:`scp_min_time_solve`, calls ``baselines.ocp.slew.solve.solve_min_time_slew``, which
caches its compiled convex subproblem per process; worker processes live for the whole run, so
that cache is reused by every instance a worker receives; a killed run leaves no worker behind
(``baselines.ocp.slew_table.pool``).

Exit codes of the subcommand: 0 every instance converged; 1 some did not (or raised, or a
worker died), one stderr line, the rows on disk; 2 a usage error (bad option, unusable output
path, a size the machine cannot hold) before any instance is solved; 130 / 143 after SIGINT /
SIGTERM, the finished rows on disk (rerun with ``--resume``).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import BrokenExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines.common.backend import (
    BackendChoice,
    WorkerLost,
    add_backend_arguments,
    backend_choice,
    local_info,
    open_backend,
)
from baselines.common.errors import UsageError
from baselines.ocp.slew_table.csv_file import (
    COLUMNS,
    format_line,
    open_for_run,
    read_slew_csv,
    write_sidecar,
)
from baselines.ocp.slew_table.grid import (
    PRINCIPAL_AXES,
    SlewInstance,
    axis_label,
    fibonacci_sphere,
    principal_axis_grid,
    slew_grid,
)
from baselines.ocp.slew_table.pool import handle_termination, solved_chunks

__all__ = [
    "COLUMNS",
    "PRINCIPAL_AXES",
    "SlewInstance",
    "SlewTableSummary",
    "add_slew_table_arguments",
    "axis_label",
    "fibonacci_sphere",
    "principal_axis_grid",
    "principal_axis_rows",
    "read_slew_csv",
    "run_slew_instances",
    "run_slew_table",
    "run_slew_table_command",
    "scp_min_time_solve",
    "slew_grid",
]

#: Memory allowed per grid instance, for the size check before a run [B] (330 B measured
#: for the instance list; rows read back for the fit take about as much again).
_BYTES_PER_INSTANCE = 1000

SolveFn = Callable[..., object]


@dataclass(frozen=True)
class SlewTableSummary:
    """What one call of :func:`run_slew_instances` did.

    Attributes:
        out_csv: the CSV written.
        n_instances: instances in the requested set.
        n_skipped: instances already in the file (resume) and not solved again.
        n_solved: instances solved by this call (rows appended).
        n_not_converged: of those, rows with ``converged`` False (errors included).
        n_errors: of those, rows whose solve raised (status "error: ...").
    """

    out_csv: Path
    n_instances: int
    n_skipped: int
    n_solved: int
    n_not_converged: int
    n_errors: int


def scp_min_time_solve(axis, angle_deg: float, *, nodes: int):
    """Default solve function: ``baselines.ocp.slew.solve.solve_min_time_slew`` on the AgileImager.

    Imported lazily so that this module (and the worker processes' start-up) does not need
    the solver until an instance is solved.
    """
    from baselines.ocp.slew.solve import solve_min_time_slew

    result = solve_min_time_slew(np.asarray(axis, dtype=np.float64), float(angle_deg),
                                 nodes=nodes)
    # Iterations and solve time may live on the engine's result rather than on SlewResult.
    engine_result = getattr(result, "scp", None)
    iterations = getattr(result, "iterations", None)
    if iterations is None and engine_result is not None:
        iterations = engine_result.iterations
    return {"final_time_s": result.final_time_s, "energy_J": result.energy_J,
            "converged": result.converged, "status": result.status, "iterations": iterations,
            "solve_time_s": getattr(result, "solve_time_s", None)}


def _progress_bar(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="slew", dynamic_ncols=True,
                disable=not (enabled and sys.stderr.isatty()))


def _check_run_options(workers: int, nodes: int) -> None:
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    if nodes < 2:
        raise ValueError(f"nodes must be >= 2, got {nodes!r}")


def run_slew_instances(
    instances: Sequence[SlewInstance],
    out_csv,
    *,
    workers: int = 1,
    resume: bool = False,
    force: bool = False,
    nodes: int = 30,
    solve_fn: SolveFn | None = None,
    chunk_size: int = 1,
    progress: bool = True,
    backend: BackendChoice | None = None,
) -> SlewTableSummary:
    """Solve ``instances`` and append one CSV row per instance as each finishes.

    Each finished chunk of rows is flushed and fsync'ed, so a killed run loses only the
    instances in flight (and those finished after the oldest in flight). Rows appear in the
    order of ``instances`` whatever the backend. With ``resume`` the instances already in the
    file are skipped (a partial last line is dropped first); without it an existing
    non-empty file is refused unless ``force``. The sidecar ``<out_csv>.json`` records the
    run and its backend (``baselines.ocp.slew_table.csv_file.write_sidecar``).

    Args:
        instances: the instances to solve (ids must be unique).
        out_csv: CSV path; parent directories are created.
        workers: processes W >= 1; W = 1 solves in this process.
        resume: continue an existing file.
        force: overwrite an existing file (ignored with ``resume``).
        nodes: discretisation nodes K of each OCP (thesis Table 3.2: 30).
        solve_fn: module-level solve function (see module docstring); default SCP solver.
        chunk_size: instances per task; the solver's per-process cache makes 1 efficient.
        progress: show a tqdm bar when stderr is a terminal.
        backend: ``baselines.common.backend.BackendChoice``; None or local: the process pool
            of ``workers``; ray: one Ray task per chunk (``workers`` CPUs for a local Ray).

    Returns:
        A :class:`SlewTableSummary`.
    """
    _check_run_options(workers, nodes)
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size!r}")
    if len({inst.instance_id for inst in instances}) != len(instances):
        raise ValueError("instance ids must be unique")
    path = Path(out_csv)
    with contextlib.ExitStack() as stack:
        runner = stack.enter_context(open_backend(backend, workers))
        handle, done_ids = open_for_run(path, instances, resume=resume, force=force)
        stack.callback(handle.close)
        write_sidecar(path, n_instances=len(instances), nodes=nodes, resume=resume,
                      backend=local_info(workers) if runner is None else runner.info())
        todo = [inst for inst in instances if inst.instance_id not in done_ids]
        n_solved = n_not_converged = n_errors = 0
        solve = solve_fn if solve_fn is not None else scp_min_time_solve
        chunks = solved_chunks(todo, workers=workers, nodes=nodes, solve=solve,
                               chunk_size=chunk_size, runner=runner)
        with _progress_bar(len(todo), progress) as bar, contextlib.closing(chunks):
            for rows in chunks:
                handle.write("".join(format_line(row) for row in rows))
                handle.flush()
                os.fsync(handle.fileno())
                n_solved += len(rows)
                n_not_converged += sum(not row["converged"] for row in rows)
                n_errors += sum(row["status"].startswith("error:") for row in rows)
                bar.update(len(rows))
    return SlewTableSummary(path, len(instances), len(instances) - len(todo), n_solved,
                            n_not_converged, n_errors)


def run_slew_table(out_csv, n_axes: int, n_angles: int, workers: int = 1,
                   resume: bool = False, *, force: bool = False, nodes: int = 30,
                   solve_fn: SolveFn | None = None, progress: bool = True,
                   include_principal_axes: bool = False,
                   backend: BackendChoice | None = None) -> SlewTableSummary:
    """Solve the :func:`slew_grid` (optionally plus :func:`principal_axis_grid`) into a CSV.

    See :func:`run_slew_instances` for the streaming, resume, overwrite and backend rules.
    """
    instances = slew_grid(n_axes, n_angles)
    if include_principal_axes:
        instances += principal_axis_grid(n_angles)
    return run_slew_instances(instances, out_csv, workers=workers, resume=resume, force=force,
                              nodes=nodes, solve_fn=solve_fn, progress=progress,
                              backend=backend)


def principal_axis_rows(n_angles: int, *, nodes: int = 30, solve_fn: SolveFn | None = None,
                        workers: int = 1, out_csv=None, resume: bool = False,
                        force: bool = False, progress: bool = False) -> list[dict]:
    """Solve the x, y, z principal-axis sweep (Table 3.4) and return its rows.

    With ``out_csv`` the rows are also streamed to that CSV (same rules as
    :func:`run_slew_instances`) and the returned rows are those of the whole file;
    without it they are only returned, in id order.
    """
    instances = principal_axis_grid(n_angles)
    if out_csv is not None:
        run_slew_instances(instances, out_csv, workers=workers, resume=resume, force=force,
                           nodes=nodes, solve_fn=solve_fn, progress=progress)
        return read_slew_csv(out_csv)
    _check_run_options(workers, nodes)
    order = {inst.instance_id: i for i, inst in enumerate(instances)}
    solve = solve_fn if solve_fn is not None else scp_min_time_solve
    rows = [row for chunk in solved_chunks(instances, workers=workers, nodes=nodes,
                                           solve=solve, chunk_size=1)
            for row in chunk]
    return sorted(rows, key=lambda row: order[row["instance_id"]])



def add_slew_table_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the slew-table options to ``parser`` (a ``sc-baselines`` subcommand parser).

    Defaults reproduce the thesis grid: 100 axes x 88 magnitudes, K = 30 nodes.
    """
    parser.add_argument("--axes", type=int, default=100, metavar="N",
                        help="number of equidistributed rotation axes (Fig. 3.1; default 100)")
    parser.add_argument("--angles", type=int, default=88, metavar="M",
                        help="rotation magnitudes 180 k / M deg, k = 1..M (default 88)")
    parser.add_argument("--workers", type=int, default=1, metavar="W",
                        help="worker processes (default 1: solve in this process); with "
                        "--backend ray and no --address, the CPUs of the local Ray")
    parser.add_argument("--out", type=Path, default=Path("results/slew/slew_table.csv"),
                        metavar="FILE.csv", help="CSV of one row per instance, appended as "
                        "instances finish (default results/slew/slew_table.csv)")
    parser.add_argument("--resume", action="store_true",
                        help="continue an existing --out, skipping instances already in it")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out")
    parser.add_argument("--nodes", type=int, default=30, metavar="K",
                        help="discretisation nodes K >= 3 per OCP (thesis Table 3.2: 30)")
    parser.add_argument("--principal-axes", action="store_true",
                        help="also sweep the body x, y, z axes at the same magnitudes "
                        "(needed for the Table 3.4 comparison)")
    parser.add_argument("--fit", action="store_true",
                        help="fit T = a θ^b and E = c θ + d per axis and write JSON, Markdown "
                        "and PNG plots into --fit-dir")
    parser.add_argument("--fit-dir", type=Path, default=Path("results/slew"), metavar="DIR",
                        help="directory of the fit outputs (default results/slew)")
    add_backend_arguments(parser, "instance")
    return parser


def _validate_command(args: argparse.Namespace) -> BackendChoice:
    """Every usage check, before any instance is solved (``UsageError``, one line); returns
    the checked backend."""
    from baselines.common.preflight import check_memory, check_output_dir, check_output_file
    from baselines.ocp.slew.solve import check_slew_memory

    for flag, value, minimum in (("--axes", args.axes, 1), ("--angles", args.angles, 1),
                                 ("--workers", args.workers, 1), ("--nodes", args.nodes, 3)):
        if value < minimum:
            raise UsageError(f"{flag} must be >= {minimum}, got {value}")
    if args.resume and args.force:
        raise UsageError("--resume and --force are mutually exclusive")
    backend = backend_choice(args.backend, args.address)
    out = check_output_file(args.out, "--out")
    if out.exists() and out.stat().st_size > 0 and not (args.resume or args.force):
        raise UsageError(f"--out {out} already exists; pass --resume to continue it or "
                         f"--force to overwrite it")
    if args.fit:
        check_output_dir(args.fit_dir, "--fit-dir")
    n_instances = args.axes * args.angles + (3 * args.angles if args.principal_axes else 0)
    # The instance list and the rows read back: 330 B an instance measured, 1 kB allowed.
    check_memory(_BYTES_PER_INSTANCE * n_instances,
                 f"--axes {args.axes} --angles {args.angles}: the {n_instances:.3g}-instance grid")
    workers = min(args.workers, n_instances)
    check_slew_memory(args.nodes, bounded=False, processes=workers,
                      what=f"--nodes {args.nodes} with --workers {workers}: building the "
                      f"convex subproblem in each worker")
    return backend


def run_slew_table_command(args: argparse.Namespace) -> int:
    """Run the slew-table subcommand from parsed :func:`add_slew_table_arguments` options.

    Raises:
        UsageError: a one-line message for a bad option, output path or size (exit 2);
            nothing is solved or written in that case.

    Returns:
        0 if every instance of the file converged; 1 if some did not, raised inside the
        solver (its row says why) or a worker process died; 130 / 143 after SIGINT /
        SIGTERM. Finished rows are on disk in every case.
    """
    backend = _validate_command(args)
    out = Path(args.out)
    try:
        with handle_termination():
            summary = run_slew_table(out, args.axes, args.angles, args.workers, args.resume,
                                     force=args.force, nodes=args.nodes,
                                     include_principal_axes=args.principal_axes,
                                     backend=backend)
    except ValueError as exc:  # the file on disk is not a table of this grid
        raise UsageError(f"--out: {exc}") from None
    except (BrokenExecutor, WorkerLost) as exc:
        print(f"sc-baselines: slew-table: error: a worker process died ({exc}); finished "
              f"rows are in {out}, rerun with --resume", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"sc-baselines: slew-table: interrupted by {signal.Signals(signum).name}; "
              f"finished rows are in {out}, rerun with --resume", file=sys.stderr)
        return 128 + signum
    rows = read_slew_csv(out)
    failed = sum(not row["converged"] for row in rows)
    print(f"slew table {out}: {summary.n_solved} solved, {summary.n_skipped} already done, "
          f"{summary.n_not_converged} not converged ({summary.n_errors} errors), "
          f"{summary.n_instances} instances")
    if args.fit:
        from baselines.ocp.slew_table.fit import write_fit_outputs

        for path in write_fit_outputs(rows, Path(args.fit_dir)).values():
            print(f"wrote {path}")
    if failed:
        print(f"sc-baselines: slew-table: {failed} of {len(rows)} instances in {out} did not "
              f"converge (status column)", file=sys.stderr)
        return 1
    return 0

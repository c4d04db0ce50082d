"""``sc-baselines bench``: the benchmark suite from the shell (``baselines.evaluation.bench``).

    sc-baselines bench [--suite FILE.yaml] [--quick] [--out DIR] [--resume|--force]
                       [--jobs J] [--strict] [--backend local|ray] [--address ADDR]

DIR defaults to ``results/bench/<UTC timestamp>``; ``--resume`` without ``--out`` resumes the
most recent directory under ``results/bench``. Exit codes: 2 for a bad suite, flag or
``--out`` (one line naming the entry, before any training or evaluation); 1 (one line naming
the runs) if a training or an evaluation failed or had errored episodes, or, with
``--strict``, if a planning policy's plan failed; the report is written in every case.
"""

from __future__ import annotations

import time
from pathlib import Path

from baselines.cli.command import Command
from baselines.common.argtypes import int_at_least
from baselines.common.backend import add_backend_arguments, backend_choice
from baselines.common.errors import ComputationFailed
from baselines.evaluation.bench import load_suite, run_bench

__all__ = ["COMMANDS", "DEFAULT_RESULTS_DIR", "add_bench_arguments", "run_bench_command"]

DEFAULT_RESULTS_DIR = Path("results") / "bench"


def _latest_bench_dir() -> Path | None:
    if not DEFAULT_RESULTS_DIR.is_dir():
        return None
    dirs = sorted(p for p in DEFAULT_RESULTS_DIR.iterdir() if p.is_dir())
    return dirs[-1] if dirs else None


def _failures(runs: list[dict], strict: bool) -> list[str]:
    """One short reason per run (a ``bench.json`` run record) that makes the bench fail."""
    out = []
    for run in runs:
        if run["status"] == "failed":
            out.append(f"{run['subdir']} failed ({run['message'][:200]})")
        elif run["n_errors"]:
            out.append(f"{run['subdir']} had {run['n_errors']} errored episode(s)")
        elif strict and run["n_failed_plans"]:
            out.append(f"{run['subdir']} had {run['n_failed_plans']} failed plan(s)")
    return out


def add_bench_arguments(parser) -> None:
    """Flags of ``sc-baselines bench``."""
    parser.add_argument("--suite", default=None, metavar="FILE.yaml",
                        help="suite file (default: the packaged bench_suite.yml)")
    parser.add_argument("--quick", action="store_true",
                        help="fewer episodes and cheaper policies (the suite's quick settings)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default results/bench/<UTC timestamp>)")
    parser.add_argument("--resume", action="store_true",
                        help="skip runs whose complete output exists (default DIR: the latest)")
    parser.add_argument("--force", action="store_true",
                        help="run every run again over an existing DIR")
    parser.add_argument("--jobs", type=int_at_least(1), default=1, metavar="J",
                        help="worker processes per evaluation, and trainings run at once "
                             "(default 1)")
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 if a planning policy's plan failed in any episode")
    add_backend_arguments(parser, "episode and per training run")


def run_bench_command(args) -> int:
    """Run ``bench`` from parsed flags and print its summary line.

    Returns:
        0 if every available run ran without errored episodes (and, with ``--strict``,
        without failed plans).

    Raises:
        UsageError: a bad suite or flag, before any work.
        ComputationFailed: a failed training or evaluation, naming the runs.
    """
    backend = backend_choice(args.backend, args.address)
    suite = load_suite(args.suite)
    out = Path(args.out) if args.out else None
    if out is None and args.resume:
        out = _latest_bench_dir()
    if out is None:
        out = DEFAULT_RESULTS_DIR / time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    record = run_bench(suite, out, quick=args.quick, resume=args.resume, jobs=args.jobs,
                       suite_path=args.suite, force=args.force, backend=backend)
    runs = [r for e in record["entries"] for r in e["runs"]]
    counts = {s: sum(r["status"] == s for r in runs) for s in ("ran", "resumed", "unavailable",
                                                               "failed")}
    trainings = [r["training"] for r in runs if r["training"] is not None]
    trained = ""
    if trainings:
        done = {s: sum(t["status"] == s for t in trainings) for s in ("ran", "continued",
                                                                      "resumed", "failed")}
        trained = (f" ({len(trainings)} training(s): {done['ran']} ran, {done['continued']} "
                   f"continued, {done['resumed']} kept, {done['failed']} failed, "
                   f"{record['training_wall_s']:.1f} s)")
    errors = sum(r["n_errors"] for r in runs)
    failed_plans = sum(r["n_failed_plans"] for r in runs)
    print(f"bench: {counts['ran']} ran, {counts['resumed']} resumed, "
          f"{counts['unavailable']} unavailable, {counts['failed']} failed in "
          f"{record['wall_s']:.1f} s{trained}; {errors} errored episode(s), {failed_plans} "
          f"failed plan(s) -> {out / 'REPORT.md'}", flush=True)
    failures = _failures(runs, args.strict)
    if failures:
        raise ComputationFailed(f"{len(failures)} of {len(runs)} runs failed: "
                                + "; ".join(failures[:5])
                                + ("; ..." if len(failures) > 5 else "")
                                + f" (see {out / 'REPORT.md'})")
    return 0


COMMANDS = (
    Command("bench", "the benchmark: every environment with every applicable reference "
            "policy and heuristic; writes evaluations, REPORT.md and plots",
            add_bench_arguments, run_bench_command),
)

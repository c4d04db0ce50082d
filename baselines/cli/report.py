"""``sc-baselines report``: comparison reports of evaluate/bench outputs from the shell
(``baselines.evaluation.report``).

    sc-baselines report --runs DIR... --out DIR [--training-runs DIR...]
                        [--resamples B] [--bootstrap-seed S]

Prints the report paths; a bad input is a usage error (exit 2, one line) before anything is
written.
"""

from __future__ import annotations

import shlex

from baselines.cli.command import Command
from baselines.common.argtypes import int_at_least
from baselines.evaluation.report import write_reports
from baselines.evaluation.stats import DEFAULT_RESAMPLES

__all__ = ["COMMANDS", "add_report_arguments", "run_report_command"]


def add_report_arguments(parser) -> None:
    """Flags of ``sc-baselines report``."""
    parser.add_argument("--runs", nargs="+", required=True, metavar="DIR",
                        help="evaluate output directories (or directories holding them)")
    parser.add_argument("--out", required=True, metavar="DIR", help="report directory")
    parser.add_argument("--training-runs", nargs="+", default=[], metavar="DIR",
                        help="training directories with evaluations.npz (learning curves)")
    parser.add_argument("--resamples", type=int_at_least(1), default=DEFAULT_RESAMPLES,
                        metavar="B", help=f"bootstrap resamples (default {DEFAULT_RESAMPLES})")
    parser.add_argument("--bootstrap-seed", type=int_at_least(0), default=0, metavar="S",
                        help="seed of the bootstrap resampling, >= 0 (default 0)")


def run_report_command(args) -> int:
    """Write the reports from parsed flags and list them; user errors raise ``UsageError``
    before anything is written."""
    words = ["sc-baselines", "report", "--runs", *args.runs]
    if args.training_runs:
        words += ["--training-runs", *args.training_runs]
    words += ["--out", args.out]
    if args.resamples != DEFAULT_RESAMPLES:
        words += ["--resamples", str(args.resamples)]
    if args.bootstrap_seed:
        words += ["--bootstrap-seed", str(args.bootstrap_seed)]
    paths = write_reports(args.runs, args.out, args.training_runs, args.resamples,
                          args.bootstrap_seed, shlex.join(map(str, words)))
    for path in paths:
        print(path)
    return 0


COMMANDS = (
    Command("report", "comparison reports from evaluate/bench outputs: per-env tables with "
            "IQM and 95 % two-stage bootstrap intervals, ratios to the best reference "
            "policy, performance profiles, probability of improvement, learning curves",
            add_report_arguments, run_report_command,
            summary="comparison reports of evaluate/bench outputs, with learning curves"),
)

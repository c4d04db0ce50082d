"""The RL results pipeline: record the demonstration datasets, train every agent of the runs
table, evaluate the final models on the reference run's seeds, write the reports and
``summary.json``.

    python -m training.pipeline [--runs-table results/rl/runs.yml]
        [--stage datasets|train|evaluate|report|all] [--backend local|ray] [--address ADDR]
        [--jobs J] [--only SLUG...]

Run from the repository root with the project installed (``pip install -e ".[all]"``). The
table (``training.pipeline_table``) lists the runs and the demonstration datasets they start
from; the stages skip what is finished and resume what was interrupted, so the command can
be rerun after a kill: ``datasets`` (``training.pipeline_datasets``: every listed dataset
missing from the table's ``datasets_dir`` recorded as ``sc-baselines demos`` records it, in
this process; a bc-finetuned row trains with ``--pretrain-data-path <datasets_dir>``),
``train`` (``training.pipeline_stages``: ``jobs`` trainings at a time locally, default 2;
one Ray task per training with ``--backend ray``, on a local Ray of ``jobs`` CPUs or the
cluster at ``--address``, whose nodes must see the repository and the datasets at the same
path), ``evaluate`` (``sc-baselines evaluate`` on the same backend), ``report``
(``sc-baselines report`` over every row's reference bench run (the row's ``reference``,
else the table's), the evaluations and the learning curves, then ``training.summary``'s
``summary.json``); ``all`` runs the four. ``--only`` limits datasets, train and evaluate to
the named rows (the report always covers the whole table).

Exit codes: 0 done; 1 a recording, a training or an evaluation failed (the stages after it
do not run; one line each); 2 a usage error (bad flags, a bad table, a dataset recorded
otherwise than the table says, an unknown slug, Ray missing or no cluster at the address),
before any work; 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from baselines.cli.report import add_report_arguments, run_report_command
from baselines.common.backend import (
    add_backend_arguments,
    backend_choice,
    local_info,
    open_backend,
)
from baselines.common.errors import ComputationFailed, UsageError, one_line
from training.pipeline_datasets import dataset_stage
from training.pipeline_stages import evaluate_stage, train_stage
from training.pipeline_table import RunsTable, load_table, shown_path
from training.summary import write_summary

__all__ = ["DEFAULT_TABLE", "STAGES", "build_parser", "main", "report_stage", "run_pipeline"]

PROG = "python -m training.pipeline"
DEFAULT_TABLE = Path("results/rl/runs.yml")
STAGES = ("datasets", "train", "evaluate", "report", "all")


DESCRIPTION = ("Record the demonstrations, train, evaluate and report the RL agents of a "
               "runs table (results/rl/runs.yml); finished runs are skipped, interrupted ones "
               "resumed. "
               "Exit codes: 0 done, 1 a run failed, 2 usage error, 130 interrupted.")


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (and exit 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description=DESCRIPTION)
    parser.add_argument("--runs-table", type=Path, default=DEFAULT_TABLE, metavar="FILE.yml",
                        help=f"the runs table (default {DEFAULT_TABLE})")
    parser.add_argument("--stage", choices=STAGES, default="all",
                        help="datasets, train, evaluate, report or all of them in turn "
                        "(default all)")
    parser.add_argument("--jobs", type=int, default=int(os.environ.get("JOBS", "2") or 2),
                        metavar="J", help="trainings at a time and evaluation workers "
                        "(default $JOBS or 2); with --backend ray and no --address, the "
                        "CPUs of the local Ray")
    parser.add_argument("--only", nargs="+", default=None, metavar="SLUG",
                        help="train and evaluate only these rows of the table")
    add_backend_arguments(parser, "training run (and evaluation episode)")
    return parser


def report_stage(table: RunsTable, report_dir: Path | None = None,
                 summary_path: Path | None = None) -> dict:
    """``sc-baselines report`` over the rows' reference env directories, the evaluations
    and the training runs, then ``summary.json`` (default: the table's directories); the
    summary."""
    references = list(dict.fromkeys(row.reference / row.reference_run for row in table.rows))
    words = ["--runs", *(str(shown_path(r)) for r in references),
             str(shown_path(table.eval_dir)), "--training-runs",
             str(shown_path(table.train_dir)), "--out",
             str(shown_path(report_dir or table.report_dir))]
    parser = argparse.ArgumentParser(add_help=False)
    add_report_arguments(parser)
    run_report_command(parser.parse_args(words))
    return write_summary(table, summary_path or table.summary)


def run_pipeline(table: RunsTable, stage: str = "all", *, jobs: int = 2,
                 only: tuple[str, ...] | None = None, backend: str = "local",
                 address: str | None = None) -> int:
    """Run ``stage`` of the pipeline on ``table``; 0, or 1 when a run failed.

    Raises:
        UsageError: an unknown slug in ``only``, a bad ``jobs`` or backend, before any work.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise UsageError(f"--jobs must be an integer >= 1, got {jobs!r}")
    unknown = sorted(set(only or ()) - {row.slug for row in table.rows})
    if unknown:
        raise UsageError(f"--only: no row {', '.join(unknown)} in {table.path}; the rows: "
                         f"{', '.join(row.slug for row in table.rows)}")
    choice = backend_choice(backend, address)
    stages = ("datasets", "train", "evaluate", "report") if stage == "all" else (stage,)
    if "datasets" in stages:
        dataset_stage(table.row_datasets(tuple(only) if only else None),
                      shown_path(table.datasets_dir))
    if "train" in stages or "evaluate" in stages:
        with open_backend(choice, jobs) as runner:
            runs = table.runs(tuple(only) if only else None, absolute=runner is not None)
            if "train" in stages:
                info = runner.info() if runner is not None else local_info(jobs)
                records = train_stage(runs, jobs, runner, info)
                failed = [r["run"] for r in records if r["status"] == "failed"]
                if failed:
                    raise ComputationFailed(f"{len(failed)} of {len(runs)} trainings failed "
                                            f"({', '.join(failed)}; see train.log there)")
            if "evaluate" in stages:
                statuses = evaluate_stage(runs, jobs, choice.name, choice.address)
                bad = [run.name for run, s in zip(runs, statuses) if s in ("errors", "no model")]
                if bad:
                    raise ComputationFailed(f"{len(bad)} of {len(runs)} evaluations have no "
                                            f"model or errored episodes ({', '.join(bad)})")
    if "report" in stages:
        report_stage(table)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        table = load_table(args.runs_table)
        return run_pipeline(table, args.stage, jobs=args.jobs, only=args.only,
                            backend=args.backend, address=args.address)
    except UsageError as exc:
        parser.error(one_line(exc))
    except ComputationFailed as exc:
        print(f"{PROG}: failed: {one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; run it again to resume", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())

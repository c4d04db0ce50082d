"""The train and evaluate stages of the RL results pipeline (``training.pipeline``), by the
rules ``results/rl/run.sh`` had:

* **train**, per run (a row's seed): a directory holding ``model.zip`` is finished and
  skipped; one with checkpoints (``checkpoints/*.zip``) continues with ``training.train
  --resume``; one with neither (a fresh clone, holding only the committed records) is trained
  from scratch, its committed records removed first. Each training is a ``python -m
  training.train`` subprocess (its output appended to ``train.log`` beside it, not
  committed): ``jobs`` at a time on the local backend, or one Ray task each declaring the
  row's ``cpus`` and retried by Ray if its worker dies (the rules are applied inside the task,
  so a retry resumes from the checkpoints its first attempt left). Where it ran is written to
  ``pipeline.json`` in the run directory (``backend``: the
  ``baselines.common.backend`` record, ``host``, the command, wall time, exit status).
* **evaluate**, per run, in this process: an evaluation whose ``summary.json`` is newer than
  its model is kept; one interrupted (``config.json`` newer than the model, no summary)
  continues with ``sc-baselines evaluate --resume``; any other (no evaluation, or a model
  retrained since) is redone. The evaluation is ``sc-baselines evaluate``'s own
  (``baselines.cli.evaluate.run_evaluate_command``), its episodes on the same backend
  (``jobs`` processes, or one Ray task each), its ``config.json`` recording the backend.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from baselines.cli.evaluate import add_evaluate_arguments, run_evaluate_command
from baselines.common.checkpoints import CHECKPOINT_DIR
from baselines.common.errors import ComputationFailed
from baselines.common.jsonio import write_json
from training.pipeline_table import TrainingRun

__all__ = ["PIPELINE_FILE", "RECORD_FILES", "evaluate_stage", "train_run", "train_stage"]

#: The provenance record the pipeline writes into a training directory.
PIPELINE_FILE = "pipeline.json"
#: The committed records of a training run, removed before it is trained from scratch.
RECORD_FILES = ("config.yml", "command.txt", "versions.json", "evaluations.npz",
                PIPELINE_FILE)
LOG_FILE = "train.log"
_PR_SET_PDEATHSIG = 1
try:  # looked up here, not in the forked child (which must not take the loader's lock)
    _PRCTL = ctypes.CDLL(None).prctl if sys.platform.startswith("linux") else None
except (OSError, AttributeError):
    _PRCTL = None


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Linux: the training dies with the process that started it (a killed Ray worker or
    pipeline must not leave an orphan writing the run's files while a retry does)."""
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, int(signal.SIGKILL))


def _child_environment() -> dict:
    """This environment with this ``training`` package's root first on ``PYTHONPATH``."""
    root = str(Path(__file__).resolve().parent.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


def _last_line(log: Path, offset: int) -> str:
    with log.open("rb") as stream:
        stream.seek(offset)
        lines = [line.strip() for line in stream.read().decode(errors="replace").splitlines()]
    return next((line for line in reversed(lines) if line), "")


def train_run(run: TrainingRun, backend: dict) -> dict:
    """Bring one run to its budget (the module docstring's rules); its record (``status``:
    skipped | trained | resumed | failed)."""
    out = Path(run.train_dir)
    if run.model.is_file():
        return {"run": run.name, "status": "skipped"}
    resume = any((out / CHECKPOINT_DIR).glob("*.zip"))
    if not resume:  # a fresh clone holds only the committed records: train over them
        for name in RECORD_FILES:
            (out / name).unlink(missing_ok=True)
    arguments = ["-m", "training.train", *run.train_arguments(), *(["--resume"] * resume)]
    out.mkdir(parents=True, exist_ok=True)
    log = out / LOG_FILE
    offset = log.stat().st_size if log.exists() else 0
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    tic = time.perf_counter()
    with log.open("ab") as stream:
        stream.write(f"$ python {shlex.join(arguments)}\n".encode())
        stream.flush()
        code = subprocess.call([sys.executable, *arguments], stdout=stream,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               env=_child_environment(), preexec_fn=_die_with_parent)
    record = {"run": run.name, "stage": "train",
              "status": ("resumed" if resume else "trained") if code == 0 else "failed",
              "exit_status": code, "command": f"python {shlex.join(arguments)}",
              "backend": backend, "host": socket.gethostname(), "started_utc": started,
              "wall_s": time.perf_counter() - tic, "last_line": _last_line(log, offset)}
    write_json(out / PIPELINE_FILE, record)
    return record


def _report(record: dict) -> dict:
    wall = f" in {record['wall_s']:.0f} s" if "wall_s" in record else ""
    failed = f": {record['last_line']}" if record["status"] == "failed" else ""
    print(f"train {record['run']}: {record['status']}{wall}{failed}", flush=True)
    return record


def train_stage(runs: list[TrainingRun], jobs: int, runner, backend: dict) -> list[dict]:
    """Train every run (``jobs`` at a time locally; one Ray task each on ``runner``, a
    ``baselines.common.backend.RayRunner``, asking for its row's ``cpus``); the records in
    run order."""
    if runner is None:
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            return [_report(r) for r in pool.map(lambda run: train_run(run, backend), runs)]
    by_cpus: dict[float, list[int]] = {}
    for i, run in enumerate(runs):
        by_cpus.setdefault(run.row.cpus, []).append(i)
    records: list = [None] * len(runs)

    def consume(cpus: float) -> None:
        indices = by_cpus[cpus]
        tasks = ((runs[i], backend) for i in indices)
        for i, record in zip(indices, runner.imap(train_run, tasks, num_cpus=cpus)):
            records[i] = _report(record)

    with ThreadPoolExecutor(max_workers=len(by_cpus)) as pool:
        for future in [pool.submit(consume, cpus) for cpus in by_cpus]:
            future.result()
    return records


def _evaluate_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sc-baselines evaluate", add_help=False)
    add_evaluate_arguments(parser)
    return parser


def evaluate_run(run: TrainingRun, jobs: int, backend_name: str, address: str | None) -> str:
    """Evaluate one run's model by the module docstring's rules; its status (skipped |
    evaluated | resumed | no model | errors)."""
    model, out = run.model, Path(run.eval_dir)
    if not model.is_file():
        return "no model"
    summary, config = out / "summary.json", out / "config.json"
    built = model.stat().st_mtime
    if summary.is_file() and built <= summary.stat().st_mtime:
        return "skipped"
    resume = config.is_file() and not summary.is_file() and built <= config.stat().st_mtime
    if not resume and out.exists():
        shutil.rmtree(out)
    args = _evaluate_parser().parse_args(run.evaluate_arguments())
    args.jobs, args.backend, args.address, args.resume = jobs, backend_name, address, resume
    try:
        run_evaluate_command(args)
    except ComputationFailed as exc:
        print(f"evaluate {run.name}: {exc}", file=sys.stderr, flush=True)
        return "errors"
    return "resumed" if resume else "evaluated"


def evaluate_stage(runs: list[TrainingRun], jobs: int, backend_name: str,
                   address: str | None) -> list[str]:
    """Evaluate every run's model, one after the other (each evaluation's episodes spread
    over ``jobs`` processes or the Ray cluster); the statuses in run order."""
    statuses = []
    for run in runs:
        status = evaluate_run(run, jobs, backend_name, address)
        if status in ("skipped", "no model"):
            print(f"evaluate {run.name}: {status}", flush=True)
        statuses.append(status)
    return statuses

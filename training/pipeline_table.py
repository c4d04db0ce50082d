"""The runs table of the RL results pipeline (``results/rl/runs.yml``): read, checked, and
turned into the training and evaluation runs it lists.

The table is YAML (its header documents it): the directories (relative to the table's own
directory) and one row per env variant and kind of agent::

    reference: ../bench/20261213T015848Z   # the bench run the agents are compared with
    train_dir: train                       # <train_dir>/<slug>/<algo>-seed<S>/
    eval_dir: eval                         # <eval_dir>/<slug>/<algo>-seed<S>/
    report_dir: report
    summary: summary.json
    datasets_dir: demos                    # the demonstration datasets' root (default demos)
    datasets: []                           # the datasets to record (training.pipeline_datasets)
    seeds: [0, 1, 2]                       # default of every row
    runs:
      - slug: Slew-v0                      # the runs' directory name, unique
        env: sc_envs/Slew-v0
        variant: Slew-v0                   # env id + a label of its kwargs (default: slug)
        env_kwargs: {}                     # default {}
        reference: ../bench/20261213T015848Z   # this row's bench run (default: the table's)
        reference_run: Slew-v0             # the bench's directory of this env (default: variant)
        kind: from-scratch                 # from-scratch | bc-finetuned | residual
        base_policy: null                  # residual: the reference it corrects (--residual-on)
        dataset: null                      # bc-finetuned: the demonstrations (--pretrain-bc
                                           # <dataset> --pretrain-data-path <datasets_dir>)
        algo: ppo
        steps: 1200000
        train_flags: --eval-freq 50000 --eval-episodes 10
        eval_flags: --episodes 10 --seed 0
        cpus: 1                            # CPUs a training run uses (Ray's num_cpus; default 1:
                                           # DummyVecEnv and one torch thread)
        goal: {max_ratio: 1.6, min_success_rate: 1.0}   # optional (training.goals): judged
                                           # in summary.json, met or missed with the figure

Everything is checked before any work (``load_table``, ``UsageError`` naming the row and
key): unknown keys, a kind without its ``base_policy`` / ``dataset`` (or with the other's),
duplicated slugs, the flags themselves, parsed by ``training.train``'s and
``sc-baselines evaluate``'s own parsers (``--residual-on``, ``--pretrain-bc`` and
``--pretrain-data-path`` are the table's, not the flags'), the datasets
(``training.pipeline_datasets.check_datasets``: a bc-finetuned row's dataset must be listed,
with the row's env and env kwargs, or present in ``datasets_dir``), and each row's reference:
``<reference>/<reference_run>`` must be a directory, the same one for every row of one env
and env kwargs.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from baselines.cli.evaluate import add_evaluate_arguments
from baselines.common.errors import UsageError, one_line
from baselines.common.jsonio import dumps
from baselines.policies import resolve_env_id
from training.goals import parse_goal
from training.pipeline_datasets import (
    DemoDataset,
    check_datasets,
    check_entry,
    is_present,
    parse_datasets,
    recorded_metadata,
)

__all__ = ["KINDS", "Row", "RunsTable", "TrainingRun", "load_table", "shown_path"]

KINDS = ("from-scratch", "bc-finetuned", "residual")
_TOP_KEYS = {"reference", "train_dir", "eval_dir", "report_dir", "summary", "datasets_dir",
             "datasets", "seeds", "runs"}
_ROW_KEYS = {"slug", "env", "variant", "env_kwargs", "reference", "reference_run", "kind",
             "base_policy", "dataset", "algo", "steps", "train_flags", "eval_flags", "cpus",
             "seeds", "goal"}
_REQUIRED = ("slug", "env", "kind", "algo", "steps")


@dataclass(frozen=True)
class Row:
    """One row of the table (see the module docstring)."""

    slug: str
    env: str
    variant: str
    env_kwargs: dict
    reference: Path
    reference_run: str
    kind: str
    base_policy: str | None
    dataset: str | None
    algo: str
    steps: int
    train_flags: tuple[str, ...]
    eval_flags: tuple[str, ...]
    cpus: float
    seeds: tuple[int, ...]
    goal: dict | None = None  # training.goals: what the agent is judged against


@dataclass(frozen=True)
class TrainingRun:
    """One seed of a row: its training directory, evaluation directory and commands."""

    row: Row
    seed: int
    train_dir: Path
    eval_dir: Path
    datasets_dir: Path | None = None

    @property
    def name(self) -> str:
        return f"{self.row.slug}/{self.row.algo}-seed{self.seed}"

    @property
    def model(self) -> Path:
        return self.train_dir / "model.zip"

    def train_arguments(self, kind_flags: bool = True) -> list[str]:
        """The arguments of ``python -m training.train`` (without ``--resume``); those of
        the row's kind (``--residual-on``, ``--pretrain-bc``, ``--pretrain-data-path``) unless
        ``kind_flags`` is false."""
        row = self.row
        words = ["--env", row.env, "--algo", row.algo, "--timesteps", str(row.steps),
                 "--seed", str(self.seed), "--out", str(self.train_dir)]
        if row.env_kwargs:
            words += ["--env-kwargs", dumps(row.env_kwargs, sort_keys=True)]
        words += list(row.train_flags)
        if kind_flags and row.kind == "residual":
            words += ["--residual-on", str(row.base_policy)]
        elif kind_flags and row.kind == "bc-finetuned":
            words += ["--pretrain-bc", str(row.dataset)]
            if self.datasets_dir is not None:
                words += ["--pretrain-data-path", str(self.datasets_dir)]
        return [*words, "--no-progress"]

    def evaluate_arguments(self) -> list[str]:
        """The arguments of ``sc-baselines evaluate`` for the final model."""
        words = ["--env", self.row.env, "--policy", f"sb3:{self.model}"]
        if self.row.env_kwargs:
            words += ["--env-kwargs", dumps(self.row.env_kwargs, sort_keys=True)]
        return [*words, *self.row.eval_flags, "--out", str(self.eval_dir)]


@dataclass(frozen=True)
class RunsTable:
    """The table: its file, directories (absolute) and rows."""

    path: Path
    reference: Path
    train_dir: Path
    eval_dir: Path
    report_dir: Path
    summary: Path
    datasets_dir: Path
    rows: tuple[Row, ...] = field(default_factory=tuple)
    datasets: tuple[DemoDataset, ...] = ()

    def row_datasets(self, only: tuple[str, ...] | None = None) -> tuple[DemoDataset, ...]:
        """The listed datasets (``only``: those the rows named ``only`` train from)."""
        if only is None:
            return self.datasets
        wanted = {row.dataset for row in self.rows if row.slug in only}
        return tuple(d for d in self.datasets if d.id in wanted)

    def runs(self, only: tuple[str, ...] | None = None, absolute: bool = False
             ) -> list[TrainingRun]:
        """Every seed of every row (of the rows named ``only``), in table order; the paths
        relative to the working directory when inside it (the records stay portable) unless
        ``absolute`` (for Ray workers)."""
        place = Path if absolute else shown_path
        return [TrainingRun(row, seed,
                            place(self.train_dir / row.slug / f"{row.algo}-seed{seed}"),
                            place(self.eval_dir / row.slug / f"{row.algo}-seed{seed}"),
                            place(self.datasets_dir))
                for row in self.rows if only is None or row.slug in only
                for seed in row.seeds]


def shown_path(path: Path) -> Path:
    """``path`` relative to the working directory when inside it, else as it is."""
    try:
        return Path(path).resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return Path(path)


class _Quiet(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def _parse_quietly(parser: argparse.ArgumentParser, words: list[str]) -> argparse.Namespace:
    """``parser.parse_args(words)``, its error as a ``UsageError`` (one line, no usage)."""
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            return parser.parse_args(words)
    except SystemExit:
        lines = [line for line in stderr.getvalue().splitlines() if line.strip()]
        message = lines[-1] if lines else "invalid flags"
        raise UsageError(message.split(": error: ", 1)[-1]) from None


def _flags(value, where: str) -> tuple[str, ...]:
    if value is None:
        return ()
    if not isinstance(value, str):
        raise UsageError(f"{where}: expected a string of flags, got {value!r}")
    try:
        return tuple(shlex.split(value))
    except ValueError as exc:
        raise UsageError(f"{where}: {one_line(exc)}") from None


def _seeds(value, where: str) -> tuple[int, ...]:
    if (not isinstance(value, list) or not value or len(set(value)) != len(value)
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                       for s in value)):
        raise UsageError(f"{where}: 'seeds' must be a non-empty list of distinct integers "
                         f">= 0, got {value!r}")
    return tuple(value)


def _row(raw, index: int, default_seeds, base: Path, reference: Path) -> Row:
    where = check_entry(raw, f"runs table: row {index}", "slug", _ROW_KEYS, _REQUIRED)
    kind = raw["kind"]
    if kind not in KINDS:
        raise UsageError(f"{where}: 'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    needs = {"residual": "base_policy", "bc-finetuned": "dataset"}
    for other_kind, key in needs.items():
        if (kind == other_kind) != bool(raw.get(key)):
            raise UsageError(f"{where}: {key!r} is for kind {other_kind} (and required "
                             f"there), got kind {kind} with {key} {raw.get(key)!r}")
    steps, cpus = raw["steps"], raw.get("cpus", 1)
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise UsageError(f"{where}: 'steps' must be an integer >= 1, got {steps!r}")
    if not isinstance(cpus, (int, float)) or isinstance(cpus, bool) or cpus <= 0:
        raise UsageError(f"{where}: 'cpus' must be a number > 0, got {cpus!r}")
    if not isinstance(raw.get("env_kwargs") or {}, dict):
        raise UsageError(f"{where}: 'env_kwargs' must be a mapping")
    variant = str(raw.get("variant") or raw["slug"])
    if raw.get("reference") is not None:
        reference = (base / str(raw["reference"])).resolve()
    return Row(slug=str(raw["slug"]), env=str(raw["env"]), variant=variant,
               env_kwargs=dict(raw.get("env_kwargs") or {}), reference=reference,
               reference_run=str(raw.get("reference_run") or variant), kind=kind,
               base_policy=raw.get("base_policy"), dataset=raw.get("dataset"),
               algo=str(raw["algo"]).lower(), steps=steps,
               train_flags=_flags(raw.get("train_flags"), f"{where}: train_flags"),
               eval_flags=_flags(raw.get("eval_flags"), f"{where}: eval_flags"),
               cpus=cpus, seeds=_seeds(raw.get("seeds", default_seeds), where),
               goal=parse_goal(raw.get("goal"), where))


def _check_flags(runs: list[TrainingRun]) -> None:
    """Parse each row's commands with the parsers of the commands themselves."""
    from training.train import build_parser

    train_parser = build_parser()
    eval_parser = _Quiet(prog="sc-baselines evaluate", add_help=False)
    add_evaluate_arguments(eval_parser)
    seen = set()
    for run in runs:
        if run.row.slug in seen:
            continue
        seen.add(run.row.slug)
        where = f"runs table: row {run.row.slug}"
        try:
            args = _parse_quietly(train_parser, run.train_arguments())
        except UsageError as exc:
            raise UsageError(f"{where}: train_flags: {exc}") from None
        if args.resume or getattr(args, "overwrite", False):
            raise UsageError(f"{where}: train_flags: --resume/--overwrite are the "
                             "pipeline's to choose")
        args = _parse_quietly(train_parser, run.train_arguments(kind_flags=False))
        if (args.residual_on, args.pretrain_bc, args.pretrain_data_path) != (None,) * 3:
            raise UsageError(f"{where}: train_flags: --residual-on/--pretrain-bc/"
                             "--pretrain-data-path are the table's (kind, base_policy, "
                             "dataset, datasets_dir)")
        try:
            args = _parse_quietly(eval_parser, run.evaluate_arguments())
        except UsageError as exc:
            raise UsageError(f"{where}: eval_flags: {exc}") from None
        if args.resume or args.force or args.backend != "local" or args.jobs != 1:
            raise UsageError(f"{where}: eval_flags: --resume/--force/--backend/--jobs are "
                             "the pipeline's to choose")


def load_table(path) -> RunsTable:
    """Read and check the runs table at ``path`` (flags included).

    Raises:
        UsageError: an unreadable or malformed table (one line naming the row and key).
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise UsageError(f"--runs-table: {path}: unreadable ({one_line(exc, 200)})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("runs"), list) or not raw["runs"]:
        raise UsageError(f"--runs-table: {path}: expected a mapping with a non-empty 'runs' "
                         "list")
    unknown = sorted(set(raw) - _TOP_KEYS)
    if unknown:
        raise UsageError(f"runs table: unknown keys {unknown}; allowed: {sorted(_TOP_KEYS)}")
    base = path.resolve().parent
    dirs = {key: (base / str(raw.get(key, default))).resolve() for key, default in (
        ("reference", ""), ("train_dir", "train"), ("eval_dir", "eval"),
        ("report_dir", "report"), ("summary", "summary.json"), ("datasets_dir", "demos"))}
    if "reference" not in raw:
        raise UsageError("runs table: missing 'reference' (the bench run to compare with)")
    rows = tuple(_row(r, i, raw.get("seeds", [0]), base, dirs["reference"])
                 for i, r in enumerate(raw["runs"]))
    slugs = [r.slug for r in rows]
    twice = sorted({s for s in slugs if slugs.count(s) > 1})
    if twice:
        raise UsageError(f"runs table: slugs used twice: {twice}")
    table = RunsTable(path=path, rows=rows, datasets=parse_datasets(raw.get("datasets")),
                      **{k: Path(v) for k, v in dirs.items()})
    _check_flags(table.runs())
    _check_references(rows)
    _check_row_datasets(table)
    return table


def _check_references(rows: tuple[Row, ...]) -> None:
    """Each row's ``<reference>/<reference_run>`` is a directory, the same one for every row
    of one env and env kwargs (the report has one table per env and kwargs)."""
    of_task: dict[tuple[str, str], Path] = {}
    for row in rows:
        where = shown_path(row.reference / row.reference_run)
        if not (row.reference / row.reference_run).is_dir():
            raise UsageError(f"runs table: row {row.slug}: reference run {where} is not a "
                             "directory (reference / reference_run: the bench run's directory "
                             "of this env)")
        try:
            task = (resolve_env_id(row.env), dumps(row.env_kwargs, sort_keys=True))
        except UsageError as exc:
            raise UsageError(f"runs table: row {row.slug}: {exc}") from None
        first = of_task.setdefault(task, row.reference / row.reference_run)
        if first != row.reference / row.reference_run:
            raise UsageError(f"runs table: row {row.slug}: {row.env} with env kwargs "
                             f"{task[1]} is compared with {shown_path(first)} in another row, "
                             f"not {where} (one reference run per env and env kwargs)")


def _check_row_datasets(table: RunsTable) -> None:
    """A bc-finetuned row's dataset is listed or present, recorded on the row's env with
    its env kwargs; then every listed dataset (``check_datasets``)."""
    listed = {d.id: d for d in table.datasets}
    for row in table.rows:
        if row.kind != "bc-finetuned":
            continue
        where = f"runs table: row {row.slug}: dataset {row.dataset}"
        if row.dataset in listed:
            dataset = listed[row.dataset]
            recorded = (resolve_env_id(dataset.env), dataset.env_kwargs)
        elif is_present(table.datasets_dir, row.dataset):
            meta = recorded_metadata(table.datasets_dir, row.dataset) or {}
            recorded = (meta.get("env"), meta.get("env_kwargs") or {})
        else:
            raise UsageError(f"{where} is neither in the table's datasets nor in "
                             f"{shown_path(table.datasets_dir)}")
        if recorded != (resolve_env_id(row.env), row.env_kwargs):
            raise UsageError(f"{where} is of {recorded[0]} with env kwargs {recorded[1]}, the "
                             f"row trains on {row.env} with {row.env_kwargs}")
    check_datasets(table.datasets, shown_path(table.datasets_dir))

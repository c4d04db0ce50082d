"""The files ``training.tune`` writes in ``--out`` (all atomically, JSON strict):

- ``search.json``: the search's settings, search algorithm, scheduler, metric, backend,
  seeds, versions, one record per (re)start, the trials' rows and the best trial; written
  when the search starts, after every finished trial and at the end (``status``
  ``running``, then ``done`` or ``failed``).
- ``trials.csv`` and ``trials.md``: one row per trial (id, status, stopped early or not,
  steps done, evaluations, final and best mean eval return, wall time, sampled values).
- ``best.yml``: the best trial's entry in the ``training/hyperparams/<algo>.yml`` layout,
  keyed by the env id: ``python -m training.train --env ID --algo ALGO --hyperparams
  best.yml`` trains it (``n_timesteps`` is the searched budget).

The best trial is the one with the highest final ``eval_return`` among the trials that
trained to the budget (ASHA stops the others on a lower rung, where their value is not
comparable); if none did, among all trials with an evaluation.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any

import yaml

from baselines.common.jsonio import atomic_write, dumps, loads, write_json
from training.tune_space import entry_from_params

__all__ = ["BEST_NAME", "CSV_NAME", "MD_NAME", "SEARCH_NAME", "best_row", "read_search",
           "write_best", "write_search", "write_tables"]

SEARCH_NAME = "search.json"
CSV_NAME = "trials.csv"
MD_NAME = "trials.md"
BEST_NAME = "best.yml"
_COLUMNS = ("trial_id", "status", "stopped_early", "timesteps", "evaluations",
            "final_eval_return", "best_eval_return", "wall_s", "params")


def read_search(out: Path) -> dict[str, Any] | None:
    """The ``search.json`` in ``out``, or None if there is none; ``ValueError`` if it is
    unreadable or not a search record."""
    path = out / SEARCH_NAME
    if not path.is_file():
        return None
    record = loads(path.read_text(encoding="utf-8"))
    if not isinstance(record, dict) or "settings" not in record:
        raise ValueError(f"{path} is not a search record of training.tune")
    return record


def write_search(out: Path, record: dict[str, Any]) -> None:
    write_json(out / SEARCH_NAME, record)


def best_row(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The best row (see the module docstring), or None if no trial was evaluated."""
    evaluated = [row for row in rows if row["final_eval_return"] is not None]
    finished = [row for row in evaluated if row["status"] == "done"]
    pool = finished or evaluated
    return max(pool, key=lambda row: row["final_eval_return"]) if pool else None


def _number(value: Any, digits: int = 5) -> str:
    return "" if value is None else f"{value:.{digits}g}"


def write_tables(out: Path, rows: list[dict[str, Any]], title: str) -> None:
    """``trials.csv`` (params as a JSON object) and ``trials.md``."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for row in rows:
        writer.writerow([dumps(row[c], sort_keys=True) if c == "params" else
                         ("" if row[c] is None else row[c]) for c in _COLUMNS])
    atomic_write(out / CSV_NAME, buffer.getvalue())
    best = best_row(rows)
    lines = [f"# {title}", "",
             "| trial | status | stopped early | steps | evals | final eval return | "
             "best eval return | wall [s] | sampled values |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        mark = " (best)" if best is not None and row["trial_id"] == best["trial_id"] else ""
        params = "; ".join(f"{k}={_number(v, 4) if isinstance(v, float) else v}"
                           for k, v in sorted(row["params"].items()))
        lines.append(f"| `{row['trial_id']}`{mark} | {row['status']} | "
                     f"{'yes' if row['stopped_early'] else 'no'} | {row['timesteps'] or ''} | "
                     f"{row['evaluations'] or ''} | {_number(row['final_eval_return'])} | "
                     f"{_number(row['best_eval_return'])} | {_number(row['wall_s'], 4)} | "
                     f"{params} |")
    atomic_write(out / MD_NAME, "\n".join(lines) + "\n")


def write_best(out: Path, settings: dict[str, Any], base_entry: dict[str, Any],
               row: dict[str, Any]) -> dict[str, Any]:
    """Write ``best.yml`` for ``row`` and return its entry."""
    entry = entry_from_params(settings["algo"], row["params"], base_entry,
                              settings["timesteps"])
    where = os.path.relpath(out / BEST_NAME)
    where = where if not where.startswith("..") else str((out / BEST_NAME).resolve())
    header = (f"# Best of {settings['trials']} trials of python -m training.tune on "
              f"{settings['env']} ({settings['algo']}, {settings['timesteps']} steps each,\n"
              f"# seed {settings['seed']}): trial {row['trial_id']}, final mean eval return "
              f"{row['final_eval_return']:.6g}. Train it with\n"
              f"#   python -m training.train --env {settings['env']} --algo "
              f"{settings['algo']} --hyperparams {where} --out DIR\n")
    atomic_write(out / BEST_NAME, header + yaml.safe_dump({settings["env"]: entry},
                                                          sort_keys=False))
    return entry

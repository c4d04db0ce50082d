"""What ``baselines.evaluation.evaluate`` records: episode rows from env infos, their CSV text
(written and read back) and the summary. The provenance of a run (package versions, git
revision) is ``baselines.common.provenance``.

The summary (``summarize``) holds mean, std (ddof=1; 0 for one episode), min, max and count
of every numeric column over the episodes with finite values, the success rate, the number
of errored episodes, and the planning record of a planning policy: ``n_failed_plans``
(episodes whose plan failed, so that the policy flew its fallback; see
``baselines.policies.planning_failure``), ``failed_plan_statuses`` (their statuses, counted)
and ``planning_statuses`` (every episode's, counted); for a residual agent
(``baselines.policies.residual``: rows with ``residual_on``), ``residual``
(``{"base_policy", "scale"}``: the reference it re-applied). ``status`` and ``message`` say
in one word and one line whether the evaluation went through: "ok", "failed_plans" or
"errors".

The journal (``EpisodeJournal``, ``read_journal``): while an evaluation runs, each episode's
row (and the first episode's trajectory) is appended to ``.episodes.jsonl`` in its directory
as one JSON line, in episode order, flushed and fsync'd, so ``sc-baselines evaluate --resume``
continues a killed evaluation from the episodes already done. A non-finite float is written
as ``{"float": "nan" | "inf" | "-inf"}`` (the line stays strict JSON) and read back as the
float; a last line cut short by the kill is dropped. The journal is removed once
``summary.json`` is written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from baselines.common.errors import UsageError, one_line
from baselines.common.jsonio import json_safe, loads, python_number

__all__ = ["FIXED_COLUMNS", "JOURNAL_FILE", "RESUME_KEYS", "TIMING_COLUMNS", "EpisodeJournal",
           "csv_text", "flatten_info", "merge_agent_infos", "read_journal", "read_rows",
           "resume_state", "scalar", "subsample", "summarize", "to_float"]

FIXED_COLUMNS = ("env", "policy", "seed", "return", "length", "success", "termination",
                 "error", "policy_reset_s", "policy_predict_s_per_step",
                 "policy_compute_s_per_step", "episode_wall_s")
#: Columns that measure wall time (they differ between runs; everything else must not).
TIMING_COLUMNS = ("policy_reset_s", "policy_predict_s_per_step", "policy_compute_s_per_step",
                  "episode_wall_s", "planning_s")
TRAJECTORY_MAX_ROWS = 2000
SKIP = object()
#: The episodes done so far of a running evaluation (hidden: not one of its result files).
JOURNAL_FILE = ".episodes.jsonl"
#: The ``config.json`` entries a resumed evaluation must share with the one on disk.
RESUME_KEYS = ("env", "policy", "episodes", "seed", "env_kwargs", "policy_kwargs")


def scalar(value: Any):
    """A CSV-able Python scalar for ``value`` (size-1 arrays unwrapped), else ``SKIP``."""
    number = python_number(value)
    if number is not None:
        return number
    if isinstance(value, str) or value is None:
        return value
    if isinstance(value, np.ndarray) and value.size == 1:
        return scalar(value.reshape(()).item())
    return SKIP


def flatten_info(info: dict, prefix: str = "") -> dict:
    """Scalar entries of an info dict; nested dicts flattened with "."; arrays dropped."""
    out = {}
    for key, value in info.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_info(value, f"{name}."))
            continue
        value = scalar(value)
        if value is not SKIP:
            out[name] = value
    return out


def merge_agent_infos(infos: dict) -> dict:
    """One info of a multi-agent step: a value shared by every agent as is, one that differs
    as its mean (``key``) and maximum (``key_max``), a numeric array entry as its largest
    magnitude (``key_absmax``); success requires every agent's ``is_success``."""
    flats = [flatten_info(i) for i in infos.values()]
    merged: dict = {}
    for key in sorted(set().union(*flats)) if flats else ():
        values = [f[key] for f in flats if key in f]
        if all(v == values[0] for v in values):
            merged[key] = values[0]
        elif all(isinstance(v, (int, float)) for v in values):
            merged[key] = float(np.mean(values))
            merged[f"{key}_max"] = float(np.max(values))
    arrays: dict = {}
    for info in infos.values():
        for key, value in info.items():
            if isinstance(value, np.ndarray) and value.size > 1 and value.dtype.kind in "fi":
                arrays.setdefault(key, []).append(np.abs(value).max())
    for key, peaks in arrays.items():
        merged[f"{key}_absmax"] = float(max(peaks))
    merged["is_success"] = all(bool(i.get("is_success", False)) for i in infos.values())
    return merged


def csv_text(rows: list[dict], leading: tuple[str, ...] = FIXED_COLUMNS) -> str:
    """CSV of ``rows``: the ``leading`` columns, then every other key in first-seen order."""
    columns = list(leading)
    for row in rows:
        columns += [k for k in row if k not in columns]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k, "")) for k in columns})
    return buffer.getvalue()


def read_rows(path: Path) -> list[dict]:
    """The rows of a CSV file written by ``csv_text`` (text cells); [] if it cannot be read."""
    try:
        with path.open(newline="") as stream:
            return list(csv.DictReader(stream))
    except OSError:
        return []


def to_float(text) -> float:
    """A CSV cell as float: "True"/"False" as 1/0, empty or non-numeric as NaN."""
    if text in ("True", "False"):
        return float(text == "True")
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def subsample(rows: list[dict]) -> list[dict]:
    """At most ~``TRAJECTORY_MAX_ROWS`` of ``rows``: every k-th, and the last."""
    stride = max(1, math.ceil(len(rows) / TRAJECTORY_MAX_ROWS))
    picked = rows[::stride]
    if rows and picked[-1] is not rows[-1]:
        picked.append(rows[-1])
    return picked


def _planning_record(rows: list[dict]) -> dict:
    planned = [r for r in rows if "planning_status" in r]
    failed = [r for r in planned if r.get("plan_failed")]
    return {"n_failed_plans": len(failed),
            "failed_plan_statuses": dict(Counter(str(r.get("planning_status") or "unfinished")
                                                 for r in failed)),
            "planning_statuses": dict(Counter(str(r.get("planning_status") or "")
                                              for r in planned))}


def _status(rows: list[dict], planning: dict) -> tuple[str, str]:
    """("errors" | "failed_plans" | "ok", one line naming the counts and the first case)."""
    parts = []
    errored = [r for r in rows if r["termination"] == "error"]
    if errored:
        parts.append(f"{len(errored)} of {len(rows)} episodes errored (first: seed "
                     f"{errored[0]['seed']}: {errored[0]['error']})")
    if planning["n_failed_plans"]:
        first = next(r for r in rows if r.get("plan_failed"))
        statuses = ", ".join(f"{s}: {n}" for s, n in planning["failed_plan_statuses"].items())
        parts.append(f"{planning['n_failed_plans']} of {len(rows)} plans failed ({statuses}; "
                     f"first: seed {first['seed']}: {first.get('planning_message', '')})")
    if not parts:
        return "ok", f"{len(rows)} episodes ran"
    return ("errors" if errored else "failed_plans"), one_line("; ".join(parts))


def summarize(rows: list[dict]) -> dict:
    """Statistics of every numeric column (bools count as 0/1) over finite values, with the
    error and planning counts and the status (see the module docstring)."""
    metrics = {}
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    for column in columns:
        values = [row[column] for row in rows if column in row]
        if not values or not all(isinstance(v, (int, float, bool)) for v in values):
            continue
        arr = np.array([float(v) for v in values])
        arr = arr[np.isfinite(arr)]
        if column == "seed" or arr.size == 0:
            continue
        metrics[column] = {"mean": float(arr.mean()),
                           "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0,
                           "min": float(arr.min()), "max": float(arr.max()),
                           "count": int(arr.size)}
    n = len(rows)
    planning = _planning_record(rows)
    status, message = _status(rows, planning)
    residual = next(({"base_policy": r["residual_on"], "scale": r.get("residual_scale")}
                     for r in rows if r.get("residual_on")), None)
    return {"episodes": n,
            "success_rate": float(np.mean([bool(r["success"]) for r in rows])) if n else 0.0,
            "n_errors": sum(r["termination"] == "error" for r in rows), **planning,
            **({"residual": residual} if residual else {}),
            "status": status, "message": message, "metrics": metrics}


# ----------------------------------------------------------------------------- journal
def _encode(row: dict) -> dict:
    return {k: {"float": repr(v)} if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in row.items()}


def _decode(row: dict) -> dict:
    return {k: float(v["float"]) if isinstance(v, dict) else v for k, v in row.items()}


def read_journal(path: Path) -> tuple[list[tuple[dict, list | None]], int]:
    """The episodes of a journal as (row, trajectory or None), in episode order, and the byte
    length of the lines holding them (a torn or out-of-order tail is not counted); ([], 0)
    for no journal."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return [], 0
    episodes: list = []
    size = 0
    for line in raw.splitlines(keepends=True):
        if not line.endswith(b"\n"):
            break
        try:
            record = loads(line.decode("utf-8"))
        except ValueError:
            break
        if not isinstance(record, dict) or record.get("index") != len(episodes):
            break
        trajectory = record.get("trajectory")
        episodes.append((_decode(record["row"]),
                         None if trajectory is None else [_decode(r) for r in trajectory]))
        size += len(line)
    return episodes, size


class EpisodeJournal:
    """Appends episodes to a journal, each line flushed and fsync'd before the next episode
    is taken; ``keep`` bytes of an existing journal are kept (the valid prefix
    ``read_journal`` measured), the rest cut off."""

    def __init__(self, path: Path, keep: int = 0) -> None:
        self.path = path
        self._handle = open(path, "ab")
        self._handle.truncate(keep)

    def append(self, index: int, row: dict, trajectory: list | None) -> None:
        """Write episode ``index`` durably."""
        record = {"index": index, "row": _encode(row),
                  "trajectory": None if trajectory is None else [_encode(r) for r in trajectory]}
        self._handle.write((json.dumps(record, allow_nan=False) + "\n").encode("utf-8"))
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def close(self) -> None:
        """Close the file (it stays on disk)."""
        self._handle.close()


def resume_state(out_dir: Path, wanted: dict) -> tuple[dict | None, list, int]:
    """(the ``config.json`` on disk or None, the journalled episodes, the journal's valid
    bytes) of the evaluation to resume in ``out_dir``.

    Raises:
        UsageError: an unreadable ``config.json``, or one with other settings (one line).
    """
    try:
        on_disk = loads((out_dir / "config.json").read_text())
    except FileNotFoundError:
        return None, [], 0
    except (OSError, ValueError) as exc:
        raise UsageError(f"--resume: {str(out_dir / 'config.json')!r} cannot be read "
                         f"({one_line(exc)}); pass --force to start over") from None
    if not isinstance(on_disk, dict):
        raise UsageError(f"--resume: {str(out_dir / 'config.json')!r} is not an evaluation's "
                         "config; pass --force to start over")
    wanted = json_safe(wanted)
    for key in (*RESUME_KEYS, *(k for k in wanted if k not in RESUME_KEYS)):
        if on_disk.get(key) != wanted[key]:
            raise UsageError(f"--resume: {str(out_dir)!r} holds an evaluation with {key} "
                             f"{on_disk.get(key)!r}, not {wanted[key]!r}; pass --force to "
                             "replace it")
    episodes, size = read_journal(out_dir / JOURNAL_FILE)
    return on_disk, episodes[:wanted["episodes"]], size

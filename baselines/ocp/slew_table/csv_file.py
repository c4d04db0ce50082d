"""The slew table's CSV file: its columns, one line per row, reading it back, resuming it,
and the sidecar JSON that says how and where it was made (thesis Sec. 3.2).

The CSV is streamed, not written atomically: each row is appended and fsync'ed, and a partial
last line left by a kill is dropped on resume. The sidecar ``<name>.json`` beside the CSV is
written atomically (``baselines.common.jsonio``) at the start of every run, a resumed run
appending its own entry to ``runs``.
"""

from __future__ import annotations

import csv
import io
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from baselines.common.jsonio import loads, write_json
from baselines.common.provenance import git_revision, versions
from baselines.ocp.slew_table.grid import SlewInstance

__all__ = ["COLUMNS", "format_line", "open_for_run", "read_slew_csv", "sidecar_path",
           "write_sidecar"]

COLUMNS = (
    "instance_id", "axis_x", "axis_y", "axis_z", "angle_deg", "final_time_s", "energy_J",
    "converged", "status", "iterations", "solve_time_s",
)

# Tolerance when checking that a resumed file was written for the same grid.
_GRID_MATCH_ATOL = 1e-9


def format_line(row: Mapping) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow([row[c] for c in COLUMNS])
    return buffer.getvalue()


def _parse_row(record: Mapping[str, str]) -> dict:
    row = {c: float(record[c]) for c in
           ("axis_x", "axis_y", "axis_z", "angle_deg", "final_time_s", "energy_J",
            "solve_time_s")}
    row["instance_id"] = record["instance_id"]
    row["converged"] = record["converged"].strip().lower() in ("true", "1")
    row["status"] = record["status"]
    row["iterations"] = int(record["iterations"])
    return row


def _complete_text(path: Path) -> tuple[str, int]:
    """File text up to its last newline (a killed writer may leave a partial last line)."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    return data[:end].decode("utf-8"), end


def _parse_csv_text(text: str, path: Path) -> list[dict]:
    lines = text.splitlines()
    if not lines:
        return []
    header = next(csv.reader([lines[0]]))
    if tuple(header) != COLUMNS:
        raise ValueError(f"{path}: unexpected CSV header {header}; expected {list(COLUMNS)}")
    rows = []
    for number, record in enumerate(csv.DictReader(lines), start=2):
        if None in record or None in record.values():
            raise ValueError(f"{path}: line {number} has the wrong number of fields")
        try:
            rows.append(_parse_row(record))
        except ValueError as exc:
            raise ValueError(f"{path}: line {number} is malformed ({exc})") from None
    return rows


def read_slew_csv(path) -> list[dict]:
    """Read a slew table CSV into typed rows (floats, bool ``converged``, int ``iterations``).

    A partial last line (no trailing newline, as left by a killed run) is ignored; the file
    is not modified.
    """
    path = Path(path)
    return _parse_csv_text(_complete_text(path)[0], path)


def _check_resumed_rows(rows: list[dict], instances: Sequence[SlewInstance], path: Path):
    by_id = {inst.instance_id: inst for inst in instances}
    for row in rows:
        inst = by_id.get(row["instance_id"])
        recorded = (row["axis_x"], row["axis_y"], row["axis_z"], row["angle_deg"])
        if inst is None or not np.allclose(recorded, (*inst.axis, inst.angle_deg),
                                           rtol=0.0, atol=_GRID_MATCH_ATOL):
            raise ValueError(
                f"{path} holds instance {row['instance_id']!r} that is not in the requested "
                f"grid; it was written with other --axes/--angles (use another --out)"
            )


def open_for_run(path: Path, instances, *, resume: bool, force: bool):
    """Open the CSV for appending; return (file, ids already done)."""
    if path.is_dir():
        raise ValueError(f"output path {path} is a directory")
    exists_non_empty = path.exists() and path.stat().st_size > 0
    if exists_non_empty and not resume and not force:
        raise ValueError(f"{path} already exists; pass --resume to continue it or --force to "
                         f"overwrite it")
    done_ids: set[str] = set()
    if resume and exists_non_empty:
        text, end = _complete_text(path)
        rows = _parse_csv_text(text, path)
        _check_resumed_rows(rows, instances, path)
        done_ids = {row["instance_id"] for row in rows}
        with path.open("r+b") as handle:  # drop the partial line a kill may have left
            handle.truncate(end)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = path.open("a" if resume else "w", newline="", encoding="utf-8")
    if handle.tell() == 0:
        handle.write(format_line(dict(zip(COLUMNS, COLUMNS))))
        handle.flush()
        os.fsync(handle.fileno())
    return handle, done_ids


def sidecar_path(out_csv) -> Path:
    """The sidecar JSON of a slew table CSV: ``<out>.json`` beside it."""
    out_csv = Path(out_csv)
    return out_csv.with_name(out_csv.name + ".json")


def write_sidecar(out_csv, *, n_instances: int, nodes: int, backend: dict,
                  resume: bool) -> Path:
    """Record this run in the sidecar: the columns, the instance count, K, and per run the
    backend (``baselines.common.backend``: name, address, nodes, cpus), package versions,
    git revision and start time. A resumed run appends to the runs of a readable sidecar;
    any other run starts a new one."""
    path = sidecar_path(out_csv)
    runs: list = []
    if resume and path.is_file():
        try:
            runs = list(loads(path.read_text(encoding="utf-8")).get("runs", []))
        except (ValueError, AttributeError, TypeError):
            runs = []  # an unreadable sidecar is replaced; the CSV is the record of rows
    runs.append({"backend": backend, "resumed": bool(resume), "versions": versions(),
                 "git_revision": git_revision(),
                 "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    return write_json(path, {"command": "slew-table", "csv": Path(out_csv).name,
                             "columns": list(COLUMNS), "n_instances": int(n_instances),
                             "nodes": int(nodes), "backend": backend, "runs": runs})

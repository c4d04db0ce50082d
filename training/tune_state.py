"""A copy of Ray Tune's experiment state that survives a killed driver.

Ray Tune writes its experiment state (``experiment_state-<t>.json``, the search generator's
``search_gen_state-<t>.json`` and the searcher's ``searcher-state-<t>.pkl``, ``tuner.pkl``)
atomically in a staging directory, then copies it into the experiment directory
(``<out>/ray``) file by file. A driver killed during that copy leaves a truncated file, and
``Tuner.restore`` of a state it cannot read logs an error and starts a new search with the
same name, the finished trials forgotten. So the search keeps its own copy:
``snapshot_state`` (called by the driver after every reported result) copies the state to
``<out>/ray_state_copy`` when every file reads back and the generator's trial count equals
the number of trials in the experiment state (the files are of one save); before a restore,
``repair_state`` puts the copy back if the state in the experiment directory does not read.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

from baselines.common.errors import UsageError
from baselines.common.jsonio import atomic_write, loads, write_json

__all__ = ["COPY_DIR", "repair_state", "snapshot_state", "state_files"]

#: Beside the experiment directory, under ``--out``.
COPY_DIR = "ray_state_copy"
_MANIFEST = "manifest.json"
_PATTERNS = ("experiment_state-*.json", "search_gen_state-*.json", "searcher-state-*.pkl",
             "tuner.pkl")


def state_files(experiment: Path) -> list[Path] | None:
    """The newest file of each kind of the state, or None if one is missing."""
    files = []
    for pattern in _PATTERNS:
        found = sorted(experiment.glob(pattern))
        if not found:
            return None
        files.append(found[-1])
    return files


def _consistent(files: list[Path]) -> bool:
    """Every file reads back, and the generator has made as many trials as the experiment
    state lists."""
    try:
        experiment = json.loads(files[0].read_text(encoding="utf-8"))  # Ray's JSON: -Infinity
        generator = pickle.loads(files[1].read_bytes())
        for path in files[2:]:
            pickle.loads(path.read_bytes())
        return int(generator["counter"]) == len(experiment["trial_data"])
    except Exception:  # any unreadable or unexpected content: not a usable state
        return False


def snapshot_state(experiment: Path) -> bool:
    """Copy the state of ``experiment`` beside it if it is consistent; returns whether it
    was copied."""
    files = state_files(experiment)
    if files is None or not _consistent(files):
        return False
    contents = [path.read_bytes() for path in files]
    if [path.read_bytes() for path in files] != contents:  # rewritten meanwhile
        return False
    copy = experiment.parent / COPY_DIR
    copy.mkdir(exist_ok=True)
    for path, data in zip(files, contents):
        atomic_write(copy / path.name, data)
    write_json(copy / _MANIFEST, {"files": [path.name for path in files]})
    return True


def repair_state(experiment: Path) -> bool:
    """Before a restore: if the state in ``experiment`` does not read back, put the copy
    back (returns True); ``UsageError`` if there is no usable copy either."""
    files = state_files(experiment)
    if files is not None and _consistent(files):
        return False
    copy = experiment.parent / COPY_DIR
    try:
        names = loads((copy / _MANIFEST).read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        names = None
    if names is None or not _consistent([copy / name for name in names]):
        raise UsageError(f"--resume: Ray Tune's experiment state in {experiment} cannot be "
                         f"read and there is no usable copy in {copy}")
    for name in names:
        atomic_write(experiment / name, (copy / name).read_bytes())
    print(f"the experiment state in {experiment} was damaged (the driver was killed while "
          f"Ray Tune wrote it); restored the copy in {copy}", flush=True)
    return True

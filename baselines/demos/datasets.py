"""Where the demonstration datasets live, what their ids may be, and how to read one back.

The datasets are Minari datasets (the Farama format for offline RL; ``minari`` comes with the
``offline`` extra, Python >= 3.11). Minari keeps them under one root directory, read from the
environment variable ``MINARI_DATASETS_PATH`` at every call (default ``~/.minari/datasets``),
a dataset ``namespace/name-vN`` in ``<root>/namespace/name-vN/data/`` (``main_data.hdf5`` and
``metadata.json``). ``--data-path DIR`` of ``sc-baselines demos`` and the ``data_path``
argument here name another root: Minari's own functions are then called with
``MINARI_DATASETS_PATH`` set to it for the duration of the call (``minari_root``), since
they take no root argument.

A dataset id follows Minari's rule (``minari.dataset.minari_dataset.parse_dataset_id``): an
optional namespace, a name and a version, ``namespace/name-vN``, e.g.
``sc_envs/slew-eigenaxis-pd-v0``.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from baselines.common.errors import UsageError, one_line

__all__ = ["DATASETS_ENV", "EXAMPLE_ID", "check_dataset_id", "dataset_dir", "datasets_root",
           "load_demonstrations", "minari_root", "require_minari"]

#: The environment variable Minari reads its datasets root from.
DATASETS_ENV = "MINARI_DATASETS_PATH"
EXAMPLE_ID = "sc_envs/slew-eigenaxis-pd-v0"


def require_minari():
    """The ``minari`` module; ``UsageError`` (one line, how to install it) if it is missing."""
    try:
        import minari
    except ImportError:
        raise UsageError("demonstration datasets need minari: pip install 'sc-envs[offline]' "
                         "(Python >= 3.11)") from None
    return minari


def datasets_root(data_path: str | os.PathLike | None = None) -> Path:
    """The datasets root: ``data_path``, else ``$MINARI_DATASETS_PATH``, else
    ``~/.minari/datasets`` (Minari's default), made absolute: Minari joins a relative root
    to paths it has already rooted (``DIR/.../DIR/...``), so it is given an absolute one."""
    if data_path is not None:
        return Path(data_path).expanduser().absolute()
    env = os.environ.get(DATASETS_ENV)
    root = Path(env).expanduser() if env else Path.home() / ".minari" / "datasets"
    return root.absolute()


@contextlib.contextmanager
def minari_root(root: str | os.PathLike) -> Iterator[Path]:
    """``MINARI_DATASETS_PATH`` set to ``root`` while the block runs (then restored), so
    that Minari's functions read and write there."""
    saved = os.environ.get(DATASETS_ENV)
    os.environ[DATASETS_ENV] = str(root)
    try:
        yield Path(root)
    finally:
        if saved is None:
            os.environ.pop(DATASETS_ENV, None)
        else:
            os.environ[DATASETS_ENV] = saved


def check_dataset_id(dataset_id: Any, flag: str = "--out") -> tuple[str | None, str, int]:
    """(namespace or None, name, version) of a Minari dataset id.

    Raises:
        UsageError: not of the form ``namespace/name-vN`` (the namespace optional), one line.
    """
    require_minari()
    from minari.dataset.minari_dataset import parse_dataset_id

    message = (f"{flag}: {dataset_id!r} is not a Minari dataset id: expected "
               f"[NAMESPACE/]NAME-vN, e.g. {EXAMPLE_ID}")
    if not isinstance(dataset_id, str):
        raise UsageError(message)
    try:
        namespace, name, version = parse_dataset_id(dataset_id)
    except (ValueError, TypeError):  # TypeError: no version (int(None))
        raise UsageError(message) from None
    parts = [*(namespace or "").split("/"), name]
    if any(part.startswith(".") for part in parts if part):
        raise UsageError(message)
    return namespace, name, version


def dataset_dir(dataset_id: str, data_path: str | os.PathLike | None = None) -> Path:
    """The directory of ``dataset_id`` under the datasets root (it may not exist)."""
    return datasets_root(data_path) / dataset_id


def load_demonstrations(dataset_id: str, data_path: str | os.PathLike | None = None):
    """The ``minari.MinariDataset`` ``dataset_id`` under the datasets root (never downloaded).

    Raises:
        UsageError: minari missing, a malformed id, or no such dataset under the root; one
            line naming the root.
    """
    minari = require_minari()
    check_dataset_id(dataset_id, "dataset")
    root = datasets_root(data_path)
    if not (root / dataset_id / "data").is_dir():
        raise UsageError(f"no dataset {dataset_id!r} under {str(root)!r} (record one with "
                         f"sc-baselines demos --out {dataset_id})")
    with minari_root(root):
        try:
            return minari.load_dataset(dataset_id)
        except (ValueError, OSError, KeyError) as exc:
            raise UsageError(f"dataset {dataset_id!r} under {str(root)!r} does not load: "
                             f"{one_line(exc)}") from None

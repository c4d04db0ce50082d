"""Strict JSON and atomic files: nothing half-written, no NaN or Infinity tokens.

``json_safe`` maps every non-finite float (Python or numpy) to ``None`` and numpy scalars and
arrays to Python numbers and lists, recursively, so ``dumps`` (``allow_nan=False``) never
writes a token that strict JSON parsers reject; ``loads`` refuses those tokens on reading.
``atomic_write`` writes through a temporary file in the target's directory and renames it
over the target (``os.replace`` is atomic on POSIX), so a reader sees the old file or the
new one, never a partial one.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "atomic_write", "dumps", "finite_or_none", "json_safe", "loads",
           "python_number", "write_json"]


def finite_or_none(value: Any) -> float | None:
    """``float(value)`` if finite, else None (JSON has no NaN or Infinity)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def python_number(value: Any) -> bool | int | float | None:
    """A Python or numpy bool, integer or float as the Python one (NaN kept); None for
    anything else."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return None


def json_safe(obj: Any) -> Any:
    """A copy of ``obj`` that strict JSON can hold: non-finite floats become None, numpy
    scalars and arrays Python numbers and lists, tuples lists, paths strings."""
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [json_safe(v) for v in obj.tolist()]
    number = python_number(obj)
    if number is not None:
        return finite_or_none(number) if isinstance(number, float) else number
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """``json.dumps`` of ``json_safe(obj)`` with ``allow_nan=False``."""
    return json.dumps(json_safe(obj), allow_nan=False, **kwargs)


def _reject_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def loads(text: str) -> Any:
    """``json.loads`` of strict JSON: a NaN, Infinity or -Infinity token is a ``ValueError``
    ("NaN is not a JSON number"), as is invalid JSON (``json.JSONDecodeError``)."""
    return json.loads(text, parse_constant=_reject_constant)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    On an exception the temporary file is removed and ``path`` is left as it was. The file
    gets mode 0644 (``mkstemp`` creates 0600). ``suffix`` keeps an extension that a writer
    insists on (``np.savez`` appends ``.npz``, matplotlib picks the format from it).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix or ".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write(path: str | os.PathLike, data: str | bytes, *, fsync: bool = True) -> Path:
    """Write text or bytes to ``path`` atomically (and durably with ``fsync``)."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(raw)
            if fsync:
                handle.flush()
                os.fsync(handle.fileno())
    return Path(path)


def write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2) -> Path:
    """Write ``obj`` as strict JSON (see ``dumps``) to ``path`` atomically, newline-ended."""
    return atomic_write(path, dumps(obj, indent=indent) + "\n")

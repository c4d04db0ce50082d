"""Checks made before any work starts: output paths and memory estimates.

A command that would write into a path it cannot use, or allocate more memory than the
machine has, must say so at once (a ``UsageError``, exit 2), not after minutes of solving.
"""

from __future__ import annotations

import os
from pathlib import Path

from baselines.common.errors import UsageError

__all__ = ["available_memory_bytes", "check_memory", "check_output_dir", "check_output_file"]


def _first_existing_parent(path: Path) -> Path:
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    return parent


def check_output_file(path: str | os.PathLike, flag: str) -> Path:
    """``path`` can be written as a file: not a directory, its nearest existing ancestor a
    writable directory (not a file). Returns it as a ``Path``; raises ``UsageError``."""
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{flag}: {str(path)!r} is a directory, expected a file path")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"{flag}: {str(path)!r} is not writable")
    parent = _first_existing_parent(path)
    if not parent.is_dir():
        raise UsageError(f"{flag}: {str(path)!r} lies under {str(parent)!r}, which is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{flag}: cannot create {str(path)!r}: {str(parent)!r} is not "
                         "writable")
    return path


def check_output_dir(path: str | os.PathLike, flag: str) -> Path:
    """``path`` can be used as an output directory: an existing writable directory, or
    creatable under a writable directory. Returns it as a ``Path``; raises ``UsageError``."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{flag}: {str(path)!r} is a file, expected a directory")
    target = path if path.exists() else _first_existing_parent(path)
    if not target.is_dir():
        raise UsageError(f"{flag}: {str(path)!r} lies under {str(target)!r}, which is a file")
    if not os.access(target, os.W_OK | os.X_OK):
        raise UsageError(f"{flag}: {str(target)!r} is not writable")
    return path


def available_memory_bytes() -> int:
    """Memory this process can still take: MemAvailable of /proc/meminfo where there is
    one, else the physical memory (``os.sysconf``); lowered to what a cgroup memory limit
    (a container's, v2 ``memory.max`` or v1 ``memory.limit_in_bytes``) leaves free."""
    available = None
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if available is None:
        available = int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    limit = _cgroup_free_bytes()
    return available if limit is None else min(available, limit)


_CGROUP_FILES = (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                 ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                  "/sys/fs/cgroup/memory/memory.usage_in_bytes"))


def _cgroup_free_bytes() -> int | None:
    """Limit minus usage of this process's memory cgroup, None without a finite limit."""
    for limit_path, usage_path in _CGROUP_FILES:
        try:
            with open(limit_path, encoding="ascii") as handle:
                text = handle.read().strip()
            if text == "max":
                return None
            limit = int(text)
            with open(usage_path, encoding="ascii") as handle:
                usage = int(handle.read().strip())
        except (OSError, ValueError):
            continue
        if limit >= 1 << 60:  # cgroup v1 reports "no limit" as a huge number
            return None
        return max(limit - usage, 0)
    return None


def check_memory(estimate_bytes: float, what: str, *, fraction: float = 0.8) -> None:
    """Refuse (``UsageError``) a job whose estimated peak memory exceeds ``fraction`` of
    the available memory, naming the estimate and what it was computed from."""
    available = available_memory_bytes()
    if estimate_bytes > fraction * available:
        raise UsageError(f"{what} needs about {_human(estimate_bytes)} of memory, more than "
                         f"this machine has available ({_human(available)})")


def _human(n_bytes: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n_bytes) < 1000 or unit == "PB":
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1000.0
    return f"{n_bytes:.3g} PB"

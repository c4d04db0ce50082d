"""Where a result came from: the versions of the packages it depends on and the git revision.

Written into every evaluation's ``config.json`` and every bench's ``bench.json``; a package
that is not installed is recorded as ``None`` (JSON ``null``).
"""

from __future__ import annotations

import platform
import subprocess
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path

__all__ = ["RESULT_DISTRIBUTIONS", "git_revision", "versions"]

#: Distributions whose versions a benchmark result depends on.
RESULT_DISTRIBUTIONS = ("sc-envs", "numpy", "scipy", "gymnasium", "pettingzoo", "cvxpy",
                        "qoco", "clarabel", "stable-baselines3", "torch")


def versions(distributions: Iterable[str] | Mapping[str, str] = RESULT_DISTRIBUTIONS, *,
             missing: str | None = None) -> dict[str, str | None]:
    """``{"python": ..., key: version}`` for each distribution; ``distributions`` is a list of
    distribution names (the keys) or a mapping key -> distribution name. A distribution that
    is not installed gets ``missing``."""
    names = distributions if isinstance(distributions, Mapping) else {n: n for n in distributions}
    out: dict[str, str | None] = {"python": platform.python_version()}
    for key, name in names.items():
        try:
            out[key] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[key] = missing
    return out


def git_revision() -> str | None:
    """``git rev-parse HEAD`` of the source tree, or None (no git, not a checkout)."""
    try:
        done = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                              capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None

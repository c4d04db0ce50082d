"""Shared helpers for the speed benchmarks: timing statistics, machine info, atomic JSON."""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

RESULTS_DIR = Path(__file__).resolve().parent.parent / "results" / "benchmarks"


def time_call(fn: Callable[[], object], repeats: int, inner: int = 1) -> dict:
    """Wall time of ``fn`` per call [s]: median, IQR, min, max over ``repeats`` samples,
    each the mean of ``inner`` back-to-back calls (for calls too short to time alone)."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    q1, _, q3 = statistics.quantiles(samples, n=4) if len(samples) > 1 else (samples[0],) * 3
    return {
        "median_s": statistics.median(samples),
        "iqr_s": q3 - q1,
        "min_s": min(samples),
        "max_s": max(samples),
        "repeats": repeats,
        "inner": inner,
    }


def machine_info() -> dict:
    """Platform, CPU count and the versions of the packages that set the speed."""
    versions = {}
    for pkg in ("numpy", "scipy", "cvxpy", "qoco", "clarabel", "gymnasium", "pettingzoo"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        # The machines are shared: the load says how far wall times are from an idle run.
        "loadavg_1_5_15": list(os.getloadavg()),
        "versions": versions,
        "timestamp_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def write_json_atomic(path: Path, record: dict) -> Path:
    """Write ``record`` as strict JSON (non-finite numbers as null) to ``path`` atomically."""
    from baselines.common.jsonio import atomic_write, dumps

    return atomic_write(path, dumps(record, indent=2, sort_keys=True) + "\n")

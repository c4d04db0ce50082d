"""Kernel speed: microseconds per right-hand side plus Jacobian evaluation.

Gyrostat (3.3)/(B.48)-(B.54) and the LEO model with J2 and drag (C.119)-(C.125), for one
state and for a batch of 1024 states. Writes results/benchmarks/bench_kernels.json.

Run: python benchmarks/bench_kernels.py [--out FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS_DIR, machine_info, time_call, write_json_atomic

from sc_envs.dynamics.attitude import gyrostat_jacobians, gyrostat_rhs
from sc_envs.dynamics.orbital import leo_jacobians, leo_rhs
from sc_envs.spacecraft import AgileImager, LowThrustSmallsat


def gyrostat_states(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    x = np.concatenate([q, rng.uniform(-0.1, 0.1, (n, 3)), rng.uniform(-0.8, 0.8, (n, 4))], -1)
    return x, rng.uniform(-0.06, 0.06, (n, 4))


def leo_states(rng, n):
    r = rng.normal(size=(n, 3))
    r *= (6_378_137.0 + rng.uniform(250e3, 700e3, (n, 1))) / np.linalg.norm(r, axis=-1,
                                                                             keepdims=True)
    v = np.cross(r, rng.normal(size=(n, 3)))
    v *= np.sqrt(3.986004418e14 / np.linalg.norm(r, axis=-1, keepdims=True)) / np.linalg.norm(
        v, axis=-1, keepdims=True)
    x = np.concatenate([r, v, rng.uniform(80.0, 100.0, (n, 1))], -1)
    return x, rng.uniform(-0.05, 0.05, (n, 3))


def bench_pair(rhs, jac, x, u, params, repeats, inner):
    def call():
        rhs(x, u, params)
        jac(x, u, params)

    call()  # warm up caches and any lazy set-up
    stats = time_call(call, repeats=repeats, inner=inner)
    n = x.shape[0] if x.ndim > 1 else 1
    return {
        "batch": n,
        "median_us_per_call": stats["median_s"] * 1e6,
        "median_us_per_state": stats["median_s"] * 1e6 / n,
        "iqr_us_per_call": stats["iqr_s"] * 1e6,
        "min_us_per_call": stats["min_s"] * 1e6,
        "max_us_per_call": stats["max_s"] * 1e6,
        "repeats": repeats,
        "inner": inner,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bench_kernels.json",
                        help="JSON record to write (default: %(default)s)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    imager, smallsat = AgileImager(), LowThrustSmallsat()
    record = {"what": "rhs + analytic Jacobian evaluation time", "machine": machine_info(),
              "results": {}}
    for name, make, rhs, jac, params in (
        ("gyrostat", gyrostat_states, gyrostat_rhs, gyrostat_jacobians, imager),
        ("leo_j2_drag", leo_states, leo_rhs, leo_jacobians, smallsat),
    ):
        x1, u1 = make(rng, 1)
        xb, ub = make(rng, 1024)
        record["results"][name] = {
            "single": bench_pair(rhs, jac, x1[0], u1[0], params, repeats=31, inner=200),
            "batch_1024": bench_pair(rhs, jac, xb, ub, params, repeats=31, inner=5),
        }
    path = write_json_atomic(args.out, record)
    for name, res in record["results"].items():
        print(f"{name:12s} single {res['single']['median_us_per_call']:8.1f} us/call   "
              f"batch 1024 {res['batch_1024']['median_us_per_state']:6.2f} us/state")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

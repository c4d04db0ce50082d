"""The passivity controller over constellation sizes and seeds: time to the 0.5 deg spacing,
peak thrust (applied and commanded), delta-v and final errors, as CSV and Markdown.

Each row is ``simulate_areostationary(n, 355, seed)`` (the thesis' continuous-time closed loop
with Phobos and Deimos, Sec. 6.5 initial conditions, thrust clipped to 100 mN per axis) with
the gains of ``gains_for_constellation`` ("scaled") or, for comparison, the printed Sec. 6.6
gains at every N ("thesis"). A row passes when every spacing is within the tolerance by 355
sols and at the end, and the applied thrust never exceeded the bound.

Run (one core, about 2 minutes)::

    python -m baselines.control.passivity.table --out results/passivity [--workers 1]

writes ``table.csv``, ``table.md`` and ``summary.json`` into ``--out`` (atomically); exit 0
if every scaled-gain row passes, 1 if one does not, 2 on a usage error.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from baselines.common.argtypes import int_at_least, positive_float
from baselines.common.errors import EXIT_FAILED, EXIT_OK, EXIT_USAGE, UsageError
from baselines.common.jsonio import atomic_write, write_json
from baselines.common.preflight import check_output_dir

__all__ = ["COLUMNS", "main", "run_case"]

ACCEPTANCE_N = (3, 4, 5, 6, 8, 12, 16, 20)
DEFAULT_N = (2, 3, 4, 5, 6, 8, 10, 12, 16, 20)
COLUMNS = ("gain_rule", "n", "seed", "status", "passes", "time_to_tolerance_sols",
           "peak_applied_radial_mN", "peak_applied_tangential_mN",
           "peak_commanded_radial_mN", "peak_commanded_tangential_mN",
           "delta_v_mean_m_s", "delta_v_max_m_s", "final_spacing_err_deg_max",
           "final_closing_gap_err_deg", "k_c_initial", "k_c_final", "c_decay", "wall_time_s")


def run_case(gain_rule: str, n: int, seed: int, sols: float) -> dict:
    """One row of the table (see the module docstring)."""
    from baselines.control.passivity.law import THESIS_GAINS
    from baselines.control.passivity.sim import simulate_areostationary

    gains = THESIS_GAINS if gain_rule == "thesis" else None
    result = simulate_areostationary(n, sols, seed, gains=gains, history_stride=10_000)
    applied = result["max_thrust_applied_per_axis_N"]
    commanded = result["max_thrust_per_axis_N"]
    ttt = result["time_to_tolerance_sols"]
    bound = result["thrust_max_per_axis_N"]
    passes = (result["status"] == "converged" and ttt is not None and ttt <= sols
              and max(applied) <= bound)
    delta_v = np.asarray(result["delta_v_m_s"])
    return {
        "gain_rule": gain_rule, "n": n, "seed": seed, "status": result["status"],
        "passes": bool(passes), "time_to_tolerance_sols": ttt,
        "peak_applied_radial_mN": applied[0] * 1e3,
        "peak_applied_tangential_mN": applied[1] * 1e3,
        "peak_commanded_radial_mN": commanded[0] * 1e3,
        "peak_commanded_tangential_mN": commanded[1] * 1e3,
        "delta_v_mean_m_s": float(delta_v.mean()), "delta_v_max_m_s": float(delta_v.max()),
        "final_spacing_err_deg_max": result["final_spacing_err_deg_max"],
        "final_closing_gap_err_deg": result["final_closing_gap_err_deg"],
        "k_c_initial": result["gains"]["k_c_initial"], "k_c_final": result["gains"]["k_c_final"],
        "c_decay": result["gains"]["c_decay"], "wall_time_s": result["wall_time_s"],
        "message": result["message"],
    }


def _run_star(case: tuple) -> dict:
    return run_case(*case)


def _format(value, column: str) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not np.isfinite(value):
            return ""
        if column.startswith("k_c"):
            return f"{value:.3g}"
        if column.endswith("_mN") or column.startswith("delta_v") or column == "wall_time_s":
            return f"{value:.1f}"
        return f"{value:.3f}" if column.endswith("_deg") or column.endswith("_deg_max") \
            else f"{value:.2f}"
    return str(value)


def to_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(["" if row[c] is None else row[c] for c in COLUMNS])
    return buffer.getvalue()


def to_markdown(rows: list[dict]) -> str:
    shown = [c for c in COLUMNS if c not in ("c_decay", "wall_time_s")]
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for row in rows:
        lines.append("| " + " | ".join(_format(row[c], c) for c in shown) + " |")
    return "\n".join(lines) + "\n"


def _summary(rows: list[dict], sols: float) -> dict:
    scaled = [r for r in rows if r["gain_rule"] == "scaled"]
    acceptance = [r for r in scaled if r["n"] in ACCEPTANCE_N]
    times = [r["time_to_tolerance_sols"] for r in scaled if r["time_to_tolerance_sols"]]
    return {
        "what": "passivity control (thesis Ch. 6) over constellation sizes and seeds",
        "sols": sols, "tolerance_deg": 0.5, "thrust_bound_mN": 100.0,
        "scaled_rows": len(scaled), "scaled_rows_passing": sum(r["passes"] for r in scaled),
        "acceptance_n": list(ACCEPTANCE_N),
        "acceptance_rows": len(acceptance),
        "acceptance_rows_passing": sum(r["passes"] for r in acceptance),
        "time_to_tolerance_sols_range": [min(times), max(times)] if times else None,
        "peak_applied_mN_max": max((max(r["peak_applied_radial_mN"],
                                        r["peak_applied_tangential_mN"]) for r in scaled),
                                   default=None),
        "peak_commanded_radial_mN_max": max((r["peak_commanded_radial_mN"] for r in scaled),
                                            default=None),
        "rows": rows,
    }


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m baselines.control.passivity.table",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int_at_least(2), nargs="+", default=list(DEFAULT_N),
                        metavar="N", help=f"constellation sizes (default {DEFAULT_N})")
    parser.add_argument("--seeds", type=int_at_least(0), nargs="+", default=[0, 1, 2],
                        metavar="K", help="initial-condition seeds (default 0 1 2)")
    parser.add_argument("--thesis-seeds", type=int_at_least(0), nargs="*", default=[0],
                        metavar="K", help="seeds of the comparison rows with the printed "
                        "thesis gains at every N (default 0; none to omit them)")
    parser.add_argument("--sols", type=positive_float, default=355.0,
                        help="simulated time and deadline [sol] (default 355)")
    parser.add_argument("--workers", type=int_at_least(1), default=1,
                        help="processes (default 1)")
    parser.add_argument("--out", type=str, default="results/passivity", metavar="DIR")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        out = check_output_dir(args.out, "--out")
    except UsageError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    cases = [("scaled", n, s, args.sols) for n in args.n for s in args.seeds]
    cases += [("thesis", n, s, args.sols) for n in args.n for s in args.thesis_seeds]
    if args.workers == 1:
        rows = []
        for case in cases:
            rows.append(run_case(*case))
            row = rows[-1]
            peak = max(row["peak_applied_radial_mN"], row["peak_applied_tangential_mN"])
            print(f"{row['gain_rule']:>6} N={row['n']:>2} seed {row['seed']}: {row['status']}, "
                  f"t_tol {_format(row['time_to_tolerance_sols'], 't') or '-'} sols, "
                  f"peak applied {peak:.1f} mN", flush=True)
    else:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            try:
                rows = list(pool.map(_run_star, cases))
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "table.csv", to_csv(rows))
    atomic_write(out / "table.md", to_markdown(rows))
    summary = _summary(rows, args.sols)
    write_json(out / "summary.json", summary)
    print(f"{summary['scaled_rows_passing']}/{summary['scaled_rows']} scaled-gain rows pass; "
          f"wrote {out / 'table.csv'}, {out / 'table.md'}, {out / 'summary.json'}")
    return EXIT_OK if summary["scaled_rows_passing"] == summary["scaled_rows"] else EXIT_FAILED


if __name__ == "__main__":
    raise SystemExit(main())

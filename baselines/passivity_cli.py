"""``sc-baselines simulate areostationary``: the Ch. 6 passivity-based phasing from the shell."""

from __future__ import annotations

import argparse

from baselines.common.argtypes import int_at_least, positive_float
from baselines.common.jsonio import dumps

__all__ = ["add_simulate_areostationary_arguments", "run_simulate_areostationary"]


def add_simulate_areostationary_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``simulate areostationary``."""
    p.add_argument("--n", type=int_at_least(2), default=10, metavar="N",
                   help="number of satellites (default 10)")
    p.add_argument("--sols", type=positive_float, default=355.0, metavar="S",
                   help="simulated time [sol] (default 355)")
    p.add_argument("--seed", type=int_at_least(0), default=0, metavar="K",
                   help="initial-condition seed (default 0)")
    p.add_argument("--feedback", choices=("continuous", "sampled"), default="continuous",
                   help="continuous: the thesis' closed loop with its gains; sampled: thrust "
                   "held over each control step, as in the env (default continuous)")
    p.add_argument("--control-step-s", type=positive_float, default=600.0, metavar="S",
                   help="integration (and hold) step [s] (default 600)")
    p.add_argument("--no-moons", action="store_true", help="omit Phobos and Deimos")
    p.add_argument("--plots", type=str, default=None, metavar="DIR",
                   help="write figures like thesis Figs. 6.4-6.6 into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run_simulate_areostationary(args: argparse.Namespace) -> int:
    """Run ``simulate areostationary``; exit 0 if the spacing tolerance was reached, else 1."""
    from baselines.passivity import plot_areostationary, simulate_areostationary

    result = simulate_areostationary(args.n, args.sols, args.seed, moons=not args.no_moons,
                                     control_step_s=args.control_step_s,
                                     feedback=args.feedback)
    history = result.pop("history")
    plots = [str(p) for p in plot_areostationary(history, args.plots)] if args.plots else []
    record = {"scenario": "areostationary", **result, "plots": plots}
    if args.json:
        print(dumps(record))
    else:
        ttt = record["time_to_tolerance_sols"]
        print(f"Passivity-based phasing of {args.n} areostationary satellites, seed {args.seed}, "
              f"{args.sols:g} sols ({args.feedback} feedback, moons {not args.no_moons})")
        print("  time to 0.5 deg spacing  " + ("never" if ttt is None else f"{ttt:.2f} sols"))
        print(f"  final spacing error      {record['final_spacing_err_deg_max']:.3f} deg (max)")
        print(f"  peak commanded thrust    {record['max_thrust_N'] * 1e3:.1f} mN per axis")
        dv = record["delta_v_m_s"]
        print(f"  delta-v                  {min(dv):.0f}-{max(dv):.0f} m/s per satellite")
        for path in plots:
            print(f"  wrote {path}")
    return 0 if record["time_to_tolerance_sols"] is not None else 1

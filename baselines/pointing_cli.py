"""`solve pointing` and `simulate pointing`: the multi-target pointing OCP from the command line.

    solve pointing [--scenario default] [--nodes K] [--formulation penalty|constraint]
                   [--gamma G] [--rho R] [--gamma-on attitude|rate] [--power-max W]
                   [--energy-max J] [--omega-max RAD_S] [--solver qoco|clarabel]
                   [--save-reference FILE.npz] [--plots DIR] [--json]
    simulate pointing --tracker lqr|open-loop [--inertia nominal|thesis-mismatch]
                   [--reference FILE.npz] [--nodes K] [--plots DIR] [--json]

Until they are wired into ``sc-baselines``, ``python -m baselines.pointing_cli solve|simulate
[flags]`` runs the same two functions.

``simulate`` tracks the solved reference (re-solved unless ``--reference`` names a file that
``solve --save-reference`` wrote) with the nominal or the thesis' mismatched inertia J~ (3.33)
and reports the errors (3.29)-(3.32) against the reference trajectory at every node.
User errors raise ``ValueError`` with a one-line message (the caller prints it, exit 2).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from baselines.lqr import TVLQRWeights

__all__ = [
    "POINTING_TVLQR_WEIGHTS",
    "THESIS_TABLE_3_5",
    "THESIS_TABLE_3_6",
    "add_simulate_pointing_arguments",
    "add_solve_pointing_arguments",
    "load_reference",
    "run_simulate_pointing",
    "run_solve_pointing",
    "save_reference",
]

#: Table 3.5: planned trajectory against the schedule (165 GPs); rates as printed (deg/s,
#: see ``baselines.scp.pointing``).
THESIS_TABLE_3_5 = {"q_err_max": 0.0079, "q_err_avg": 0.0014, "omega_err_max": 0.8135,
                    "omega_err_avg": 0.1980}
#: Table 3.6: simulated (J~) against the reference trajectory; rates as printed.
THESIS_TABLE_3_6 = {
    "open-loop": {"q_err_max": 0.5947, "q_err_avg": 0.3417, "omega_err_max": 3.5724,
                  "omega_err_avg": 0.4116},
    "lqr": {"q_err_max": 0.0653, "q_err_avg": 0.0085, "omega_err_max": 2.0227,
            "omega_err_avg": 0.3515},
}
_METRIC_KEYS = ("q_err_max", "q_err_avg", "omega_err_max", "omega_err_avg")


#: TVLQR weights for the pointing reference (the thesis states no Q, R, α): Bryson scales of
#: 0.01 rad attitude and 0.003 rad/s rate error, α = 10. Measured on the default scenario
#: with J~ (q_e^max over all nodes): 0.0995 with the ``TVLQRWeights`` defaults (0.01 rad/s),
#: 0.066 with 0.003 rad/s; tighter attitude scales (0.005, 0.003 rad) saturate the wheels
#: more and gave 0.11-0.14.
POINTING_TVLQR_WEIGHTS = TVLQRWeights(attitude_error_scale_rad=0.01,
                                      rate_error_scale_rad_s=0.003)


def _json_number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text!r}")
    return value


def _nodes(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 3:
        raise argparse.ArgumentTypeError(f"expected an integer >= 3, got {value}")
    return value


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", choices=("default",), default="default",
                   help="pointing scenario: 'default' is the thesis' Sec. 3.3 pass")
    p.add_argument("--nodes", type=_nodes, default=601, metavar="K",
                   help="nodes, one a second from the window start (default 601 = 10 min; "
                   "fewer keeps the first K-1 seconds of the schedule)")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR",
                   help="write the figures (PNG) into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def add_solve_pointing_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``solve pointing``."""
    _add_common(p)
    p.add_argument("--formulation", choices=("penalty", "constraint"), default="penalty",
                   help="penalty (3.14) or constraint (3.25)-(3.26) formulation")
    p.add_argument("--gamma", type=_positive, default=1e5, help="γ of (3.14) (default 1e5)")
    p.add_argument("--rho", type=_nonnegative, default=1.0, help="ρ of (3.14) (default 1)")
    p.add_argument("--gamma-on", choices=("attitude", "rate"), default="attitude",
                   help="term γ weighs (default attitude; see baselines.scp.pointing)")
    p.add_argument("--eps-q", type=_positive, default=0.01,
                   help="ε_q of (3.25), constraint formulation (default 0.01)")
    p.add_argument("--eps-omega", type=_positive, default=0.02, metavar="RAD_S",
                   help="ε_ω of (3.26) [rad/s], constraint formulation (default 0.02)")
    p.add_argument("--power-max", type=_positive, default=None, metavar="W",
                   help="ADCS power bound (3.27) at the nodes [W]")
    p.add_argument("--energy-max", type=_positive, default=None, metavar="J",
                   help="ADCS energy bound (3.28) [J]")
    p.add_argument("--omega-max", type=_positive, default=None, metavar="RAD_S",
                   help="slew-rate bound (3.18) at the nodes [rad/s]")
    p.add_argument("--initial-rates", choices=("zero", "slerp"), default="zero",
                   help="body rates of the initial guess: zero (thesis, default) or the "
                   "slerp's own rates (converges in fewer PTR iterations)")
    p.add_argument("--solver", type=str.lower, choices=("qoco", "clarabel"), default="qoco",
                   help="convex solver (default qoco)")
    p.add_argument("--max-iterations", type=_nodes, default=20, metavar="N",
                   help="N_max of the PTR algorithm (default 20, >= 3)")
    p.add_argument("--save-reference", type=Path, default=None, metavar="FILE.npz",
                   help="save the solved trajectory and targets for `simulate pointing`")


def add_simulate_pointing_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``simulate pointing``."""
    _add_common(p)
    p.add_argument("--tracker", choices=("lqr", "open-loop"), required=True,
                   help="TVLQR feedback + feedforward (App. B.4), or the feedforward alone")
    p.add_argument("--inertia", choices=("nominal", "thesis-mismatch"),
                   default="thesis-mismatch",
                   help="inertia of the simulated vehicle (default thesis-mismatch, J~ (3.33))")
    p.add_argument("--reference", type=Path, default=None, metavar="FILE.npz",
                   help="reference saved by `solve pointing --save-reference` (default: solve)")
    p.add_argument("--initial-rates", choices=("zero", "slerp"), default="zero",
                   help="initial-guess rates when solving the reference (see solve pointing)")


# ----------------------------------------------------------------------------- files
def _atomic_target(path: Path, suffix: str):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=suffix)
    os.close(fd)
    return path, tmp


def save_reference(path, t, x, u, targets) -> Path:
    """Write a reference (t [s], x, u [SI]) and its ``NodeTargets`` as .npz, atomically."""
    path, tmp = _atomic_target(path, ".tmp.npz")
    try:
        np.savez(tmp, t=t, x=x, u=u, q_desired=targets.q_desired, q_mask=targets.q_mask,
                 omega_desired=targets.omega_desired, omega_mask=targets.omega_mask)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load_reference(path):
    """(t, x, u, NodeTargets) from ``save_reference``; ValueError if unreadable."""
    from sc_envs.scenarios.pointing_schedule import NodeTargets

    try:
        with np.load(path) as data:
            t, x, u = data["t"], data["x"], data["u"]
            targets = NodeTargets(data["q_desired"], data["q_mask"].astype(bool),
                                  data["omega_desired"], data["omega_mask"].astype(bool))
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"cannot read reference {str(path)!r}: {exc}") from None
    if x.ndim != 2 or t.shape != (x.shape[0],) or u.shape[0] != x.shape[0]:
        raise ValueError(f"reference {str(path)!r} has inconsistent shapes")
    return t, x, u, targets


def _metrics(record_or_dict) -> dict:
    return {k: _json_number(record_or_dict[k]) for k in _METRIC_KEYS}


# ----------------------------------------------------------------------------- solve
def _solve(args):
    import dataclasses

    from baselines.scp.pointing import POINTING_SETTINGS, solve_pointing

    settings = dataclasses.replace(POINTING_SETTINGS, solver=args.solver.upper(),
                                   max_iterations=args.max_iterations)
    if args.solver == "clarabel":
        settings = dataclasses.replace(settings, solver_options=None)
    return solve_pointing(nodes=args.nodes, formulation=args.formulation, gamma=args.gamma,
                          rho=args.rho, gamma_on=args.gamma_on, eps_q=args.eps_q,
                          eps_omega_rad_s=args.eps_omega, power_max_W=args.power_max,
                          energy_max_J=args.energy_max, omega_max_rad_s=args.omega_max,
                          initial_rates=args.initial_rates, settings=settings), settings


def run_solve_pointing(args: argparse.Namespace) -> int:
    """``solve pointing``: exit 0 if converged, 1 otherwise."""
    result, settings = _solve(args)
    scp = result.scp
    if scp.x is None:
        raise ValueError(f"solve pointing: no trajectory ({scp.status}: {scp.message})")
    vehicle_max = {"max_wheel_momentum_Nms": float(np.max(np.abs(scp.x[:, 7:]))),
                   "max_wheel_torque_Nm": float(np.max(np.abs(scp.u)))}
    record = {
        "problem": "pointing",
        "scenario": args.scenario,
        "converged": scp.converged,
        "status": scp.status,
        "message": scp.message,
        "iterations": scp.iterations,
        "nodes": result.task.nodes,
        "final_time_s": result.task.t_f_s,
        "formulation": args.formulation,
        "gamma": args.gamma,
        "gamma_on": args.gamma_on,
        "initial_rates": args.initial_rates,
        "rho": args.rho,
        "solver": args.solver,
        "n_targets": int(result.task.targets.q_mask.sum()),
        "n_rate_targets": int(result.task.targets.omega_mask.sum()),
        "n_regions": int(np.unique(result.schedule.region[
            result.schedule.nodes < result.task.nodes]).size),
        **_metrics(result.metrics),
        "omega_err_max_obs": _json_number(result.metrics["omega_err_max_obs"]),
        "omega_err_avg_obs": _json_number(result.metrics["omega_err_avg_obs"]),
        "energy_J": _json_number(result.energy_J),
        "peak_power_W": _json_number(result.peak_power_W),
        **vehicle_max,
        "max_defect": _json_number(scp.max_defect),
        "solve_time_s": scp.solve_s,
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
        "discretize_time_s": sum(h.discretize_s for h in scp.history),
        "subproblem_time_s": sum(h.solve_s for h in scp.history),
        "history": [{"iteration": h.iteration, "objective": _json_number(h.objective),
                     "j_vc": _json_number(h.j_vc), "j_tr": _json_number(h.j_tr),
                     "solver_status": h.solver_status, "discretize_s": h.discretize_s,
                     "solve_s": h.solve_s} for h in scp.history],
        "thesis_table_3_5": THESIS_TABLE_3_5,
        "units": "q errors [-]; omega errors [rad/s] (thesis tables print deg/s); "
                 "omega_err_* over the rate-target nodes, *_obs over the observation nodes",
    }
    if args.save_reference is not None:
        save_reference(args.save_reference, scp.t, scp.x, scp.u, result.task.targets)
    if args.plots is not None:
        from baselines import pointing_plots as plots
        from sc_envs.spacecraft import AgileImager

        plots.plot_ground_track(result.scenario, result.schedule, args.plots / "ground_track.png")
        plots.plot_schedule(result.scenario, result.schedule, args.plots / "schedule.png")
        plots.plot_convergence(scp, settings, args.plots / "convergence.png")
        plots.plot_solution(scp.t, scp.x, scp.u, result.task.targets, AgileImager(), args.plots)
    if args.json:
        print(json.dumps(record))
    else:
        print(f"Minimum-effort multi-target pointing, {record['n_targets']} targets in "
              f"{record['n_regions']} regions (K={record['nodes']}, {args.formulation})")
        print(f"  status        {scp.status}: {scp.message}")
        print(f"  q_e max/avg   {record['q_err_max']:.2e} / {record['q_err_avg']:.2e} "
              f"(thesis 0.0079 / 0.0014)")
        print(f"  ω_e max/avg   {record['omega_err_max']:.2e} / {record['omega_err_avg']:.2e} "
              f"rad/s at the rate targets = {np.degrees(record['omega_err_max']):.3f} / "
              f"{np.degrees(record['omega_err_avg']):.3f} deg/s (thesis 0.8135 / 0.1980)")
        print(f"  ADCS energy   {result.energy_J:.1f} J, peak power {result.peak_power_W:.2f} W")
        print(f"  max defect    {scp.max_defect:.2e} (quaternion error, open-loop solve_ivp)")
        print(f"  time          solve {scp.solve_s:.2f} s, compile {scp.compile_s:.2f} s, "
              f"defect check {scp.defect_s:.2f} s")
    return 0 if scp.converged else 1


# ----------------------------------------------------------------------------- simulate
def _reference_for(args):
    if args.reference is not None:
        t, x, u, targets = load_reference(args.reference)
        return t, x, u, targets, None
    from baselines.scp.pointing import solve_pointing

    result = solve_pointing(nodes=args.nodes, initial_rates=args.initial_rates)
    if result.scp.x is None:
        raise ValueError(f"simulate pointing: the reference solve failed "
                         f"({result.scp.status}: {result.scp.message})")
    return result.scp.t, result.scp.x, result.scp.u, result.task.targets, result


def _simulate(tracker: str, t, x, u, targets, vehicle_true, vehicle):
    from baselines.lqr import design_tvlqr
    from baselines.tracking import simulate_tracking

    gains = None
    if tracker == "lqr":
        gains = design_tvlqr(t, x, u, vehicle, POINTING_TVLQR_WEIGHTS,
                             observation_mask=targets.q_mask)
    return simulate_tracking(t, x, u, vehicle_true, gains)


def run_simulate_pointing(args: argparse.Namespace) -> int:
    """``simulate pointing``: exit 0 (the simulation ran), metrics against the reference."""
    from baselines.lqr import vehicle_with_inertia
    from sc_envs.spacecraft import AgileImager

    t, x, u, targets, solved = _reference_for(args)
    vehicle = AgileImager()
    vehicle_true = vehicle_with_inertia(vehicle, args.inertia)
    sim = _simulate(args.tracker, t, x, u, targets, vehicle_true, vehicle)
    record = {
        "scenario": args.scenario,
        "tracker": args.tracker,
        "inertia": args.inertia,
        "nodes": int(t.size),
        **_metrics(sim),
        "energy_J": _json_number(sim["energy_J"]),
        "peak_power_W": _json_number(sim["peak_power_W"]),
        "reference_converged": None if solved is None else solved.scp.converged,
        "metric_nodes": "all nodes, against the reference trajectory",
        "thesis_table_3_6": THESIS_TABLE_3_6[args.tracker],
        "units": "q errors [-]; omega errors [rad/s] (the thesis table prints deg/s)",
    }
    if args.plots is not None:
        from baselines import pointing_plots as plots

        other = "open-loop" if args.tracker == "lqr" else "lqr"
        sim_other = _simulate(other, t, x, u, targets, vehicle_true, vehicle)
        runs = {args.tracker: sim["x"], other: sim_other["x"]}
        runs = {("LQR" if k == "lqr" else "open loop"): runs[k] for k in ("open-loop", "lqr")}
        plots.plot_tracking(t, x, runs, targets, args.plots)
        record["comparison"] = {other: _metrics(sim_other)}
    if args.json:
        print(json.dumps(record))
    else:
        print(f"Pointing reference tracked by {args.tracker}, {args.inertia} inertia "
              f"(K={t.size})")
        for key in _METRIC_KEYS:
            thesis = THESIS_TABLE_3_6[args.tracker][key]
            if key.startswith("omega"):
                print(f"  {key:14s} {record[key]:.4g} rad/s = {np.degrees(record[key]):.4g} "
                      f"deg/s (thesis {thesis}, deg/s as we read it)")
            else:
                print(f"  {key:14s} {record[key]:.4g} (thesis {thesis})")
        print(f"  ADCS energy    {sim['energy_J']:.1f} J")
    return 0


def main(argv=None) -> int:
    """``python -m baselines.pointing_cli solve|simulate [flags]``; returns the exit code."""
    import sys

    parser = argparse.ArgumentParser(prog="python -m baselines.pointing_cli")
    commands = parser.add_subparsers(dest="command", required=True)
    add_solve_pointing_arguments(commands.add_parser("solve", help="solve pointing"))
    add_simulate_pointing_arguments(commands.add_parser("simulate", help="simulate pointing"))
    args = parser.parse_args(argv)
    run = run_solve_pointing if args.command == "solve" else run_simulate_pointing
    try:
        return run(args)
    except ValueError as exc:
        print(f"{parser.prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())

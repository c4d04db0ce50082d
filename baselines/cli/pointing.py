"""`solve pointing` and `simulate pointing`: the multi-target pointing OCP from the command line.

    solve pointing [--scenario default | --random-task SEED] [--nodes K]
                   [--initial-rates slerp|zero] [--formulation penalty|constraint]
                   [--gamma G] [--rho R] [--gamma-on attitude|rate] [--power-max W]
                   [--energy-max J] [--omega-max RAD_S] [--solver qoco|clarabel]
                   [--save-reference FILE.npz] [--plots DIR] [--json] [--out FILE]
                   [--verbose]
    simulate pointing --tracker lqr|open-loop [--inertia nominal|thesis-mismatch]
                   [--reference FILE.npz] [--nodes K] [--plots DIR] [--json] [--out FILE]
                   [--verbose]

``--out FILE`` writes the record with the trajectory (``solve``: the plan; ``simulate``: the
reference and the simulated states and torques) as strict JSON, atomically; ``--verbose``
prints the PTR iterations and the solver's log of the (reference) solve on stderr.

``--random-task SEED`` solves the task ``MultiTargetPointing-v0`` with ``task="random"`` draws
at ``reset(seed=SEED)`` (``baselines.ocp.pointing.task.random_pointing_task``).

``simulate`` tracks the solved reference (re-solved unless ``--reference`` names a file that
``solve --save-reference`` wrote) with the nominal or the thesis' mismatched inertia J~ (3.33)
and reports the errors (3.29)-(3.32) against the reference trajectory at every node.
Usage errors raise ``UsageError`` before any work (exit 2); a solve that returns no trajectory
raises ``ComputationFailed`` (exit 1); a trajectory that did not converge prints its record
with ``status``/``message`` and exits 1.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from baselines.cli.command import Command, add_result_flags, add_solver_flag, solver_logs
from baselines.cli.outcome import cli_message, trajectory_record, write_out
from baselines.common.argtypes import int_at_least, int_in, nonnegative_float, positive_float
from baselines.common.errors import ComputationFailed, UsageError
from baselines.common.jsonio import atomic_path, dumps, finite_or_none
from baselines.common.preflight import check_output_dir, check_output_file
from baselines.control.lqr import TVLQRWeights

__all__ = [
    "COMMANDS",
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
#: see ``baselines.ocp.pointing.solve``).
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


#: What the rows of a trajectory in an ``--out`` file hold.
_X_LAYOUT = ("x = [q (4, scalar last, body to inertial), omega (3) [rad/s], rho_r wheel "
             "momenta [N m s]]")
_U_LAYOUT = "u = tau_r wheel torques [N m]"
#: Nodes of the pointing window (one a second over 10 min, the env's and the thesis' grid).
_MAX_NODES = 601


def _add_common(p: argparse.ArgumentParser) -> None:
    task = p.add_mutually_exclusive_group()
    task.add_argument("--scenario", choices=("default",), default="default",
                      help="pointing scenario: 'default' is the thesis' Sec. 3.3 pass")
    task.add_argument("--random-task", type=int_at_least(0), default=None, metavar="SEED",
                      help="solve the random task MultiTargetPointing-v0 (task='random') "
                      "draws at reset(seed=SEED) instead of the default scenario")
    p.add_argument("--nodes", type=int_in(3, _MAX_NODES), default=_MAX_NODES, metavar="K",
                   help="nodes, one a second from the window start (default 601 = 10 min; "
                   "fewer keeps the first K-1 seconds of the schedule)")
    p.add_argument("--initial-rates", choices=("slerp", "zero"), default="slerp",
                   help="body rates of the initial guess: slerp (default: the slerp's own "
                   "rates, a kinematically consistent guess, 2-3 PTR iterations) or zero "
                   "(the thesis' guess, 3-6 iterations)")
    add_result_flags(p, "write the figures (PNG) into DIR")


def add_solve_pointing_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``solve pointing``."""
    _add_common(p)
    p.add_argument("--formulation", choices=("penalty", "constraint"), default="penalty",
                   help="penalty (3.14) or constraint (3.25)-(3.26) formulation")
    p.add_argument("--gamma", type=positive_float, default=1e5, help="γ of (3.14) (default 1e5)")
    p.add_argument("--rho", type=nonnegative_float, default=1.0, help="ρ of (3.14) (default 1)")
    p.add_argument("--gamma-on", choices=("attitude", "rate"), default="attitude",
                   help="term γ weighs (default attitude; see baselines.ocp.pointing.solve)")
    p.add_argument("--eps-q", type=positive_float, default=0.01,
                   help="ε_q of (3.25), constraint formulation (default 0.01)")
    p.add_argument("--eps-omega", type=positive_float, default=0.02, metavar="RAD_S",
                   help="ε_ω of (3.26) [rad/s], constraint formulation (default 0.02)")
    p.add_argument("--power-max", type=positive_float, default=None, metavar="W",
                   help="ADCS power bound (3.27) at the nodes [W]")
    p.add_argument("--energy-max", type=positive_float, default=None, metavar="J",
                   help="ADCS energy bound (3.28) [J]")
    p.add_argument("--omega-max", type=positive_float, default=None, metavar="RAD_S",
                   help="slew-rate bound (3.18) at the nodes [rad/s]")
    add_solver_flag(p, "qoco")
    p.add_argument("--max-iterations", type=int_in(1, 1000), default=20, metavar="N",
                   help="N_max of the PTR algorithm (default 20)")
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


# ----------------------------------------------------------------------------- files
def save_reference(path, t, x, u, targets) -> Path:
    """Write a reference (t [s], x, u [SI]) and its ``NodeTargets`` as .npz, atomically."""
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, t=t, x=x, u=u, q_desired=targets.q_desired, q_mask=targets.q_mask,
                 omega_desired=targets.omega_desired, omega_mask=targets.omega_mask)
    return Path(path)


def load_reference(path):
    """(t, x, u, NodeTargets) from ``save_reference``; ValueError if unreadable."""
    from sc_envs.scenarios.pointing_schedule import NodeTargets

    try:
        with np.load(path) as data:
            t, x, u = data["t"], data["x"], data["u"]
            targets = NodeTargets(data["q_desired"], data["q_mask"].astype(bool),
                                  data["omega_desired"], data["omega_mask"].astype(bool))
    except (OSError, KeyError, ValueError, EOFError) as exc:
        raise UsageError(f"--reference: cannot read {str(path)!r}: {exc}") from None
    if x.ndim != 2 or t.shape != (x.shape[0],) or u.shape[0] != x.shape[0]:
        raise UsageError(f"--reference: {str(path)!r} has inconsistent shapes")
    return t, x, u, targets


def _metrics(record_or_dict) -> dict:
    return {k: finite_or_none(record_or_dict.get(k, float("nan"))) for k in _METRIC_KEYS}


# ----------------------------------------------------------------------------- solve
def _check_outputs(args) -> None:
    """Output paths usable (before any work starts)."""
    if args.plots is not None:
        check_output_dir(args.plots, "--plots")
    if getattr(args, "save_reference", None) is not None:
        check_output_file(args.save_reference, "--save-reference")
    if getattr(args, "out", None) is not None:
        check_output_file(args.out, "--out")


def _instance(args):
    """(task, scenario, schedule) the flags name; ``UsageError`` if the first ``--nodes``
    nodes hold no observation (checked before any solve)."""
    from baselines.ocp.pointing.task import random_pointing_task, task_from_schedule
    from sc_envs.dynamics.quaternion import quat_to_rotation_matrix
    from sc_envs.scenarios.earth_observation import EarthObservationPass
    from sc_envs.scenarios.pointing_schedule import build_schedule
    from sc_envs.spacecraft import AgileImager

    if args.random_task is not None:
        drawn = random_pointing_task(args.random_task)
        task, scenario, schedule = drawn.task, drawn.scenario, drawn.schedule
        task = task.first_nodes(min(args.nodes, task.nodes))
    else:
        from baselines.ocp.pointing.task import nadir_attitude_quat

        scenario = EarthObservationPass()
        schedule = build_schedule(scenario, None,
                                  quat_to_rotation_matrix(nadir_attitude_quat(scenario)))
        task = task_from_schedule(scenario, schedule, AgileImager(),
                                  min(args.nodes, scenario.geometry.n_nodes))
    if not task.targets.q_mask.any():
        raise UsageError(f"--nodes: the first {args.nodes} nodes ({task.t_f_s:g} s) of "
                         f"{_scenario_name(args)} hold no observation")
    return task, scenario, schedule


def _solve(args):
    """Solve the instance the flags name; returns (``PointingResult``, settings)."""
    import dataclasses

    from baselines.ocp.pointing.solve import POINTING_SETTINGS, solve_pointing

    task, scenario, schedule = _instance(args)
    settings = dataclasses.replace(
        POINTING_SETTINGS, solver=getattr(args, "solver", "qoco").upper(),
        max_iterations=getattr(args, "max_iterations", POINTING_SETTINGS.max_iterations),
        verbose=bool(getattr(args, "verbose", False)))
    options = {k: getattr(args, k, d) for k, d in (
        ("formulation", "penalty"), ("gamma", 1e5), ("rho", 1.0), ("gamma_on", "attitude"))}
    options.update(eps_q=getattr(args, "eps_q", 0.01),
                   eps_omega_rad_s=getattr(args, "eps_omega", 0.02),
                   power_max_W=getattr(args, "power_max", None),
                   energy_max_J=getattr(args, "energy_max", None),
                   omega_max_rad_s=getattr(args, "omega_max", None),
                   initial_rates=args.initial_rates, settings=settings)
    with solver_logs(args):
        result = solve_pointing(task=task, **options)
    return dataclasses.replace(result, scenario=scenario, schedule=schedule), settings


def _scenario_name(args) -> str:
    return args.scenario if args.random_task is None else f"random-task {args.random_task}"


def run_solve_pointing(args: argparse.Namespace) -> int:
    """``solve pointing``: exit 0 if converged; ``ComputationFailed`` (exit 1) otherwise,
    after printing the record (with ``status`` and ``message``) if there is a trajectory."""
    _check_outputs(args)
    result, settings = _solve(args)
    scp = result.scp
    if scp.x is None:
        if args.json:
            print(dumps({"problem": "pointing", "scenario": _scenario_name(args),
                         "converged": False, "status": scp.status, "message": scp.message,
                         "iterations": scp.iterations}))
        raise ComputationFailed(f"solve pointing: no trajectory ({scp.status}: "
                                f"{cli_message(scp.message)})")
    vehicle_max = {"max_wheel_momentum_Nms": float(np.max(np.abs(scp.x[:, 7:]))),
                   "max_wheel_torque_Nm": float(np.max(np.abs(scp.u)))}
    record = {
        "problem": "pointing",
        "scenario": _scenario_name(args),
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
        "initial_guess": ("slerp between the scheduled attitudes with the slerp's own body "
                          "rates" if args.initial_rates == "slerp" else
                          "slerp between the scheduled attitudes at zero body rate (thesis)"),
        "rho": args.rho,
        "solver": args.solver,
        "n_targets": int(result.task.targets.q_mask.sum()),
        "n_rate_targets": int(result.task.targets.omega_mask.sum()),
        "n_regions": int(np.unique(result.schedule.region[
            result.schedule.nodes < result.task.nodes]).size),
        **_metrics(result.metrics),
        "omega_err_max_obs": finite_or_none(result.metrics["omega_err_max_obs"]),
        "omega_err_avg_obs": finite_or_none(result.metrics["omega_err_avg_obs"]),
        "energy_J": finite_or_none(result.energy_J),
        "peak_power_W": finite_or_none(result.peak_power_W),
        **vehicle_max,
        "max_defect": finite_or_none(scp.max_defect),
        "solve_time_s": scp.solve_s,
        "compile_time_s": scp.compile_s,
        "defect_check_time_s": scp.defect_s,
        "total_time_s": scp.total_s,
        "discretize_time_s": sum(h.discretize_s for h in scp.history),
        "subproblem_time_s": sum(h.solve_s for h in scp.history),
        "history": [{"iteration": h.iteration, "objective": finite_or_none(h.objective),
                     "j_vc": finite_or_none(h.j_vc), "j_tr": finite_or_none(h.j_tr),
                     "solver_status": h.solver_status, "discretize_s": h.discretize_s,
                     "solve_s": h.solve_s, "w_tr": finite_or_none(h.w_tr),
                     "trust_region_ratio": finite_or_none(h.ratio)} for h in scp.history],
        "thesis_table_3_5": THESIS_TABLE_3_5,
        "units": "q errors [-]; omega errors [rad/s] (thesis tables print deg/s); "
                 "omega_err_* over the rate-target nodes, *_obs over the observation nodes",
    }
    if args.save_reference is not None:
        save_reference(args.save_reference, scp.t, scp.x, scp.u, result.task.targets)
    if args.plots is not None:
        from baselines.plots import pointing as plots
        from sc_envs.spacecraft import AgileImager

        plots.plot_ground_track(result.scenario, result.schedule, args.plots / "ground_track.png")
        plots.plot_schedule(result.scenario, result.schedule, args.plots / "schedule.png")
        plots.plot_convergence(scp, settings, args.plots / "convergence.png")
        plots.plot_solution(scp.t, scp.x, scp.u, result.task.targets, AgileImager(), args.plots)
    out_error = write_out(args, record, trajectory_record(
        scp.t, scp.x, scp.u, _X_LAYOUT, _U_LAYOUT, x_propagated=scp.x_propagated))
    if args.json:
        print(dumps(record))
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
    if not scp.converged:
        raise ComputationFailed(f"solve pointing: not converged ({scp.status}: "
                                f"{cli_message(scp.message)})")
    if out_error:
        raise ComputationFailed(f"solve pointing: {out_error}")
    return 0


# ----------------------------------------------------------------------------- simulate
def _reference_for(args):
    if args.reference is not None:
        t, x, u, targets = load_reference(args.reference)
        return t, x, u, targets, None
    result, _ = _solve(args)
    if result.scp.x is None:
        raise ComputationFailed(f"simulate pointing: the reference solve failed "
                                f"({result.scp.status}: {result.scp.message})")
    return result.scp.t, result.scp.x, result.scp.u, result.task.targets, result


def _simulate(tracker: str, t, x, u, targets, vehicle_true, vehicle):
    from baselines.control.lqr import design_tvlqr
    from baselines.control.tracking import simulate_tracking

    gains = None
    if tracker == "lqr":
        gains = design_tvlqr(t, x, u, vehicle, POINTING_TVLQR_WEIGHTS,
                             observation_mask=targets.q_mask)
    return simulate_tracking(t, x, u, vehicle_true, gains)


def run_simulate_pointing(args: argparse.Namespace) -> int:
    """``simulate pointing``: exit 0 (the simulation ran), metrics against the reference."""
    from baselines.control.lqr import vehicle_with_inertia
    from sc_envs.spacecraft import AgileImager

    _check_outputs(args)
    t, x, u, targets, solved = _reference_for(args)
    vehicle = AgileImager()
    vehicle_true = vehicle_with_inertia(vehicle, args.inertia)
    sim = _simulate(args.tracker, t, x, u, targets, vehicle_true, vehicle)
    record = {
        "scenario": "reference file" if args.reference is not None else _scenario_name(args),
        "tracker": args.tracker,
        "inertia": args.inertia,
        "nodes": int(t.size),
        **_metrics(sim),
        "energy_J": finite_or_none(sim["energy_J"]),
        "peak_power_W": finite_or_none(sim["peak_power_W"]),
        "reference_converged": None if solved is None else solved.scp.converged,
        "metric_nodes": "all nodes, against the reference trajectory",
        "thesis_table_3_6": THESIS_TABLE_3_6[args.tracker],
        "units": "q errors [-]; omega errors [rad/s] (the thesis table prints deg/s)",
    }
    if args.plots is not None:
        from baselines.plots import pointing as plots

        other = "open-loop" if args.tracker == "lqr" else "lqr"
        sim_other = _simulate(other, t, x, u, targets, vehicle_true, vehicle)
        runs = {args.tracker: sim["x"], other: sim_other["x"]}
        runs = {("LQR" if k == "lqr" else "open loop"): runs[k] for k in ("open-loop", "lqr")}
        plots.plot_tracking(t, x, runs, targets, args.plots)
        record["comparison"] = {other: _metrics(sim_other)}
    out_error = write_out(args, record, trajectory_record(
        t, sim["x"], sim["u"], _X_LAYOUT, _U_LAYOUT + " (delivered)", x_reference=x,
        u_reference=u, u_feedback=sim.get("u_feedback")))
    if args.json:
        print(dumps(record))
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
    if out_error:
        raise ComputationFailed(f"simulate pointing: {out_error}")
    return 0


COMMANDS = (
    Command("pointing", "Minimum-Effort Multi-Target Pointing OCP (thesis Sec. 3.3) on the "
            "default Earth-observation pass, K = 601", add_solve_pointing_arguments,
            run_solve_pointing, group="solve",
            summary="Minimum-Effort Multi-Target Pointing OCP (thesis Sec. 3.3)"),
    Command("pointing", "track the planned pointing trajectory with TVLQR or open loop, "
            "optionally with the thesis' inertia mismatch (3.33)",
            add_simulate_pointing_arguments, run_simulate_pointing, group="simulate",
            summary="track the pointing plan with TVLQR or open loop (thesis Sec. 3.3)"),
)

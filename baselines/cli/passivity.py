"""``sc-baselines simulate areostationary``: the Ch. 6 passivity-based phasing from the shell.

Exit codes (baselines.common.errors): 0 every spacing reached the tolerance and held it;
1 the run failed (not converged in the simulated time, diverged, or an error while running
or plotting): one line on stderr and ``status``/``message`` in the JSON; 2 a usage error
(bad flag values, a size that cannot fit in memory, an unusable ``--plots`` directory),
raised before any work starts.

``--out FILE`` writes the record and the history (every 10th control step: times, the
satellites' states [r, v, omega, theta], spacing errors, thrust, storage function) as strict
JSON, atomically; ``--verbose`` logs that history on stderr, about 20 lines over the run.
"""

from __future__ import annotations

import argparse
import sys

from baselines.cli.command import Command, add_result_flags
from baselines.cli.outcome import write_out
from baselines.common.argtypes import int_at_least, positive_float
from baselines.common.errors import EXIT_FAILED, EXIT_OK, UsageError
from baselines.common.jsonio import dumps
from baselines.common.preflight import check_memory, check_output_dir, check_output_file

__all__ = ["COMMANDS", "add_simulate_areostationary_arguments", "run_simulate_areostationary"]

_COMMAND = "sc-baselines simulate areostationary"
#: AreostationaryParams fields set from flags, for naming the flag in a usage error.
_FLAGS = {"n_satellites": "--n", "episode_sols": "--sols", "control_step_s": "--control-step-s"}


def add_simulate_areostationary_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``simulate areostationary``."""
    p.add_argument("--n", type=int_at_least(2), default=10, metavar="N",
                   help="number of satellites, >= 2 (default 10; N = 2 is one link, the two "
                   "satellites 180 deg apart)")
    p.add_argument("--sols", type=positive_float, default=355.0, metavar="S",
                   help="simulated time [sol] (default 355)")
    p.add_argument("--seed", type=int_at_least(0), default=0, metavar="K",
                   help="initial-condition seed (default 0)")
    p.add_argument("--feedback", choices=("continuous", "sampled"), default="continuous",
                   help="continuous: the thesis' closed loop with its gains; sampled: thrust "
                   "held over each control step, as in the env (default continuous)")
    p.add_argument("--gains", choices=("scaled", "thesis"), default="scaled",
                   help="scaled: the Sec. 6.6 gains with the coordination gain scaled to N "
                   "(gains_for_constellation; the thesis' values at N = 10); thesis: the "
                   "printed values at any N (default scaled)")
    p.add_argument("--control-step-s", type=positive_float, default=600.0, metavar="S",
                   help="integration (and hold) step [s] (default 600)")
    p.add_argument("--no-moons", action="store_true", help="omit Phobos and Deimos")
    add_result_flags(p, "write figures like thesis Figs. 6.4-6.6 into DIR")


def _preflight(args: argparse.Namespace):
    """Every check that needs no simulation: settings, memory, output directory."""
    from baselines.control.passivity.sim import simulation_memory_bytes
    from sc_envs.envs.areostationary_phasing.core import AreostationaryParams

    try:
        params = AreostationaryParams(n_satellites=args.n, episode_sols=args.sols,
                                      moons=not args.no_moons,
                                      control_step_s=args.control_step_s)
    except ValueError as exc:
        text = str(exc)
        for field, flag in _FLAGS.items():
            if f".{field} " in text or f"'{field}'" in text:
                raise UsageError(f"{flag}: {text}") from None
        raise UsageError(text) from None
    check_memory(simulation_memory_bytes(params),
                 f"simulate areostationary with {params.n_satellites} satellites over "
                 f"{params.n_steps} control steps of {params.control_step_s:g} s")
    if args.plots is not None:
        check_output_dir(args.plots, "--plots")
    if getattr(args, "out", None) is not None:
        check_output_file(args.out, "--out")
    return params


def _trajectory(history: dict) -> dict:
    """The ``"trajectory"`` of the ``--out`` file: the history's arrays (SI)."""
    return {"t_s": history["t_s"], "states": history["states"],
            "states_layout": "[step][satellite] = [r [m], v [m/s], omega [rad/s], theta [rad]]",
            "spacing_err_rad": history["spacing_err_rad"], "thrust_N": history["thrust_N"],
            "thrust_layout": "[step][satellite] = [radial, tangential] [N]",
            "storage": history["storage"], "moon_phases_rad": history["moon_phases_rad"]}


def _log(history: dict, lines: int = 20) -> None:
    """``--verbose``: about ``lines`` samples of the history on stderr."""
    import numpy as np

    from sc_envs.constants import SOL_S

    t, err = np.asarray(history["t_s"]), np.asarray(history["spacing_err_rad"])
    thrust = np.abs(np.asarray(history["thrust_N"]))
    for k in np.unique(np.linspace(0, t.size - 1, min(lines, t.size)).astype(int)):
        print(f"t = {t[k] / SOL_S:8.2f} sol: max spacing error "
              f"{np.degrees(np.abs(err[k]).max()):8.4f} deg, storage "
              f"{float(np.asarray(history['storage'])[k]):.4g}, peak thrust "
              f"{thrust[k].max() * 1e3:.2f} mN", file=sys.stderr, flush=True)


def _fail(record: dict, args: argparse.Namespace, history: dict | None = None) -> int:
    """Write ``--out`` (the failure record, with the history if there is one), print the
    record with ``--json`` and one stderr line; exit 1."""
    out_error = write_out(args, record, None if history is None else _trajectory(history))
    if out_error:
        record = {**record, "out_error": out_error}
    if args.json:
        print(dumps(record))
    print(f"{_COMMAND}: {record['status']}: {' '.join(record['message'].split())}",
          file=sys.stderr)
    return EXIT_FAILED


def run_simulate_areostationary(args: argparse.Namespace) -> int:
    """Run ``simulate areostationary``; exit 0 if the spacing tolerance was reached and
    held, 1 if the run failed; usage errors raise ``UsageError`` before any work."""
    params = _preflight(args)
    from baselines.control.passivity.law import SAMPLED_DATA_GAINS, THESIS_GAINS
    from baselines.control.passivity.sim import simulate_areostationary
    from baselines.plots.passivity import plot_areostationary

    gains = None
    if args.gains == "thesis":
        gains = THESIS_GAINS if args.feedback == "continuous" else SAMPLED_DATA_GAINS
    settings = {"scenario": "areostationary", "n": params.n_satellites, "sols": args.sols,
                "seed": args.seed, "feedback": args.feedback, "gain_rule": args.gains,
                "moons": not args.no_moons, "control_step_s": params.control_step_s}
    try:
        result = simulate_areostationary(args.n, args.sols, args.seed, moons=not args.no_moons,
                                         control_step_s=args.control_step_s,
                                         feedback=args.feedback, gains=gains)
    except (ArithmeticError, MemoryError, ValueError, RuntimeError) as exc:
        return _fail({**settings, "status": "error",
                      "message": f"simulation failed: {type(exc).__name__}: {exc}"}, args)
    history = result.pop("history")
    if args.verbose:
        _log(history)
    record = {**settings, **result, "gain_rule": args.gains, "plots": []}
    if args.plots:
        try:
            record["plots"] = [str(p) for p in plot_areostationary(history, args.plots)]
        except (OSError, ValueError, RuntimeError) as exc:
            record.update(status="error", message=f"writing the plots into {args.plots!r} "
                          f"failed: {type(exc).__name__}: {exc}")
            return _fail(record, args, history)
    if record["status"] != "converged":
        if not args.json:
            _print_summary(record, args)
        return _fail(record, args, history)
    out_error = write_out(args, record, _trajectory(history))
    if out_error:
        record.update(status="error", message=out_error, out_error=out_error)
        if args.json:
            print(dumps(record))
        print(f"{_COMMAND}: error: {out_error}", file=sys.stderr)
        return EXIT_FAILED
    if args.json:
        print(dumps(record))
    else:
        _print_summary(record, args)
    return EXIT_OK


def _print_summary(record: dict, args: argparse.Namespace) -> None:
    ttt = record["time_to_tolerance_sols"]
    peak = record["max_thrust_per_axis_N"]
    applied = record["max_thrust_applied_per_axis_N"]
    print(f"Passivity-based phasing of {args.n} areostationary satellites, seed {args.seed}, "
          f"{args.sols:g} sols ({args.feedback} feedback, {args.gains} gains, "
          f"moons {not args.no_moons})")
    print(f"  status                   {record['status']}: {record['message']}")
    print("  time to 0.5 deg spacing  " + ("never" if ttt is None else f"{ttt:.2f} sols"))
    print(f"  final spacing error      {record['final_spacing_err_deg_max']:.3f} deg (max)")
    print(f"  peak commanded thrust    {peak[0] * 1e3:.1f} mN radial, "
          f"{peak[1] * 1e3:.1f} mN tangential")
    print(f"  peak applied thrust      {applied[0] * 1e3:.1f} mN radial, "
          f"{applied[1] * 1e3:.1f} mN tangential (bound "
          f"{record['thrust_max_per_axis_N'] * 1e3:g} mN per axis)")
    dv = record["delta_v_m_s"]
    print(f"  delta-v                  {min(dv):.0f}-{max(dv):.0f} m/s per satellite")
    for path in record["plots"]:
        print(f"  wrote {path}")


COMMANDS = (
    Command("areostationary", "distributed passivity-based phasing of an areostationary "
            "constellation (thesis Ch. 6): the controller (6.10), (6.14), (6.34)-(6.36) with "
            "Phobos and Deimos perturbations, from the Sec. 6.5 initial conditions",
            add_simulate_areostationary_arguments, run_simulate_areostationary,
            group="simulate", summary="passivity-based phasing of an areostationary "
            "constellation (thesis Ch. 6)"),
)

"""Closed-loop phasing of an areostationary constellation under the passivity controller
(thesis Sec. 6.5-6.6): the Sec. 6.5 initial conditions, the env's plant (its core's
``propagate_step`` / ``propagate_columns`` when the thrust is held over a step; the fused
closed loop of ``closed_loop`` when it is evaluated at every RK4 stage), the thrust clipped
to the per-axis bound, and the run's metrics. Notation as ``baselines.control.passivity.law``.

A run that leaves the radius band (the env's "satellite lost", |r - r_d| > 2000 km by
default) or becomes non-finite is stopped there and reported with ``status == "diverged"``;
its histories end at the last state inside the band.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from baselines.control.passivity.closed_loop import closed_loop_rhs, closed_loop_step_scalar
from baselines.control.passivity.law import (
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    PassivityGains,
    gains_for_constellation,
    storage_function,
    thrust_from_states,
)
from sc_envs.constants import SOL_S
from sc_envs.dynamics.planar_chain import (
    SCALAR_MAX_SATELLITES,
    moon_accel_columns,
    moon_accel_scalar,
    rk4_columns,
)
from sc_envs.envs.areostationary_phasing.core import (
    AreostationaryParams,
    propagate_columns,
    propagate_step,
    sample_initial_conditions,
    spacing_errors,
)

__all__ = ["simulate_areostationary", "simulation_memory_bytes"]

#: Steps between two checks of the radius band (a diverging radius grows by ~e^4.7 over
#: 128 steps of 600 s at the unstable pole sqrt(3) ω_d, from metres to hundreds of km).
_CHECK_EVERY = 128
_FLOAT_BYTES = 8


def _uses_scalar_path(params: AreostationaryParams) -> bool:
    return params.n_satellites <= SCALAR_MAX_SATELLITES and not params.moon_force_per_stage


def simulation_memory_bytes(params: AreostationaryParams) -> int:
    """Peak memory of ``simulate_areostationary`` on ``params`` [bytes], from what it stores.

    Per control step (K + 1 rows, K = ``params.n_steps``) and satellite, in float64: the
    state and commanded-thrust histories (4 + 2), their column-form buffers while the numpy
    loop runs (4 + 2, not on the float path of short chains), the spacing errors and their
    magnitudes (2 + 1 per link) and the applied thrust with its magnitude (2 + 2).
    """
    rows = params.n_steps + 1
    n = params.n_satellites
    per_row = 6 * n + (0 if _uses_scalar_path(params) else 6 * n) + 3 * (n - 1) + 4 * n
    return _FLOAT_BYTES * rows * per_row


def _first_bad_step(x_block: np.ndarray, r_d: float, band_m: float) -> int | None:
    """Index of the first row of (k, N, 4) with a satellite outside the band or non-finite."""
    inside = np.abs(x_block[..., 0] - r_d) <= band_m  # False for NaN
    ok = inside.all(axis=1) & np.isfinite(x_block).all(axis=(1, 2))
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if bad.size else None


def _run_columns(params, gains, states, phases, feedback, saturate):
    """The closed loop on the column-form kernels.

    Returns (states (L + 1, N, 4), commanded thrust (L + 1, N, 2), first bad step or None,
    the state at the bad step or None): L = K without a bad step, else the bad step - 1 (the
    rows after a bad step are not computed).
    """
    n, n_steps, dt = params.n_satellites, params.n_steps, params.control_step_s
    tau_max = params.thrust_max_N
    mu = params.mu_m3_s2
    r_d, band = params.radius_desired_m, params.radius_band_m
    rhs, io = closed_loop_rhs(params, gains, phases, saturate=saturate)
    held_moons = params.moons and not params.moon_force_per_stage
    # column form (4, N) and (2, N) per step in the loop, transposed once at the end
    x_cols = np.empty((n_steps + 1, 4, n))
    thrust_cols = np.empty((n_steps + 1, 2, n))
    k1 = np.empty((4, n))
    columns = states.T.copy()
    x_cols[0] = columns
    bad_step = None
    checked = 0
    with np.errstate(all="ignore"):  # a diverging run is detected below, not warned about
        for k in range(n_steps):
            t = k * dt  # = t_hist[k], as a Python float
            if held_moons:  # held over the step, as propagate_step does
                io["held_force"] = moon_accel_columns(columns[0], columns[3], t, phases, mu=mu)
            rhs(columns, t, k1)  # the commanded thrust at the step start, and RK4's stage 1
            thrust_r, thrust_t = io["thrust"]
            thrust_cols[k, 0] = thrust_r
            thrust_cols[k, 1] = thrust_t
            if feedback == "continuous":
                columns = rk4_columns(rhs, columns, t, dt, params.n_substeps, k1=k1)
            else:  # the env's plant step with the thrust held
                held = (thrust_r, thrust_t)
                if saturate:
                    held = tuple(np.minimum(np.maximum(a, -tau_max), tau_max) for a in held)
                columns = propagate_columns(params, columns, held, t, phases, k1=k1)
            x_cols[k + 1] = columns
            if (k + 1) % _CHECK_EVERY == 0 or k + 1 == n_steps:
                bad = _first_bad_step(x_cols[checked:k + 2].transpose(0, 2, 1), r_d, band)
                if bad is not None:
                    bad_step = checked + bad
                    break
                checked = k + 1
        last = n_steps if bad_step is None else bad_step - 1
        if bad_step is None:
            rhs(columns, n_steps * dt, k1)
            thrust_cols[n_steps] = io["thrust"]
    x_bad = None if bad_step is None else x_cols[bad_step].T.copy()
    x_hist = x_cols[:last + 1].transpose(0, 2, 1).copy()
    thrust_hist = thrust_cols[:last + 1].transpose(0, 2, 1).copy()
    return x_hist, thrust_hist, bad_step, x_bad


def _run_scalar(params, gains, states, phases, feedback, saturate):
    """``_run_columns`` per satellite in floats (short chains, moon force held per step);
    returns as ``_run_columns``."""
    n_steps, dt = params.n_steps, params.control_step_s
    tau_max, mu = params.thrust_max_N, params.mu_m3_s2
    r_d, band = params.radius_desired_m, params.radius_band_m
    x_hist = np.empty((n_steps + 1, params.n_satellites, 4))
    thrust_hist = np.empty((n_steps + 1, params.n_satellites, 2))
    x_hist[0] = states
    rows = states.tolist()
    force = None
    bad_step = None
    checked = 0
    k = 0
    try:
        with np.errstate(all="ignore"):
            for k in range(n_steps):
                t = k * dt
                if feedback == "continuous":
                    if params.moons:
                        force = moon_accel_scalar([row[0] for row in rows],
                                                  [row[3] for row in rows], t, phases, mu=mu)
                    rows, commanded = closed_loop_step_scalar(params, gains, rows, t, force,
                                                              saturate=saturate)
                else:  # the env's plant step with the thrust held
                    states = np.array(rows)
                    commanded = thrust_from_states(states, t, params, gains)
                    held = np.clip(commanded, -tau_max, tau_max) if saturate else commanded
                    rows = propagate_step(params, states, held, t, phases).tolist()
                thrust_hist[k] = commanded
                x_hist[k + 1] = rows
                if (k + 1) % _CHECK_EVERY == 0 or k + 1 == n_steps:
                    bad = _first_bad_step(x_hist[checked:k + 2], r_d, band)
                    if bad is not None:
                        bad_step = checked + bad
                        break
                    checked = k + 1
    except (ArithmeticError, ValueError):
        # float arithmetic of a diverged state: r = 0 (ZeroDivisionError), cos(inf)
        # ("math domain error"), an overflowing power; the rows before it are kept
        bad = _first_bad_step(x_hist[checked:k + 1], r_d, band)
        if bad is None:
            bad_step = k + 1
            x_hist[bad_step] = np.nan  # not computed: reported as non-finite
        else:
            bad_step = checked + bad
        with np.errstate(all="ignore"):  # the step's own command, in case it was not stored
            thrust_hist[bad_step - 1] = thrust_from_states(x_hist[bad_step - 1],
                                                           (bad_step - 1) * dt, params, gains)
    last = n_steps if bad_step is None else bad_step - 1
    if bad_step is None:
        thrust_hist[n_steps] = thrust_from_states(x_hist[n_steps], n_steps * dt, params, gains)
    x_bad = None if bad_step is None else x_hist[bad_step].copy()
    return x_hist[:last + 1], thrust_hist[:last + 1], bad_step, x_bad


def _status(params, bad_step, x_bad, err_final, tolerance_step, t_hist) -> tuple[str, str]:
    tol_deg = math.degrees(params.spacing_tolerance_rad)
    spacing_deg = math.degrees(params.spacing_desired_rad)
    if bad_step is not None:
        t_bad = bad_step * params.control_step_s / SOL_S
        if x_bad is not None and np.isfinite(x_bad).all():
            i = int(np.argmax(np.abs(x_bad[:, 0] - params.radius_desired_m)))
            return "diverged", (f"satellite {i} left the radius band |r - r_d| <= "
                                f"{params.radius_band_m / 1e3:g} km at t = {t_bad:.2f} sols")
        return "diverged", f"the state became non-finite at t = {t_bad:.2f} sols"
    final_max_deg = float(np.degrees(np.abs(err_final).max()))
    if tolerance_step is None:
        return "not_converged", (f"the spacings did not reach {tol_deg:g} deg of "
                                 f"{spacing_deg:g} deg in {t_hist[-1] / SOL_S:.2f} sols "
                                 f"(final max error {final_max_deg:.3g} deg)")
    if final_max_deg > tol_deg:
        return "not_converged", (f"the spacings reached {tol_deg:g} deg at "
                                 f"{t_hist[tolerance_step] / SOL_S:.2f} sols but ended at "
                                 f"{final_max_deg:.3g} deg")
    return "converged", (f"every spacing within {tol_deg:g} deg of {spacing_deg:g} deg from "
                         f"{t_hist[tolerance_step] / SOL_S:.2f} sols")


def simulate_areostationary(
    n: int = 10,
    sols: float = 355.0,
    seed: int = 0,
    *,
    moons: bool = True,
    control_step_s: float = 600.0,
    feedback: str = "continuous",
    gains: PassivityGains | None = None,
    saturate: bool = True,
    history_stride: int = 10,
    **param_overrides: Any,
) -> dict:
    """Closed-loop phasing of N satellites under the passivity controller (thesis Sec. 6.6).

    The initial conditions are those of ``areostationary_phasing_v0`` reset with ``seed``
    (Sec. 6.5 distribution, random moon angles), and the plant is the env's core, with the
    thrust clipped to the per-axis bound before it enters (6.7) (``saturate``).

    Args:
        n: satellites N >= 2; sols: simulated time [sol]; seed: initial-condition seed.
        moons: include Phobos and Deimos (6.32).
        control_step_s: integration step h [s] (and the thrust hold time if sampled).
        feedback: ``"continuous"`` evaluates (6.10) at every RK4 stage (the thesis' closed
            loop, base gains ``THESIS_GAINS``); ``"sampled"`` holds the thrust over h like
            the env (base gains ``SAMPLED_DATA_GAINS``).
        gains: override the gains; default: the base gains scaled to N by
            ``gains_for_constellation`` (the base itself at N = 10).
        saturate: clip thrust to the per-axis bound (False: the unsaturated law of Sec. 6.4).
        history_stride: keep every k-th step in the returned histories.
        **param_overrides: further ``AreostationaryParams`` fields (e.g. theta0_phobos_rad).

    Returns:
        dict with ``status`` (``"converged"``: every link within the tolerance at some time
        and at the end; ``"not_converged"``; ``"diverged"``: a satellite left the radius band
        or the state became non-finite), ``message`` (one line), ``time_to_tolerance_sols``
        (first time every link is within the tolerance, None if never), ``t_end_sols``,
        ``final_spacing_err_deg_max``, ``final_closing_gap_err_deg`` (gap from satellite N
        back to 1 minus 360/N, = -Σ e_l), ``max_thrust_N`` and ``max_thrust_per_axis_N``
        (peak commanded |thrust| before saturation, over agents and step starts; [radial,
        tangential]), ``max_thrust_applied_per_axis_N`` (the same after the clip),
        ``delta_v_m_s`` (per agent, of the applied thrust), ``gains``, ``wall_time_s``, the
        settings, and ``history`` (numpy arrays: ``t_s`` (K,), ``states`` (K, N, 4),
        ``spacing_err_rad`` (K, M), ``thrust_N`` (K, N, 2) commanded, ``storage`` (K,) V of
        (6.26), ``moon_phases_rad`` (2,), ``params``, ``gains``).
    """
    if feedback not in ("continuous", "sampled"):
        raise ValueError(f"simulate_areostationary: feedback must be 'continuous' or "
                         f"'sampled', got {feedback!r}")
    if isinstance(history_stride, bool) or int(history_stride) != history_stride \
            or history_stride < 1:
        raise ValueError(f"simulate_areostationary: history_stride must be an integer >= 1, "
                         f"got {history_stride!r}")
    params = AreostationaryParams(n_satellites=n, episode_sols=sols, moons=moons,
                                  control_step_s=control_step_s, **param_overrides)
    if gains is None:
        base = THESIS_GAINS if feedback == "continuous" else SAMPLED_DATA_GAINS
        gains = gains_for_constellation(params.n_satellites, base,
                                        spacing_tolerance_rad=params.spacing_tolerance_rad)
    rng, _ = seeding.np_random(seed)
    states, phases = sample_initial_conditions(params, rng)
    tau_max = params.thrust_max_N
    dt = params.control_step_s
    started = time.perf_counter()
    run = _run_scalar if _uses_scalar_path(params) else _run_columns
    x_hist, thrust_hist, bad_step, x_bad = run(params, gains, states, phases, feedback,
                                               saturate)
    wall = time.perf_counter() - started
    t_hist = np.arange(x_hist.shape[0]) * dt
    err = spacing_errors(params, x_hist)
    within = np.flatnonzero(np.abs(err).max(axis=-1) <= params.spacing_tolerance_rad)
    tolerance_step = int(within[0]) if within.size else None
    used = np.clip(thrust_hist, -tau_max, tau_max) if saturate else thrust_hist
    magnitude = np.abs(used)
    if feedback == "sampled":
        delta_v = magnitude[:-1].sum(axis=(0, 2)) * dt / params.mass_kg
    else:
        per_axis_sum = magnitude.sum(axis=2)
        delta_v = (0.5 * (per_axis_sum[:-1] + per_axis_sum[1:]).sum(axis=0) * dt
                   / params.mass_kg)
    peak = np.abs(thrust_hist).max(axis=(0, 1))
    peak_applied = magnitude.max(axis=(0, 1))
    status, message = _status(params, bad_step, x_bad, err[-1], tolerance_step, t_hist)
    keep = slice(None, None, int(history_stride))
    return {
        "n": params.n_satellites, "sols": sols, "seed": seed, "moons": moons,
        "feedback": feedback, "control_step_s": dt, "saturate": saturate,
        "status": status, "message": message,
        "time_to_tolerance_sols": None if tolerance_step is None
        else float(t_hist[tolerance_step] / SOL_S),
        "t_end_sols": float(t_hist[-1] / SOL_S),
        "final_spacing_err_deg_max": float(np.degrees(np.abs(err[-1]).max())),
        "final_closing_gap_err_deg": float(np.degrees(-err[-1].sum())),
        "max_thrust_N": float(peak.max()),
        "max_thrust_per_axis_N": peak.tolist(),
        "max_thrust_applied_per_axis_N": peak_applied.tolist(),
        "thrust_max_per_axis_N": tau_max,
        "delta_v_m_s": delta_v.tolist(),
        "gains": {name: getattr(gains, name) for name in gains.__dataclass_fields__},
        "wall_time_s": wall,
        "history": {
            "t_s": t_hist[keep], "states": x_hist[keep], "spacing_err_rad": err[keep],
            "thrust_N": thrust_hist[keep],
            "storage": storage_function(x_hist[keep], t_hist[keep], params, gains),
            "moon_phases_rad": phases, "params": params, "gains": gains,
        },
    }


"""User-unit options of ``sc_envs/OrbitRaise-v0`` (km, deg, h) -> validated
``OrbitRaiseParams`` (SI), with errors that name the option the user passed, in the format
of every env (``sc_envs.envs._options.fail``: ``OrbitRaise-v0: option '<name>' must ...``).

The ranges of each option are those of ``OrbitRaiseParams`` (``orbit_raise.params``) in the
user's units; the model validity limits checked there (RK4 sub-step, speed change per
sub-step, time limit) and the propellant feasibility are reported under the user's option
names.
"""

from __future__ import annotations

import math

import numpy as np

from sc_envs.envs._options import InvalidParameter, fail
from sc_envs.envs.orbit_raise.params import OrbitRaiseParams
from sc_envs.spacecraft import LowThrustSmallsat

__all__ = ["ENV_NAME", "OPTIONS", "RESET_OPTIONS", "make_params"]

ENV_NAME = "OrbitRaise-v0"
#: Task options, also accepted by ``reset(options=...)`` for one episode.
RESET_OPTIONS = ("initial_altitude_km", "target_altitude_km", "initial_inclination_deg",
                 "target_inclination_deg", "raan_deg", "arg_latitude_deg")
#: Every constructor option but ``render_mode``, with its default.
OPTIONS = {
    "initial_altitude_km": 250.0, "target_altitude_km": 550.0, "initial_inclination_deg": 28.5,
    "target_inclination_deg": None, "raan_deg": None, "arg_latitude_deg": None,
    "altitude_min_km": 200.0, "altitude_max_km": 700.0, "j2": True, "drag": True,
    "control_step_s": 300.0, "substeps": 6, "vehicle": None, "semi_major_axis_tol_km": 1.0,
    "eccentricity_tol": 1e-3, "inclination_tol_deg": 0.1, "time_limit_factor": 1.5,
    "shaping_gamma": 1.0, "failure_penalty_h": None,
}
# OrbitRaiseParams field -> the user option that sets it (same name where not listed).
_USER_NAME = {
    "initial_altitude_m": "initial_altitude_km", "target_altitude_m": "target_altitude_km",
    "initial_inclination_rad": "initial_inclination_deg",
    "target_inclination_rad": "target_inclination_deg", "altitude_min_m": "altitude_min_km",
    "altitude_max_m": "altitude_max_km", "semi_major_axis_tol_m": "semi_major_axis_tol_km",
    "inclination_tol_rad": "inclination_tol_deg",
}


def make_params(config: dict, env_name: str = ENV_NAME) -> OrbitRaiseParams:
    """Validate user-unit options (naming the option on error) and build the params.

    Args:
        config: every key of ``OPTIONS`` (values as the user passed them).
        env_name: the env named in the messages (``OrbitRaise-v1`` shares these options).

    Raises:
        ValueError: naming the offending option.
    """
    def number(name: str, *, allow_none: bool = False) -> float | None:
        value = config[name]
        if value is None and allow_none:
            return None
        if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number) \
                or isinstance(value, np.complexfloating) or not math.isfinite(value):
            fail(env_name, name, "be a finite number", value)
        return float(value)

    def check(ok: bool, name: str, what: str) -> None:
        if not ok:
            fail(env_name, name, what, config[name])

    for name in ("j2", "drag"):
        check(isinstance(config[name], bool | np.bool_), name, "be a bool")
    vehicle = config["vehicle"]
    check(vehicle is None or isinstance(vehicle, LowThrustSmallsat), "vehicle",
          "be None or a LowThrustSmallsat")
    h_min, h_max = number("altitude_min_km"), number("altitude_max_km")
    check(100.0 <= h_min < h_max, "altitude_min_km",
          "lie in [100, altitude_max_km) km (the atmosphere table starts at 100 km)")
    check(h_max <= 1000.0, "altitude_max_km", "be at most 1000 km")
    for name in ("initial_altitude_km", "target_altitude_km"):
        check(h_min < number(name) < h_max, name, f"lie strictly inside the altitude band "
              f"(altitude_min_km, altitude_max_km) = ({h_min:g}, {h_max:g}) km")
    i0 = number("initial_inclination_deg")
    i1 = number("target_inclination_deg", allow_none=True)
    i1 = i0 if i1 is None else i1
    for name, value in (("initial_inclination_deg", i0), ("target_inclination_deg", i1)):
        check(0.0 <= value <= 180.0, name, "lie in [0, 180] deg")
    for name in ("raan_deg", "arg_latitude_deg"):
        number(name, allow_none=True)
    check(1.0 <= number("control_step_s") <= 86400.0, "control_step_s", "lie in [1, 86400] s")
    substeps = config["substeps"]
    check(isinstance(substeps, int | np.integer) and not isinstance(substeps, bool)
          and 1 <= substeps <= 10_000, "substeps", "be an integer in [1, 10000]")
    check(0.0 < number("semi_major_axis_tol_km") <= h_max - h_min, "semi_major_axis_tol_km",
          f"lie in (0, {h_max - h_min:g}] km (the band width)")
    check(0.0 < number("eccentricity_tol") < 1.0, "eccentricity_tol", "lie in (0, 1)")
    check(0.0 < number("inclination_tol_deg") <= 180.0, "inclination_tol_deg",
          "lie in (0, 180] deg")
    check(0.0 < number("time_limit_factor") <= 100.0, "time_limit_factor", "lie in (0, 100]")
    check(0.0 < number("shaping_gamma") <= 1.0, "shaping_gamma", "lie in (0, 1]")
    penalty = number("failure_penalty_h", allow_none=True)
    check(penalty is None or 0.0 <= penalty <= 1e6, "failure_penalty_h",
          "be None or in [0, 1e6] h")
    try:
        return OrbitRaiseParams(
            vehicle=vehicle if vehicle is not None else LowThrustSmallsat(),
            initial_altitude_m=number("initial_altitude_km") * 1e3,
            target_altitude_m=number("target_altitude_km") * 1e3,
            initial_inclination_rad=math.radians(i0), target_inclination_rad=math.radians(i1),
            altitude_min_m=h_min * 1e3, altitude_max_m=h_max * 1e3, j2=bool(config["j2"]),
            drag=bool(config["drag"]), control_step_s=number("control_step_s"),
            substeps=int(substeps), semi_major_axis_tol_m=number("semi_major_axis_tol_km") * 1e3,
            eccentricity_tol=number("eccentricity_tol"),
            inclination_tol_rad=math.radians(number("inclination_tol_deg")),
            time_limit_factor=number("time_limit_factor"),
            shaping_gamma=number("shaping_gamma"), failure_penalty_h=penalty)
    except InvalidParameter as err:
        if err.field == "target_inclination_rad":  # the propellant feasibility check
            raise ValueError(f"{env_name}: the task set by options 'initial_altitude_km', "
                             f"'target_altitude_km', 'initial_inclination_deg', "
                             f"'target_inclination_deg' and 'vehicle' is infeasible: {err}"
                             ) from err
        name = _USER_NAME.get(err.field, err.field)
        fail(env_name, name, err.requirement, config.get(name, err.value))

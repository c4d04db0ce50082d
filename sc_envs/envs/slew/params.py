"""Options of ``sc_envs/Slew-v0``: the validated ``SlewParams``, the validators of the
constructor and reset options, and the reaction-wheel vehicle check shared with
``MultiTargetPointing-v0``.

Every invalid value raises ``ValueError("Slew-v0: option '<name>' must ..., got <value>")``
(``sc_envs.envs._options.fail``). Beyond types and ranges, two checks tie options together:
the RK4 sub-step ``control_step_s / n_substeps`` must turn the body by at most 1 rad at the
fastest rate the wheels can hold (``_options.check_substep``), and a step's reward bound
must stay within ``_options.MAX_ABS_STEP_REWARD``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from sc_envs.dynamics.gyrostat import (
    N_WHEELS,
    GyrostatCoefficients,
    body_rate_bound_rad_s,
    gyrostat_coefficients,
    max_step_energy_J,
    wheel_rate_bound_rad_s,
)
from sc_envs.envs._options import (
    MAX_ABS_STEP_REWARD,
    MAX_SUBSTEPS,
    build_params,
    check_substep,
    fail,
    finite_vector3,
    is_finite_real,
    positive_int,
    real_fields,
    reset_options,
    unit_vector,
)
from sc_envs.spacecraft import AgileImager

__all__ = [
    "ENV_NAME",
    "RESET_OPTIONS",
    "SlewCoefficients",
    "SlewParams",
    "make_params",
    "parse_reset_options",
    "validate_angle_deg",
    "validate_axis",
    "validate_vehicle",
]

ENV_NAME = "Slew-v0"
#: Keys ``reset(options=...)`` accepts: a fixed target for one episode.
RESET_OPTIONS = ("axis", "angle_deg")

#: ``GyrostatCoefficients`` (the fields ``control_step`` reads) and the option numbers of
#: the observation and termination kernels: 1 / ρ_max [1/(N m s)], 1 / ω_bound per body
#: axis [s/rad], tan^2(θ_tol / 2) [-] and ω_tol^2 [rad^2/s^2].
SlewCoefficients = NamedTuple("SlewCoefficients", [
    *GyrostatCoefficients.__annotations__.items(), ("rho_max_inv", float),
    ("rate_scale_inv", tuple), ("tan2_half_attitude_tol", float), ("rate_tol2", float)])

# Real-valued options: (name, validity test, requirement for the error message).
_REAL_OPTIONS = (
    ("control_step_s", lambda v: 1e-3 <= v <= 3600.0, "be a step in [0.001, 3600] s"),
    ("attitude_tol_deg", lambda v: 0 < v < 180, "be in (0, 180) deg"),
    ("rate_tol_rad_s", lambda v: 0 < v <= 10.0, "be a rate in (0, 10] rad/s"),
    ("energy_weight_s_per_J", lambda v: 0 <= v <= 1e6, "be a weight in [0, 1e6] s/J"),
    ("max_target_angle_deg", lambda v: 0 < v <= 180, "be in (0, 180] deg"),
)


def validate_vehicle(env_name: str, vehicle) -> None:
    """``ValueError`` unless ``vehicle`` is an ``AgileImager`` with ``N_WHEELS`` wheels whose
    derived coefficients are finite: J^-1, 1 / (2 J_r), the largest ADCS energy of a
    control step n_r ρ_max² / J_r (``max_step_energy_J``) and the wheel-held body rate."""
    if not isinstance(vehicle, AgileImager) or vehicle.n_wheels != N_WHEELS:
        fail(env_name, "vehicle", f"be an AgileImager with {N_WHEELS} wheels", vehicle)
    with np.errstate(all="ignore"):
        derived = [*np.linalg.inv(vehicle.inertia_kg_m2).ravel(),
                   0.5 / vehicle.rotor_inertia_kg_m2, max_step_energy_J(vehicle),
                   body_rate_bound_rad_s(vehicle)]
    if not all(map(math.isfinite, derived)):
        fail(env_name, "vehicle", "be an AgileImager with finite J^-1, 1/J_r, rho_max^2/J_r "
             "and wheel-held body rate", vehicle)


def validate_axis(axis, option: str = "target_axis") -> tuple[float, float, float]:
    """Unit 3-vector from a user axis; ``ValueError`` naming ``option`` if not a nonzero
    finite 3-vector."""
    arr = finite_vector3(ENV_NAME, option, axis, "be a nonzero finite 3-vector", nonzero=True)
    return tuple(unit_vector(arr).tolist())


def validate_angle_deg(angle_deg, option: str = "target_angle_deg") -> float:
    """Angle in [-180, 180] deg from a user value; ``ValueError`` naming ``option`` otherwise."""
    if not is_finite_real(angle_deg) or abs(angle_deg) > 180.0:
        fail(ENV_NAME, option, "be a finite angle in [-180, 180] deg", angle_deg)
    return float(angle_deg)


@dataclass(frozen=True, eq=False)
class SlewParams:
    """Options of the slew environment, validated on construction.

    Attributes:
        vehicle: reaction-wheel spacecraft (default: Table 3.1 ``AgileImager``).
        control_step_s: Δt, zero-order-hold control step [s], in [0.001, 3600].
        n_substeps: RK4 sub-steps per control step, integer in [1, 10000], with the
            sub-step h = Δt / n_substeps turning the body by at most 1 rad at the fastest
            rate the wheels can hold, h ω_max <= 1 rad (``_options.check_substep``;
            ω_max = 0.256 rad/s for Table 3.1, so Δt <= 3.9 s per sub-step).
        attitude_tol_deg: success tolerance on the attitude error angle [deg], in (0, 180).
        rate_tol_rad_s: success tolerance on ||ω|| [rad/s], in (0, 10].
        energy_weight_s_per_J: w_E, price of ADCS energy in seconds of slew time [s/J], in
            [0, 1e6], and small enough that a step's reward bound Δt + w_E n_r ρ_max² / J_r
            stays within 1e30 s (``_options.MAX_ABS_STEP_REWARD``).
        max_target_angle_deg: random target angles are uniform in [0, this] [deg], (0, 180].
        target_axis: fixed target rotation axis (3,), or None for uniform on the sphere [-].
        target_angle_deg: fixed target rotation angle [deg], or None for random.
        coefficients: the ``SlewCoefficients`` of these options (derived).
    """

    vehicle: AgileImager = field(default_factory=AgileImager)
    control_step_s: float = 0.5
    n_substeps: int = 2
    attitude_tol_deg: float = 0.1
    rate_tol_rad_s: float = 1e-3
    energy_weight_s_per_J: float = 0.01
    max_target_angle_deg: float = 180.0
    target_axis: tuple[float, float, float] | None = None
    target_angle_deg: float | None = None
    coefficients: SlewCoefficients = field(init=False, repr=False)

    def __post_init__(self) -> None:
        validate_vehicle(ENV_NAME, self.vehicle)
        real_fields(ENV_NAME, self, _REAL_OPTIONS)
        n_substeps = positive_int(ENV_NAME, "n_substeps", self.n_substeps, MAX_SUBSTEPS)
        check_substep(ENV_NAME, "n_substeps", n_substeps, self.control_step_s / n_substeps,
                      body_rate_bound_rad_s(self.vehicle), "the vehicle's wheels",
                      "control_step_s / n_substeps")
        reward_bound = (self.control_step_s
                        + self.energy_weight_s_per_J * max_step_energy_J(self.vehicle))
        if not reward_bound <= MAX_ABS_STEP_REWARD:
            fail(ENV_NAME, "energy_weight_s_per_J", f"be small enough for rewards within "
                 f"{MAX_ABS_STEP_REWARD:g} s per step with this vehicle (bound "
                 f"{reward_bound:.3g} s)", self.energy_weight_s_per_J)
        if self.target_axis is not None:
            object.__setattr__(self, "target_axis", validate_axis(self.target_axis))
        if self.target_angle_deg is not None:
            object.__setattr__(self, "target_angle_deg", validate_angle_deg(self.target_angle_deg))
        object.__setattr__(self, "n_substeps", n_substeps)
        object.__setattr__(self, "coefficients", self._coefficients())

    def _coefficients(self) -> SlewCoefficients:
        gyrostat = gyrostat_coefficients(self.vehicle, self.control_step_s, self.n_substeps)
        return SlewCoefficients(
            *gyrostat,
            rho_max_inv=1.0 / gyrostat.rho_max,
            rate_scale_inv=tuple((1.0 / self.rate_bound_rad_s).tolist()),
            tan2_half_attitude_tol=math.tan(0.5 * math.radians(self.attitude_tol_deg)) ** 2,
            rate_tol2=float(self.rate_tol_rad_s) ** 2,
        )

    @property
    def rate_bound_rad_s(self) -> np.ndarray:
        """ω_bound per body axis [rad/s]: the largest |ω_i| the wheels can hold at zero total
        angular momentum, which the rest start and the torque-free dynamics keep
        (``gyrostat.wheel_rate_bound_rad_s``). Table 3.1: (0.256, 0.256, 0.139)."""
        return wheel_rate_bound_rad_s(self.vehicle)


def make_params(**options) -> SlewParams:
    """``SlewParams`` from keyword options; ``vehicle=None`` means the default vehicle.

    Raises:
        ValueError: naming an unknown option or an invalid value.
    """
    return build_params(SlewParams, ENV_NAME, options)


def parse_reset_options(options: dict | None) -> tuple:
    """(axis, angle_deg) from ``reset`` options, validated; None where not given."""
    options = reset_options(ENV_NAME, options, RESET_OPTIONS)
    axis = options.get("axis")
    angle_deg = options.get("angle_deg")
    if axis is not None:
        axis = validate_axis(axis, option="axis")
    if angle_deg is not None:
        angle_deg = validate_angle_deg(angle_deg, option="angle_deg")
    return axis, angle_deg

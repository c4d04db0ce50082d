"""Simulation core of ``sc_envs/Slew-v0``: parameters and pure transition, observation, reward
and termination functions of a rest-to-rest reaction-wheel slew (thesis Sec. 3.2, Table 3.1).

The functions act on *component sequences*: a state is 11 components and a torque command 4,
each component either a Python float (one environment, the fast path of ``SlewEnv``) or a
float64 array of shape (n,) (``SlewVectorEnv``). The same arithmetic runs on both, in the
same order, so a batched rollout equals the single-environment rollout bit for bit.

The integration, ``control_step``, is the float-level RK4 of the gyrostat (3.3) with wheel
saturation of ``gyrostat_core``, shared with ``MultiTargetPointing-v0`` (on one state it is
about 30 times faster than ``rk4_step`` of ``gyrostat_rhs``, whose numpy call overhead
would cap a single env near 1,000 steps/s).

The attitude is propagated as the error quaternion q_e = q_d^+ ⊗ q (2.65) relative to the
constant target q_d: it obeys the same kinematics q̇_e = 1/2 q_e ⊗ [ω; 0] (2.69), and the
gyrostat dynamics (3.3) do not depend on the inertial attitude (no external torque), so
(q_e, ω, ρ_r) is the full Markov state and the observation needs no quaternion product.

Notation:
    s = [q_e (4), ω (3), ρ_r (4)]   state; q_e scalar-last error quaternion [-], ω body rate
                                    [rad/s], ρ_r wheel momenta [N m s]
    τ_c, τ_r (4)                    commanded and applied wheel torques [N m]
    J, J^-1 (3x3), A_r (3x4), J_r   Table 3.1 vehicle (``AgileImager``)
    ρ_max, τ_max                    wheel momentum and torque limits [N m s], [N m]
    Δt, h = Δt / n_sub              control step and RK4 sub-step [s]
    w_E                             energy weight of the reward [s/J]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from sc_envs.dynamics import gyrostat as gyrostat_core
from sc_envs.dynamics.gyrostat import (
    ARRAY_OPS,
    MAX_SUBSTEPS,
    N_STATE,
    N_WHEELS,
    SCALAR_OPS,
    Ops,
    control_step,
    fail,
    is_finite_real,
)
from sc_envs.dynamics.quaternion import quat_conjugate
from sc_envs.envs._options import MAX_ABS_STEP_REWARD, unit_vector
from sc_envs.spacecraft import AgileImager

__all__ = [
    "ARRAY_OPS",
    "ENV_NAME",
    "N_OBS",
    "N_STATE",
    "N_WHEELS",
    "SCALAR_OPS",
    "SlewParams",
    "attitude_error_rad",
    "control_step",
    "initial_state",
    "is_at_goal",
    "make_params",
    "observation_components",
    "rate_norm_rad_s",
    "sample_target",
    "step_reward",
    "validate_angle_deg",
    "validate_axis",
]

#: Observation: q_e (4), ω / ω_bound (3), ρ_r / ρ_max (4).
N_OBS = 4 + 3 + N_WHEELS
ENV_NAME = "Slew-v0"
# The kernel's former name here; tests/sc_envs/envs/test_env_slew.py checks it against gyrostat_rhs.
_gyrostat_rates = gyrostat_core.gyrostat_rates


class _Coefficients(NamedTuple):
    """``GyrostatCoefficients`` (first 8 fields, read by ``control_step``) and the option
    numbers of the observation and termination kernels (row-major matrices)."""

    inertia: tuple  # J, 9 entries [kg m^2]
    inertia_inv: tuple  # J^-1, 9 entries [1/(kg m^2)]
    actuator: tuple  # A_r, 3 x 4 = 12 entries [-]
    rho_max: float  # [N m s]
    tau_max: float  # [N m]
    half_energy_per_rotor_inertia: float  # 1 / (2 J_r) [1/(kg m^2)]
    substep_s: float  # h [s]
    n_substeps: int
    rho_max_inv: float  # 1 / ρ_max [1/(N m s)]
    rate_scale_inv: tuple  # 1 / ω_bound per body axis [s/rad]
    tan2_half_attitude_tol: float  # tan^2(θ_tol / 2) [-]
    rate_tol2: float  # ω_tol^2 [rad^2/s^2]


# Real-valued options: (name, validity test, requirement for the error message).
_REAL_OPTIONS = (
    ("control_step_s", lambda v: 1e-3 <= v <= 3600.0, "a step in [0.001, 3600] s"),
    ("attitude_tol_deg", lambda v: 0 < v < 180, "in (0, 180) deg"),
    ("rate_tol_rad_s", lambda v: 0 < v <= 10.0, "a rate in (0, 10] rad/s"),
    ("energy_weight_s_per_J", lambda v: 0 <= v <= 1e6, "a weight in [0, 1e6] s/J"),
    ("max_target_angle_deg", lambda v: 0 < v <= 180, "in (0, 180] deg"),
)


def validate_axis(axis, option: str = "target_axis") -> tuple[float, float, float]:
    """Unit 3-vector from a user axis; ``ValueError`` naming ``option`` if not a nonzero
    finite 3-vector."""
    arr = gyrostat_core.validate_finite_vector3(ENV_NAME, option, axis,
                                                "a nonzero finite 3-vector", nonzero=True)
    return tuple(unit_vector(arr).tolist())


def validate_angle_deg(angle_deg, option: str = "target_angle_deg") -> float:
    """Angle in [-180, 180] deg from a user value; ``ValueError`` naming ``option`` otherwise."""
    if not is_finite_real(angle_deg) or abs(angle_deg) > 180.0:
        fail(ENV_NAME, option, "a finite angle in [-180, 180] deg", angle_deg)
    return float(angle_deg)


@dataclass(frozen=True, eq=False)
class SlewParams:
    """Options of the slew environment, validated on construction.

    Attributes:
        vehicle: reaction-wheel spacecraft (default: Table 3.1 ``AgileImager``).
        control_step_s: Δt, zero-order-hold control step [s], in [0.001, 3600].
        n_substeps: RK4 sub-steps per control step, integer in [1, 10000], with the
            sub-step h = Δt / n_substeps turning the body by at most 1 rad at the fastest
            rate the wheels can hold, h ω_max <= 1 rad (``gyrostat_core.validate_substep``;
            ω_max = 0.256 rad/s for Table 3.1, so Δt <= 3.9 s per sub-step).
        attitude_tol_deg: success tolerance on the attitude error angle [deg], in (0, 180).
        rate_tol_rad_s: success tolerance on ||ω|| [rad/s], in (0, 10].
        energy_weight_s_per_J: w_E, price of ADCS energy in seconds of slew time [s/J], in
            [0, 1e6], and small enough that a step's reward bound Δt + w_E n_r ρ_max² / J_r
            stays within 1e30 s (``validation.MAX_ABS_STEP_REWARD``).
        max_target_angle_deg: random target angles are uniform in [0, this] [deg], (0, 180].
        target_axis: fixed target rotation axis (3,), or None for uniform on the sphere [-].
        target_angle_deg: fixed target rotation angle [deg], or None for random.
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
    coefficients: _Coefficients = field(init=False, repr=False)

    def __post_init__(self) -> None:
        gyrostat_core.validate_vehicle(ENV_NAME, self.vehicle)
        gyrostat_core.validate_real_options(ENV_NAME, self, _REAL_OPTIONS)
        n_substeps = gyrostat_core.validate_positive_int(ENV_NAME, "n_substeps",
                                                         self.n_substeps, MAX_SUBSTEPS)
        gyrostat_core.validate_substep(
            ENV_NAME, "n_substeps", n_substeps, self.control_step_s / n_substeps,
            gyrostat_core.body_rate_bound_rad_s(self.vehicle), "the vehicle's wheels",
            "control_step_s / n_substeps")
        reward_bound = (self.control_step_s + self.energy_weight_s_per_J
                        * gyrostat_core.max_step_energy_J(self.vehicle))
        if not reward_bound <= MAX_ABS_STEP_REWARD:
            fail(ENV_NAME, "energy_weight_s_per_J", f"small enough for rewards within "
                 f"{MAX_ABS_STEP_REWARD:g} s per step with this vehicle (bound "
                 f"{reward_bound:.3g} s)", self.energy_weight_s_per_J)
        if self.target_axis is not None:
            object.__setattr__(self, "target_axis", validate_axis(self.target_axis))
        if self.target_angle_deg is not None:
            object.__setattr__(self, "target_angle_deg", validate_angle_deg(self.target_angle_deg))
        object.__setattr__(self, "n_substeps", n_substeps)
        object.__setattr__(self, "coefficients", self._coefficients())

    def _coefficients(self) -> _Coefficients:
        gyrostat = gyrostat_core.gyrostat_coefficients(self.vehicle, self.control_step_s,
                                                       self.n_substeps)
        return _Coefficients(
            **gyrostat._asdict(),
            rho_max_inv=1.0 / gyrostat.rho_max,
            rate_scale_inv=tuple((1.0 / self.rate_bound_rad_s).tolist()),
            tan2_half_attitude_tol=math.tan(0.5 * math.radians(self.attitude_tol_deg)) ** 2,
            rate_tol2=float(self.rate_tol_rad_s) ** 2,
        )

    @property
    def rate_bound_rad_s(self) -> np.ndarray:
        """ω_bound per body axis [rad/s]: the largest |ω_i| the wheels can hold at zero total
        angular momentum, which the rest start and the torque-free dynamics keep
        (``gyrostat_core.wheel_rate_bound_rad_s``). Table 3.1: (0.256, 0.256, 0.139)."""
        return gyrostat_core.wheel_rate_bound_rad_s(self.vehicle)


def make_params(**options) -> SlewParams:
    """``SlewParams`` from keyword options; ``vehicle=None`` means the default vehicle.

    Raises:
        ValueError: naming an unknown option or an invalid value.
    """
    if options.get("vehicle", 0) is None:
        del options["vehicle"]
    known = [name for name, f in SlewParams.__dataclass_fields__.items() if f.init]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"{ENV_NAME}: unknown option(s) {unknown}; known: {known}")
    return SlewParams(**options)


def sample_target(
    rng: np.random.Generator, params: SlewParams, axis=None, angle_deg=None
) -> tuple[np.ndarray, float]:
    """Target rotation from the identity: ``axis`` (else params.target_axis, else uniform on
    the sphere) and ``angle_deg`` (else params.target_angle_deg, else uniform in
    [0, max_target_angle_deg]). The generator is drawn axis first, then angle, only for
    what is not fixed.

    Returns:
        (unit axis (3,) [-], angle [deg]).
    """
    if axis is None:
        axis = params.target_axis
    if axis is None:
        draw = rng.standard_normal(3)
        axis = draw / np.linalg.norm(draw)
    axis = np.asarray(axis, dtype=np.float64)
    if angle_deg is None:
        angle_deg = params.target_angle_deg
    if angle_deg is None:
        angle_deg = rng.uniform(0.0, params.max_target_angle_deg)
    return axis, float(angle_deg)


def initial_state(target_quaternion) -> list[float]:
    """Rest-to-rest start (3.11): body at the identity attitude q^I, ω = 0, ρ_r = 0.

    Then q_e = q_d^+ ⊗ q^I = q_d^+ (2.64)-(2.65).

    Args:
        target_quaternion: q_d, shape (4,) [-].

    Returns:
        State components [q_e (4), ω (3), ρ_r (4)] as floats.
    """
    return [*quat_conjugate(target_quaternion).tolist(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def observation_components(state, c: _Coefficients, ops: Ops = SCALAR_OPS) -> list:
    """Observation before the float32 cast: [±q_e (4), ω / ω_bound (3), ρ_r / ρ_max (4)].

    The sign of q_e is fixed so that its scalar part is >= 0 (q and -q are one rotation,
    (2.59)); its vector part is then sin(θ/2) times the error axis. The scaled rates are
    clipped to [-1, 1] (only rounding can take them past it); the unit quaternion and
    ρ_r / ρ_max can exceed 1 by a few float64 ulps at most, which the float32 cast rounds
    back to 1.
    """
    q1, q2, q3, q4, w1, w2, w3, r1, r2, r3, r4 = state
    s1, s2, s3 = c.rate_scale_inv
    inv_rho = c.rho_max_inv
    sign = (q4 >= 0.0) * 2.0 - 1.0
    clip = ops.clip
    return [
        sign * q1, sign * q2, sign * q3, sign * q4,
        clip(w1 * s1, -1.0, 1.0), clip(w2 * s2, -1.0, 1.0), clip(w3 * s3, -1.0, 1.0),
        r1 * inv_rho, r2 * inv_rho, r3 * inv_rho, r4 * inv_rho,
    ]


def attitude_error_rad(state, ops: Ops = SCALAR_OPS):
    """Error angle θ = 2 atan2(||q_e,v||, |q_e,s|) in [0, π] [rad]."""
    q1, q2, q3, q4 = state[:4]
    return 2.0 * ops.atan2(ops.sqrt(q1 * q1 + q2 * q2 + q3 * q3), abs(q4))


def rate_norm_rad_s(state, ops: Ops = SCALAR_OPS):
    """||ω|| [rad/s]."""
    w1, w2, w3 = state[4:7]
    return ops.sqrt(w1 * w1 + w2 * w2 + w3 * w3)


def is_at_goal(state, c: _Coefficients):
    """Success test θ <= θ_tol and ||ω|| <= ω_tol, as tan^2(θ/2) q_s^2 >= ||q_v||^2 (no
    trigonometry, and invariant to the norm of q_e)."""
    q1, q2, q3, q4, w1, w2, w3 = state[:7]
    attitude_ok = (q1 * q1 + q2 * q2 + q3 * q3) <= c.tan2_half_attitude_tol * (q4 * q4)
    rate_ok = (w1 * w1 + w2 * w2 + w3 * w3) <= c.rate_tol2
    return attitude_ok & rate_ok


def step_reward(energy_J, control_step_s: float, energy_weight_s_per_J: float):
    """r = -(Δt + w_E E_step) [s]: the return is minus (elapsed time + w_E × ADCS energy)."""
    return -(control_step_s + energy_weight_s_per_J * energy_J)

"""Simulation core of ``sc_envs/Slew-v0``: parameters and pure transition, observation, reward
and termination functions of a rest-to-rest reaction-wheel slew (thesis Sec. 3.2, Table 3.1).

The functions act on *component sequences*: a state is 11 components and a torque command 4,
each component either a Python float (one environment, the fast path of ``SlewEnv``) or a
float64 array of shape (n,) (``SlewVectorEnv``). The same arithmetic runs on both, in the
same order, so a batched rollout equals the single-environment rollout bit for bit.

Why a specialised kernel: on one state, ``rk4_step`` of ``gyrostat_rhs`` cost 0.9 ms on the
2-core development machine (numpy call overhead dominates at size 11, e.g. ``np.cross``),
capping a single env near 1,000 steps/s; on floats a whole 2-sub-step control step costs
about 32 µs. ``tests/test_env_slew.py`` checks that ``_gyrostat_rates`` equals
``gyrostat_rhs`` and that ``control_step`` equals ``rk4`` of ``gyrostat_rhs`` to 1e-12.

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

from sc_envs.dynamics.quaternion import quat_conjugate
from sc_envs.spacecraft import AgileImager

__all__ = [
    "ARRAY_OPS",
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

N_WHEELS = 4
N_STATE = 4 + 3 + N_WHEELS
#: Observation: q_e (4), ω / ω_bound (3), ρ_r / ρ_max (4).
N_OBS = 4 + 3 + N_WHEELS
_ENV_NAME = "Slew-v0"


class _Ops(NamedTuple):
    """The few non-arithmetic operations, for floats or for arrays (same IEEE results)."""

    clip: object
    sqrt: object
    atan2: object


def _clip_float(x: float, low: float, high: float) -> float:
    return low if x < low else high if x > high else x


def _clip_array(x: np.ndarray, low: float, high: float) -> np.ndarray:
    return np.minimum(np.maximum(x, low), high)


SCALAR_OPS = _Ops(_clip_float, math.sqrt, math.atan2)
ARRAY_OPS = _Ops(_clip_array, np.sqrt, np.arctan2)


class _Coefficients(NamedTuple):
    """Flattened vehicle and option numbers read by the kernels (row-major matrices)."""

    inertia: tuple  # J, 9 entries [kg m^2]
    inertia_inv: tuple  # J^-1, 9 entries [1/(kg m^2)]
    actuator: tuple  # A_r, 3 x 4 = 12 entries [-]
    rho_max: float  # [N m s]
    rho_max_inv: float  # 1 / ρ_max [1/(N m s)]
    tau_max: float  # [N m]
    half_energy_per_rotor_inertia: float  # 1 / (2 J_r) [1/(kg m^2)]
    substep_s: float  # h [s]
    n_substeps: int
    rate_scale_inv: tuple  # 1 / ω_bound per body axis [s/rad]
    tan2_half_attitude_tol: float  # tan^2(θ_tol / 2) [-]
    rate_tol2: float  # ω_tol^2 [rad^2/s^2]


def _fail(option: str, requirement: str, value) -> None:
    raise ValueError(f"{_ENV_NAME}: option '{option}' must be {requirement}, got {value!r}")


def _finite_real(value) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, bool) and math.isfinite(value))


# Real-valued options: (name, validity test, requirement for the error message).
_REAL_OPTIONS = (
    ("control_step_s", lambda v: v > 0, "a positive finite step [s]"),
    ("attitude_tol_deg", lambda v: 0 < v < 180, "in (0, 180) deg"),
    ("rate_tol_rad_s", lambda v: v > 0, "a positive finite rate [rad/s]"),
    ("energy_weight_s_per_J", lambda v: v >= 0, "a non-negative finite weight [s/J]"),
    ("max_target_angle_deg", lambda v: 0 < v <= 180, "in (0, 180] deg"),
)


def validate_axis(axis, option: str = "target_axis") -> tuple[float, float, float]:
    """Unit 3-vector from a user axis; ``ValueError`` naming ``option`` if not a nonzero
    finite 3-vector."""
    try:
        arr = np.asarray(axis, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)) or not arr.any():
        _fail(option, "a nonzero finite 3-vector", axis)
    return tuple((arr / np.linalg.norm(arr)).tolist())


def validate_angle_deg(angle_deg, option: str = "target_angle_deg") -> float:
    """Angle in [-180, 180] deg from a user value; ``ValueError`` naming ``option`` otherwise."""
    if not _finite_real(angle_deg) or abs(angle_deg) > 180.0:
        _fail(option, "a finite angle in [-180, 180] deg", angle_deg)
    return float(angle_deg)


@dataclass(frozen=True, eq=False)
class SlewParams:
    """Options of the slew environment, validated on construction.

    Attributes:
        vehicle: reaction-wheel spacecraft (default: Table 3.1 ``AgileImager``).
        control_step_s: Δt, zero-order-hold control step [s], > 0.
        n_substeps: RK4 sub-steps per control step, integer >= 1.
        attitude_tol_deg: success tolerance on the attitude error angle [deg], in (0, 180).
        rate_tol_rad_s: success tolerance on ||ω|| [rad/s], > 0.
        energy_weight_s_per_J: w_E, price of ADCS energy in seconds of slew time [s/J], >= 0.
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
        if not isinstance(self.vehicle, AgileImager):
            _fail("vehicle", "an AgileImager", self.vehicle)
        if self.vehicle.n_wheels != N_WHEELS:
            _fail("vehicle", f"a vehicle with {N_WHEELS} wheels", self.vehicle.n_wheels)
        for name, is_valid, requirement in _REAL_OPTIONS:
            value = getattr(self, name)
            if not (_finite_real(value) and is_valid(value)):
                _fail(name, requirement, value)
            object.__setattr__(self, name, float(value))
        if isinstance(self.n_substeps, bool) or not (
            isinstance(self.n_substeps, (int, np.integer)) and self.n_substeps >= 1
        ):
            _fail("n_substeps", "an integer >= 1", self.n_substeps)
        if self.target_axis is not None:
            object.__setattr__(self, "target_axis", validate_axis(self.target_axis))
        if self.target_angle_deg is not None:
            object.__setattr__(self, "target_angle_deg", validate_angle_deg(self.target_angle_deg))
        object.__setattr__(self, "n_substeps", int(self.n_substeps))
        object.__setattr__(self, "coefficients", self._coefficients())

    def _coefficients(self) -> _Coefficients:
        v = self.vehicle
        inertia = np.asarray(v.inertia_kg_m2, dtype=np.float64)
        inertia_inv = np.linalg.inv(inertia)
        actuator = np.asarray(v.actuator_jacobian, dtype=np.float64)
        return _Coefficients(
            inertia=tuple(inertia.ravel().tolist()),
            inertia_inv=tuple(inertia_inv.ravel().tolist()),
            actuator=tuple(actuator.ravel().tolist()),
            rho_max=float(v.wheel_momentum_max_Nms),
            rho_max_inv=1.0 / float(v.wheel_momentum_max_Nms),
            tau_max=float(v.wheel_torque_max_Nm),
            half_energy_per_rotor_inertia=0.5 / float(v.rotor_inertia_kg_m2),
            substep_s=float(self.control_step_s) / self.n_substeps,
            n_substeps=self.n_substeps,
            rate_scale_inv=tuple((1.0 / self.rate_bound_rad_s).tolist()),
            tan2_half_attitude_tol=math.tan(0.5 * math.radians(self.attitude_tol_deg)) ** 2,
            rate_tol2=float(self.rate_tol_rad_s) ** 2,
        )

    @property
    def rate_bound_rad_s(self) -> np.ndarray:
        """ω_bound per body axis [rad/s]: the largest |ω_i| the wheels can hold at zero total
        angular momentum (rest start, no external torque, so J ω = -A_r ρ_r with
        |ρ_ri| <= ρ_max): ρ_max ||row_i(J^-1 A_r)||_1. Table 3.1: (0.256, 0.256, 0.139)."""
        v = self.vehicle
        inv_actuator = np.linalg.solve(v.inertia_kg_m2, v.actuator_jacobian)
        return v.wheel_momentum_max_Nms * np.abs(inv_actuator).sum(axis=1)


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
        raise ValueError(f"{_ENV_NAME}: unknown option(s) {unknown}; known: {known}")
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


def _gyrostat_rates(y, k, f, hw, tb, j, ji):
    """(q̇, ω̇) of (3.3) at the RK4 stage state y + f k, in components (floats or arrays).

    ρ̇_r = τ_r is integrated exactly by the caller, which passes hw = A_r ρ_r [N m s] at the
    stage time and tb = A_r τ_r [N m]; j, ji = J, J^-1 row-major; y, k: 7 components
    [q (4), ω (3)]; f [s].
    """
    q1 = y[0] + f * k[0]
    q2 = y[1] + f * k[1]
    q3 = y[2] + f * k[2]
    q4 = y[3] + f * k[3]
    w1 = y[4] + f * k[4]
    w2 = y[5] + f * k[5]
    w3 = y[6] + f * k[6]
    h1 = j[0] * w1 + j[1] * w2 + j[2] * w3 + hw[0]
    h2 = j[3] * w1 + j[4] * w2 + j[5] * w3 + hw[1]
    h3 = j[6] * w1 + j[7] * w2 + j[8] * w3 + hw[2]
    # ω × (J ω + A_r ρ_r) + A_r τ_r; J ω̇ is minus this (3.6).
    g1 = w2 * h3 - w3 * h2 + tb[0]
    g2 = w3 * h1 - w1 * h3 + tb[1]
    g3 = w1 * h2 - w2 * h1 + tb[2]
    return (
        0.5 * (q4 * w1 + q2 * w3 - q3 * w2),
        0.5 * (q4 * w2 + q3 * w1 - q1 * w3),
        0.5 * (q4 * w3 + q1 * w2 - q2 * w1),
        -0.5 * (q1 * w1 + q2 * w2 + q3 * w3),
        -(ji[0] * g1 + ji[1] * g2 + ji[2] * g3),
        -(ji[3] * g1 + ji[4] * g2 + ji[5] * g3),
        -(ji[6] * g1 + ji[7] * g2 + ji[8] * g3),
    )


def _actuate(a, v):
    """A_r v for 4 wheel components v (A_r row-major, 12 entries)."""
    v1, v2, v3, v4 = v
    return (a[0] * v1 + a[1] * v2 + a[2] * v3 + a[3] * v4,
            a[4] * v1 + a[5] * v2 + a[6] * v3 + a[7] * v4,
            a[8] * v1 + a[9] * v2 + a[10] * v3 + a[11] * v4)


def control_step(state, torque_cmd, c: _Coefficients, ops: _Ops = SCALAR_OPS):
    """Advance the state by one control step Δt with the commanded wheel torques held (ZOH).

    Wheel saturation rule, applied per RK4 sub-step: a wheel cannot be driven past ρ_max, so
    its momentum at the end of the sub-step is ρ_r' = clip(ρ_r + h τ_c, -ρ_max, ρ_max) and
    the torque it applies over the sub-step is τ_r = (ρ_r' - ρ_r) / h. A wheel at +ρ_max thus
    accepts only τ_c <= 0 (and symmetrically), and a saturated wheel sits exactly at ±ρ_max.
    As ρ̇_r = τ_r is constant over a sub-step, RK4 integrates ρ_r exactly; q_e and ω follow
    RK4 of (3.3) with that τ_r. The quaternion is renormalised once per control step (the
    exact flow stays on the unit sphere).

    The ADCS energy (B.38)-(B.39) is integrated exactly: with τ_c held, each ρ_ri moves
    monotonically, so ∫ |τ_ri ρ_ri| / J_r dt is the total variation of the wheel energy
    ρ_ri^2 / (2 J_r) over the step: |ρ1^2 - ρ0^2| if ρ_ri keeps its sign, ρ0^2 + ρ1^2 if it
    crosses zero (no regeneration), all over 2 J_r.

    Args:
        state: 11 components [q_e, ω, ρ_r] (floats or (n,) arrays) [-, rad/s, N m s].
        torque_cmd: 4 commanded torques τ_c, |τ_c| <= τ_max [N m].
        c: ``SlewParams.coefficients``.
        ops: ``SCALAR_OPS`` for floats, ``ARRAY_OPS`` for arrays.

    Returns:
        (next state components (list of 11), ADCS energy over the step [J]).
    """
    clip = ops.clip
    h, rho_max, a = c.substep_s, c.rho_max, c.actuator
    j, ji = c.inertia, c.inertia_inv
    half, sixth, inv_h = 0.5 * h, h / 6.0, 1.0 / h
    t1, t2, t3, t4 = torque_cmd
    y = state[:7]
    rho_start = rho = state[7:]
    hw = _actuate(a, rho)
    for _ in range(c.n_substeps):
        r1, r2, r3, r4 = rho
        rho = (clip(r1 + h * t1, -rho_max, rho_max), clip(r2 + h * t2, -rho_max, rho_max),
               clip(r3 + h * t3, -rho_max, rho_max), clip(r4 + h * t4, -rho_max, rho_max))
        hw_end = _actuate(a, rho)
        # A_r ρ_r is linear in time over the sub-step: its mid value and slope A_r τ_r.
        hw_mid = (0.5 * (hw[0] + hw_end[0]), 0.5 * (hw[1] + hw_end[1]),
                  0.5 * (hw[2] + hw_end[2]))
        tb = ((hw_end[0] - hw[0]) * inv_h, (hw_end[1] - hw[1]) * inv_h,
              (hw_end[2] - hw[2]) * inv_h)
        k1 = _gyrostat_rates(y, y, 0.0, hw, tb, j, ji)
        k2 = _gyrostat_rates(y, k1, half, hw_mid, tb, j, ji)
        k3 = _gyrostat_rates(y, k2, half, hw_mid, tb, j, ji)
        k4 = _gyrostat_rates(y, k3, h, hw_end, tb, j, ji)
        y = [s + sixth * (d1 + 2.0 * (d2 + d3) + d4)
             for s, d1, d2, d3, d4 in zip(y, k1, k2, k3, k4)]
        hw = hw_end
    energy = 0.0
    for r0, r1 in zip(rho_start, rho):
        e0, e1 = r0 * r0, r1 * r1
        energy = energy + (e0 + e1 - (r0 * r1 >= 0.0) * (e0 + e1 - abs(e1 - e0)))
    q1, q2, q3, q4 = y[:4]
    inv_norm = 1.0 / ops.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
    return ([q1 * inv_norm, q2 * inv_norm, q3 * inv_norm, q4 * inv_norm, *y[4:], *rho],
            energy * c.half_energy_per_rotor_inertia)


def observation_components(state, c: _Coefficients, ops: _Ops = SCALAR_OPS) -> list:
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


def attitude_error_rad(state, ops: _Ops = SCALAR_OPS):
    """Error angle θ = 2 atan2(||q_e,v||, |q_e,s|) in [0, π] [rad]."""
    q1, q2, q3, q4 = state[:4]
    return 2.0 * ops.atan2(ops.sqrt(q1 * q1 + q2 * q2 + q3 * q3), abs(q4))


def rate_norm_rad_s(state, ops: _Ops = SCALAR_OPS):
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

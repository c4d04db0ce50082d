"""Simulation core of ``sc_envs/Slew-v0``: the pure transition, observation, reward and
termination functions of a rest-to-rest reaction-wheel slew (thesis Sec. 3.2, Table 3.1).
They take validated values: the options and their checks live in ``slew.params``
(``SlewParams``, whose ``coefficients`` these functions read).

The functions act on *component sequences*: a state is 11 components and a torque command 4,
each component either a Python float (one environment, the fast path of ``SlewEnv``) or a
float64 array of shape (n,) (``SlewVectorEnv``). The same arithmetic runs on both, in the
same order, so a batched rollout equals the single-environment rollout bit for bit.

The integration, ``control_step``, is the float-level RK4 of the gyrostat (3.3) with wheel
saturation of ``sc_envs.dynamics.gyrostat`` (the scalar form of the model), shared with
``MultiTargetPointing-v0`` (on one state it is about 30 times faster than ``rk4_step`` of
the batched ``gyrostat_rhs``, whose numpy call overhead would cap a single env near 1,000
steps/s).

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

import numpy as np

from sc_envs.dynamics.gyrostat import (
    ARRAY_OPS,
    N_STATE,
    N_WHEELS,
    SCALAR_OPS,
    Ops,
    control_step,
)
from sc_envs.dynamics.quaternion import quat_conjugate
from sc_envs.envs.slew.params import SlewCoefficients, SlewParams

__all__ = [
    "ARRAY_OPS",
    "N_OBS",
    "N_STATE",
    "N_WHEELS",
    "SCALAR_OPS",
    "attitude_error_rad",
    "control_step",
    "initial_state",
    "is_at_goal",
    "observation_components",
    "rate_norm_rad_s",
    "sample_target",
    "step_reward",
]

#: Observation: q_e (4), ω / ω_bound (3), ρ_r / ρ_max (4).
N_OBS = 4 + 3 + N_WHEELS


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


def observation_components(state, c: SlewCoefficients, ops: Ops = SCALAR_OPS) -> list:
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


def is_at_goal(state, c: SlewCoefficients):
    """Success test θ <= θ_tol and ||ω|| <= ω_tol, as tan^2(θ/2) q_s^2 >= ||q_v||^2 (no
    trigonometry, and invariant to the norm of q_e)."""
    q1, q2, q3, q4, w1, w2, w3 = state[:7]
    attitude_ok = (q1 * q1 + q2 * q2 + q3 * q3) <= c.tan2_half_attitude_tol * (q4 * q4)
    rate_ok = (w1 * w1 + w2 * w2 + w3 * w3) <= c.rate_tol2
    return attitude_ok & rate_ok


def step_reward(energy_J, control_step_s: float, energy_weight_s_per_J: float):
    """r = -(Δt + w_E E_step) [s]: the return is minus (elapsed time + w_E × ADCS energy)."""
    return -(control_step_s + energy_weight_s_per_J * energy_J)

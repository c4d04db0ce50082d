"""Options of ``sc_envs/MultiTargetPointing-v0``: the validated ``PointingParams`` and the
validators of the constructor and reset options; ``MultiTargetPointingV1Params`` adds the
options of ``sc_envs/MultiTargetPointing-v1`` (its messages name that id).

Every invalid value raises ``ValueError("MultiTargetPointing-v0: option '<name>' must ...,
got <value>")`` (``sc_envs.envs._options.fail``; the vehicle check is Slew-v0's,
``slew.params.validate_vehicle``). Beyond types and ranges, two checks tie options together:

- the RK4 sub-step h = 1 s / ``n_substeps`` must turn the body by at most 1 rad at the
  fastest rate the episode can reach (``sc_envs.dynamics.gyrostat.body_rate_bound_rad_s``:
  the wheels' momentum through the simulated inertia, plus the disturbance torque
  accumulated over the 600 s window), so that the integration stays an integration;
- the per-step reward must stay within ``_options.MAX_ABS_STEP_REWARD`` (weights ``gamma``
  and ``rho``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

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
    bounded_int,
    build_params,
    check_substep,
    fail,
    finite_vector3,
    is_finite_real,
    positive_int,
    real_fields,
    reset_options,
)
from sc_envs.envs.slew.params import validate_vehicle
from sc_envs.scenarios.earth_observation import PassGeometry
from sc_envs.spacecraft import THESIS_MISMATCH_INERTIA_KG_M2, AgileImager

__all__ = [
    "CONTROL_STEP_S",
    "ENV_NAME",
    "ENV_NAME_V1",
    "MAX_OBSERVED_TARGETS",
    "RESET_OPTIONS",
    "WINDOW_S",
    "MultiTargetPointingV1Params",
    "PointingParams",
    "make_params",
    "make_v1_params",
    "parse_reset_options",
    "validate_attitude_error_deg",
    "validate_task",
]

ENV_NAME = "MultiTargetPointing-v0"
ENV_NAME_V1 = "MultiTargetPointing-v1"
#: Upper bound of v1's ``observed_targets`` (K).
MAX_OBSERVED_TARGETS = 32
#: Control step = schedule node step (1 s, the thesis' K = 601 nodes over 600 s) [s].
CONTROL_STEP_S = PassGeometry().node_step_s
#: The pass window t_f, the same for the default and the random tasks [s].
WINDOW_S = PassGeometry().window_s
#: Keys ``reset(options=...)`` accepts, over the constructor's values for one episode.
RESET_OPTIONS = ("task", "initial_attitude_error_deg")
_GAMMA_ON = ("attitude", "rate")
_TASKS = ("default", "random")


def validate_task(value, option: str = "task", env_name: str = ENV_NAME) -> str:
    """``value`` if it is one of "default", "random"."""
    if not (isinstance(value, str) and value in _TASKS):
        fail(env_name, option, f"be one of {_TASKS}", value)
    return str(value)


def validate_attitude_error_deg(value, option: str = "initial_attitude_error_deg",
                                env_name: str = ENV_NAME) -> float:
    """``value`` as a float if it is a finite angle in [0, 180] deg."""
    if not (is_finite_real(value) and 0.0 <= value <= 180.0):
        fail(env_name, option, "be a finite angle in [0, 180] deg", value)
    return float(value)


_REAL_OPTIONS = (  # (name, validity test, requirement for the error message)
    ("gamma", lambda v: 1e-12 <= v <= 1e12, "be a weight in [1e-12, 1e12]"),
    ("rho", lambda v: 0 <= v <= 1e12, "be a weight in [0, 1e12]"),
    ("hit_tolerance", lambda v: 0 < v < math.sqrt(2.0), "be in (0, sqrt 2) (a bound on e_q)"),
    ("disturbance_torque_random_Nm", lambda v: v >= 0, "be a non-negative torque [N m]"),
)


@dataclass(frozen=True, eq=False)
class PointingParams:
    """Options of the multi-target pointing environment, validated on construction.

    Attributes:
        vehicle: nominal vehicle, what a planner believes (default Table 3.1).
        task: "default" (the thesis-like schedule of the default pass) or "random"
            (``random_task`` of the env's generator at each reset).
        n_substeps: RK4 sub-steps per 1 s control step, integer in [1, 10000] (3: quaternion
            within 3e-7 of ``solve_ivp`` over 600 s of near-rate-limit slews with a
            disturbance; 2 gives 1.3e-6), and enough that a sub-step turns the body by at
            most 1 rad at the fastest rate the episode can reach (module docstring).
        initial_attitude_error_deg: angle of a random rotation (uniform axis) applied to the
            nadir start attitude [deg], in [0, 180].
        inertia_mismatch: None (truth = nominal), "thesis" (J̃ of (3.33)) or a relative size
            ε in [0, λ_min(J)/λ_max(J)): each reset draws J̃ = J + ε ||J||_2 S with S
            symmetric, ||S||_2 = 1 (so ||J̃ - J||_2 = ε ||J||_2 and J̃ stays positive-definite).
        disturbance_torque_Nm: constant body-frame disturbance (3,) [N m], or None.
        disturbance_torque_random_Nm: magnitude of a random constant body torque (uniform
            direction) drawn at each reset and added to the constant one [N m], >= 0.
        gamma, rho: γ and ρ of (3.14) (Table 3.2: 1e5, 1) [-]; γ in [1e-12, 1e12], ρ in
            [0, 1e12].
        gamma_on: "attitude" (w_q = γ, w_ω = 1) or "rate" (w_q = 1, w_ω = γ, literal (3.14)).
        hit_tolerance: an observation is a hit when e_q <= this [-] (0.01 ≈ 1.15 deg).
    """

    vehicle: AgileImager = field(default_factory=AgileImager)
    task: str = "default"
    n_substeps: int = 3
    initial_attitude_error_deg: float = 0.0
    inertia_mismatch: str | float | None = None
    disturbance_torque_Nm: tuple[float, float, float] | None = None
    disturbance_torque_random_Nm: float = 0.0
    gamma: float = 1e5
    rho: float = 1.0
    gamma_on: str = "attitude"
    hit_tolerance: float = 0.01
    #: The env id's name in option errors (``MultiTargetPointingV1Params`` has its own).
    env_name = ENV_NAME

    def __post_init__(self) -> None:
        name = self.env_name
        validate_vehicle(name, self.vehicle)
        validate_task(self.task, env_name=name)
        object.__setattr__(self, "n_substeps", positive_int(
            name, "n_substeps", self.n_substeps, MAX_SUBSTEPS))
        object.__setattr__(self, "initial_attitude_error_deg",
                           validate_attitude_error_deg(self.initial_attitude_error_deg,
                                                       env_name=name))
        real_fields(name, self, _REAL_OPTIONS)
        if not (isinstance(self.gamma_on, str) and self.gamma_on in _GAMMA_ON):
            fail(name, "gamma_on", f"be one of {_GAMMA_ON}", self.gamma_on)
        mismatch = self.inertia_mismatch
        if mismatch is not None and not (isinstance(mismatch, str) and mismatch == "thesis"):
            if not (is_finite_real(mismatch) and 0.0 <= mismatch < self.max_inertia_mismatch):
                fail(name, "inertia_mismatch", f"be None, 'thesis' or a relative size in "
                     f"[0, {self.max_inertia_mismatch:.4f})", mismatch)
            object.__setattr__(self, "inertia_mismatch", float(mismatch))
        if self.disturbance_torque_Nm is not None:
            torque = finite_vector3(name, "disturbance_torque_Nm", self.disturbance_torque_Nm,
                                    "be None or a finite 3-vector [N m]")
            object.__setattr__(self, "disturbance_torque_Nm", tuple(torque.tolist()))
        self._check_torque_unit()
        sources = ["the vehicle's wheels"]
        if self.inertia_mismatch is not None:
            sources.append(f"inertia_mismatch={self.inertia_mismatch!r}")
        if self.has_disturbance:
            sources.append(f"the disturbance (options 'disturbance_torque_Nm', "
                           f"'disturbance_torque_random_Nm': up to "
                           f"{self.disturbance_bound_Nm:.3g} N m) over the {WINDOW_S:g} s "
                           f"window")
        check_substep(name, "n_substeps", self.n_substeps, CONTROL_STEP_S / self.n_substeps,
                      self.body_rate_bound_rad_s, ", ".join(sources),
                      f"{CONTROL_STEP_S:g} s / n_substeps")
        self._check_reward_bound()

    def _check_torque_unit(self) -> None:
        name = self.env_name
        ratio = self.vehicle.wheel_torque_max_Nm / self.torque_unit_Nm
        unit = self.torque_unit_Nm
        if not (math.isfinite(ratio * ratio) and unit * unit > 0.0):
            fail(name, "vehicle", "be an AgileImager whose mass gives a usable torque unit "
                 "τ_r0 = m 1 m²/s² (2.90)", self.vehicle)

    def step_reward_bound(self) -> float:
        """|r| <= 2 (√2 + (w_ω / w_q) ω_max) + (ρ / w_q) Δt n_r (τ_max / τ_r0)² per step (the
        first step also pays node 0)."""
        w_q, w_w = self.weights
        ratio = self.vehicle.wheel_torque_max_Nm / self.torque_unit_Nm
        return (2.0 * (math.sqrt(2.0) + w_w / w_q * self.body_rate_bound_rad_s)
                + self.rho / w_q * CONTROL_STEP_S * N_WHEELS * ratio * ratio)

    def _check_reward_bound(self) -> None:
        """Refuse weights whose ``step_reward_bound`` exceeds ``MAX_ABS_STEP_REWARD``."""
        name, bound = self.env_name, self.step_reward_bound()
        if not bound <= MAX_ABS_STEP_REWARD:
            fail(name, "gamma", f"be, with 'rho' and 'gamma_on', such that rewards stay within "
                 f"{MAX_ABS_STEP_REWARD:g} per step (bound {bound:.3g})", self.gamma)

    @property
    def control_step_s(self) -> float:
        """Control step: the torque is held over one node step of the pass [s]."""
        return CONTROL_STEP_S

    @property
    def max_inertia_mismatch(self) -> float:
        """Largest relative inertia perturbation that cannot lose definiteness [-]."""
        eig = np.linalg.eigvalsh(self.vehicle.inertia_kg_m2)
        return float(eig[0] / eig[-1])

    @property
    def has_disturbance(self) -> bool:
        return self.disturbance_torque_Nm is not None or self.disturbance_torque_random_Nm > 0

    @property
    def disturbance_bound_Nm(self) -> float:
        """Largest ||τ_ext|| an episode can draw [N m]."""
        constant = self.disturbance_torque_Nm
        norm = 0.0
        if constant is not None and any(constant):
            scale = max(map(abs, constant))  # no overflow of the squares
            norm = scale * math.sqrt(sum((c / scale) ** 2 for c in constant))
        return norm + self.disturbance_torque_random_Nm

    @functools.cached_property
    def body_rate_bound_rad_s(self) -> float:
        """Upper bound on ||ω|| over the window of any episode [rad/s]
        (``gyrostat.body_rate_bound_rad_s`` of the simulated inertia: nominal, J̃ of
        (3.33), or for a random mismatch ε the Weyl bound λ_min(J̃) >= λ_min(J) - ε ||J||_2)."""
        vehicle, mismatch = self.vehicle, self.inertia_mismatch
        kwargs = {"torque_ext_Nm": self.disturbance_bound_Nm, "horizon_s": WINDOW_S}
        if mismatch == "thesis":
            return body_rate_bound_rad_s(vehicle, THESIS_MISMATCH_INERTIA_KG_M2,
                                                       **kwargs)
        if isinstance(mismatch, float) and mismatch > 0:
            eig = np.linalg.eigvalsh(vehicle.inertia_kg_m2)
            return body_rate_bound_rad_s(
                vehicle, inertia_min_eig_kg_m2=float(eig[0] - mismatch * eig[-1]), **kwargs)
        return body_rate_bound_rad_s(vehicle, **kwargs)

    @property
    def weights(self) -> tuple[float, float]:
        """(w_q, w_ω) of the attitude and rate terms of (3.14)."""
        return (self.gamma, 1.0) if self.gamma_on == "attitude" else (1.0, self.gamma)

    @property
    def torque_unit_Nm(self) -> float:
        """τ_r0 = m r_0² / s_0² of (2.90), r_0 = 1 m, s_0 = 1 s [N m]."""
        return float(self.vehicle.mass_kg)

    def coefficients(self, vehicle: AgileImager | None = None) -> GyrostatCoefficients:
        """Integration coefficients of ``vehicle`` (default: the nominal one) for the 1 s
        control step of ``n_substeps`` RK4 sub-steps."""
        return gyrostat_coefficients(vehicle or self.vehicle, CONTROL_STEP_S,
                                                   self.n_substeps)

    @functools.cached_property
    def rate_bound_rad_s(self) -> np.ndarray:
        """Observation scale of ω per axis, as in Slew-v0: ρ_max ||row_i(J^-1 A_r)||_1 of the
        nominal vehicle (0.256, 0.256, 0.139) rad/s [rad/s]."""
        return wheel_rate_bound_rad_s(self.vehicle)


def make_params(**options) -> PointingParams:
    """``PointingParams`` from keyword options; ``vehicle=None`` means the default vehicle.

    Raises:
        ValueError: naming an unknown option or an invalid value.
    """
    return build_params(PointingParams, ENV_NAME, options)


def parse_reset_options(options: dict | None, params: PointingParams) -> tuple[str, float]:
    """(task, initial attitude error [deg]) from ``reset`` options over the constructor's."""
    name = params.env_name
    options = reset_options(name, options, RESET_OPTIONS)
    task = validate_task(options.get("task", params.task), env_name=name)
    error_deg = validate_attitude_error_deg(
        options.get("initial_attitude_error_deg", params.initial_attitude_error_deg),
        env_name=name)
    return task, error_deg


@dataclass(frozen=True, eq=False)
class MultiTargetPointingV1Params(PointingParams):
    """Options of ``sc_envs/MultiTargetPointing-v1``: every ``PointingParams`` field, plus

    Attributes:
        observed_targets: K, how many scheduled observations ahead the observation shows,
            integer in [1, ``MAX_OBSERVED_TARGETS``] (default 4: inside a region the
            observations come 2-5 s apart, so four cover the next 8-20 s of the sweep).
        energy_weight_per_J: w_E, the reward's cost per joule of ADCS energy (3.28), (B.39)
            [per J], in [0, 1e6] (default 1e-3: the planner's 196 J of the default pass cost
            0.2, two targets missed by the 0.01 tolerance cost 0.02; 0 gives v0's reward).
    """

    observed_targets: int = 4
    energy_weight_per_J: float = 1e-3
    env_name = ENV_NAME_V1

    def __post_init__(self) -> None:
        object.__setattr__(self, "observed_targets", bounded_int(
            self.env_name, "observed_targets", self.observed_targets, 1, MAX_OBSERVED_TARGETS))
        weight = self.energy_weight_per_J
        if not (is_finite_real(weight) and 0.0 <= weight <= 1e6):
            fail(self.env_name, "energy_weight_per_J", "be a weight in [0, 1e6] per J", weight)
        object.__setattr__(self, "energy_weight_per_J", float(weight))
        super().__post_init__()

    def step_reward_bound(self) -> float:
        """``PointingParams.step_reward_bound`` plus w_E times the largest step energy
        (``gyrostat.max_step_energy_J``)."""
        return (super().step_reward_bound()
                + self.energy_weight_per_J * max_step_energy_J(self.vehicle))


def make_v1_params(**options) -> MultiTargetPointingV1Params:
    """``MultiTargetPointingV1Params`` from keyword options (as ``make_params``)."""
    return build_params(MultiTargetPointingV1Params, ENV_NAME_V1, options)

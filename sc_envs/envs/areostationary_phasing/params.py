"""Parameters of the areostationary phasing task (thesis Sec. 6.5-6.6), their validation, the
Sec. 6.5 initial-condition sampler and the checks of user-given states and moon angles.

Every bad value raises ``ValueError`` naming the field and the value
(``sc_envs.envs._options.InvalidParameter``: ``AreostationaryParams.<field> must ...``).
Beyond signs and finiteness, the checks keep the model well posed, each where the thesis is silent:

* the RK4 sub-step h/n_substeps is at most 1/25 of the areostationary period (0.25 rad of
  orbit; RK4's relative error per step is then ~1e-6, and far longer steps make the
  integration unstable and the state non-finite);
* the radius band keeps every satellite above Mars' surface and, with the moons, clear of
  Phobos' and Deimos' orbits (the point-mass force (6.32) is singular at a moon);
* initial and reset states lie inside the band and the observation envelope
  (|v| <= state_bound radial_speed_scale_m_s, |ω - ω_d| <= state_bound rate_scale_rad_s),
  angles within ±1e6 rad (float64 keeps link angles to 1e-10 rad there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sc_envs.constants import (
    MU_MARS_M3_S2,
    R_AREOSTATIONARY_M,
    R_DEIMOS_ORBIT_M,
    R_MARS_M,
    R_PHOBOS_ORBIT_M,
    SOL_S,
)
from sc_envs.dynamics.planar import chain_incidence_matrix
from sc_envs.envs._options import InvalidParameter
from sc_envs.spacecraft import AreostationarySmallsat

__all__ = [
    "MAX_ABS_ANGLE_RAD",
    "MAX_STEP_FRACTION_OF_PERIOD",
    "AreostationaryParams",
    "as_real_array",
    "sample_initial_conditions",
    "validate_moon_phases",
    "validate_states",
]

#: Largest RK4 sub-step as a fraction of the areostationary period.
MAX_STEP_FRACTION_OF_PERIOD = 1.0 / 25.0
#: Largest |angle| accepted for a satellite or moon at t = 0 [rad].
MAX_ABS_ANGLE_RAD = 1.0e6
#: Largest observation bound (float32 Box bounds must stay finite).
_MAX_STATE_BOUND = 1.0e30
#: Largest delta-v weight [rad sol per m/s]; beyond it the spacing term is lost in round-off.
_MAX_DELTA_V_WEIGHT = 1.0e6

#: An episode longer than this many control steps is refused: below 2^53 the step count is an
#: exact float64 integer (and far beyond any memory; the CLI's memory check speaks first).
MAX_EPISODE_STEPS = 1e15
_POSITIVE = ("control_step_s", "episode_sols", "spacing_tolerance_rad", "radius_band_m",
             "radius_scale_m", "radial_speed_scale_m_s", "rate_scale_rad_s", "state_bound",
             "mu_m3_s2", "radius_desired_m", "r0_mean_m")
_NON_NEGATIVE = ("r0_halfwidth_m", "v0_halfwidth_m_s", "omega0_halfwidth_rad_s",
                 "theta0_halfwidth_rad", "delta_v_weight_per_m_s", "orbit_cost_weight")
_V1_POSITIVE = ("gate_radius_m", "gate_eccentricity")
_FINITE = ("v0_mean_m_s", "omega0_mean_rad_s", "theta0_mean_rad")


def _is_number(value) -> bool:
    return (not isinstance(value, bool | np.bool_)
            and isinstance(value, int | float | np.integer | np.floating))


def _is_integer(value) -> bool:
    return not isinstance(value, bool | np.bool_) and isinstance(value, int | np.integer)


@dataclass(frozen=True)
class AreostationaryParams:
    """Parameters of the areostationary phasing task (thesis Sec. 6.5-6.6).

    The thesis writes the initial conditions as ``centre ± half-width``; they are read here as
    independent uniform distributions on [centre - half-width, centre + half-width] (a normal
    reading would need a stated standard deviation; the thesis gives none).

    Attributes:
        n_satellites: N >= 2, satellites of the chain (thesis: 10); N = 2 is one link, the
            two satellites 180 deg apart (a ring of two would add a second link measuring the
            same angle, so the chain (6.9) is the only graph).
        vehicle: mass [kg] and per-axis thrust bound [N] (thesis: 100 kg, 100 mN).
        control_step_s: h, thrust hold time per step [s]; h / n_substeps at most 1/25 of the
            areostationary period (3546 s).
        n_substeps: RK4 sub-steps per control step.
        episode_sols: episode length [sol] (thesis formation time t_f = 355 sols).
        moons: include the Phobos and Deimos forces (6.32).
        moon_force_per_stage: evaluate the moon force at every RK4 stage; False holds it over
            the control step like the thrust (it changes by < 15 % of its ~1e-8 m/s^2 size in
            600 s, i.e. < 2e-6 of the thrust authority); with held thrust too the satellites
            are uncoupled over a step and a short chain steps per satellite in floats, about a
            quarter of the cost of a step with the force per stage (N = 10).
        theta0_phobos_rad, theta0_deimos_rad: moon angles at t = 0 [rad]; the thesis does not
            state them; ``None`` draws each uniformly on [0, 2π) from the episode's generator.
        r0_mean_m, r0_halfwidth_m: initial radius, (20 428.0 ± 0.1) km.
        v0_mean_m_s, v0_halfwidth_m_s: initial radial speed, (0 ± 1) × 1e-8 m/s.
        omega0_mean_rad_s, omega0_halfwidth_rad_s: initial rate, (7.0879 ± 0.0100) × 1e-5 rad/s.
        theta0_mean_rad, theta0_halfwidth_rad: initial angle, (0 ± 5) × 1e-3 rad.
        spacing_tolerance_rad: success tolerance on every |e_l| (thesis: 0.5 deg).
        radius_band_m: a satellite with |r - r_d| beyond this is lost and ends the episode
            [m] (the passivity controller of Sec. 6.5 stays within tens of km); the band
            must stay above Mars' surface and, with the moons, clear of their orbits
            (Deimos is 3027 km above r_d).
        delta_v_weight_per_m_s: reward cost of 1 m/s of an agent's delta-v, in units of
            rad·sol of spacing error.
        radius_scale_m, radial_speed_scale_m_s, rate_scale_rad_s: observation scales.
        state_bound: bound of the scaled observation and state entries (finite Box bounds;
            values beyond it are clipped, far outside the operating envelope).
        mu_m3_s2: Mars' gravitational parameter [m^3/s^2].
        radius_desired_m: r_d [m].
        thrust_dead_zone: δ in [0, 1), the part of each action axis mapped to zero thrust
            (``areostationary_phasing.gated.thrust_from_action``); v0: 0.
        thrust_exponent: p >= 1, thrust = τ_max sign(a) ((|a| - δ)/(1 - δ))^p beyond the dead
            zone; v0: 1 (linear).
        gated_reward: the v1 reward (``areostationary_phasing.gated``): the spacing term counts
            only while the satellite is inside the radius/eccentricity gate; v0: False.
        orbit_observation: append e/gate_eccentricity and the gate flag to each local
            observation and e/gate_eccentricity of every satellite to the global state.
        gate_radius_m: gate tolerance on |r - r_d| [m] (v1: 50 km).
        gate_eccentricity: gate tolerance on the osculating eccentricity (2.19)-(2.20) (v1: 0.01;
            the passivity controller peaks at 0.0087 holding r = r_d while ω ≠ ω_d).
        orbit_cost_weight: w_o, the weight of the orbit term of the gated reward per sol.
    """

    n_satellites: int = 10
    vehicle: AreostationarySmallsat = field(default_factory=AreostationarySmallsat)
    control_step_s: float = 600.0
    n_substeps: int = 1
    episode_sols: float = 355.0
    moons: bool = True
    moon_force_per_stage: bool = False
    theta0_phobos_rad: float | None = None
    theta0_deimos_rad: float | None = None
    r0_mean_m: float = 20_428.0e3
    r0_halfwidth_m: float = 0.1e3
    v0_mean_m_s: float = 0.0
    v0_halfwidth_m_s: float = 1.0e-8
    omega0_mean_rad_s: float = 7.0879e-5
    omega0_halfwidth_rad_s: float = 0.0100e-5
    theta0_mean_rad: float = 0.0
    theta0_halfwidth_rad: float = 5.0e-3
    spacing_tolerance_rad: float = math.radians(0.5)
    radius_band_m: float = 2000.0e3
    delta_v_weight_per_m_s: float = 0.01
    radius_scale_m: float = 1.0e3
    radial_speed_scale_m_s: float = 1.0
    rate_scale_rad_s: float = 1.0e-7
    state_bound: float = 1.0e4
    mu_m3_s2: float = MU_MARS_M3_S2
    radius_desired_m: float = R_AREOSTATIONARY_M
    # v1 (areostationary_phasing.gated.V1_OPTIONS); these defaults are v0's
    thrust_dead_zone: float = 0.0
    thrust_exponent: float = 1.0
    gated_reward: bool = False
    gate_radius_m: float = 50.0e3
    gate_eccentricity: float = 0.01
    orbit_cost_weight: float = 0.1
    orbit_observation: bool = False

    def __post_init__(self) -> None:
        name = type(self).__name__

        def fail(field_name: str, what: str) -> None:
            raise InvalidParameter(name, field_name, what, getattr(self, field_name))

        if not _is_integer(self.n_satellites) or self.n_satellites < 2:
            fail("n_satellites", "be an integer >= 2")
        if not _is_integer(self.n_substeps) or self.n_substeps < 1:
            fail("n_substeps", "be an integer >= 1")
        if not isinstance(self.vehicle, AreostationarySmallsat):
            fail("vehicle", "be an AreostationarySmallsat")
        for flag in ("moons", "moon_force_per_stage", "gated_reward", "orbit_observation"):
            if not isinstance(getattr(self, flag), bool | np.bool_):
                fail(flag, "be a bool")
        for group, test, what in ((_POSITIVE + _V1_POSITIVE, lambda v: v > 0,
                                   "be a positive number"),
                                  (_NON_NEGATIVE, lambda v: v >= 0, "be a number >= 0"),
                                  (_FINITE, lambda v: True, "be a finite number")):
            for field_name in group:
                value = getattr(self, field_name)
                if not (_is_number(value) and math.isfinite(value) and test(value)):
                    fail(field_name, what)
        for field_name in ("theta0_phobos_rad", "theta0_deimos_rad"):
            value = getattr(self, field_name)
            if value is not None and not (_is_number(value) and math.isfinite(value)
                                          and abs(value) <= MAX_ABS_ANGLE_RAD):
                fail(field_name, f"be None or a finite angle within ±{MAX_ABS_ANGLE_RAD:g} rad")
        steps = self.episode_sols * SOL_S / self.control_step_s
        if not 1e-9 < steps <= MAX_EPISODE_STEPS:  # n_steps = ceil(steps - 1e-9) in [1, max]
            fail("episode_sols", f"cover between one and {MAX_EPISODE_STEPS:g} control steps "
                 f"of control_step_s = {self.control_step_s:g} s (got {steps:.4g})")
        if not (_is_number(self.thrust_dead_zone) and 0.0 <= self.thrust_dead_zone < 1.0):
            fail("thrust_dead_zone", "be a number in [0, 1)")
        if not (_is_number(self.thrust_exponent) and 1.0 <= self.thrust_exponent <= 10.0):
            fail("thrust_exponent", "be a number in [1, 10]")
        if self.state_bound > _MAX_STATE_BOUND:
            fail("state_bound", f"be at most {_MAX_STATE_BOUND:g}")
        if self.delta_v_weight_per_m_s > _MAX_DELTA_V_WEIGHT:
            fail("delta_v_weight_per_m_s", f"be at most {_MAX_DELTA_V_WEIGHT:g}")
        self._check_geometry(fail)

    def _check_geometry(self, fail) -> None:
        """Coupled checks; each message names every field it involves."""
        try:
            omega_d = self.omega_desired_rad_s
        except ArithmeticError:  # radius_desired_m**3 beyond the float range
            omega_d = 0.0
        if not (math.isfinite(omega_d) and omega_d > 0.0):
            fail("radius_desired_m", "give with mu_m3_s2 a finite positive orbit rate "
                 "ω_d = sqrt(mu_m3_s2 / radius_desired_m^3)")
        period_s = 2.0 * math.pi / omega_d
        max_step_s = MAX_STEP_FRACTION_OF_PERIOD * period_s
        if self.control_step_s / self.n_substeps > max_step_s:
            fail("control_step_s", f"give an RK4 sub-step control_step_s / n_substeps "
                 f"(n_substeps = {self.n_substeps}) of at most 1/25 of the orbit period "
                 f"2π sqrt(radius_desired_m^3 / mu_m3_s2) = {period_s:.6g} s, i.e. "
                 f"{max_step_s:.4g} s")
        r_d, band = self.radius_desired_m, self.radius_band_m
        where = f"radius_desired_m ± radius_band_m = {r_d - band:.6g}..{r_d + band:.6g} m"
        if r_d - band <= R_MARS_M:
            fail("radius_band_m", f"keep {where} above Mars' radius {R_MARS_M:g} m")
        if self.moons:
            for moon, r_p in (("Phobos", R_PHOBOS_ORBIT_M), ("Deimos", R_DEIMOS_ORBIT_M)):
                if r_d - band <= r_p <= r_d + band:
                    fail("radius_band_m", f"keep {where} clear of {moon}'s orbit radius "
                         f"{r_p:g} m while moons=True")
        if abs(self.r0_mean_m - r_d) + self.r0_halfwidth_m > band:
            fail("r0_mean_m", f"lie with ± r0_halfwidth_m ({self.r0_halfwidth_m:g} m) inside "
                 f"the band {where}")
        speed_max = self.state_bound * self.radial_speed_scale_m_s
        if abs(self.v0_mean_m_s) + self.v0_halfwidth_m_s > speed_max:
            fail("v0_mean_m_s", f"lie with ± v0_halfwidth_m_s ({self.v0_halfwidth_m_s:g}) "
                 f"within ± state_bound radial_speed_scale_m_s = ±{speed_max:g} m/s")
        rate_max = self.state_bound * self.rate_scale_rad_s
        if abs(self.omega0_mean_rad_s - self.omega_desired_rad_s) \
                + self.omega0_halfwidth_rad_s > rate_max:
            fail("omega0_mean_rad_s", f"lie with ± omega0_halfwidth_rad_s "
                 f"({self.omega0_halfwidth_rad_s:g}) within ω_d ± state_bound rate_scale_rad_s "
                 f"= {self.omega_desired_rad_s:.6g} ± {rate_max:g} rad/s (ω_d from "
                 f"mu_m3_s2 and radius_desired_m)")
        if abs(self.theta0_mean_rad) + self.theta0_halfwidth_rad > MAX_ABS_ANGLE_RAD:
            fail("theta0_mean_rad", f"lie with ± theta0_halfwidth_rad "
                 f"({self.theta0_halfwidth_rad:g}) within ±{MAX_ABS_ANGLE_RAD:g} rad")

    @property
    def n_links(self) -> int:
        """M = N - 1 links of the chain (6.9)."""
        return self.n_satellites - 1

    @property
    def omega_desired_rad_s(self) -> float:
        """ω_d = sqrt(μ / r_d^3) [rad/s] (Sec. 6.5)."""
        return math.sqrt(self.mu_m3_s2 / self.radius_desired_m**3)

    @property
    def spacing_desired_rad(self) -> float:
        """θ_d = 2π/N [rad], the desired link angle of (6.34)."""
        return 2.0 * math.pi / self.n_satellites

    @property
    def mass_kg(self) -> float:
        return self.vehicle.mass_kg

    @property
    def thrust_max_N(self) -> float:
        """Thrust bound per axis [N]; actions in [-1, 1] scale to it."""
        return self.vehicle.thrust_max_per_axis_N

    @property
    def n_steps(self) -> int:
        """Control steps per episode, enough to cover ``episode_sols``."""
        return math.ceil(self.episode_sols * SOL_S / self.control_step_s - 1e-9)

    @property
    def episode_duration_s(self) -> float:
        return self.n_steps * self.control_step_s

    def incidence_matrix(self) -> np.ndarray:
        """D (N x M) of (6.9)."""
        return chain_incidence_matrix(self.n_satellites)


def sample_initial_conditions(
    params: AreostationaryParams, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Draw the Sec. 6.5 initial states and the moons' initial angles.

    Args:
        params: task parameters (uniform bounds, see ``AreostationaryParams``).
        rng: the episode's generator (the only source of randomness).

    Returns:
        (states (N, 4) [m, m/s, rad/s, rad], moon_phases_rad (2,) [Phobos, Deimos] at t = 0).
    """
    n = params.n_satellites
    centre = np.array([params.r0_mean_m, params.v0_mean_m_s, params.omega0_mean_rad_s,
                       params.theta0_mean_rad])
    half = np.array([params.r0_halfwidth_m, params.v0_halfwidth_m_s,
                     params.omega0_halfwidth_rad_s, params.theta0_halfwidth_rad])
    states = centre + half * rng.uniform(-1.0, 1.0, size=(n, 4))
    phases = rng.uniform(0.0, 2.0 * math.pi, size=2)
    if params.theta0_phobos_rad is not None:
        phases[0] = params.theta0_phobos_rad
    if params.theta0_deimos_rad is not None:
        phases[1] = params.theta0_deimos_rad
    return states, phases


def as_real_array(value, what: str) -> np.ndarray:
    """``value`` as a float64 array, or ``ValueError`` naming ``what``: strings, complex
    numbers, None and other objects are refused rather than coerced."""
    if isinstance(value, str | bytes):
        raise ValueError(f"{what} must be numbers, got {value!r}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{what} must be an array of numbers ({exc})") from None
    if array.dtype.kind not in "biuf":
        raise ValueError(f"{what} must be real numbers, got dtype {array.dtype}")
    return array.astype(np.float64)


def validate_states(params: AreostationaryParams, value, what: str = "states") -> np.ndarray:
    """User-given satellite states, checked: a finite (N, 4) array [m, m/s, rad/s, rad] inside
    the radius band, the observation envelope and ±``MAX_ABS_ANGLE_RAD``; a fresh float64
    copy. Raises ``ValueError`` naming ``what``, the satellite and the component."""
    states = as_real_array(value, what).copy()
    n = params.n_satellites
    if states.shape != (n, 4):
        raise ValueError(f"{what} must have shape ({n}, 4) [r, v, ω, θ], got {states.shape}")
    limits = (
        ("radius r", params.radius_desired_m, params.radius_band_m, "m"),
        ("radial speed v", 0.0, params.state_bound * params.radial_speed_scale_m_s, "m/s"),
        ("rate ω", params.omega_desired_rad_s, params.state_bound * params.rate_scale_rad_s,
         "rad/s"),
        ("angle θ", 0.0, MAX_ABS_ANGLE_RAD, "rad"),
    )
    for j, (label, centre, half, unit) in enumerate(limits):
        column = states[:, j]
        bad = np.flatnonzero(~(np.abs(column - centre) <= half))  # NaN is bad too
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"{what}[{i}, {j}] ({label} of satellite {i}) must be finite and "
                             f"within {centre:.8g} ± {half:.4g} {unit}, got {float(column[i])!r}")
    return states


def validate_moon_phases(value, what: str = "moon_phases_rad") -> np.ndarray:
    """[θ_Phobos(0), θ_Deimos(0)] [rad], finite and within ±``MAX_ABS_ANGLE_RAD``; a fresh
    float64 (2,) array. Raises ``ValueError`` naming ``what``."""
    phases = as_real_array(value, what).copy()
    if phases.shape != (2,):
        raise ValueError(f"{what} must have shape (2,) [Phobos, Deimos], got {phases.shape}")
    if not np.all(np.abs(phases) <= MAX_ABS_ANGLE_RAD):
        raise ValueError(f"{what} must be finite angles within ±{MAX_ABS_ANGLE_RAD:g} rad, "
                         f"got {phases.tolist()}")
    return phases

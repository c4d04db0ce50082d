"""Mission model of the sail rendezvous (Sec. 4.3): the circular target, the initial guess, the
target-phase rule and a lower bound on the transfer time.

Notation (SI units): x = [r, v] SCI [m, m/s]; u = [α, β] cone and clock angle [rad];
a_c characteristic acceleration [m/s^2] (C.141); R_T, i_T, Ω, u_T0 the target orbit's radius,
inclination, node and argument of latitude at t = 0; n_T = sqrt(μ / R_T^3); h = r × v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.scp.engine import Guess
from sc_envs.constants import AU_M, MU_SUN_M3_S2
from sc_envs.dynamics.integrators import rk4_step
from sc_envs.dynamics.orbit_elements import circular_elements_to_rv
from sc_envs.dynamics.solar_sail import sail_rhs
from sc_envs.spacecraft import SolarSail

__all__ = [
    "DEFAULT_POSITION_TOL_M",
    "DEFAULT_VELOCITY_TOL_M_S",
    "GUESS_HORIZON_DAYS",
    "SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD",
    "CircularTarget",
    "angular_momentum_time_bound_s",
    "initial_state",
    "phasing_target_phase_deg",
    "steering_guess",
]

#: ε_r of (4.39) [m] and ε_v of (4.40) [m/s] (not in the thesis; see ``baselines.ocp.sail.solve``).
DEFAULT_POSITION_TOL_M = 1.0e6
DEFAULT_VELOCITY_TOL_M_S = 0.1
#: Cone angle maximising sin α cos^2 α, the transverse SRP and hence da/dt on a circular
#: orbit: tan α = 1/√2 [rad] (≈ 35.26°).
SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD = float(np.arctan(1.0 / np.sqrt(2.0)))
#: Largest transverse SRP fraction sin α cos^2 α = 2 / (3√3) [-].
_MAX_TRANSVERSE_FRACTION = 2.0 / (3.0 * np.sqrt(3.0))
#: Longest propagation of the initial guess before it is declared unable to reach R_T [d].
GUESS_HORIZON_DAYS = 20_000.0
#: RK4 steps per day of the guess propagation.
_GUESS_STEPS_PER_DAY = 1.0
_DAY_S = 86_400.0
#: Nodes of the guess used to count the turns in ``phasing_target_phase_deg``.
_PHASING_NODES = 400


@dataclass(frozen=True)
class CircularTarget:
    """A body on a circular heliocentric orbit (the rendezvous target, a forcing function).

    Attributes:
        radius_m: orbit radius R_T [m].
        inclination_rad: i_T [rad], to the ecliptic.
        raan_rad: longitude of the ascending node Ω [rad].
        phase_rad: argument of latitude at t = 0, u_T0 [rad].
    """

    radius_m: float
    inclination_rad: float
    raan_rad: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValueError(f"CircularTarget.radius_m must be positive, got {self.radius_m!r}")
        for name in ("inclination_rad", "raan_rad", "phase_rad"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"CircularTarget.{name} must be finite, "
                                 f"got {getattr(self, name)!r}")

    @property
    def mean_motion_rad_s(self) -> float:
        """n_T = sqrt(μ / R_T^3) [rad/s]."""
        return float(np.sqrt(MU_SUN_M3_S2 / self.radius_m**3))

    def state(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r_T, v_T, a_T) at times t_s (shape (...)) [s]: each (..., 3) [m, m/s, m/s^2]."""
        t_s = np.asarray(t_s, dtype=np.float64)
        arg_lat = self.phase_rad + self.mean_motion_rad_s * t_s
        r, v = circular_elements_to_rv(self.radius_m, self.inclination_rad, self.raan_rad,
                                       arg_lat, MU_SUN_M3_S2)
        return r, v, -self.mean_motion_rad_s**2 * r


def initial_state(radius_m: float = AU_M) -> np.ndarray:
    """SCI state [m, m/s] on the prograde circular ecliptic orbit of radius ``radius_m``, at
    r = [radius_m, 0, 0] (the sail's start, (4.41))."""
    r, v = circular_elements_to_rv(radius_m, 0.0, 0.0, 0.0, MU_SUN_M3_S2)
    return np.concatenate([r, v])


def _propagate_rk4(sail: SolarSail, x0: np.ndarray, u: np.ndarray, t_f: float,
                   steps: int) -> np.ndarray:
    """States after each of ``steps`` RK4 steps of constant input u over [0, t_f] (steps+1, 6)."""
    h = t_f / steps
    states = [x0]
    for _ in range(steps):
        states.append(rk4_step(lambda x, w: sail_rhs(x, w, sail), states[-1], u, h))
    return np.stack(states)


def steering_guess(sail: SolarSail, target_radius_m: float, nodes: int,
                   cone_rad: float = SEMI_MAJOR_AXIS_OPTIMAL_CONE_RAD,
                   max_days: float = GUESS_HORIZON_DAYS) -> Guess:
    """S^0: the locally a-optimal steering (α = 35.26°, β = 90°) until |r| = R_T.

    Returns:
        ``Guess`` with the propagated states at K equally spaced times, constant inputs and
        t_f the time the radius reaches R_T [s].

    Raises:
        ValueError: if the radius does not reach R_T within ``max_days`` (a_c too small).
    """
    u = np.array([cone_rad, 0.5 * np.pi])
    x0 = initial_state()
    h = _DAY_S / _GUESS_STEPS_PER_DAY
    x, radius, k = x0, AU_M, 0
    while radius < target_radius_m:
        if k * h > max_days * _DAY_S:
            raise ValueError(f"steering_guess: the sail does not reach {target_radius_m:.4g} m "
                             f"in {max_days:g} days with a_c = "
                             f"{sail.characteristic_accel_m_s2:g} m/s^2")
        x_prev, radius_prev = x, radius
        x = rk4_step(lambda y, w: sail_rhs(y, w, sail), x_prev, u, h)
        radius = float(np.linalg.norm(x[:3]))
        k += 1
    t_f = (k - 1 + (target_radius_m - radius_prev) / (radius - radius_prev)) * h
    per_interval = max(1, int(np.ceil(k / (nodes - 1))))
    fine = _propagate_rk4(sail, x0, u, t_f, per_interval * (nodes - 1))
    return Guess(fine[::per_interval], np.tile(u, (nodes, 1)), float(t_f))


def phasing_target_phase_deg(sail: SolarSail, target_radius_m: float,
                             guess: Guess | None = None) -> float:
    """Target phase u_T0 [deg] in [0, 360) putting the target where the guess reaches R_T.

    The guess reaches R_T at time T after sweeping the in-plane angle θ (turns counted) from
    the start direction, which is the target's node line; u_T0 + n_T T = θ (mod 360°).

    Args:
        sail, target_radius_m: as in ``steering_guess``.
        guess: a ``steering_guess`` result to reuse (its nodes must be dense enough for the
            angle to advance by less than π between nodes); default: computed here.
    """
    guess = guess or steering_guess(sail, target_radius_m, _PHASING_NODES)
    angles = np.unwrap(np.arctan2(guess.x[:, 1], guess.x[:, 0]))
    n_target = np.sqrt(MU_SUN_M3_S2 / target_radius_m**3)
    return float(np.rad2deg(angles[-1] - n_target * guess.t_f) % 360.0)


def angular_momentum_time_bound_s(char_accel_m_s2: float, target: CircularTarget,
                                  min_radius_m: float,
                                  position_tol_m: float = DEFAULT_POSITION_TOL_M,
                                  velocity_tol_m_s: float = DEFAULT_VELOCITY_TOL_M_S) -> float:
    """Lower bound on the rendezvous time of any trajectory staying at |r| >= r_min [s].

    Gravity exerts no torque, so dh/dt = r × a_S and |dh/dt| = |r| |a_S⊥| <= a_c r_AU^2
    (2/(3√3)) / |r| (the transverse part of (C.143) is at most sin α cos^2 α <= 2/(3√3)). Hence
    t_f >= r_min (|h_T - h_0| - δh) / (2/(3√3) a_c r_AU^2), with δh = ε_r |v_T| + R_T ε_v +
    ε_r ε_v bounding |h(t_f) - h_T| inside the tolerances (4.39)-(4.40).
    """
    x0 = initial_state()
    h0 = np.cross(x0[:3], x0[3:])
    r_t, v_t, _ = target.state(0.0)
    h_t = np.cross(r_t, v_t)
    slack = (position_tol_m * np.linalg.norm(v_t) + target.radius_m * velocity_tol_m_s
             + position_tol_m * velocity_tol_m_s)
    rate = _MAX_TRANSVERSE_FRACTION * char_accel_m_s2 * AU_M**2 / min_radius_m
    return float(max(np.linalg.norm(h_t - h0) - slack, 0.0) / rate)

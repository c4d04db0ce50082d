"""Observables of the J2 acceleration (2.32)/(C.69)-(C.71) with the code's constants, against
closed forms evaluated with the published J2 (EGM96) typed here, never the code's.

The orbit is propagated with ``gravity_accel + j2_accel`` (their default μ, J2, r_E, i.e.
``sc_envs.constants``) and its node drift is measured at the ascending-node crossings (the
short-period terms repeat there, so the slope is the secular rate). The closed form is
Brouwer's (1959, AJ 64, 378) secular node rate to second order in J2,

    dΩ/dt = n [-3 γ θ + (3/8) γ² ((-5 + 12 η + 9 η²) θ + (-35 - 36 η - 5 η²) θ³)],

γ = J2 r_E² / (2 a² η⁴), η = sqrt(1 - e²), θ = cos i, n = sqrt(μ/a³), on the mean elements
(a and i averaged over whole orbits; e ~ 1e-3 enters at O(e²)). Its first term is the
textbook -3/2 n J2 (r_E/p)² cos i; the second is 8e-4 of it at 710 km, so the first-order
form alone cannot be held to 1e-4. J2 x 1.01 moves the rate by 1 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sc_envs.dynamics.orbital import gravity_accel, j2_accel

#: EGM96 (Lemoine et al. 1998, NASA/TP-1998-206861): J2 = -sqrt(5) C20, C20 = -0.484165371736e-3.
J2_EGM96 = math.sqrt(5.0) * 0.484165371736e-3
#: WGS84 (NIMA TR8350.2, 2000): GM and equatorial radius, the pairing sc_envs.constants uses.
GM_M3_S2 = 3.986004418e14
R_EQ_M = 6_378_137.0
#: The mean Sun's motion, 2π per tropical year of 365.242 19 days: 0.985 65 deg/day.
SUN_MEAN_MOTION_RAD_S = 2.0 * math.pi / (365.24219 * 86_400.0)
DAY_S = 86_400.0


def _propagate(altitude_m: float, inclination_deg: float, duration_s: float = DAY_S):
    """Circular-speed start at the ascending node; returns (node rate [rad/s], mean a [m],
    mean i [rad], mean e) from the ascending crossings and whole-orbit averages."""
    a0 = R_EQ_M + altitude_m
    inc = math.radians(inclination_deg)
    speed = math.sqrt(GM_M3_S2 / a0)
    y0 = np.array([a0, 0.0, 0.0, 0.0, speed * math.cos(inc), speed * math.sin(inc)])

    def rhs(_t, y):
        return np.concatenate([y[3:], gravity_accel(y[:3]) + j2_accel(y[:3])])

    def crossing(_t, y):
        return y[2]

    crossing.direction = 1.0
    sol = solve_ivp(rhs, (0.0, duration_s), y0, method="DOP853", rtol=1e-12, atol=1e-6,
                    dense_output=True, events=crossing)
    assert sol.status == 0
    t_nodes, y_nodes = sol.t_events[0], sol.y_events[0]
    t_nodes, y_nodes = t_nodes[t_nodes > 1.0], y_nodes[t_nodes > 1.0]  # not the start itself
    assert len(t_nodes) >= 7
    node = np.unwrap(np.arctan2(y_nodes[:, 1], y_nodes[:, 0]))
    rate = np.polyfit(t_nodes, node, 1)[0]
    t = np.linspace(t_nodes[0], t_nodes[-1], 20_001)
    y = sol.sol(t)
    r, v = y[:3].T, y[3:].T
    radius = np.linalg.norm(r, axis=1)
    a_osc = 1.0 / (2.0 / radius - np.einsum("ij,ij->i", v, v) / GM_M3_S2)
    h = np.cross(r, v)
    i_osc = np.arccos(h[:, 2] / np.linalg.norm(h, axis=1))
    e_osc = np.linalg.norm(np.cross(v, h) / GM_M3_S2 - r / radius[:, None], axis=1)
    span = t[-1] - t[0]
    return (rate, np.trapezoid(a_osc, t) / span, np.trapezoid(i_osc, t) / span,
            float(e_osc.mean()))


def _brouwer_node_rate(a: float, inc: float, e: float, j2: float = J2_EGM96,
                       second_order: bool = True) -> float:
    eta = math.sqrt(1.0 - e * e)
    gamma = j2 * R_EQ_M**2 / (2.0 * a**2 * eta**4)
    theta = math.cos(inc)
    n = math.sqrt(GM_M3_S2 / a**3)
    rate = -3.0 * gamma * theta
    if second_order:
        rate += 3.0 / 8.0 * gamma**2 * ((-5.0 + 12.0 * eta + 9.0 * eta**2) * theta
                                        + (-35.0 - 36.0 * eta - 5.0 * eta**2) * theta**3)
    return n * rate


@pytest.mark.parametrize(("altitude_km", "inclination_deg"), [(710.0, 98.5), (250.0, 28.5)])
def test_node_drift_is_the_closed_form_with_the_published_j2(altitude_km, inclination_deg):
    """The thesis' imaging orbit (710 km, 98.5 deg, Sec. 3.3) and the orbit raise's start
    (250 km, 28.5 deg, Sec. 4.2). Measured: 1.2e-6 and 2.1e-5 from the second-order form,
    compared at 1e-4; the first-order form alone is off by -7.9e-4 and +2.7e-3 (compared at
    5e-3)."""
    rate, a, inc, e = _propagate(altitude_km * 1e3, inclination_deg)
    assert e < 2e-3  # near-circular: the O(e²) terms are below 4e-6
    assert rate == pytest.approx(_brouwer_node_rate(a, inc, e), rel=1e-4)
    first_order = _brouwer_node_rate(a, inc, e, second_order=False)
    assert first_order == pytest.approx(-1.5 * math.sqrt(GM_M3_S2 / a**3) * J2_EGM96
                                        * (R_EQ_M / (a * (1 - e * e)))**2 * math.cos(inc),
                                        rel=1e-12)
    assert rate == pytest.approx(first_order, rel=5e-3)


def test_sun_synchronous_inclination_at_710_km_drifts_with_the_mean_sun():
    """At the mean a of the 710 km orbit, the inclination whose closed-form node rate is the
    mean Sun's 0.98565 deg/day is 98.20 deg; propagated there, the node drifts at that rate
    to 1e-4 (measured -1.5e-5: its mean a is 14 m lower). The thesis' rounded 98.5 deg drifts
    at 1.0223 deg/day, 3.7 % fast (the Earth-observation scenario keeps 98.5 deg for its
    ground track)."""
    rate_98_5, a, inc_98_5, e = _propagate(710e3, 98.5)
    assert math.degrees(rate_98_5) * DAY_S == pytest.approx(1.0223, rel=1e-4)
    cos_i = math.cos(inc_98_5) * SUN_MEAN_MOTION_RAD_S / _brouwer_node_rate(a, inc_98_5, e)
    for _ in range(3):  # the second-order term is not linear in cos i
        inc = math.acos(cos_i)
        cos_i *= SUN_MEAN_MOTION_RAD_S / _brouwer_node_rate(a, inc, e)
    inc_sso_deg = math.degrees(math.acos(cos_i))
    assert inc_sso_deg == pytest.approx(98.20, abs=0.01)
    # the mean inclination sits 0.0055 deg above the osculating start (measured at 98.5 deg)
    start_deg = inc_sso_deg - (math.degrees(inc_98_5) - 98.5)
    rate, _, _, _ = _propagate(710e3, start_deg)
    assert rate == pytest.approx(SUN_MEAN_MOTION_RAD_S, rel=1e-4)
    assert math.degrees(rate) * DAY_S == pytest.approx(0.98565, rel=1e-4)

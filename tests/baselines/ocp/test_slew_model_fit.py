"""Table 3.4 from principal-axis sweeps of the real minimum-time slew solver (slow)."""

import numpy as np
import pytest

from baselines.ocp.slew.continuous import continuous_profile
from baselines.ocp.slew.solve import principal_axis_min_time_s, solve_min_time_slew
from baselines.ocp.slew_table.fit import fit_line, fit_power_law
from sc_envs.spacecraft import AgileImager


def _foh_bang_bang_energy_per_rad(nodes: int = 30) -> float:
    """Continuous-time ADCS energy of the ideal K-node bang-bang plan about x, θ = 1 rad [J]."""
    vehicle = AgileImager()
    signs = np.sign(vehicle.actuator_jacobian[0]) * vehicle.wheel_torque_max_Nm
    tau = np.array([signs if k < nodes // 2 else -signs for k in range(nodes)])
    return continuous_profile(principal_axis_min_time_s(vehicle, 0, 1.0), tau,
                              vehicle).energy_J


def _sweep_fits_table_3_4(axis, angles_deg, a_expected, a_rel, b_expected, b_abs):
    """Solve the slews about ``axis``, fit t_f = a θ^b and compare a, b with Table 3.4;
    returns θ [rad] and the plans' energies [J]."""
    results = [solve_min_time_slew(axis, a) for a in angles_deg]
    assert all(r.converged for r in results)
    theta = np.radians(angles_deg)
    a, b = fit_power_law(theta, np.array([r.final_time_s for r in results]))
    assert a == pytest.approx(a_expected, rel=a_rel)
    assert b == pytest.approx(b_expected, abs=b_abs)
    return theta, np.array([r.energy_J for r in results])


@pytest.mark.slow
def test_x_axis_sweep_reproduces_table_3_4():
    # Every 11th magnitude of the thesis' 88-step grid (16.4 .. 180 deg).
    theta, energy = _sweep_fits_table_3_4((1.0, 0.0, 0.0), 180.0 * np.arange(11, 89, 11) / 88.0,
                                          14.437, 3e-3, 0.500, 2e-3)
    c, _ = fit_line(theta, energy)
    # Instantaneous bang-bang: E = tau^2 T^2 / J_r = 75.0 theta J (thesis: 78.03). The K = 30
    # FOH plan reverses the torques over one interval, right where the momenta peak, and
    # its energy in continuous time is that of the ideal node profile, 72.44 theta J.
    assert c == pytest.approx(_foh_bang_bang_energy_per_rad(), rel=5e-3)
    assert c < 75.0


@pytest.mark.slow
def test_z_axis_sweep_reproduces_table_3_4():
    # Every 4th magnitude: the momentum-limited bend above ~106 deg needs the resolution
    # (with every 8th the fitted exponent drifts to 0.510, outside the thesis' 0.503 +/- 0.005).
    _sweep_fits_table_3_4((0.0, 0.0, 1.0), 180.0 * np.arange(4, 85, 4) / 88.0,
                          19.73, 5e-3, 0.503, 5e-3)

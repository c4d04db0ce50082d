"""Table 3.4 from principal-axis sweeps of the real minimum-time slew solver (slow)."""

import numpy as np
import pytest

from baselines.scp.slew import solve_min_time_slew
from baselines.slew_model import fit_line, fit_power_law


def _sweep(axis, angles_deg):
    results = [solve_min_time_slew(axis, a) for a in angles_deg]
    assert all(r.converged for r in results)
    return (np.radians(angles_deg), np.array([r.final_time_s for r in results]),
            np.array([r.energy_J for r in results]))


@pytest.mark.slow
def test_x_axis_sweep_reproduces_table_3_4():
    # Every 11th magnitude of the thesis' 88-step grid (16.4 .. 180 deg).
    theta, t_f, energy = _sweep((1.0, 0.0, 0.0), 180.0 * np.arange(11, 89, 11) / 88.0)
    a, b = fit_power_law(theta, t_f)
    assert a == pytest.approx(14.437, rel=3e-3)
    assert b == pytest.approx(0.500, abs=2e-3)
    c, _ = fit_line(theta, energy)
    # Analytic bang-bang energy E = tau^2 T^2 / J_r = 75.0 theta J (thesis: 78.03).
    assert c == pytest.approx(75.0, rel=5e-3)


@pytest.mark.slow
def test_z_axis_sweep_reproduces_table_3_4():
    # Every 4th magnitude: the momentum-limited bend above ~106 deg needs the resolution
    # (with every 8th the fitted exponent drifts to 0.510, outside the thesis' 0.503 +/- 0.005).
    theta, t_f, _ = _sweep((0.0, 0.0, 1.0), 180.0 * np.arange(4, 85, 4) / 88.0)
    a, b = fit_power_law(theta, t_f)
    assert a == pytest.approx(19.73, rel=5e-3)
    assert b == pytest.approx(0.503, abs=5e-3)

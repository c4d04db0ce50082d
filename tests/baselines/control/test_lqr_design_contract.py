"""What ``design_tvlqr`` returns and the weights it uses (App. B.4, (B.30)-(B.34)): Bryson's
rule for Q and R, the observation weight alpha of (B.32), the node times, the cost-to-go of
the Riccati recursion and the discretisation's substeps. Written against the survivors of
the mutation run (results/mutation/REPORT.md, group lqr)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.control.lqr import (
    TVLQRWeights,
    design_tvlqr,
    discretize_error_dynamics,
    riccati_gains,
)
from sc_envs.spacecraft import AgileImager

VEHICLE = AgileImager()
K = 6


def _spinning_reference():
    """A reference turning at a constant body rate (the error dynamics vary along it)."""
    t_s = np.linspace(0.0, 5.0, K)
    x_ref = np.zeros((K, 11))
    x_ref[:, 3] = 1.0
    x_ref[:, 4:7] = [0.05, -0.02, 0.03]
    x_ref[:, 7:] = [0.01, -0.02, 0.015, 0.0]
    return t_s, x_ref, np.zeros((K, 4))


def test_weights_are_brysons_rule_for_non_unit_scales():
    w = TVLQRWeights(attitude_error_scale_rad=0.02, rate_error_scale_rad_s=0.03,
                     wheel_momentum_error_scale_Nms=0.5, wheel_torque_scale_Nm=0.07)
    np.testing.assert_array_equal(
        np.diag(w.state_weight(4)), np.r_[[0.02**-2] * 3, [0.03**-2] * 3, [0.5**-2] * 4])
    assert np.count_nonzero(w.state_weight(4) - np.diag(np.diag(w.state_weight(4)))) == 0
    np.testing.assert_allclose(w.input_weight(4), np.eye(4) / 0.07**2, rtol=1e-15)


def test_design_returns_its_node_times_and_the_riccati_cost_to_go():
    t_s, x_ref, u_ref = _spinning_reference()
    weights = TVLQRWeights(wheel_torque_scale_Nm=0.05, observation_weight_scale=4.0)
    mask = np.array([False, True, False, False, True, True])
    design = design_tvlqr(t_s, x_ref, u_ref, VEHICLE, weights, mask)
    np.testing.assert_array_equal(design.t_s, t_s)
    A_d, B_d = discretize_error_dynamics(t_s, x_ref, u_ref, VEHICLE)
    Q_nodes = np.where(mask, 4.0, 1.0)[:, None, None] * weights.state_weight(4)
    gains, P = riccati_gains(A_d, B_d, Q_nodes, weights.input_weight(4))
    np.testing.assert_allclose(design.gains, gains, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(design.cost_to_go, P, rtol=1e-12, atol=0.0)
    np.testing.assert_array_equal(design.observation_mask, mask)


def test_observation_weight_one_is_the_unmasked_design():
    t_s, x_ref, u_ref = _spinning_reference()
    plain = design_tvlqr(t_s, x_ref, u_ref, VEHICLE, TVLQRWeights(observation_weight_scale=1.0))
    masked = design_tvlqr(t_s, x_ref, u_ref, VEHICLE, TVLQRWeights(observation_weight_scale=1.0),
                          np.ones(K, dtype=bool))
    np.testing.assert_array_equal(masked.gains, plain.gains)
    weighted = design_tvlqr(t_s, x_ref, u_ref, VEHICLE, TVLQRWeights(), np.ones(K, dtype=bool))
    assert not np.allclose(weighted.gains, plain.gains)


@pytest.mark.parametrize("substeps", [1, 3])
def test_design_uses_the_substeps_it_is_given(substeps):
    t_s, x_ref, u_ref = _spinning_reference()
    design = design_tvlqr(t_s, x_ref, u_ref, VEHICLE, substeps=substeps)
    A_d, B_d = discretize_error_dynamics(t_s, x_ref, u_ref, VEHICLE, substeps)
    np.testing.assert_array_equal(design.state_transition, A_d)
    np.testing.assert_array_equal(design.input_matrix, B_d)
    default = discretize_error_dynamics(t_s, x_ref, u_ref, VEHICLE)[0]
    assert np.max(np.abs(A_d - default)) > 1e-12  # the substeps matter on this reference

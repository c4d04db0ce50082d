"""Quaternion identities where the common cases hide a wrong branch: any batch shape,
rotations at and near π one matrix at a time, the canonical form's idempotence, float32
input computed in float64, and the rotation vector near π (App. B.4)."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics.quaternion import (
    axis_angle_to_quat,
    error_to_rotation_vector,
    quat_canonical,
    quat_conjugate,
    quat_left_matrix,
    quat_multiply,
    quat_right_matrix,
    quat_to_axis_angle,
    quat_to_rotation_matrix,
    random_quaternion,
    rotate_vector,
    rotation_matrix_to_quat,
)

SHAPES = [(), (5,), (2, 3)]

# Axes on which Shepperd's pivots tie or a component of q vanishes: the coordinate axes,
# the diagonals of each coordinate plane (both signs) and the space diagonal.
_S = np.sqrt(0.5)
AXES = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, _S, _S], [_S, 0, _S], [_S, _S, 0],
                 [0, _S, -_S], [_S, 0, -_S], [-_S, _S, 0], [1, 1, 1] / np.sqrt(3.0)])
ANGLES = [np.pi, np.pi - 1e-7, 3.0, 2.0, 1.0, 1e-4]


@pytest.mark.parametrize("shape", SHAPES)
def test_matrix_forms_of_the_product_hold_for_any_batch_shape(shape):
    """q ⊗ p = L(q) p = R(p) q (2.60), for a single quaternion and for 1-D and 2-D batches."""
    rng = np.random.default_rng(3)
    q, p = rng.standard_normal((2, *shape, 4))
    left, right = quat_left_matrix(q), quat_right_matrix(p)
    assert left.shape == right.shape == (*shape, 4, 4)
    prod = quat_multiply(q, p)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", left, p), prod, atol=1e-13)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", right, q), prod, atol=1e-13)


@pytest.mark.parametrize("shape", SHAPES)
def test_axis_angle_of_any_batch_shape_equals_the_elementwise_map(shape):
    rng = np.random.default_rng(4)
    q = random_quaternion(rng, shape)
    axis, angle = quat_to_axis_angle(q)
    assert axis.shape == (*shape, 3) and angle.shape == shape
    np.testing.assert_allclose(axis_angle_to_quat(axis, angle), quat_canonical(q), atol=1e-12)


@pytest.mark.parametrize("angle", ANGLES)
@pytest.mark.parametrize("k", range(len(AXES)))
def test_rotation_matrix_to_quat_one_matrix_at_and_near_pi(k, angle):
    """(2.68) inverted for a single matrix: same rotation, unit norm, q = ±q_true."""
    q = axis_angle_to_quat(AXES[k], angle)
    rot = quat_to_rotation_matrix(q)
    back = rotation_matrix_to_quat(rot)
    assert back.shape == (4,)
    assert back[3] >= 0.0
    np.testing.assert_allclose(abs(back @ q), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_to_rotation_matrix(back), rot, atol=1e-12)


def test_canonical_form_is_idempotent_and_keeps_the_rotation():
    """canonical(canonical(q)) = canonical(q), also at q_s = 0 (a rotation by π)."""
    rng = np.random.default_rng(5)
    half_turns = np.hstack([AXES, np.zeros((len(AXES), 1))])  # q_s = 0 exactly
    q = np.concatenate([random_quaternion(rng, (20,)), half_turns, -half_turns])
    once = quat_canonical(q)
    np.testing.assert_array_equal(quat_canonical(once), once)
    assert np.all(once[:, 3] >= 0.0)
    np.testing.assert_allclose(quat_to_rotation_matrix(once), quat_to_rotation_matrix(q),
                               atol=1e-15)


def test_float32_input_is_computed_in_float64():
    """Observations are float32; the kernels promote them before any arithmetic."""
    rng = np.random.default_rng(6)
    qa, qb = random_quaternion(rng, (2, 50)).astype(np.float32)
    x = rng.standard_normal((50, 3)).astype(np.float32)
    qa64, qb64, x64 = qa.astype(np.float64), qb.astype(np.float64), x.astype(np.float64)
    for got, want in [(quat_multiply(qa, qb), quat_multiply(qa64, qb64)),
                      (rotate_vector(qa, x), rotate_vector(qa64, x64)),
                      (quat_to_rotation_matrix(qa), quat_to_rotation_matrix(qa64)),
                      (quat_conjugate(qa), quat_conjugate(qa64))]:
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("angle", [np.pi - 1e-9, np.pi - 1e-6, 3.0, 1.0, 1e-3, 1e-9, 1e-12])
def test_rotation_vector_has_the_rotation_angle_up_to_pi(angle):
    """||φ|| = θ and φ/θ = d (App. B.4) across the small-angle switch and near π."""
    axis = np.array([2.0, -1.0, 2.0]) / 3.0
    phi = error_to_rotation_vector(axis_angle_to_quat(axis, angle))
    np.testing.assert_allclose(np.linalg.norm(phi), angle, rtol=1e-12)
    np.testing.assert_allclose(phi / np.linalg.norm(phi), axis, atol=1e-12)

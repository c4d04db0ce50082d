"""Quaternion algebra: group identities, rotation-matrix properties, axis-angle, slerp."""

from __future__ import annotations

import numpy as np
import pytest

from sc_envs.dynamics.quaternion import (
    QUAT_IDENTITY,
    attitude_error_angle_rad,
    axis_angle_to_quat,
    error_quaternion,
    error_to_rotation_vector,
    quat_canonical,
    quat_conjugate,
    quat_kinematics,
    quat_left_matrix,
    quat_multiply,
    quat_normalize,
    quat_right_matrix,
    quat_to_axis_angle,
    quat_to_rotation_matrix,
    random_quaternion,
    rotate_vector,
    rotation_vector_to_quat,
    slerp,
)
from sc_envs.dynamics.vectors import cross, skew

N = 200


@pytest.fixture
def rng():
    return np.random.default_rng(20210521)


def _angle_between(qa, qb):
    """Rotation angle between attitudes from R matrices (independent of the quaternion maps)."""
    r = np.swapaxes(quat_to_rotation_matrix(qa), -1, -2) @ quat_to_rotation_matrix(qb)
    cos = np.clip((np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    return np.arccos(cos)


def test_skew_is_cross_product(rng):
    a, b = rng.standard_normal((2, N, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(cross(a[0], b), np.cross(a[0], b), atol=1e-15)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", skew(a), b), np.cross(a, b), atol=1e-14)
    np.testing.assert_array_equal(skew(a), -np.swapaxes(skew(a), -1, -2))


@pytest.mark.parametrize("shape", [(3,), (29, 3), (2, 5, 3), (0, 3)])
def test_skew_entries_are_the_components_and_their_negations_bit_for_bit(rng, shape):
    """v^x = [[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]] exactly: the entries are copies and
    negations (signed zeros, infinities and NaNs carried as negation carries them), any
    leading shape, a fresh C-contiguous float64 array."""
    v = rng.standard_normal(shape)
    flat = v.reshape(-1)
    flat[0::5], flat[1::7], flat[2::11], flat[3::13] = 0.0, -0.0, -np.inf, np.nan
    zero = np.zeros(shape[:-1])
    expected = np.stack([np.stack([zero, -v[..., 2], v[..., 1]], axis=-1),
                         np.stack([v[..., 2], zero, -v[..., 0]], axis=-1),
                         np.stack([-v[..., 1], v[..., 0], zero], axis=-1)], axis=-2)
    out = skew(v)
    assert out.shape == (*shape, 3) and out.dtype == np.float64 and out.flags.c_contiguous
    np.testing.assert_array_equal(out.view(np.uint64), expected.view(np.uint64))
    assert not np.shares_memory(out, v)


def test_product_is_associative_and_matches_matrix_forms(rng):
    qa, qb, qc = rng.standard_normal((3, N, 4))
    left = quat_multiply(quat_multiply(qa, qb), qc)
    right = quat_multiply(qa, quat_multiply(qb, qc))
    np.testing.assert_allclose(left, right, atol=1e-12)
    prod = quat_multiply(qa, qb)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", quat_left_matrix(qa), qb), prod,
                               atol=1e-13)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", quat_right_matrix(qb), qa), prod,
                               atol=1e-13)


def test_product_is_not_commutative():
    qx = axis_angle_to_quat([1.0, 0.0, 0.0], np.pi / 2)
    qy = axis_angle_to_quat([0.0, 1.0, 0.0], np.pi / 2)
    assert np.max(np.abs(quat_multiply(qx, qy) - quat_multiply(qy, qx))) > 0.5


def test_conjugate_is_inverse_and_identity_is_neutral(rng):
    q = random_quaternion(rng, (N,))
    ident = np.broadcast_to(QUAT_IDENTITY, q.shape)
    np.testing.assert_allclose(quat_multiply(q, quat_conjugate(q)), ident, atol=1e-15)
    np.testing.assert_allclose(quat_multiply(quat_conjugate(q), q), ident, atol=1e-15)
    np.testing.assert_allclose(quat_multiply(q, QUAT_IDENTITY), q, atol=0)
    np.testing.assert_allclose(quat_multiply(QUAT_IDENTITY, q), q, atol=0)
    np.testing.assert_allclose(error_quaternion(q, q), ident, atol=1e-15)
    np.testing.assert_allclose(error_quaternion(q, -q), -ident, atol=1e-15)


def test_error_quaternion_matches_matrix_of_2_65(rng):
    qd, q = random_quaternion(rng, (2, N))
    b1, b2, b3, b4 = np.moveaxis(qd, -1, 0)
    mat = np.stack(
        [
            np.stack([b4, b3, -b2, -b1], -1),
            np.stack([-b3, b4, b1, -b2], -1),
            np.stack([b2, -b1, b4, -b3], -1),
            np.stack([b1, b2, b3, b4], -1),
        ],
        -2,
    )
    np.testing.assert_allclose(error_quaternion(qd, q), np.einsum("nij,nj->ni", mat, q),
                               atol=1e-15)


def test_rotation_matrix_is_proper_orthonormal(rng):
    r = quat_to_rotation_matrix(random_quaternion(rng, (N,)))
    np.testing.assert_allclose(np.swapaxes(r, -1, -2) @ r, np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)


def test_sandwich_product_equals_rotation_matrix(rng):
    q = random_quaternion(rng, (N,))
    x = rng.standard_normal((N, 3))
    pure = np.concatenate([x, np.zeros((N, 1))], axis=-1)
    sandwich = quat_multiply(quat_multiply(q, pure), quat_conjugate(q))
    rx = np.einsum("nij,nj->ni", quat_to_rotation_matrix(q), x)
    np.testing.assert_allclose(sandwich[:, :3], rx, atol=1e-14)
    np.testing.assert_allclose(sandwich[:, 3], 0.0, atol=1e-14)
    np.testing.assert_allclose(rotate_vector(q, x), rx, atol=1e-14)


def test_rotation_is_counterclockwise_body_to_inertial():
    # The body x axis, rotated +90 deg about z, points along inertial +y.
    q = axis_angle_to_quat([0.0, 0.0, 2.0], np.pi / 2)
    np.testing.assert_allclose(rotate_vector(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    # Composition: q_a ⊗ q_b applies q_b first (body-fixed), then q_a.
    qa = axis_angle_to_quat([1.0, 0.0, 0.0], 0.3)
    qb = axis_angle_to_quat([0.0, 1.0, 0.0], -1.1)
    np.testing.assert_allclose(
        quat_to_rotation_matrix(quat_multiply(qa, qb)),
        quat_to_rotation_matrix(qa) @ quat_to_rotation_matrix(qb),
        atol=1e-15,
    )


def test_axis_angle_round_trip(rng):
    axis = rng.standard_normal((N, 3))
    angle = rng.uniform(-np.pi, np.pi, N)
    angle[:3] = [0.0, 1e-12, np.pi]
    q = axis_angle_to_quat(axis, angle)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    axis_out, angle_out = quat_to_axis_angle(q)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    # Negative angles come back as |θ| about -d; the identity as θ = 0.
    np.testing.assert_allclose(angle_out, np.abs(angle), atol=1e-15)
    expected = np.sign(angle)[:, None] * unit
    nonzero = angle != 0.0
    np.testing.assert_allclose(axis_out[nonzero], expected[nonzero], atol=1e-9)
    np.testing.assert_array_equal(axis_out[0], [1.0, 0.0, 0.0])
    # Both signs of q give the same axis and angle in [0, π].
    axis_neg, angle_neg = quat_to_axis_angle(-q[3:])
    np.testing.assert_allclose(angle_neg, angle_out[3:], atol=1e-15)
    np.testing.assert_allclose(axis_neg, axis_out[3:], atol=1e-15)
    assert np.all((angle_out >= 0) & (angle_out <= np.pi))


def test_axis_angle_rejects_zero_axis():
    with pytest.raises(ValueError, match="axis"):
        axis_angle_to_quat([0.0, 0.0, 0.0], 0.5)
    with pytest.raises(ValueError, match="axis"):
        axis_angle_to_quat([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [0.1, 0.2])


def test_rotation_vector_consistent_with_axis_angle(rng):
    q = random_quaternion(rng, (N,)) * rng.choice([-1.0, 1.0], (N, 1))
    axis, angle = quat_to_axis_angle(q)
    phi = error_to_rotation_vector(q)
    np.testing.assert_allclose(phi, axis * angle[:, None], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(phi, axis=-1), _angle_between(QUAT_IDENTITY, q),
                               atol=1e-7)
    np.testing.assert_allclose(quat_canonical(rotation_vector_to_quat(phi)), quat_canonical(q),
                               atol=1e-14)
    np.testing.assert_allclose(attitude_error_angle_rad(QUAT_IDENTITY, q), angle, atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-14, 1e-9, 1e-8, 1.0000001e-8, 1e-6, 1e-3])
def test_rotation_vector_near_identity_is_accurate(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    q = axis_angle_to_quat(axis, angle)
    phi = error_to_rotation_vector(q)
    np.testing.assert_allclose(phi, angle * axis, rtol=1e-14, atol=1e-300)
    # Small-angle relation used by the TVLQR error state: φ ≈ 2 q_e,v, error O(θ^3).
    np.testing.assert_allclose(phi, 2 * q[:3], rtol=0, atol=angle**3 / 10 + 1e-300)


def test_slerp_endpoints_and_shortest_path(rng):
    q0, q1 = random_quaternion(rng, (2, N))
    np.testing.assert_allclose(slerp(q0, q1, 0.0), q0, atol=1e-15)
    np.testing.assert_allclose(quat_canonical(slerp(q0, q1, 1.0)), quat_canonical(q1),
                               atol=1e-14)
    # Interpolating to -q1 (same rotation) gives the same path.
    s = rng.uniform(0, 1, N)
    np.testing.assert_allclose(slerp(q0, -q1, s), slerp(q0, q1, s), atol=1e-15)
    # The total rotation angle is at most π (shortest path).
    mid = slerp(q0, q1, 0.5)
    total = _angle_between(q0, q1)
    np.testing.assert_allclose(_angle_between(q0, mid), total / 2, atol=1e-7)


def test_slerp_has_constant_angular_rate(rng):
    q0, q1 = random_quaternion(rng, (2, 20))
    s = np.linspace(0.0, 1.0, 11)
    path = slerp(q0[:, None, :], q1[:, None, :], s)  # (20, 11, 4)
    assert path.shape == (20, 11, 4)
    total = attitude_error_angle_rad(q0, q1)
    np.testing.assert_allclose(attitude_error_angle_rad(q0[:, None, :], path),
                               s * total[:, None], atol=1e-13)
    # The axis is fixed: every intermediate error quaternion shares q0^+ q1's axis.
    axis_total, _ = quat_to_axis_angle(error_quaternion(q0, q1))
    phi = error_to_rotation_vector(error_quaternion(q0[:, None, :], path))
    np.testing.assert_allclose(phi, s[None, :, None] * total[:, None, None]
                               * axis_total[:, None, :], atol=1e-13)


@pytest.mark.parametrize("separation", [0.0, 1e-15, 1e-10, 1e-6])
def test_slerp_is_stable_for_close_quaternions(separation):
    q0 = quat_normalize([0.1, -0.2, 0.3, 0.9])
    q1 = quat_multiply(q0, axis_angle_to_quat([0.0, 1.0, 0.0], separation))
    out = slerp(q0, q1, np.linspace(0, 1, 5))
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(np.linalg.norm(out, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(attitude_error_angle_rad(q0, out),
                               np.linspace(0, 1, 5) * separation, rtol=1e-6, atol=1e-15)


def test_kinematics_is_half_product_and_preserves_norm(rng):
    q = random_quaternion(rng, (N,))
    omega = rng.uniform(-0.2, 0.2, (N, 3))
    qdot = quat_kinematics(q, omega)
    pure = np.concatenate([omega, np.zeros((N, 1))], axis=-1)
    np.testing.assert_allclose(qdot, 0.5 * quat_multiply(q, pure), atol=1e-16)
    np.testing.assert_allclose(np.sum(q * qdot, axis=-1), 0.0, atol=1e-16)
    # Constant ω: the exact solution q(t) = q0 ⊗ exp(ω t / 2) satisfies (2.69).
    t, dt = 3.0, 1e-5
    w = omega[0]

    def q_of(tt):
        return quat_multiply(q[0], rotation_vector_to_quat(w * tt))

    fd = (q_of(t + dt) - q_of(t - dt)) / (2 * dt)
    np.testing.assert_allclose(quat_kinematics(q_of(t), w), fd, atol=1e-11)


def test_normalize_and_canonical():
    q = quat_normalize([[0.0, 0.0, 0.0, -2.0], [1.0, 1.0, 1.0, 1.0]])
    np.testing.assert_allclose(q, [[0, 0, 0, -1], [0.5, 0.5, 0.5, 0.5]])
    np.testing.assert_allclose(quat_canonical(q), [[0, 0, 0, 1], [0.5, 0.5, 0.5, 0.5]])
    with pytest.raises(ValueError):
        quat_normalize([0.0, 0.0, 0.0, 0.0])


def test_batched_equals_loop(rng):
    qa, qb = random_quaternion(rng, (2, 7))
    x = rng.standard_normal((7, 3))
    s = rng.uniform(0, 1, 7)
    batched = [quat_multiply(qa, qb), quat_to_rotation_matrix(qa), rotate_vector(qa, x),
               error_to_rotation_vector(error_quaternion(qa, qb)), slerp(qa, qb, s),
               quat_kinematics(qa, x)]
    for i in range(7):
        single = [quat_multiply(qa[i], qb[i]), quat_to_rotation_matrix(qa[i]),
                  rotate_vector(qa[i], x[i]),
                  error_to_rotation_vector(error_quaternion(qa[i], qb[i])),
                  slerp(qa[i], qb[i], s[i]), quat_kinematics(qa[i], x[i])]
        for b, one in zip(batched, single):
            np.testing.assert_allclose(b[i], one, rtol=0, atol=1e-15)


def test_rotation_matrix_to_quat_inverts_2_68():
    from sc_envs.dynamics.quaternion import (
        quat_canonical,
        quat_to_rotation_matrix,
        random_quaternion,
        rotation_matrix_to_quat,
    )

    rng = np.random.default_rng(7)
    q = random_quaternion(rng, (500,))
    # Include each Shepperd branch: near-pi rotations about x, y, z and the identity.
    special = np.array([[1, 0, 0, 1e-3], [0, 1, 0, 1e-9], [0, 0, 1, 0.0], [0, 0, 0, 1.0]])
    q = np.concatenate([q, special / np.linalg.norm(special, axis=-1, keepdims=True)])
    back = rotation_matrix_to_quat(quat_to_rotation_matrix(q))
    np.testing.assert_allclose(back, quat_canonical(q), atol=1e-12)
    assert rotation_matrix_to_quat(quat_to_rotation_matrix(q).reshape(2, 252, 3, 3)).shape == (
        2, 252, 4)

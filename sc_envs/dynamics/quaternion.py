"""Unit-quaternion algebra, the one place in sc-envs that implements it (thesis Sec. 2.2).

Every function is a pure function on float64 arrays, batched over leading axes: a quaternion
has shape (..., 4), a 3-vector (..., 3), and leading axes broadcast with numpy's rules.

Notation:
    q = [q_v; q_s] = [q1, q2, q3, q4] = [d sin(θ/2), cos(θ/2)]   scalar-last, (2.58)
    d      unit rotation axis (3,) [-];  θ rotation angle [rad]
    a ⊗ b  Hamilton product (2.60);  q^+ = [-q_v; q_s] conjugate (2.64)
    x^×    cross-product (skew-symmetric) matrix, x^× y = x × y (``vectors.skew``)
    R(q)   body-to-inertial rotation, x_I = R(q) x_B (2.66)-(2.68)
    ω      body angular velocity w.r.t. the inertial frame, body coordinates [rad/s]
    φ      rotation vector φ = θ d [rad]
"""

from __future__ import annotations

import numpy as np

from sc_envs.dynamics.vectors import cross, skew

__all__ = [
    "QUAT_IDENTITY",
    "attitude_error_angle_rad",
    "axis_angle_to_quat",
    "error_quaternion",
    "error_to_rotation_vector",
    "quat_canonical",
    "quat_conjugate",
    "quat_kinematics",
    "quat_left_matrix",
    "quat_multiply",
    "quat_normalize",
    "quat_right_matrix",
    "quat_to_axis_angle",
    "quat_to_rotation_matrix",
    "random_quaternion",
    "rotate_vector",
    "rotation_matrix_to_quat",
    "rotation_vector_to_quat",
    "slerp",
]

#: Identity quaternion q^I of (2.63).
QUAT_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
QUAT_IDENTITY.setflags(write=False)

# Below this ratio ||q_v|| / |q_s| the rotation-vector map uses its first-order series,
# whose error (relative n^2/3 < 4e-17) is below float64 resolution.
_SMALL_ANGLE_RATIO = 1e-8


def _as_float(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64)


def quat_multiply(qa, qb) -> np.ndarray:
    """Hamilton product qa ⊗ qb, implements (2.60).

    [qa_s qb_v + qb_s qa_v + qa_v × qb_v;  qa_s qb_s - qa_v · qb_v].

    Args:
        qa, qb: quaternions, shape (..., 4), broadcast against each other [-].

    Returns:
        Product, shape (..., 4) [-].
    """
    qa, qb = _as_float(qa), _as_float(qb)
    va, sa = qa[..., :3], qa[..., 3:]
    vb, sb = qb[..., :3], qb[..., 3:]
    vec = sa * vb + sb * va + cross(va, vb)
    scalar = sa * sb - np.sum(va * vb, axis=-1, keepdims=True)
    return np.concatenate([vec, scalar], axis=-1)


def quat_left_matrix(q) -> np.ndarray:
    """Matrix L(q) with q ⊗ p = L(q) p, implements (2.61).

    Args:
        q: quaternions, shape (..., 4) [-].

    Returns:
        [[q_s I + q_v^×, q_v], [-q_v^T, q_s]], shape (..., 4, 4) [-].
    """
    q = _as_float(q)
    out = np.empty((*q.shape[:-1], 4, 4))
    out[..., :3, :3] = q[..., 3, None, None] * np.eye(3) + skew(q[..., :3])
    out[..., :3, 3] = q[..., :3]
    out[..., 3, :3] = -q[..., :3]
    out[..., 3, 3] = q[..., 3]
    return out


def quat_right_matrix(p) -> np.ndarray:
    """Matrix M(p) with q ⊗ p = M(p) q, implements (2.62).

    Args:
        p: quaternions, shape (..., 4) [-].

    Returns:
        [[p_s I - p_v^×, p_v], [-p_v^T, p_s]], shape (..., 4, 4) [-].
    """
    p = _as_float(p)
    out = np.empty((*p.shape[:-1], 4, 4))
    out[..., :3, :3] = p[..., 3, None, None] * np.eye(3) - skew(p[..., :3])
    out[..., :3, 3] = p[..., :3]
    out[..., 3, :3] = -p[..., :3]
    out[..., 3, 3] = p[..., 3]
    return out


def quat_conjugate(q) -> np.ndarray:
    """Conjugate q^+ = [-q_v; q_s], the inverse of a unit quaternion, implements (2.64).

    Args:
        q: quaternions, shape (..., 4) [-].

    Returns:
        Conjugates, shape (..., 4) [-].
    """
    q = _as_float(q)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_normalize(q) -> np.ndarray:
    """Scale quaternions to unit norm.

    Args:
        q: quaternions, shape (..., 4), nonzero [-].

    Returns:
        q / ||q||, shape (..., 4) [-].

    Raises:
        ValueError: if any quaternion has zero (or non-finite) norm.
    """
    q = _as_float(q)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm) & (norm > 0)):
        raise ValueError("quat_normalize: quaternion with zero or non-finite norm")
    return q / norm


def quat_canonical(q) -> np.ndarray:
    """Pick the sign of q (q and -q are the same rotation, (2.59)) so that q_s >= 0.

    Quaternions with q_s = 0 exactly (θ = π) are returned unchanged.

    Args:
        q: quaternions, shape (..., 4) [-].

    Returns:
        Sign-fixed quaternions, shape (..., 4) [-].
    """
    q = _as_float(q)
    return np.where(q[..., 3:] < 0, -q, q)


def quat_to_rotation_matrix(q) -> np.ndarray:
    """Body-to-inertial rotation matrix R = I + 2 q_v^× (q_s I + q_v^×), implements (2.68).

    Args:
        q: unit quaternions, shape (..., 4) [-].

    Returns:
        R(q), shape (..., 3, 3), such that x_I = R(q) x_B [-].
    """
    q = _as_float(q)
    qv_x = skew(q[..., :3])
    inner = q[..., 3, None, None] * np.eye(3) + qv_x
    return np.eye(3) + 2.0 * qv_x @ inner


def rotation_matrix_to_quat(rot) -> np.ndarray:
    """Unit quaternion of a body-to-inertial rotation matrix, the inverse of (2.68).

    Shepperd's method: of the four equivalent formulas, use the one whose pivot
    (4 q_i^2 from the trace and diagonal) is largest, so no division by a small number.

    Args:
        rot: rotation matrices ^I R^B, shape (..., 3, 3) [-].

    Returns:
        Canonical unit quaternions (q_s >= 0), shape (..., 4) [-].
    """
    rot = _as_float(rot)
    r = rot.reshape(-1, 3, 3)
    trace = np.einsum("nii->n", r)
    pivots = np.stack([r[:, 0, 0], r[:, 1, 1], r[:, 2, 2], trace], axis=-1)
    best = np.argmax(pivots, axis=-1)
    q = np.empty((r.shape[0], 4))
    # With R = I + 2 q_v^x (q_s I + q_v^x): R_ij - R_ji = 4 q_s eps_ijk q_k and
    # R_ij + R_ji = 4 q_i q_j (i != j); 4 q_i^2 = 1 + 2 R_ii - trace, 4 q_s^2 = 1 + trace.
    skew_part = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0],
                          r[:, 1, 0] - r[:, 0, 1]], axis=-1)
    sym01, sym02, sym12 = r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]
    for i in range(3):
        sel = best == i
        if not np.any(sel):
            continue
        qi = 0.5 * np.sqrt(np.maximum(1.0 + 2.0 * r[sel, i, i] - trace[sel], 0.0))
        others = {0: (sym01, sym02), 1: (sym01, sym12), 2: (sym02, sym12)}[i]
        idx = [j for j in range(3) if j != i]
        q[sel, i] = qi
        q[sel, idx[0]] = others[0][sel] / (4.0 * qi)
        q[sel, idx[1]] = others[1][sel] / (4.0 * qi)
        q[sel, 3] = skew_part[sel, i] / (4.0 * qi)
    sel = best == 3
    qs = 0.5 * np.sqrt(np.maximum(1.0 + trace[sel], 0.0))
    q[sel, :3] = skew_part[sel] / (4.0 * qs[:, None])
    q[sel, 3] = qs
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return quat_canonical(q).reshape(*rot.shape[:-2], 4)


def rotate_vector(q, x_body) -> np.ndarray:
    """Express a body-frame vector in the inertial frame, [x_I; 0] = q ⊗ [x_B; 0] ⊗ q^+ (2.67).

    Evaluated as R(q) x_B = x + 2 q_s (q_v × x) + 2 q_v × (q_v × x), i.e. (2.68) applied
    without forming the matrix.

    Args:
        q: unit quaternions, shape (..., 4) [-].
        x_body: vectors in body coordinates, shape (..., 3) [any unit].

    Returns:
        Vectors in inertial coordinates, shape (..., 3) [unit of x_body].
    """
    q, x = _as_float(q), _as_float(x_body)
    qv, qs = q[..., :3], q[..., 3:]
    t = cross(qv, x)
    return x + 2.0 * qs * t + 2.0 * cross(qv, t)


def error_quaternion(q_desired, q) -> np.ndarray:
    """Error quaternion q_e = q_desired^+ ⊗ q, implements (2.65).

    q_e is the rotation from the desired body frame to the actual one; it is the identity
    when q equals q_desired (up to sign).

    Args:
        q_desired: desired attitudes, shape (..., 4) [-].
        q: actual attitudes, shape (..., 4) [-].

    Returns:
        q_e, shape (..., 4) [-].
    """
    return quat_multiply(quat_conjugate(q_desired), q)


def axis_angle_to_quat(axis, angle_rad) -> np.ndarray:
    """Quaternion of a rotation by ``angle_rad`` about ``axis``, implements (2.58).

    Args:
        axis: rotation axes, shape (..., 3), normalised here (any nonzero length) [-].
        angle_rad: rotation angles θ, shape (...) or scalar, counterclockwise positive [rad].

    Returns:
        [d sin(θ/2), cos(θ/2)], shape (..., 4) [-].

    Raises:
        ValueError: if an axis has zero (or non-finite) length.
    """
    axis = _as_float(axis)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm) & (norm > 0)):
        raise ValueError("axis_angle_to_quat: rotation axis must be a nonzero finite vector")
    half = 0.5 * _as_float(angle_rad)[..., None]
    vec = axis / norm * np.sin(half)
    scalar = np.cos(half)
    vec, scalar = np.broadcast_arrays(vec, scalar)
    return np.concatenate([vec, scalar[..., :1]], axis=-1)


def quat_to_axis_angle(q) -> tuple[np.ndarray, np.ndarray]:
    """Euler axis and angle of a quaternion, the inverse of (2.58), with θ in [0, π].

    The sign of q is fixed first (q_s >= 0) so the shorter of the two equivalent rotations
    is returned; θ = 2 atan2(||q_v||, q_s), accurate for small and large angles alike. For
    the identity (q_v = 0) the axis is undefined and [1, 0, 0] is returned with θ = 0.

    Args:
        q: unit quaternions, shape (..., 4) [-].

    Returns:
        (axis, angle_rad): unit axes, shape (..., 3) [-], and angles, shape (...) [rad].
    """
    q = quat_canonical(q)
    qv, qs = q[..., :3], q[..., 3]
    norm_v = np.linalg.norm(qv, axis=-1)
    angle = 2.0 * np.arctan2(norm_v, qs)
    is_identity = norm_v == 0.0
    safe_norm = np.where(is_identity, 1.0, norm_v)
    axis = np.where(is_identity[..., None], np.array([1.0, 0.0, 0.0]), qv / safe_norm[..., None])
    return axis, angle


def error_to_rotation_vector(q_e) -> np.ndarray:
    """Rotation vector φ = θ d of an error quaternion, the map h of App. B.4 / (B.25).

    Shortest rotation: q_e is sign-fixed (q_s >= 0) so ||φ|| = θ in [0, π]. For small
    errors φ = 2 q_e,v / q_e,s + O(θ^3) ≈ 2 q_e,v, which is why the TVLQR error state (B.25)
    can use φ in place of the quaternion error. The map is invariant to the scale of q_e.

    Args:
        q_e: error quaternions (e.g. from ``error_quaternion``), shape (..., 4) [-].

    Returns:
        φ, shape (..., 3) [rad].
    """
    q = quat_canonical(q_e)
    qv, qs = q[..., :3], q[..., 3]
    norm_v = np.linalg.norm(qv, axis=-1)
    small = norm_v < _SMALL_ANGLE_RATIO * np.abs(qs)
    safe_norm = np.where(small, 1.0, norm_v)
    safe_qs = np.where(small, qs, 1.0)
    # θ/||q_v|| = 2 atan2(n, s)/n = (2/s)(1 - n^2/(3 s^2) + ...); below the threshold the
    # correction is < 4e-17 relative, so 2/s is exact in float64.
    ratio = np.where(small, 2.0 / safe_qs, 2.0 * np.arctan2(norm_v, qs) / safe_norm)
    return qv * ratio[..., None]


def rotation_vector_to_quat(phi) -> np.ndarray:
    """Unit quaternion of the rotation vector φ = θ d, the inverse of ``error_to_rotation_vector``.

    Args:
        phi: rotation vectors, shape (..., 3) [rad].

    Returns:
        [sin(θ/2) φ/θ, cos(θ/2)], shape (..., 4), with q_s >= 0 when θ <= π [-].
    """
    phi = _as_float(phi)
    angle = np.linalg.norm(phi, axis=-1)
    # sin(θ/2)/θ = sinc(θ/(2π))/2 with numpy's normalised sinc, smooth through θ = 0.
    vec = phi * (0.5 * np.sinc(angle / (2.0 * np.pi)))[..., None]
    return np.concatenate([vec, np.cos(0.5 * angle)[..., None]], axis=-1)


def attitude_error_angle_rad(q_desired, q) -> np.ndarray:
    """Angle of the rotation between two attitudes, θ(q_desired^+ ⊗ q) in [0, π].

    Args:
        q_desired, q: unit quaternions, shape (..., 4) [-].

    Returns:
        Angles, shape (...) [rad].
    """
    q_e = error_quaternion(q_desired, q)
    return 2.0 * np.arctan2(np.linalg.norm(q_e[..., :3], axis=-1), np.abs(q_e[..., 3]))


def slerp(q0, q1, s) -> np.ndarray:
    """Spherical linear interpolation (Shoemake 1985) along the shortest path.

    slerp(s) = [sin((1-s)Ω) q0 + sin(sΩ) q1'] / sin Ω, with q1' = ±q1 chosen so that
    q0 · q1' >= 0 and Ω the angle between q0 and q1' in R^4 (half the rotation angle).
    The rotation rate is constant in s: the angle from q0 to slerp(s) is s times the total.
    Ω is computed as 2 atan2(||q1'-q0||, ||q1'+q0||), and sin(aΩ)/sin(Ω) through the
    normalised sinc, so the result stays accurate when q0 ≈ q1 (it tends to linear
    interpolation). The output is renormalised against rounding.

    Args:
        q0, q1: unit quaternions, shape (..., 4) [-].
        s: interpolation parameter(s) in [0, 1], scalar or shape (...) broadcasting
            against the quaternions' leading axes [-].

    Returns:
        Interpolated unit quaternions, shape broadcast((...), s.shape) + (4,) [-].
    """
    q0, q1 = _as_float(q0), _as_float(q1)
    s = _as_float(s)[..., None]
    q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)
    omega = 2.0 * np.arctan2(
        np.linalg.norm(q1 - q0, axis=-1, keepdims=True),
        np.linalg.norm(q1 + q0, axis=-1, keepdims=True),
    )

    def sin_ratio(a):
        # sin(aΩ)/sin(Ω) = a sinc(aΩ/π)/sinc(Ω/π); Ω <= π/2 here, so sinc(Ω/π) >= 2/π.
        return a * np.sinc(a * omega / np.pi) / np.sinc(omega / np.pi)

    out = sin_ratio(1.0 - s) * q0 + sin_ratio(s) * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def quat_kinematics(q, omega) -> np.ndarray:
    """Quaternion rate q̇ = 1/2 q ⊗ [ω; 0], implements (2.69) / (B.19).

    Args:
        q: attitudes, shape (..., 4) [-].
        omega: body angular velocity ω in body coordinates, shape (..., 3) [rad/s].

    Returns:
        q̇ = 1/2 [q_s ω + q_v × ω; -q_v · ω], shape (..., 4) [1/s].
    """
    q, omega = _as_float(q), _as_float(omega)
    qv, qs = q[..., :3], q[..., 3:]
    vec = 0.5 * (qs * omega + cross(qv, omega))
    qdot = np.empty((*vec.shape[:-1], 4))
    qdot[..., :3] = vec
    qdot[..., 3] = -0.5 * (qv * omega).sum(axis=-1)
    return qdot


def random_quaternion(rng: np.random.Generator, shape: tuple[int, ...] = ()) -> np.ndarray:
    """Unit quaternions uniformly distributed over the rotations (normalised 4-D Gaussians).

    Args:
        rng: the only source of randomness.
        shape: leading batch shape.

    Returns:
        Canonical (q_s >= 0) unit quaternions, shape (*shape, 4) [-].
    """
    q = rng.standard_normal((*tuple(shape), 4))
    return quat_canonical(q / np.linalg.norm(q, axis=-1, keepdims=True))

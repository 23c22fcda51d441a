"""Rotations, quaternions and the frame conventions of the whole package, written down once.

Conventions
-----------
- Navigation frame ``n``: local-level North-East-Down (NED). Body frame ``b``: Forward-Right-Down
  (FRD), SNAME notation as in Hegrenæs et al. (2008) Table I.
- ``R_a_b`` maps vectors resolved in frame b into frame a: ``v_a = R_a_b @ v_b`` (an active
  rotation taking a's axes onto b's). ``R_n_b`` is the body attitude.
- Quaternions are Hamilton, scalar last ``[x, y, z, w]`` (ROS and scipy order). ``q_a_b``
  represents ``R_a_b``; the product ``q_a_c = quat_multiply(q_a_b, q_b_c)`` composes like
  ``R_a_c = R_a_b @ R_b_c``.
- Euler angles are ZYX (yaw-pitch-roll): ``R_n_b = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.
- ROS interfaces use ENU world / FLU body frames (REP-103). ``R_ENU_NED`` and ``R_FLU_FRD`` are
  proper rotations (det +1, each its own inverse), so rotation vectors and covariances transform
  with them like ordinary vectors.

Every function accepts a single item or a stack along leading axes (shape ``(..., 3)``,
``(..., 4)``, ``(..., 3, 3)``) and raises ``ValueError`` naming the argument on a bad shape.
"""

import math

import numpy as np

R_ENU_NED = np.array([[0.0, 1.0, 0.0],
                      [1.0, 0.0, 0.0],
                      [0.0, 0.0, -1.0]])
"""Maps NED-resolved vectors to ENU (and back: it is its own inverse)."""

R_FLU_FRD = np.diag([1.0, -1.0, -1.0])
"""Maps FRD-resolved body vectors to FLU (and back)."""


def _vectors(name, v, n):
    v = np.asarray(v, dtype=float)
    if v.ndim < 1 or v.shape[-1] != n:
        raise ValueError(f'{name} must have shape (..., {n}), got {v.shape}')
    return v


def _matrices(name, m):
    m = np.asarray(m, dtype=float)
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise ValueError(f'{name} must have shape (..., 3, 3), got {m.shape}')
    return m


def skew(v):
    """Skew-symmetric matrix ``S(v)`` with ``S(v) @ w == cross(v, w)``.

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    v = _vectors('v', v, 3)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def quat_normalize(q):
    """Normalize to a unit quaternion with scalar part >= 0 (canonical sign), (..., 4)."""
    q = _vectors('q', q, 4)
    if q.ndim == 1:
        return np.array(_normalized(*q.tolist()))
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm == 0.0) or not np.all(np.isfinite(norm)):
        raise ValueError('q must be finite and non-zero')
    q = q / norm
    return np.where(q[..., 3:4] < 0.0, -q, q)


# Single items (the message adapters at 10-100 Hz) take these float paths: the same operations
# in the same order as the stacked code, so both give the same bits (a test checks it).

def _normalized(x, y, z, w):
    norm = math.sqrt(x * x + y * y + z * z + w * w)  # math on floats: numpy scalars cost more
    if norm == 0.0 or not math.isfinite(norm):
        raise ValueError('q must be finite and non-zero')
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return (-x, -y, -z, -w) if w < 0.0 else (x, y, z, w)


def _rotation(x, y, z, w):
    return [[1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
            [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
            [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)]]


def _shepperd(R):
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
    trace = r00 + r11 + r22
    cand = (1.0 + 2.0 * r00 - trace, 1.0 + 2.0 * r11 - trace, 1.0 + 2.0 * r22 - trace,
            1.0 + trace)
    k = max(range(4), key=cand.__getitem__)  # the first largest, as argmax
    big = math.sqrt(max(cand[k], 0.0))
    s = 0.5 / big
    q = ((0.5 * big, (r10 + r01) * s, (r02 + r20) * s, (r21 - r12) * s),
         ((r10 + r01) * s, 0.5 * big, (r21 + r12) * s, (r02 - r20) * s),
         ((r02 + r20) * s, (r21 + r12) * s, 0.5 * big, (r10 - r01) * s),
         ((r21 - r12) * s, (r02 - r20) * s, (r10 - r01) * s, 0.5 * big))[k]
    return _normalized(*q)


GIMBAL_LOCK = 1.0 - 1e-12
"""|R_n_b[2, 0]| beyond which pitch is ±90°: roll is returned as 0, the heading all yaw."""


def quat_to_rotmat_floats(x, y, z, w):
    """``quat_to_rotmat`` of one xyzw quaternion in floats: nested lists, row-major."""
    return _rotation(*_normalized(x, y, z, w))


def roll_pitch_floats(x, y, z, w):
    """``quat_to_euler``'s roll and pitch (rad) of one xyzw quaternion, as floats.

    numpy's own arcsin and arctan2 on the scalars: the same bits as the array path (libm's
    differ from them in the last place).
    """
    R = _rotation(*_normalized(x, y, z, w))
    s = R[2][0]
    pitch = -float(np.arcsin(min(max(s, -1.0), 1.0)))
    roll = 0.0 if abs(s) > GIMBAL_LOCK else float(np.arctan2(R[2][1], R[2][2]))
    return roll, pitch


def rotmat_to_quat_floats(R):
    """``rotmat_to_quat`` of one rotation given as nested rows of floats: an xyzw tuple."""
    return _shepperd(R)


def matmul_floats(A, B):
    """Product of two 3x3 matrices given as nested rows of floats."""
    return [[a[0] * B[0][j] + a[1] * B[1][j] + a[2] * B[2][j] for j in range(3)] for a in A]


def transposed_floats(R):
    """Transpose of a 3x3 matrix given as nested rows of floats."""
    return [list(col) for col in zip(*R, strict=True)]


def apply_floats(R, v):
    """``R @ v`` of a 3x3 (nested rows) and a 3-sequence, in floats."""
    return [r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in R]


def quat_multiply_floats(a, b):
    """``quat_multiply`` of two xyzw quaternions given as 4-sequences of floats: a tuple."""
    x1, y1, z1, w1 = a
    x2, y2, z2, w2 = b
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


def quat_multiply(q1, q2):
    """Hamilton product ``q1 ⊗ q2`` of xyzw quaternions; composes as ``R(q1) @ R(q2)``."""
    q1 = _vectors('q1', q1, 4)
    q2 = _vectors('q2', q2, 4)
    x1, y1, z1, w1 = np.moveaxis(q1, -1, 0)
    x2, y2, z2, w2 = np.moveaxis(q2, -1, 0)
    return np.stack([
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
    ], axis=-1)


def quat_conjugate(q):
    """Conjugate (the inverse of a unit quaternion): ``q_b_a`` from ``q_a_b``."""
    q = _vectors('q', q, 4)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def quat_to_rotmat(q):
    """Rotation matrix ``R_a_b`` of a unit xyzw quaternion ``q_a_b``; shape (..., 3, 3)."""
    q = _vectors('q', q, 4)
    if q.ndim == 1:
        return np.array(_rotation(*_normalized(*q.tolist())))
    q = quat_normalize(q)
    x, y, z, w = np.moveaxis(q, -1, 0)
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 0, 1] = 2.0 * (x * y - z * w)
    R[..., 0, 2] = 2.0 * (x * z + y * w)
    R[..., 1, 0] = 2.0 * (x * y + z * w)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 1, 2] = 2.0 * (y * z - x * w)
    R[..., 2, 0] = 2.0 * (x * z - y * w)
    R[..., 2, 1] = 2.0 * (y * z + x * w)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def rotmat_to_quat(R):
    """Canonical xyzw quaternion (scalar part >= 0) of a rotation matrix, shape (..., 4).

    Uses Shepperd's method: the largest of the four squared components is found first, so the
    result is accurate for every rotation (no division by a small scalar part near 180°).
    """
    R = _matrices('R', R)
    if R.ndim == 2:
        return np.array(_shepperd(R.tolist()))
    trace = np.trace(R, axis1=-2, axis2=-1)
    # 4 * squared component, for x, y, z, w.
    cand = np.stack([
        1.0 + 2.0 * R[..., 0, 0] - trace,
        1.0 + 2.0 * R[..., 1, 1] - trace,
        1.0 + 2.0 * R[..., 2, 2] - trace,
        1.0 + trace,
    ], axis=-1)
    k = np.argmax(cand, axis=-1)
    big = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 0.0))
    s = 0.5 / big
    d21, d12 = R[..., 2, 1], R[..., 1, 2]
    d02, d20 = R[..., 0, 2], R[..., 2, 0]
    d10, d01 = R[..., 1, 0], R[..., 0, 1]
    options = np.stack([
        np.stack([0.5 * big, (d10 + d01) * s, (d02 + d20) * s, (d21 - d12) * s], axis=-1),
        np.stack([(d10 + d01) * s, 0.5 * big, (d21 + d12) * s, (d02 - d20) * s], axis=-1),
        np.stack([(d02 + d20) * s, (d21 + d12) * s, 0.5 * big, (d10 - d01) * s], axis=-1),
        np.stack([(d21 - d12) * s, (d02 - d20) * s, (d10 - d01) * s, 0.5 * big], axis=-1),
    ], axis=-2)
    q = np.take_along_axis(options, k[..., None, None], axis=-2)[..., 0, :]
    return quat_normalize(q)


def euler_to_rotmat(roll, pitch, yaw):
    """``R_n_b = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (ZYX), angles in radians; shape (..., 3, 3)."""
    roll, pitch, yaw = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                             for a in (roll, pitch, yaw)))
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    R = np.empty(roll.shape + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def rotmat_to_euler(R):
    """ZYX Euler angles ``(roll, pitch, yaw)`` in radians from ``R_n_b``.

    Yaw is in (-π, π]; pitch in [-π/2, π/2]. At pitch ±90° (gimbal lock) roll is returned as 0
    and the whole heading goes to yaw.
    """
    R = _matrices('R', R)
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    locked = np.abs(R[..., 2, 0]) > GIMBAL_LOCK
    roll = np.where(locked, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    yaw = np.where(locked, np.arctan2(-R[..., 0, 1], R[..., 1, 1]),
                   np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return roll, pitch, yaw


def euler_to_quat(roll, pitch, yaw):
    """Quaternion ``q_n_b`` (xyzw) of ZYX Euler angles in radians."""
    return rotmat_to_quat(euler_to_rotmat(roll, pitch, yaw))


def quat_to_euler(q):
    """ZYX Euler angles ``(roll, pitch, yaw)`` in radians of an xyzw quaternion ``q_n_b``."""
    return rotmat_to_euler(quat_to_rotmat(q))


def rotvec_to_quat(phi):
    """Quaternion of a rotation vector (axis × angle, radians), exact for any angle.

    The small-angle branch uses the Taylor series so that ``phi`` near zero keeps full
    precision (needed by attitude updates at IMU rate).
    """
    phi = _vectors('phi', phi, 3)
    angle = np.linalg.norm(phi, axis=-1, keepdims=True)
    small = angle < 1e-6
    half = 0.5 * angle
    safe = np.where(small, 1.0, angle)
    k = np.where(small, 0.5 - angle ** 2 / 48.0, np.sin(half) / safe)
    return np.concatenate([phi * k, np.cos(half)], axis=-1)


def quat_to_rotvec(q):
    """Rotation vector (radians, angle in [0, π]) of an xyzw quaternion."""
    q = quat_normalize(q)
    xyz, w = q[..., :3], q[..., 3:4]
    s = np.linalg.norm(xyz, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, w)
    small = s < 1e-9
    k = np.where(small, 2.0 / np.where(w == 0.0, 1.0, w), angle / np.where(small, 1.0, s))
    return xyz * k


def rotvec_to_rotmat(phi):
    """Rotation matrix of a rotation vector (Rodrigues), shape (..., 3, 3)."""
    return quat_to_rotmat(rotvec_to_quat(phi))


def attitude_ned_to_enu(R_n_b):
    """``R_enu_flu`` from the NED/FRD attitude ``R_n_b`` (and back: the map is an involution)."""
    return R_ENU_NED @ _matrices('R_n_b', R_n_b) @ R_FLU_FRD


def rotate_covariance(R, P):
    """``R P Rᵀ``: a covariance resolved in b re-resolved in a, for ``R = R_a_b``.

    ``R`` and ``P`` are square of the same size (a block-diagonal ``R`` rotates stacked
    vectors, e.g. a 6x6 pose covariance).
    """
    R = np.asarray(R, dtype=float)
    P = np.asarray(P, dtype=float)
    if R.ndim < 2 or R.shape[-1] != R.shape[-2] or P.shape[-2:] != R.shape[-2:]:
        raise ValueError(f'R and P must be square of one size, got {R.shape} and {P.shape}')
    return R @ P @ np.swapaxes(R, -1, -2)

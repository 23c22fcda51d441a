"""Field readers shared by the adapters: stamps, vectors, covariances (REP-145 semantics)."""

import math

import numpy as np

from model_aided_nav.core.frames import rotate_covariance
from msg_adapters.errors import MessageError

NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp):
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_to_sec(stamp):
    """Float seconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def sec_to_ns(t):
    """Integer nanoseconds of float seconds, rounded to the nearest nanosecond."""
    return int(round(float(t) * NS_PER_S))


def vector3(msg, field, finite=True):
    """Read an x/y/z message as ndarray (3,); ``MessageError`` if non-finite and ``finite``."""
    return np.array(vector3_floats(msg, field, finite))


def vector3_floats(msg, field, finite=True):
    """``vector3`` as a tuple of floats (the adapters' path at 10-100 Hz)."""
    v = float(msg.x), float(msg.y), float(msg.z)
    return finite3(v, field) if finite else v


def finite3(v, field):
    """``v``, three floats; ``MessageError`` naming ``field`` if one is not finite."""
    if not (math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])):
        raise MessageError(field, f'non-finite value {list(v)}')
    return v


def quaternion(msg, field):
    """Read a unit xyzw quaternion (4,); reject non-finite or far-from-unit values."""
    return np.array(quaternion_floats(msg, field))


def quaternion_floats(msg, field):
    """``quaternion`` as a tuple of floats: the same bits (the norm is summed in order)."""
    return unit_quaternion(float(msg.x), float(msg.y), float(msg.z), float(msg.w), field)


def unit_quaternion(x, y, z, w, field):
    """``quaternion_floats`` of four floats."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or abs(norm - 1.0) > 1e-3:
        raise MessageError(field, f'not a unit quaternion: {[x, y, z, w]}')
    return x / norm, y / norm, z / norm, w / norm


SYMMETRY_RTOL, SYMMETRY_ATOL = 1e-9, 1e-12
"""A covariance is symmetric when ``max |P - Pᵀ| <= RTOL max |P| + ATOL``."""


def covariance(values, n, field, block=0):
    """Read the ``block``-th n×n diagonal block of a row-major covariance, or ``None``.

    REP-145, per block: ``-1`` in the block's first element means "this block is not
    provided" (a DVL driver marks its unused angular block so, with -1 on its diagonal); an
    all-zero block means "unknown" (sensor_msgs). Both give ``None``. A non-finite, asymmetric
    or negative-variance block is a ``MessageError`` naming ``field``.
    """
    # Array methods, not np.any/np.all: this runs three times per fused state at 10 Hz in
    # several nodes, and the module functions' dispatch was most of its cost.
    flat = np.asarray(values, dtype=float).ravel()
    size = math.isqrt(flat.size)
    if size * size != flat.size or size < n * (block + 1):
        raise MessageError(field, f'expected a square covariance with an {n}x{n} block {block}, '
                                  f'got {flat.size} elements')
    s = slice(n * block, n * (block + 1))
    P = flat.reshape(size, size)[s, s].copy()
    largest = float(np.abs(P).max())  # NaN if any is NaN, inf if any is infinite
    if P[0, 0] == -1.0 or largest == 0.0:
        return None
    if not math.isfinite(largest):
        raise MessageError(field, f'non-finite covariance (block {block})')
    asymmetry = float(np.abs(P - P.T).max())
    if P.diagonal().min() < 0.0 or asymmetry > SYMMETRY_RTOL * largest + SYMMETRY_ATOL:
        raise MessageError(field, f'covariance block {block} is not symmetric with '
                                  'non-negative variances')
    return P


def sensor_covariance(values, n, field, block=0):
    """``(covariance or None, reason)`` of a driver's message: ``covariance`` that never raises.

    A malformed covariance costs the covariance, not the measurement: it reads as ``None``
    ("use the configured noise") with the reason it was not taken (``''`` when it was).
    """
    try:
        return covariance(values, n, field, block), ''
    except MessageError as err:
        return None, str(err)


def covariance_field(P, size):
    """Row-major float64 array (size²) of a (size, size) covariance; zeros ("unknown") if None."""
    if P is None:
        return np.zeros(size * size)
    return np.ascontiguousarray(P, dtype=float).reshape(size * size)


def not_provided(size):
    """Covariance array of a field whose data is not provided (REP-145: -1 in element 0)."""
    out = np.zeros(size * size)
    out[0] = -1.0
    return out


def rotated(R, P):
    """``R P Rᵀ``, or ``None`` for an unknown covariance."""
    return None if P is None else rotate_covariance(R, P)


def block_diag(*blocks):
    """Block-diagonal matrix of square blocks; a ``None`` block leaves zeros (unknown)."""
    sizes = [3 if b is None else np.shape(b)[0] for b in blocks]
    out = np.zeros((sum(sizes), sum(sizes)))
    start = 0
    for b, n in zip(blocks, sizes, strict=True):
        if b is not None:
            out[start:start + n, start:start + n] = b
        start += n
    return out

"""Strapdown INS mechanization in the local-level NED frame with geodetic position.

One pure step function, used by the fusion filter and the output predictor alike. The
continuous equations (Groves 2013, eqs. 5.46, 5.54, 5.56)::

    q̇_n_b = ½ q_n_b ⊗ ω_nb^b,          ω_nb^b = ω_ib^b - R_b_n (ω_ie^n + ω_en^n)
    v̇_eb^n = R_n_b f_ib^b + g^n(L, h) - (2 ω_ie^n + ω_en^n) × v_eb^n
    L̇ = v_N / (R_N + h),   λ̇ = v_E / ((R_E + h) cos L),   ḣ = -v_D

are integrated with classical RK4 between two IMU samples. sensor_msgs/Imu carries *sampled*
rates and specific forces, not increments, so RK4's midpoint stage needs the signals between
samples: a quadratic through the previous, current and next sample (``midpoint``), causal, so
the INS never waits for a future sample. On an hour of a simulated survey with turns, this
reproduces a noise-free IMU's trajectory to 0.3 m; linear interpolation leaves sub-µrad tilt
errors in every turn that the Schuler loop grows to 6 m.

The hot path is scalar Python (one step is ~4 small derivative evaluations at IMU rate);
``NavState`` is a named tuple of floats.

An IMU gap is crossed in steps of the nominal period holding the last sample
(``held_samples``), the filter's and the predictor's alike: one step across it was 9 m off
after 60 s on a slow turn, and NaN after a day.
"""

import math
from typing import NamedTuple

import numpy as np

from model_aided_nav.core import earth


class NavState(NamedTuple):
    """Nominal navigation state: geodetic position (rad, rad, m up), NED velocity, q_n_b (xyzw)."""

    lat: float
    lon: float
    h: float
    vn: float
    ve: float
    vd: float
    qx: float
    qy: float
    qz: float
    qw: float

    @classmethod
    def from_arrays(cls, lat, lon, h, v_eb_n, q_n_b):
        """Build from position scalars and (3,)/(4,) arrays; the quaternion is normalized."""
        q = np.asarray(q_n_b, dtype=float)
        q = q / np.linalg.norm(q)
        return cls(float(lat), float(lon), float(h), *map(float, v_eb_n), *map(float, q))

    @property
    def v_eb_n(self):
        """NED velocity, ndarray (3,)."""
        return np.array([self.vn, self.ve, self.vd])

    @property
    def q_n_b(self):
        """Attitude quaternion, ndarray (4,) xyzw."""
        return np.array([self.qx, self.qy, self.qz, self.qw])

    @property
    def R_n_b(self):
        """Attitude rotation matrix, ndarray (3, 3)."""
        return np.array(rotation(self.qx, self.qy, self.qz, self.qw))


def rotation(qx, qy, qz, qw):
    """``R_n_b`` of a unit quaternion as nested lists (row-major), scalar arithmetic."""
    return [[1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qz * qw),
             2.0 * (qx * qz + qy * qw)],
            [2.0 * (qx * qy + qz * qw), 1.0 - 2.0 * (qx * qx + qz * qz),
             2.0 * (qy * qz - qx * qw)],
            [2.0 * (qx * qz - qy * qw), 2.0 * (qy * qz + qx * qw),
             1.0 - 2.0 * (qx * qx + qy * qy)]]


def frame_rates(lat, h, vn, ve):
    """``(ω_ie^n, ω_en^n, R_N, R_E)`` at a position and velocity (tuples, rad/s; m).

    Scalar forms of ``core.earth.earth_rate_n`` and ``transport_rate_n`` (floats in, floats out).
    """
    sl, cl = math.sin(lat), math.cos(lat)
    R_N, R_E = earth.radii_of_curvature(lat)
    w_ie = (earth.OMEGA_IE * cl, 0.0, -earth.OMEGA_IE * sl)
    w_en = (ve / (R_E + h), -vn / (R_N + h), -ve * sl / cl / (R_E + h))
    return w_ie, w_en, R_N, R_E


def inertial_rate(s, values):
    """IMU ``values`` (ω, f) with ω_nb^b turned into ω_ib^b: ``+ R_b_n (ω_ie^n + ω_en^n)``.

    For rates derived from an AHRS's attitude (the rate of its attitude w.r.t. the
    navigation frame), which do not sense the earth's rotation as gyros do.
    """
    w_ie, w_en, _, _ = frame_rates(s.lat, s.h, s.vn, s.ve)
    w = [a + b for a, b in zip(w_ie, w_en, strict=True)]
    R = rotation(s.qx, s.qy, s.qz, s.qw)
    return (values[0] + R[0][0] * w[0] + R[1][0] * w[1] + R[2][0] * w[2],
            values[1] + R[0][1] * w[0] + R[1][1] * w[1] + R[2][1] * w[2],
            values[2] + R[0][2] * w[0] + R[1][2] * w[1] + R[2][2] * w[2], *values[3:])


# Scalar constants of the Earth model for the derivative below: same floats, same operation
# order as ``earth.radii_of_curvature`` and ``earth.normal_gravity``, inlined because the
# derivative runs four times per IMU sample (a test checks that they agree to the last bit).
_E2, _1_E2, _A = earth.E2, 1.0 - earth.E2, earth.A
_W, _GE, _GK = earth.OMEGA_IE, earth.GAMMA_E, earth.K_SOMIGLIANA
_H1, _H2, _H3, _A2 = 2.0 / earth.A, 1.0 + earth.F + earth.M_GRAVITY, 2.0 * earth.F, earth.A ** 2
_sin, _cos, _sqrt = math.sin, math.cos, math.sqrt


def derivative(s, w, f):
    """Time derivative of ``NavState`` ``s`` for body rate ``w`` and specific force ``f``.

    ``w`` = ω_ib^b (rad/s) and ``f`` = f_ib^b (m/s²), bias-corrected, as 3-sequences.
    """
    return _derivative(s, (*w, *f))


def _derivative(s, m):
    """Return ``derivative`` of an IMU sample ``m`` (ω then f, 6 floats), as ``step`` asks."""
    lat, lon, h, vn, ve, vd, qx, qy, qz, qw = s
    sl, cl = _sin(lat), _cos(lat)
    s2 = sl ** 2
    denom = 1.0 - _E2 * s2
    R_E = _A / _sqrt(denom)
    R_N = R_E * _1_E2 / denom
    gravity = _GE * (1.0 + _GK * s2) / _sqrt(denom) * (
        1.0 - _H1 * (_H2 - _H3 * s2) * h + 3.0 * h ** 2 / _A2)
    w_ie0, w_ie2 = _W * cl, -_W * sl
    w_en0, w_en1, w_en2 = ve / (R_E + h), -vn / (R_N + h), -ve * sl / cl / (R_E + h)
    wx, wy, wz = w_ie0 + w_en0, w_en1, w_ie2 + w_en2
    r00, r01, r02 = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qz * qw), \
        2.0 * (qx * qz + qy * qw)
    r10, r11, r12 = 2.0 * (qx * qy + qz * qw), 1.0 - 2.0 * (qx * qx + qz * qz), \
        2.0 * (qy * qz - qx * qw)
    r20, r21, r22 = 2.0 * (qx * qz - qy * qw), 2.0 * (qy * qz + qx * qw), \
        1.0 - 2.0 * (qx * qx + qy * qy)
    w0, w1, w2, f0, f1, f2 = m
    p = w0 - (r00 * wx + r10 * wy + r20 * wz)
    q = w1 - (r01 * wx + r11 * wy + r21 * wz)
    r = w2 - (r02 * wx + r12 * wy + r22 * wz)
    c0, c1, c2 = 2.0 * w_ie0 + w_en0, w_en1, 2.0 * w_ie2 + w_en2
    return (vn / (R_N + h), ve / ((R_E + h) * cl), -vd,
            r00 * f0 + r01 * f1 + r02 * f2 - (c1 * vd - c2 * ve),
            r10 * f0 + r11 * f1 + r12 * f2 - (c2 * vn - c0 * vd),
            r20 * f0 + r21 * f1 + r22 * f2 + gravity - (c0 * ve - c1 * vn),
            0.5 * (qw * p + qy * r - qz * q), 0.5 * (qw * q + qz * p - qx * r),
            0.5 * (qw * r + qx * q - qy * p), -0.5 * (qx * p + qy * q + qz * r))


def midpoint(previous, a, b):
    """IMU signal halfway between samples ``a`` and ``b`` (6-sequences ω then f).

    The quadratic through ``previous``, ``a``, ``b`` (equal spacing), evaluated at the
    midpoint: ``-previous/8 + 3a/4 + 3b/8``; linear when there is no previous sample.
    """
    if previous is None:
        return [0.5 * (x + y) for x, y in zip(a, b, strict=True)]
    return [-0.125 * p + 0.75 * x + 0.375 * y for p, x, y in zip(previous, a, b, strict=True)]


def less_biases(values, b):
    """Return an IMU sample (ω_ib^b then f_ib^b) less the biases ``b`` (6 floats), as floats.

    Floats, not numpy scalars: the strapdown's scalar arithmetic costs twice as much in numpy
    scalars (each operation checks the floating-point flags), for the same results.
    """
    return (values[0] - b[0], values[1] - b[1], values[2] - b[2],
            values[3] - b[3], values[4] - b[4], values[5] - b[5])


def held_samples(previous, last, new, n):
    """Return ``(previous, a, b)`` of each of ``n`` steps from sample ``last`` to ``new``.

    One step (``n`` 1) is the interval between the two; across a gap, the first ``n - 1``
    steps hold ``last`` and the last one ends at ``new`` (``interval``'s arguments).
    """
    if n == 1:  # every IMU sample but those after a gap
        return ((previous, last, new),)
    steps = []
    for i in range(1, n + 1):
        steps.append((previous, last, new if i == n else last))
        previous = last
    return steps


def interval(previous, a, b, held=False):
    """Return the signal ``(start, middle, end)`` from sample ``a`` to sample ``b``.

    The middle by ``midpoint``. ``held``: the rates are the interval's mean, stamped at its
    end (rates derived from an AHRS's attitude): ``b``'s over the whole interval.
    """
    mid = midpoint(previous, a, b)
    if not held:
        return a, mid, b
    return (*b[:3], *a[3:]), (*b[:3], *mid[3:]), b


def corrected_interval(previous, a, b, biases, held=False):
    """``interval`` of the samples less the ``biases`` (6 floats), each by ``less_biases``.

    The filter's path at every IMU step: the three corrections and the signal in one call.
    """
    if previous is not None:
        previous = less_biases(previous, biases)
    return interval(previous, less_biases(a, biases), less_biases(b, biases), held)


def step(s, a, mid, b, dt):
    """Advance ``NavState`` ``s`` by ``dt`` seconds from IMU sample ``a`` to sample ``b``.

    Parameters
    ----------
    s : NavState
    a, mid, b : 6-sequences (ω_ib^b rad/s, f_ib^b m/s²), bias-corrected
        The signal at the start, middle (``midpoint``) and end of the interval.
    dt : float
        Interval, s (> 0).

    Returns
    -------
    NavState
        With the quaternion renormalized.
    """
    # The RK4 stages written out: zip and list comprehensions cost a third of the step.
    x0, x1, x2, x3, x4, x5, x6, x7, x8, x9 = s
    half = 0.5 * dt
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9 = k1 = _derivative(s, a)
    e0, e1, e2, e3, e4, e5, e6, e7, e8, e9 = k2 = _derivative((
        x0 + half * d0, x1 + half * d1, x2 + half * d2, x3 + half * d3, x4 + half * d4,
        x5 + half * d5, x6 + half * d6, x7 + half * d7, x8 + half * d8, x9 + half * d9), mid)
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9 = k3 = _derivative((
        x0 + half * e0, x1 + half * e1, x2 + half * e2, x3 + half * e3, x4 + half * e4,
        x5 + half * e5, x6 + half * e6, x7 + half * e7, x8 + half * e8, x9 + half * e9), mid)
    k4 = _derivative((
        x0 + dt * d0, x1 + dt * d1, x2 + dt * d2, x3 + dt * d3, x4 + dt * d4,
        x5 + dt * d5, x6 + dt * d6, x7 + dt * d7, x8 + dt * d8, x9 + dt * d9), b)
    c = dt / 6.0
    out = [x + c * (p + 2.0 * q + 2.0 * r + w)
           for x, p, q, r, w in zip(s, k1, k2, k3, k4, strict=True)]
    norm = math.sqrt(out[6] ** 2 + out[7] ** 2 + out[8] ** 2 + out[9] ** 2)
    return NavState(*out[:6], out[6] / norm, out[7] / norm, out[8] / norm, out[9] / norm)

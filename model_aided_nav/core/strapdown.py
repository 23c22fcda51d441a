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


def derivative(s, w, f):
    """Time derivative of ``NavState`` ``s`` for body rate ``w`` and specific force ``f``.

    ``w`` = ω_ib^b (rad/s) and ``f`` = f_ib^b (m/s²), bias-corrected, as 3-sequences.
    """
    lat, lon, h, vn, ve, vd, qx, qy, qz, qw = s
    w_ie, w_en, R_N, R_E = frame_rates(lat, h, vn, ve)
    wx, wy, wz = w_ie[0] + w_en[0], w_ie[1] + w_en[1], w_ie[2] + w_en[2]
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation(qx, qy, qz, qw)
    p = w[0] - (r00 * wx + r10 * wy + r20 * wz)
    q = w[1] - (r01 * wx + r11 * wy + r21 * wz)
    r = w[2] - (r02 * wx + r12 * wy + r22 * wz)
    c0, c1, c2 = 2.0 * w_ie[0] + w_en[0], 2.0 * w_ie[1] + w_en[1], 2.0 * w_ie[2] + w_en[2]
    return (vn / (R_N + h), ve / ((R_E + h) * math.cos(lat)), -vd,
            r00 * f[0] + r01 * f[1] + r02 * f[2] - (c1 * vd - c2 * ve),
            r10 * f[0] + r11 * f[1] + r12 * f[2] - (c2 * vn - c0 * vd),
            r20 * f[0] + r21 * f[1] + r22 * f[2] + earth.normal_gravity(lat, h)
            - (c0 * ve - c1 * vn),
            0.5 * (qw * p + qy * r - qz * q), 0.5 * (qw * q + qz * p - qx * r),
            0.5 * (qw * r + qx * q - qy * p), -0.5 * (qx * p + qy * q + qz * r))


def midpoint(previous, a, b):
    """IMU signal halfway between samples ``a`` and ``b`` (6-sequences ω then f).

    The quadratic through ``previous``, ``a``, ``b`` (equal spacing), evaluated at the
    midpoint: ``-previous/8 + 3a/4 + 3b/8``; linear when there is no previous sample.
    """
    if previous is None:
        return tuple(0.5 * (x + y) for x, y in zip(a, b, strict=True))
    return tuple(-0.125 * p + 0.75 * x + 0.375 * y for p, x, y in zip(previous, a, b,
                                                                        strict=True))


def _axpy(s, k, c):
    return tuple(x + c * d for x, d in zip(s, k, strict=True))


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
    k1 = derivative(s, a[:3], a[3:])
    k2 = derivative(_axpy(s, k1, 0.5 * dt), mid[:3], mid[3:])
    k3 = derivative(_axpy(s, k2, 0.5 * dt), mid[:3], mid[3:])
    k4 = derivative(_axpy(s, k3, dt), b[:3], b[3:])
    c = dt / 6.0
    out = [x + c * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
           for x, d1, d2, d3, d4 in zip(s, k1, k2, k3, k4, strict=True)]
    norm = math.sqrt(out[6] ** 2 + out[7] ** 2 + out[8] ** 2 + out[9] ** 2)
    return NavState(*out[:6], out[6] / norm, out[7] / norm, out[8] / norm, out[9] / norm)

"""A deliberately simple, independent strapdown integrator, used only to check the simulator.

Continuous-time NED mechanization (Groves eqs. 5.46, 5.54, 5.56) integrated with RK4 between IMU
samples. The RK4 midpoint needs the rate and specific force between two samples: a four-point
cubic through the neighbouring samples gives them to O(dt⁴), where linear interpolation's
O(dt²) error leaves sub-µrad tilt errors in every turn, which the Schuler loop turns into metres
within an hour. Scalar arithmetic throughout (an hour at 100 Hz must take seconds, not
minutes). It shares nothing with the simulator but ``core.earth``'s constants and gravity.
"""

import math

import numpy as np

from model_aided_nav.core import earth


def _derivative(s, w, f):
    lat, lon, h, vn, ve, vd, qx, qy, qz, qw = s
    sl, cl = math.sin(lat), math.cos(lat)
    denom = 1.0 - earth.E2 * sl * sl
    R_E = earth.A / math.sqrt(denom)
    R_N = R_E * (1.0 - earth.E2) / denom
    wie = (earth.OMEGA_IE * cl, 0.0, -earth.OMEGA_IE * sl)
    wen = (ve / (R_E + h), -vn / (R_N + h), -ve * sl / cl / (R_E + h))
    win = (wie[0] + wen[0], wie[1] + wen[1], wie[2] + wen[2])
    r00, r01, r02 = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)
    r10, r11, r12 = 2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)
    r20, r21, r22 = 2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)
    p = w[0] - (r00 * win[0] + r10 * win[1] + r20 * win[2])
    q = w[1] - (r01 * win[0] + r11 * win[1] + r21 * win[2])
    r = w[2] - (r02 * win[0] + r12 * win[1] + r22 * win[2])
    g = float(earth.normal_gravity(lat, h))
    c0, c1, c2 = 2 * wie[0] + wen[0], 2 * wie[1] + wen[1], 2 * wie[2] + wen[2]
    return (vn / (R_N + h), ve / ((R_E + h) * cl), -vd,
            r00 * f[0] + r01 * f[1] + r02 * f[2] - (c1 * vd - c2 * ve),
            r10 * f[0] + r11 * f[1] + r12 * f[2] - (c2 * vn - c0 * vd),
            r20 * f[0] + r21 * f[1] + r22 * f[2] + g - (c0 * ve - c1 * vn),
            0.5 * (qw * p + qy * r - qz * q), 0.5 * (qw * q + qz * p - qx * r),
            0.5 * (qw * r + qx * q - qy * p), -0.5 * (qx * p + qy * q + qz * r))


def _axpy(s, a, k):
    return tuple(si + a * ki for si, ki in zip(s, k, strict=True))


def integrate(t, omega, f, lat0, lon0, h0, v0_n, q0_n_b):
    """Integrate IMU samples (t (N,), omega (N,3), f (N,3)); returns (N, 10) states.

    State columns: lat, lon, h, v_n (3), q_n_b (xyzw). Samples must be (near) uniform.
    """
    imu = np.hstack([omega, f])
    # Midpoint values: cubic through k-1..k+2 inside, linear at the two ends.
    mid = 0.5 * (imu[:-1] + imu[1:])
    mid[1:-1] = (-imu[:-3] + 9.0 * imu[1:-2] + 9.0 * imu[2:-1] - imu[3:]) / 16.0
    samples, mids = imu.tolist(), mid.tolist()
    state = (lat0, lon0, h0, *map(float, v0_n), *map(float, q0_n_b))
    out = np.empty((len(t), 10))
    out[0] = state
    for k in range(len(t) - 1):
        dt = float(t[k + 1] - t[k])
        a, m, b = samples[k], mids[k], samples[k + 1]
        k1 = _derivative(state, a[:3], a[3:])
        k2 = _derivative(_axpy(state, 0.5 * dt, k1), m[:3], m[3:])
        k3 = _derivative(_axpy(state, 0.5 * dt, k2), m[:3], m[3:])
        k4 = _derivative(_axpy(state, dt, k3), b[:3], b[3:])
        state = tuple(s + dt / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
                      for s, d1, d2, d3, d4 in zip(state, k1, k2, k3, k4, strict=True))
        norm = math.sqrt(sum(x * x for x in state[6:]))
        state = state[:6] + tuple(x / norm for x in state[6:])
        out[k + 1] = state
    return out

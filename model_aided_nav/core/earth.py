"""WGS-84 Earth model: radii of curvature, normal gravity, earth and transport rate, geodesy.

Notation follows Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation
Systems* (2nd ed., 2013), ch. 2: geodetic latitude ``lat`` (L), longitude ``lon`` (λ) in radians,
ellipsoidal height ``h`` in metres (positive up; a vehicle's depth is about ``-h``). Local NED
positions ``p_n`` are metres on the tangent plane at a ``Datum``.

Constants are those of NIMA TR8350.2 (WGS-84, 3rd ed.): a, 1/f, ω_ie, GM, and the Somigliana
constants γ_e, k, m.
"""

from dataclasses import dataclass
import math

import numpy as np

A = 6378137.0
"""Semi-major axis, m."""
F = 1.0 / 298.257223563
"""Flattening."""
B = A * (1.0 - F)
"""Semi-minor axis, m."""
E2 = F * (2.0 - F)
"""First eccentricity squared."""
OMEGA_IE = 7.292115e-5
"""Earth rotation rate, rad/s."""
GM = 3.986004418e14
"""Earth gravitational constant, m³/s²."""
GAMMA_E = 9.7803253359
"""Normal gravity at the equator on the ellipsoid, m/s²."""
GAMMA_P = 9.8321849378
"""Normal gravity at the poles on the ellipsoid, m/s²."""
K_SOMIGLIANA = 0.00193185265241
"""Somigliana constant k = b γ_p / (a γ_e) - 1, as published (TR8350.2 Table 3.4)."""
M_GRAVITY = OMEGA_IE ** 2 * A ** 2 * B / GM
"""ω²a²b/GM (0.00344978650684), for the height correction of normal gravity."""


def _lib(*values):
    """``math`` for scalar arguments (the IMU-rate hot paths), else ``numpy``."""
    for v in values:  # a loop: a generator's set-up cost more than the check
        if not isinstance(v, float):
            return np
    return math


def _vector(a, b, c):
    """Stack three equally shaped components on a last axis (fast for scalars)."""
    if np.ndim(a) == 0 and np.ndim(b) == 0 and np.ndim(c) == 0:
        return np.array([a, b, c], dtype=float)
    a, b, c = np.broadcast_arrays(a, b, c)
    return np.stack([a, b, c], axis=-1)


@dataclass(frozen=True)
class Datum:
    """Origin of a local NED frame: geodetic lat/lon (rad) and ellipsoidal height (m)."""

    lat: float
    lon: float
    h: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.lat) and abs(self.lat) <= np.pi / 2):
            raise ValueError(f'datum lat must be finite and in [-pi/2, pi/2] rad, got {self.lat}')
        if not (np.isfinite(self.lon) and np.isfinite(self.h)):
            raise ValueError(f'datum lon and h must be finite, got {self.lon}, {self.h}')


def radii_of_curvature(lat):
    """Meridian and transverse radii of curvature ``(R_N, R_E)`` in metres (Groves 2.105-2.106).

    ``R_N`` relates north displacement to latitude change, ``R_E`` east displacement to
    longitude change (times cos lat).
    """
    m = _lib(lat)
    denom = 1.0 - E2 * m.sin(lat) ** 2
    R_E = A / m.sqrt(denom)
    return R_E * (1.0 - E2) / denom, R_E


def normal_gravity(lat, h=0.0):
    """Magnitude of WGS-84 normal gravity (gravitation plus centrifugal), m/s².

    Somigliana's closed form on the ellipsoid (TR8350.2 eq. 4-1),
    ``γ = γ_e (1 + k sin²L) / sqrt(1 - e² sin²L)``, with the second-order height correction
    (eq. 4-3), ``γ_h = γ [1 - 2/a (1 + f + m - 2 f sin²L) h + 3 h²/a²]``; valid to a few km
    above or below the ellipsoid, which covers every depth a vehicle dives to.
    """
    m = _lib(lat, h)
    s2 = m.sin(lat) ** 2
    gamma = GAMMA_E * (1.0 + K_SOMIGLIANA * s2) / m.sqrt(1.0 - E2 * s2)
    if m is np:
        h = np.asarray(h, dtype=float)
    return gamma * (1.0 - 2.0 / A * (1.0 + F + M_GRAVITY - 2.0 * F * s2) * h
                    + 3.0 * h ** 2 / A ** 2)


def normal_gravity_gradient(lat, h=0.0):
    """Partial derivatives ``(∂γ/∂L, ∂γ/∂h)`` of ``normal_gravity`` (m/s² per rad, 1/s²)."""
    m = _lib(lat, h)
    sl, cl = m.sin(lat), m.cos(lat)
    s2 = sl * sl
    root = 1.0 - E2 * s2
    gamma0 = GAMMA_E * (1.0 + K_SOMIGLIANA * s2) / m.sqrt(root)
    dgamma0_ds2 = GAMMA_E * (K_SOMIGLIANA * root + 0.5 * E2 * (1.0 + K_SOMIGLIANA * s2)) \
        / root ** 1.5
    c1 = 2.0 / A * (1.0 + F + M_GRAVITY - 2.0 * F * s2)
    c2 = 3.0 / A ** 2
    height = 1.0 - c1 * h + c2 * h * h
    dc1_dlat = -8.0 * F * sl * cl / A
    return (dgamma0_ds2 * 2.0 * sl * cl * height - gamma0 * dc1_dlat * h,
            gamma0 * (-c1 + 2.0 * c2 * h))


def gravity_n(lat, h=0.0):
    """Return the normal gravity vector in NED, ``[0, 0, γ(L, h)]`` m/s², shape (..., 3).

    The deflection of the normal-gravity vector from the ellipsoid normal (below 1e-6 rad at
    any submarine depth) is neglected.
    """
    return _vector(0.0, 0.0, normal_gravity(lat, h))


def earth_rate_n(lat):
    """Earth rotation rate resolved in NED, ``ω_ie^n = ω_ie [cos L, 0, -sin L]`` rad/s."""
    return OMEGA_IE * _vector(np.cos(lat), 0.0, -np.sin(lat))


def transport_rate_n(lat, h, v_eb_n):
    """Transport rate ``ω_en^n`` (rad/s) of the NED frame moving over the ellipsoid (Groves 5.44).

    ``ω_en^n = [v_E/(R_E+h), -v_N/(R_N+h), -v_E tan L/(R_E+h)]`` for NED velocity ``v_eb_n``
    (m/s, shape (..., 3)).
    """
    v_eb_n = np.asarray(v_eb_n, dtype=float)
    R_N, R_E = radii_of_curvature(lat)
    v_N, v_E = v_eb_n[..., 0], v_eb_n[..., 1]
    return _vector(v_E / (R_E + h), -v_N / (R_N + h), -v_E * np.tan(lat) / (R_E + h))


def geodetic_rates(lat, h, v_eb_n):
    """Time derivatives ``(dlat/dt, dlon/dt, dh/dt)`` of geodetic position (Groves 5.56)."""
    v_eb_n = np.asarray(v_eb_n, dtype=float)
    R_N, R_E = radii_of_curvature(lat)
    return (v_eb_n[..., 0] / (R_N + h),
            v_eb_n[..., 1] / ((R_E + h) * np.cos(lat)),
            -v_eb_n[..., 2])


def geodetic_to_ecef(lat, lon, h):
    """ECEF position (m), shape (..., 3), of geodetic coordinates (rad, rad, m)."""
    _, R_E = radii_of_curvature(lat)
    cl = np.cos(lat)
    return _vector((R_E + h) * cl * np.cos(lon), (R_E + h) * cl * np.sin(lon),
                   (R_E * (1.0 - E2) + h) * np.sin(lat))


def ecef_to_geodetic(r_e):
    """Geodetic ``(lat, lon, h)`` of an ECEF position (m), shape (..., 3).

    Fixed-point iteration on latitude; converged to below 1e-13 rad within 10 iterations for
    any point farther than 1 km from the Earth's centre. The height formula
    ``h = p cos L + z sin L - a sqrt(1 - e² sin²L)`` stays exact at the poles.
    """
    r_e = np.asarray(r_e, dtype=float)
    if r_e.ndim < 1 or r_e.shape[-1] != 3:
        raise ValueError(f'r_e must have shape (..., 3), got {r_e.shape}')
    x, y, z = r_e[..., 0], r_e[..., 1], r_e[..., 2]
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - E2))
    for _ in range(10):
        _, R_E = radii_of_curvature(lat)
        lat = np.arctan2(z + E2 * R_E * np.sin(lat), p)
    sl = np.sin(lat)
    h = p * np.cos(lat) + z * sl - A * np.sqrt(1.0 - E2 * sl ** 2)
    return lat, lon, h


def rotmat_n_e(lat, lon):
    """``R_n_e``: maps ECEF-resolved vectors into the NED frame at (lat, lon), (..., 3, 3)."""
    sL, cL = np.sin(lat), np.cos(lat)
    sl, cl = np.sin(lon), np.cos(lon)
    return np.stack([_vector(-sL * cl, -sL * sl, cL), _vector(-sl, cl, 0.0 * lat),
                     _vector(-cL * cl, -cL * sl, -sL)], axis=-2)


class NedFrame:
    """``geodetic_to_ned`` about one datum, its ECEF position and rotation computed once."""

    def __init__(self, datum):
        self._r0 = geodetic_to_ecef(datum.lat, datum.lon, datum.h)
        self._R_n_e = rotmat_n_e(datum.lat, datum.lon)
        self._floats = self._r0.tolist(), self._R_n_e.tolist()

    def __call__(self, lat, lon, h):
        """Local NED position (m), shape (..., 3), of geodetic coordinates."""
        return np.einsum('ij,...j->...i', self._R_n_e, geodetic_to_ecef(lat, lon, h) - self._r0)

    def point(self, lat, lon, h):
        """``__call__`` of one point in float arithmetic (an IMU-rate output): a tuple (3,)."""
        (x0, y0, z0), R = self._floats
        _, R_E = radii_of_curvature(lat)  # its float path
        sl, cl = math.sin(lat), math.cos(lat)
        dx = (R_E + h) * cl * math.cos(lon) - x0
        dy = (R_E + h) * cl * math.sin(lon) - y0
        dz = (R_E * (1.0 - E2) + h) * sl - z0
        return tuple(r[0] * dx + r[1] * dy + r[2] * dz for r in R)


def geodetic_to_ned(lat, lon, h, datum):
    """Local NED position (m), shape (..., 3), of geodetic coordinates, relative to ``datum``."""
    return NedFrame(datum)(lat, lon, h)


def ned_to_geodetic(p_n, datum):
    """Geodetic ``(lat, lon, h)`` of a local NED position (m, shape (..., 3)) at ``datum``."""
    p_n = np.asarray(p_n, dtype=float)
    R_e_n = rotmat_n_e(datum.lat, datum.lon).T
    r_e = geodetic_to_ecef(datum.lat, datum.lon, datum.h) + np.einsum('ij,...j->...i', R_e_n, p_n)
    return ecef_to_geodetic(r_e)

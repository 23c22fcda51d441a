"""Measurement models: one function per aiding source, returning a ``Measurement`` or None.

Each takes the nominal state (``eskf.Nominal``) and a sample in core types and gives the
innovation ``y = z - h(x̂)``, the Jacobian ``H`` (∂h/∂δx over ``eskf.LAYOUT``) and the noise
``R``; None when the sample carries nothing usable (a DVL without bottom lock, a fix without a
fix). ``R`` is the sample's covariance as the sensor's ``Noise`` policy takes it. Notation as
in Hegrenæs et al. (2008) §III-C.
"""

import math
from typing import NamedTuple

import numpy as np

from model_aided_nav.core import earth, frames
from model_aided_nav.core.eskf import LAYOUT


class Measurement(NamedTuple):
    """An innovation with its Jacobian and noise; ``name`` selects gating and statistics."""

    name: str
    y: np.ndarray
    H: np.ndarray
    R: np.ndarray


def _H(rows):
    return np.zeros((rows, LAYOUT.size))


POLICIES = ('message', 'config', 'max')


class Noise(NamedTuple):
    """How one sensor's measurement noise ``R`` is chosen from its messages' covariances.

    ``policy``: ``message`` takes the message's covariance when it has one; ``config`` always
    takes ``sigma``; ``max`` takes the message's with each axis's variance raised to at least
    ``floor``² (the correlations kept), since drivers report their own noise, not the
    lever-arm, time-sync and misalignment errors around it. A message without a covariance
    (none given, not provided, or malformed) gets ``sigma`` under every policy. ``sigma`` and
    ``floor`` are 1σ, a scalar or one per axis.
    """

    sigma: object
    policy: str = 'message'
    floor: object = 0.0

    def R(self, cov, n=3):
        """Noise covariance (n, n) for a sample's covariance ``cov`` (None: not given)."""
        if cov is None or self.policy == 'config':
            return np.diag(np.broadcast_to(np.asarray(self.sigma, dtype=float) ** 2, (n,)))
        cov = np.asarray(cov, dtype=float)
        if self.policy == 'message':
            return cov
        variance = cov.diagonal()
        target = np.maximum(variance, np.broadcast_to(np.asarray(self.floor, float) ** 2, (n,)))
        if (target == variance).all():
            return cov
        positive = variance > 0.0
        scale = np.sqrt(np.divide(target, variance, out=np.ones(n), where=positive))
        out = cov * np.outer(scale, scale)
        out[~positive, ~positive] = target[~positive]
        return out


def omega_in_n(nav):
    """Rotation rate of the navigation frame, ``ω_ie^n + ω_en^n`` (rad/s).

    ``earth.earth_rate_n`` plus ``earth.transport_rate_n`` of one ``NavState``, in floats
    with numpy's cos, sin and tan as they call them: the same bits (a test checks it), for a
    tenth of the cost at every output.
    """
    lat, h, vn, ve = nav.lat, nav.h, nav.vn, nav.ve
    R_N, R_E = earth.radii_of_curvature(lat)
    w = earth.OMEGA_IE
    return np.array((w * float(np.cos(lat)) + ve / (R_E + h),
                     w * 0.0 + -vn / (R_N + h),
                     w * -float(np.sin(lat)) + -ve * float(np.tan(lat)) / (R_E + h)))


def dvl(nominal, sample, omega_ib_b, R_dvl_b, r_b_dvl, noise):
    """Bottom-track velocity in the DVL frame (paper eq. 9, with lever arm and alignment).

    ``z = (1 + s) (I - S(θ)) R_dvl_b (R_b_n v_eb^n + ω_nb^b × r_b_dvl)`` with the estimated
    scale error ``s`` and misalignment ``θ`` (``nominal.dvl``); ``omega_ib_b`` is the
    bias-corrected gyro rate. None without bottom lock (NaN velocity).
    """
    if not np.all(np.isfinite(sample.v)):
        return None
    nav = nominal.nav
    R_b_n = nav.R_n_b.T
    w_in = omega_in_n(nav)
    w_nb = omega_ib_b - R_b_n @ w_in
    v_n = nav.v_eb_n
    scale, theta = 1.0 + nominal.dvl[0], nominal.dvl[1:]
    u = R_dvl_b @ (R_b_n @ v_n + np.cross(w_nb, r_b_dvl))
    A = scale * (np.eye(3) - frames.skew(theta)) @ R_dvl_b
    predicted = scale * (u - np.cross(theta, u))
    S_r = frames.skew(r_b_dvl)
    H = _H(3)
    H[:, LAYOUT.v] = A @ R_b_n
    # Attitude moves both v_b and the frame rate removed from the gyro (R_b_n ω_in^n).
    H[:, LAYOUT.att] = A @ (R_b_n @ frames.skew(v_n) + S_r @ R_b_n @ frames.skew(w_in))
    H[:, LAYOUT.bg] = A @ S_r
    H[:, LAYOUT.dvl.start] = u - np.cross(theta, u)
    H[:, LAYOUT.dvl.start + 1:LAYOUT.dvl.stop] = scale * frames.skew(u)
    return Measurement('dvl', sample.v - predicted, H, noise.R(sample.cov_v))


def water_velocity(nominal, sample, noise, name='model', transient=False):
    """Water-relative body velocity from the vehicle model or the network (paper eqs. 10-14).

    ``z = v_wb^b`` (heave output 0), predicted ``R_b_n (v_eb^n - v_ew^n) - Δv_wb^b``. The paper
    writes the innovation in n (eq. 14, ``δv - S(v)φ - R δv_wb - δv_ew``); this is the same
    relation resolved in b, so the heave row stays the model's own (its Markov state estimates
    the heave velocity, as in the paper). ``transient``: the model's error in a manoeuvre is
    a state of its own, ``Δv_t``, beside the steady one (``- Δv_t`` in the prediction too).
    """
    if not np.all(np.isfinite(sample.v)):
        return None
    nav = nominal.nav
    R_b_n = nav.R_n_b.T
    relative_n = nav.v_eb_n - nominal.c
    predicted = R_b_n @ relative_n - nominal.m
    if transient:
        predicted = predicted - nominal.mt
    H = _H(3)
    H[:, LAYOUT.v] = R_b_n
    H[:, LAYOUT.att] = R_b_n @ frames.skew(relative_n)
    H[:, LAYOUT.c] = -R_b_n
    H[:, LAYOUT.m] = -np.eye(3)
    if transient:
        H[:, LAYOUT.mt] = -np.eye(3)
    return Measurement(name, sample.v - predicted, H, noise.R(sample.cov_v))


def depth(nominal, sample, r_b_p, noise, surface_h=0.0):
    """Depth of the pressure port below the water surface (m).

    ``z = h_s - h + (R_n_b r_b_p)_D`` with the surface at ellipsoidal height ``h_s``
    (``surface_h``: the geoid at sea, a lake's altitude).
    """
    nav = nominal.nav
    lever_n = nav.R_n_b @ r_b_p
    predicted = surface_h - nav.h + lever_n[2]
    H = _H(1)
    H[0, LAYOUT.p.start + 2] = 1.0
    H[0, LAYOUT.att] = -frames.skew(lever_n)[2]
    R = noise.R(None if sample.var is None else np.array([[sample.var]]), 1)
    return Measurement('depth', np.array([sample.depth - predicted]), H, R)


def position(nominal, sample, r_b_fix, noise, name='fix'):
    """Position fix of an antenna or transponder at lever arm ``r_b_fix`` (NED metres).

    The innovation is the geodetic difference mapped to local NED metres at the nominal
    position, minus the lever arm in n. None when the source reported no fix.
    """
    if not sample.has_fix:
        return None
    nav = nominal.nav
    R_N, R_E = earth.radii_of_curvature(nav.lat)
    lever_n = nav.R_n_b @ r_b_fix
    y = np.array([(sample.lat - nav.lat) * (R_N + nav.h),
                  (sample.lon - nav.lon) * (R_E + nav.h) * math.cos(nav.lat),
                  -(sample.h - nav.h)]) - lever_n
    H = _H(3)
    H[:, LAYOUT.p] = np.eye(3)
    H[:, LAYOUT.att] = -frames.skew(lever_n)
    return Measurement(name, y, H, noise.R(sample.cov_ned))


def heading(nominal, sample, noise, offset_rad=0.0):
    """Heading from a compass: ``z = ψ + hb`` (rad, wrapped innovation).

    ``offset_rad`` is added to the measurement (declination, a known mounting yaw); ``hb``
    (``nominal.hb``) is the estimated unknown offset.
    """
    R = nominal.nav.R_n_b
    psi = math.atan2(R[1, 0], R[0, 0]) + float(nominal.hb[0])
    measured = frames.quat_to_euler(sample.q_n_b)[2] + offset_rad
    y = math.atan2(math.sin(measured - psi), math.cos(measured - psi))
    horizontal = R[0, 0] ** 2 + R[1, 0] ** 2
    H = _H(1)
    H[0, LAYOUT.att] = [-R[0, 0] * R[2, 0] / horizontal, -R[1, 0] * R[2, 0] / horizontal, 1.0]
    H[0, LAYOUT.hb] = 1.0
    cov = sample.cov_att_n
    R = noise.R(None if cov is None else cov[2:, 2:], 1)
    return Measurement('heading', np.array([y]), H, R)

"""Error-state Kalman filter: the error layout, process model, and predict/correct primitives.

Nominal state (``Nominal``): the strapdown ``NavState`` plus gyro and accelerometer biases,
the vehicle model's output error ``m`` (Δv_wb^b, body, m/s) and the sea current ``c``
(v_ew^n, NED, m/s) and its trend, the DVL's scale and misalignment and the compass offset.
Error state, 31 entries in named slices (``LAYOUT``):

======  =====  ===================================================================
slice   size   meaning
======  =====  ===================================================================
``p``   3      position error, NED metres (true minus nominal)
``v``   3      velocity error, NED m/s
``att`` 3      attitude error φ, NED rad: ``R_true = Exp(φ) R_nominal``
``bg``  3      gyro bias error, rad/s
``ba``  3      accelerometer bias error, m/s²
``m``   3      model output error Δv_wb^b, m/s (first-order Markov, paper eqs. 15, 17)
``c``   3      current v_ew^n, m/s (first-order Markov, paper eqs. 16, 18)
``dvl`` 4      DVL scale factor error and misalignment (rad, about the DVL axes)
``hb``  1      compass heading offset, rad (declination error, deviation, mounting)
``cr``  2      trend of the horizontal current, NED m/s² (first-order Markov, turning at
               a rotary tide's rate if one is set; held at zero unless its σ is set)
``mt``  3      the model's error in a manoeuvre beside ``m``, m/s (first-order Markov
               driven only in manoeuvres; held at zero unless
               ``fusion.model.transient`` is set)
======  =====  ===================================================================

Continuous error dynamics (Groves 2013 §14.2.4, NED, with the left attitude perturbation):
``δṗ = δv + F_pp δp`` (``F_pp``: the v/R terms of metres on a moving, curved frame);
``δv̇ = -S(f^n) φ - (2ω_ie + ω_en) × δv - R δb_a + δg^n(δp)`` (about ``2g/R δp_D`` down);
``φ̇ = -ω_in × φ - δω_in(δp, δv) - R δb_g``; biases and the colored states decay with their
correlation times, and the horizontal current also follows its trend,
``δċ = -δc/T_c + δc_r``, which turns at the tide's rate Ω: ``δċ_r = Ω k × δc_r - δc_r/T_r``
(``k`` down). Sensor noise enters ``δv̇`` and ``φ̇`` as white noise.

``predict`` and ``correct`` are small and stateless, as in pyins: ``correct(x, P, y, H, R)``
returns the Joseph-form update and the normalized innovation squared.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from model_aided_nav.core import earth, frames, strapdown


class Layout:
    """Named slices of the error state; adding a state is one line here."""

    def __init__(self, blocks):
        self.slices = {}
        start = 0
        for name, size in blocks:
            self.slices[name] = slice(start, start + size)
            setattr(self, name, self.slices[name])  # a plain attribute: read at IMU rate
            start += size
        self.size = start


LAYOUT = Layout([('p', 3), ('v', 3), ('att', 3), ('bg', 3), ('ba', 3), ('m', 3), ('c', 3),
                 ('dvl', 4), ('hb', 1), ('cr', 2), ('mt', 3)])
# ``ProcessModel.F`` writes the navigation blocks by index.
assert [LAYOUT.slices[k].start for k in ('p', 'v', 'att', 'bg', 'ba')] == [0, 3, 6, 9, 12]


class Nominal(NamedTuple):
    """Nominal (full) state: strapdown state and the slowly varying estimates.

    ``dvl`` is ``[scale error, misalignment x, y, z]``: the DVL measures
    ``(1 + s) (I - S(θ)) R_dvl_b v`` for the configured alignment ``R_dvl_b``. ``hb`` is the
    compass offset: it reads ``ψ + hb``. ``cr`` is the horizontal current's trend (NED m/s²).
    """

    nav: strapdown.NavState
    b_g: np.ndarray
    b_a: np.ndarray
    m: np.ndarray
    c: np.ndarray
    dvl: np.ndarray
    hb: np.ndarray = np.zeros(1)  # never modified in place: inject builds a new one
    cr: np.ndarray = np.zeros(2)
    mt: np.ndarray = np.zeros(3)


@dataclass(frozen=True)
class ProcessNoise:
    """Continuous-time noise and correlation times of the error model (SI units).

    A finite ``*_tau_s`` makes a state first-order Gauss-Markov with steady-state standard
    deviation ``*_sigma``; ``inf`` makes it a random walk whose 1σ growth over one hour is
    ``*_sigma``.
    """

    accel_vrw: object       # m/s²/√Hz, one or per body axis
    gyro_arw: object        # rad/s/√Hz, one or per body axis
    gyro_bias_sigma: object  # rad/s, one or per body axis
    gyro_bias_tau_s: float
    accel_bias_sigma: object  # m/s², one or per body axis
    accel_bias_tau_s: float
    model_sigma: tuple     # m/s per body axis (surge, sway, heave)
    model_tau_s: tuple     # s per body axis
    current_sigma: tuple   # m/s per NED axis
    current_tau_s: tuple   # s per NED axis
    dvl_drift: tuple = (1e-5, 1e-5, 1e-5, 1e-5)  # 1σ growth per hour: scale, misalignment rad
    compass_drift: float = 0.0  # rad, 1σ growth of the compass offset per hour
    current_rate_sigma: float = 0.0  # m/s², of the current's trend (0: no trend)
    current_rate_tau_s: float = math.inf
    current_rate_turn: float = 0.0  # rad/s, the trend turning clockwise seen from above
    transient_sigma: tuple = (0.0, 0.0, 0.0)  # m/s per body axis (0: not driven)
    transient_tau_s: tuple = (60.0, 60.0, 300.0)  # s per body axis


def _markov(sigma, tau):
    """(decay rate, driving PSD) of a Gauss-Markov state, or a random walk for ``tau = inf``."""
    if math.isinf(tau):
        return 0.0, sigma ** 2 / 3600.0
    return 1.0 / tau, 2.0 * sigma ** 2 / tau


def position_position(nav, R_N, R_E):
    """``F_pp``: rate of the NED-metre position error due to itself (order v/R, 1/s).

    With ``δp = M δ(L, λ, h)``, ``M = diag(R_N + h, (R_E + h) cos L, -1)`` and the geodetic
    rates ``g(L, h, v)``: ``F_pp = Ṁ M⁻¹ + M (∂g/∂(L, λ, h)) M⁻¹``.
    """
    sl, cl = math.sin(nav.lat), math.cos(nav.lat)
    a, b = R_N + nav.h, (R_E + nav.h) * cl
    dR_E = R_E * earth.E2 * sl * cl / (1.0 - earth.E2 * sl * sl)
    slope = dR_E * cl - (R_E + nav.h) * sl   # d((R_E + h) cos L)/dL
    return np.array([
        [-nav.vd / a, 0.0, nav.vn / a],
        [-nav.ve * slope / (a * b), slope * nav.vn / (a * b) - nav.vd / (R_E + nav.h),
         nav.ve / (R_E + nav.h)],
        [0.0, 0.0, 0.0]])


class ProcessModel:
    """Builds ``F`` for a nominal state; the constant parts and ``Qc`` are computed once.

    ``F(nominal, f_ib_b)`` and ``Qc`` are those of the module docstring (n, n), n =
    ``LAYOUT.size``.
    """

    def __init__(self, noise):
        L = LAYOUT
        self.template = np.zeros((L.size, L.size))
        self.Qc = np.zeros((L.size, L.size))
        self.template[L.p, L.v] = np.eye(3)
        self.Qc[L.v, L.v] = np.diag(np.broadcast_to(np.square(noise.accel_vrw), 3))
        self.Qc[L.att, L.att] = np.diag(np.broadcast_to(np.square(noise.gyro_arw), 3))
        for block, sigma, tau in ((L.bg, noise.gyro_bias_sigma, noise.gyro_bias_tau_s),
                                  (L.ba, noise.accel_bias_sigma, noise.accel_bias_tau_s)):
            for i, s in enumerate(np.broadcast_to(np.asarray(sigma, dtype=float), 3)):
                decay, q = _markov(float(s), tau)
                self.template[block.start + i, block.start + i] = -decay
                self.Qc[block.start + i, block.start + i] = q
        colored = [(L.m, noise.model_sigma, noise.model_tau_s),
                   (L.c, noise.current_sigma, noise.current_tau_s)]
        if any(noise.transient_sigma):  # else not estimated: nothing moves it
            colored.append((L.mt, noise.transient_sigma, noise.transient_tau_s))
        for block, sigmas, taus in colored:
            for i, (sigma, tau) in enumerate(zip(sigmas, taus, strict=True)):
                decay, q = _markov(sigma, tau)
                self.template[block.start + i, block.start + i] = -decay
                self.Qc[block.start + i, block.start + i] = q
        for i, drift in enumerate(noise.dvl_drift):
            self.Qc[L.dvl.start + i, L.dvl.start + i] = _markov(drift, math.inf)[1]
        self.Qc[L.hb, L.hb] = _markov(noise.compass_drift, math.inf)[1]
        if noise.current_rate_sigma:  # else the trend is not estimated: nothing moves it
            decay, q = _markov(noise.current_rate_sigma, noise.current_rate_tau_s)
            for i in range(2):
                self.template[L.c.start + i, L.cr.start + i] = 1.0
                self.template[L.cr.start + i, L.cr.start + i] = -decay
                self.Qc[L.cr.start + i, L.cr.start + i] = q
            # ṙ_N = -Ω r_E, ṙ_E = Ω r_N: the trend turns north to east for Ω > 0
            self.template[L.cr.start, L.cr.start + 1] = -noise.current_rate_turn
            self.template[L.cr.start + 1, L.cr.start] = noise.current_rate_turn
        self._at = None, None, None  # F at the last state asked for, less the force's terms

    def F(self, nominal, f_ib_b):
        """Continuous error dynamics at ``nominal`` with bias-corrected specific force."""
        # A covariance anchor is propagated from its state more than once (to the next
        # anchor and to each output between): all but the specific force's terms are kept.
        nav = nominal.nav
        at, F_nominal, R_n_b = self._at
        if at is not nav:
            R_n_b = np.array(strapdown.rotation(nav.qx, nav.qy, nav.qz, nav.qw))
            F_nominal = self._F_nominal(nav, R_n_b)
            self._at = nav, F_nominal, R_n_b
        fn, fe, fd = R_n_b @ f_ib_b
        F = F_nominal.copy()
        # -S(f^n) into (v, att)
        F[3, 7], F[3, 8] = fd, -fe
        F[4, 6], F[4, 8] = -fd, fn
        F[5, 6], F[5, 7] = fe, -fn
        return F

    def _F_nominal(self, nav, R_n_b):
        """``F`` at ``nav`` but for its specific-force terms (left as the template's, 0)."""
        lat, h, vn, ve, vd = nav.lat, nav.h, nav.vn, nav.ve, nav.vd
        w_ie, w_en, R_N, R_E = strapdown.frame_rates(lat, h, vn, ve)
        dg_dlat, dg_dh = earth.normal_gravity_gradient(lat, h)
        F = self.template.copy()
        # Scalar writes: index constants of LAYOUT (p 0, v 3, att 6, bg 9, ba 12).
        F[0:3, 0:3] = position_position(nav, R_N, R_E)
        # Coriolis and transport: δ[(2ω_ie + ω_en) × v] = (2ω_ie + ω_en) × δv + (J_en δv) × v,
        # with J_en = ∂ω_en^n/∂v_eb^n: a = 1/(R_E+h) at (0, 1), -b = -1/(R_N+h) at (1, 0),
        # t = -tan L/(R_E+h) at (2, 1).
        cx, cy, cz = 2.0 * w_ie[0] + w_en[0], 2.0 * w_ie[1] + w_en[1], 2.0 * w_ie[2] + w_en[2]
        a, b, t = 1.0 / (R_E + h), 1.0 / (R_N + h), -math.tan(lat) / (R_E + h)
        # -S(c) + S(v) J_en
        F[3, 3], F[3, 4], F[3, 5] = vd * b, cz + ve * t, -cy
        F[4, 3], F[4, 4], F[4, 5] = -cz, vd * a - vn * t, cx
        F[5, 3], F[5, 4], F[5, 5] = cy - vn * b, -cx - ve * a, 0.0
        F[3:6, 12:15] = -R_n_b
        # Gravity varies with position: δg_D = ∂γ/∂L δL + ∂γ/∂h δh, δL = δp_N/(R_N+h),
        # δh = -δp_D.
        F[5, 0] = dg_dlat / (R_N + h)
        F[5, 2] = -dg_dh
        # -S(ω_in) into (att, att); -J_en into (att, v)
        wx, wy, wz = w_ie[0] + w_en[0], w_ie[1] + w_en[1], w_ie[2] + w_en[2]
        F[6, 7], F[6, 8] = wz, -wy
        F[7, 6], F[7, 8] = -wz, wx
        F[8, 6], F[8, 7] = wy, -wx
        F[6, 4], F[7, 3], F[8, 4] = -a, b, -t
        k = earth.OMEGA_IE / (R_N + h)
        F[6, 0], F[8, 0] = k * math.sin(lat), k * math.cos(lat)
        F[6:9, 9:12] = -R_n_b
        F.setflags(write=False)
        return F


def process_model(nominal, f_ib_b, noise):
    """Continuous error dynamics ``F`` and white-noise PSD ``Qc``, (n, n) of ``LAYOUT``.

    A convenience over ``ProcessModel`` (which the filter keeps, to build ``Qc`` once).

    Parameters
    ----------
    nominal : Nominal
    f_ib_b : ndarray (3,)
        Bias-corrected specific force, m/s².
    noise : ProcessNoise
    """
    model = ProcessModel(noise)
    return model.F(nominal, f_ib_b), model.Qc


def discretize(F, Qc, dt):
    """Transition ``Φ = exp(F dt)`` (second order) and ``Qd`` (trapezoid, Van Loan first order).

    ``Qc`` is diagonal (white noise per state), which ``Φ Qc Φᵀ`` uses.
    """
    Phi = F * dt
    second = Phi @ Phi
    second *= 0.5
    Phi[_DIAG] += 1.0
    Phi += second
    Qd = (Phi * Qc.diagonal()) @ Phi.T
    Qd += Qc
    Qd *= 0.5 * dt
    return Phi, Qd


_DIAG = np.diag_indices(LAYOUT.size)


def predict(P, Phi, Qd):
    """``Φ P Φᵀ + Qd``, symmetrized."""
    P = Phi @ P @ Phi.T + Qd
    return 0.5 * (P + P.T)


class Update(NamedTuple):
    """A correction: error-state estimate, new covariance, gain."""

    dx: np.ndarray
    P: np.ndarray
    K: np.ndarray


def innovation_covariance(P, H, R):
    """``S = H P Hᵀ + R``."""
    return H @ P @ H.T + R


def innovation(P, y, H, R):
    """Return ``(S, yᵀ S⁻¹ y)``: the innovation's covariance and its normalized square (NIS).

    The χ² gate and the consistency tests read the NIS; ``correct`` takes the same ``S``.
    """
    S = innovation_covariance(P, H, R)
    return S, float(y @ np.linalg.solve(S, y))


def correct(P, y, H, R, S=None):
    """Joseph-form Kalman correction of the error state (zero before the update).

    Parameters
    ----------
    P : ndarray (n, n)
    y : ndarray (k,)
        Innovation, measured minus predicted.
    H : ndarray (k, n)
    R : ndarray (k, k)
    S : ndarray (k, k), optional
        ``H P Hᵀ + R`` when the caller has it already (``innovation``: it gated with it).

    Returns
    -------
    Update
        ``dx = K y``, ``P = (I - K H) P (I - K H)ᵀ + K R Kᵀ`` (symmetrized) and ``K``.
    """
    if S is None:
        S = innovation_covariance(P, H, R)
    K = np.linalg.solve(S, H @ P).T  # P Hᵀ S⁻¹, S symmetric
    I_KH = np.eye(P.shape[0]) - K @ H
    P = I_KH @ P @ I_KH.T + K @ R @ K.T
    return Update(K @ y, 0.5 * (P + P.T), K)


def inject(nominal, dx):
    """Nominal state with the error-state estimate ``dx`` folded in (the ESKF reset)."""
    L = LAYOUT
    nav = nominal.nav
    R_N, R_E = earth.radii_of_curvature(nav.lat)
    dp, dv, phi = dx[L.p], dx[L.v], dx[L.att]
    q = frames.quat_multiply(frames.rotvec_to_quat(phi), nav.q_n_b)
    new_nav = strapdown.NavState.from_arrays(
        nav.lat + dp[0] / (R_N + nav.h),
        nav.lon + dp[1] / ((R_E + nav.h) * math.cos(nav.lat)),
        nav.h - dp[2], nav.v_eb_n + dv, q)
    return Nominal(new_nav, nominal.b_g + dx[L.bg], nominal.b_a + dx[L.ba],
                   nominal.m + dx[L.m], nominal.c + dx[L.c], nominal.dvl + dx[L.dvl],
                   nominal.hb + dx[L.hb], nominal.cr + dx[L.cr], nominal.mt + dx[L.mt])

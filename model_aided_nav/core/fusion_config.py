"""The fusion core's configuration: one frozen dataclass per sensor, units and ranges.

``FusionConfig`` is the ``fusion`` section of the navigation YAML. Each aiding sensor has its
mounting (``core.mounting``), its noise with the policy that picks the message's covariance or
the configured sigma, and its χ² gate; ``ColoredStates`` and ``ModelAiding`` hold the Markov
models and Algorithm 1 of the model-aided papers (eqs. 15-18). ``process_noise`` and
``initial_covariance`` turn them into the ESKF's SI quantities.
"""

from dataclasses import dataclass
import math
from typing import Literal, Optional

import numpy as np

from model_aided_nav.core import aiding, eskf
from model_aided_nav.core.config import param
from model_aided_nav.core.mounting import Mounting
from model_aided_nav.core.noise_level import NoiseLevel

DEG = math.pi / 180.0
UG = 9.80665e-6  # µg in m/s²
UNESTIMATED = 1.0
"""1σ of a state the configuration leaves out (the current's trend without its σ): nothing
couples it to the others or moves it, and a positive variance keeps P positive definite."""
TRANSIENT_FLOOR = 0.01
"""The share of the manoeuvre's σ that drives its error state in steady flight: the state
decays to about nothing there, and a positive variance keeps P positive definite."""
TRANSIENT_LEAST_M_S = 1e-4
"""The least σ of the manoeuvre's own error state, whatever the vehicle file says."""
Axes = tuple[float, float, float]
Policy = Literal['message', 'config', 'max']
POLICY_DOC = ("noise of a measurement: the message's covariance (message), the configured "
              "sigma (config), or the message's with each axis at least the floor (max: drivers "
              'report their own noise, not lever-arm, time-sync or misalignment errors); a '
              'message without one, or with a malformed one, gets the configured sigma')


@dataclass(frozen=True, kw_only=True)
class ImuNoise:
    """The IMU: where it is (the navigation point), its error model (navigation-grade FOG)."""

    mounting: Mounting = param(Mounting(), doc='imu_link in base_link; the filter navigates '
                               'this point and reports base_link')
    gyro_arw_deg_rt_h: Axes = param((0.003,) * 3, unit='deg/sqrt(h)', lo=0.0, per_axis=True,
                                    doc='angle random walk, x y z of the body (FRD)')
    accel_vrw_m_s_rt_h: Axes = param((0.001,) * 3, unit='m/s/sqrt(h)', lo=0.0, per_axis=True,
                                     doc='velocity random walk, x y z')
    gyro_bias_deg_h: Axes = param((0.005,) * 3, unit='deg/h', lo=0.0, per_axis=True,
                                  doc='Gauss-Markov σ of the gyro biases (their drift)')
    gyro_bias_tau_s: float = param(3600.0, unit='s', lo=1.0)
    gyro_bias_initial_deg_h: Optional[Axes] = param(
        None, unit='deg/h', lo=0.0, per_axis=True,
        doc='initial 1σ of the gyro biases (turn-on bias); default: gyro_bias_deg_h')
    accel_bias_ug: Axes = param((30.0,) * 3, unit='ug', lo=0.0, per_axis=True,
                                doc='Gauss-Markov σ of the accelerometer biases')
    accel_bias_tau_s: float = param(3600.0, unit='s', lo=1.0)
    accel_bias_initial_ug: Optional[Axes] = param(
        None, unit='ug', lo=0.0, per_axis=True,
        doc='initial 1σ of the accelerometer biases; default: accel_bias_ug')
    rate_hz: float = param(100.0, unit='Hz', lo=1.0, doc='nominal sample rate')
    earth_rate: bool = param(True, doc="the gyros sense the earth's rotation (ω_ib); false "
                             'for rates derived from an AHRS attitude, as low-cost vehicles '
                             'log them: the rate w.r.t. n over the interval to the stamp (the '
                             'earth and transport rates are added, the rate held over it)')
    gap_s: float = param(0.5, unit='s', lo=0.001,
                         doc='longer gaps are bridged and reported; a lone sample stamped '
                             'this far ahead is a wild stamp')
    gap_attitude_rw_deg_rt_s: float = param(
        1.0, unit='deg/sqrt(s)', lo=0.0,
        doc='while a gap is bridged: attitude random walk of the motion the held sample misses')
    gap_velocity_rw_m_s_rt_s: float = param(
        0.1, unit='m/s/sqrt(s)', lo=0.0, doc='the same, of velocity')
    max_bridge_s: float = param(
        120.0, unit='s', lo=0.001, doc='a longer gap is not bridged: the filter starts again '
        'as at start-up (a clock step, a stall the INS cannot carry)')


@dataclass(frozen=True, kw_only=True)
class Gate:
    """χ² innovation gate of one sensor."""

    probability: float = param(0.9999, unit='-', lo=0.5, hi=1.0, live=True,
                               doc='probability that a good sample passes')
    reacquire_after: int = param(
        10, lo=1, doc='this many rejections in a row, and the filter has lost the sensor: '
        'the DVL, depth and fixes re-initialize what they observe, the others are taken '
        'with their noise inflated to the gate')
    window: int = param(20, lo=2, doc='samples of the windowed NIS (and, for fixes, '
                        'innovation mean); a DVL, depth or fix window above its band (a fix '
                        'window biased) also re-initializes')
    window_probability: float = param(0.9999, unit='-', lo=0.5, hi=1.0 - 1e-12,
                                      doc='two-sided band of the windowed NIS')


@dataclass(frozen=True, kw_only=True)
class DvlAiding:
    """DVL mounting and noise."""

    mounting: Mounting = param(Mounting(translation_m=(-0.3, 0.0, -0.08)),
                               doc='dvl_link (the frame of its velocities) in base_link')
    covariance: Policy = param('max', doc=POLICY_DOC)
    sigma_m_s: float = param(0.01, unit='m/s', lo=1e-4, live=True,
                             doc='1σ per axis (see covariance)')
    floor_m_s: float = param(0.005, unit='m/s', lo=0.0, live=True,
                             doc='least 1σ per axis with max')
    max_speed_m_s: float = param(5.0, unit='m/s', lo=0.1, doc='faster samples are rejected')
    scale_sigma: float = param(0.005, unit='-', lo=0.0, doc='initial 1σ of the scale error')
    misalignment_sigma_deg: float = param(0.5, unit='deg', lo=0.0, doc='initial 1σ per axis')
    gate: Gate = param(Gate())

    def noise(self):
        """Return the ``aiding.Noise`` of its velocities (m/s)."""
        return aiding.Noise(self.sigma_m_s, self.covariance, self.floor_m_s)


@dataclass(frozen=True, kw_only=True)
class DepthAiding:
    """Pressure-derived depth."""

    mounting: Mounting = param(Mounting(translation_m=(0.1, 0.0, 0.05)),
                               doc='the pressure port in base_link (its rotation is not used)')
    surface_height_m: float = param(0.0, unit='m', doc='height of the water surface above the '
                                    'WGS-84 ellipsoid, which depths are below: the geoid '
                                    'height at sea, the altitude of a lake')
    covariance: Policy = param('max', doc=POLICY_DOC)
    sigma_m: float = param(0.05, unit='m', lo=1e-4, live=True, doc='1σ (see covariance)')
    floor_m: float = param(0.01, unit='m', lo=0.0, live=True, doc='least 1σ with max')
    gate: Gate = param(Gate())

    def noise(self):
        """Return the ``aiding.Noise`` of its depths (m)."""
        return aiding.Noise(self.sigma_m, self.covariance, self.floor_m)


@dataclass(frozen=True, kw_only=True)
class FixAiding:
    """Position fixes (USBL transponder or GNSS antenna)."""

    mounting: Mounting = param(Mounting(translation_m=(0.3, 0.0, 0.1)),
                               doc='the USBL transponder or GNSS antenna in base_link (its '
                               'rotation is not used)')
    covariance: Policy = param('max', doc=POLICY_DOC)
    sigma_m: float = param(2.0, unit='m', lo=1e-3, live=True,
                           doc='1σ per axis (see covariance)')
    floor_m: float = param(0.1, unit='m', lo=0.0, live=True, doc='least 1σ per axis with max')
    gate: Gate = param(Gate(probability=0.999, reacquire_after=5, window=10))

    def noise(self):
        """Return the ``aiding.Noise`` of its positions (m per axis)."""
        return aiding.Noise(self.sigma_m, self.covariance, self.floor_m)


@dataclass(frozen=True, kw_only=True)
class HeadingAiding:
    """Compass heading."""

    enabled: bool = param(True)
    mounting: Mounting = param(Mounting(), doc='compass_link (the frame whose orientation it '
                               'reports) in base_link (its translation is not used)')
    covariance: Policy = param('max', doc=POLICY_DOC)
    sigma_deg: float = param(2.0, unit='deg', lo=1e-3, live=True, doc='1σ (see covariance)')
    floor_deg: float = param(0.3, unit='deg', lo=0.0, live=True, doc='least 1σ with max')
    offset_deg: float = param(0.0, unit='deg', doc='declination / mounting yaw to add')
    offset_sigma_deg: float = param(
        1.0, unit='deg', lo=0.0, doc='initial 1σ of an unknown constant compass offset, '
        'estimated (fixes and DVL make heading observable in motion); 0: none')
    offset_drift_deg_h: float = param(0.05, unit='deg', lo=0.0,
                                      doc='1σ growth of that offset per hour')
    gate: Gate = param(Gate())

    def noise(self):
        """Return the ``aiding.Noise`` of its headings (rad)."""
        return aiding.Noise(self.sigma_deg * DEG, self.covariance, self.floor_deg * DEG)


MODEL_SIGMA_M_S = (0.02, 0.02, 0.1)
INFLATED_MODEL_SIGMA_M_S = (0.1, 0.1, 0.1)
"""Markov σ of the model error (m/s, body), out of and in a manoeuvre, for a vehicle file
without identification."""


@dataclass(frozen=True, kw_only=True)
class ColoredStates:
    """Markov models of the model output error (body) and the current (NED), paper eqs. 15-18."""

    # Without a DVL, the model's water velocity measures v - c - R m: only the INS and these
    # priors keep velocity, current and model error apart. Loose ones let the INS's velocity
    # error leak into them: with (0.05 m/s, 600 s) and (0.2 m/s, 3 h), hugin_dropout's 30-min
    # outage ended 243 m off; with (0.02 m/s, 30 min), 6 m. The identified model's held-out
    # error is tighter still (a few mm/s): with 0.02 m/s the 1σ grew to 2.5-6 times the error
    # in that outage (NEES per dof 0.03 on REMUS, 0.15 on the LAUV).
    model_sigma_m_s: Optional[Axes] = param(
        None, unit='m/s', lo=0.0, per_axis=True,
        doc="Markov σ of the model's output error; default: the vehicle file's identified "
        "error (model.sigma_m_s, identify's held-out RMS), or 0.02, 0.02, 0.1 for a file "
        'identify did not write')
    model_tau_s: tuple[float, float, float] = param((1800.0, 1800.0, 600.0), unit='s', lo=1.0)
    current_sigma_m_s: tuple[float, float, float] = param((0.05, 0.05, 0.005), unit='m/s',
                                                          lo=0.0)
    current_tau_s: tuple[float, float, float] = param((21600.0, 21600.0, 3600.0), unit='s',
                                                      lo=1.0)
    # A rotary tide turns the current steadily (0.15 m/s turning 60 deg/h changes by 16 cm/s an
    # hour): a random-walk current lags it while the DVL and the model measure it, and holds
    # it where it was when they stop. A trend state, learnt while both are fused (``both``),
    # carries the turn on through a DVL loss.
    current_rate_sigma_m_s2: float = param(
        0.0, unit='m/s2', lo=0.0, doc="Markov σ of the horizontal current's trend; 0: none")
    current_rate_tau_s: float = param(3600.0, unit='s', lo=1.0,
                                      doc="correlation time of the current's trend")
    # A rotary tide's rate turns with it: ċ = Ω × c about the mean current, whatever that mean
    # is, so the trend itself turns at the tide's angular rate (M2: 360° in 12.42 h, the sense
    # from the tidal atlas). Without the turn a trend carries the current on in a straight line.
    current_rate_turn_deg_h: float = param(
        0.0, unit='deg/h', doc="rate at which the current's trend turns, clockwise seen from "
        'above (north to east) positive; 0: a trend that keeps its direction')

    def model_sigma(self):
        """``model_sigma_m_s``, or ``MODEL_SIGMA_M_S`` where nothing has set it."""
        return MODEL_SIGMA_M_S if self.model_sigma_m_s is None else self.model_sigma_m_s


@dataclass(frozen=True, kw_only=True)
class ModelAiding:
    """Water-relative velocity from the vehicle model or the network, and Algorithm 1."""

    covariance: Policy = param('message', doc=POLICY_DOC + ' (the model nodes publish the '
                               "identified model's error)")
    sigma_m_s: tuple[float, float, float] = param((0.03, 0.03, 0.1), unit='m/s', lo=1e-4,
                                                  live=True,
                                                  doc='white noise ξ (see covariance)')
    floor_m_s: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit='m/s', lo=0.0,
                                                  live=True, doc='least ξ with max')
    gate: Gate = param(Gate())
    switching: bool = param(True, doc='noise-level switching in manoeuvres (Algorithm 1)')
    rudder_threshold_deg: float = param(5.0, unit='deg', lo=0.0,
                                        doc='a rudder beyond it is a manoeuvre (a turn)')
    shaft_step_fraction: Optional[float] = param(
        0.05, lo=0.0, doc='a change of the effective shaft speed beyond this fraction of the '
        'speed held before is a manoeuvre (a speed step); null: not looked at')
    pitch_threshold_deg: Optional[float] = param(
        5.0, unit='deg', lo=0.0, doc='a pitch beyond it is a manoeuvre (a depth change); '
        "above the vehicle's trim; null: not looked at")
    settle_s: float = param(30.0, unit='s', lo=0.0, doc='inflated this long after a manoeuvre')
    inflated_model_sigma_m_s: Optional[Axes] = param(
        None, unit='m/s', lo=0.0, per_axis=True,
        doc="Markov σ of Δv_wb^b in a manoeuvre; default: the vehicle file's identified error "
        'there (model.manoeuvre_sigma_m_s), or 0.1, 0.1, 0.1 for a file identify did not write')
    transient: bool = param(
        False, doc="the manoeuvre's error as a Markov state of its own beside the steady one, "
        'its variance added at the onset and driven only in a manoeuvre (the steady state '
        "keeps its σ and T); false: the one state takes the manoeuvre's σ and T there "
        '(Algorithm 1)')
    transient_tau_s: Optional[Axes] = param(
        None, unit='s', lo=1.0, per_axis=True,
        doc="Markov T of the manoeuvre's own error state (transient); default: the vehicle "
        "file's identified correlation time there (model.manoeuvre_tau_s), or "
        'inflated_model_tau_s for a file without one')
    inflated_model_tau_s: tuple[float, float, float] = param(
        (60.0, 60.0, 300.0), unit='s', lo=1.0, doc='Markov T of Δv_wb^b in a manoeuvre')
    inflated_sigma_m_s: tuple[float, float, float] = param(
        (0.06, 0.06, 0.1), unit='m/s', lo=1e-4, doc='white noise ξ in a manoeuvre, scaling '
        "the model's covariance by its ratio to sigma_m_s")
    # The model nodes publish the identified steady-flight error, a fraction of a mm/s on a
    # simulated REMUS: scaled by 2 in a manoeuvre it is an eighth of the error there (4.9 mm/s),
    # which the Markov state holds. A floor of that error, or the error shared evenly between
    # floor and state, gated fewer model samples and shortened fix outages on two vehicles, but
    # left the filter conservative (NEES per dof in its band in 14 and 18 of 24 outages, against
    # 21) or, shared, overconfident through a tactical DVL loss (NEES 2.80 against 1.05;
    # docs/experiments.md). So it is off unless set.
    inflated_floor_m_s: Axes = param(
        (0.0, 0.0, 0.0), unit='m/s', lo=0.0, per_axis=True,
        doc='least white noise ξ in a manoeuvre; 0: the scaled covariance alone')

    def inflated_model_sigma(self):
        """``inflated_model_sigma_m_s``, or ``INFLATED_MODEL_SIGMA_M_S`` where nothing set it."""
        return INFLATED_MODEL_SIGMA_M_S if self.inflated_model_sigma_m_s is None else \
            self.inflated_model_sigma_m_s

    def transient_sigma(self, inflated):
        """Markov σ of the manoeuvre's own error state (zero without ``transient``).

        The manoeuvre's σ in one (at least ``TRANSIENT_LEAST_M_S``), a ``TRANSIENT_FLOOR`` of
        it in steady flight.
        """
        if not self.transient:
            return (0.0, 0.0, 0.0)
        sigma = np.maximum(self.inflated_model_sigma(), TRANSIENT_LEAST_M_S)
        return tuple(sigma if inflated else TRANSIENT_FLOOR * sigma)

    def noise(self):
        """Return the ``aiding.Noise`` ξ of the water velocities (m/s), out of a manoeuvre."""
        return aiding.Noise(self.sigma_m_s, self.covariance, self.floor_m_s)

    def noise_level(self):
        """Return a fresh ``NoiseLevel`` with these thresholds (Algorithm 1's state)."""
        pitch = self.pitch_threshold_deg
        return NoiseLevel(math.radians(self.rudder_threshold_deg), self.settle_s,
                          self.shaft_step_fraction, None if pitch is None else math.radians(pitch))


@dataclass(frozen=True, kw_only=True)
class InitialSigma:
    """Initial 1σ uncertainty."""

    position_m: float = param(5.0, unit='m', lo=1e-3)
    velocity_m_s: float = param(0.5, unit='m/s', lo=1e-4)
    tilt_deg: float = param(0.5, unit='deg', lo=1e-4)
    heading_deg: float = param(2.0, unit='deg', lo=1e-4)


@dataclass(frozen=True, kw_only=True)
class FusionConfig:
    """Everything the fusion core needs (one YAML section)."""

    imu: ImuNoise = param(ImuNoise())
    dvl: DvlAiding = param(DvlAiding())
    depth: DepthAiding = param(DepthAiding())
    fix: FixAiding = param(FixAiding())
    heading: HeadingAiding = param(HeadingAiding())
    model: ModelAiding = param(ModelAiding())
    colored: ColoredStates = param(ColoredStates())
    initial: InitialSigma = param(InitialSigma())
    history_s: float = param(20.0, unit='s', lo=0.1, doc='oldest measurement that is applied')
    max_ahead_s: float = param(5.0, unit='s', lo=0.0, doc='a measurement stamped further '
                               'ahead of the IMU, once the IMU has moved on, is rejected')
    covariance_period_s: float = param(
        0.1, unit='s', lo=0.0, hi=1.0, doc='P is propagated over up to this long with one '
        'transition matrix (and at every measurement); 0: at every IMU step')
    delayed: Literal['replay', 'transport'] = param(
        'transport', doc='a measurement that arrives after later IMU samples: its correction '
        'computed at its stamp and carried to the present by the error-state transition '
        '(transport, Larsen et al. 1998), or the history re-run from its stamp (replay, exact '
        'and costlier)')

    def process_noise(self, inflated=False, bridged=False):
        """Return the ``eskf.ProcessNoise`` of this configuration (SI), nominal or in a manoeuvre.

        ``bridged``: over the steps that bridge an IMU gap, holding the last sample, the
        motion it misses adds the ``imu.gap_*`` random walks to the IMU's own noise.
        """
        i, c, m = self.imu, self.colored, self.model
        vrw = np.asarray(i.accel_vrw_m_s_rt_h) / 60.0
        arw = np.asarray(i.gyro_arw_deg_rt_h) * DEG / 60.0
        if bridged:
            vrw, arw = np.hypot(vrw, i.gap_velocity_rw_m_s_rt_s), \
                np.hypot(arw, i.gap_attitude_rw_deg_rt_s * DEG)
        switched = inflated and not m.transient  # Algorithm 1: the one state's σ and T
        return eskf.ProcessNoise(
            accel_vrw=vrw, gyro_arw=arw,
            gyro_bias_sigma=np.asarray(i.gyro_bias_deg_h) * DEG / 3600.0,
            gyro_bias_tau_s=i.gyro_bias_tau_s,
            accel_bias_sigma=np.asarray(i.accel_bias_ug) * UG, accel_bias_tau_s=i.accel_bias_tau_s,
            model_sigma=m.inflated_model_sigma() if switched else c.model_sigma(),
            model_tau_s=m.inflated_model_tau_s if switched else c.model_tau_s,
            transient_sigma=m.transient_sigma(inflated),
            transient_tau_s=m.inflated_model_tau_s if m.transient_tau_s is None else
            m.transient_tau_s,
            current_sigma=c.current_sigma_m_s, current_tau_s=c.current_tau_s,
            current_rate_sigma=c.current_rate_sigma_m_s2,
            current_rate_tau_s=c.current_rate_tau_s,
            current_rate_turn=c.current_rate_turn_deg_h * DEG / 3600.0,
            compass_drift=self.heading.offset_drift_deg_h * DEG)

    def initial_covariance(self):
        """Diagonal initial P of the error state."""
        s, i, c, m = self.initial, self.imu, self.colored, self.model
        gyro = i.gyro_bias_deg_h if i.gyro_bias_initial_deg_h is None else \
            i.gyro_bias_initial_deg_h
        accel = i.accel_bias_ug if i.accel_bias_initial_ug is None else i.accel_bias_initial_ug
        sigma = np.r_[[s.position_m] * 3, [s.velocity_m_s] * 3,
                      [s.tilt_deg * DEG] * 2, [s.heading_deg * DEG],
                      np.asarray(gyro) * DEG / 3600.0, np.asarray(accel) * UG,
                      c.model_sigma(), c.current_sigma_m_s, [self.dvl.scale_sigma],
                      [self.dvl.misalignment_sigma_deg * DEG] * 3,
                      [self.heading.offset_sigma_deg * DEG],
                      [c.current_rate_sigma_m_s2 or UNESTIMATED] * 2,
                      m.transient_sigma(False) if m.transient else [UNESTIMATED] * 3]
        return np.diag(sigma ** 2)

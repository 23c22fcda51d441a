"""Sensor models: what real sensors do to the truth, in core types.

Every sensor is sampled on the simulator's step grid at its own rate and returns
``Emission(topic, t_recv, sample)`` items: ``sample.t`` is the time of validity (the header
stamp), ``t_recv`` when the message reaches the vehicle computer (the bag's log time). Error
sources follow REFERENCE.md: IMU turn-on bias, Gauss-Markov drift, white noise (ARW/VRW), scale
factor and misalignment; DVL scale/bias/noise, misalignment, bottom-lock loss above a range,
random dropouts and outliers; USBL slant-range-dependent noise, wild points and acoustic delay;
GPS only at the surface. Each sensor draws from its own random stream.
"""

from dataclasses import dataclass
import math
from typing import Literal, NamedTuple, Optional

import numpy as np

from model_aided_nav.core import earth, frames
from model_aided_nav.core.config import override, param
from model_aided_nav.core.types import ActuatorSample, DepthSample, FixSample, ImuSample, \
    OrientationSample, RangeSample, VelocitySample

DEG_H = math.pi / 180.0 / 3600.0
"""°/h in rad/s."""
UG = 9.80665e-6
"""µg in m/s²."""


class Emission(NamedTuple):
    """A sensor output: topic, receive time (s) and a core-type sample."""

    topic: str
    t_recv: float
    sample: object


class Truth:
    """The simulator's truth at one step, in core conventions.

    ``depth`` is below the surface (``-h``); ``p_n`` is the exact map-frame (tangent plane at
    the datum) position, computed on first use because most steps need only the IMU.
    """

    __slots__ = ('t', 'lat', 'lon', 'h', 'depth', 'v_eb_n', 'R_n_b', 'omega_nb_b', 'omega_ib_b',
                 'f_ib_b', 'v_wb_b', 'v_c_n', 'rudder', 'stern', 'propeller', 'seabed_depth',
                 'datum', '_p_n')

    def __init__(self, **values):
        for name in self.__slots__[:-1]:
            setattr(self, name, values.pop(name))
        if values:
            raise TypeError(f'unknown truth fields {sorted(values)}')
        self._p_n = None

    @property
    def p_n(self):
        """Map-frame NED position, m."""
        if self._p_n is None:
            self._p_n = earth.geodetic_to_ned(self.lat, self.lon, self.h, self.datum)
        return self._p_n


@dataclass(frozen=True, kw_only=True)
class ImuErrors:
    """IMU error budget; biases are 1σ per axis."""

    gyro_bias_deg_h: float = param(unit='deg/h', lo=0.0, doc='turn-on bias')
    gyro_drift_deg_h: float = param(unit='deg/h', lo=0.0, doc='Gauss-Markov bias drift')
    gyro_drift_tau_s: float = param(3600.0, unit='s', lo=1.0)
    gyro_arw_deg_rt_h: float = param(unit='deg/sqrt(h)', lo=0.0)
    accel_bias_ug: float = param(unit='ug', lo=0.0, doc='turn-on bias')
    accel_drift_ug: float = param(unit='ug', lo=0.0, doc='Gauss-Markov bias drift')
    accel_drift_tau_s: float = param(3600.0, unit='s', lo=1.0)
    accel_vrw_m_s_rt_h: float = param(unit='m/s/sqrt(h)', lo=0.0)
    scale_factor_ppm: float = param(0.0, unit='ppm', lo=0.0)
    misalignment_mrad: float = param(0.0, unit='mrad', lo=0.0,
                                     doc='sensor axes w.r.t. the body, per axis')


IMU_PRESETS = {
    # REFERENCE.md §3.1 simulator presets; drift half the turn-on bias.
    'navigation': ImuErrors(gyro_bias_deg_h=0.005, gyro_drift_deg_h=0.0025,
                            gyro_arw_deg_rt_h=0.003, accel_bias_ug=30.0, accel_drift_ug=15.0,
                            accel_vrw_m_s_rt_h=0.001, scale_factor_ppm=5.0),
    'tactical': ImuErrors(gyro_bias_deg_h=0.5, gyro_drift_deg_h=0.25, gyro_drift_tau_s=1800.0,
                          gyro_arw_deg_rt_h=0.1, accel_bias_ug=300.0, accel_drift_ug=150.0,
                          accel_drift_tau_s=1800.0, accel_vrw_m_s_rt_h=0.03,
                          scale_factor_ppm=100.0),
    'mems': ImuErrors(gyro_bias_deg_h=10.0, gyro_drift_deg_h=5.0, gyro_drift_tau_s=600.0,
                      gyro_arw_deg_rt_h=0.4, accel_bias_ug=50.0, accel_drift_ug=25.0,
                      accel_drift_tau_s=600.0, accel_vrw_m_s_rt_h=0.07,
                      scale_factor_ppm=500.0),
    'ideal': ImuErrors(gyro_bias_deg_h=0.0, gyro_drift_deg_h=0.0, gyro_arw_deg_rt_h=0.0,
                       accel_bias_ug=0.0, accel_drift_ug=0.0, accel_vrw_m_s_rt_h=0.0),
}


@dataclass(frozen=True, kw_only=True)
class ImuConfig:
    """IMU: a grade preset with per-key overrides of its ``ImuErrors``."""

    grade: str = param('navigation', doc=f'one of {sorted(IMU_PRESETS)}')
    rate_hz: float = param(100.0, unit='Hz', lo=1.0, hi=1000.0)
    errors: Optional[dict[str, float]] = param(None, doc='preset overrides, by ImuErrors key')
    latency_s: float = param(0.002, unit='s', lo=0.0, hi=1.0)
    rates: Literal['gyro', 'derived'] = param(
        'gyro', doc='derived: an AHRS that logs the rate of its attitude over each interval '
        '(w.r.t. the navigation frame, so without the earth rate), as low-cost vehicles do')
    stamp_jitter_s: float = param(0.0, unit='s', lo=0.0, hi=0.1,
                                  doc='header stamps off the sampling time, uniform +-')

    def __post_init__(self):
        if self.grade not in IMU_PRESETS:
            raise ValueError(f'grade must be one of {sorted(IMU_PRESETS)}, got {self.grade!r}')

    def resolved(self):
        """Return the preset with the overrides applied."""
        return override(IMU_PRESETS[self.grade], self.errors or {}, 'sensors.imu.errors')


@dataclass(frozen=True, kw_only=True)
class DvlConfig:
    """Bottom-tracking DVL (RDI 300 kHz class: 0.4 % ± 0.2 cm/s in the paper's Table III)."""

    enabled: bool = param(True)
    rate_hz: float = param(1.0, unit='Hz', lo=0.1, hi=20.0)
    lever_arm_m: tuple[float, float, float] = param((-0.3, 0.0, 0.08), unit='m',
                                                    doc='DVL head in the body frame (FRD)')
    scale_sigma: float = param(0.002, unit='-', lo=0.0, hi=0.05, doc='constant scale error')
    bias_sigma_m_s: float = param(0.001, unit='m/s', lo=0.0)
    noise_m_s: float = param(0.01, unit='m/s', lo=0.0)
    misalignment_deg: float = param(0.1, unit='deg', lo=0.0, hi=5.0, doc='per axis, constant')
    min_range_m: float = param(0.5, unit='m', lo=0.0)
    max_range_m: float = param(80.0, unit='m', lo=1.0, doc='bottom lock lost above this')
    dropout_rate_per_s: float = param(1.0 / 900.0, unit='1/s', lo=0.0, doc='random dropouts')
    dropout_mean_s: float = param(5.0, unit='s', lo=0.0)
    outlier_rate: float = param(0.001, unit='-', lo=0.0, hi=1.0, doc='per sample')
    outlier_m_s: tuple[float, float] = param((0.5, 5.0), unit='m/s', lo=0.0)
    latency_s: float = param(0.05, unit='s', lo=0.0, hi=5.0)
    not_provided_blocks: bool = param(
        False, doc='mark unused covariance blocks -1 (REP-145), as common DVL drivers do: '
        'the angular block always, the linear one without bottom lock')


@dataclass(frozen=True, kw_only=True)
class PressureConfig:
    """Pressure (depth) sensor, reported in Pa."""

    enabled: bool = param(True)
    rate_hz: float = param(1.0, unit='Hz', lo=0.1, hi=100.0)
    noise_m: float = param(0.02, unit='m', lo=0.0)
    bias_m: float = param(0.0, unit='m')
    lever_arm_m: tuple[float, float, float] = param((0.1, 0.0, -0.05), unit='m')
    latency_s: float = param(0.0, unit='s', lo=0.0, hi=5.0)


@dataclass(frozen=True, kw_only=True)
class UsblConfig:
    """USBL fixes computed on the support ship and sent to the vehicle over an acoustic link."""

    enabled: bool = param(True)
    rate_hz: float = param(1.0 / 3.0, unit='Hz', lo=0.001, hi=5.0)
    jitter_s: float = param(0.3, unit='s', lo=0.0, doc='uniform jitter of the ping times')
    range_fraction: float = param(0.002, unit='-', lo=0.0, hi=0.1, doc='1σ per axis')
    floor_m: float = param(0.2, unit='m', lo=0.0, doc='1σ at zero range')
    vertical_factor: float = param(1.5, unit='-', lo=0.0)
    wild_rate: float = param(0.01, unit='-', lo=0.0, hi=1.0, doc='fraction of wild points')
    wild_m: tuple[float, float] = param((20.0, 200.0), unit='m', lo=0.0)
    processing_s: float = param(1.0, unit='s', lo=0.0, doc='ship-side processing')
    link_delay_s: float = param(1.0, unit='s', lo=0.0, doc='acoustic telemetry, beyond travel')
    sound_speed_m_s: float = param(1500.0, unit='m/s', lo=1400.0, hi=1600.0)
    ship_m: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit='m',
                                               doc='transducer, local NED')
    lever_arm_m: tuple[float, float, float] = param((0.3, 0.0, -0.1), unit='m',
                                                    doc='transponder in the body frame')
    outages_s: tuple[tuple[float, float], ...] = param(
        (), unit='s', doc='[start, end] windows (from the start) without fixes')


@dataclass(frozen=True, kw_only=True)
class GpsConfig:
    """Surface GNSS; fixes only while the antenna is out of the water."""

    enabled: bool = param(True)
    rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=20.0)
    sigma_m: float = param(2.5, unit='m', lo=0.0, doc='horizontal 1σ per axis')
    vertical_sigma_m: float = param(5.0, unit='m', lo=0.0)
    lever_arm_m: tuple[float, float, float] = param((0.0, 0.0, -0.3), unit='m',
                                                    doc='antenna in the body frame')
    latency_s: float = param(0.1, unit='s', lo=0.0)


@dataclass(frozen=True, kw_only=True)
class CompassConfig:
    """Heading and attitude reference (magnetic compass with tilt sensors)."""

    enabled: bool = param(True)
    rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0)
    heading_sigma_deg: float = param(0.5, unit='deg', lo=0.0)
    heading_bias_deg: float = param(0.5, unit='deg', lo=0.0, doc='1σ of a constant offset')
    tilt_sigma_deg: float = param(0.1, unit='deg', lo=0.0)
    latency_s: float = param(0.01, unit='s', lo=0.0)


@dataclass(frozen=True, kw_only=True)
class ActuatorConfig:
    """Measured propeller speed and fin angles (JointState)."""

    enabled: bool = param(True)
    rate_hz: float = param(10.0, unit='Hz', lo=0.1, hi=100.0)
    propeller_noise_rad_s: float = param(0.2, unit='rad/s', lo=0.0)
    fin_noise_deg: float = param(0.1, unit='deg', lo=0.0)
    latency_s: float = param(0.0, unit='s', lo=0.0)
    stamp_jitter_s: float = param(0.0, unit='s', lo=0.0, hi=0.1,
                                  doc='header stamps off the sampling time, uniform +-')


@dataclass(frozen=True, kw_only=True)
class TruthConfig:
    """Rates of the truth topics, and when they start."""

    rate_hz: float = param(10.0, unit='Hz', lo=0.1, hi=100.0,
                           doc='sim/ground_truth, sim/ground_truth_fix, sim/water_velocity')
    current_rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0)
    start_s: float = param(0.0, unit='s', lo=0.0, doc='the truth starts this long after the '
                           'sensors (a log whose reference begins after its IMU)')


@dataclass(frozen=True, kw_only=True)
class SensorsConfig:
    """Every sensor of a scenario."""

    imu: ImuConfig = param(ImuConfig())
    dvl: DvlConfig = param(DvlConfig())
    pressure: PressureConfig = param(PressureConfig())
    usbl: UsblConfig = param(UsblConfig())
    gps: GpsConfig = param(GpsConfig())
    compass: CompassConfig = param(CompassConfig())
    actuators: ActuatorConfig = param(ActuatorConfig())
    truth: TruthConfig = param(TruthConfig())


class Clock:
    """Decimates the step grid to a sensor rate: ``due(t)`` is True once per period."""

    def __init__(self, rate_hz, t0=0.0):
        self.period = 1.0 / rate_hz
        self.next = t0

    def due(self, t, eps=1e-9):
        """Tell whether ``t`` reached the next sample time (and schedule the one after)."""
        if t + eps < self.next:
            return False
        self.next += self.period * max(1, math.floor((t + eps - self.next) / self.period) + 1)
        return True


def _gauss_markov(value, sigma, tau, dt, rng):
    phi = math.exp(-dt / tau)
    return value * phi + sigma * math.sqrt(1.0 - phi * phi) * rng.standard_normal(value.shape)


class Imu:
    """Strapdown IMU: ``y = M x + b(t) + n`` per triad, ``M = diag(1 + s) R_s_b``."""

    topic = 'imu/data_raw'
    frame_id = 'imu_link'

    def __init__(self, config, rng):
        self.config = config
        self.errors = e = config.resolved()
        self.rng = rng
        self.clock = Clock(config.rate_hz)
        self.dt = 1.0 / config.rate_hz
        R_s_b = frames.rotvec_to_rotmat(rng.standard_normal(3) * e.misalignment_mrad * 1e-3)
        self.M_g = np.diag(1.0 + rng.standard_normal(3) * e.scale_factor_ppm * 1e-6) @ R_s_b
        self.M_a = np.diag(1.0 + rng.standard_normal(3) * e.scale_factor_ppm * 1e-6) @ R_s_b
        self.bias_g = rng.standard_normal(3) * e.gyro_bias_deg_h * DEG_H
        self.bias_a = rng.standard_normal(3) * e.accel_bias_ug * UG
        self.drift_g = rng.standard_normal(3) * e.gyro_drift_deg_h * DEG_H
        self.drift_a = rng.standard_normal(3) * e.accel_drift_ug * UG
        root_hz = math.sqrt(config.rate_hz)
        self.sigma_g = e.gyro_arw_deg_rt_h * math.pi / 180.0 / 60.0 * root_hz
        self.sigma_a = e.accel_vrw_m_s_rt_h / 60.0 * root_hz
        self.cov_g = np.eye(3) * self.sigma_g ** 2 if self.sigma_g > 0 else None
        self.cov_a = np.eye(3) * self.sigma_a ** 2 if self.sigma_a > 0 else None
        self.R_n_b = None  # the attitude at the last sample (derived rates)

    def sample(self, truth):
        """Sample the IMU, if a sample is due."""
        if not self.clock.due(truth.t):
            return []
        e, rng, c = self.errors, self.rng, self.config
        self.drift_g = _gauss_markov(self.drift_g, e.gyro_drift_deg_h * DEG_H,
                                     e.gyro_drift_tau_s, self.dt, rng)
        self.drift_a = _gauss_markov(self.drift_a, e.accel_drift_ug * UG, e.accel_drift_tau_s,
                                     self.dt, rng)
        noise = rng.standard_normal(6)
        if c.rates == 'derived':  # the attitude's rate over the interval, w.r.t. n
            rate = truth.omega_nb_b if self.R_n_b is None else \
                frames.quat_to_rotvec(frames.rotmat_to_quat(self.R_n_b.T @ truth.R_n_b)) / self.dt
            self.R_n_b = truth.R_n_b
        else:
            rate = truth.omega_ib_b
        omega = self.M_g @ rate + self.bias_g + self.drift_g + self.sigma_g * noise[:3]
        f = self.M_a @ truth.f_ib_b + self.bias_a + self.drift_a + self.sigma_a * noise[3:]
        stamp = truth.t + rng.uniform(-c.stamp_jitter_s, c.stamp_jitter_s) \
            if c.stamp_jitter_s else truth.t
        return [Emission(self.topic, truth.t + c.latency_s,
                         ImuSample(t=stamp, omega_ib_b=omega, f_ib_b=f, cov_omega=self.cov_g,
                                   cov_f=self.cov_a))]


class Dvl:
    """Bottom-track DVL velocity in its own (FRD) frame, and altitude over the seabed."""

    topic = 'dvl/twist'
    frame_id = 'dvl_link'
    altitude_topic = 'dvl/altitude'

    def __init__(self, config, rng):
        self.c = config
        self.rng = rng
        self.clock = Clock(config.rate_hz)
        self.lever = np.asarray(config.lever_arm_m)
        self.R_dvl_b = frames.rotvec_to_rotmat(
            rng.standard_normal(3) * math.radians(config.misalignment_deg))
        self.scale = 1.0 + rng.standard_normal() * config.scale_sigma
        self.bias = rng.standard_normal(3) * config.bias_sigma_m_s
        self.cov = np.eye(3) * config.noise_m_s ** 2
        self.dropout_until = -math.inf

    def sample(self, truth):
        """Sample the DVL, if due (NaN velocity without bottom lock)."""
        if not self.clock.due(truth.t):
            return []
        c, rng = self.c, self.rng
        head_depth = truth.depth + truth.R_n_b[2] @ self.lever
        altitude = truth.seabed_depth - head_depth
        if rng.random() < c.dropout_rate_per_s / c.rate_hz:
            self.dropout_until = truth.t + rng.exponential(c.dropout_mean_s)
        locked = (c.min_range_m <= altitude <= c.max_range_m and truth.t >= self.dropout_until)
        t_recv = truth.t + c.latency_s
        if not locked:
            velocity = VelocitySample(t=truth.t, v=np.full(3, np.nan))
            return [Emission(self.topic, t_recv, velocity),
                    Emission(self.altitude_topic, t_recv, RangeSample(t=truth.t,
                                                                      range=float('nan')))]
        v_b = truth.R_n_b.T @ truth.v_eb_n + np.cross(truth.omega_nb_b, self.lever)
        v = self.scale * (self.R_dvl_b @ v_b) + self.bias + c.noise_m_s * rng.standard_normal(3)
        if rng.random() < c.outlier_rate:
            direction = rng.standard_normal(3)
            v = v + direction / np.linalg.norm(direction) * rng.uniform(*c.outlier_m_s)
        altitude_measured = altitude * (1.0 + 0.002 * rng.standard_normal())
        return [Emission(self.topic, t_recv, VelocitySample(t=truth.t, v=v, cov_v=self.cov)),
                Emission(self.altitude_topic, t_recv,
                         RangeSample(t=truth.t, range=float(altitude_measured)))]


class Pressure:
    """Depth of the pressure port, with noise and bias (converted to Pa by the writer)."""

    topic = 'pressure'
    frame_id = 'pressure_link'

    def __init__(self, config, rng):
        self.c = config
        self.rng = rng
        self.clock = Clock(config.rate_hz)
        self.lever = np.asarray(config.lever_arm_m)

    def sample(self, truth):
        """Sample the pressure sensor, if due."""
        if not self.clock.due(truth.t):
            return []
        depth = truth.depth + truth.R_n_b[2] @ self.lever
        depth += self.c.bias_m + self.c.noise_m * self.rng.standard_normal()
        return [Emission(self.topic, truth.t + self.c.latency_s,
                         DepthSample(t=truth.t, depth=float(depth), var=self.c.noise_m ** 2))]


class Usbl:
    """USBL fixes of the transponder, stamped at the ping's time of validity, delivered late."""

    topic = 'fix'
    frame_id = 'usbl_link'

    def __init__(self, config, rng, datum):
        self.c = config
        self.rng = rng
        self.datum = datum
        self.lever = np.asarray(config.lever_arm_m)
        self.ship = np.asarray(config.ship_m)
        self.next_ping = rng.uniform(0.0, 1.0 / config.rate_hz)

    def sample(self, truth):
        """Ping, if due; the fix arrives after travel, processing and the acoustic link."""
        if truth.t + 1e-9 < self.next_ping:
            return []
        c, rng = self.c, self.rng
        self.next_ping += 1.0 / c.rate_hz + rng.uniform(-c.jitter_s, c.jitter_s)
        if any(t0 <= truth.t < t1 for t0, t1 in c.outages_s):
            return []
        p_n = truth.p_n + truth.R_n_b @ self.lever
        slant = float(np.linalg.norm(p_n - self.ship))
        sigma = math.hypot(c.floor_m, c.range_fraction * slant)
        sigmas = np.array([sigma, sigma, sigma * c.vertical_factor])
        measured = p_n + sigmas * rng.standard_normal(3)
        if rng.random() < c.wild_rate:
            bearing = rng.uniform(0.0, 2.0 * math.pi)
            distance = rng.uniform(*c.wild_m)
            measured = measured + distance * np.array([math.cos(bearing), math.sin(bearing), 0.0])
        lat, lon, h = earth.ned_to_geodetic(measured, self.datum)
        delay = 2.0 * slant / c.sound_speed_m_s + c.processing_s + c.link_delay_s
        fix = FixSample(t=truth.t, lat=float(lat), lon=float(lon), h=float(h),
                        cov_ned=np.diag(sigmas ** 2))
        return [Emission(self.topic, truth.t + delay, fix)]


class Gps:
    """Surface GNSS fixes of the antenna, only while it is above water."""

    topic = 'fix'
    frame_id = 'gps_link'

    def __init__(self, config, rng, datum):
        self.c = config
        self.rng = rng
        self.datum = datum
        self.clock = Clock(config.rate_hz)
        self.lever = np.asarray(config.lever_arm_m)

    def sample(self, truth):
        """Fix, if due and the antenna is out of the water."""
        if not self.clock.due(truth.t):
            return []
        c = self.c
        p_n = truth.p_n + truth.R_n_b @ self.lever
        if p_n[2] > 0.0:  # the antenna is under water
            return []
        sigmas = np.array([c.sigma_m, c.sigma_m, c.vertical_sigma_m])
        lat, lon, h = earth.ned_to_geodetic(p_n + sigmas * self.rng.standard_normal(3),
                                            self.datum)
        fix = FixSample(t=truth.t, lat=float(lat), lon=float(lon), h=float(h),
                        cov_ned=np.diag(sigmas ** 2))
        return [Emission(self.topic, truth.t + c.latency_s, fix)]


class Compass:
    """Attitude with heading noise and a constant heading offset."""

    topic = 'compass'
    frame_id = 'compass_link'

    def __init__(self, config, rng):
        self.c = config
        self.rng = rng
        self.clock = Clock(config.rate_hz)
        self.heading_bias = math.radians(config.heading_bias_deg) * rng.standard_normal()
        tilt, heading = math.radians(config.tilt_sigma_deg), math.radians(
            config.heading_sigma_deg)
        self.sigmas = np.array([tilt, tilt, heading])
        self.cov = np.diag(self.sigmas ** 2)

    def sample(self, truth):
        """Sample the attitude, if due."""
        if not self.clock.due(truth.t):
            return []
        roll, pitch, yaw = frames.rotmat_to_euler(truth.R_n_b)
        e = self.sigmas * self.rng.standard_normal(3)
        q = frames.euler_to_quat(roll + e[0], pitch + e[1], yaw + self.heading_bias + e[2])
        return [Emission(self.topic, truth.t + self.c.latency_s,
                         OrientationSample(t=truth.t, q_n_b=q, cov_att_n=self.cov))]


class Actuators:
    """Measured shaft speed (rad/s) and fin angles (rad)."""

    topic = 'actuators/joint_states'
    frame_id = ''

    def __init__(self, config, rng):
        self.c = config
        self.rng = rng
        self.clock = Clock(config.rate_hz)

    def sample(self, truth):
        """Sample the joint states, if due."""
        if not self.clock.due(truth.t):
            return []
        c, n = self.c, self.rng.standard_normal(3)
        fin = math.radians(c.fin_noise_deg)
        values = {'propeller': truth.propeller + c.propeller_noise_rad_s * n[0],
                  'rudder': truth.rudder + fin * n[1],
                  'stern_plane': truth.stern + fin * n[2]}
        stamp = truth.t + self.rng.uniform(-c.stamp_jitter_s, c.stamp_jitter_s) \
            if c.stamp_jitter_s else truth.t
        return [Emission(self.topic, truth.t + c.latency_s,
                         ActuatorSample(t=stamp, values=values))]


def build_sensors(config, rng, datum):
    """Sensor objects of a ``SensorsConfig``, each with its own child random stream."""
    streams = rng.spawn(7)
    sensors = [Imu(config.imu, streams[0])]
    for enabled, make in ((config.dvl.enabled, lambda: Dvl(config.dvl, streams[1])),
                          (config.pressure.enabled,
                           lambda: Pressure(config.pressure, streams[2])),
                          (config.usbl.enabled, lambda: Usbl(config.usbl, streams[3], datum)),
                          (config.gps.enabled, lambda: Gps(config.gps, streams[4], datum)),
                          (config.compass.enabled, lambda: Compass(config.compass, streams[5])),
                          (config.actuators.enabled,
                           lambda: Actuators(config.actuators, streams[6]))):
        if enabled:
            sensors.append(make())
    return sensors

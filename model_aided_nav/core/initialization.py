"""Start-up of the filter: position, attitude and velocity from sensors or parameters.

Position comes from the first usable fix (carried forward to the start time with the
velocity, since an acoustic fix is seconds old when it arrives) or from parameters. Roll and
pitch come from leveling: the mean specific force ``f`` (FRD) over a window gives roll
``atan2(-f_y, -f_z)`` and pitch ``atan2(f_x, hypot(f_y, f_z))``, exact at rest or at constant
velocity. Heading comes from the compass, from a parameter, or, for an IMU that senses the
earth's rotation, from gyrocompassing while stationary: the mean angular rate resolved in the
level frame has horizontal components ``(Ω cos L cos ψ, -Ω cos L sin ψ)``, so
``ψ = atan2(-ω_y, ω_x)`` (Titterton & Weston 2004, §10.2), with a heading error of about
``sqrt(b_g² + N²/T) / (Ω cos L)`` for gyro bias ``b_g``, angle random walk ``N`` and window
``T``, which becomes the initial heading variance.

A fix stamped more than the filter's ``max_ahead_s`` ahead of the IMU is from a clock ahead
of the vehicle's, as the filter judges its fixes: it is not started from (carried "forward"
by its negative age, it was moved back along the velocity), and the wait says so.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Literal, Optional

import numpy as np

from model_aided_nav.core import earth, frames, strapdown
from model_aided_nav.core.config import param
from model_aided_nav.core.eskf import LAYOUT as L

DEG = math.pi / 180.0


@dataclass(frozen=True, kw_only=True)
class InitConfig:
    """Where the initial state comes from."""

    position: Literal['fix', 'parameter'] = param('fix')
    heading: Literal['compass', 'gyrocompass', 'parameter'] = param('compass')
    leveling_s: float = param(1.0, unit='s', lo=0.01, doc='specific force averaged over')
    velocity_sigma_m_s: float = param(2.0, unit='m/s', lo=0.01,
                                      doc='without a DVL sample to start from')
    position_deg_m: Optional[tuple[float, float, float]] = param(
        None, doc='with position: parameter; lat (deg), lon (deg), h (m, up)')
    position_sigma_m: float = param(10.0, unit='m', lo=0.01, doc='of position_deg_m')
    heading_deg: Optional[float] = param(None, unit='deg', doc='with heading: parameter')
    heading_sigma_deg: float = param(5.0, unit='deg', lo=0.001, doc='of heading_deg')
    gyrocompass_s: float = param(120.0, unit='s', lo=1.0, doc='stationary averaging window')
    stationary_rate_deg_s: float = param(0.05, unit='deg/s', lo=0.0,
                                         doc='larger rate spread: not stationary')
    stationary_accel_m_s2: float = param(0.05, unit='m/s2', lo=0.0,
                                         doc='larger specific-force spread: not stationary')

    def __post_init__(self):
        if self.position == 'parameter' and self.position_deg_m is None:
            raise ValueError('position: parameter needs position_deg_m')
        if self.heading == 'parameter' and self.heading_deg is None:
            raise ValueError('heading: parameter needs heading_deg')


def leveling(f_ib_b):
    """Roll and pitch (rad) of a mean specific force (FRD, m/s²)."""
    f = f_ib_b
    return math.atan2(-f[1], -f[2]), math.atan2(f[0], math.hypot(f[1], f[2]))


def gyrocompass(omega_ib_b, roll, pitch):
    """Heading (rad) from a mean angular rate at rest (FRD, rad/s) and the leveling angles."""
    R_level_b = frames.euler_to_rotmat(roll, pitch, 0.0)
    w = R_level_b @ np.asarray(omega_ib_b, dtype=float)
    return math.atan2(-w[1], w[0])


class Initializer:
    """Collects what ``InitConfig`` asks for, then starts ``fusion`` (``imu`` returns True).

    Feed it every IMU sample and every fix, compass attitude and DVL velocity; it says in
    ``fusion.waiting`` what it still waits for.
    """

    def __init__(self, fusion, config=InitConfig()):
        self.fusion = fusion
        self.config = config
        self.samples = deque()
        self.fix = None
        self.orientation = None
        self.dvl_v = None
        self.restarts = 0  # gyrocompass windows spoiled by motion
        self.fixes_ahead = 0  # fixes stamped more than max_ahead_s ahead of the IMU

    def _window_s(self):
        c = self.config
        return c.gyrocompass_s if c.heading == 'gyrocompass' else c.leveling_s

    def _stationary(self, rates, forces):
        c = self.config
        return (np.std(rates, axis=0).max() <= c.stationary_rate_deg_s * DEG and
                np.std(np.linalg.norm(forces, axis=1)) <= c.stationary_accel_m_s2)

    def imu(self, sample):
        """Collect an IMU sample; initialize once everything is there. True when started."""
        window = self._window_s()
        self.samples.append((sample.t, np.asarray(sample.omega_ib_b, dtype=float),
                             np.asarray(sample.f_ib_b, dtype=float)))
        while self.samples and sample.t - self.samples[0][0] > window:
            self.samples.popleft()
        c = self.config
        waiting = []
        ahead_s = self.fusion.config.max_ahead_s
        if self.fix is not None and self.fix.t > sample.t + ahead_s:
            self.fix, self.fixes_ahead = None, self.fixes_ahead + 1
        if c.position == 'fix' and self.fix is None:
            waiting.append(f'a fix ({self.fixes_ahead} stamped more than {ahead_s:g} s ahead '
                           'of the IMU)' if self.fixes_ahead else 'a fix')
        if c.heading == 'compass' and self.orientation is None:
            waiting.append('a compass heading')
        span = self.samples[-1][0] - self.samples[0][0]
        if span < 0.9 * window:
            rest = f' at rest (moved {self.restarts}x)' if self.restarts else ' at rest'
            waiting.append(f'{window:g} s of IMU' + (rest if c.heading == 'gyrocompass'
                                                     else ''))
        self.fusion.waiting = 'waiting for ' + ', '.join(waiting) if waiting else ''
        if waiting:
            return False
        rates = np.array([s[1] for s in self.samples])
        forces = np.array([s[2] for s in self.samples])
        if c.heading == 'gyrocompass' and not self._stationary(rates, forces):
            self.restarts += 1
            self.samples.clear()
            return False
        self._start(sample, rates.mean(axis=0), forces.mean(axis=0), span)
        self.fusion.imu(sample)
        return True

    def _start(self, sample, omega, f, span):
        c, fc = self.config, self.fusion.config
        roll, pitch = leveling(f)
        P = fc.initial_covariance()
        if c.position == 'parameter':
            lat, lon, h = c.position_deg_m
            datum = earth.Datum(lat * DEG, lon * DEG, h)
        else:
            datum = earth.Datum(self.fix.lat, self.fix.lon, self.fix.h)
        if c.heading == 'compass':
            yaw = frames.quat_to_euler(self.orientation.q_n_b)[2] + fc.heading.offset_deg * DEG
        elif c.heading == 'parameter':
            yaw = c.heading_deg * DEG
            P[L.att.stop - 1, L.att.stop - 1] = (c.heading_sigma_deg * DEG) ** 2
        else:
            yaw = gyrocompass(omega, roll, pitch)
            noise = fc.process_noise()
            # The horizontal gyros find north; the worse of the two sets the error.
            variance = np.square(np.broadcast_to(noise.gyro_bias_sigma, 3)) + \
                np.square(np.broadcast_to(noise.gyro_arw, 3)) / span
            rate_error = math.sqrt(float(variance[:2].max()))
            sigma = rate_error / (earth.OMEGA_IE * max(math.cos(datum.lat), 1e-3))
            P[L.att.stop - 1, L.att.stop - 1] = min(sigma, math.pi) ** 2
        R_n_b = frames.euler_to_rotmat(roll, pitch, yaw)
        if c.heading == 'gyrocompass':
            v_n = np.zeros(3)  # at rest, by the stationarity test
            P[L.v, L.v] = np.eye(3) * 0.01 ** 2
        elif self.dvl_v is not None:
            v_n = R_n_b @ (self.fusion.mounts['dvl'].R_s_b.T @ self.dvl_v)
        else:
            v_n = np.zeros(3)
            P[L.v, L.v] = np.eye(3) * c.velocity_sigma_m_s ** 2
        if c.position == 'parameter':
            p = (datum.lat, datum.lon, datum.h)
            P[L.p, L.p] = np.eye(3) * c.position_sigma_m ** 2
        else:
            lever_n = R_n_b @ self.fusion.mounts['fix'].r_b
            p = earth.ned_to_geodetic(-lever_n, datum)
            # The fix is older than now (acoustic delay): carry it forward with the velocity.
            age = sample.t - self.fix.t
            p = earth.ned_to_geodetic(v_n * age, earth.Datum(*p))
            if self.fix.cov_ned is not None:
                P[L.p, L.p] = self.fix.cov_ned
            P[L.p, L.p] += P[L.v, L.v] * age ** 2
        nav = strapdown.NavState.from_arrays(*p, v_n, frames.rotmat_to_quat(R_n_b))
        self.fusion.initialize(sample.t, nav, P)
        self.fusion.waiting = ''

    def measurement(self, kind, sample):
        """Remember the latest usable fix, compass attitude or DVL velocity."""
        if kind == 'fix' and sample.has_fix and math.isfinite(sample.lat):
            self.fix = sample
        elif kind == 'heading':
            self.orientation = sample
        elif kind == 'dvl' and np.all(np.isfinite(sample.v)):
            self.dvl_v = np.asarray(sample.v, dtype=float)

"""Mission geometry, line-of-sight guidance and the heading / depth / speed autopilots.

The guidance and autopilots act on the simulator's truth (a perfect navigation feedback): the
simulator makes trajectories, it does not evaluate control. Fin signs follow the vehicle YAML
(the signs of ``N_uudr`` and ``M_uuds``): on REMUS positive rudder turns the nose to port and
positive stern plane pitches it down, on the LAUV both the other way.
"""

from dataclasses import dataclass
import math
from typing import Literal, Optional

import numpy as np

from model_aided_nav.core.config import param


@dataclass(frozen=True, kw_only=True)
class PathConfig:
    """Horizontal path: explicit waypoints or a generated survey pattern (local NED, m)."""

    type: Literal['waypoints', 'lawnmower', 'square', 'reciprocal'] = param('waypoints')
    waypoints_m: tuple[tuple[float, float], ...] = param((), unit='m',
                                                         doc='[north, east] pairs')
    heading_deg: float = param(0.0, unit='deg', doc='direction of the first leg')
    leg_length_m: float = param(500.0, unit='m', lo=1.0)
    spacing_m: float = param(50.0, unit='m', lo=0.0, doc='lawnmower line spacing')
    legs: int = param(4, lo=1, doc='lawnmower lines, square sides, or reciprocal tracks')
    repeat: bool = param(True, doc='start the path again after the last waypoint')
    lookahead_m: float = param(12.0, unit='m', lo=0.5, doc='line-of-sight lookahead')
    acceptance_m: float = param(5.0, unit='m', lo=0.1, doc='waypoint acceptance radius')


@dataclass(frozen=True, kw_only=True)
class Step:
    """From ``t_s`` on, hold ``depth_m`` and ``speed_m_s`` (None keeps the previous value)."""

    t_s: float = param(0.0, unit='s', lo=0.0)
    depth_m: Optional[float] = param(None, unit='m', lo=0.0)
    speed_m_s: Optional[float] = param(None, unit='m/s', lo=0.0, hi=3.0)


@dataclass(frozen=True, kw_only=True)
class AutopilotConfig:
    """Autopilot gains (tuned for REMUS 100; a different vehicle may need its own)."""

    rate_hz: float = param(10.0, unit='Hz', lo=1.0, hi=100.0)
    heading_kp: float = param(1.2, unit='rad/rad', lo=0.0)
    heading_kd: float = param(1.5, unit='rad/(rad/s)', lo=0.0)
    heading_ki: float = param(0.05, unit='rad/(rad s)', lo=0.0)
    depth_kp: float = param(0.08, unit='rad/m', lo=0.0)
    depth_ki: float = param(0.004, unit='rad/(m s)', lo=0.0)
    pitch_limit_rad: float = param(0.35, unit='rad', lo=0.0, hi=1.2)
    pitch_kp: float = param(2.0, unit='rad/rad', lo=0.0)
    pitch_kd: float = param(1.5, unit='rad/(rad/s)', lo=0.0)
    cruise_speed_m_s: float = param(1.54, unit='m/s', lo=0.1, doc='feed-forward calibration')
    cruise_prop_rad_s: float = param(157.08, unit='rad/s', lo=1.0, doc='shaft speed at it')


def waypoints(path, start_n=0.0, start_e=0.0):
    """Return the path's waypoints, ndarray (N, 2) of [north, east] m."""
    if path.type == 'waypoints':
        if len(path.waypoints_m) < 2:
            raise ValueError('path.waypoints_m: at least two waypoints are needed')
        return np.asarray(path.waypoints_m, dtype=float)
    psi = math.radians(path.heading_deg)
    along = np.array([math.cos(psi), math.sin(psi)])
    across = np.array([-math.sin(psi), math.cos(psi)])
    start = np.array([start_n, start_e])
    L = path.leg_length_m
    if path.type == 'lawnmower':
        points = []
        for i in range(path.legs):
            a, b = (0.0, L) if i % 2 == 0 else (L, 0.0)
            offset = i * path.spacing_m * across
            points += [start + a * along + offset, start + b * along + offset]
        return np.array(points)
    if path.type == 'square':
        corners = [start, start + L * along, start + L * (along + across), start + L * across]
        return np.array([corners[i % 4] for i in range(path.legs + 1)])
    # reciprocal: back and forth on one line
    return np.array([start + (L if i % 2 else 0.0) * along for i in range(path.legs + 1)])


class Guidance:
    """Line-of-sight path following over a waypoint list (Fossen 2011 §10.3.2).

    Leg ``i`` runs from point ``i`` to point ``i + 1``; a repeating path closes back to the
    first point, a non-repeating one holds its last leg's line.
    """

    def __init__(self, points, lookahead_m, acceptance_m, repeat):
        points = np.asarray(points, dtype=float)
        keep = np.r_[True, np.hypot(*np.diff(points, axis=0).T) > 1e-6]
        points = points[keep]
        if repeat and len(points) > 2 and np.hypot(*(points[-1] - points[0])) < 1e-6:
            points = points[:-1]
        if len(points) < 2:
            raise ValueError('path: at least two distinct waypoints are needed')
        self.points = points
        self.lookahead = lookahead_m
        self.acceptance = acceptance_m
        self.repeat = repeat
        self.leg = 0

    def heading(self, north, east):
        """Desired heading (rad) at position (north, east) m; advances legs as they end."""
        pos = np.array([north, east])
        n = len(self.points)
        while True:
            a, b = self.points[self.leg % n], self.points[(self.leg + 1) % n]
            length = float(np.hypot(*(b - a)))
            t = (b - a) / length
            rel = pos - a
            last = not self.repeat and self.leg >= n - 2
            if last or rel @ t < length - self.acceptance:
                break
            self.leg += 1
        cross = float(t[0] * rel[1] - t[1] * rel[0])
        return math.atan2(t[1], t[0]) - math.atan2(cross, self.lookahead)


def schedule_at(steps, t):
    """Depth (m) and speed (m/s) demanded at time ``t`` by a list of ``Step``."""
    depth, speed = None, None
    for step in sorted(steps, key=lambda s: s.t_s):
        if step.t_s > t:
            break
        depth = step.depth_m if step.depth_m is not None else depth
        speed = step.speed_m_s if step.speed_m_s is not None else speed
    if depth is None or speed is None:
        raise ValueError('schedule: the first step must give both depth_m and speed_m_s')
    return depth, speed


def wrap_angle(a):
    """Angle wrapped to (-π, π]."""
    return math.atan2(math.sin(a), math.cos(a))


class Autopilot:
    """Heading (PID on rudder), depth (PI to a pitch demand, PD on stern plane), speed (rpm)."""

    def __init__(self, config, yaw_sign=-1.0, pitch_sign=-1.0):
        """``yaw_sign``, ``pitch_sign``: signs of the moments of a positive rudder, stern plane."""
        self.c = config
        self.yaw_sign, self.pitch_sign = yaw_sign, pitch_sign
        self.depth_integral = 0.0
        self.heading_integral = 0.0

    def propeller_for_speed(self, speed_m_s):
        """Shaft speed (rad/s) for a speed demand: the cruise-point linear feed-forward."""
        return speed_m_s * self.c.cruise_prop_rad_s / self.c.cruise_speed_m_s

    def command(self, dt, heading_d, depth_d, speed_d, yaw, pitch, depth, r, q):
        """Actuator commands ``(rudder_rad, stern_rad, propeller_rad_s)``."""
        c = self.c
        heading_error = wrap_angle(heading_d - yaw)
        if abs(heading_error) < 0.2:  # integrate only near the line: no windup in turns
            self.heading_integral += heading_error * dt
        rudder = self.yaw_sign * (c.heading_kp * heading_error
                                  + c.heading_ki * self.heading_integral - c.heading_kd * r)
        error = depth_d - depth
        pitch_d = -(c.depth_kp * error + c.depth_ki * self.depth_integral)
        if abs(pitch_d) < c.pitch_limit_rad:  # anti-windup: integrate only when unsaturated
            self.depth_integral += error * dt
        pitch_d = min(max(pitch_d, -c.pitch_limit_rad), c.pitch_limit_rad)
        stern = -self.pitch_sign * (c.pitch_kp * (pitch - pitch_d) + c.pitch_kd * q)
        return rudder, stern, self.propeller_for_speed(speed_d)

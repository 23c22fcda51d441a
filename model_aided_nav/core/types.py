"""Sensor samples and navigation solutions exchanged between the adapters and the core.

Everything here is in core conventions (``core.frames``): NED navigation frame, FRD body (or
sensor) frame, SI units, radians, time ``t`` as float seconds. A covariance of ``None`` means
"not provided by the source" (REP-145); the consumer then applies its configured default.
``cov_error`` says why a source's covariance was not taken (malformed: not symmetric, a
negative variance, NaN) while its measurement was; ``''`` when nothing was wrong.
"""

from dataclasses import dataclass, field
from typing import Mapping, Optional

import numpy as np

Array = np.ndarray


@dataclass(frozen=True, slots=True)
class ImuSample:
    """Sampled angular rate ``omega_ib_b`` (rad/s) and specific force ``f_ib_b`` (m/s²), FRD.

    At rest and level, ``f_ib_b`` is about ``[0, 0, -9.81]`` (the reaction to gravity points
    up, i.e. along -z of FRD).
    """

    t: float
    omega_ib_b: Array
    f_ib_b: Array
    cov_omega: Optional[Array] = None
    cov_f: Optional[Array] = None


@dataclass(frozen=True, slots=True)
class VelocitySample:
    """Linear velocity ``v`` (m/s) with optional angular velocity ``omega`` (rad/s).

    The frame that resolves them is the caller's knowledge: a sensor or body FRD frame for a
    DVL or model output, NED for a current. A DVL sample without bottom lock carries NaN.
    """

    t: float
    v: Array
    cov_v: Optional[Array] = None
    omega: Optional[Array] = None
    cov_omega: Optional[Array] = None
    cov_error: str = ''


@dataclass(frozen=True, slots=True)
class OrientationSample:
    """Attitude ``q_n_b`` (xyzw) with the covariance of the NED rotation-vector error (rad²)."""

    t: float
    q_n_b: Array
    cov_att_n: Optional[Array] = None
    cov_error: str = ''


@dataclass(frozen=True, slots=True)
class DepthSample:
    """Depth of the pressure sensor below the surface (m, positive down) and its variance (m²)."""

    t: float
    depth: float
    var: Optional[float] = None
    cov_error: str = ''


@dataclass(frozen=True, slots=True)
class FixSample:
    """Geodetic position fix: ``lat``, ``lon`` (rad), ellipsoidal height ``h`` (m, up).

    ``cov_ned`` is the 3x3 position covariance (m²) in NED; ``has_fix`` is False when the
    source reported no fix (NavSatFix status -1).
    """

    t: float
    lat: float
    lon: float
    h: float
    cov_ned: Optional[Array] = None
    has_fix: bool = True
    cov_error: str = ''


@dataclass(frozen=True, slots=True)
class RangeSample:
    """A range reading (m), e.g. DVL altitude; NaN when the reading is outside its valid span."""

    t: float
    range: float


@dataclass(frozen=True, slots=True)
class ActuatorSample:
    """Actuator values by core name (``propeller`` rad/s, fins rad) after sign/scale mapping.

    ``non_finite`` names the actuators whose value the message had but not finite (left out
    of ``values``).
    """

    t: float
    values: Mapping[str, float] = field(default_factory=dict)
    non_finite: tuple = ()


@dataclass(frozen=True, slots=True)
class NavSolution:
    """A navigation solution in core conventions.

    Attributes
    ----------
    t : float
        Time of validity, s.
    p_n : ndarray (3,)
        Position in the local NED frame of the map datum, m.
    v_eb_n : ndarray (3,)
        Earth-relative velocity in NED, m/s.
    q_n_b : ndarray (4,)
        Attitude, xyzw.
    omega_eb_b : ndarray (3,)
        Earth-relative angular rate in FRD, rad/s.
    P_pose : ndarray (6, 6) or None
        Covariance of ``[δp_n, φ_n]`` (m², rad²), the attitude error as a NED rotation vector.
    P_v_n : ndarray (3, 3) or None
        Velocity covariance in NED, (m/s)².
    P_omega_b : ndarray (3, 3) or None
        Angular-rate covariance in FRD, (rad/s)².
    """

    t: float
    p_n: Array
    v_eb_n: Array
    q_n_b: Array
    omega_eb_b: Array
    P_pose: Optional[Array] = None
    P_v_n: Optional[Array] = None
    P_omega_b: Optional[Array] = None


OK, WARN, ERROR, STALE = 0, 1, 2, 3
"""Health levels, numerically equal to diagnostic_msgs/DiagnosticStatus levels."""


@dataclass(frozen=True, slots=True)
class HealthStatus:
    """One component's health for diagnostics: level (OK/WARN/ERROR/STALE), message, values."""

    name: str
    level: int
    message: str
    values: Mapping[str, object] = field(default_factory=dict)
    hardware_id: str = ''

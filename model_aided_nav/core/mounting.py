"""Sensor mountings as TF states them, and the core quantities the filter takes from them.

Every sensor is mounted the same way, as a ``/tf_static`` transform would state it: parent
``base_link`` (REP-103 FLU: x forward, y port, z up), child the sensor's frame (its messages'
``frame_id``). ``translation_m`` is the sensor frame's origin in ``base_link``, metres;
the rotation is the orientation of the sensor's axes in ``base_link``, so that a vector
measured in the sensor frame is ``v_base = R v_sensor`` — either ``quaternion_xyzw`` (as TF
writes it) or ``rpy_deg`` (roll, pitch, yaw about base_link's x, y, z: ``Rz Ry Rx``).

The core works in FRD with the IMU as its navigation point (the strapdown integrates what
the IMU senses where it is): ``R_b_s`` (sensor FRD axes into body FRD, ``F R F`` with
``F = diag(1, -1, -1)``) and the lever arm of a sensor from the IMU, in body FRD,
``F (t_sensor - t_imu)``.
"""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.config import param

F = frames.R_FLU_FRD


@dataclass(frozen=True, kw_only=True)
class Mounting:
    """Where a sensor is on the vehicle: its frame in base_link (FLU), as a TF transform."""

    translation_m: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), unit='m', doc='origin of the sensor frame in base_link (FLU: x '
        'forward, y port, z up)')
    quaternion_xyzw: Optional[tuple[float, float, float, float]] = param(
        None, doc='orientation of the sensor axes in base_link, as TF: v_base = R v_sensor')
    rpy_deg: Optional[tuple[float, float, float]] = param(
        None, unit='deg', doc='the same rotation as roll, pitch, yaw about base_link x, y, z '
        '(instead of quaternion_xyzw)')

    def __post_init__(self):
        if self.quaternion_xyzw is not None and self.rpy_deg is not None:
            raise ValueError('give quaternion_xyzw or rpy_deg, not both')
        if self.quaternion_xyzw is not None:
            norm = math.sqrt(sum(v * v for v in self.quaternion_xyzw))
            if abs(norm - 1.0) > 1e-3:
                raise ValueError(f'quaternion_xyzw is not a unit quaternion (norm {norm:.6g})')

    def R_base_sensor(self):
        """Return the rotation (3, 3) of the sensor axes into base_link's (``v_base = R v_s``)."""
        if self.quaternion_xyzw is not None:
            return frames.quat_to_rotmat(frames.quat_normalize(np.asarray(self.quaternion_xyzw)))
        if self.rpy_deg is not None:
            return frames.euler_to_rotmat(*(math.radians(a) for a in self.rpy_deg))
        return np.eye(3)

    def R_b_s(self):
        """Return the same rotation between FRD axes: sensor FRD into body FRD."""
        return F @ self.R_base_sensor() @ F

    def r_b_m(self, origin=None):
        """Return the position (3,) in body FRD from ``origin`` (a ``Mounting``; base_link)."""
        t = np.asarray(self.translation_m, dtype=float)
        if origin is not None:
            t = t - np.asarray(origin.translation_m, dtype=float)
        return F @ t

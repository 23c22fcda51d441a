"""sensor_msgs/NavSatFix <-> ``FixSample`` (USBL via the acoustic link, or surface GNSS).

The header stamp is the fix's time of validity, which may be seconds before the message
arrives. NavSatFix covariance is in ENU (m²); the core wants NED. ``position_covariance_type``
0 (unknown) gives ``cov_ned=None``; so does a malformed one, with the reason in ``cov_error``.
"""

import numpy as np

from model_aided_nav.core.frames import R_ENU_NED, rotate_covariance
from model_aided_nav.core.types import FixSample
from msg_adapters.common import covariance_field, sec_to_ns, sensor_covariance, stamp_to_sec
from msg_adapters.errors import MessageError

STATUS_NO_FIX = -1
STATUS_FIX = 0
COVARIANCE_TYPE_UNKNOWN = 0
COVARIANCE_TYPE_KNOWN = 3


def fix_from_navsat(msg):
    """``FixSample`` (rad, rad, m; NED covariance) of a NavSatFix.

    A message with status -1 (no fix) gives ``has_fix=False`` and is not checked further.

    Raises
    ------
    MessageError
        Non-finite or out-of-range latitude/longitude/altitude.
    """
    t = stamp_to_sec(msg.header.stamp)
    lat, lon, alt = float(msg.latitude), float(msg.longitude), float(msg.altitude)
    if int(msg.status.status) == STATUS_NO_FIX:
        return FixSample(t=t, lat=np.radians(lat), lon=np.radians(lon), h=alt, has_fix=False)
    for name, value, bound in (('latitude', lat, 90.0), ('longitude', lon, 180.0),
                               ('altitude', alt, np.inf)):
        if not np.isfinite(value) or abs(value) > bound:
            raise MessageError(name, f'invalid value {value}')
    cov, error = None, ''
    if int(msg.position_covariance_type) != COVARIANCE_TYPE_UNKNOWN:
        cov_enu, error = sensor_covariance(msg.position_covariance, 3, 'position_covariance')
        cov = None if cov_enu is None else rotate_covariance(R_ENU_NED, cov_enu)
    return FixSample(t=t, lat=np.radians(lat), lon=np.radians(lon), h=alt, cov_ned=cov,
                     cov_error=error)


def fix_to_navsat(kit, sample, frame_id, service=0):
    """NavSatFix of a ``FixSample`` (``service`` bits per NavSatStatus; 0 for acoustic fixes)."""
    known = sample.cov_ned is not None
    cov = None if not known else rotate_covariance(R_ENU_NED, sample.cov_ned)
    status = kit.new('sensor_msgs/msg/NavSatStatus',
                     status=STATUS_FIX if sample.has_fix else STATUS_NO_FIX, service=service)
    return kit.new(
        'sensor_msgs/msg/NavSatFix',
        header=kit.header(sec_to_ns(sample.t), frame_id),
        status=status,
        latitude=float(np.degrees(sample.lat)),
        longitude=float(np.degrees(sample.lon)),
        altitude=float(sample.h),
        position_covariance=covariance_field(cov, 3),
        position_covariance_type=COVARIANCE_TYPE_KNOWN if known else COVARIANCE_TYPE_UNKNOWN,
    )

"""sensor_msgs/NavSatFix <-> ``FixSample`` (USBL via the acoustic link, or surface GNSS).

The header stamp is the fix's time of validity, which may be seconds before the message
arrives. NavSatFix covariance is in ENU (m²); the core wants NED. ``position_covariance_type``
0 (unknown) gives ``cov_ned=None``; so does a malformed one, with the reason in ``cov_error``.
"""

import numpy as np

from model_aided_nav.core.frames import R_ENU_NED, rotate_covariance
from model_aided_nav.core.types import FixSample
from msg_adapters import cdr
from msg_adapters.common import SYMMETRY_ATOL, SYMMETRY_RTOL, covariance_field, sec_to_ns, \
    sensor_covariance, stamp_to_sec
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


def fixes_from_cdr(raws, deserialize):
    """``(t, lat, lon, h, cov_ned)`` arrays of serialized NavSatFix messages, in their order.

    What ``fix_from_navsat`` gives each message (s, rad, rad, m; NED covariance, NaN where it
    gives None, whatever its ``has_fix``), decoded together with numpy for the messages of one
    layout (little-endian, frame names of one length): a log's hour of fixes. A message that
    ``fix_from_navsat`` would refuse, and one of another byte order, is read by it one at a
    time (``deserialize(i)`` gives message ``i``): the same numbers, the same ``MessageError``.
    """
    n = len(raws)
    t, lat, lon, h = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cov = np.full((n, 3, 3), np.nan)
    for (encapsulation, size, _), rows in cdr.layouts(raws).items():
        rows = np.array(rows)
        if encapsulation == cdr.LITTLE_ENDIAN[:2]:
            _, _, _, end = cdr.read_header(raws[rows[0]])
            doubles = 4 + cdr.align(cdr.align(end + 1, 2) + 2, 8)  # after status and service
            if doubles + 12 * 8 + 1 <= size:
                plain = _decode_fixes(b''.join(raws[i] for i in rows), size, end, doubles,
                                      (t, lat, lon, h, cov), rows)
                rows = rows[~plain]
        for i in rows:
            fix = fix_from_navsat(deserialize(i))
            t[i], lat[i], lon[i], h[i] = fix.t, fix.lat, fix.lon, fix.h
            if fix.cov_ned is not None:
                cov[i] = fix.cov_ned
    return t, lat, lon, h, cov


def _decode_fixes(data, size, end, doubles, out, rows):
    """Decode messages of one little-endian layout into ``out`` at ``rows``; say which.

    The others (a value ``fix_from_navsat`` refuses) are left for it.
    """
    fields = np.dtype({'names': ['sec', 'nanosec', 'status', 'values', 'kind'],
                       'formats': ['<i4', '<u4', 'i1', ('<f8', 12), 'u1'],
                       'offsets': [4, 8, 4 + end, doubles, doubles + 12 * 8],
                       'itemsize': size})
    m = np.frombuffer(data, dtype=fields)
    values = m['values']
    lat, lon, alt = values[:, 0], values[:, 1], values[:, 2]
    no_fix = m['status'] == STATUS_NO_FIX
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(values[:, :3]).all(axis=1) & (np.abs(lat) <= 90.0) & \
            (np.abs(lon) <= 180.0)
    plain = no_fix | valid
    t, la, lo, h, cov = out
    taken = rows[plain]
    t[taken] = m['sec'][plain].astype(float) + m['nanosec'][plain].astype(float) * 1e-9
    la[taken], lo[taken], h[taken] = np.radians(lat[plain]), np.radians(lon[plain]), alt[plain]
    # The covariances sensor_covariance takes as they are (REP-145: none if -1 first or all
    # zero; none if not finite, asymmetric or with a negative variance).
    P = values[:, 3:].reshape(-1, 3, 3)
    with np.errstate(invalid='ignore'):
        largest = np.abs(P).max(axis=(1, 2))
        asymmetry = np.abs(P - np.swapaxes(P, 1, 2)).max(axis=(1, 2))
        taken_cov = plain & ~no_fix & (m['kind'] != COVARIANCE_TYPE_UNKNOWN) & \
            (P[:, 0, 0] != -1.0) & (largest != 0.0) & np.isfinite(largest) & \
            (np.diagonal(P, axis1=1, axis2=2).min(axis=1) >= 0.0) & \
            (asymmetry <= SYMMETRY_RTOL * largest + SYMMETRY_ATOL)
    cov[rows[taken_cov]] = R_ENU_NED @ P[taken_cov] @ R_ENU_NED.T
    return plain

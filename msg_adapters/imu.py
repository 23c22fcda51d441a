"""sensor_msgs/Imu <-> core: rates and specific force (``imu/data_raw``), orientation.

The same message type carries the raw IMU stream and the ``compass`` orientation.

Input axes are declared by a convention (REP-145 default: FLU body, specific force +9.81 m/s² up
at rest), and ``R_b_s`` rotates the sensor's FRD axes into the vehicle body FRD axes (the
mounting rotation; identity when the IMU is aligned with the body).
"""

import math
import struct

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.types import ImuSample, OrientationSample
from msg_adapters import cdr
from msg_adapters.common import covariance, covariance_field, not_provided, quaternion, \
    rotated, sec_to_ns, sensor_covariance, stamp_to_sec, vector3
from msg_adapters.conventions import get_convention
from msg_adapters.errors import MessageError
from msg_adapters.kit import float_array

_IDENTITY = np.eye(3)
# Doubles after header.frame_id, aligned to 8: orientation (4) and its covariance (9),
# angular_velocity (3) and its covariance (9), linear_acceleration (3) and its covariance (9).
_RATE, _FORCE, _DOUBLES = 13, 25, 37


def _body_rotation(convention, R_b_s):
    """Rotation from the message's axes in ``convention`` to the body's through the mounting."""
    return (_IDENTITY if R_b_s is None else R_b_s) @ get_convention(convention).R_body


def _rotator(R):
    """Return ``rotate(x, y, z)``: the array ``R @ (x, y, z)``, summed in float arithmetic.

    At IMU rate numpy's matmul of one 3-vector costs more than its nine products. Both IMU
    readers rotate with this, so they agree to the bit.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    array = np.array

    def rotate(x, y, z):
        return array((r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z,
                      r20 * x + r21 * y + r22 * z))
    return rotate


def imu_from_msg(msg, convention='flu', R_b_s=None, covariances=True):
    """``ImuSample`` (FRD body, rad/s and m/s²) of a raw Imu message.

    Parameters
    ----------
    msg : sensor_msgs/Imu (rclpy or rosbags)
    convention : {'flu', 'frd'}
        Body axes of the message.
    R_b_s : ndarray (3, 3), optional
        Rotation from the sensor's FRD axes to the vehicle body FRD axes.
    covariances : bool
        Read (and check) the covariances; a consumer with its own noise model skips them,
        which is most of the cost at IMU rate.

    Raises
    ------
    MessageError
        A non-finite rate or specific force, or an invalid covariance, naming the field.
    """
    R = _body_rotation(convention, R_b_s)
    rotate = _rotator(R)
    omega = rotate(*vector3(msg.angular_velocity, 'angular_velocity').tolist())
    f = rotate(*vector3(msg.linear_acceleration, 'linear_acceleration').tolist())
    if not covariances:
        return ImuSample(t=stamp_to_sec(msg.header.stamp), omega_ib_b=omega, f_ib_b=f)
    return ImuSample(
        t=stamp_to_sec(msg.header.stamp),
        omega_ib_b=omega,
        f_ib_b=f,
        cov_omega=rotated(R, covariance(msg.angular_velocity_covariance, 3,
                                        'angular_velocity_covariance')),
        cov_f=rotated(R, covariance(msg.linear_acceleration_covariance, 3,
                                    'linear_acceleration_covariance')),
    )


_isfinite = math.isfinite


def imu_cdr_reader(convention='flu', R_b_s=None):
    """Return ``read(raw)``: the ``ImuSample`` of a serialized (CDR) sensor_msgs/Imu.

    ``read`` gives what ``imu_from_msg(msg, convention, R_b_s, covariances=False)`` gives for
    the message the bytes hold (tested), without building it: for a node's raw IMU
    subscription, where rclpy's conversion to a message object cost more than the strapdown
    step. It raises ``MessageError`` for bytes that are not CDR or too short for an Imu, and
    for a non-finite rate or specific force (naming the field).
    """
    rotate = _rotator(_body_rotation(convention, R_b_s))
    unpack = struct.unpack_from

    def read(raw):
        try:
            e, sec, nanosec, end = cdr.read_header(raw)
            doubles = 4 + cdr.align(end, 8)
            wx, wy, wz = unpack(e + '3d', raw, doubles + _RATE * 8)
            fx, fy, fz = unpack(e + '3d', raw, doubles + _FORCE * 8)
            unpack(e + '9d', raw, doubles + (_DOUBLES - 9) * 8)  # the message is all there
        except ValueError as err:
            raise MessageError('imu', str(err)) from None
        except struct.error:
            raise MessageError('imu', f'truncated: {len(raw)} bytes') from None
        if not (_isfinite(wx) and _isfinite(wy) and _isfinite(wz)):
            raise MessageError('angular_velocity', f'non-finite value {[wx, wy, wz]}')
        if not (_isfinite(fx) and _isfinite(fy) and _isfinite(fz)):
            raise MessageError('linear_acceleration', f'non-finite value {[fx, fy, fz]}')
        return ImuSample(t=sec + nanosec * 1e-9, omega_ib_b=rotate(wx, wy, wz),
                         f_ib_b=rotate(fx, fy, fz))
    return read


def imu_cdr_bulk_reader(convention='flu', R_b_s=None):
    """Return ``read_many(raws)``: ``imu_cdr_reader``'s samples of many messages at once.

    ``read_many`` gives ``(stamps_ns, items)``, one of each per message in ``raws`` (CDR
    bytes). The messages of one layout (little-endian, one size, frame names of one length)
    are decoded together with numpy: for each the header stamp in ns and the ``ImuSample``
    that ``imu_cdr_reader`` gives it, to the bit (tested). A message of another layout, or
    with a non-finite rate or specific force, is left as it is (its stamp None), for
    ``imu_cdr_reader`` to decode or to refuse one at a time.
    """
    R = _body_rotation(convention, R_b_s)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()

    def to_body(v):  # ``_rotator``'s sums, a column at a time
        x, y, z = v[:, 0], v[:, 1], v[:, 2]
        return np.stack((r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z,
                         r20 * x + r21 * y + r22 * z), axis=1)

    def read_many(raws):
        stamps, items = [None] * len(raws), list(raws)
        for (encapsulation, size, _), rows in cdr.layouts(raws).items():
            if encapsulation != cdr.LITTLE_ENDIAN[:2] or size < 16:
                continue
            doubles = 4 + cdr.align(cdr.read_header(raws[rows[0]])[3], 8)
            if doubles + _DOUBLES * 8 > size:  # too short for an Imu: refused one at a time
                continue
            fields = np.dtype({'names': ['sec', 'nanosec', 'w', 'f'],
                               'formats': ['<i4', '<u4', ('<f8', 3), ('<f8', 3)],
                               'offsets': [4, 8, doubles + _RATE * 8, doubles + _FORCE * 8],
                               'itemsize': size})
            m = np.frombuffer(b''.join([raws[i] for i in rows]), dtype=fields)
            omega, f = to_body(m['w']), to_body(m['f'])
            finite = (np.isfinite(m['w']).all(axis=1) & np.isfinite(m['f']).all(axis=1)).tolist()
            sec, nanosec = m['sec'].astype(np.int64), m['nanosec'].astype(np.int64)
            t = (sec + nanosec * 1e-9).tolist()
            ns = (sec * 1_000_000_000 + nanosec).tolist()
            for k, i in enumerate(rows):
                if finite[k]:
                    stamps[i] = ns[k]
                    items[i] = ImuSample(t=t[k], omega_ib_b=omega[k], f_ib_b=f[k])
        return stamps, items
    return read_many


def orientation_from_msg(msg, convention='enu', R_b_s=None):
    """``OrientationSample`` (``q_n_b``, NED rotation-vector covariance) of an Imu orientation.

    The message orientation is the sensor attitude in the world axes of ``convention``;
    ``R_b_s`` is the sensor mounting rotation as in ``imu_from_msg``.

    A malformed orientation covariance costs the covariance (None, the reason in
    ``cov_error``), not the attitude.

    Raises
    ------
    MessageError
        Orientation flagged as not provided (covariance[0] == -1), or not a unit quaternion.
    """
    if float(msg.orientation_covariance[0]) == -1.0:
        raise MessageError('orientation_covariance', 'orientation not provided (-1)')
    conv = get_convention(convention)
    R_w_s = frames.quat_to_rotmat(quaternion(msg.orientation, 'orientation'))
    R_n_s = conv.R_world @ R_w_s @ conv.R_body
    R_n_b = R_n_s if R_b_s is None else R_n_s @ np.asarray(R_b_s).T
    cov, error = sensor_covariance(msg.orientation_covariance, 3, 'orientation_covariance')
    return OrientationSample(t=stamp_to_sec(msg.header.stamp), q_n_b=frames.rotmat_to_quat(R_n_b),
                             cov_att_n=rotated(conv.R_world, cov), cov_error=error)


def _imu_msg(kit, t, frame_id, q=None, cov_att=None, omega=None, cov_omega=None, f=None,
             cov_f=None):
    """Build an Imu message; a field given as None is written as not provided (REP-145)."""
    def field(value, cov, identity):
        if value is None:
            return identity, not_provided(3)
        return value, covariance_field(cov, 3)

    q, cov_q = field(q, cov_att, [0.0, 0.0, 0.0, 1.0])
    omega, cov_w = field(omega, cov_omega, np.zeros(3))
    f, cov_f = field(f, cov_f, np.zeros(3))
    return kit.new(
        'sensor_msgs/msg/Imu',
        header=kit.header(sec_to_ns(t), frame_id),
        orientation=kit.quaternion(q),
        orientation_covariance=float_array(cov_q),
        angular_velocity=kit.vector3(omega),
        angular_velocity_covariance=float_array(cov_w),
        linear_acceleration=kit.vector3(f),
        linear_acceleration_covariance=float_array(cov_f),
    )


def imu_to_msg(kit, sample, frame_id, convention='flu'):
    """Raw Imu message (orientation flagged as not provided) of an ``ImuSample``."""
    R = get_convention(convention).R_body
    return _imu_msg(kit, sample.t, frame_id,
                    omega=R @ sample.omega_ib_b, cov_omega=rotated(R, sample.cov_omega),
                    f=R @ sample.f_ib_b, cov_f=rotated(R, sample.cov_f))


class ImuEncoder:
    """Serialized raw sensor_msgs/Imu of an ``ImuSample``, for a writer at IMU rate.

    The bytes are those of serializing ``imu_to_msg``'s message (tested), but no message is
    built: in the simulator the message objects and their serialization cost more than
    the IMU's error model.
    """

    def __init__(self, frame_id, convention='flu'):
        self._R = get_convention(convention).R_body
        self._head = cdr.frames_head(frame_id)
        self._orientation = np.concatenate(([0.0, 0.0, 0.0, 1.0], not_provided(3)))

    def __call__(self, sample):
        """CDR bytes (little-endian, with the encapsulation header) of ``sample``."""
        R = self._R
        values = np.concatenate((
            self._orientation, R @ sample.omega_ib_b,
            covariance_field(rotated(R, sample.cov_omega), 3), R @ sample.f_ib_b,
            covariance_field(rotated(R, sample.cov_f), 3)))
        return b''.join((cdr.stamped(sec_to_ns(sample.t), self._head),
                         values.astype('<f8', copy=False).tobytes()))


def orientation_to_msg(kit, sample, frame_id, convention='enu'):
    """Orientation-only Imu message (rates flagged as not provided) of an ``OrientationSample``."""
    conv = get_convention(convention)
    R_w_b = conv.R_world @ frames.quat_to_rotmat(sample.q_n_b) @ conv.R_body
    return _imu_msg(kit, sample.t, frame_id, q=frames.rotmat_to_quat(R_w_b),
                    cov_att=rotated(conv.R_world, sample.cov_att_n))

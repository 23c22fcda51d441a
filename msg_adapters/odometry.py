"""nav_msgs/Odometry <-> ``NavSolution``, and geometry_msgs/Vector3Stamped <-> 3-vectors.

Odometry pose (and its 6x6 covariance of position and rotation vector) is resolved in the world
frame; twist (and its covariance) in the body (child) frame, per REP-105. The core's velocity
is NED-resolved, so the twist block is rotated through the attitude; position-attitude cross
covariances travel in the pose block, velocity-rate cross covariances are not represented.
"""

import struct

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.frames import apply_floats as _apply, matmul_floats as _matmul, \
    transposed_floats as _transposed
from model_aided_nav.core.types import NavSolution
from msg_adapters import cdr
from msg_adapters.common import block_diag, covariance, covariance_field, finite3, rotated, \
    sec_to_ns, stamp_to_sec, unit_quaternion, vector3
from msg_adapters.conventions import get_convention
from msg_adapters.errors import MessageError
from msg_adapters.kit import float_array


_POSE_ROTATIONS = {}
_FLIPS = {}


def _pose_rotation(conv):
    """``diag(R_world, R_world)``: the pose covariance's flip, built once per world axes."""
    key = conv.R_world.tobytes()
    R = _POSE_ROTATIONS.get(key)
    if R is None:
        R = _POSE_ROTATIONS[key] = block_diag(conv.R_world, conv.R_world)
        R.setflags(write=False)
    return R


def _flips(conv):
    """``(R_world, R_body)`` of ``conv`` as nested floats, built once per convention.

    Both are signed permutations, so their products are exact in any arithmetic: the float
    path below gives the bits numpy's matrix products give.
    """
    key = conv.R_world.tobytes() + conv.R_body.tobytes()
    flips = _FLIPS.get(key)
    if flips is None:
        flips = _FLIPS[key] = conv.R_world.tolist(), conv.R_body.tolist()
    return flips


def _odometry_values(nav, conv):
    """Position, xyzw quaternion, pose covariance, linear, angular, twist covariance of ``nav``.

    Resolved as an Odometry message carries them; a covariance is None where unknown.
    """
    R_n_b = frames.quat_to_rotmat(nav.q_n_b)
    R_w_b = conv.R_world @ R_n_b @ conv.R_body
    R_mb_n = conv.R_body @ R_n_b.T
    return (conv.R_world @ nav.p_n, frames.rotmat_to_quat(R_w_b),
            rotated(_pose_rotation(conv), nav.P_pose),
            R_mb_n @ nav.v_eb_n, conv.R_body @ nav.omega_eb_b,
            block_diag(rotated(R_mb_n, nav.P_v_n), rotated(conv.R_body, nav.P_omega_b)))


def nav_solution_to_odometry(kit, nav, convention='enu', world_frame=None, body_frame=None):
    """Odometry of a ``NavSolution`` in ``convention`` (frame names default to its own)."""
    conv = get_convention(convention, 'output_convention')
    position, q, pose_cov, linear, angular, twist_cov = _odometry_values(nav, conv)
    pose = kit.new('geometry_msgs/msg/Pose', position=kit.point(position),
                   orientation=kit.quaternion(q))
    twist = kit.new('geometry_msgs/msg/Twist', linear=kit.vector3(linear),
                    angular=kit.vector3(angular))
    return kit.new(
        'nav_msgs/msg/Odometry',
        header=kit.header(sec_to_ns(nav.t), world_frame or conv.world_frame),
        child_frame_id=body_frame or conv.body_frame,
        pose=kit.new('geometry_msgs/msg/PoseWithCovariance', pose=pose,
                     covariance=float_array(covariance_field(pose_cov, 6))),
        twist=kit.new('geometry_msgs/msg/TwistWithCovariance', twist=twist,
                      covariance=float_array(covariance_field(twist_cov, 6))),
    )


class OdometryEncoder:
    """Serialized nav_msgs/Odometry of a ``NavSolution``, for a publisher at IMU rate.

    The bytes are those of serializing ``nav_solution_to_odometry``'s message (tested), but no
    message is built: at 100 Hz the message objects cost ins_node more than the strapdown.
    """

    def __init__(self, convention='enu', world_frame=None, body_frame=None):
        self.conv = conv = get_convention(convention, 'output_convention')
        self._head = cdr.frames_head(world_frame or conv.world_frame,
                                     body_frame or conv.body_frame)
        self._R_world, self._R_body = _flips(conv)
        self.hold(None, None, None)

    def __call__(self, nav):
        """CDR bytes (little-endian, with the encapsulation header) of ``nav``."""
        return self.with_pose(nav)[0]

    def with_pose(self, nav):
        """``(bytes, position, q)``: ``__call__``'s bytes, and the pose they hold as arrays."""
        position, q, pose_cov, linear, angular, twist_cov = _odometry_values(nav, self.conv)
        values = np.concatenate((position, q, covariance_field(pose_cov, 6), linear, angular,
                                 covariance_field(twist_cov, 6)))
        return (b''.join((self._stamp(nav.t), values.astype('<f8', copy=False).tobytes())),
                position, q)

    def _stamp(self, t):
        return cdr.stamped(sec_to_ns(t), self._head)

    # ins_node's path at every IMU sample: the covariances are a fused state's, held until the
    # next one, and the rest is float arithmetic (a fifth of ``__call__``'s cost).

    def hold(self, P_pose, P_v_n, P_omega_b):
        """Keep these covariances (``NavSolution``'s, None: unknown) for ``encode``."""
        conv = self.conv
        self._pose_cov = covariance_field(rotated(_pose_rotation(conv), P_pose), 6) \
            .astype('<f8').tobytes()
        self._P_v_n = None if P_v_n is None else np.asarray(P_v_n, dtype=float).tolist()
        self._twist_cov = block_diag(None, rotated(conv.R_body, P_omega_b)).ravel().tolist()

    def encode(self, t, p_n, nav, omega_eb_b):
        """``__call__`` of a ``NavSolution`` of these and the held covariances.

        ``p_n`` and ``omega_eb_b`` are 3-sequences of floats, ``nav`` a ``strapdown.NavState``.
        """
        Rw, Rb = self._R_world, self._R_body
        R_n_b = frames.quat_to_rotmat_floats(nav.qx, nav.qy, nav.qz, nav.qw)
        q = frames.rotmat_to_quat_floats(_matmul(_matmul(Rw, R_n_b), Rb))
        R_mb_n = _matmul(Rb, _transposed(R_n_b))
        v = (nav.vn, nav.ve, nav.vd)
        twist = self._twist_cov  # row-major 6x6: the velocity block is rows 0-2, columns 0-2
        if self._P_v_n is not None:
            twist = twist.copy()
            twist[0:3], twist[6:9], twist[12:15] = _matmul(_matmul(R_mb_n, self._P_v_n),
                                                           _transposed(R_mb_n))
        return b''.join((self._stamp(t), struct.pack('<7d', *_apply(Rw, p_n), *q),
                         self._pose_cov, struct.pack('<6d', *_apply(R_mb_n, v),
                                                     *_apply(Rb, omega_eb_b)),
                         struct.pack('<36d', *twist)))


COVARIANCES = ('pose', 'velocity', 'rate')


def nav_solution_from_odometry(msg, convention='enu', covariances=COVARIANCES):
    """``NavSolution`` of an Odometry message in ``convention``; the inverse of the above.

    ``msg`` is a message or its CDR bytes (``run``'s fused state, as ``OdometryEncoder`` writes
    it: the same numbers, so the same solution to the bit). ``covariances``: which of
    ``COVARIANCES`` to read (the pose's, the linear and the angular twist's); the others are
    left None, unread and unchecked. The fused state's readers that use its motion alone (the
    model nodes, ``evaluate``'s velocities) skip the pose's: at 10 Hz in every model node its
    6x6 block was half the conversion's cost.
    """
    t, position, orientation, pose_cov, linear, angular, twist_cov = \
        _cdr_numbers(msg) if isinstance(msg, bytes) else _message_numbers(msg)
    conv = get_convention(convention)
    Rw, Rb = _flips(conv)
    R_w_b = frames.quat_to_rotmat_floats(*unit_quaternion(*orientation, 'pose.pose.orientation'))
    R_n_b = _matmul(_matmul(Rw, R_w_b), Rb)
    R_n_mb = np.array(_matmul(R_n_b, Rb))
    P_pose = P_v_n = P_omega_b = None
    if 'pose' in covariances:
        P_pose = rotated(_pose_rotation(conv), covariance(pose_cov, 6, 'pose.covariance'))
    if 'velocity' in covariances:
        P_v_n = rotated(R_n_mb, covariance(twist_cov, 3, 'twist.covariance'))
    if 'rate' in covariances:
        P_omega_b = rotated(conv.R_body, covariance(twist_cov, 3, 'twist.covariance', block=1))
    return NavSolution(
        t=t, p_n=np.array(_apply(Rw, finite3(position, 'pose.pose.position'))),
        v_eb_n=R_n_mb @ np.array(finite3(linear, 'twist.twist.linear')),
        q_n_b=np.array(frames.rotmat_to_quat_floats(R_n_b)),
        omega_eb_b=np.array(_apply(Rb, finite3(angular, 'twist.twist.angular'))),
        P_pose=P_pose, P_v_n=P_v_n, P_omega_b=P_omega_b)


def _message_numbers(msg):
    """Return an Odometry's numbers as the message holds them.

    Its stamp (s), position, xyzw orientation, pose covariance, linear and angular velocity,
    and twist covariance.
    """
    pose, twist = msg.pose, msg.twist
    p, q = pose.pose.position, pose.pose.orientation
    v, w = twist.twist.linear, twist.twist.angular
    return (stamp_to_sec(msg.header.stamp), (float(p.x), float(p.y), float(p.z)),
            (float(q.x), float(q.y), float(q.z), float(q.w)), pose.covariance,
            (float(v.x), float(v.y), float(v.z)), (float(w.x), float(w.y), float(w.z)),
            twist.covariance)


def _cdr_numbers(raw):
    """``_message_numbers`` of an Odometry's CDR bytes; ``MessageError`` if they are not one."""
    try:
        e, sec, nanosec, end = cdr.read_header(raw)
    except ValueError as err:
        raise MessageError('odometry', str(err)) from None
    child = cdr.align(end, 4)  # child_frame_id's length, then its bytes, then 85 doubles
    n, = struct.unpack_from(e + 'I', raw, 4 + child) if 8 + child <= len(raw) else (len(raw),)
    start = 4 + cdr.align(child + 4 + n, 8)
    if start + 85 * 8 > len(raw):
        raise MessageError('odometry', f'truncated: {len(raw)} bytes')
    values = np.frombuffer(raw, e + 'f8', 85, start)  # the covariances: 7-42 and 49-84
    pose, motion = struct.unpack_from(e + '7d', raw, start), \
        struct.unpack_from(e + '6d', raw, start + 43 * 8)
    return (sec + nanosec * 1e-9, pose[:3], pose[3:], values[7:43], motion[:3], motion[3:],
            values[49:85])


def vector_to_vector3_stamped(kit, t, v, frame_id, R=None):
    """Vector3Stamped of a core vector ``v`` re-resolved by ``R`` (a convention flip)."""
    return kit.new('geometry_msgs/msg/Vector3Stamped', header=kit.header(sec_to_ns(t), frame_id),
                   vector=kit.vector3(v if R is None else np.asarray(R) @ v))


def vector_from_vector3_stamped(msg, R=None):
    """``(t, v)`` of a Vector3Stamped, ``v`` re-resolved by ``R`` into core axes."""
    v = vector3(msg.vector, 'vector')
    return stamp_to_sec(msg.header.stamp), v if R is None else np.asarray(R) @ v

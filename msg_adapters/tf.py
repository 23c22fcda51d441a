"""tf2_msgs/TFMessage of the core's poses: ``map -> odom``, ``odom -> base_link``, mountings.

A pose of the core is (R, p) in NED (world) or FRD (body) axes; a TransformStamped states the
child frame's origin in the parent's axes and the child's orientation in them, so a world
frame's axes go through ``conv.R_world`` and the body's through ``conv.R_body`` as in every
output (``msg_adapters.conventions``). tf2_msgs is not in every environment (the PyPI wheel set
has no tf2_msgs; rosbags' typestore has it): ``tf_available`` says whether a node can publish.
"""

import importlib.util

import numpy as np

from model_aided_nav.core import frames
from msg_adapters.common import sec_to_ns, stamp_to_ns
from msg_adapters.conventions import get_convention


def tf_available():
    """Say whether the tf2_msgs Python package is importable (a full ROS install)."""
    return importlib.util.find_spec('tf2_msgs') is not None


def _transform(kit, t, parent, child, R, p):
    """TransformStamped ``parent -> child``: rotation R (3x3) and translation p, parent's axes."""
    return transform(kit, sec_to_ns(t), parent, child, p,
                     frames.rotmat_to_quat(np.asarray(R, float)))


def transform(kit, t_ns, parent, child, p, q):
    """TransformStamped ``parent -> child`` of a translation and an xyzw quaternion."""
    return kit.new('geometry_msgs/msg/TransformStamped', header=kit.header(t_ns, parent),
                   child_frame_id=child, transform=kit.new(
                       'geometry_msgs/msg/Transform', translation=kit.vector3(p),
                       rotation=kit.quaternion(q)))


def map_to_odom(kit, t, R, p, convention):
    """``map -> odom`` of ``core.odom.OdomFrame``'s (R, t) (both frames NED in the core)."""
    conv = get_convention(convention)
    Rw = conv.R_world
    return _transform(kit, t, conv.world_frame, conv.odom_frame,
                      Rw @ np.asarray(R, float) @ Rw, Rw @ np.asarray(p, float))


def odom_to_base(kit, t, R_o_b, p_o, convention):
    """``odom -> base_link`` of an odom pose (R_odom_b FRD in NED, p_odom NED)."""
    conv = get_convention(convention)
    return _to_base(kit, t, conv.odom_frame, R_o_b, p_o, conv)


def map_to_base(kit, t, R_n_b, p_n, convention):
    """``map -> base_link`` of a map pose (an offline run, which has no odom frame)."""
    conv = get_convention(convention)
    return _to_base(kit, t, conv.world_frame, R_n_b, p_n, conv)


def _to_base(kit, t, parent, R_w_b, p_w, conv):
    """``parent -> base_link`` of a body pose in a world frame (FRD in NED, NED)."""
    return _transform(kit, t, parent, conv.body_frame,
                      conv.R_world @ np.asarray(R_w_b, float) @ conv.R_body,
                      conv.R_world @ np.asarray(p_w, float))


def pose_transform(kit, odometry):
    """``parent -> child`` of an Odometry message's pose: its frames, stamp and numbers.

    ``map_to_base`` of the pose the message was made from, without computing it again.
    """
    p, q = odometry.pose.pose.position, odometry.pose.pose.orientation
    return transform(kit, stamp_to_ns(odometry.header.stamp), odometry.header.frame_id,
                    odometry.child_frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def tf_message(kit, transforms):
    """tf2_msgs/TFMessage of TransformStamped messages."""
    return kit.new('tf2_msgs/msg/TFMessage', transforms=list(transforms))

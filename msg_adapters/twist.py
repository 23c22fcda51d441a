"""Twist messages <-> ``VelocitySample``: DVL, model and network velocities, currents, truth.

A twist is resolved either in a body/sensor frame (``axes='body'``: FLU or FRD) or in the world
frame (``axes='world'``: ENU or NED, e.g. ``nav/current``). Lever arm and DVL alignment are
applied later by the core measurement model, not here.

Non-finite linear velocity is passed through (a DVL without bottom lock publishes NaN, and the
core decides what that means); its covariance is then ignored. Each 3×3 block of the
covariance is read on its own (REP-145: -1 in a block's first element, "not provided", as
DVL drivers mark the angular block); a malformed linear block costs the covariance, not the
velocity (``cov_error``).
"""

import numpy as np

from model_aided_nav.core.types import VelocitySample
from msg_adapters.common import block_diag, covariance_field, rotated, sec_to_ns, \
    sensor_covariance, stamp_to_sec, vector3
from msg_adapters.conventions import get_convention
from msg_adapters.kit import float_array

_AXES = ('body', 'world')


def _axes(convention, axes):
    if axes not in _AXES:
        raise ValueError(f'axes must be one of {_AXES}, got {axes!r}')
    conv = get_convention(convention)
    return conv.R_body if axes == 'body' else conv.R_world


def velocity_from_twist(msg, convention='flu', axes='body'):
    """``VelocitySample`` of a geometry_msgs/TwistWithCovarianceStamped (core axes)."""
    R = _axes(convention, axes)
    twist = msg.twist
    v = vector3(twist.twist.linear, 'twist.twist.linear', finite=False)
    omega = vector3(twist.twist.angular, 'twist.twist.angular', finite=False)
    cov_v, error = sensor_covariance(twist.covariance, 3, 'twist.covariance') \
        if np.isfinite(v).all() else (None, '')
    cov_omega, _ = sensor_covariance(twist.covariance, 3, 'twist.covariance', block=1) \
        if np.isfinite(omega).all() else (None, '')
    return VelocitySample(t=stamp_to_sec(msg.header.stamp), v=R @ v, cov_v=rotated(R, cov_v),
                          omega=R @ omega, cov_omega=rotated(R, cov_omega), cov_error=error)


def velocity_to_twist(kit, sample, frame_id, convention='flu', axes='body',
                      not_provided=False):
    """geometry_msgs/TwistWithCovarianceStamped of a ``VelocitySample``.

    A missing ``omega`` is written as zero; a missing covariance block as zeros (unknown),
    or with ``not_provided`` as a DVL driver marks it (REP-145: -1 on the block's diagonal).
    """
    R = _axes(convention, axes)
    omega = np.zeros(3) if sample.omega is None else sample.omega
    blocks = [rotated(R, sample.cov_v), rotated(R, sample.cov_omega)]
    if not_provided:
        blocks = [-np.eye(3) if b is None else b for b in blocks]
    cov = covariance_field(block_diag(*blocks), 6)
    twist = kit.new('geometry_msgs/msg/Twist', linear=kit.vector3(R @ sample.v),
                    angular=kit.vector3(R @ omega))
    return kit.new(
        'geometry_msgs/msg/TwistWithCovarianceStamped',
        header=kit.header(sec_to_ns(sample.t), frame_id),
        twist=kit.new('geometry_msgs/msg/TwistWithCovariance', twist=twist,
                      covariance=float_array(cov)),
    )


def velocity_from_twist_stamped(msg, convention='flu', axes='body'):
    """``VelocitySample`` (no covariance) of a geometry_msgs/TwistStamped (simulator truth)."""
    R = _axes(convention, axes)
    return VelocitySample(
        t=stamp_to_sec(msg.header.stamp),
        v=R @ vector3(msg.twist.linear, 'twist.linear'),
        omega=R @ vector3(msg.twist.angular, 'twist.angular'),
    )


def velocity_to_twist_stamped(kit, sample, frame_id, convention='flu', axes='body'):
    """geometry_msgs/TwistStamped of a ``VelocitySample`` (covariances dropped)."""
    R = _axes(convention, axes)
    omega = np.zeros(3) if sample.omega is None else sample.omega
    return kit.new(
        'geometry_msgs/msg/TwistStamped',
        header=kit.header(sec_to_ns(sample.t), frame_id),
        twist=kit.new('geometry_msgs/msg/Twist', linear=kit.vector3(R @ sample.v),
                      angular=kit.vector3(R @ omega)),
    )

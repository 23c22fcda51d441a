"""Pure conversions between ROS messages and core types; all frame flips live here.

Readers are duck-typed (attributes only), so the same call accepts an rclpy message and a
rosbags message. Builders take a ``MessageKit`` (``rclpy_kit()`` or ``bag_kit()``).
"""

from msg_adapters.common import sec_to_ns, stamp_to_ns, stamp_to_sec
from msg_adapters.conventions import ENU, NED, Convention, get_convention
from msg_adapters.diagnostics import diagnostic_array, string_msg
from msg_adapters.errors import MessageError
from msg_adapters.imu import ImuEncoder, imu_cdr_bulk_reader, imu_cdr_reader, imu_from_msg, \
    imu_to_msg, orientation_from_msg, orientation_to_msg
from msg_adapters.joints import DEFAULT_JOINTS, JointSpec, actuators_from_joint_state, \
    actuators_to_joint_state
from msg_adapters.kit import MessageKit, bag_kit, rclpy_kit
from msg_adapters.navsat import fix_from_navsat, fix_to_navsat, fixes_from_cdr
from msg_adapters.odometry import OdometryEncoder, nav_solution_from_odometry, \
    nav_solution_to_odometry, vector_from_vector3_stamped, vector_to_vector3_stamped
from msg_adapters.pressure import depth_from_pressure, depth_to_pressure
from msg_adapters.range import range_from_msg, range_to_msg
from msg_adapters.tf import map_to_base, map_to_odom, odom_to_base, pose_transform, \
    tf_available, tf_message, transform
from msg_adapters.twist import velocity_from_twist, velocity_from_twist_stamped, \
    velocity_to_twist, velocity_to_twist_stamped

__all__ = [
    'ENU', 'NED', 'Convention', 'DEFAULT_JOINTS', 'JointSpec', 'MessageError', 'MessageKit',
    'ImuEncoder', 'OdometryEncoder',
    'actuators_from_joint_state', 'actuators_to_joint_state', 'bag_kit', 'depth_from_pressure',
    'depth_to_pressure', 'diagnostic_array', 'fix_from_navsat', 'fix_to_navsat', 'fixes_from_cdr',
    'get_convention', 'imu_cdr_bulk_reader', 'imu_cdr_reader', 'imu_from_msg', 'imu_to_msg',
    'map_to_base', 'map_to_odom',
    'nav_solution_from_odometry', 'odom_to_base',
    'nav_solution_to_odometry', 'orientation_from_msg', 'orientation_to_msg', 'pose_transform',
    'range_from_msg', 'range_to_msg', 'rclpy_kit', 'sec_to_ns', 'stamp_to_ns', 'stamp_to_sec',
    'string_msg', 'tf_available', 'tf_message', 'transform',
    'vector_from_vector3_stamped', 'vector_to_vector3_stamped', 'velocity_from_twist',
    'velocity_from_twist_stamped', 'velocity_to_twist', 'velocity_to_twist_stamped',
]

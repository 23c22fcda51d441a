"""The topic contract: every topic the package reads or writes, with its type.

Names are relative, as the nodes declare them (remappable); bags store them fully qualified
(``/imu/data_raw``) and ``resolve`` turns one into the other.
"""

INPUTS = {
    'imu/data_raw': 'sensor_msgs/msg/Imu',
    'dvl/twist': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'dvl/altitude': 'sensor_msgs/msg/Range',
    'pressure': 'sensor_msgs/msg/FluidPressure',
    'fix': 'sensor_msgs/msg/NavSatFix',
    'compass': 'sensor_msgs/msg/Imu',
    'actuators/joint_states': 'sensor_msgs/msg/JointState',
}

OUTPUTS = {
    'ins/odometry': 'nav_msgs/msg/Odometry',
    'model/velocity': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'dl/velocity': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'aiding/ground_velocity': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'aiding/water_velocity': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'aiding/source': 'std_msgs/msg/String',
    'nav/odometry': 'nav_msgs/msg/Odometry',
    'nav/fix': 'sensor_msgs/msg/NavSatFix',
    'nav/current': 'geometry_msgs/msg/TwistWithCovarianceStamped',
    'nav/imu_bias/gyro': 'geometry_msgs/msg/Vector3Stamped',
    'nav/imu_bias/accel': 'geometry_msgs/msg/Vector3Stamped',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}

TRUTH = {
    'sim/ground_truth': 'nav_msgs/msg/Odometry',
    'sim/ground_truth_fix': 'sensor_msgs/msg/NavSatFix',
    'sim/current': 'geometry_msgs/msg/TwistStamped',
    'sim/water_velocity': 'geometry_msgs/msg/TwistStamped',
}

CONTRACT = {**INPUTS, **OUTPUTS, **TRUTH}

CLOCK = ('/clock', 'rosgraph_msgs/msg/Clock')
TF = ('/tf', 'tf2_msgs/msg/TFMessage')  # ins_node's map->odom->base_link; run's map->base_link


def resolve(name):
    """Fully qualified topic name (a leading ``/``) of a relative or absolute name."""
    return name if name.startswith('/') else '/' + name

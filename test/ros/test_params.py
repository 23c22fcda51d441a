"""Config dataclasses as ROS parameters: one declaration, ranges enforced, keys named."""

import pytest
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from model_aided_nav.core.config import ConfigError
from model_aided_nav.nodes.common import declare_config
from model_aided_nav.nodes.fusion_node import FusionNodeConfig


def declared(context, overrides):
    node = Node('params_under_test', context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides.items()])
    try:
        return node, declare_config(node, FusionNodeConfig)
    except Exception:
        node.destroy_node()
        raise


def test_defaults_and_overrides_reach_the_config(ros_context):
    node, config = declared(ros_context, {'fusion.dvl.mounting.translation_m': [1.0, 2.0, 3.0],
                                          'fusion.dvl.mounting.quaternion_xyzw': [0.0, 0.0, 0.0,
                                                                                  1.0],
                                          'interfaces.datum_deg_m': [59.0, 10.5, 0.0],
                                          'ros.fix_timeout_s': 30.0})
    try:
        assert config.fusion.dvl.mounting.translation_m == (1.0, 2.0, 3.0)
        assert config.fusion.dvl.mounting.quaternion_xyzw == (0.0, 0.0, 0.0, 1.0)
        assert config.fusion.dvl.mounting.rpy_deg is None
        assert config.interfaces.datum_deg_m == (59.0, 10.5, 0.0)
        assert config.ros.fix_timeout_s == 30.0
        assert config.fusion.imu == FusionNodeConfig().fusion.imu
        descriptor = node.describe_parameter('fusion.imu.rate_hz')
        assert descriptor.floating_point_range[0].from_value == 1.0
        assert 'Hz' in descriptor.description
    finally:
        node.destroy_node()


def test_unset_optionals_stay_none(ros_context):
    node, config = declared(ros_context, {})
    try:
        assert config.interfaces.datum_deg_m is None and config.ros.fix_timeout_s is None
    finally:
        node.destroy_node()


def test_out_of_range_and_bad_choice_name_the_parameter(ros_context):
    with pytest.raises(InvalidParameterValueException, match='fusion.imu.rate_hz'):
        declared(ros_context, {'fusion.imu.rate_hz': -1.0})
    with pytest.raises(ConfigError, match='interfaces.imu_convention'):
        declared(ros_context, {'interfaces.imu_convention': 'xyz'})

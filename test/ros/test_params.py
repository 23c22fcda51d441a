"""Config dataclasses as ROS parameters: one declaration, keys checked, live ones applied."""

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

import msg_adapters as ad
from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.types import VelocitySample
from model_aided_nav.io.graph import FusionNodeConfig
from model_aided_nav.nodes.aiding_switch_node import AidingSwitchNode
from model_aided_nav.nodes.fusion_node import FusionNode
from model_aided_nav.nodes.ins_node import InsNode
from model_aided_nav.nodes.parameters import declare_config, node_options, rcl_arguments
from model_aided_nav.nodes.surge_estimator_node import SurgeEstimatorNode
from model_aided_nav.nodes.vehicle_model_node import VehicleModelNode

ROOT = Path(__file__).resolve().parents[2]
NODES = (FusionNode, InsNode, AidingSwitchNode, VehicleModelNode, SurgeEstimatorNode)
EXECUTABLES = ('fusion_node', 'ins_node', 'aiding_switch_node', 'vehicle_model_node',
               'surge_estimator_node', 'nav_bringup')


def declared(context, overrides):
    node = Node('params_under_test', **node_options(dict(context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides.items()])))
    try:
        return node, declare_config(node, FusionNodeConfig)
    except Exception:
        node.destroy_node()
        raise


@pytest.fixture
def from_file(tmp_path):
    """Give ``start(text)``: an rclpy context initialized from a parameter file of ``text``.

    The file goes through ``rcl_arguments`` as the executables' ``main`` hands it to rcl.
    """
    contexts = []

    def start(text):
        path = tmp_path / f'params{len(contexts)}.yaml'
        path.write_text(text)
        args, copies = rcl_arguments(['node', '--ros-args', '--params-file', str(path)])
        context = rclpy.Context()
        contexts.append(context)
        try:
            rclpy.init(context=context, args=args)
        finally:
            for copy in copies:
                Path(copy).unlink()
        return context
    yield start
    for context in contexts:
        rclpy.try_shutdown(context=context)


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


@pytest.mark.parametrize('overrides, message', [
    ({'fusion.imu.rate_hz': -1.0}, 'fusion.imu.rate_hz: -1.0 Hz is outside [1.0, inf]'),
    ({'switch.timeout_s': -3}, 'switch.timeout_s: -3.0 s is outside [0.01, inf]'),
    ({'interfaces.imu_convention': 'xyz'}, 'interfaces.imu_convention: must be one of'),
    ({'swich.mode': 'dvl'}, "swich: unknown key; did you mean 'switch'?"),
    ({'fusion.dvl.lever_arm': [0.1, 0.0, 0.0]}, 'fusion.dvl.lever_arm: unknown key'),
    ({'ros.odometry_rate_hzz': 5.0}, "ros.odometry_rate_hzz: unknown key; did you mean "
                                     "'odometry_rate_hz'?"),
])
def test_bad_keys_and_values_are_named_as_what_they_are(ros_context, overrides, message):
    with pytest.raises(ConfigError) as err:
        declared(ros_context, overrides)
    assert message in str(err.value)


def test_another_nodes_keys_are_not_unknown(ros_context):
    """One file serves the graph: fusion_node takes (and ignores) the switch's and ins's."""
    node, config = declared(ros_context, {'ros.dvl_timeout_s': 9.0, 'ros.buffer_s': 3.0})
    node.destroy_node()
    assert config == FusionNodeConfig()


def test_integers_and_mixed_lists_in_a_file_are_floats(from_file):
    context = from_file('/**:\n  ros__parameters:\n'
                        '    switch: {timeout_s: 5, recover_samples: 3}\n'
                        '    fusion: {dvl: {mounting: {translation_m: [0.1, 0, -1]}}}\n'
                        '    interfaces: {datum_deg_m: ~}\n'
                        '    ros: {fix_timeout_s: 30}\n')
    switch = AidingSwitchNode(context=context)
    fusion = FusionNode(context=context)
    try:
        assert switch.config.switch.timeout_s == 5.0 and switch.config.switch.recover_samples == 3
        assert fusion.config.fusion.dvl.mounting.translation_m == (0.1, 0.0, -1.0)
        assert fusion.config.ros.fix_timeout_s == 30.0
        assert fusion.config.interfaces.datum_deg_m is None
        assert fusion.get_parameter('switch.timeout_s').value == 5.0
    finally:
        switch.destroy_node()
        fusion.destroy_node()


def test_every_node_starts_on_the_shipped_file_with_its_defaults(from_file):
    context = from_file((ROOT / 'config/nav.yaml').read_text())
    for cls in NODES:
        node = cls(context=context)
        try:
            assert node.config == type(node.config)(), cls.__name__
        finally:
            node.destroy_node()


@pytest.mark.parametrize('executable', EXECUTABLES)
def test_a_misspelled_key_stops_every_executable_naming_it(executable, tmp_path):
    path = tmp_path / 'typo.yaml'
    path.write_text('/**:\n  ros__parameters:\n    swich: {mode: dvl}\n')
    bin_dir = Path(sys.executable).parent
    done = subprocess.run([str(bin_dir / executable), '--ros-args', '--params-file', str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, done.stderr[-2000:]
    assert f"{executable}: swich: unknown key; did you mean 'switch'?" in done.stderr


def test_help_prints_the_usage_without_starting(tmp_path):
    done = subprocess.run([str(Path(sys.executable).parent / 'fusion_node'), '--help'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and 'usage: fusion_node' in done.stdout
    assert 'nav/odometry' in done.stdout and not done.stderr


def test_what_cannot_change_at_runtime_is_read_only(ros_context):
    node = FusionNode(context=ros_context)
    try:
        result = node.set_parameters([Parameter('fusion.imu.rate_hz', value=200.0)])[0]
        assert not result.successful and 'read-only' in result.reason.lower()
        assert node.config.fusion.imu.rate_hz == 100.0
        assert node.describe_parameter('fusion.fix.gate.probability').read_only is False
        result = node.set_parameters([Parameter('fusion.fix.sigma_m', value=4)])[0]  # an int
        assert result.successful, result.reason
        assert node.fusion.config.fix.sigma_m == 4.0
        assert node.fusion.noise_models['fix'].sigma == 4.0
        result = node.set_parameters([Parameter('fusion.fix.gate.probability', value=0.2)])[0]
        assert not result.successful and 'out of range' in result.reason
        assert node.fusion.config.fix.gate.probability == 0.999
    finally:
        node.destroy_node()


def dvl_message(kit, t):
    return ad.velocity_to_twist(kit, VelocitySample(t=t, v=np.array([1.0, 0.0, 0.0])),
                                'dvl_link')


def test_a_live_switch_mode_change_takes_effect_at_the_next_sample(ros_context):
    node = AidingSwitchNode(context=ros_context)
    kit = ad.rclpy_kit()
    try:
        core = node.io.core
        for k in range(6):  # trusted after recover_samples (5) good samples
            node.on_input('dvl/twist', dvl_message(kit, 100.0 + 0.2 * k))
        assert core.source == 'dvl' and core.counts['dvl_forwarded'] == 2
        result = node.set_parameters([Parameter('switch.mode', value='none')])[0]
        assert result.successful, result.reason
        node.on_input('dvl/twist', dvl_message(kit, 101.4))
        assert core.source == 'none' and core.counts['dvl_forwarded'] == 2
        assert node.set_parameters([Parameter('switch.mode', value='dvl')])[0].successful
        node.on_input('dvl/twist', dvl_message(kit, 101.6))
        assert core.source == 'dvl' and core.counts['dvl_forwarded'] == 3
        # The network's topic is not subscribed (switch.model_source: kinetic): refused.
        result = node.set_parameters([Parameter('switch.mode', value='dl')])[0]
        assert not result.successful and 'dl/velocity' in result.reason
        assert node.config.switch.mode == 'dvl' and node.io.core.config.mode == 'dvl'
        assert node.set_parameters([Parameter('switch.timeout_s', value=7)])[0].successful
        assert core.config.timeout_s == 7.0
    finally:
        node.destroy_node()

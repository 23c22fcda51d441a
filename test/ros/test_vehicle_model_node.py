"""vehicle_model_node as a process over Fast DDS publishes what ``run --aiding model`` computes.

The node is fed, by ``replay``, the committed bag's actuators and the fused state and current
the offline run's vehicle model read (from that run's output bag), so both see the same inputs;
its ``model/velocity`` must equal the offline one at every stamp.
"""

from pathlib import Path

from graph import replay_through, statuses
import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.io import topics
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import run_offline

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
INPUTS = ['actuators/joint_states', 'nav/odometry', 'nav/current']


def velocities(messages):
    """{stamp ns: (u, v, w, r) as published (FLU)} of model/velocity messages."""
    return {ad.stamp_to_ns(m.header.stamp): (m.twist.twist.linear.x, m.twist.twist.linear.y,
                                             m.twist.twist.linear.z, m.twist.twist.angular.z)
            for m in messages}


@pytest.fixture(scope='module')
def offline(tmp_path_factory):
    root = tmp_path_factory.mktemp('vehicle_model')
    summary = run_offline(FIXTURE, root / 'out', NavConfig(), aiding='model')
    records = []
    with BagReader(FIXTURE) as bag:
        records += [(r.t_recv_ns, 'actuators/joint_states', r.msg)
                    for r in bag.records(['actuators/joint_states'])]
    with BagReader(root / 'out') as bag:
        records += [(r.t_recv_ns, r.topic.lstrip('/'), r.msg)
                    for r in bag.records(['nav/odometry', 'nav/current'])]
        expected = velocities(r.msg for r in bag.records(['model/velocity']))
    with BagWriter(root / 'inputs') as out:
        for topic in INPUTS:
            out.add_topic(topic, topics.CONTRACT[topic])
        for t_ns, topic, msg in sorted(records, key=lambda r: r[0]):
            out.write(topic, t_ns, msg)
    return root / 'inputs', expected, summary['vehicle_model']


def test_vehicle_model_node_over_dds_equals_the_offline_model(ros_context, launch, offline):
    inputs, expected, health = offline
    assert len(expected) >= 170  # 1 Hz over 3 min
    recorder, _, _ = replay_through(
        ros_context, launch, {'vehicle_model_node': ['-p', 'use_sim_time:=true']}, inputs,
        INPUTS, INPUTS, ['model/velocity', 'diagnostics'], 4.0)
    live = velocities(recorder.messages('model/velocity'))
    assert sorted(live) == sorted(expected)
    worst = max(np.max(np.abs(np.subtract(live[t], expected[t]))) for t in expected)
    assert worst < 1e-9, worst
    last = [m for m in recorder.messages('diagnostics')
            if any(s.name == 'vehicle_model_node: model' for s in m.status)][-1]
    model = statuses(last)['vehicle_model_node: model']
    # the last report may precede the last second of input
    assert health['actuators.applied'] - 20 <= int(model['actuators.applied']) <= \
        health['actuators.applied']
    assert model['actuators.invalid'] == '0' and model['restarts'] == '1'


def test_bad_messages_are_counted_and_a_missing_vehicle_file_named(ros_context):
    from rclpy.parameter import Parameter

    from model_aided_nav.core.config import ConfigError
    from model_aided_nav.nodes.vehicle_model_node import VehicleModelNode

    with pytest.raises(ConfigError, match='no_such_vehicle'):
        VehicleModelNode(context=ros_context, parameter_overrides=[
            Parameter('interfaces.vehicle', value='no_such_vehicle')])
    node = VehicleModelNode(context=ros_context)
    try:
        kit = ad.rclpy_kit()
        nan = kit.new('sensor_msgs/msg/JointState', header=kit.header(1, ''),
                      name=['propeller', 'rudder'], position=[float('nan'), float('nan')],
                      velocity=[float('nan'), 0.0], effort=[])
        lacking = kit.new('sensor_msgs/msg/JointState', header=kit.header(2, ''),
                          name=['rudder'], position=[0.0], velocity=[], effort=[])
        node.on_input('actuators/joint_states', nan)
        health = node.io.health()
        assert health['actuators/joint_states.unreadable'] == 1
        assert 'propeller' in health['last_unreadable']
        # a part (the fins' driver's) waits for a propeller speed, and says so
        node.on_input('actuators/joint_states', lacking)
        health = node.io.health()
        assert health['actuators/joint_states.parts_incomplete'] == 1
        assert 'propeller' in health['actuators/joint_states.parts_lacking']
        node.on_input('nav/odometry', lacking)  # the wrong type altogether
        assert node.io.health()['nav/odometry.unreadable'] + node.errors == 1
    finally:
        node.destroy_node()

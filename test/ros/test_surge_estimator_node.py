"""surge_estimator_node as a process over Fast DDS publishes what ``run --aiding dl`` computes.

The node is fed, by ``replay``, the committed bag's actuators and the fused state the offline
run's network read (from that run's output bag), so both see the same inputs; its
``dl/velocity`` must equal the offline one at every stamp.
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
INPUTS = ['actuators/joint_states', 'nav/odometry']


def velocities(messages):
    """{stamp ns: (u, v, w, var u, var v)} of dl/velocity messages as published (FLU)."""
    return {ad.stamp_to_ns(m.header.stamp): (
        m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z,
        m.twist.covariance[0], m.twist.covariance[7]) for m in messages}


@pytest.fixture(scope='module')
def offline(tmp_path_factory):
    root = tmp_path_factory.mktemp('surge')
    summary = run_offline(FIXTURE, root / 'out', NavConfig(), aiding='dl')
    records = []
    with BagReader(FIXTURE) as bag:
        records += [(r.t_recv_ns, 'actuators/joint_states', r.msg)
                    for r in bag.records(['actuators/joint_states'])]
    with BagReader(root / 'out') as bag:
        records += [(r.t_recv_ns, 'nav/odometry', r.msg) for r in bag.records(['nav/odometry'])]
        expected = velocities(r.msg for r in bag.records(['dl/velocity']))
    with BagWriter(root / 'inputs') as out:
        for topic in INPUTS:
            out.add_topic(topic, topics.CONTRACT[topic])
        for t_ns, topic, msg in sorted(records, key=lambda r: r[0]):
            out.write(topic, t_ns, msg)
    return root / 'inputs', expected, summary['surge_estimator']


def test_surge_estimator_node_over_dds_equals_the_offline_network(ros_context, launch,
                                                                   offline):
    inputs, expected, health = offline
    assert len(expected) >= 160  # 1 Hz over 3 min, less the first window
    recorder, _, _ = replay_through(
        ros_context, launch, {'surge_estimator_node': ['-p', 'use_sim_time:=true']}, inputs,
        INPUTS, INPUTS, ['dl/velocity', 'diagnostics'], 4.0)
    live = velocities(recorder.messages('dl/velocity'))
    assert sorted(live) == sorted(expected)
    worst = max(np.max(np.abs(np.subtract(live[t], expected[t]))) for t in expected)
    assert worst < 1e-9, worst
    last = [m for m in recorder.messages('diagnostics')
            if any(s.name == 'surge_estimator_node: network' for s in m.status)][-1]
    network = statuses(last)['surge_estimator_node: network']
    assert int(network['published']) >= len(expected) - 5  # the last report may come early
    assert network['rows.invalid_rows'] == str(health['rows.invalid_rows'])


def test_bad_messages_are_counted_and_a_missing_network_named(ros_context):
    from rclpy.parameter import Parameter

    from model_aided_nav.core.config import ConfigError
    from model_aided_nav.nodes.surge_estimator_node import SurgeEstimatorNode

    with pytest.raises(ConfigError, match='no_such_network'):
        SurgeEstimatorNode(context=ros_context, parameter_overrides=[
            Parameter('surge_estimator.model', value='no_such_network')])
    node = SurgeEstimatorNode(context=ros_context)
    try:
        kit = ad.rclpy_kit()
        nan = kit.new('sensor_msgs/msg/JointState', header=kit.header(1, ''),
                      name=['propeller', 'rudder'], position=[float('nan'), float('nan')],
                      velocity=[float('nan'), 0.0], effort=[])
        node.on_input('nav/odometry', nan)  # the wrong type altogether
        node.on_input('actuators/joint_states', nan)
        health = node.io.health()
        assert health['actuators/joint_states.unreadable'] == 1
        assert health['nav/odometry.unreadable'] == 1 and node.errors == 0
        assert 'propeller' in health['last_unreadable']
    finally:
        node.destroy_node()

"""aiding_switch_node in-process: a DVL stamped ahead of its arrival is not trusted."""

import time

from graph import spinning
import numpy as np

import msg_adapters as ad
from model_aided_nav.core.types import VelocitySample
from model_aided_nav.io import topics
from model_aided_nav.nodes.aiding_switch_node import AidingSwitchNode
from model_aided_nav.nodes.common import input_qos, seconds


def test_a_dvl_clock_an_hour_ahead_leaves_auto_on_the_model(ros_context):
    """The node judges the DVL's stamps against its own clock (wall time here, no /clock).

    Judged on stamps alone, the DVL an hour "after" the model's samples looked fresh: it was
    trusted and forwarded to a filter that cannot place it, and the model was dropped.
    """
    kit = ad.rclpy_kit()
    node = AidingSwitchNode(context=ros_context)
    probe = node.__class__.__mro__[1]('switch_probe', context=ros_context)
    got = {'aiding/ground_velocity': [], 'aiding/water_velocity': [], 'aiding/source': []}
    for topic, store in got.items():
        probe.create_subscription(kit.cls(topics.OUTPUTS[topic]), topic, store.append,
                                  input_qos(True, 1000))
    kind = kit.cls(topics.OUTPUTS['model/velocity'])
    dvl = probe.create_publisher(kind, 'dvl/twist', input_qos(True, 1000))
    model = probe.create_publisher(kind, 'model/velocity', input_qos(True, 1000))
    with spinning(ros_context, node, probe):
        deadline = time.monotonic() + 10.0
        while dvl.get_subscription_count() < 1 or model.get_subscription_count() < 1:
            assert time.monotonic() < deadline, 'aiding_switch_node never subscribed'
            time.sleep(0.02)
        for k in range(30):  # 3 s: the DVL at 5 Hz, the model at 10 Hz
            now = seconds(probe)
            sample = VelocitySample(t=now, v=np.array([1.5, 0.0, 0.0]))
            model.publish(ad.velocity_to_twist(kit, sample, 'base_link'))
            if k % 2 == 0:
                dvl.publish(ad.velocity_to_twist(kit, VelocitySample(t=now + 3600.0, v=sample.v),
                                                 'dvl_link'))
            time.sleep(0.1)
        deadline = time.monotonic() + 5.0
        while len(got['aiding/water_velocity']) < 30 and time.monotonic() < deadline:
            time.sleep(0.05)
        counts = dict(node.io.core.counts)
    assert counts['dvl_ahead'] == 15 and counts['dvl_forwarded'] == 0
    assert not got['aiding/ground_velocity'] and len(got['aiding/water_velocity']) == 30
    assert [m.data for m in got['aiding/source']] == ['kinetic']

"""fusion_node in-process: while it waits for what it starts from, it says what that is."""

import time

from graph import spinning
import numpy as np

import msg_adapters as ad
from model_aided_nav.core.types import ImuSample
from model_aided_nav.io import topics
from model_aided_nav.nodes.common import input_qos
from model_aided_nav.nodes.fusion_node import FusionNode


def test_fusion_node_reports_what_it_waits_for_while_the_imu_runs(ros_context):
    """The IMU flows but no fix or compass came: diagnostics say so, at the status rate.

    (Before, diagnostics were published only by IMU steps of a started filter, or when the
    IMU stopped: an operator waiting at the surface saw nothing.)
    """
    kit = ad.rclpy_kit()
    node = FusionNode(context=ros_context)
    probe = node.__class__.__mro__[1]('fusion_probe', context=ros_context)
    diagnostics = []
    probe.create_subscription(kit.cls(topics.OUTPUTS['diagnostics']), 'diagnostics',
                              diagnostics.append, input_qos(True, 1000))
    imu = probe.create_publisher(kit.cls(topics.CONTRACT['imu/data_raw']), 'imu/data_raw',
                                 input_qos(True, 1000))
    with spinning(ros_context, node, probe):
        deadline = time.monotonic() + 10.0
        while imu.get_subscription_count() < 1:
            assert time.monotonic() < deadline, 'fusion_node never subscribed'
            time.sleep(0.02)
        for k in range(250):  # 2.5 s at 100 Hz
            imu.publish(ad.imu_to_msg(kit, ImuSample(
                t=100.0 + 0.01 * k, omega_ib_b=np.zeros(3),
                f_ib_b=np.array([0.0, 0.0, -9.81])), 'imu'))
            time.sleep(0.01)
        filter_ = [s for m in diagnostics for s in m.status if s.name == 'fusion: filter']
        assert len(filter_) >= 2
        assert 'waiting for a fix, a compass heading' in filter_[-1].message
        assert {kv.key for kv in filter_[-1].values} == {'imu_gaps_bridged',
                                                         'restarts_after_gap'}

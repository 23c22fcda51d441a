"""ins_node in-process: it waits for a fused state, then goes free-inertial and says so."""

import math
import time

from graph import spinning
import numpy as np

import msg_adapters as ad
from model_aided_nav.core import frames
from model_aided_nav.core.types import FixSample, ImuSample, NavSolution
from model_aided_nav.io import topics
from model_aided_nav.nodes.common import input_qos
from model_aided_nav.nodes.ins_node import InsNode

LAT, LON = math.radians(59.5), math.radians(10.5)


def wait(condition, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, 'timed out'
        time.sleep(0.02)


def test_ins_node_waits_then_runs_free_inertial(ros_context):
    kit = ad.rclpy_kit()
    node = InsNode(context=ros_context)
    probe = node.__class__.__mro__[1]('ins_probe', context=ros_context)
    got = {'ins/odometry': [], 'diagnostics': []}
    for topic, store in got.items():
        probe.create_subscription(kit.cls(topics.OUTPUTS[topic]), topic, store.append,
                                  input_qos(True, 10000))
    pubs = {t: probe.create_publisher(kit.cls(topics.CONTRACT[t]), t, input_qos(True, 10000))
            for t in ('imu/data_raw', 'nav/odometry', 'nav/fix')}
    with spinning(ros_context, node, probe):
        wait(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()))
        g = 9.81
        imu = [ImuSample(t=100.0 + k * 0.01, omega_ib_b=np.zeros(3),
                         f_ib_b=np.array([0.0, 0.0, -g])) for k in range(401)]

        def play(samples):  # at 100 Hz: the node's IMU timeout is wall-clock here
            for sample in samples:
                pubs['imu/data_raw'].publish(ad.imu_to_msg(kit, sample, 'imu'))
                time.sleep(0.01)
        play(imu[:150])  # no fused state yet: nothing is published
        assert any('waiting' in s.message for m in got['diagnostics'] for s in m.status)
        assert got['ins/odometry'] == []
        # One fused state at 101.49 s, moving north at 1 m/s; then fusion goes silent.
        nav = NavSolution(t=101.49, p_n=np.array([10.0, 20.0, 5.0]),
                          v_eb_n=np.array([1.0, 0.0, 0.0]), q_n_b=frames.euler_to_quat(0, 0, 0),
                          omega_eb_b=np.zeros(3), P_pose=np.eye(6), P_v_n=np.eye(3),
                          P_omega_b=np.eye(3))
        pubs['nav/odometry'].publish(ad.nav_solution_to_odometry(kit, nav))
        pubs['nav/fix'].publish(ad.fix_to_navsat(kit, FixSample(
            t=101.49, lat=LAT, lon=LON, h=-5.0, cov_ned=np.eye(3)), 'base_link'))
        time.sleep(0.1)
        play(imu[150:])
        wait(lambda: len(got['ins/odometry']) >= 251)
        assert any('free-inertial' in s.message for m in got['diagnostics'] for s in m.status)
        last = ad.nav_solution_from_odometry(got['ins/odometry'][-1])
        assert abs(last.t - 104.0) < 1e-6
        # 2.51 s at 1 m/s north from north 10 m, east 20 m (NED, the core's frame).
        assert abs(last.p_n[0] - (10.0 + 2.51)) < 0.01 and abs(last.p_n[1] - 20.0) < 0.01


def test_ins_odometry_is_in_odom_and_does_not_jump_at_a_correction(ros_context):
    """REP-105: the fused state's correction goes into map -> odom, not into ins/odometry."""
    from rclpy.serialization import deserialize_message
    kit = ad.rclpy_kit()
    node = InsNode(context=ros_context, subscribe=False)
    sent = []
    node.odometry_pub.publish = sent.append  # the CDR bytes ins_node publishes
    odometry_cls = kit.cls(topics.OUTPUTS['ins/odometry'])
    try:
        def imu(t):
            node.on_imu(ad.imu_to_msg(kit, ImuSample(t=t, omega_ib_b=np.zeros(3),
                                                     f_ib_b=np.array([0.0, 0.0, -9.81])), 'imu'))

        def fused(t, p_n, yaw_deg):
            nav = NavSolution(t=t, p_n=np.array(p_n), v_eb_n=np.array([1.0, 0.0, 0.0]),
                              q_n_b=frames.euler_to_quat(0, 0, math.radians(yaw_deg)),
                              omega_eb_b=np.zeros(3), P_pose=np.eye(6), P_v_n=np.eye(3),
                              P_omega_b=np.eye(3))
            node.on_fused('nav/odometry', ad.nav_solution_to_odometry(kit, nav))
            north = (p_n[0] - 10.0) / 6371e3  # the fix's latitude goes with p_n
            node.on_fused('nav/fix', ad.fix_to_navsat(kit, FixSample(
                t=t, lat=LAT + north, lon=LON + (p_n[1] - 20.0) / (6371e3 * math.cos(LAT)),
                h=-p_n[2], cov_ned=np.eye(3)), 'base_link'))

        for k in range(50):
            imu(100.0 + 0.01 * k)
        fused(100.49, [10.0, 20.0, 5.0], 0.0)
        for k in range(50, 100):
            imu(100.0 + 0.01 * k)
        # At 100.99 the filter moves the vehicle 0.5 m north, 0.3 m east and turns it 1 deg.
        fused(100.99, [10.5 + 0.5, 20.3, 5.0], 1.0)
        for k in range(100, 150):
            imu(100.0 + 0.01 * k)
    finally:
        node.destroy_node()
    msgs = [deserialize_message(raw, odometry_cls) for raw in sent]
    assert {m.header.frame_id for m in msgs} == {'odom'}
    assert {m.child_frame_id for m in msgs} == {'base_link'}
    p = np.array([ad.nav_solution_from_odometry(m).p_n for m in msgs])
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert len(msgs) == 100 and steps.max() < 0.0101, steps.max()  # 1 cm a sample, no jump
    # odom went on without the correction, 1 m/s north from (10, 20) for 1 s ...
    assert np.allclose(p[-1], [11.0, 20.0, 5.0], atol=0.02), p[-1]
    # ... and map -> odom took it: R_mo p_odom + t is the corrected pose, 0.5 s on from it.
    assert node.odom.jumps == 1
    in_map = np.array(node.odom.R) @ p[-1] + np.array(node.odom.t)
    assert np.allclose(in_map, [11.5, 20.3, 5.0], atol=0.02), in_map

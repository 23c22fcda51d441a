"""fusion_node and ins_node as processes over Fast DDS, fed a committed bag by ``replay``.

The nodes run from their installed executables with ``use_sim_time``; the bag is played
faster than real time; their outputs must match the offline pipeline's on the same bag.
"""

from pathlib import Path
import subprocess
import threading
import time

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

import msg_adapters as ad
from model_aided_nav import topics
from model_aided_nav.bagio import BagReader
from model_aided_nav.nodes.common import input_qos
from model_aided_nav.pipeline import run_offline
from model_aided_nav.settings import NavConfig

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
RATE = 2.0
INPUTS = ['imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass']


def stop(process, timeout=10.0):
    """SIGINT a node process; return (exit code, its output)."""
    process.send_signal(subprocess.signal.SIGINT)
    out, _ = process.communicate(timeout=timeout)
    return process.returncode, out


def settle(recorder, quiet_s=1.5, timeout_s=60.0):
    """Wait until the nodes have worked off their queues: no output for ``quiet_s``."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        now = sum(len(m) for m in recorder.raw.values())
        if now == last:
            return
        last = now
        time.sleep(quiet_s)
    raise AssertionError('the nodes never went quiet')


class Recorder(Node):
    """Keeps every message of the output topics, by topic."""

    def __init__(self, context):
        super().__init__('recorder', context=context)
        self.raw = {t: [] for t in ('nav/odometry', 'ins/odometry', 'diagnostics')}
        self.kit = ad.rclpy_kit()
        for topic, store in self.raw.items():  # raw: this process also plays the bag
            self.create_subscription(self.kit.cls(topics.OUTPUTS[topic]), topic, store.append,
                                     input_qos(True, 100000), raw=True)

    def messages(self, topic):
        """Return the messages received on ``topic``, deserialized."""
        cls = self.kit.cls(topics.OUTPUTS[topic])
        return [deserialize_message(raw, cls) for raw in self.raw[topic]]


def statuses(msg):
    """{status name: {key: value}} of a DiagnosticArray."""
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}


def odometry_positions(messages):
    """{stamp ns: ENU map position} of Odometry messages."""
    return {ad.stamp_to_ns(m.header.stamp): np.array([m.pose.pose.position.x,
                                                      m.pose.pose.position.y,
                                                      m.pose.pose.position.z])
            for m in messages}


@pytest.fixture(scope='module')
def offline(tmp_path_factory):
    out = tmp_path_factory.mktemp('offline') / 'out'
    run_offline(FIXTURE, out, NavConfig())
    with BagReader(out) as bag:
        return {'nav': odometry_positions(r.msg for r in bag.records(['nav/odometry'])),
                'diagnostics': {r.t_stamp_ns: statuses(r.msg)
                                for r in bag.records(['diagnostics'])}}


@pytest.fixture
def live(ros_context, launch):
    """Replay the fixture through fusion_node and ins_node; return what came out."""
    with BagReader(FIXTURE) as bag:
        datum = [float(v) for v in bag.custom_data['model_aided_nav.datum'].split(',')]
        imu_stamps = [ad.stamp_to_ns(r.msg.header.stamp) for r in bag.records(['imu/data_raw'])]
    common = ['--ros-args', '-p', 'use_sim_time:=true',
              '-p', f'interfaces.datum_deg_m:=[{datum[0]!r}, {datum[1]!r}, {datum[2]!r}]']
    fusion = launch('fusion_node', *common, '-r', 'aiding/ground_velocity:=dvl/twist')
    ins = launch('ins_node', *common)
    recorder = Recorder(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 30.0
        while recorder.count_publishers('nav/odometry') < 1 or \
                recorder.count_publishers('ins/odometry') < 1:
            assert time.monotonic() < deadline, 'the nodes never advertised their outputs'
            time.sleep(0.05)
        player = launch('model-aided-nav', 'replay', str(FIXTURE), '--rate', str(RATE),
                        '--topics', *INPUTS, '--wait-for', 'imu/data_raw:2', *INPUTS[1:])
        played = player.communicate(timeout=600)[0]
        assert player.returncode == 0, played
        settle(recorder)
        codes = {name: stop(p) for name, p in (('fusion_node', fusion), ('ins_node', ins))}
    finally:
        executor.shutdown()
        thread.join(5.0)
        recorder.destroy_node()
    return {'recorder': recorder, 'played': played, 'imu_stamps': imu_stamps, 'codes': codes}


def test_nodes_over_dds_match_the_offline_pipeline(offline, live):
    for name, (code, output) in live['codes'].items():
        assert code == 0, f'{name} exited {code}:\n{output[-2000:]}'
    nav = odometry_positions(live['recorder'].messages('nav/odometry'))
    common = sorted(set(nav) & set(offline['nav']))
    assert len(common) >= 0.99 * len(offline['nav']), (len(common), len(offline['nav']))
    errors = np.array([np.linalg.norm(nav[t] - offline['nav'][t]) for t in common])
    assert errors.max() < 0.1, f'max {errors.max():.3f} m at {common[errors.argmax()]}'

    # ins/odometry at IMU rate: one per IMU sample from its first (the first fused state).
    ins = odometry_positions(live['recorder'].messages('ins/odometry'))
    first_fused = min(ins)
    expected = {t for t in live['imu_stamps'] if t >= first_fused}
    assert expected <= set(ins), f'ins/odometry missed {len(expected - set(ins))} IMU samples'
    # It follows the fused solution: between fused states it differs by the corrections
    # applied since (a fix moves the estimate by decimetres), not by drift.
    settled = [t for t in common if t in ins and t - first_fused > 60e9]
    near = np.array([np.linalg.norm(ins[t] - nav[t]) for t in settled])
    assert np.median(near) < 0.01 and near.max() < 0.5, np.percentile(near, [50, 99, 100])

    # Every IMU sample was played, and fusion_node applied as many as the offline run.
    assert f"/imu/data_raw {len(live['imu_stamps'])}" in ' '.join(live['played'].split())
    last = [m for m in live['recorder'].messages('diagnostics')
            if any(s.name == 'fusion: imu' for s in m.status)][-1]
    node, off = statuses(last), offline['diagnostics'][ad.stamp_to_ns(last.header.stamp)]
    for sensor in ('imu', 'dvl', 'depth', 'fix', 'heading'):
        assert node[f'fusion: {sensor}']['applied'] == off[f'fusion: {sensor}']['applied']
    assert node['fusion_node: imu/data_raw']['lost'] == '0'

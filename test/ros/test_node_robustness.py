"""fusion_node on the faulty bag, with its pressure topic missing: counts what run counts.

Every fault of ``faults.faulty_bag`` (NaN fields, duplicated, swapped and backwards IMU
stamps, a 10 s IMU gap, a DVL spike, a wild and a late fix) goes through DDS into the real
node; it must reject and count each exactly as the offline pipeline does on the same input,
keep running, and say in diagnostics that the pressure topic never came.
"""

from faults import faulty_bag
from graph import odometry_positions, offline_outputs, replay_through, statuses
import numpy as np

from model_aided_nav.core.types import STALE
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import Outage, run_offline
from model_aided_nav.tools.graph_bench import datum_args

INPUTS = ['imu/data_raw', 'dvl/twist', 'fix', 'compass', 'actuators/joint_states']  # no pressure
COUNTERS = ('received', 'applied', 'rejected_invalid', 'rejected_gate', 'rejected_stale')


def test_faults_through_the_node_are_counted_as_offline(tmp_path, ros_context, launch):
    faulty_bag(tmp_path / 'faulty')
    run_offline(tmp_path / 'faulty', tmp_path / 'out', NavConfig(),
                outages=[Outage('depth', -1.0, 1e6)])
    offline = offline_outputs(tmp_path / 'out')
    recorder, _, _ = replay_through(
        ros_context, launch,
        {'fusion_node': [*datum_args(tmp_path / 'faulty'),
                         '-r', 'aiding/ground_velocity:=dvl/twist']},
        tmp_path / 'faulty', INPUTS, INPUTS, ['nav/odometry', 'diagnostics'], 4.0)

    last = [m for m in recorder.messages('diagnostics')
            if any(s.name == 'fusion: imu' for s in m.status)][-1]
    node = statuses(last)
    stamp = last.header.stamp.sec * 1_000_000_000 + last.header.stamp.nanosec
    off = offline['diagnostics'][stamp]
    for sensor in ('imu', 'dvl', 'fix', 'heading', 'actuators'):
        name = f'fusion: {sensor}'
        assert {k: node[name][k] for k in COUNTERS} == {k: off[name][k] for k in COUNTERS}, \
            sensor
    assert int(node['fusion: imu']['rejected_invalid']) > 0
    assert int(node['fusion: imu']['rejected_stale']) > 0
    assert node['fusion_node: pressure']['received'] == '0'
    levels = {s.name: s.level for s in last.status}
    assert levels['fusion_node: pressure'] == bytes([STALE])  # never seen, optional

    nav = odometry_positions(recorder.messages('nav/odometry'))
    common = sorted(set(nav) & set(offline['nav']))
    assert len(common) >= 0.99 * len(offline['nav'])
    errors = [np.linalg.norm(np.subtract(nav[t], offline['nav'][t])) for t in common]
    assert np.all(np.isfinite(errors)) and max(errors) < 0.1, max(errors)

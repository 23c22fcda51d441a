"""fusion_node and ins_node as processes over Fast DDS, fed a committed bag by ``replay``.

The nodes run from their installed executables with ``use_sim_time``; the bag is played
faster than real time; their outputs must match the offline pipeline's on the same bag.
"""

from pathlib import Path

from graph import last_stamp, odometry_positions, offline_outputs, replay_through, \
    statuses
import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import run_offline
from model_aided_nav.tools.graph_bench import datum_args

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
RATE = 2.0  # at 4x two cores saturate and the recorder of IMU-rate ins/odometry falls behind
DEEP = ['-p', 'ros.output_depth:=20000']  # the test's recorder may lag; a vehicle's need not
INPUTS = ['imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass', 'actuators/joint_states']


@pytest.fixture(scope='module')
def offline(tmp_path_factory):
    out = tmp_path_factory.mktemp('offline') / 'out'
    run_offline(FIXTURE, out, NavConfig())
    return offline_outputs(out)


@pytest.fixture
def live(offline, ros_context, launch):
    common = datum_args(FIXTURE)
    recorder, played, _ = replay_through(
        ros_context, launch,
        {'fusion_node': [*common, *DEEP, '-r', 'aiding/ground_velocity:=dvl/twist'],
         'ins_node': [*common, *DEEP]},
        FIXTURE, INPUTS, ['imu/data_raw:2', *INPUTS[1:]],
        ['nav/odometry', 'ins/odometry', 'diagnostics'], RATE,
        done=last_stamp('nav/odometry', max(offline['nav'])))
    with BagReader(FIXTURE) as bag:
        imu_stamps = [ad.stamp_to_ns(r.msg.header.stamp) for r in bag.records(['imu/data_raw'])]
    return {'recorder': recorder, 'played': played, 'imu_stamps': imu_stamps}


def test_nodes_over_dds_match_the_offline_pipeline(offline, live):
    nav = odometry_positions(live['recorder'].messages('nav/odometry'))
    common = sorted(set(nav) & set(offline['nav']))
    assert len(common) >= 0.99 * len(offline['nav']), (len(common), len(offline['nav']))
    errors = np.array([np.linalg.norm(np.subtract(nav[t], offline['nav'][t])) for t in common])
    assert errors.max() < 0.1, f'max {errors.max():.3f} m at {common[errors.argmax()]}'

    # ins/odometry at IMU rate: one per IMU sample from its first (the first fused state).
    ins = odometry_positions(live['recorder'].messages('ins/odometry'))
    first_fused = min(ins)
    expected = {t for t in live['imu_stamps'] if t >= first_fused}
    # Except the samples a loaded machine delivered after a newer fused state: ins_node
    # counts those in its diagnostics the moment it skips one.
    predictor = [statuses(m)['ins_node: predictor'] for m in live['recorder'].messages(
        'diagnostics') if any(s.name == 'ins_node: predictor' for s in m.status)]
    superseded = max(int(p.get('imu_superseded', 0)) for p in predictor)
    assert len(expected - set(ins)) == superseded, \
        f'ins/odometry missed {len(expected - set(ins))} IMU samples, {superseded} superseded'
    # In odom (REP-105) it is continuous: the corrections a fix makes (decimetres) went into
    # map -> odom, so from one IMU sample to the next it moves as the vehicle (1.5 m/s).
    stamps = sorted(ins)
    steps = np.array([np.linalg.norm(np.subtract(ins[b], ins[a])) / ((b - a) * 1e-9)
                      for a, b in zip(stamps, stamps[1:], strict=False)])
    assert steps.max() < 3.0, f'ins/odometry jumped: {steps.max():.2f} m/s'
    # It follows the fused solution: the body-frame velocity is the same in odom and map.
    twist = {ad.stamp_to_ns(m.header.stamp): m.twist.twist.linear
             for m in live['recorder'].messages('ins/odometry')}
    fused = {ad.stamp_to_ns(m.header.stamp): m.twist.twist.linear
             for m in live['recorder'].messages('nav/odometry')}
    settled = [t for t in common if t in twist and t - first_fused > 60e9]
    near = np.array([np.linalg.norm([twist[t].x - fused[t].x, twist[t].y - fused[t].y,
                                     twist[t].z - fused[t].z]) for t in settled])
    assert np.median(near) < 0.005 and near.max() < 0.1, np.percentile(near, [50, 99, 100])

    # Every IMU sample was played, and fusion_node applied as many as the offline run.
    assert f"/imu/data_raw {len(live['imu_stamps'])}" in ' '.join(live['played'].split())
    last = [m for m in live['recorder'].messages('diagnostics')
            if any(s.name == 'fusion: imu' for s in m.status)][-1]
    node, off = statuses(last), offline['diagnostics'][ad.stamp_to_ns(last.header.stamp)]
    for sensor in ('imu', 'dvl', 'depth', 'fix', 'heading', 'actuators'):
        assert node[f'fusion: {sensor}']['applied'] == off[f'fusion: {sensor}']['applied']
    assert node['fusion_node: imu/data_raw']['lost'] == '0'

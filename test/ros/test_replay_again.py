"""A bag replayed twice into the same running nav_bringup: the second replay navigates too.

Under ``use_sim_time`` the second replay steps ``/clock`` back by the bag's length; every node
must start afresh (``nodes.common.TimeJumps``) instead of rejecting the whole replay as stale,
navigate it as it did the first, and say in diagnostics that it restarted. With
``ros.restart_on_time_jump:=false`` the second replay gives no nav/odometry (checked by hand:
the settle below times out).
"""

from pathlib import Path

from graph import last_stamp, odometry_positions, offline_outputs, replay_through, \
    statuses
import numpy as np

from model_aided_nav.bagio import BagReader, BagWriter
from model_aided_nav.bench import datum_args
from model_aided_nav.pipeline import run_offline
from model_aided_nav.settings import NavConfig

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
LENGTH_S = 30.0  # the first 30 s of the fixture: the filter is initialized after 3 s
INPUTS = ['imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass', 'actuators/joint_states']
OUTPUTS = ['nav/odometry', 'ins/odometry', 'diagnostics']
NODES = ('fusion_node', 'ins_node', 'aiding_switch_node', 'vehicle_model_node')


def test_a_second_replay_restarts_every_node(tmp_path, ros_context, launch):
    bag = tmp_path / 'in'
    with BagReader(FIXTURE) as fixture, \
            BagWriter(bag, custom_data=fixture.custom_data) as out:
        for topic in INPUTS:
            out.add_topic(topic, fixture.topics['/' + topic].msgtype)
        for r in fixture.records(INPUTS):
            if r.t_recv_ns - fixture.start_ns < LENGTH_S * 1e9:
                out.write(r.topic.lstrip('/'), r.t_recv_ns, r.msg)
    run_offline(bag, tmp_path / 'out', NavConfig(), aiding='auto')
    offline = offline_outputs(tmp_path / 'out')['nav']

    recorder, _, _ = replay_through(
        ros_context, launch,
        {'nav_bringup': [*datum_args(bag), '-p', 'ros.output_depth:=20000']}, bag, INPUTS,
        ['imu/data_raw', 'dvl/twist', 'actuators/joint_states'], OUTPUTS, 2.0,
        done=last_stamp('nav/odometry', max(offline)), times=2)

    for replay in (0, 1):
        nav = odometry_positions(recorder.messages('nav/odometry', replay))
        common = sorted(set(nav) & set(offline))
        assert len(common) >= 0.99 * len(offline), (replay, len(common), len(offline))
        errors = [np.linalg.norm(np.subtract(nav[t], offline[t])) for t in common]
        assert max(errors) < 0.5, (replay, max(errors))
        assert len(recorder.messages('ins/odometry', replay)) > 0.8 * 100 * LENGTH_S
    restarts = {}
    for msg in recorder.messages('diagnostics', 1):
        for name, values in statuses(msg).items():
            if name.endswith(': time'):
                restarts[name] = values
    assert sorted(restarts) == sorted(f'{node}: time' for node in NODES)
    for values in restarts.values():
        assert values['restarts'] == '1'
        assert abs(float(values['last_step_back_s']) - LENGTH_S) < 1.0

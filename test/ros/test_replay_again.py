"""A bag replayed twice into the same running nav_bringup: the second replay navigates too.

Under ``use_sim_time`` the second replay steps ``/clock`` back by the bag's length; without
``/clock`` (the nodes on the wall clock) the stamps of their inputs step back. Either way
every node must start afresh (``nodes.common.TimeJumps``) instead of rejecting the whole
replay as stale, navigate it, and say in diagnostics that it restarted. With
``ros.restart_on_time_jump:=false`` the second replay gives no nav/odometry (checked by hand:
the settle below times out).
"""

from pathlib import Path

from graph import behind, last_stamp, odometry_positions, off_by, offline_outputs, \
    replay_through, statuses
import numpy as np

from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import run_offline
from model_aided_nav.tools.graph_bench import datum_args

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
LENGTH_S = 30.0  # the first 30 s of the fixture: the filter is initialized after 3 s
INPUTS = ['imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass', 'actuators/joint_states']
OUTPUTS = ['nav/odometry', 'ins/odometry', 'diagnostics']
NODES = ('fusion_node', 'ins_node', 'aiding_switch_node', 'vehicle_model_node')


def thirty_seconds(bag):
    """Write the first ``LENGTH_S`` of the fixture's inputs."""
    with BagReader(FIXTURE) as fixture, \
            BagWriter(bag, custom_data=fixture.custom_data) as out:
        for topic in INPUTS:
            out.add_topic(topic, fixture.topics['/' + topic].msgtype)
        for r in fixture.records(INPUTS):
            if r.t_recv_ns - fixture.start_ns < LENGTH_S * 1e9:
                out.write(r.topic.lstrip('/'), r.t_recv_ns, r.msg)


def restarts_of(recorder, replay):
    """{'<node>: time': values} of the diagnostics during one replay."""
    restarts = {}
    for msg in recorder.messages('diagnostics', replay):
        for name, values in statuses(msg).items():
            if name.endswith(': time'):
                restarts[name] = values
    return restarts


def test_a_second_replay_restarts_every_node(tmp_path, ros_context, launch):
    bag = tmp_path / 'in'
    thirty_seconds(bag)
    run_offline(bag, tmp_path / 'out', NavConfig(), aiding='auto')
    offline = offline_outputs(tmp_path / 'out')

    recorder, _, _ = replay_through(
        ros_context, launch,
        {'nav_bringup': [*datum_args(bag), '-p', 'ros.output_depth:=20000']}, bag, INPUTS,
        INPUTS, OUTPUTS, 2.0,  # waits for every input: no first fix lost
        done=last_stamp('nav/odometry', max(offline['nav'])), times=2)

    for replay in (0, 1):
        common, errors = off_by(
            odometry_positions(recorder.messages('nav/odometry', replay)), offline)
        assert len(common) >= 0.99 * len(offline['nav']), (replay, len(common))
        wrong, _ = behind(common, errors, offline)
        assert not wrong, (replay, wrong)
        assert len(recorder.messages('ins/odometry', replay)) > 0.8 * 100 * LENGTH_S
    restarts = restarts_of(recorder, 1)
    assert sorted(restarts) == sorted(f'{node}: time' for node in NODES)
    for values in restarts.values():
        assert values['restarts'] == '1'
        assert abs(float(values['last_step_back_s']) - LENGTH_S) < 1.0


def test_a_second_replay_without_clock_restarts_every_node_on_the_stamps(
        tmp_path, ros_context, launch):
    """The nodes on the wall clock: the stamps step back, and run on behind for 5 s."""
    bag = tmp_path / 'in'
    thirty_seconds(bag)
    run_offline(bag, tmp_path / 'out', NavConfig(), aiding='auto')
    offline = offline_outputs(tmp_path / 'out')['nav']
    stamps = np.array(sorted(offline))

    recorder, _, _ = replay_through(
        ros_context, launch,
        {'nav_bringup': [*datum_args(bag, sim_time=False), '-p', 'ros.output_depth:=20000']},
        bag, INPUTS, INPUTS, OUTPUTS, 2.0,  # waits for every input: no first fix lost
        # the restarted filter publishes on a grid of its own: within a period of the end
        done=last_stamp('nav/odometry', stamps[-1] - 100_000_000), times=2,
        replay_args=('--clock-hz', '0'), periodic=('diagnostics',))

    assert restarts_of(recorder, 0) == {}
    restarts = restarts_of(recorder, 1)
    assert sorted(restarts) == sorted(f'{node}: time' for node in NODES)
    for name, values in restarts.items():
        assert values['restarts'] == '1', name
        assert abs(float(values['last_step_back_s']) - LENGTH_S) < 1.5, name
    # Started again 5 s into the replay, from the next fix: the filter is back within 10 s,
    # near the offline run (interpolated to the restarted filter's stamps).
    for replay, since_s, bound_m in ((0, 0.0, 0.5), (1, 10.0, 3.0)):
        nav = odometry_positions(recorder.messages('nav/odometry', replay))
        t = np.array([t for t in sorted(nav) if t >= stamps[0] + since_s * 1e9])
        assert len(t) >= 0.99 * np.sum(stamps >= stamps[0] + since_s * 1e9), (replay, len(t))
        expected = np.column_stack([np.interp(t, stamps, [offline[s][i] for s in stamps])
                                    for i in range(3)])
        errors = np.linalg.norm(np.array([nav[s] for s in t]) - expected, axis=1)
        assert errors.max() < bound_m, (replay, errors.max())
        assert len(recorder.messages('ins/odometry', replay)) > 0.5 * 100 * LENGTH_S

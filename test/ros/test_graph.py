"""The whole graph over Fast DDS, as separate processes and as nav_bringup, in ``auto`` mode.

The committed bag, with its DVL silenced for a minute, is replayed into fusion_node, ins_node,
aiding_switch_node and vehicle_model_node (or, with ``switch.model_source: dl``, nav_bringup's
surge_estimator_node); the switch must go over to the model and back as ``run --aiding auto``
does on the same bag, and nav/odometry must stay within 0.5 m of the offline run with every IMU
sample applied. A measurement (the model's output, the switch's decision) comes back over DDS
later than offline, so the fused state at an output time may not yet hold it; once applied,
it is applied at its stamp, so only the outputs before it reached fusion_node may be off
(``graph.behind``).
"""

from pathlib import Path

from graph import behind, last_stamp, odometry_positions, off_by, offline_outputs, \
    replay_through, statuses
import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.core.switch import SwitchConfig
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import Outage, run_offline
from model_aided_nav.tools.graph_bench import datum_args

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
SILENT = (60.0, 120.0)  # s from the bag start: no DVL
INPUTS = ['imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass', 'actuators/joint_states']
OUTPUTS = ['nav/odometry', 'aiding/source', 'diagnostics']
NODES = ('fusion_node', 'ins_node', 'aiding_switch_node', 'vehicle_model_node')


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """Write the fixture without DVL in ``SILENT``; ``offline(source)`` runs it in auto mode."""
    root = tmp_path_factory.mktemp('graph')
    with BagReader(FIXTURE) as bag, BagWriter(root / 'in', custom_data=bag.custom_data) as out:
        for topic in INPUTS:
            out.add_topic(topic, bag.topics['/' + topic].msgtype)
        for r in bag.records(INPUTS):
            t = (r.t_stamp_ns - bag.start_ns) * 1e-9
            if not (r.topic == '/dvl/twist' and SILENT[0] <= t < SILENT[1]):
                out.write(r.topic.lstrip('/'), r.t_recv_ns, r.msg)
    runs = {}

    def offline(source='kinetic'):
        if source not in runs:
            out = root / f'out_{source}'
            run_offline(root / 'in', out, NavConfig(switch=SwitchConfig(model_source=source)),
                        aiding='auto')
            with BagReader(out) as bag:
                sources = [r.msg.data for r in bag.records(['aiding/source'])]
            runs[source] = offline_outputs(out), sources
        return runs[source]
    return root / 'in', offline


def test_auto_run_without_dvl_matches_outage_option(bags, tmp_path):
    """The silenced bag is what ``--outage dvl:60:120`` makes of the original."""
    run_offline(FIXTURE, tmp_path / 'out', NavConfig(), aiding='auto',
                outages=[Outage('dvl', *SILENT)])
    assert offline_outputs(tmp_path / 'out')['nav'] == bags[1]()[0]['nav']


@pytest.mark.parametrize('graph,source', [('processes', 'kinetic'), ('nav_bringup', 'kinetic'),
                                          ('nav_bringup', 'dl')])
def test_graph_over_dds_follows_the_offline_auto_run(bags, graph, source, ros_context, launch):
    bag, run = bags
    offline, sources = run(source)
    args = [*datum_args(bag), '-p', 'ros.output_depth:=20000', '-p',
            f'switch.model_source:={source}']
    nodes = {name: args for name in NODES} if graph == 'processes' else {'nav_bringup': args}
    recorder, played, _ = replay_through(
        ros_context, launch, nodes, bag, INPUTS,
        # In nav_bringup ins_node takes the IMU from fusion_node's subscription. Every input
        # is waited for: a first fix or compass sample published before fusion_node matched
        # its subscription would start the filter later than offline.
        [f'imu/data_raw:{2 if graph == "processes" else 1}', *INPUTS[1:]], OUTPUTS, 2.0,
        done=last_stamp('nav/odometry', max(offline['nav'])))

    assert [m.data for m in recorder.messages('aiding/source')] == sources
    assert sources == [source, 'dvl', source, 'dvl']
    common, errors = off_by(odometry_positions(recorder.messages('nav/odometry')), offline)
    assert len(common) >= 0.99 * len(offline['nav'])
    wrong, late = behind(common, errors, offline)
    print(f'{graph}: nav/odometry vs offline: median {np.median(errors):.4f} m, '
          f'max {errors.max():.3f} m; {late}')
    assert not wrong, wrong
    last = [m for m in recorder.messages('diagnostics')
            if any(s.name == 'fusion: imu' for s in m.status)][-1]
    node, off = statuses(last), offline['diagnostics'][ad.stamp_to_ns(last.header.stamp)]
    assert node['fusion: imu']['applied'] == off['fusion: imu']['applied']
    for sensor in ('depth', 'fix', 'heading'):  # none lost at the start
        assert node[f'fusion: {sensor}']['received'] == off[f'fusion: {sensor}']['received']
    assert node['fusion_node: imu/data_raw']['lost'] == '0'
    assert int(node['fusion: model']['applied']) > 0

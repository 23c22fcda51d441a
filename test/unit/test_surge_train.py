"""Surge networks from bags: dataset, deterministic training, the tools, the shipped network."""

import copy
from dataclasses import replace
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from model_aided_nav.core.surge_net import FeatureSpec, SurgeNet, SurgeNetError
from model_aided_nav.core.vehicle import JointEntry, load_vehicle
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.resources import find
from model_aided_nav.offline import surge_data, surge_eval, surge_train
from model_aided_nav.tools.cli import main

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'speed_steps_3min'
REMUS = load_vehicle(find('config/vehicles', 'remus100'))


def without_joint(src, dst, joint):
    """Copy a bag, leaving ``joint`` out of every actuators/joint_states message."""
    with BagReader(src) as bag, BagWriter(dst, custom_data=bag.custom_data) as out:
        for topic, info in bag.topics.items():
            out.add_topic(topic.lstrip('/'), info.msgtype)
        for r in bag.records(list(bag.topics)):
            msg = r.msg
            if r.topic == '/actuators/joint_states':
                msg = copy.deepcopy(msg)
                keep = [i for i, n in enumerate(msg.name) if n != joint]
                msg.name = [msg.name[i] for i in keep]
                msg.position = np.asarray(msg.position)[keep]
                msg.velocity = np.asarray(msg.velocity)[keep]
                msg.effort = np.asarray(msg.effort)[keep] if len(msg.effort) else msg.effort
            out.write(r.topic.lstrip('/'), r.t_recv_ns, msg)
    return dst


@pytest.fixture(scope='module')
def mission():
    spec = FeatureSpec.of_vehicle(REMUS, 1.0)
    return surge_data.read_mission(FIXTURE, REMUS, spec, 1.0)


def test_dataset_rows_targets_and_windows(mission):
    assert mission.reference == 'truth'
    assert len(mission.t) >= 175 and np.all(np.diff(mission.t) == 1.0)
    assert mission.t[0] == np.ceil(mission.t[0])  # the grid is whole seconds, as on the vehicle
    assert np.mean(mission.valid) > 0.95
    ok = mission.valid
    X, y = mission.X[ok], mission.y[ok]
    np.testing.assert_allclose(X[:, 0], X[:, -1])  # û with k_p = 1 is the one shaft speed
    assert np.all((y > 0.2) & (y < 2.5))
    ends, W, yw = surge_data.windows(mission, 10)
    assert W.shape == (len(ends), 10, X.shape[1])
    assert np.all(np.isfinite(W)) and np.array_equal(yw, mission.y[ends])
    np.testing.assert_array_equal(W[3, -1], mission.X[ends[3]])


def test_block_split_keeps_windows_on_one_side():
    ends = np.arange(9, 1000)
    train, val = surge_train.block_split(ends, 10, 1000)
    assert not np.any(train & val)
    assert 0.16 < np.mean(val) < 0.2 and np.mean(train) > 0.7  # 4 blocks of 50, less 9 each
    block = (np.arange(1000) * 20) // 1000
    held = np.isin(block, (3, 8, 13, 18))
    for k in np.flatnonzero(train):  # no training window touches a validation row
        assert not np.any(held[ends[k] - 9:ends[k] + 1])
    for k in np.flatnonzero(val):
        assert np.all(held[ends[k] - 9:ends[k] + 1])


def test_training_is_deterministic_and_beats_the_propeller_model(tmp_path):
    runs = [surge_train.train_from_bags([FIXTURE], REMUS, 'mlp', seed=3, epochs=60,
                                        patience=60) for _ in range(2)]
    (meta_a, w_a), (meta_b, w_b) = runs
    assert sorted(w_a) == sorted(w_b)
    for name in w_a:
        np.testing.assert_array_equal(w_a[name], w_b[name])
    assert meta_a['validation'] == meta_b['validation']
    assert meta_a['propeller_gain_source'].startswith('fitted to the training bags')
    assert meta_a['validation']['split']['kind'] == 'blocks'
    # On its validation blocks the network is better than eq. 15 with the same k_p.
    spec = FeatureSpec.of_vehicle(REMUS, meta_a['propeller_gain'])
    m = surge_data.read_mission(FIXTURE, REMUS, spec, 1.0)
    ends, X, y = surge_data.windows(m, 1)
    _, val = surge_train.block_split(ends, 1, len(m.t))
    pm = np.mean(np.abs(X[val, 0, 0] - y[val]))
    assert meta_a['validation']['mae_m_s'] < 0.6 * pm, (meta_a['validation'], pm)
    assert meta_a['validation']['propeller_model_mae_m_s'] == pytest.approx(pm, rel=1e-9)
    assert surge_train.not_shipped(meta_a['validation']) is None


def test_a_network_worse_than_the_propeller_model_is_not_shipped(tmp_path, monkeypatch,
                                                                capsys):
    """The lake vehicle's numbers (issue): a network 1.14× the propeller model's error."""
    train = surge_train.train_from_bags

    def as_on_the_lake(*args, **kwargs):
        metadata, weights = train(*args, **kwargs)
        metadata['validation'].update(mae_m_s=0.285, propeller_model_mae_m_s=0.250,
                                      ratio_to_propeller_model=0.285 / 0.250)
        return metadata, weights
    monkeypatch.setattr(surge_train, 'train_from_bags', as_on_the_lake)
    out = tmp_path / 'mlp.npz'
    command = ['train-surge', str(FIXTURE), '--arch', 'mlp', '--epochs', '2', '--out', str(out)]
    assert main(command) == 1
    err = capsys.readouterr().err
    assert 'not written' in err and '0.2850' in err and '0.2500' in err and '1.14' in err, err
    assert not out.exists() and not Path(f'{out}.partial').exists()
    assert main(command + ['--ship-anyway']) == 0
    assert 'warning: written with --ship-anyway' in capsys.readouterr().out
    assert SurgeNet.load(out).metadata['validation']['ratio_to_propeller_model'] == \
        pytest.approx(1.14)


def test_train_and_eval_tools(tmp_path):
    out = tmp_path / 'lstm.npz'
    assert main(['train-surge', str(FIXTURE), '--arch', 'lstm', '--epochs', '5',
                 '--out', str(out)]) == 0
    net = SurgeNet.load(out)
    meta = net.metadata
    assert meta['arch'] == 'lstm' and meta['window'] == 10 and meta['rate_hz'] == 1.0
    assert meta['features'] == ['prop_surge', 'p', 'q', 'r', 'pitch', 'fin.rudder',
                                'fin.stern_plane', 'shaft.propeller']
    assert meta['training']['bags'] == [str(FIXTURE)] and meta['training']['seed'] == 0
    assert main(['train-surge', str(FIXTURE), '--arch', 'lstm', '--out', str(out)]) == 1
    report = tmp_path / 'eval.json'
    assert main(['eval-surge', str(FIXTURE), '--model', str(out), '--json', str(report),
                 '--plots', str(tmp_path / 'plots')]) == 0
    scores = json.loads(report.read_text())['bags'][0]['estimators']
    assert set(scores) == {'lstm'}  # remus100 has neither k_p nor an identified model
    assert (tmp_path / 'plots' / 'surge_speed_steps_3min.png').stat().st_size > 10_000


@pytest.mark.parametrize('joint', ['stern_plane', 'propeller'])
def test_a_bag_without_a_required_input_is_named(tmp_path, joint, capsys):
    bag = without_joint(FIXTURE, tmp_path / 'bag', joint)
    assert main(['train-surge', str(bag), '--arch', 'mlp', '--out',
                 str(tmp_path / 'm.npz')]) == 1
    err = capsys.readouterr().err
    assert joint in err and str(bag) in err, err
    assert not (tmp_path / 'm.npz').exists()


def test_the_shipped_network_runs_on_the_default_vehicle_and_equals_torch():
    net = SurgeNet.load(find('models', 'surge_default', suffix='.npz'))
    meta = net.metadata
    assert tuple(FeatureSpec.of_vehicle(REMUS, meta['propeller_gain']).names) == net.features
    assert meta['training']['reference'] == ['truth'] and 'speed_steps' in \
        meta['training']['bags'][0]
    module = surge_train.build(meta['layers'], len(net.features))
    module.eval()
    state = {}
    weights = dict(np.load(find('models', 'surge_default', suffix='.npz')))
    for name in module.blocks:
        if name.startswith('lstm'):
            state[f'blocks.{name}.weight_ih_l0'] = weights[f'{name}.weight_ih']
            state[f'blocks.{name}.weight_hh_l0'] = weights[f'{name}.weight_hh']
            state[f'blocks.{name}.bias_ih_l0'] = weights[f'{name}.bias']
            state[f'blocks.{name}.bias_hh_l0'] = np.zeros_like(weights[f'{name}.bias'])
        else:
            state[f'blocks.{name}.weight'] = weights[f'{name}.weight']
            state[f'blocks.{name}.bias'] = weights[f'{name}.bias']
    module.load_state_dict({k: torch.tensor(v, dtype=torch.float32) for k, v in state.items()})
    lo, hi = (np.array(meta['feature_range'][k]) for k in ('min', 'max'))
    x = lo + (hi - lo) * np.random.default_rng(0).uniform(size=(200, net.window, len(lo)))
    with torch.no_grad():
        x_n = (x - net.x_mean) / net.x_std
        expected = module(torch.tensor(x_n, dtype=torch.float32)).double().numpy()
    np.testing.assert_allclose(net.forward(x), expected * net.y_std + net.y_mean, atol=1e-5)


def test_grid_search_reports_every_configuration_and_keeps_the_best(tmp_path):
    out = tmp_path / 'grid.npz'
    assert main(['train-surge', str(FIXTURE), '--arch', 'mlp', '--grid', '--folds', '2',
                 '--epochs', '3', '--out', str(out)]) == 0
    meta = SurgeNet.load(out).metadata
    rows = meta['grid']
    assert [r['layers'] for r in rows] == [{'fc': [n] * k} for k in (1, 2, 3)
                                           for n in (16, 64, 256)]  # the paper's Fig. 6
    for r in rows:
        assert len(r['folds']) == 2 and r['mae_mean_m_s'] == pytest.approx(np.mean(r['folds']))
        assert r['mae_std_m_s'] == pytest.approx(np.std(r['folds']))
    best = min(rows, key=lambda r: r['mae_mean_m_s'])
    assert meta['layers']['fc'] == best['layers']['fc']


def test_without_truth_the_target_is_the_dvl_aided_navigation(tmp_path):
    """A real log has no truth: the target comes from the DVL-aided run of the same bag."""
    out = tmp_path / 'dvl.npz'
    assert main(['train-surge', str(FIXTURE), '--arch', 'mlp', '--reference', 'dvl',
                 '--epochs', '2', '--out', str(out)]) == 0
    assert SurgeNet.load(out).metadata['training']['reference'] == ['dvl']
    truth = surge_data.read_mission(FIXTURE, REMUS, FeatureSpec.of_vehicle(REMUS, 1.0), 1.0)
    nav = surge_data.read_mission(FIXTURE, REMUS, FeatureSpec.of_vehicle(REMUS, 1.0), 1.0,
                                  reference='dvl')
    _, i, j = np.intersect1d(truth.t, nav.t, return_indices=True)  # nav starts later
    both = truth.valid[i] & nav.valid[j]
    assert np.sum(both) > 150
    # The fused ground velocity in body axes is the water surge plus the current (2 cm/s).
    assert np.median(np.abs(nav.y[j][both] - truth.y[i][both])) < 0.03


def test_eval_refuses_a_network_trained_on_other_features():
    x_tail = replace(REMUS, joints={**REMUS.joints,
                                    'fin_x': JointEntry(joint='fin_x', field='position')})
    net = SurgeNet.load(find('models', 'surge_default', suffix='.npz'))
    with pytest.raises(SurgeNetError, match='fin.fin_x'):
        surge_eval.evaluate_bag(FIXTURE, x_tail, {'cnn': net})

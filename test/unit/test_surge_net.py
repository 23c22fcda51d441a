"""core.surge_net: the numpy forward pass equals PyTorch's, the sampler and the estimator."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from model_aided_nav.core import surge_net
from model_aided_nav.core.surge_net import FeatureSampler, FeatureSpec, SurgeEstimator, \
    SurgeNet, SurgeNetError
from model_aided_nav.core.types import ActuatorSample, NavSolution
from model_aided_nav.offline import surge_train

SPEC = FeatureSpec(0.0264, ('rudder', 'stern_plane'), ('propeller',))
F = len(SPEC.names)


def random_net(arch, seed=0, **changes):
    """Build a torch module with random weights (biases too) and its metadata."""
    torch.manual_seed(seed)
    layers = surge_train.layers_of(arch, **changes)
    module = surge_train.build(layers, F, dropout=0.3)
    with torch.no_grad():
        for p in module.parameters():
            p.uniform_(-0.8, 0.8)
    module.eval()
    rng = np.random.default_rng(seed)
    metadata = {'arch': arch, 'layers': layers, 'window': layers['window'], 'rate_hz': 1.0,
                'features': list(SPEC.names), 'x_mean': rng.normal(size=F).tolist(),
                'x_std': rng.uniform(0.5, 2.0, F).tolist(), 'y_mean': 1.2, 'y_std': 0.4,
                'feature_range': {'min': [-1e3] * F, 'max': [1e3] * F},
                'validation': {'mae_m_s': 0.01, 'rms_m_s': 0.02}}
    return module, metadata


def torch_forward(module, metadata, x):
    x_n = (x - np.array(metadata['x_mean'])) / np.array(metadata['x_std'])
    with torch.no_grad():
        y = module(torch.tensor(x_n, dtype=torch.float32)).double().numpy()
    return y * metadata['y_std'] + metadata['y_mean']


@pytest.mark.parametrize('arch,changes', [
    ('mlp', {}), ('lstm', {}), ('cnn', {}), ('clstm', {}),
    ('mlp', {'fc': [64, 64, 64]}), ('lstm', {'lstm': [16, 16]}),
    ('cnn', {'conv': [8, 8], 'window': 12}), ('clstm', {'conv': [8], 'lstm': [16, 8]})])
def test_numpy_forward_equals_torch(arch, changes, tmp_path):
    module, metadata = random_net(arch, **changes)
    path = tmp_path / f'{arch}.npz'
    surge_net.save(path, metadata, surge_train.export(module))
    net = SurgeNet.load(path)
    x = np.random.default_rng(1).normal(size=(64, metadata['window'], F)) * 2.0
    expected = torch_forward(module, metadata, x)
    assert np.std(expected) > 1e-3  # the inputs reach the output
    np.testing.assert_allclose(net.forward(x), expected, rtol=0, atol=1e-5)


def test_inference_does_not_import_torch(tmp_path):
    module, metadata = random_net('clstm')
    path = tmp_path / 'clstm.npz'
    surge_net.save(path, metadata, surge_train.export(module))
    code = ('import sys, numpy as np; from model_aided_nav.core.surge_net import SurgeNet; '
            f'net = SurgeNet.load({str(path)!r}); net.forward(np.zeros((1, 10, {F}))); '
            ''
            'sys.exit("torch imported" if "torch" in sys.modules else 0)')
    subprocess.run([sys.executable, '-c', code], check=True)


def test_load_names_what_is_wrong(tmp_path):
    module, metadata = random_net('lstm')
    weights = surge_train.export(module)
    del weights['fc0.bias']
    surge_net.save(tmp_path / 'a.npz', metadata, weights)
    with pytest.raises(SurgeNetError, match='fc0.bias'):
        SurgeNet.load(tmp_path / 'a.npz')
    weights = surge_train.export(module)
    weights['lstm0.weight_ih'] = weights['lstm0.weight_ih'][:, :-1]
    surge_net.save(tmp_path / 'b.npz', metadata, weights)
    with pytest.raises(SurgeNetError, match='lstm0'):
        SurgeNet.load(tmp_path / 'b.npz')
    (tmp_path / 'c.npz').write_text('not a network')
    with pytest.raises(SurgeNetError, match='c.npz'):
        SurgeNet.load(tmp_path / 'c.npz')
    with pytest.raises(SurgeNetError, match='missing.npz'):
        SurgeNet.load(tmp_path / 'missing.npz')


def values(u=100.0, rudder=0.01, stern=-0.02):
    return {'propeller': u, 'rudder': rudder, 'stern_plane': stern}


def test_sampler_rows_do_not_depend_on_arrival_order():
    acts = [(0.05 + 0.1 * k, values(100.0 + k)) for k in range(60)]
    states = [(0.02 + 0.1 * k, (0.001 * k, 0.0, -0.002), 0.01 * k) for k in range(60)]
    in_order = FeatureSampler(SPEC, 1.0)
    rows_a = []
    for (ta, va), (ts, w, p) in zip(acts, states, strict=True):
        rows_a += in_order.push_state(ts, w, p) + in_order.push_actuators(ta, va)
    late_states = FeatureSampler(SPEC, 1.0)
    rows_b = []
    for k in range(60):  # the navigation state arrives 0.5 s behind the actuators
        rows_b += late_states.push_actuators(*acts[k])
        if k >= 5:
            rows_b += late_states.push_state(*states[k - 5])
    for k in range(55, 60):
        rows_b += late_states.push_state(*states[k])
    assert [t for t, *_ in rows_a] == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert [t for t, *_ in rows_b] == [t for t, *_ in rows_a]
    for (_, a, _), (_, b, _) in zip(rows_a, rows_b, strict=True):
        np.testing.assert_array_equal(a, b)
    # t = 2.0: the latest actuator at or before is the one at 1.95 s, the state at 1.92 s
    _, row, _ = rows_a[1]
    np.testing.assert_allclose(row, [0.0264 * 119.0, 0.019, 0.0, -0.002, 0.19, 0.01, -0.02,
                                     119.0])


def test_sampler_marks_missing_input():
    s = FeatureSampler(SPEC, 1.0)
    out = []
    for k in range(40):
        v = values() if k < 15 or k > 25 else {'propeller': 100.0, 'rudder': 0.0}
        out += s.push_actuators(0.1 * k, v) + s.push_state(0.1 * k, (0.0, 0.0, 0.0), 0.0)
    reasons = {t: reason for t, row, reason in out}
    assert reasons[1.0] == '' and 'stern_plane' in reasons[2.0]
    assert reasons[3.0] == ''


def nav(t, pitch=0.05):
    q = np.array([0.0, np.sin(pitch / 2), 0.0, np.cos(pitch / 2)])
    return NavSolution(t=t, p_n=np.zeros(3), v_eb_n=np.zeros(3), q_n_b=q,
                       omega_eb_b=np.array([0.0, 0.001, 0.002]))


def test_estimator_windows_outputs_and_diagnostics(tmp_path):
    module, metadata = random_net('lstm')
    metadata['feature_range'] = {'min': [-10.0] * F, 'max': [10.0] * F}
    metadata['feature_range']['max'][-1] = 200.0
    path = tmp_path / 'lstm.npz'
    surge_net.save(path, metadata, surge_train.export(module))
    net = SurgeNet.load(path)
    est = SurgeEstimator(net, SPEC)
    out = []
    for k in range(300):
        t = 0.1 * k
        gap = 150 <= k < 165  # 1.5 s without actuators: the row at 16 s is missing
        if not gap:
            out += est.actuators(ActuatorSample(t, values(250.0 if k > 270 else 100.0)))
        out += est.state(nav(t))
    stamps = [o.t for o in out]
    assert stamps[0] == 9.0  # ten rows: 0 … 9 s
    assert 15.0 in stamps and 16.0 not in stamps and 25.0 not in stamps  # refilled by 26 s
    assert 26.0 in stamps
    assert np.all([o.v[1] == 0.0 and o.v[2] == 0.0 for o in out])
    assert out[0].cov_v[0, 0] == pytest.approx(0.02 ** 2)
    assert out[0].cov_v[1, 1] == pytest.approx(0.1 ** 2)
    # From 27.1 s the shaft is outside the training range: the variance widens (×10 σ).
    assert [o.cov_v[0, 0] for o in out if o.t == 27.0] == [pytest.approx(0.02 ** 2)]
    assert all(o.cov_v[0, 0] == pytest.approx(0.2 ** 2) for o in out if o.t > 27.0)
    est.state(nav(29.0))  # a duplicate
    est.state(nav(float('nan')))
    health = est.health()
    assert health['rows.invalid_rows'] >= 1 and 'actuators' in health['last_invalid_row']
    assert health['state.stale'] == 1 and health['state.invalid'] == 1
    assert health['actuators.wild_stamps'] == 0 and health['state.wild_stamps'] == 0
    assert health['out_of_range.shaft.propeller'] > 0
    assert 'out_of_range.prop_surge' not in health
    # The estimator's output is the forward pass of the rows it made.
    window = np.array([SPEC.row(values(), (0.0, 0.001, 0.002), 0.05)] * 10)
    assert out[0].v[0] == pytest.approx(float(net.forward(window[None])[0]), abs=1e-12)


def test_estimator_rejects_a_vehicle_that_does_not_fit(tmp_path):
    module, metadata = random_net('mlp')
    surge_net.save(tmp_path / 'm.npz', metadata, surge_train.export(module))
    other = FeatureSpec(0.0264, ('fin_1', 'fin_2'), ('propeller',))
    with pytest.raises(SurgeNetError, match='fin.fin_1'):
        SurgeEstimator(SurgeNet.load(tmp_path / 'm.npz'), other)


def test_sampler_drops_a_lone_wild_stamp_and_jumps_a_clock_step():
    s = FeatureSampler(SPEC, 1.0)
    out = []
    for k in range(30):
        out += s.push_actuators(0.1 * k, values()) + s.push_state(0.1 * k, (0.0, 0.0, 0.0), 0.0)
    assert s.push_actuators(1e9, values()) == []  # a corrupted header: held
    for k in range(30, 60):  # the next sample shows it wild; the input goes on
        out += s.push_actuators(0.1 * k, values()) + s.push_state(0.1 * k, (0.0, 0.0, 0.0), 0.0)
    assert s.wild == {'actuators': 1, 'state': 0} and s.stale['actuators'] == 0
    assert [t for t, *_ in out] == [float(t) for t in range(6)]
    assert all(row is not None for _, row, _ in out)
    # Both inputs step 1e9 s ahead together (a clock step): a few invalid rows, not 1e9.
    rows = []
    for k in range(20):
        t = 1e9 + 0.1 * k
        rows += s.push_actuators(t, values()) + s.push_state(t, (0.0, 0.0, 0.0), 0.0)
    assert 'gap' in rows[0][2] and len(rows) < 10 and rows[-1][1] is not None

"""The surge networks trained on speed_steps, scored on other missions and flown as aiding.

The issue's bar: trained on speed_steps, the best network's surge MAE is at most 0.6 × the
propeller model's on each held-out mission (the paper: 0.57 for ALR, 0.47 for Autosub5), all
four architectures reported; and ``run --aiding dl`` keeps the INS far below the free INS
through a fix outage without DVL. Here 30 min of speed_steps train; 20 min of hugin_dropout and
15 min of speed_steps with another seed test. The full missions (and alr_dvl_denied, a
vehicle trimmed differently) are in scripts/surge_experiments.sh and the issue notes. Run with
``-s`` to see the table.
"""

from dataclasses import replace

import pytest

from model_aided_nav.core import surge_net
from model_aided_nav.core.surge_net import SurgeEstimatorConfig, SurgeNet
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline import surge_eval, surge_train
from model_aided_nav.offline.evaluation import track
from model_aided_nav.offline.pipeline import Outage, run_offline

ARCHS = ('mlp', 'lstm', 'cnn', 'clstm')
REMUS = load_vehicle(find('config/vehicles', 'remus100'))
OUTAGE = (300.0, 900.0)


@pytest.fixture(scope='module')
def trained(simulated, tmp_path_factory):
    fit, _, _ = simulated('speed_steps', duration_s=1800.0)  # identification's bag too
    root = tmp_path_factory.mktemp('surge')
    paths = {}
    for arch in ARCHS:
        metadata, weights = surge_train.train_from_bags([fit], REMUS, arch, seed=0)
        paths[arch] = root / f'{arch}.npz'
        surge_net.save(paths[arch], metadata, weights)
    return paths


@pytest.mark.slow
@pytest.mark.parametrize('mission', [('hugin_dropout', 1200.0, {}),
                                     ('speed_steps', 900.0, {'seed': 11})],
                         ids=['hugin_dropout', 'speed_steps_seed11'])
def test_best_network_beats_the_propeller_model(simulated, trained, mission):
    name, duration, overrides = mission
    bag, _, _ = simulated(name, duration, **overrides)
    nets = {arch: SurgeNet.load(path) for arch, path in trained.items()}
    k_p = nets['cnn'].metadata['propeller_gain']  # the same fit for every network
    vehicle = replace(REMUS, model=replace(REMUS.model, propeller_gain=k_p))
    result = surge_eval.evaluate_bag(bag, vehicle, nets)
    scores = result['estimators']
    pm = scores['propeller model']['mae_m_s']
    print(f'\n{name}: propeller model MAE {pm:.4f} m/s; ' + ', '.join(
        f'{a} {scores[a]["mae_m_s"]:.4f} ({scores[a]["mae_m_s"] / pm:.2f})' for a in ARCHS))
    assert scores['propeller model']['samples'] > 0.95 * duration
    best = min(scores[a]['mae_m_s'] for a in ARCHS)
    assert best <= 0.6 * pm


@pytest.mark.slow
def test_network_aided_ins_through_a_fix_outage_without_dvl(simulated, trained, tmp_path):
    bag, _, _ = simulated('hugin_dropout', 1200.0)
    config = NavConfig(surge_estimator=SurgeEstimatorConfig(model=str(trained['cnn'])))
    errors = {}
    for aiding in ('dl', 'none'):
        summary = run_offline(bag, tmp_path / aiding, config, aiding=aiding,
                              outages=[Outage('fix', *OUTAGE)])
        e = track(tmp_path / aiding)
        errors[aiding] = e.window(e.t[0] + OUTAGE[0], e.t[0] + OUTAGE[1])
        if aiding == 'dl':
            health = summary['surge_estimator']
            # rows before the filter's first state have no attitude: a few at the start
            assert health['published'] >= 1150 and health['rows.invalid_rows'] <= 10
    dl, free = (float(errors[a].horizontal.max()) for a in ('dl', 'none'))
    # The DL paper's plain dead reckoning (eq. 5) with the same network, from the true position
    # at the outage start: no current, no sway.
    vehicle = replace(REMUS, model=replace(REMUS.model, propeller_gain=1.0))
    dr = surge_eval.evaluate_bag(bag, vehicle, {'cnn': SurgeNet.load(trained['cnn'])},
                                 kinetic=False, dead_reckon=OUTAGE)['dead_reckoning']['cnn']
    print(f'\nno DVL, no fixes for 10 min: network-aided INS max {dl:.2f} m, dead reckoning '
          f'with the network {dr["max_m"]:.2f} m, free INS {free:.1f} m')
    assert dl < dr['max_m']
    assert dl <= 0.2 * free

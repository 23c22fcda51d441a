"""``identify`` and ``train-surge`` on a low-cost vehicle's trial: short runs, as it logs them.

``lowcost_trials``: an AHRS at 2 Hz with rates derived from its attitude (no earth rate),
actuators at 2 Hz, stamps jittered by milliseconds, a DVL driver's -1 covariance blocks,
fresh water; runs of 30-150 s. The reference is what a real trial has: the DVL-aided
navigation (``config/examples/lowcost.yaml``: ``fusion.imu.earth_rate: false``) minus one
current fitted from all the runs together, since no run alone flies enough headings. The
held-out run is another day's (the next afternoon, in another current, so ``identify`` and
``train-surge`` fit it a current of its own) and is scored against the simulator's truth. Run
with ``-s`` to see the numbers.
"""

import json
from pathlib import Path

import pytest

from faults import rewrite
from model_aided_nav.core import surge_net
from model_aided_nav.tools.cli import main

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'examples' / 'lowcost.yaml'
RUNS = ((30.0, 31), (90.0, 32), (150.0, 33))  # (duration s, seed): the fit runs
HELD_OUT = (240.0, 34)  # a whole square: the day's own current needs its headings
NEXT_DAY = {'start_time_utc': '2024-06-13T15:00:00Z',
            'current': {'north_m_s': -0.02, 'east_m_s': 0.01}}


@pytest.fixture(scope='module')
def trial(simulated, tmp_path_factory):
    """Simulate the fit runs, one without actuators (to be left out), the held-out run."""
    runs = [simulated('lowcost_trials', duration_s=d, seed=s)[0] for d, s in RUNS]
    held_out = simulated('lowcost_trials', duration_s=HELD_OUT[0], seed=HELD_OUT[1],
                         **NEXT_DAY)[0]
    broken = rewrite(tmp_path_factory.mktemp('broken') / 'no_actuators',
                     lambda topic, t, msg: None if topic == '/actuators/joint_states' else msg,
                     source=runs[1])
    return runs, broken, held_out


def test_identify_fits_the_short_runs_together_and_scores_a_held_out_run(trial, tmp_path):
    runs, broken, held_out = trial
    out, report_path = tmp_path / 'vehicle.yaml', tmp_path / 'report.json'
    assert main(['identify', *map(str, runs), str(broken), '--validate', str(held_out),
                 '--reference', 'nav', '--config', str(CONFIG), '--out', str(out),
                 '--report', str(report_path)]) == 0
    report = json.loads(report_path.read_text())
    data = {d['bag']: d for d in report['data']}
    assert 'no usable actuators' in data[str(broken)]['left_out']
    assert all(data[str(r)]['reference'] == 'nav' for r in runs)  # one current for all
    v = report['validation']
    print(f"\nlow-cost trial, held-out {HELD_OUT[0]:.0f}-s run: surge MAE "
          f"{v['surge_mae_m_s']:.4f} m/s, sway MAE {v['sway_mae_m_s']:.4f} m/s, yaw rate MAE "
          f"{v['yaw_rate_mae_rad_s']:.4f} rad/s; propeller model alone "
          f"{v['propeller_model_surge_mae_m_s']:.4f} m/s")
    assert not v['in_sample']
    assert v['surge_mae_m_s'] <= 0.05 and v['sway_mae_m_s'] <= 0.05
    assert v['surge_mae_m_s'] < 0.5 * v['propeller_model_surge_mae_m_s']
    trial_vehicle = tmp_path / 'vehicle.yaml'
    network = tmp_path / 'cnn.npz'
    assert main(['train-surge', *map(str, runs), '--val', str(held_out), '--reference', 'nav',
                 '--config', str(CONFIG), '--vehicle', str(trial_vehicle), '--arch', 'cnn',
                 '--out', str(network)]) == 0
    validation = surge_net.SurgeNet.load(network).metadata['validation']
    print(f"surge network (cnn) on the held-out run: MAE {validation['mae_m_s']:.4f} m/s, "
          f"{validation['ratio_to_propeller_model']:.2f}× the propeller model's "
          f"{validation['propeller_model_mae_m_s']:.4f} m/s on the same windows")
    assert validation['mae_m_s'] < v['propeller_model_surge_mae_m_s']
    assert validation['ratio_to_propeller_model'] <= 0.8  # issue 26's bar for a shipped net

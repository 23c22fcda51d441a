"""Another vehicle from an independent simulator, configured from its spec sheet alone.

``../shared/foreign/lauv``: 5 min of a LAUV-class AUV (50 Hz navigation-grade IMU yawed
0.5°, a DVL yawed 45° whose driver marks its unused angular covariance block -1, USBL fixes
arriving late, compass, pressure). ``config/examples/lauv.yaml`` is what its owner would
write from ``lauv_sensors.yaml``; nothing here was tuned to the bag. Each policy of the
messages' covariances: the DVL taken on every message with bottom lock, within 1 m of the
truth over the whole run. ``identify`` with the owner's prior (``config/vehicles/lauv.yaml``)
keeps every parameter physical and validates on data it did not fit.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from faults import rewrite, shifted_stamp
from model_aided_nav.core.config import override
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.settings import load_nav_config
from model_aided_nav.offline.evaluation import track
from model_aided_nav.offline.pipeline import run_offline
from model_aided_nav.tools.cli import main

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'examples' / 'lauv.yaml'
BAG = 'lauv/lauv_train_5min.mcap'
VEHICLE = CONFIG.parents[1] / 'vehicles' / 'lauv.yaml'


@pytest.mark.parametrize('policy', ['max', 'message'])
def test_dvl_aided_navigation_takes_every_locked_dvl_sample(foreign, tmp_path, policy):
    bag = foreign(BAG)
    config = load_nav_config(CONFIG)
    config = override(config, {'fusion': {name: {'covariance': policy}
                                          for name in ('dvl', 'depth', 'fix', 'heading')}})
    with BagReader(bag) as reader:
        locked = sum(1 for r in reader.records(['dvl/twist'])
                     if r.msg.twist.twist.linear.x == r.msg.twist.twist.linear.x)
    summary = run_offline(bag, tmp_path / 'out', config, init_from_truth=True)
    dvl = summary['stats']['dvl']
    assert dvl['rejected_invalid'] == 0 and dvl['covariance_invalid'] == 0
    assert dvl['applied'] >= 0.99 * locked, (dvl, locked)
    errors = track(tmp_path / 'out', bag)
    assert errors.horizontal.max() <= 1.0, errors.horizontal.max()
    assert not [h for h in summary['health'] if h['level'] >= 2], summary['health']


def test_it_starts_from_its_own_fixes_and_compass(foreign, tmp_path):
    """No truth: the first fix, leveling and the compass (0.5° off the IMU's axes)."""
    bag = foreign(BAG)
    run_offline(bag, tmp_path / 'out', load_nav_config(CONFIG))
    errors = track(tmp_path / 'out', bag)
    assert errors.horizontal[errors.t - errors.t[0] > 30.0].max() <= 1.0


def test_a_start_half_a_second_off_is_noticed_and_recovered(foreign, tmp_path):
    """Seeded from the truth of 0.5 s later, and as sure of it as a truth start would be.

    The 0.6 m the vehicle moved in that half second is twenty times the start's 1σ: every
    fix says so a little (inside its gate), the window of them says so clearly; the filter
    re-initializes its position from them and, from a minute on, is as good as a right start.
    """
    bag = foreign(BAG)
    config = load_nav_config(CONFIG)
    run_offline(bag, tmp_path / 'normal', config, init_from_truth=True)
    rewrite(tmp_path / 'late', lambda topic, t, msg: shifted_stamp(msg, -0.5)
            if topic.startswith('/sim/') else msg, source=bag)
    tight = override(config, {'fusion': {'initial': {
        'position_m': 0.01, 'velocity_m_s': 0.001, 'tilt_deg': 0.01, 'heading_deg': 0.01}}})
    summary = run_offline(tmp_path / 'late', tmp_path / 'out', tight, init_from_truth=True)
    warnings = [e for e in summary['events'] if e['level'] >= 1]
    assert warnings and warnings[0]['t_s'] < 60.0, summary['events']
    errors, normal = track(tmp_path / 'out', bag), track(tmp_path / 'normal', bag)
    after = errors.t - errors.t[0] >= 60.0
    assert errors.horizontal[after].max() <= 2.0 * normal.horizontal[after].max()
    e, s = errors.error_ned[after, :2], errors.sigma_ned[after, :2]
    assert np.mean(np.sum((e / s) ** 2, axis=1)) / 2.0 <= 2.0


def test_mountings_the_yaml_leaves_out_come_from_the_bags_tf_static(foreign, tmp_path):
    """lauv.yaml without its mountings: /tf_static, by each message's frame_id, gives them.

    The run is then the run with the spec sheet's mountings written out (the same transforms,
    quaternions rounded to 7 digits in the YAML); a mounting the YAML gives wins.
    """
    import yaml
    from model_aided_nav.io.settings import given_keys
    bag = foreign(BAG)
    data = yaml.safe_load(CONFIG.read_text())
    for sensor in data['fusion'].values():
        sensor.pop('mounting', None)
    data['fusion']['dvl']['mounting'] = {'translation_m': [-0.3, 0.0, -0.1],
                                         'quaternion_xyzw': [0.0, 0.0, 0.3826834, 0.9238795]}
    bare = tmp_path / 'bare.yaml'
    bare.write_text(yaml.safe_dump(data))
    written = run_offline(bag, tmp_path / 'written', load_nav_config(CONFIG),
                          given=given_keys(CONFIG))
    assert written['mountings_from_tf'] == {}  # every one given
    from_tf = run_offline(bag, tmp_path / 'tf', load_nav_config(bare), given=given_keys(bare))
    assert from_tf['mountings_from_tf'] == {'imu': 'imu_link', 'depth': 'pressure_link',
                                            'fix': 'usbl_link', 'heading': 'compass_link'}
    a, b = track(tmp_path / 'written', bag), track(tmp_path / 'tf', bag)
    assert len(a.t) == len(b.t) > 1000
    assert np.abs(a.error_ned - b.error_ned).max() < 1e-3
    # Without /tf_static (or ignoring it) the bare file's defaults are the REMUS mountings:
    # the IMU's 0.5-deg yaw is lost, and the run is not the same.
    ignored = run_offline(bag, tmp_path / 'ignored', load_nav_config(bare))
    assert ignored['mountings_from_tf'] == {}
    c = track(tmp_path / 'ignored', bag)
    assert np.abs(a.error_ned - c.error_ned).max() > 0.01


def test_identify_stays_physical_and_validates_on_what_it_did_not_fit(foreign, tmp_path):
    """Its surge row alone (the 5 min hold one heading): every value within its bounds."""
    out, report_path = tmp_path / 'lauv.yaml', tmp_path / 'fit.json'
    assert main(['identify', str(foreign(BAG)), '--vehicle', str(VEHICLE), '--out', str(out),
                 '--report', str(report_path)]) == 0
    report = json.loads(report_path.read_text())
    v = report['validation']
    fitted = {n: (round(p['value'], 6), p['on_bound']) for n, p in report['parameters'].items()}
    print(f"\nLAUV identify ({v['held_out']}): surge MAE {v['surge_mae_m_s']:.4f} m/s "
          f"(propeller model {v['propeller_model_surge_mae_m_s']:.4f}); {fitted}")
    assert not v['in_sample'] and v['samples'] > 500
    assert v['surge_mae_m_s'] < 0.5 * v['propeller_model_surge_mae_m_s']
    assert set(report['parameters']) == {'X_udot', 'X_uu', 'X_u', 'propeller.thrust_coefficient',
                                         'propeller.zero_thrust_advance_ratio'}
    for name, p in report['parameters'].items():
        assert p['bounds'][0] <= p['value'] <= p['bounds'][1], name
        if p['on_bound']:
            assert not p['identified'], name
            assert any(w.startswith(f'{name}: ended on its') for w in report['warnings'])
    # Its held-out blocks hold no manoeuvre: steady flight's error is the whole held-out one.
    assert load_vehicle(out).model.sigma_m_s == pytest.approx(v['steady_rms_m_s'])
    assert v['steady_rms_m_s'][0] == pytest.approx(v['surge_rms_m_s'])

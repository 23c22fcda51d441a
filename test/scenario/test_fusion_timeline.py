"""The timeline: late measurements give the estimate they would have given on time."""

from dataclasses import replace
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from model_aided_nav.core import earth, strapdown
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.fusion_inputs import Ingest, SENSOR_OF_TOPIC
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.pipeline import truth_start

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'


def messages(order):
    with BagReader(FIXTURE) as bag:
        records = [r for r in bag.records(list(SENSOR_OF_TOPIC))]
    if order == 'stamp':
        # Ties (sensors sampled at the same instant) keep their order of arrival: an EKF
        # relinearizes after each update, so their order matters at second order.
        records.sort(key=lambda r: (r.t_stamp_ns, r.topic != '/imu/data_raw', r.t_recv_ns))
    return records


def run(order, delayed):
    """Start from the same (truth) state, so only the order of arrival differs.

    Return the filter and its position ``(t, lat, lon)`` after every IMU message.
    """
    config = NavConfig()
    config = replace(config, fusion=replace(config.fusion, delayed=delayed))
    fusion = Fusion(config.fusion)
    with BagReader(FIXTURE) as bag:
        first = next(bag.records(['imu/data_raw']))
        odometry, fix = truth_start(bag, first.t_stamp_ns)
    fusion.initialize(odometry.t, strapdown.NavState.from_arrays(
        fix.lat, fix.lon, fix.h, odometry.v_eb_n, odometry.q_n_b))
    ingest = Ingest(fusion, config)
    track = []
    for record in messages(order):
        sensor = SENSOR_OF_TOPIC[record.topic.lstrip('/')]
        ingest.handle(sensor, record.msg)
        if sensor == 'imu':
            track.append((fusion.t, fusion.nominal.nav.lat, fusion.nominal.nav.lon))
    return fusion, np.array(track)


def test_receive_order_with_replays_equals_stamp_order():
    (late, _), (on_time, _) = run('receive', 'replay'), run('stamp', 'replay')
    assert late.stats['fix'].applied == on_time.stats['fix'].applied > 40
    a, b = late.nominal, on_time.nominal
    np.testing.assert_allclose([a.nav.lat, a.nav.lon], [b.nav.lat, b.nav.lon], atol=1e-12)
    np.testing.assert_allclose(a.nav.v_eb_n, b.nav.v_eb_n, atol=1e-9)
    scale = np.sqrt(np.outer(np.diag(on_time.P), np.diag(on_time.P)))
    assert (np.abs(late.P - on_time.P) / scale).max() < 1e-9


def test_transported_corrections_agree_with_replays_at_every_step():
    """Fixes 1.8-2.8 s late, DVL samples 40 ms: the correction carried by the transition.

    Measured: 3.7 cm apart at most over the 3 min, 0.6 cm at the end; variances 0.13 %.
    """
    (replayed, a), (transported, b) = run('receive', 'replay'), run('receive', 'transport')
    assert transported.stats['fix'].applied == replayed.stats['fix'].applied > 40
    np.testing.assert_array_equal(a[:, 0], b[:, 0])
    lat = a[:, 1]
    apart = np.hypot((b[:, 1] - lat) * earth.A, (b[:, 2] - a[:, 2]) * earth.A * np.cos(lat))
    assert apart.max() < 0.05
    variances = np.diag(transported.P) / np.diag(replayed.P)
    assert np.abs(variances - 1.0).max() < 0.01


def run_cli(*args):
    exe = Path(sys.executable).with_name('model-aided-nav')
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize('args, message', [
    (['--outage', 'dvl:10'], "--outage 'dvl:10': expected SENSOR:T0:T1"),
    (['--outage', 'sonar:1:2'], 'sensor must be one of'),
    (['--outage', 'dvl:5:2'], 'T1 must be after T0'),
    (['--init-error', 'vel=0.1'], '--init-error needs --init-from-truth'),
    (['--init-from-truth', '--init-error', 'speed=1'], 'items are vel='),
])
def test_run_rejects_bad_options(tmp_path, args, message):
    result = run_cli('run', FIXTURE, '--out', tmp_path / 'out', *args)
    assert result.returncode == 1
    assert message in result.stderr and not (tmp_path / 'out').exists()


def test_run_with_a_bad_config_names_the_key(tmp_path):
    config = tmp_path / 'nav.yaml'
    config.write_text('fusion:\n  dvl:\n    sigma_m_s: -1\n')
    result = run_cli('run', FIXTURE, '--out', tmp_path / 'out', '--config', config)
    assert result.returncode == 1
    assert f'{config}: fusion.dvl.sigma_m_s: -1.0 m/s is outside' in result.stderr

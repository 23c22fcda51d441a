"""The installed ``model-aided-nav`` command, as a user runs it."""

import json
from pathlib import Path
import subprocess
import sys
import time

import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.core.types import DepthSample, FixSample, ImuSample
from model_aided_nav.io.bagio import BagReader, BagWriter

KIT = ad.bag_kit()
EXE = Path(sys.executable).with_name('model-aided-nav')


def run(*args):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True,
                          timeout=120)


@pytest.fixture
def mission(tmp_path):
    """IMU at 50 Hz for 4 s, fixes delayed 2 s, one duplicated fix stamp."""
    path = tmp_path / 'mission'
    with BagWriter(path) as bag:
        for i in range(200):
            t = 10.0 + 0.02 * i
            bag.write('imu/data_raw', ad.sec_to_ns(t), ad.imu_to_msg(
                KIT, ImuSample(t=t, omega_ib_b=np.zeros(3), f_ib_b=np.zeros(3)), 'imu'))
        for t in (10.0, 11.0, 11.0, 12.0):
            bag.write('fix', ad.sec_to_ns(t + 2.0), ad.fix_to_navsat(
                KIT, FixSample(t=t, lat=1.0, lon=0.2, h=-10.0), 'usbl'))
    return path


def test_inspect_reports_rates_latency_and_duplicates(mission, tmp_path):
    result = run('inspect', mission, '--json', tmp_path / 'report.json')
    assert result.returncode == 0, result.stderr
    assert '/imu/data_raw' in result.stdout and 'missing inputs:' in result.stdout
    report = json.loads((tmp_path / 'report.json').read_text())
    fix = report['topics']['/fix']
    assert fix['latency_s']['median'] == pytest.approx(2.0)
    assert fix['duplicate_stamps'] == 1 and fix['backward_stamps'] == 0
    assert report['topics']['/imu/data_raw']['count'] == 200
    assert '/pressure' in report['missing_inputs']


def test_inspect_is_a_check_a_bad_stream_fails(tmp_path):
    """A 30-s IMU gap and NaN samples, fixes stamped backwards: exit 1, each problem named."""
    path = tmp_path / 'bad'
    with BagWriter(path) as bag:
        stamps = [10.0 + 0.01 * i for i in range(300)] + [43.0 + 0.01 * i for i in range(300)]
        for i, t in enumerate(stamps):
            msg = ad.imu_to_msg(KIT, ImuSample(t=t, omega_ib_b=np.zeros(3), f_ib_b=np.zeros(3)),
                                'imu')
            if 100 <= i < 110:
                msg.angular_velocity.x = float('nan')
            bag.write('imu/data_raw', ad.sec_to_ns(t), msg)
        for k, t in enumerate((20.0, 19.0, 21.0)):  # received in order, the second older
            bag.write('fix', ad.sec_to_ns(22.0 + k), ad.fix_to_navsat(
                KIT, FixSample(t=t, lat=1.0, lon=0.2, h=-10.0), 'usbl'))
    result = run('inspect', path, '--json', tmp_path / 'r.json')
    assert result.returncode == 1
    assert '/imu/data_raw: a 30-s gap in its stamps (limit 0.5 s)' in result.stdout
    assert '/imu/data_raw: 10 messages with a non-finite value (limit 0)' in result.stdout
    assert '/fix: 1 stamps go backwards' in result.stdout
    assert result.stderr.strip() == f'model-aided-nav: error: {path}: 3 problems (listed above)'
    report = json.loads((tmp_path / 'r.json').read_text())
    imu = report['topics']['/imu/data_raw']
    assert imu['frame_ids'] == {'imu': 600} and imu['max_gap_s'] == pytest.approx(30.01)
    # Limits of one's own: the gap allowed, the fixes required and present, pressure not.
    result = run('inspect', path, '--max-gap', 'imu/data_raw:60', '--max-nan', 'imu/data_raw:10',
                 '--require', 'pressure')
    assert result.returncode == 1 and 'gap in its stamps' not in result.stdout
    assert '/pressure: required, not in the bag' in result.stdout
    assert run('inspect', path, '--max-gap', 'imu/data_raw').returncode == 1


def test_truncated_bag_exits_nonzero_with_one_line(mission):
    data_file = next(mission.glob('*.mcap'))
    data_file.write_bytes(data_file.read_bytes()[:3000])
    result = run('inspect', mission)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('model-aided-nav: error: ')
    assert 'truncated' in lines[0] and str(mission) in lines[0]


def test_wrong_imu_type_exits_nonzero_with_one_line(tmp_path):
    path = tmp_path / 'wrong'
    with BagWriter(path) as bag:
        bag.write('imu/data_raw', 1, ad.depth_to_pressure(KIT, DepthSample(t=0.0, depth=1.0), ''))
    result = run('inspect', path)
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        f'model-aided-nav: error: {path}: topic /imu/data_raw has type '
        'sensor_msgs/msg/FluidPressure, expected sensor_msgs/msg/Imu']


def test_usage_errors_exit_2():
    assert run().returncode == 2
    assert run('inspect').returncode == 2


def test_the_shipped_parameter_file_is_the_generated_one_and_runs(tmp_path):
    """config/nav.yaml is what ``config`` prints, and ``run --config`` takes it as it is."""
    root = Path(__file__).resolve().parents[2]
    shipped = root / 'config' / 'nav.yaml'
    printed = run('config')
    assert printed.returncode == 0 and printed.stdout == shipped.read_text(), \
        'config/nav.yaml is stale: model-aided-nav config --out config/nav.yaml --force'
    done = run('run', root / 'bags' / 'hugin_3min', '--config', shipped, '--out', tmp_path / 'o')
    assert done.returncode == 0, done.stderr
    assert run('config', '--out', shipped).returncode == 1  # exists: not replaced
    # The output bag carries /tf (map -> base_link, offline) for RViz or Foxglove: the pose of
    # each nav/odometry, at its stamp.
    with BagReader(tmp_path / 'o') as bag:
        poses = {ad.stamp_to_ns(r.msg.header.stamp): r.msg.pose.pose
                 for r in bag.records(['nav/odometry'])}
        tf = [r.msg.transforms for r in bag.records(['tf'])]
    assert len(tf) == len(poses) > 1000 and all(len(t) == 1 for t in tf)
    for (transform,) in tf:
        pose = poses[ad.stamp_to_ns(transform.header.stamp)]
        assert (transform.header.frame_id, transform.child_frame_id) == ('map', 'base_link')
        assert transform.transform.translation.x == pose.position.x
        assert transform.transform.rotation.w == pytest.approx(pose.orientation.w, abs=1e-12)


def test_sigterm_during_run_leaves_no_output_and_no_partial_folder(tmp_path):
    root = Path(__file__).resolve().parents[2]
    process = subprocess.Popen([str(EXE), 'run', str(root / 'bags' / 'hugin_3min'), '--out',
                                str(tmp_path / 'out')], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    while not list(tmp_path.glob('.out.*.partial')):  # writing has begun
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    process.terminate()
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143 and 'model-aided-nav: terminated' in err
    assert list(tmp_path.iterdir()) == []

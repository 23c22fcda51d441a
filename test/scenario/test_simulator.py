"""The simulator's bags: noise-free consistency, sensor statistics, determinism, scenarios."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.core import earth, frames, strapdown
from model_aided_nav.io.bagio import BagReader

ONLY_IMU = {'dvl': {'enabled': False}, 'pressure': {'enabled': False},
            'usbl': {'enabled': False}, 'gps': {'enabled': False},
            'compass': {'enabled': False}, 'actuators': {'enabled': False}}


MISSION = {'imu': {'grade': 'ideal'}, **{name: {'enabled': False} for name in (
    'dvl', 'pressure', 'compass', 'actuators')}}
"""The whole 95-min hugin_dropout with a noise-free IMU and the fixes only: one bag for the
strapdown's hour and for the mission's length and fix gap (a minute and a half less
simulation than two bags)."""
HOUR_S = 3600.0


def read(path, topics, stop_s=None):
    """{topic: [(t_recv_s, msg), ...]} for relative topic names, up to ``stop_s`` in the bag."""
    out = {t: [] for t in topics}
    with BagReader(path) as bag:
        stop_ns = None if stop_s is None else bag.start_ns + int(stop_s * 1e9)
        for record in bag.records(topics, stop_ns=stop_ns):
            out[record.topic.lstrip('/')].append((record.t_recv_ns * 1e-9, record.msg))
    return out


def truth_table(path, stop_s=None):
    """Truth geodetic fixes and odometry keyed by stamp (ns), up to ``stop_s`` in the bag."""
    data = read(path, ['sim/ground_truth_fix', 'sim/ground_truth'], stop_s)
    fixes = {ad.stamp_to_ns(m.header.stamp): ad.fix_from_navsat(m)
             for _, m in data['sim/ground_truth_fix']}
    odometry = {ad.stamp_to_ns(m.header.stamp): ad.nav_solution_from_odometry(m)
                for _, m in data['sim/ground_truth']}
    return fixes, odometry


@pytest.mark.slow
def test_noise_free_imu_reproduces_the_truth_for_an_hour(simulated):
    path, _, _ = simulated('hugin_dropout', sensors=MISSION)
    imu = [ad.imu_from_msg(m) for _, m in read(path, ['imu/data_raw'], HOUR_S)['imu/data_raw']]
    t = np.array([s.t for s in imu])
    fixes, odometry = truth_table(path, HOUR_S)
    first = min(fixes)
    fix0, nav0 = fixes[first], odometry[first]
    assert abs(fix0.t - t[0]) < 1e-6
    omega, f = np.array([s.omega_ib_b for s in imu]), np.array([s.f_ib_b for s in imu])
    samples = np.hstack([omega, f]).tolist()
    state = strapdown.NavState.from_arrays(fix0.lat, fix0.lon, fix0.h, nav0.v_eb_n, nav0.q_n_b)
    states = [state]
    for k in range(len(t) - 1):
        previous = samples[k - 1] if k else None
        a, b = samples[k], samples[k + 1]
        state = strapdown.step(state, a, strapdown.midpoint(previous, a, b), b, t[k + 1] - t[k])
        states.append(state)
    states = np.array(states)
    stamps = np.array(sorted(fixes))
    index = np.searchsorted(t, stamps * 1e-9 - 1e-6)
    datum = earth.Datum(fix0.lat, fix0.lon, 0.0)
    truth = np.array([[fixes[s].lat, fixes[s].lon, fixes[s].h] for s in stamps])
    p_ins = earth.geodetic_to_ned(states[index, 0], states[index, 1], states[index, 2], datum)
    p_truth = earth.geodetic_to_ned(truth[:, 0], truth[:, 1], truth[:, 2], datum)
    horizontal = np.hypot(*(p_ins - p_truth)[:, :2].T)
    print(f'noise-free IMU, 1 h of hugin_dropout: max horizontal {horizontal.max():.3f} m, '
          f'final {horizontal[-1]:.3f} m over {t[-1] - t[0]:.0f} s')
    assert horizontal.max() < 2.0


def body_velocity_at(odometry, stamp_ns):
    nav = odometry[stamp_ns]
    from model_aided_nav.core import frames
    R_n_b = frames.quat_to_rotmat(nav.q_n_b)
    return R_n_b.T @ nav.v_eb_n, nav.omega_eb_b


STATS = {
    # One bag for the DVL, USBL and pressure statistics: errors switched on one at a time
    # where they would mix (DVL scale, bias and misalignment off; 2 % outliers; 10 % wild fixes).
    'dvl': {'noise_m_s': 0.01, 'outlier_rate': 0.02, 'dropout_rate_per_s': 0.0,
            'misalignment_deg': 0.0, 'scale_sigma': 0.0, 'bias_sigma_m_s': 0.0, 'rate_hz': 4.0},
    'usbl': {'wild_rate': 0.1, 'rate_hz': 2.0, 'jitter_s': 0.1, 'outages_s': [[300.0, 500.0]]},
    'pressure': {'rate_hz': 10.0, 'noise_m': 0.05},
}


@pytest.fixture
def stats_bag(simulated):
    return simulated('hugin_dropout', 900.0, sensors=STATS)


def test_dvl_error_statistics_match_the_configuration(stats_bag):
    path, scenario, _ = stats_bag
    _, odometry = truth_table(path)
    lever = np.array(scenario.sensors.dvl.lever_arm_m)
    residuals = []
    for t_recv, msg in read(path, ['dvl/twist'])['dvl/twist']:
        sample = ad.velocity_from_twist(msg, 'flu')
        stamp = ad.stamp_to_ns(msg.header.stamp)
        assert t_recv - stamp * 1e-9 == pytest.approx(0.05, abs=1e-6)
        # DVL samples at 4 Hz fall between the 10 Hz truth; use those that coincide.
        if stamp not in odometry:
            continue
        v_b, omega = body_velocity_at(odometry, stamp)
        residuals.append(sample.v - (v_b + np.cross(omega, lever)))
    residuals = np.array(residuals)
    outliers = np.linalg.norm(residuals, axis=1) > 0.2
    n = len(residuals)
    assert n == pytest.approx(1801, abs=2)
    # 2 % outliers of 0.5-5 m/s: binomial 3-sigma bounds.
    assert abs(outliers.mean() - 0.02) < 3 * math.sqrt(0.02 * 0.98 / n)
    std = residuals[~outliers].std(axis=0)
    np.testing.assert_allclose(std, 0.01, rtol=0.1)
    np.testing.assert_allclose(residuals[~outliers].mean(axis=0), 0.0, atol=1.5e-3)


def test_dvl_loses_bottom_lock_above_its_range(simulated):
    path, _, _ = simulated('hugin_dropout', 60.0, seabed={'depth_m': 150.0})
    data = read(path, ['dvl/twist', 'dvl/altitude'])
    assert data['dvl/twist'] and all(math.isnan(m.twist.twist.linear.x)
                                     for _, m in data['dvl/twist'])
    assert all(math.isinf(m.range) for _, m in data['dvl/altitude'])


def test_usbl_delay_noise_wild_points_and_outage(stats_bag):
    path, scenario, _ = stats_bag
    cfg = scenario.sensors.usbl
    fixes, odometry = truth_table(path)
    datum = scenario.datum.datum()
    t0 = scenario.start_ns() * 1e-9
    normalized, wild, stamps = [], 0, []
    for t_recv, msg in read(path, ['fix'])['fix']:
        fix = ad.fix_from_navsat(msg)
        stamp = ad.stamp_to_ns(msg.header.stamp)
        stamps.append(stamp * 1e-9 - t0)
        # The ping is on the 10 ms step grid; the 10 Hz truth brackets it.
        before = max(s for s in odometry if s <= stamp)
        nav = odometry[before]
        from model_aided_nav.core import frames
        p_n = nav.p_n + nav.v_eb_n * (stamp - before) * 1e-9 + frames.quat_to_rotmat(
            nav.q_n_b) @ np.array(cfg.lever_arm_m)
        slant = np.linalg.norm(p_n - np.array(cfg.ship_m))
        expected_delay = 2 * slant / cfg.sound_speed_m_s + cfg.processing_s + cfg.link_delay_s
        assert t_recv - stamp * 1e-9 == pytest.approx(expected_delay, abs=2e-3)
        error = earth.geodetic_to_ned(fix.lat, fix.lon, fix.h, datum) - p_n
        if np.hypot(error[0], error[1]) > 15.0:
            wild += 1
            continue
        normalized.append(error / np.sqrt(np.diag(fix.cov_ned)))
    stamps = np.array(stamps)
    assert not np.any((stamps >= 300.0) & (stamps < 500.0))
    n = len(stamps)
    assert n == pytest.approx(1400, rel=0.03)
    assert abs(wild / n - 0.1) < 3 * math.sqrt(0.1 * 0.9 / n)
    # Reported covariance is honest: normalized errors have unit variance per axis.
    np.testing.assert_allclose(np.var(normalized, axis=0), 1.0, rtol=0.15)


def allan_deviation(samples, rate_hz, tau_s):
    """Non-overlapping Allan deviation of a rate signal at cluster time tau."""
    m = int(round(tau_s * rate_hz))
    clusters = samples[:len(samples) // m * m].reshape(-1, m, samples.shape[1]).mean(axis=1)
    return np.sqrt(0.5 * np.mean(np.diff(clusters, axis=0) ** 2, axis=0))


def expected_allan(white, sigma, T, tau):
    """Allan deviation of white noise plus first-order Gauss-Markov noise.

    ``white`` is the density, ``sigma`` and ``T`` the Markov std and correlation time (IEEE Std
    952; Xing & Gebre-Egziabher 2008).
    """
    q = 2.0 * sigma ** 2 / T
    markov = q * T ** 2 / tau * (1.0 - T / (2.0 * tau) * (
        3.0 - 4.0 * math.exp(-tau / T) + math.exp(-2.0 * tau / T)))
    return math.sqrt(white ** 2 / tau + markov)


def test_imu_noise_density_by_allan_deviation(simulated):
    # A vehicle at rest (neutral, no thrust, still water): the IMU senses earth rate and
    # gravity only, so the Allan deviation shows the configured white noise and drift.
    path, scenario, _ = simulated(
        'hugin_dropout', 600.0, schedule=[{'t_s': 0.0, 'depth_m': 30.0, 'speed_m_s': 0.0}],
        current={'north_m_s': 0.0, 'east_m_s': 0.0, 'amplitude_m_s': 0.0}, warmup_s=0.0,
        vehicle_overrides={'rigid_body': {'buoyancy_n': 299.0}},
        sensors={'imu': {'grade': 'tactical'}, **ONLY_IMU})
    imu = [ad.imu_from_msg(m) for _, m in read(path, ['imu/data_raw'])['imu/data_raw']]
    omega = np.array([s.omega_ib_b for s in imu])
    f = np.array([s.f_ib_b for s in imu])
    e = scenario.sensors.imu.resolved()
    gyro = (math.radians(e.gyro_arw_deg_rt_h) / 60.0, math.radians(e.gyro_drift_deg_h) / 3600,
            e.gyro_drift_tau_s)
    accel = (e.accel_vrw_m_s_rt_h / 60.0, e.accel_drift_ug * 9.80665e-6, e.accel_drift_tau_s)
    # 6000 clusters at 0.1 s, 120 at 5 s: the tolerance follows the estimate's spread.
    for tau, rtol in ((0.1, 0.05), (1.0, 0.1), (5.0, 0.2)):
        np.testing.assert_allclose(allan_deviation(omega, 100.0, tau),
                                   expected_allan(*gyro, tau), rtol=rtol,
                                   err_msg=f'gyro at tau={tau}')
        np.testing.assert_allclose(allan_deviation(f, 100.0, tau),
                                   expected_allan(*accel, tau), rtol=rtol,
                                   err_msg=f'accel at tau={tau}')


def test_pressure_depth_noise(stats_bag):
    path, scenario, _ = stats_bag
    fixes, odometry = truth_table(path)
    errors = []
    from model_aided_nav.core import frames
    lever = np.array(scenario.sensors.pressure.lever_arm_m)
    for _, msg in read(path, ['pressure'])['pressure']:
        depth = ad.depth_from_pressure(msg, density_kg_m3=scenario.water_density_kg_m3)
        stamp = ad.stamp_to_ns(msg.header.stamp)
        truth = -fixes[stamp].h + (frames.quat_to_rotmat(odometry[stamp].q_n_b) @ lever)[2]
        errors.append(depth.depth - truth)
    assert np.std(errors) == pytest.approx(0.05, rel=0.1)
    assert abs(np.mean(errors)) < 0.01


def test_gps_fixes_only_at_the_surface(simulated):
    path, scenario, _ = simulated('alr_dvl_denied', 600.0)
    fixes, _ = truth_table(path)
    gps = read(path, ['fix'])['fix']
    assert gps, 'the mission starts at the surface'
    for _, msg in gps:
        assert msg.header.frame_id == 'gps_link' and msg.status.service == 1
        assert -fixes[ad.stamp_to_ns(msg.header.stamp)].h < 0.3
    last = max(ad.stamp_to_ns(m.header.stamp) for _, m in gps) * 1e-9
    assert last - scenario.start_ns() * 1e-9 < 300.0  # none after the dive at 240 s


def test_same_seed_gives_identical_messages(simulated, tmp_path):
    from model_aided_nav.sim.scenario import load_scenario
    from model_aided_nav.sim.simulate import simulate
    scenario = load_scenario('speed_steps', duration_s=20.0)
    streams = []
    for name, seed in (('a', 7), ('b', 7), ('c', 8)):
        simulate(scenario, tmp_path / name, seed=seed)
        with BagReader(tmp_path / name) as bag:
            streams.append([(r.topic, r.t_recv_ns, bag.typestore.serialize_cdr(
                r.msg, r.msg.__msgtype__)) for r in bag.records(list(bag.topics))])
    assert streams[0] == streams[1]
    assert streams[0] != streams[2]


def run_cli(*args):
    exe = Path(sys.executable).with_name('model-aided-nav')
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize('body, message', [
    ('sensors: {dvl: {rate_hzz: 2}}', 'sensors.dvl.rate_hzz: unknown key'),
    ('sensors: {dvl: {rate_hz: 50}}', 'sensors.dvl.rate_hz: 50.0 Hz is outside [0.1, 20.0]'),
    ('path: {type: spiral}', 'path.type: must be one of'),
    ('schedule: []', 'schedule: at least one step'),
])
def test_bad_scenario_names_the_key(tmp_path, body, message):
    scenario = tmp_path / 'bad.yaml'
    scenario.write_text(f'base: speed_steps\n{body}\n')
    result = run_cli('simulate', scenario, '--out', tmp_path / 'out')
    assert result.returncode == 1
    (line,) = result.stderr.strip().splitlines()
    assert message in line and str(scenario) in line
    assert not (tmp_path / 'out').exists()


@pytest.mark.slow
def test_full_hugin_dropout_mission(simulated):
    path, scenario, seconds = simulated('hugin_dropout', sensors=MISSION)
    size_mb = sum(p.stat().st_size for p in path.iterdir()) / 1e6
    print(f'hugin_dropout: {scenario.duration_s / 60:.0f} min simulated in {seconds:.0f} s, '
          f'{size_mb:.0f} MB')
    with BagReader(path) as bag:
        assert bag.topics['/imu/data_raw'].count == pytest.approx(570001, abs=2)
        duration = (bag.end_ns - bag.start_ns) * 1e-9
    assert duration == pytest.approx(5700.0, abs=5.0)
    t0 = scenario.start_ns() * 1e-9
    stamps = np.array([ad.stamp_to_sec(m.header.stamp) - t0
                       for _, m in read(path, ['fix'])['fix']])
    gap = np.diff(stamps).max()
    assert gap == pytest.approx(1800.0, abs=10.0)
    assert stamps[np.argmax(np.diff(stamps))] == pytest.approx(3720.0, abs=10.0)


def test_a_low_cost_vehicle_logs_as_such_vehicles_do(simulated):
    """lowcost_trials: what a low-cost vehicle's trial log holds.

    An AHRS at 2 Hz with rates derived from its attitude, stamps off by milliseconds, a DVL
    driver marking unused covariance blocks -1, fresh water, a truth that starts after the
    sensors.
    """
    path, scenario, _ = simulated('lowcost_trials', 30.0)
    data = read(path, ['imu/data_raw', 'dvl/twist', 'pressure', 'sim/ground_truth'])
    imu = [ad.imu_from_msg(m) for _, m in data['imu/data_raw']]
    stamps = np.array([s.t for s in imu])
    assert np.median(np.diff(stamps)) == pytest.approx(0.5, abs=1e-3)
    off_grid = np.abs(stamps - np.round(stamps * 2.0) / 2.0)
    assert 0.0 < off_grid.max() <= 0.003 + 1e-6
    truth = {round(ad.stamp_to_sec(m.header.stamp), 1): ad.nav_solution_from_odometry(m)
             for _, m in data['sim/ground_truth']}
    assert min(truth) - stamps[0] == pytest.approx(scenario.sensors.truth.start_s, abs=0.01)
    # Derived rates: the attitude's rate over the interval, w.r.t. n (no earth rate in them).
    checked = 0
    for k in range(1, len(imu)):
        a, b = truth.get(round(stamps[k - 1], 1)), truth.get(round(stamps[k], 1))
        if a is not None and b is not None:
            rate = frames.quat_to_rotvec(frames.quat_multiply(frames.quat_conjugate(a.q_n_b),
                                                              b.q_n_b)) / 0.5
            np.testing.assert_allclose(imu[k].omega_ib_b, rate, atol=2e-3)  # MEMS errors
            checked += 1
    assert checked > 50
    covariances = [np.diag(m.twist.covariance.reshape(6, 6)) for _, m in data['dvl/twist']]
    assert all(np.array_equal(c[3:], [-1.0] * 3) for c in covariances)
    depth = ad.depth_from_pressure(data['pressure'][-1][1], density_kg_m3=1000.0)
    assert abs(depth.depth - truth[max(truth)].p_n[2]) < 0.2  # the truth's NED down

"""Bad input through the offline pipeline: rejected, counted, and the estimate stays sound.

One bag derived from the committed ``hugin_3min`` carries every fault at its own time, so a
single run shows each one counted and the state still finite, positive definite and close to
the truth at the end.
"""

import copy
import math

import numpy as np
import pytest

from faults import FIXTURE, faulty_bag, rewrite, shifted_stamp, split_joint_states
import msg_adapters as ad
from model_aided_nav.core import frames
from model_aided_nav.core.config import override
from model_aided_nav.core.switch import SwitchConfig
from model_aided_nav.io.bagio import BagReader, BagWriter
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.evaluation import track
from model_aided_nav.offline.pipeline import run_offline


@pytest.fixture(scope='module')
def faulty_run(tmp_path_factory):
    root = tmp_path_factory.mktemp('faults')
    injected = faulty_bag(root / 'faulty')
    summary = run_offline(root / 'faulty', root / 'out', NavConfig())
    return injected, summary, root / 'out'


def last_diagnostics(path):
    with BagReader(path) as bag:
        messages = [r.msg for r in bag.records(['diagnostics'])]
    return {s.name: {kv.key: kv.value for kv in s.values} | {'level': int(s.level)}
            for s in messages[-1].status}


def test_every_fault_is_rejected_and_counted(faulty_run):
    injected, summary, _ = faulty_run
    stats = summary['stats']
    assert all(count for count in injected.values()), injected
    assert stats['imu']['rejected_invalid'] == injected['imu_nan'] + injected['imu_wild']
    assert stats['imu']['notes']['wild_stamps'] == injected['imu_wild']
    # The duplicate, the swapped sample, and the second of stamps 30 s in the past.
    assert stats['imu']['rejected_stale'] >= 1 + 1 + injected['imu_back'] - 1
    assert stats['dvl']['rejected_invalid'] >= injected['dvl_huge']
    assert stats['dvl']['rejected_gate'] >= 1
    assert stats['fix']['rejected_gate'] >= injected['fix_wild']
    assert stats['depth']['rejected_invalid'] == injected['depth_nan']


def test_the_late_fix_and_the_gap_are_handled(faulty_run):
    _, summary, out = faulty_run
    fix = summary['stats']['fix']
    assert fix['rejected_stale'] == 0  # 5 s late is inside the 20 s history
    diagnostics = last_diagnostics(out)
    assert int(diagnostics['fusion: filter']['imu_gaps_bridged']) >= 1
    assert diagnostics['fusion: filter']['level'] == 0
    assert float(diagnostics['fusion: filter']['min_eigenvalue']) > 0.0


def test_the_estimate_stays_finite_and_close(faulty_run):
    _, _, out = faulty_run
    with BagReader(out) as bag:
        odometry = [ad.nav_solution_from_odometry(r.msg) for r in bag.records(['nav/odometry'])]
    assert all(np.all(np.isfinite(o.p_n)) and np.all(np.isfinite(o.P_pose)) for o in odometry)
    errors = track(out)
    assert errors.horizontal[-100:].max() < 3.0


def stalled(path, gap_s, at_s=90.0):
    """Write the fixture stalled: every topic after ``at_s`` later by ``gap_s`` (s).

    Returns the stamp (s) it resumes at.
    """
    with BagReader(FIXTURE) as bag, BagWriter(path, custom_data=bag.custom_data) as out:
        for r in bag.records(list(bag.topics)):
            late = r.t_recv_ns - bag.start_ns > at_s * 1e9
            out.write(r.topic, r.t_recv_ns + int(late * gap_s * 1e9),
                      shifted_stamp(r.msg, gap_s) if late else r.msg)
        return bag.start_ns * 1e-9 + at_s + gap_s


def test_after_a_silent_minute_the_fixes_are_taken_again(tmp_path):
    """Every topic silent for a minute (a logger or computer stall) from 90 s on.

    The filter bridges the gap holding the last IMU sample; the truth resumes where it
    stopped, so the bridged estimate is ~90 m off. Its covariance must have grown with the
    motion the held sample missed (``imu.gap_*``), so that the fixes and DVL after the gap
    are taken, not gated as wild points: without that, 26 of the 30 fixes after it were
    gated and the estimate was still 86 m off at the end.
    """
    resumed = stalled(tmp_path / 'stall', 60.0)
    baseline = run_offline(FIXTURE, tmp_path / 'base', NavConfig())['stats']
    stats = run_offline(tmp_path / 'stall', tmp_path / 'out', NavConfig())['stats']
    assert stats['fix']['rejected_gate'] == baseline['fix']['rejected_gate']
    assert stats['dvl']['rejected_gate'] == baseline['dvl']['rejected_gate']
    errors = track(tmp_path / 'out')
    after = errors.t >= resumed
    assert errors.horizontal[~after].max() < 10.0 < errors.horizontal[after][0]
    t = errors.t[after] - errors.t[after][0]
    assert errors.horizontal[after][t > 5.0].max() < 2.0, errors.horizontal[after][t > 5.0].max()
    assert errors.horizontal[-100:].max() < 1.0


def test_after_a_clock_step_of_a_day_the_filter_starts_again(tmp_path):
    """Every stamp after 90 s a day later (the vehicle computer's clock set at the surface).

    Bridging it would take 8.6 M IMU steps, minutes of a frozen node; beyond
    ``imu.max_bridge_s`` the filter drops its state and starts again from the next fix,
    leveling and compass, and says so.
    """
    resumed = stalled(tmp_path / 'stall', 86400.0)
    run_offline(tmp_path / 'stall', tmp_path / 'out', NavConfig())
    with BagReader(tmp_path / 'out') as bag:
        last = [r.msg for r in bag.records(['diagnostics'])][-1]
    filter_ = next(s for s in last.status if s.name == 'fusion: filter')
    values = {kv.key: kv.value for kv in filter_.values}
    assert values['restarts_after_gap'] == '1' and values['imu_gaps_bridged'] == '0'
    errors = track(tmp_path / 'out')
    after = errors.t >= resumed
    assert 0.0 < errors.t[after][0] - resumed < 5.0  # a fix, a second of leveling
    assert errors.horizontal[after].max() < 2.0
    assert errors.horizontal[-100:].max() < 1.0


def clock_off(path, topic, seconds):
    """Write the fixture with ``topic``'s stamps ``seconds`` later: its clock off."""
    with BagReader(FIXTURE) as bag, BagWriter(path, custom_data=bag.custom_data) as out:
        for r in bag.records(list(bag.topics)):
            out.write(r.topic, r.t_recv_ns,
                      shifted_stamp(r.msg, seconds) if r.topic == '/' + topic else r.msg)


def test_fixes_from_a_clock_ahead_are_rejected_and_the_start_says_so(tmp_path):
    """USBL fixes stamped 30 s ahead are rejected, and not started from.

    Held, they were applied where the vehicle had been (44 m off at the end).
    """
    clock_off(tmp_path / 'in', 'fix', 30.0)
    with pytest.raises(ValueError, match=r'waiting for a fix \(\d+ stamped more than 5 s '
                       r'ahead of the IMU\)'):
        run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig())
    stats = run_offline(tmp_path / 'in', tmp_path / 'seeded', NavConfig(),
                        init_from_truth=True)['stats']['fix']
    assert stats['applied'] == stats['rejected_gate'] == 0 and stats['rejected_ahead'] > 50
    assert track(tmp_path / 'seeded').horizontal.max() < 10.0


@pytest.mark.parametrize('seconds', [3600.0, -3600.0])
def test_a_dvl_clock_an_hour_off_leaves_auto_on_the_model(tmp_path, seconds):
    """A DVL clock an hour ahead or behind is not trusted.

    Ahead, it looked fresh against the model's stamps and shut the model out, with no
    velocity aiding left; behind, ``aiding/source`` flipped at every sample.
    """
    clock_off(tmp_path / 'in', 'dvl/twist', seconds)
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig(), aiding='auto')
    with BagReader(tmp_path / 'out') as bag:
        assert [r.msg.data for r in bag.records(['aiding/source'])] == ['kinetic']
    assert summary['switch']['dvl_ahead' if seconds > 0 else 'dvl_behind'] > 150
    assert summary['stats']['model']['applied'] > 150
    assert 'dvl' not in summary['stats']  # none forwarded to the filter


def test_missing_optional_topics_degrade_and_are_reported(tmp_path):
    """A log with only IMU, fixes and compass: no DVL, no pressure. It runs and says so."""
    with BagReader(FIXTURE) as bag, BagWriter(tmp_path / 'thin') as out:
        for r in bag.records(['imu/data_raw', 'fix', 'compass']):
            out.write(r.topic, r.t_recv_ns, r.msg)
    summary = run_offline(tmp_path / 'thin', tmp_path / 'out', NavConfig())
    assert {'dvl/twist', 'pressure'} <= set(summary['missing_inputs'])
    assert 'dvl' not in summary['stats'] and summary['stats']['fix']['applied'] > 0
    with BagReader(tmp_path / 'out') as bag:
        odometry = [ad.nav_solution_from_odometry(r.msg) for r in bag.records(['nav/odometry'])]
    assert len(odometry) > 1700
    assert all(np.all(np.isfinite(o.p_n)) and np.all(np.isfinite(o.P_pose)) for o in odometry)


# -- messages as real drivers write them, and a filter that notices it is wrong ---------------


@pytest.fixture(scope='module')
def seeded_baseline(tmp_path_factory):
    """Run the fixture from truth: the normal error every fault is held against."""
    out = tmp_path_factory.mktemp('baseline') / 'out'
    summary = run_offline(FIXTURE, out, NavConfig(), init_from_truth=True)
    return summary, track(out)


def dvl_covariance(edit):
    """Return a ``faults.rewrite`` edit passing each DVL covariance (6x6) through ``edit``."""
    def rewrite_dvl(topic, t, msg):
        if topic != '/dvl/twist':
            return msg
        msg = copy.deepcopy(msg)
        msg.twist.covariance = edit(np.array(msg.twist.covariance).reshape(6, 6)).ravel()
        return msg
    return rewrite_dvl


def horizontal_nees(errors, keep):
    """Mean horizontal NEES per degree of freedom (1 for a consistent filter)."""
    e, s = errors.error_ned[keep, :2], errors.sigma_ned[keep, :2]
    return float(np.mean(np.sum((e / s) ** 2, axis=1)) / 2.0)


def test_a_dvl_driver_marking_its_angular_block_not_provided_is_taken(tmp_path, seeded_baseline):
    """REP-145 per block: -1 on the unused angular block. Every DVL message was rejected."""
    def minus_one(cov):
        cov[3:, 3:] = -np.eye(3)
        return cov
    rewrite(tmp_path / 'in', dvl_covariance(minus_one))
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig(), init_from_truth=True)
    assert summary['stats']['dvl'] == seeded_baseline[0]['stats']['dvl']
    np.testing.assert_array_equal(track(tmp_path / 'out').error_ned,
                                  seeded_baseline[1].error_ned)


def test_a_malformed_covariance_costs_the_covariance_not_the_measurement(tmp_path,
                                                                         seeded_baseline):
    def asymmetric(cov):
        cov[0, 1] = 1e-3
        return cov
    rewrite(tmp_path / 'in', dvl_covariance(asymmetric))
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig(), init_from_truth=True)
    dvl, base = summary['stats']['dvl'], seeded_baseline[0]['stats']['dvl']
    assert dvl['applied'] == base['applied'] and dvl['covariance_invalid'] == base['applied']
    status = last_diagnostics(tmp_path / 'out')['fusion: dvl']
    assert status['level'] == 1 and int(status['covariance_invalid']) >= base['applied'] - 1
    assert any('malformed covariance' in h['message'] for h in summary['health'])
    assert track(tmp_path / 'out').horizontal.max() < 2.0 * seeded_baseline[1].horizontal.max()


def test_a_sensor_whose_every_message_is_rejected_is_an_error(tmp_path):
    def no_pressure(topic, t, msg):
        if topic == '/pressure':
            msg = copy.deepcopy(msg)
            msg.fluid_pressure = float('nan')
        return msg
    rewrite(tmp_path / 'in', no_pressure)
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig())
    depth = last_diagnostics(tmp_path / 'out')['fusion: depth']
    assert depth['level'] == 2 and depth['applied'] == '0'
    message = next(h['message'] for h in summary['health'] if h['name'] == 'fusion: depth')
    assert message == 'every message rejected: fluid_pressure: non-finite value nan'
    assert next(h for h in summary['health'] if h['name'] == 'fusion: filter')['level'] == 2


def test_a_dvl_lost_for_a_minute_is_an_error_and_comes_back(tmp_path, seeded_baseline):
    """Every DVL message invalid from 40 to 100 s: WARN, then ERROR while it lasts, and OK."""
    def wild(topic, t, msg):
        if topic == '/dvl/twist' and 40.0 <= t < 100.0:
            msg = copy.deepcopy(msg)
            msg.twist.twist.linear.x += 10.0  # faster than the vehicle can go: invalid
        return msg
    rewrite(tmp_path / 'in', wild)
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig(), init_from_truth=True)
    events = [(e['level'], round(e['t_s'])) for e in summary['events'] if e['sensor'] == 'dvl']
    assert events[0] == (1, 40), events  # the first unusable message
    assert events[1][0] == 2 and 40 <= events[1][1] <= 50, events
    assert events[2][0] == 0 and 100 <= events[2][1] <= 105, events
    assert recovered(track(tmp_path / 'out'), seeded_baseline[1], 100.0)


def recovered(errors, normal, consistent_s, within_s=60.0):
    """Tell whether the run came back within ``within_s`` of the sensor being consistent.

    Back: within 2× the normal error (the same run without the fault), and the covariance
    not overconfident (mean horizontal NEES per dof ≤ 2).
    """
    t = errors.t - errors.t[0]
    after = t >= consistent_s + within_s
    bound = 2.0 * max(normal.horizontal[after].max(), 0.1)
    assert errors.horizontal[after].max() <= bound, (errors.horizontal[after].max(), bound)
    assert horizontal_nees(errors, after) <= 2.0, horizontal_nees(errors, after)
    return True


@pytest.mark.parametrize('metres, start_s, noticed', [
    (2.0, 40.0, False), (3.0, 30.0, True), (3.0, 40.0, True), (3.0, 50.0, True)])
def test_a_filter_thrown_off_by_a_lever_arm_comes_back(tmp_path, seeded_baseline, metres,
                                                       start_s, noticed):
    """For 60 s the fixes are of a point ``metres`` ahead: then the filter must come back.

    A transponder lever arm set wrong topside, then put right: the filter follows the fixes
    while they are all it has for its position, and then returns. At 1.5σ of the fixes (3 m)
    it also says so, wherever the fault starts. At 1σ (2 m) the window's bias test fires on
    some starts and not others (the filter absorbs the offset within the window), so only
    the return is asserted.
    """
    with BagReader(FIXTURE) as bag:
        truth = [ad.nav_solution_from_odometry(r.msg)
                 for r in bag.records(['sim/ground_truth'])]
    stamps = np.array([s.t for s in truth])

    def lever(topic, t, msg):
        if topic == '/fix' and start_s <= t < start_s + 60.0:
            msg = copy.deepcopy(msg)
            attitude = truth[min(np.searchsorted(stamps, ad.stamp_to_sec(msg.header.stamp)),
                                 len(truth) - 1)].q_n_b
            north, east, _ = frames.quat_to_rotmat(attitude) @ np.array([metres, 0.0, 0.0])
            msg.latitude += math.degrees(north / 6.36e6)
            msg.longitude += math.degrees(east / 6.39e6 / math.cos(math.radians(msg.latitude)))
        return msg
    rewrite(tmp_path / 'in', lever)
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', NavConfig(), init_from_truth=True)
    if noticed:
        warnings = [e for e in summary['events'] if e['sensor'] == 'fix' and e['level'] >= 1]
        assert warnings and start_s < warnings[0]['t_s'] < start_s + 60.0, summary['events']
    assert recovered(track(tmp_path / 'out'), seeded_baseline[1], start_s + 60.0)


def test_imu_samples_before_the_first_truth_sample_are_not_integrated(tmp_path):
    """The log's truth starts 0.5 s after its IMU; the start seeded from it, tightly.

    The samples before it were integrated on top of the seeded state and its clock set
    back: 0.86 m off with the error inside its 1σ 15 % of the time.
    """
    rewrite(tmp_path / 'in', lambda topic, t, msg: None if topic.startswith('/sim/') and
            t < 0.5 else msg)
    config = override(NavConfig(), {'fusion': {'initial': {
        'position_m': 0.01, 'velocity_m_s': 0.001, 'tilt_deg': 0.01, 'heading_deg': 0.01}}})
    summary = run_offline(tmp_path / 'in', tmp_path / 'out', config, init_from_truth=True)
    assert summary['stats']['imu']['notes']['before_start'] == 50
    errors = track(tmp_path / 'out')
    assert errors.horizontal.max() < 0.5
    assert np.mean(errors.horizontal <= np.hypot(*errors.sigma_ned[:, :2].T)) > 0.6


def model_velocities(path, topic):
    with BagReader(path) as bag:
        return {ad.stamp_to_ns(r.msg.header.stamp): ad.velocity_from_twist(r.msg).v
                for r in bag.records([topic])}


@pytest.mark.parametrize('source,topic,health,bound', [
    ('kinetic', 'model/velocity', 'vehicle_model', 2e-3),
    ('dl', 'dl/velocity', 'surge_estimator', 5e-3)])
def test_fins_and_thruster_published_apart_give_the_model_its_velocities(tmp_path, source,
                                                                          topic, health, bound):
    """Two actuator drivers on one topic, the thruster's message 20 ms after the fins'.

    Every message lacked an actuator the vehicle model (or the surge network) needs and was
    rejected, so there was no model velocity at all. Each part is now completed with the
    other's latest value: as many velocities as from whole messages and close to them (the
    held thruster speed is up to one 10-Hz period old): the model's within 2 mm/s (measured
    0.03), the network's within 5 mm/s, a quarter of its held-out error (measured 2.9: its
    1-Hz window sees the parts' samples, twice as many), and Algorithm 1 sees every part.
    """
    config = NavConfig(switch=SwitchConfig(model_source=source))
    whole = run_offline(FIXTURE, tmp_path / 'whole', config, aiding='auto',
                        init_from_truth=True)
    parts = run_offline(split_joint_states(tmp_path / 'split'), tmp_path / 'out', config,
                        aiding='auto', init_from_truth=True)
    model = model_velocities(tmp_path / 'out', topic)
    reference = model_velocities(tmp_path / 'whole', topic)
    common = sorted(set(model) & set(reference))
    assert len(model) >= len(reference) - 1 and len(common) >= len(reference) - 1
    worst = max(float(np.abs(model[t] - reference[t]).max()) for t in common)
    print(f'{topic} from parts: {len(model)} ({len(reference)} whole), '
          f'worst {1000 * worst:.3f} mm/s')
    assert worst < bound
    applied = whole['stats']['actuators']['applied']
    assert parts[health]['actuators/joint_states.parts_completed'] >= 2 * applied - 2
    assert parts['stats']['actuators']['applied'] == 2 * applied
    assert track(tmp_path / 'out').horizontal.max() < 1.5 * track(
        tmp_path / 'whole').horizontal.max()


def test_a_dead_fin_encoder_costs_its_own_value_not_the_whole_message(tmp_path):
    """The stern plane NaN in every JointState, the rudder in every fifth.

    The adapter rejected a message with any non-finite mapped joint, so a dead elevator
    encoder, which the 3-DOF model does not read, left it without a velocity. Now the joint
    is left out and counted: the model's velocities are as many as from the clean bag and the
    same, but where the rudder was NaN (completed from the one 0.1 s before, within 2 mm/s),
    and Algorithm 1 still takes every message's shaft speed.
    """
    from faults import non_finite_joints
    config = NavConfig()
    whole = run_offline(FIXTURE, tmp_path / 'whole', config, aiding='auto',
                        init_from_truth=True)
    bag = tmp_path / 'nan'
    n = non_finite_joints(bag, {'stern_plane': 1, 'rudder': 5})
    out = run_offline(bag, tmp_path / 'out', config, aiding='auto', init_from_truth=True)
    model = model_velocities(tmp_path / 'out', 'model/velocity')
    reference = model_velocities(tmp_path / 'whole', 'model/velocity')
    assert set(model) == set(reference)
    worst = max(float(np.abs(model[t] - reference[t]).max()) for t in reference)
    print(f'model velocities with NaN joints: {len(model)} ({len(reference)} clean), '
          f'worst {1000 * worst:.3f} mm/s')
    assert worst < 2e-3
    health = out['vehicle_model']
    assert health['actuators/joint_states.non_finite'] == n
    assert health['actuators/joint_states.unreadable'] == 0
    stats, clean = out['stats']['actuators'], whole['stats']['actuators']
    assert stats['applied'] == clean['applied'] and stats['notes']['non_finite'] == n

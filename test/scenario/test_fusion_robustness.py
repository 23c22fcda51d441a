"""Bad input through the offline pipeline: rejected, counted, and the estimate stays sound.

One bag derived from the committed ``hugin_3min`` carries every fault at its own time, so a
single run shows each one counted and the state still finite, positive definite and close to
the truth at the end.
"""

import numpy as np
import pytest

from faults import FIXTURE, faulty_bag, shifted_stamp
import msg_adapters as ad
from model_aided_nav.bagio import BagReader, BagWriter
from model_aided_nav.evaluation import track
from model_aided_nav.pipeline import run_offline
from model_aided_nav.settings import NavConfig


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

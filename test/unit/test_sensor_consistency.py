"""When a sensor disagrees with the filter: windowed NIS, innovation mean, the actions."""

import numpy as np
import pytest

from model_aided_nav.core import chi_square
from model_aided_nav.core.consistency import MAX_INFLATION, NisWindow, SensorConsistency, agree
from model_aided_nav.core.types import ERROR, OK, WARN

RNG = np.random.default_rng(4)
S = np.diag([0.25, 0.25, 0.5])
THRESHOLD = chi_square.quantile(0.999, 3)


CHOLESKY = np.linalg.cholesky(S)


def sample(bias=(0.0, 0.0, 0.0), rng=RNG):
    return np.asarray(bias) + CHOLESKY @ rng.standard_normal(3)


def judged(consistency, innovations, t0=0.0):
    events = []
    consistency.log = lambda level, text: events.append((level, text))
    actions = [consistency.judge(t0 + 3.0 * k, y, S, float(y @ np.linalg.solve(S, y)),
                                 THRESHOLD) for k, y in enumerate(innovations)]
    return actions, events


def test_a_consistent_sensor_is_inside_the_band_and_unbiased():
    window = NisWindow(20, 0.9999)
    hits = 0
    for _ in range(2000):
        y = sample()
        window.push(float(y @ np.linalg.solve(S, y)), y, S)
        hits += window.high() or window.biased()
    assert hits < 5  # 1e-4 per test and window: a few in 2000 correlated windows at most


def test_a_steady_bias_inside_each_gate_is_seen_over_a_window_of_fixes():
    """2 σ off on every sample: hardly any is gated, the window's mean shows it.

    Over ten samples the NIS sum averages 70, on its threshold (69.9), while the squared
    norm of the whitened mean averages 43, twice its own (22.6): the bias test sees the bias
    in 96 % of windows, the NIS test in 47 % (measured over 2000).
    """
    rng = np.random.default_rng(11)
    windows = []
    for _ in range(400):
        window = NisWindow(10, 0.9999)
        for _ in range(10):
            y = sample((1.0, 0.0, 0.0), rng)
            window.push(float(y @ np.linalg.solve(S, y)), y, S)
        windows.append(window)
    assert np.mean([w.biased() for w in windows]) > 0.9
    assert np.mean([w.high() for w in windows]) < 0.6
    hidden = next(w for w in windows if w.biased() and not w.high())
    fixes = SensorConsistency(5, 10, 0.9999, bias_test=True)
    dvl = SensorConsistency(5, 10, 0.9999)
    for consistency in (fixes, dvl):
        consistency.window = hidden
    assert fixes.inconsistent() == 'innovations biased over a window'
    assert dvl.inconsistent() == ''


def test_rejections_that_agree_reset_with_the_inflation_they_show():
    consistency = SensorConsistency(reacquire_after=5, window=10, probability=0.9999)
    offset = np.array([4.0, -2.0, 0.0])  # the filter is 4.5 m off: every sample gated
    actions, events = judged(consistency, [offset + sample() for _ in range(5)])
    assert [a for a, _ in actions] == ['reject'] * 4 + ['reset']
    inflation = actions[-1][1]
    assert 10.0 < inflation <= MAX_INFLATION
    assert consistency.status()[0] == WARN and events[-1][0] == WARN
    # Consistent again for a whole window: OK, and said so.
    actions, events = judged(consistency, [sample() for _ in range(10)], t0=30.0)
    assert all(a == 'apply' for a, _ in actions)
    assert consistency.status() == (OK, 'consistent again for 10 samples')
    assert events == [(OK, 'consistent again for 10 samples')]


def test_a_reset_that_does_not_hold_restarts_the_navigation():
    consistency = SensorConsistency(reacquire_after=3, window=10, probability=0.9999)
    off = [np.array([5.0, 0.0, 0.0]) + sample() for _ in range(6)]
    actions, _ = judged(consistency, off)
    assert [a for a, _ in actions] == ['reject', 'reject', 'reset', 'reject', 'reject',
                                       'restart']
    assert consistency.status()[0] == ERROR and consistency.restarts == 1


def test_wild_points_that_scatter_are_a_faulty_sensor_then_taken_back():
    """Rejections that disagree are rejected on, for up to three times reacquire_after."""
    consistency = SensorConsistency(reacquire_after=5, window=10, probability=0.9999)
    wild = [RNG.normal(0.0, 50.0, 3) for _ in range(15)]
    actions, events = judged(consistency, wild)
    assert actions == [('reject', 1.0)] * 14 + [('reset', 1.0)]
    assert 'disagree with each other' in events[0][1]


def test_a_drifting_filter_agrees_with_itself():
    t = np.arange(5) * 3.0
    drift = [(ti, np.array([2.0 + 0.3 * ti, -1.0, 0.0]) + sample(), S) for ti in t]
    assert agree(drift, THRESHOLD)
    assert not agree([(ti, RNG.normal(0.0, 50.0, 3), S) for ti in t], THRESHOLD)


def test_a_sensor_that_is_not_primary_is_reacquired_as_before():
    consistency = SensorConsistency(reacquire_after=4, window=10, probability=0.9999,
                                    primary=False)
    actions, _ = judged(consistency, [np.array([9.0, 0.0, 0.0])] * 4)
    assert [a for a, _ in actions] == ['reject'] * 3 + ['reacquire']


@pytest.mark.parametrize('probability', [0.99, 0.9999])
def test_the_band_holds_the_mean_nis_of_a_consistent_window(probability):
    window = NisWindow(20, probability)
    outside = 0
    for _ in range(1500):
        window.clear()
        for _ in range(20):
            y = sample()
            window.push(float(y @ np.linalg.solve(S, y)), y, S)
        lo, hi = window.band()
        outside += not lo <= window.mean() <= hi
    assert outside / 1500 == pytest.approx(1.0 - probability, abs=0.006)

"""The pure parts behind the nodes: reordering, the output predictor, input monitoring."""

import math

import numpy as np

from model_aided_nav.core import aiding, strapdown
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.predictor import OutputPredictor
from model_aided_nav.core.types import ERROR, OK, STALE, WARN, ImuSample
from model_aided_nav.io.monitor import InputMonitor
from model_aided_nav.io.ordering import ArrivalOrder
from model_aided_nav.io.settings import NavConfig

MS = 1_000_000


def test_arrival_order_restores_publication_order_within_the_window():
    order = ArrivalOrder(window_ns=20 * MS, max_hold_ns=500 * MS)
    order.push(100 * MS, 101 * MS, 'imu1')
    order.push(90 * MS, 103 * MS, 'fix')  # published before imu1, delivered after it
    assert order.due(105 * MS) == []
    order.push(110 * MS, 111 * MS, 'imu2')
    assert order.due(125 * MS) == ['fix', 'imu1']
    assert order.due(131 * MS) == ['imu2']


def test_arrival_order_does_not_hold_a_foreign_clock_forever():
    order = ArrivalOrder(window_ns=20 * MS, max_hold_ns=500 * MS)
    order.push(10_000 * MS, 100 * MS, 'ahead')  # a writer whose clock is 10 s ahead
    assert order.due(400 * MS) == []
    assert order.due(601 * MS) == ['ahead']
    order.push(1 * MS, 700 * MS, 'x')
    assert order.flush() == ['x'] and order.flush() == []


def imu_stream(n, rate=100.0):
    """Yield (t, ω then f) of a level vehicle turning slowly, noisy."""
    rng = np.random.default_rng(3)
    for k in range(n):
        w = (0.0, 0.0, 0.02) + rng.normal(0, 1e-4, 3)
        f = (0.0, 0.0, -9.81) + rng.normal(0, 1e-3, 3)
        yield k / rate, (*w, *f)


def test_predictor_reproduces_the_filter_between_fused_states():
    """Re-integrating from a fused state gives the filter's own propagation (no updates)."""
    fusion = Fusion(NavConfig().fusion)
    nav0 = strapdown.NavState.from_arrays(math.radians(59), math.radians(10), -30.0,
                                          [1.0, 0.5, 0.0], [0, 0, 0, 1])
    fusion.initialize(0.0, nav0)
    predictor = OutputPredictor(buffer_s=1.0)
    states = {}
    for t, values in imu_stream(200):
        fusion.imu(ImuSample(t=t, omega_ib_b=values[:3], f_ib_b=values[3:]))
        predictor.imu(t, values)
        states[round(t * 100)] = fusion.nominal.nav
    # Reset from the filter's state at 1.0 s: the buffered samples after it are re-integrated.
    predictor.reset(1.0, states[100], np.zeros(3), np.zeros(3), np.zeros(3))
    assert predictor.t == 1.99
    np.testing.assert_allclose(predictor.nav, states[199], rtol=0, atol=1e-9)
    # numpy-scalar samples and biases in, float states out: the scalar strapdown costs twice
    # as much in numpy scalars
    assert {type(x) for x in (*states[199], *predictor.nav)} == {float}
    assert abs(predictor.free_inertial_s() - 0.99) < 1e-9
    last = np.array(values[:3])  # the last sample's rate (zero biases)
    nav = predictor.nav
    np.testing.assert_allclose(predictor.omega_eb_b(),  # the float path, against numpy's
                               last - nav.R_n_b.T @ aiding.omega_in_n(nav), rtol=0, atol=1e-15)
    moved = predictor.p_map_n()
    assert 0.9 < moved[0] < 1.1 and 0.4 < moved[1] < 0.6  # 0.99 s at (1, 0.5) m/s


def reset_after(stream, t_fused):
    """Return a predictor fed ``stream``, then reset to a state (1 m/s north) at ``t_fused``."""
    nav0 = strapdown.NavState.from_arrays(math.radians(59), math.radians(10), -30.0,
                                          [1.0, 0.0, 0.0], [0, 0, 0, 1])
    predictor = OutputPredictor()
    for t, values in stream:
        predictor.imu(t, values)
    predictor.reset(t_fused, nav0, np.zeros(3), np.zeros(3), np.zeros(3))
    return predictor


def test_predictor_counts_samples_that_come_after_a_newer_fused_state():
    """A lagging ins_node gets the fused state at 1.0 s before the IMU samples up to it."""
    stream = list(imu_stream(150))
    predictor = reset_after(stream[:50], 1.0)
    for t, values in stream[50:]:
        assert predictor.imu(t, values)
    assert predictor.superseded == 50  # 0.50 ... 0.99 s: inside the fused state
    assert predictor.t == stream[-1][0]


def test_predictor_rejects_bad_and_repeated_samples():
    predictor = OutputPredictor()
    assert predictor.imu(0.0, (0.0,) * 5 + (-9.8,))
    assert not predictor.imu(0.0, (0.0,) * 5 + (-9.8,))
    assert not predictor.imu(0.01, (math.nan,) + (0.0,) * 5)
    assert predictor.rejected == 2 and not predictor.ready


def test_predictor_drops_a_lone_wild_stamp_and_keeps_integrating():
    stream = list(imu_stream(100))
    predictor = reset_after(stream[:50], 0.49)
    assert not predictor.imu(30.0, stream[50][1])  # held: a gap or a wild stamp
    for t, values in stream[50:]:
        assert predictor.imu(t, values)
    assert predictor.rejected == 1 and predictor.t == stream[-1][0]


def test_predictor_drops_its_state_at_a_gap_it_cannot_carry():
    stream = list(imu_stream(100))
    predictor = reset_after(stream[:50], 0.49)
    day = [(t + 86400.0, values) for t, values in stream[50:]]
    assert not predictor.imu(*day[0])  # held: a gap or a wild stamp
    assert predictor.imu(*day[1])  # a gap, confirmed: a day is not integrated in one step
    assert not predictor.ready and predictor.free_inertial_s() is None
    assert predictor.dropped == 1 and len(predictor.samples) == 2
    nav = strapdown.NavState.from_arrays(math.radians(59), math.radians(10), -30.0,
                                         [1.0, 0.0, 0.0], [0, 0, 0, 1])
    predictor.reset(day[1][0], nav, np.zeros(3), np.zeros(3), np.zeros(3))
    for t, values in day[2:]:
        assert predictor.imu(t, values)
    assert predictor.ready and predictor.t == day[-1][0]


def test_predictor_crosses_a_gap_as_the_filter_bridges_it():
    """A 60-s gap in steps of the IMU period holding the last sample: the filter's state.

    (In one step across it, the predictor was 9.2 m north of the filter, on a 0.02 rad/s turn.)
    """
    fusion = Fusion(NavConfig().fusion)
    fusion.initialize(0.0, strapdown.NavState.from_arrays(
        math.radians(59), math.radians(10), -30.0, [1.0, 0.5, 0.0], [0, 0, 0, 1]))
    predictor = OutputPredictor()
    stream = list(imu_stream(100))
    stream = stream[:50] + [(t + 60.0, values) for t, values in stream[50:]]
    for t, values in stream[:50]:
        fusion.imu(ImuSample(t=t, omega_ib_b=values[:3], f_ib_b=values[3:]))
        predictor.imu(t, values)
    predictor.reset(0.49, fusion.nominal.nav, np.zeros(3), np.zeros(3), np.zeros(3))
    for t, values in stream[50:]:
        fusion.imu(ImuSample(t=t, omega_ib_b=values[:3], f_ib_b=values[3:]))
        predictor.imu(t, values)
    assert fusion.gap_bridges == 1 and predictor.dropped == 0
    assert predictor.t == fusion.t == stream[-1][0]
    np.testing.assert_allclose(predictor.nav, fusion.nominal.nav, rtol=0, atol=1e-9)


def test_monitor_reports_rate_age_timeouts_and_losses():
    monitor = InputMonitor('n', {'imu': 0.5, 'fix': None, 'dvl': 2.0}, required={'imu'})
    for k in range(101):
        monitor.seen('imu', 10.0 + k * 0.01)
    monitor.loss('imu', 3)
    status = {s.name: s for s in monitor.health(11.0)}
    assert status['n: imu'].level == WARN and status['n: imu'].values['lost'] == 3
    assert abs(status['n: imu'].values['rate_hz'] - 100.0) < 1e-6
    assert status['n: fix'].level == STALE and status['n: dvl'].level == STALE
    later = {s.name: s for s in monitor.health(13.0)}
    assert later['n: imu'].level == ERROR and 'timed out' in later['n: imu'].message
    assert later['n: dvl'].level == STALE  # never seen: optional, not an error
    assert later['n: fix'].level == STALE
    monitor.seen('dvl', 13.0)
    assert {s.name: s.level for s in monitor.health(13.5)}['n: dvl'] == OK


def test_fusion_node_expects_only_the_velocity_its_switch_source_uses():
    """In auto with a good DVL the model's topic is silent by design: not a WARN."""
    from model_aided_nav.nodes.fusion_node import velocity_timeouts
    ground, water = 'aiding/ground_velocity', 'aiding/water_velocity'
    cases = {None: (5.0, None), 'dvl': (5.0, None), 'kinetic': (None, 5.0),
             'dvl+dl': (5.0, 5.0), 'none': (None, None)}
    for source, (g, w) in cases.items():
        assert velocity_timeouts(source, 5.0) == {ground: g, water: w}, source
    monitor = InputMonitor('fusion_node', velocity_timeouts('dvl', 5.0))
    for k in range(100):
        monitor.seen(ground, 0.1 * k)
    levels = {s.name: (s.level, s.message) for s in monitor.health(20.0)}
    assert levels[f'fusion_node: {water}'][0] != WARN
    assert levels[f'fusion_node: {ground}'] == (WARN, 'timed out')  # the age is a value

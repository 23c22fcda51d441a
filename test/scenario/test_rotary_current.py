"""A rotary tide through a DVL loss: the current's trend turns the current on through it.

``tactical_transit``: a tactical-grade IMU, GPS for the first 3 min only, a 0.15 m/s current
turning 60°/h, and 25 min without bottom lock on the second leg. The filter runs ``both``
(the DVL and the model fused together, so the current is measured before the loss) with the
IMU's own noise figures, once with the default random-walk current and once told the site as
a tidal atlas would: a steady stream (a random walk over 6000 h) and a rotary tide, the trend
with σ ``A ω/√2`` per component turning at the tide's ω, kept for a day. The vehicle file is
REMUS identified from the session's 30-min ``speed_steps`` (its model errors in steady flight
and in manoeuvres, the dive among them). Measured: max error in the loss 77.5 m with the
random walk, 17.3 m with the site (0.72 % of the 2.4 km; issue 26's 0.5 % is not reached),
NEES per dof 3.95 and 1.33, current RMS error 3.5 and 1.8 cm/s. With the shipped file (model
errors hand-set to 0.02 m/s, 0.1 in manoeuvres) the site gave 42.9 m, NEES 0.27: its 0.1 m/s
through the dive leaves the heading loose. Run with ``-s`` to see the numbers.
"""

import math

from identified import FIT_S
import numpy as np
import yaml

from model_aided_nav.io.bagio import BagReader
from model_aided_nav.offline.evaluation import report
from model_aided_nav.tools.cli import main

LENGTH_S = 3000.0  # the loss ends at about 2950 s: what the hour flies after it is not needed
TACTICAL = {'imu': {'gyro_arw_deg_rt_h': 0.1, 'accel_vrw_m_s_rt_h': 0.03,
                    'gyro_bias_deg_h': 0.5, 'gyro_bias_tau_s': 1800.0,
                    'accel_bias_ug': 300.0, 'accel_bias_tau_s': 1800.0}}


def no_bottom_lock(bag):
    """Return the longest stretch without bottom lock after the dive, (start, end) s."""
    with BagReader(bag) as reader:
        start_ns = reader.start_ns
        samples = [((r.t_stamp_ns - start_ns) * 1e-9, math.isfinite(r.msg.twist.twist.linear.x))
                   for r in reader.records(['dvl/twist'])]
    t = np.array([s[0] for s in samples])
    locked = np.array([s[1] for s in samples])
    first = np.argmax(locked)  # the dive's end
    edges = np.flatnonzero(np.diff(locked[first:].astype(int))) + first + 1
    stretches = [(t[a], t[b]) for a, b in zip(edges[::2], edges[1::2], strict=False)]
    return max(stretches, key=lambda s: s[1] - s[0])


def test_the_current_trend_carries_a_rotary_tide_through_a_dvl_loss(simulated, tmp_path):
    bag, scenario, _ = simulated('tactical_transit', LENGTH_S)
    trial, _, _ = simulated('speed_steps', duration_s=FIT_S)  # shared with identification's
    vehicle = tmp_path / 'remus.yaml'
    assert main(['identify', str(trial), '--out', str(vehicle)]) == 0
    loss = no_bottom_lock(bag)
    assert 24.0 <= (loss[1] - loss[0]) / 60.0 <= 26.0
    turn = scenario.current.rotation_deg_h
    omega = math.radians(turn) / 3600.0
    speed = math.hypot(scenario.current.north_m_s, scenario.current.east_m_s)
    # The rate turns with the current at |rate| = A ω: (A ω)²/2 for each component.
    site = {'current_tau_s': [2.16e7, 2.16e7, 3600.0],
            'current_rate_sigma_m_s2': speed * abs(omega) / math.sqrt(2.0),
            'current_rate_tau_s': 86400.0, 'current_rate_turn_deg_h': turn}
    results = {}
    for name, colored in (('random walk', {}), ('rotary tide', site)):
        config = tmp_path / f'{name}.yaml'
        config.write_text(yaml.safe_dump({'interfaces': {'vehicle': str(vehicle)},
                                          'fusion': {**TACTICAL, 'colored': colored}}))
        out = tmp_path / name.replace(' ', '_')
        assert main(['run', str(bag), '--config', str(config), '--aiding', 'both',
                     '--out', str(out)]) == 0
        results[name] = r = report(out, extra_windows=[('loss', *loss)])
        w = r['windows']['loss']
        print(f"\n{name}: DVL loss {loss[0]:.0f}-{loss[1]:.0f} s, max {w['max_m']:.1f} m over "
              f"{w['distance_m']:.0f} m ({100 * w['max_m'] / w['distance_m']:.2f} %), NEES per "
              f"dof {w['nees_per_dof']:.2f}, current RMS error "
              f"{100 * r['current']['rms_error_m_s']:.2f} cm/s")
    without, carried = (results[k]['windows']['loss'] for k in ('random walk', 'rotary tide'))
    assert carried['max_m'] <= 0.7 * without['max_m']
    assert 0.5 <= carried['nees_per_dof'] <= 2.0
    assert results['rotary tide']['current']['rms_error_m_s'] < \
        0.7 * results['random walk']['current']['rms_error_m_s']

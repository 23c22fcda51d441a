"""The fusion core's bookkeeping: what is applied, held, or rejected, and when."""

from dataclasses import replace
import math

import numpy as np
import pytest

from model_aided_nav.core import earth, eskf, frames, strapdown
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.fusion_config import FusionConfig
from model_aided_nav.core.mounting import Mounting
from model_aided_nav.core.types import OK, WARN, DepthSample, ImuSample, VelocitySample
from model_aided_nav.sim.vehicle6dof import STATE, imu_truth

LAT = math.radians(59.5)
DEG = math.pi / 180.0


def level_imu(t):
    """Sample a level vehicle at constant velocity: gravity only (earth rate ignored)."""
    return ImuSample(t=t, omega_ib_b=np.zeros(3), f_ib_b=np.array([0.0, 0.0, -9.82]))


def started(t0=0.0, config=None, pitch_rad=0.0):
    fusion = Fusion(config or FusionConfig())
    fusion.initialize(t0, strapdown.NavState.from_arrays(
        LAT, 0.2, -30.0, [1.5, 0.0, 0.0], frames.euler_to_quat(0.0, pitch_rad, 0.0)))
    return fusion


def test_measurements_before_start_are_stale_and_right_after_are_applied():
    fusion = Fusion(FusionConfig())
    fusion.depth(DepthSample(t=0.0, depth=30.0))
    assert fusion.stats['depth'].rejected_stale == 1
    fusion = started()
    fusion.depth(DepthSample(t=0.0, depth=30.0))
    assert fusion.stats['depth'].applied == 1
    fusion.imu(level_imu(0.0))  # the first sample at the initial stamp starts integration
    assert fusion.stats['imu'].applied == 1 and fusion.stats['imu'].rejected_stale == 0


def test_non_finite_stamps_are_invalid_for_every_sensor():
    fusion = started()
    for k in range(1, 20):
        fusion.imu(level_imu(0.01 * k))
    fusion.dvl(VelocitySample(t=float('nan'), v=np.array([1.5, 0.0, 0.0])))
    fusion.depth(DepthSample(t=float('inf'), depth=30.0))
    fusion.imu(level_imu(float('nan')))
    assert fusion.stats['dvl'].rejected_invalid == 1
    assert fusion.stats['depth'].rejected_invalid == 1
    assert fusion.stats['imu'].rejected_invalid == 1


def test_a_measurement_stamped_inside_an_imu_gap_lands_at_its_own_time():
    fusion = started()
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    # The IMU stops at 1 s; a depth sample stamped at 3 s arrives during the gap and waits.
    fusion.depth(DepthSample(t=3.0, depth=31.0, var=1e-4))
    assert fusion.pending and fusion.stats['depth'].applied == 0
    fusion.imu(level_imu(6.0))  # the IMU comes back, but this could be a wild stamp
    assert fusion.pending and fusion.t == 1.0
    fusion.imu(level_imu(6.01))  # it was not: the gap is bridged in history steps
    assert not fusion.pending and fusion.stats['depth'].applied == 1
    assert fusion.gap_bridges == 1
    step = next(s for s in fusion.history if s.measurements)
    assert abs(step.t - 3.0) < 0.011


def test_a_bridged_gap_grows_the_covariance_by_the_motion_the_held_sample_misses():
    """Over a 30-s gap the heading and velocity 1σ grow by the ``imu.gap_*`` random walks."""
    runs = {}
    for gap in (False, True):
        fusion = started()
        for k in range(1, 101):
            fusion.imu(level_imu(0.01 * k))
        end = 31.0 if gap else 1.0
        for k in range(1, 101):  # one more second, after the gap or not
            fusion.imu(level_imu(end + 0.01 * k))
        runs[gap] = np.diag(fusion.P)
    imu = FusionConfig().imu
    heading = math.sqrt(runs[True][8] - runs[False][8])
    down = math.sqrt(runs[True][5] - runs[False][5])
    north = math.sqrt(runs[True][3] - runs[False][3])
    # 30 s of bridging at 1 deg/√s and 0.1 m/s/√s (the IMU's own noise is orders smaller).
    # Level, heading and the down velocity grow by their own walk alone; the horizontal
    # velocity far more, as tilt errors turn gravity into it.
    assert abs(heading - imu.gap_attitude_rw_deg_rt_s * DEG * math.sqrt(30.0)) < 0.02 * heading
    assert abs(down - imu.gap_velocity_rw_m_s_rt_s * math.sqrt(30.0)) < 0.02 * down
    assert north > 10 * down
    # Steps outside the gap are not bridged: the noise returns to the IMU's own.
    fusion = started()
    fusion.imu(level_imu(0.01))
    fusion.imu(level_imu(2.0))
    fusion.imu(level_imu(2.01))  # confirms the gap: 0.01 to 2 s is bridged, then a step
    bridged = [round(s.t, 6) for s in fusion.history if s.bridged]
    assert len(bridged) == 199 and bridged[0] == 0.02 and bridged[-1] == 2.0
    assert not fusion.history[-1].bridged


def test_a_gap_beyond_the_bridge_drops_the_state_and_says_so():
    """A clock step of a day is not bridged (8.6 M steps): the filter starts again."""
    fusion = started()
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    fusion.depth(DepthSample(t=5.0, depth=31.0, var=1e-4))  # waits for the IMU
    fusion.imu(level_imu(86401.0))
    assert fusion.initialized  # a lone stamp a day ahead may be wild: held
    fusion.imu(level_imu(86401.01))  # confirms it
    assert not fusion.initialized and fusion.gap_restarts == 1 and fusion.gap_bridges == 0
    assert not fusion.history and not fusion.pending
    assert fusion.stats['depth'].rejected_stale == 1
    status = next(s for s in fusion.health(86401.01) if s.name == 'fusion: filter')
    assert 'after an IMU gap of 86400 s' in status.message
    assert status.values['restarts_after_gap'] == 1
    # Started again (here by hand; ``Ingest`` does it with the initializer), it navigates.
    fusion.initialize(86401.01, started().nominal.nav)
    fusion.imu(level_imu(86401.02))
    assert fusion.stats['imu'].applied == 102 and fusion.t == 86401.02


def test_a_measurement_stamped_in_a_gap_longer_than_the_history_is_stale_not_misplaced():
    fusion = started(config=replace(FusionConfig(), history_s=2.0))
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    fusion.depth(DepthSample(t=3.0, depth=31.0, var=1e-4))  # waits for the IMU
    fusion.depth(DepthSample(t=9.5, depth=31.0, var=1e-4))
    fusion.imu(level_imu(10.0))
    fusion.imu(level_imu(10.01))  # the 9-s gap is bridged; the history keeps its last 2 s
    depth = fusion.stats['depth']
    assert not fusion.pending and depth.rejected_stale == 1 and depth.applied == 1
    assert fusion.history[0].t > 3.0
    step = next(s for s in fusion.history if s.measurements)
    assert abs(step.t - 9.5) < 0.011 and len(step.measurements) == 1


def test_a_measurement_stamped_far_ahead_is_rejected_once_the_imu_moves_on():
    """A clock ahead of the IMU's is not held for a day: it counts ``rejected_ahead``.

    One stamped a little ahead waits in plain sight (``pending``) and is applied when the IMU
    gets there. The sensor's age is that of the last measurement placed.
    """
    fusion = started()
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    fusion.depth(DepthSample(t=0.95, depth=30.0, var=1e-4))
    fusion.depth(DepthSample(t=1.0 + 86400.0, depth=500.0, var=1e-4))  # a day ahead
    fusion.depth(DepthSample(t=1.0 + FusionConfig().max_ahead_s, depth=30.0, var=1e-4))
    status = next(s for s in fusion.health(fusion.t) if s.name == 'fusion: depth')
    assert status.values['pending'] == 2 and status.values['rejected_ahead'] == 0
    fusion.imu(level_imu(1.01))
    status = next(s for s in fusion.health(fusion.t) if s.name == 'fusion: depth')
    assert status.values['pending'] == 1 and status.values['rejected_ahead'] == 1
    assert status.values['applied'] == 1 and abs(status.values['age_s'] - 0.06) < 1e-9
    for k in range(102, 601):
        fusion.imu(level_imu(0.01 * k))
    status = next(s for s in fusion.health(fusion.t) if s.name == 'fusion: depth')
    assert status.values['pending'] == 0 and status.values['applied'] == 2
    assert abs(fusion.nominal.nav.h + 30.0) < 0.1


def test_measurements_stamped_in_a_long_imu_stall_are_not_taken_for_a_clock_ahead():
    """While the IMU is silent nothing moves on, so a minute's measurements wait for it."""
    fusion = started()
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    for t in (45.0, 50.0, 58.0):  # inside the last 20 s of history at the end
        fusion.depth(DepthSample(t=t, depth=31.0, var=1e-4))
    fusion.imu(level_imu(61.0))  # held: it may be a wild stamp
    fusion.imu(level_imu(61.01))  # the 60-s gap is bridged, then the depths are placed
    depth = fusion.stats['depth']
    assert depth.applied == 3 and depth.rejected_ahead == 0 and not fusion.pending


def test_a_lone_imu_stamp_far_ahead_is_dropped_and_navigation_goes_on():
    fusion = started()
    for k in range(1, 101):
        fusion.imu(level_imu(0.01 * k))
    fusion.imu(level_imu(1.0 + 86400.0))  # a corrupted header: a day ahead
    for k in range(101, 201):
        fusion.imu(level_imu(0.01 * k))
    imu = fusion.stats['imu']
    assert imu.applied == 200 and imu.rejected_stale == 0
    assert imu.rejected_invalid == 1 and imu.notes['wild_stamps'] == 1
    assert fusion.gap_bridges == 0 and abs(fusion.t - 2.0) < 1e-9


def test_rudder_inflates_the_model_error_for_the_turn_and_the_settle_time():
    """Algorithm 1: beyond 5 deg of rudder, and for 30 s after, T, γ and ξ are inflated."""
    from model_aided_nav.core.eskf import LAYOUT as L
    from model_aided_nav.core.types import ActuatorSample
    fusion = started()
    m = L.m.start
    levels, variance = {}, {}
    for k in range(1, 6001):  # 60 s
        t = 0.01 * k
        if k % 10 == 0:  # rudder at 10 Hz: 10 deg from 5 s to 10 s
            angle = math.radians(10.0) if 5.0 <= t < 10.0 else math.radians(1.0)
            fusion.actuators(ActuatorSample(t=t, values={'rudder': angle}))
        fusion.imu(level_imu(t))
        levels[k] = fusion.history[-1].inflated
        variance[k] = fusion.P[m, m]
    assert not levels[400] and levels[600] and levels[3900]  # 39 s: within 30 s of 9.9 s
    assert not levels[4100]
    # Inflated: σ 0.1 m/s, T 60 s instead of 0.05 m/s, 600 s: the surge-error variance grows
    # faster in the turn.
    assert variance[1000] - variance[500] > 5 * (variance[500] - variance[1])
    # The white noise ξ of a model measurement in the turn is the inflated one.
    before = fusion.stats['model'].applied
    fusion.water_velocity(VelocitySample(t=60.0, v=np.array([1.5, 0.0, 0.0])))
    assert fusion.stats['model'].applied == before + 1
    assert fusion.stats['actuators'].applied == 600


def test_a_speed_step_and_pitched_flight_are_manoeuvres_too():
    """Algorithm 1 beyond the rudder: speed steps and pitched flight.

    A shaft-speed step over 5 % starts the inflated noise and its settle time, one of 3 % does
    not; a pitch beyond 5 deg is a manoeuvre while it lasts.
    """
    from model_aided_nav.core.fusion_config import ModelAiding
    from model_aided_nav.core.types import ActuatorSample
    fusion = started()
    levels = {}
    for k in range(1, 4501):
        t = 0.01 * k
        if k % 10 == 0:
            shaft = 100.0 if t < 5.0 else 103.0 if t < 10.0 else 110.0
            fusion.actuators(ActuatorSample(t=t, values={'rudder': 0.0, 'shaft': shaft}))
        fusion.imu(level_imu(t))
        levels[k] = fusion.history[-1].inflated
    assert not levels[990]  # 3 % above the speed held
    assert levels[1000] and levels[3990] and not levels[4010]  # 10 %: 30 s from 10 s
    assert fusion.stats['actuators'].applied == 450

    def pitched(deg, config=None):
        g, theta = 9.82, math.radians(deg)
        fusion = started(config=config, pitch_rad=theta)
        for k in range(1, 101):
            fusion.imu(ImuSample(t=0.01 * k, omega_ib_b=np.zeros(3),
                                 f_ib_b=np.array([g * math.sin(theta), 0.0,
                                                  -g * math.cos(theta)])))
        return fusion.history[-1].inflated
    assert pitched(10.0) and pitched(-10.0) and not pitched(3.0)
    assert not pitched(10.0, FusionConfig(model=ModelAiding(pitch_threshold_deg=None)))


def test_fins_and_thruster_in_messages_of_their_own_both_reach_algorithm_1():
    """A driver may publish the fins and the thruster apart: each message's part is used.

    Through ``Ingest`` and the vehicle file's joint map (REMUS: the rudder, the stern plane
    and the propeller), a thruster-only message's 10 % speed step is a manoeuvre. A sample whose
    rudder is NaN still gives its shaft speed and counts as applied, noted, whether the NaN
    came in the sample or in the JointState (the adapter leaves the joint out and names it);
    one with nothing usable is rejected.
    """
    import msg_adapters as ad
    from model_aided_nav.core.types import ActuatorSample
    from model_aided_nav.io.fusion_inputs import Ingest
    from model_aided_nav.io.settings import NavConfig

    kit = ad.bag_kit()
    fusion = started()
    ingest = Ingest(fusion, NavConfig())

    def publish(t, **values):
        ingest.handle('actuators', ad.actuators_to_joint_state(
            kit, ActuatorSample(t=t, values=values), ingest.joints))

    levels = {}
    for k in range(1, 1001):
        t = 0.01 * k
        if k % 10 == 0:
            publish(t, rudder=0.0, stern_plane=0.0)
        if k % 10 == 5:
            publish(t, propeller=100.0 if t < 5.0 else 110.0)
        fusion.imu(level_imu(t))
        levels[k] = fusion.history[-1].inflated
    assert not levels[490] and levels[520]
    stats = fusion.stats['actuators']
    assert stats.applied == 200 and stats.rejected_invalid == 0
    fusion.actuators(ActuatorSample(t=10.05, values={'rudder': float('nan'), 'shaft': 110.0}))
    assert stats.applied == 201 and stats.notes['rudder_ignored'] == 1
    publish(9.99, rudder=0.0, stern_plane=0.0, propeller=110.0)  # before the last of each
    assert stats.applied == 201 and stats.rejected_invalid == 1
    assert stats.notes['rudder_ignored'] == 2 and stats.notes['shaft_ignored'] == 1
    publish(10.1, rudder=float('nan'), stern_plane=0.0, propeller=110.0)
    assert stats.applied == 202 and stats.notes['non_finite'] == 1


def test_in_a_manoeuvre_the_model_noise_is_no_less_than_the_floor():
    """``inflated_floor_m_s``: a manoeuvre's white noise ξ is at least the model's error there.

    A model node publishes its steady-flight error (0.1 mm/s here); doubled in a turn it would
    gate out a 3 cm/s sway error the turn makes. With a 5 cm/s floor it is taken in the turn
    (NIS (3/5)², the state being known far better), and still gated out of it.
    """
    from model_aided_nav.core.fusion_config import ColoredStates, InitialSigma, ModelAiding
    from model_aided_nav.core.types import ActuatorSample
    tight = (1e-4,) * 3

    def model_sample(floor, rudder_deg):
        fusion = started(config=FusionConfig(
            initial=InitialSigma(velocity_m_s=1e-4, tilt_deg=1e-3, heading_deg=1e-3),
            colored=ColoredStates(model_sigma_m_s=tight, current_sigma_m_s=tight),
            model=ModelAiding(inflated_model_sigma_m_s=tight, inflated_floor_m_s=floor)))
        for k in range(1, 201):
            if k % 10 == 0:
                fusion.actuators(ActuatorSample(t=0.01 * k, values={
                    'rudder': math.radians(rudder_deg)}))
            fusion.imu(level_imu(0.01 * k))
        fusion.water_velocity(VelocitySample(  # level, heading north: body axes are NED's
            t=2.0, v=fusion.nominal.nav.v_eb_n + [0.0, 0.03, 0.0], cov_v=np.eye(3) * 1e-8))
        stats = fusion.stats['model']
        return fusion.history[-1].inflated, stats.applied, stats.last_nis

    floor = (0.05, 0.05, 0.05)
    assert model_sample((0.0, 0.0, 0.0), 10.0)[:2] == (True, 0)  # the default: no floor
    inflated, applied, nis = model_sample(floor, 10.0)
    assert inflated and applied == 1 and nis == pytest.approx(0.36, rel=0.02)
    assert model_sample(floor, 0.0)[:2] == (False, 0)


@pytest.mark.parametrize('transient', [False, True])
@pytest.mark.parametrize('delayed', ['replay', 'transport'])
def test_late_measurements_use_the_noise_level_each_step_had(delayed, transient):
    """Late measurements across the turn's start and end: the result on time.

    A re-run gives it exactly; the transported correction within what the linearization
    over 0.5 s misses (measured 7e-4 of a σ in P, 3e-8 m/s in velocity). With the
    manoeuvre's error a state of its own, its onset (variance added at the turn's start) too.
    """
    from model_aided_nav.core.fusion_config import ModelAiding
    from model_aided_nav.core.types import ActuatorSample
    config = FusionConfig(model=ModelAiding(settle_s=0.2, transient=transient), delayed=delayed)
    on_time, late = started(config=config), started(config=config)
    for fusion, delay in ((on_time, 0), (late, 50)):
        pending = []
        for k in range(1, 901):
            t = 0.01 * k
            if k % 10 == 0:
                fusion.actuators(ActuatorSample(t=t, values={
                    'rudder': math.radians(10.0) if 2.0 <= t < 3.0 else 0.0}))
            fusion.imu(level_imu(t))
            if k % 90 == 0 and k <= 810:  # 0.5 s late in one run: replays span level changes
                pending.append((k + delay, VelocitySample(t=t, v=np.array([1.5, 0.0, 0.0]))))
            for due in [p for p in pending if p[0] == k]:
                fusion.water_velocity(due[1])
                pending.remove(due)
    assert late.stats['model'].applied == on_time.stats['model'].applied == 9
    if delayed == 'replay':
        np.testing.assert_allclose(late.P, on_time.P, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(late.nominal.nav, on_time.nominal.nav, rtol=0, atol=1e-12)
        return
    scale = np.sqrt(np.outer(np.diag(on_time.P), np.diag(on_time.P)))
    assert (np.abs(late.P - on_time.P) / scale).max() < 1e-2
    np.testing.assert_allclose(late.nominal.nav.v_eb_n, on_time.nominal.nav.v_eb_n, atol=1e-6)
    np.testing.assert_allclose(late.nominal.m, on_time.nominal.m, atol=1e-6)


def test_the_manoeuvres_own_error_appears_with_it_and_the_steady_error_keeps_its_memory():
    """``model.transient``: the turn's error is a state of its own beside the steady one.

    At the turn's onset its variance is the manoeuvre's σ², uncorrelated with the rest, and
    it fades with the manoeuvre's T after the settle time; the steady error keeps its σ and T
    through the turn (Algorithm 1's one state would take the turn's T there, 60 s, and lose
    what it had learnt: exp(-35/60) of it).
    """
    from model_aided_nav.core.eskf import LAYOUT as L
    from model_aided_nav.core.fusion_config import ModelAiding
    from model_aided_nav.core.types import ActuatorSample
    runs = {}
    for transient in (False, True):
        model = ModelAiding(transient=transient, inflated_model_sigma_m_s=(0.03, 0.005, 0.02))
        fusion = started(config=FusionConfig(model=model))
        fusion.nominal = fusion.nominal._replace(m=np.array([0.01, 0.002, 0.0]))
        mt, m, trace = L.mt.start, L.m.start, {}
        for k in range(1, 6001):  # 60 s; the rudder at 10 deg from 5 s to 10 s
            t = 0.01 * k
            if k % 10 == 0:
                angle = math.radians(10.0) if 5.0 <= t < 10.0 else 0.0
                fusion.actuators(ActuatorSample(t=t, values={'rudder': angle}))
            fusion.imu(level_imu(t))
            if k in (499, 501, 3500, 4500, 6000):
                trace[k] = fusion.P[mt, mt], fusion.P[m, m], fusion.P[mt, m]
        runs[transient] = fusion, trace
    fusion, trace = runs[True]
    sigma_m = FusionConfig().colored.model_sigma()[0]
    assert trace[499][0] < (0.01 * 0.03) ** 2 * 1.01  # steady flight: next to nothing
    assert trace[501][0] == pytest.approx(0.03 ** 2, rel=0.01)  # the onset: all of it
    assert trace[501][2] == pytest.approx(0.0, abs=1e-12)  # and uncorrelated
    assert trace[3500][0] == pytest.approx(0.03 ** 2, rel=0.05)  # held through the settle
    assert trace[6000][0] < 0.03 ** 2 * math.exp(-2 * 15 / 60) * 1.05  # then fading, T 60 s
    assert trace[6000][1] < sigma_m ** 2 * 1.001  # the steady error keeps its σ
    np.testing.assert_allclose(fusion.nominal.m[:2], [0.01 * math.exp(-60 / 1800),
                                                      0.002 * math.exp(-60 / 1800)], rtol=1e-6)
    single = runs[False][0]
    assert single.nominal.m[0] < 0.01 * math.exp(-30 / 60)  # Algorithm 1's one state forgot
    assert single.P[L.mt, L.mt].diagonal() == pytest.approx([1.0] * 3)  # left out: untouched


def test_the_covariance_period_changes_p_by_little_and_zero_is_every_step():
    # P over 10 s of free inertial with a DVL sample every 0.35 s: one transition matrix per
    # 0.1 s against one per IMU step; 0 reproduces a step-by-step propagation.
    runs = {}
    for period in (0.0, 0.1):
        fusion = started(config=replace(FusionConfig(), covariance_period_s=period))
        for k in range(1, 1001):
            fusion.imu(level_imu(0.01 * k))
            if k % 35 == 0:  # inside a period: P is computed at the sample's step
                fusion.dvl(VelocitySample(t=0.01 * k, v=np.array([1.5, 0.0, 0.0]),
                                          cov_v=np.eye(3) * 1e-4))
        runs[period] = fusion
        assert fusion.stats['dvl'].applied == 28
    every, blocks = runs[0.0], runs[0.1]
    scale = np.sqrt(np.outer(np.diag(every.P), np.diag(every.P)))
    assert (np.abs(blocks.P - every.P) / scale).max() < 1e-3
    # Period 0: each step is its own anchor, P is Φ P Φᵀ + Qd of that step. The default
    # (0.1 s) computes P once over the 10 steps, F at the start.
    zero = started(config=replace(FusionConfig(), covariance_period_s=0.0))
    period = started()
    process = zero.processes[(False, False)]
    P, start, f = zero.P, zero.nominal, np.array([0.0, 0.0, -9.82])
    for k in range(1, 11):
        nominal = zero.nominal
        zero.imu(level_imu(0.01 * k))
        period.imu(level_imu(0.01 * k))
        dt = 0.01 * k - 0.01 * (k - 1)
        P = eskf.predict(P, *eskf.discretize(process.F(nominal, f), process.Qc, dt))
    np.testing.assert_array_equal(zero.P, P)
    elapsed = sum(0.01 * k - 0.01 * (k - 1) for k in range(1, 11))
    np.testing.assert_array_equal(period.P, eskf.predict(
        started().P, *eskf.discretize(process.F(start, f), process.Qc, elapsed)))


def test_an_imu_faster_than_its_configured_rate_is_a_warning():
    """The IMU's rate by its stamps is reported, and a mismatch warned.

    ``imu.rate_hz`` sizes the history in samples: a 200-Hz IMU under the 100-Hz default kept
    10 s of it, silently.
    """
    for rate, level in ((100.0, 0), (200.0, 1)):
        fusion = started()
        for k in range(1, 3001):
            fusion.imu(level_imu(k / rate))
        status = next(s for s in fusion.health(fusion.t) if s.name == 'fusion: imu')
        assert abs(status.values['rate_hz'] - rate) < 1e-6 and status.level == level
    assert status.message == '200 Hz by its stamps, but imu.rate_hz is 100'
    assert len(fusion.history) == 2000 and fusion.history[-1].t - fusion.history[0].t < 10.0


def test_imu_samples_before_the_initial_time_are_held_not_integrated():
    """A log whose IMU starts before its truth: the start stays the seeded state at its time.

    Integrating the earlier samples on top of it, and setting the clock back to theirs, left
    real runs a metre and a few tenths of a second off, and two of them diverged.
    """
    fusion = started(t0=10.0)
    seeded = fusion.nominal
    for k in range(-50, 1):  # 0.5 s of samples before the start, the last one at it
        fusion.imu(level_imu(10.0 + 0.01 * k))
        assert fusion.t == 10.0 and fusion.nominal is seeded
    assert fusion.stats['imu'].notes['before_start'] == 50
    assert fusion.stats['imu'].applied == 1  # the one at the initial time
    fusion.imu(level_imu(10.01))
    assert fusion.t == 10.01
    np.testing.assert_allclose(fusion.nominal.nav.vn, 1.5, atol=1e-6)


def test_the_initial_bias_sigma_is_its_own_or_the_drift_s():
    default = FusionConfig().initial_covariance()
    L = eskf.LAYOUT
    assert default[L.bg, L.bg][0, 0] == (0.005 * DEG / 3600.0) ** 2
    imu = replace(FusionConfig().imu, gyro_bias_initial_deg_h=(15.0, 15.0, 15.0),
                  accel_bias_initial_ug=(15000.0, 15000.0, 15000.0))
    P = replace(FusionConfig(), imu=imu).initial_covariance()
    np.testing.assert_allclose(np.sqrt(np.diag(P[L.bg, L.bg])), 15.0 * DEG / 3600.0)
    np.testing.assert_allclose(np.sqrt(np.diag(P[L.ba, L.ba])), 15.0 * 9.80665e-3)
    # The drift (the Gauss-Markov σ of the process noise) stays the configured one.
    assert replace(FusionConfig(), imu=imu).process_noise().gyro_bias_sigma[0] == \
        FusionConfig().process_noise().gyro_bias_sigma[0]


def test_derived_rates_get_the_earth_rate_back():
    """An AHRS's rate w.r.t. n, earth_rate false: at rest the attitude stays put."""
    imu = replace(FusionConfig().imu, earth_rate=False, rate_hz=2.0, gap_s=1.5)
    fusion = Fusion(replace(FusionConfig(), imu=imu))
    fusion.initialize(0.0, strapdown.NavState.from_arrays(
        LAT, 0.2, -30.0, [0.0, 0.0, 0.0], frames.euler_to_quat(0.0, 0.0, 0.7)))
    gravity = fusion.nominal.nav.R_n_b.T @ np.array([0.0, 0.0, -9.8185])
    for k in range(0, 7200):  # an hour at 2 Hz, the attitude's rate zero
        fusion.imu(ImuSample(t=0.5 * k, omega_ib_b=np.zeros(3), f_ib_b=gravity))
    roll, pitch, yaw = frames.quat_to_euler(fusion.nominal.nav.q_n_b)
    assert abs(yaw - 0.7) < 1e-6 and abs(roll) < 1e-6 and abs(pitch) < 1e-6


def test_a_measurement_between_slow_imu_samples_is_predicted_at_its_stamp():
    """At 2 Hz a depth 0.4 s after its IMU step would be 4 cm off at 0.1 m/s of descent."""
    imu = replace(FusionConfig().imu, rate_hz=2.0, gap_s=1.5)
    config = replace(FusionConfig(), imu=imu)
    P = config.initial_covariance()
    P[eskf.LAYOUT.p, eskf.LAYOUT.p] = np.eye(3) * 1e-4  # known to 1 cm
    fusion = Fusion(config)
    fusion.initialize(0.0, strapdown.NavState.from_arrays(
        LAT, 0.2, -30.0, [1.5, 0.0, 0.1], frames.euler_to_quat(0.0, 0.0, 0.0)), P)
    for k in range(0, 5):
        fusion.imu(level_imu(0.5 * k))
    depth = 30.0 + 0.1 * 1.9 - fusion.mounts['depth'].r_b[2]  # the port's depth at 1.9 s
    fusion.depth(DepthSample(t=1.9, depth=depth, var=1e-6))
    assert fusion.stats['depth'].applied == 1
    assert abs(fusion.stats['depth'].last_nis) < 0.1


def test_a_late_measurement_that_knows_far_more_than_the_filter_re_runs_the_history():
    """A fix 1.5 s late, 1 m σ, on a filter 30 m unsure: the history is re-run.

    Too far for one linearization: ``transport`` re-runs the history as ``replay`` does, the
    depth samples between taken again from the corrected state, and gives the same estimate.
    """
    from model_aided_nav.core.fusion_config import InitialSigma
    from model_aided_nav.core.types import FixSample
    runs = {}
    for delayed in ('replay', 'transport'):
        fusion = started(config=FusionConfig(initial=InitialSigma(position_m=30.0),
                                              delayed=delayed))
        for k in range(1, 301):
            fusion.imu(level_imu(0.01 * k))
            if k % 20 == 0:
                fusion.depth(DepthSample(t=0.01 * k, depth=30.0, var=1e-2))
            if k == 250:  # stamped at 1 s, 10 m north of the estimate
                fusion.fix(FixSample(t=1.0, lat=LAT + 10.0 / 6.36e6, lon=0.2, h=-30.0,
                                     cov_ned=np.eye(3)))
        assert fusion.stats['fix'].applied == 1
        runs[delayed] = fusion
    replayed, transported = runs['replay'], runs['transport']
    np.testing.assert_allclose(transported.nominal.nav, replayed.nominal.nav, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(transported.P, replayed.P, rtol=1e-9, atol=1e-15)


def test_unusable_imu_samples_and_a_gap_warn_and_are_logged_once_per_episode():
    """100 NaN samples among good ones left ``fusion: imu`` OK and logged nothing."""
    import msg_adapters as ad
    from model_aided_nav.io.fusion_inputs import Ingest
    from model_aided_nav.io.settings import NavConfig

    kit = ad.bag_kit()
    fusion = started()
    ingest = Ingest(fusion, NavConfig())

    def imu(t, nan=False):
        msg = ad.imu_to_msg(kit, level_imu(t), 'imu')
        if nan:
            msg.angular_velocity.x = float('nan')
        ingest.handle('imu', msg)

    def status(now):
        return next(s for s in fusion.health(now) if s.name == 'fusion: imu')

    def imu_events():
        return [(round(t, 2), level) for t, sensor, level, _ in fusion.events if sensor == 'imu']

    for k in range(1, 301):  # every other sample NaN from 1 s to 3 s
        imu(0.01 * k, nan=k > 100 and k % 2 == 1)
    assert fusion.stats['imu'].rejected_invalid == 100
    assert status(3.0).level == WARN and 'unusable message' in status(3.0).message
    assert imu_events() == [(1.0, WARN)]  # once for the episode, at the filter's time
    for k in range(301, 1400):
        imu(0.01 * k)
    assert status(fusion.t).level == OK
    imu(15.99)  # a 2-s gap, bridged (the next sample confirms that the clock moved on)
    imu(16.0)
    assert status(fusion.t).level == WARN and '2.0-s gap, bridged' in status(fusion.t).message
    assert imu_events()[1:] == [(13.99, WARN)]  # where the gap began
    for k in range(1, 1100):
        imu(16.0 + 0.01 * k)
    assert status(fusion.t).level == OK and len(imu_events()) == 2


def test_a_straight_line_does_not_separate_current_and_model_error_and_a_turn_does():
    """The model's water velocity measures ``c + R m`` (eq. 14), the DVL ``v``.

    On a straight line only the sum of the current and the model's error along each axis is
    seen: the covariance must say the two are not told apart (strongly anti-correlated, each
    known only as well as the priors split the sum), not claim to know either. A turn (90°,
    then 10 min east) separates them. Measured: correlation -0.89 with the current's 1σ at
    1.9 cm/s after 10 min north; 0.01 and 1.0 cm/s after the turn and 10 min east.
    """
    rate, speed = 20.0, 1.5
    base = FusionConfig()
    fusion = started(config=replace(base, imu=replace(base.imu, rate_hz=rate),
                                    dvl=replace(base.dvl, mounting=Mounting())))
    x = np.zeros(STATE.SIZE)  # the truth: level, at constant speed, no current
    x[0], x[STATE.LAT], x[STATE.LON], x[STATE.H] = speed, LAT, 0.2, -30.0
    state = {'t': 0.0, 'yaw': 0.0}
    c, m = eskf.LAYOUT.c.start, eskf.LAYOUT.m.start  # north current, surge error

    def fly(seconds, yaw_rate):
        x[5] = yaw_rate
        for k in range(int(round(seconds * rate))):
            x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, state['yaw'])
            omega, f = imu_truth(x, np.zeros(6))
            t = state['t']
            fusion.imu(ImuSample(t=t, omega_ib_b=omega, f_ib_b=f))
            if k % int(rate) == 0:
                fusion.dvl(VelocitySample(t=t, v=np.array([speed, 0.0, 0.0])))
                fusion.water_velocity(VelocitySample(
                    t=t, v=np.array([speed, 0.0, 0.0]), cov_v=np.diag([1e-3, 1e-3, 1e-2])))
                fusion.depth(DepthSample(t=t, depth=30.0))
            R_N, R_E = earth.radii_of_curvature(x[STATE.LAT])
            x[STATE.LAT] += speed * math.cos(state['yaw']) / (rate * (R_N + x[STATE.H]))
            x[STATE.LON] += speed * math.sin(state['yaw']) / (
                rate * (R_E + x[STATE.H]) * math.cos(x[STATE.LAT]))
            state['t'], state['yaw'] = t + 1.0 / rate, state['yaw'] + yaw_rate / rate

    def separation():
        P = fusion.P
        return P[c, m] / math.sqrt(P[c, c] * P[m, m]), math.sqrt(P[c, c])

    fly(600.0, 0.0)  # north
    along, sigma_along = separation()
    fly(30.0, 3.0 * DEG)
    fly(600.0, 0.0)  # east
    turned, sigma_turned = separation()
    assert fusion.stats['model'].applied == fusion.stats['dvl'].applied == 1230
    print(f'\ncorrelation of north current and surge error: {along:.3f} after 10 min north '
          f'(current 1σ {100 * sigma_along:.2f} cm/s), {turned:.3f} after a turn and 10 min '
          f'east ({100 * sigma_turned:.2f} cm/s)')
    # Along the line the sum is known; each part only as well as the priors split it.
    prior_c, prior_m = base.colored.current_sigma_m_s[0], base.colored.model_sigma()[0]
    split = prior_c * prior_m / math.hypot(prior_c, prior_m)
    assert along < -0.8 and sigma_along > 0.8 * split
    assert abs(turned) < 0.5 and sigma_turned < 0.6 * sigma_along


@pytest.mark.parametrize('sensor', ['water_velocity', 'dvl'])
def test_a_filter_started_at_rest_does_not_take_the_speed_for_a_heading(sensor):
    """The first velocity of a filter started at zero velocity is the vehicle's speed.

    Predicted at rest, that sample's Jacobian has no heading term: linearized there, the update
    claimed to know the cross component of the velocity whatever the heading, and the next
    sample turned that into a heading known to 0.02° (from 2°, with no compass; measured on
    the REMUS survey, where the heading then stayed 0.45° off with a 1σ of 0.014°). Iterated
    at the corrected state, the update leaves the heading as unknown as it was.
    """
    rate, speed, yaw_error = 20.0, 1.5, 1.0 * DEG
    base = FusionConfig()
    fusion = Fusion(replace(base, imu=replace(base.imu, rate_hz=rate),
                            dvl=replace(base.dvl, mounting=Mounting())))
    P = fusion.config.initial_covariance()
    P[eskf.LAYOUT.v, eskf.LAYOUT.v] = np.eye(3) * 2.0 ** 2  # the initializer's, with no DVL
    fusion.initialize(0.0, strapdown.NavState.from_arrays(
        LAT, 0.2, -30.0, np.zeros(3), frames.euler_to_quat(0.0, 0.0, -yaw_error)), P)
    sigma_0 = math.sqrt(P[8, 8])
    x = np.zeros(STATE.SIZE)  # the truth: north at 1.5 m/s, level, no current
    x[0], x[STATE.LAT], x[STATE.LON], x[STATE.H] = speed, LAT, 0.2, -30.0
    x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, 0.0)
    omega, f = imu_truth(x, np.zeros(6))
    measure = getattr(fusion, sensor)
    for k in range(int(30 * rate)):
        t = k / rate
        fusion.imu(ImuSample(t=t, omega_ib_b=omega, f_ib_b=f))
        if k % int(rate) == 0:
            measure(VelocitySample(t=t, v=np.array([speed, 0.0, 0.0]),
                                   cov_v=np.diag([3e-3, 3e-4, 0.07]) ** 2))
    error = frames.rotmat_to_euler(frames.quat_to_rotmat(fusion.nominal.nav.q_n_b))[2]
    sigma = math.sqrt(fusion.P[8, 8])
    assert fusion.stats[sensor if sensor == 'dvl' else 'model'].applied == 30
    assert sigma > 0.5 * sigma_0, f'heading 1σ {sigma / DEG:.3f}° from a velocity alone'
    assert abs(error + yaw_error) < 3.0 * sigma


@pytest.mark.parametrize('tide_deg_h, turn_deg_h', [(60.0, 60.0), (-29.0, -29.0), (60.0, 0.0)])
def test_the_current_trend_turns_with_a_rotary_tide(tide_deg_h, turn_deg_h):
    """Set on a rotary tide's current and rate, the nominal current follows the tide's circle.

    The tide, speed A turning at Ω, has the rate A Ω at right angles to it. With nothing
    measured the filter's nominal current carries on from there: on the circle when the trend
    turns with the tide (60°/h clockwise, or M2's 29°/h anticlockwise), along the tangent
    when it does not turn.
    """
    A, omega = 0.15, tide_deg_h * DEG / 3600.0
    base = FusionConfig()
    colored = replace(base.colored, current_tau_s=(2.16e7, 2.16e7, 3600.0),
                      current_rate_sigma_m_s2=A * abs(omega), current_rate_tau_s=math.inf,
                      current_rate_turn_deg_h=turn_deg_h)
    rate = 2.0
    fusion = started(config=replace(base, imu=replace(base.imu, rate_hz=rate), colored=colored))
    fusion.nominal = fusion.nominal._replace(c=np.array([A, 0.0, 0.0]),
                                             cr=np.array([0.0, A * omega]))
    seconds = 1800.0
    for k in range(int(seconds * rate) + 1):
        fusion.imu(level_imu(k / rate))
    if turn_deg_h:
        expected = A * np.array([math.cos(omega * seconds), math.sin(omega * seconds)])
    else:
        expected = A * np.array([1.0, omega * seconds])
    np.testing.assert_allclose(fusion.nominal.c[:2], expected, atol=1e-3 * A)
    np.testing.assert_allclose(np.hypot(*fusion.nominal.cr), A * abs(omega), rtol=1e-6)

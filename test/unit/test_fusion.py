"""The fusion core's bookkeeping: what is applied, held, or rejected, and when."""

import math

import numpy as np

from model_aided_nav.core import frames, strapdown
from model_aided_nav.core.fusion import Fusion, FusionConfig
from model_aided_nav.core.types import DepthSample, ImuSample, VelocitySample

LAT = math.radians(59.5)


def level_imu(t):
    """Sample a level vehicle at constant velocity: gravity only (earth rate ignored)."""
    return ImuSample(t=t, omega_ib_b=np.zeros(3), f_ib_b=np.array([0.0, 0.0, -9.82]))


def started(t0=0.0):
    fusion = Fusion(FusionConfig())
    fusion.initialize(t0, strapdown.NavState.from_arrays(
        LAT, 0.2, -30.0, [1.5, 0.0, 0.0], frames.euler_to_quat(0.0, 0.0, 0.0)))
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
    fusion.imu(level_imu(6.0))  # the IMU comes back: the gap is bridged in history steps
    assert not fusion.pending and fusion.stats['depth'].applied == 1
    assert fusion.gap_bridges == 1
    step = next(s for s in fusion.history if s.measurements)
    assert abs(step.t - 3.0) < 0.011

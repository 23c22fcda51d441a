"""Start-up: leveling, gyrocompassing at rest, parameters, and what it waits for."""

from dataclasses import replace
import math

import numpy as np
import pytest

from model_aided_nav.core import earth, frames
from model_aided_nav.core.config import ConfigError, from_mapping
from model_aided_nav.core.eskf import LAYOUT as L
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.fusion_config import FusionConfig
from model_aided_nav.core.initialization import InitConfig, Initializer
from model_aided_nav.core.types import FixSample, ImuSample, OrientationSample

DEG = math.pi / 180.0
LAT, LON = 59.48 * DEG, 10.47 * DEG
RATE = 100.0


def at_rest(seconds, roll, pitch, yaw, rng, t0=0.0, turn_at=None):
    """Navigation-grade IMU samples of a vehicle at rest (earth rate and gravity only).

    ARW 0.003 deg/sqrt(h), VRW 0.001 m/s/sqrt(h), gyro bias 0.005 deg/h (REFERENCE.md);
    ``turn_at`` adds a 2 deg/s yaw rate for one second there.
    """
    R_b_n = frames.euler_to_rotmat(roll, pitch, yaw).T
    w_b = R_b_n @ earth.earth_rate_n(LAT)
    f_b = -R_b_n @ np.array([0.0, 0.0, earth.normal_gravity(LAT, 0.0)])
    bias = rng.normal(0.0, 0.005 * DEG / 3600.0, 3)
    arw, vrw = 0.003 * DEG / 60.0 * math.sqrt(RATE), 0.001 / 60.0 * math.sqrt(RATE)
    for k in range(int(seconds * RATE)):
        t = t0 + k / RATE
        w = w_b + bias + rng.normal(0.0, arw, 3)
        if turn_at is not None and turn_at <= t < turn_at + 1.0:
            w = w + np.array([0.0, 0.0, 2.0 * DEG])
        yield ImuSample(t=t, omega_ib_b=w, f_ib_b=f_b + rng.normal(0.0, vrw, 3))


def run(config, samples, fix=None, compass=None):
    fusion = Fusion(FusionConfig())
    initializer = Initializer(fusion, config)
    if fix is not None:
        initializer.measurement('fix', fix)
    if compass is not None:
        initializer.measurement('heading', compass)
    for sample in samples:
        if initializer.imu(sample):
            return fusion, initializer
    return fusion, initializer


GYROCOMPASS = InitConfig(position='parameter', position_deg_m=(59.48, 10.47, 0.0),
                         heading='gyrocompass', gyrocompass_s=120.0)


@pytest.mark.parametrize('yaw_deg', [37.0, 200.0, -95.0])
def test_gyrocompassing_finds_north_at_rest(yaw_deg):
    rng = np.random.default_rng(int(yaw_deg) % 97)
    fusion, _ = run(GYROCOMPASS, at_rest(130.0, 1.0 * DEG, -2.0 * DEG, yaw_deg * DEG, rng))
    assert fusion.initialized
    roll, pitch, yaw = frames.quat_to_euler(fusion.nominal.nav.q_n_b)
    error = (yaw - yaw_deg * DEG + math.pi) % (2 * math.pi) - math.pi
    sigma = math.sqrt(fusion.P[L.att.stop - 1, L.att.stop - 1])
    # Bias 0.005 deg/h and 120 s of ARW: about 0.13 deg at 59.5 N.
    assert 0.05 * DEG < sigma < 0.3 * DEG
    assert abs(error) < 4 * sigma, (math.degrees(error), math.degrees(sigma))
    assert abs(roll - 1.0 * DEG) < 0.01 * DEG and abs(pitch + 2.0 * DEG) < 0.01 * DEG
    assert np.allclose(fusion.nominal.nav.v_eb_n, 0.0)


def test_motion_spoils_the_gyrocompass_window_and_says_so():
    rng = np.random.default_rng(5)
    fusion, initializer = run(GYROCOMPASS, at_rest(150.0, 0.0, 0.0, 0.3, rng, turn_at=20.0))
    assert not fusion.initialized and initializer.restarts == 1
    assert 'at rest' in fusion.waiting and 'moved 1x' in fusion.waiting


def test_parameters_alone_start_the_filter():
    config = InitConfig(position='parameter', position_deg_m=(59.48, 10.47, -20.0),
                        heading='parameter', heading_deg=120.0, heading_sigma_deg=3.0)
    fusion, _ = run(config, at_rest(2.0, 0.0, 0.0, 120.0 * DEG, np.random.default_rng(1)))
    nav = fusion.nominal.nav
    assert abs(nav.lat - LAT) < 1e-12 and nav.h == -20.0
    assert abs(frames.quat_to_euler(nav.q_n_b)[2] - 120.0 * DEG) < 1e-12
    assert math.isclose(fusion.P[L.att.stop - 1, L.att.stop - 1], (3.0 * DEG) ** 2)
    assert math.isclose(fusion.P[0, 0], 10.0 ** 2)


def test_sensors_start_waits_for_a_fix_and_a_heading():
    rng = np.random.default_rng(2)
    fusion, _ = run(InitConfig(), at_rest(2.0, 0.0, 0.0, 0.5, rng))
    assert not fusion.initialized
    assert fusion.waiting == 'waiting for a fix, a compass heading'
    fix = FixSample(t=0.5, lat=LAT, lon=LON, h=0.0, cov_ned=np.eye(3) * 4.0)
    compass = OrientationSample(t=0.5, q_n_b=frames.euler_to_quat(0.0, 0.0, 0.5))
    fusion, _ = run(InitConfig(), at_rest(2.0, 0.0, 0.0, 0.5, rng), fix=fix, compass=compass)
    assert fusion.initialized and fusion.waiting == ''


def test_a_fix_stamped_far_ahead_of_the_imu_is_not_started_from():
    """A fix from a clock 30 s ahead was carried back 30 s along the velocity; now it waits."""
    rng = np.random.default_rng(3)
    compass = OrientationSample(t=0.5, q_n_b=frames.euler_to_quat(0.0, 0.0, 0.5))
    ahead = FixSample(t=30.5, lat=LAT, lon=LON, h=0.0, cov_ned=np.eye(3) * 4.0)
    fusion, initializer = run(InitConfig(), at_rest(2.0, 0.0, 0.0, 0.5, rng), fix=ahead,
                              compass=compass)
    assert not fusion.initialized and initializer.fixes_ahead == 1
    assert fusion.waiting == 'waiting for a fix (1 stamped more than 5 s ahead of the IMU)'
    initializer.measurement('fix', replace(ahead, t=2.5))  # a little ahead: the IMU lags
    initializer.imu(ImuSample(t=2.0, omega_ib_b=np.zeros(3), f_ib_b=np.array([0, 0, -9.8])))
    assert fusion.initialized


def test_a_parameter_start_without_its_values_fails_at_load():
    with pytest.raises(ConfigError, match='position_deg_m'):
        from_mapping(InitConfig, {'position': 'parameter'}, 'init')
    with pytest.raises(ConfigError, match='heading_deg'):
        from_mapping(InitConfig, {'heading': 'parameter'}, 'init')

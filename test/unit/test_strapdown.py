"""core.strapdown against closed-form cases and the simulator's noise-free IMU."""

import functools
import math

import numpy as np
import pytest

from model_aided_nav.core import earth, frames, strapdown
from model_aided_nav.io.resources import find
from model_aided_nav.sim.mission import Autopilot, AutopilotConfig
from model_aided_nav.sim.vehicle6dof import STATE, Remus6Dof, imu_truth, load_vehicle, rk4_step


def at_rest_imu(lat, h, yaw=0.3):
    """Return what a perfect IMU at rest senses: earth rate and the reaction to gravity."""
    R_n_b = frames.euler_to_rotmat(0.02, -0.01, yaw)
    omega = R_n_b.T @ earth.earth_rate_n(lat)
    f = -R_n_b.T @ earth.gravity_n(lat, h)
    return tuple(omega) + tuple(f), frames.rotmat_to_quat(R_n_b)


def run(state, sample, seconds, dt):
    history = [state]
    for _ in range(int(round(seconds / dt))):
        state = strapdown.step(state, sample, sample, sample, dt)
        history.append(state)
    return history


def test_scalar_and_vector_earth_paths_agree():
    lat, h = np.array([0.0, 1.0, -1.5]), np.array([0.0, -3000.0, 500.0])
    vector = earth.normal_gravity(lat, h), *earth.radii_of_curvature(lat)
    for i in range(3):
        scalar = earth.normal_gravity(float(lat[i]), float(h[i])), *earth.radii_of_curvature(
            float(lat[i]))
        assert isinstance(scalar[0], float)
        np.testing.assert_allclose(scalar, [v[i] for v in vector], rtol=1e-15)


def test_the_derivative_uses_the_earth_model_to_the_last_bit():
    # strapdown.derivative inlines the radii and normal gravity (IMU-rate hot path).
    for lat, h in ((0.0, 0.0), (1.0382, -35.0), (-1.2, 812.5)):
        R_N, R_E = earth.radii_of_curvature(lat)
        at_rest = strapdown.derivative((lat, 0.3, h, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
                                       (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        assert at_rest[5] == earth.normal_gravity(lat, h)
        moving = strapdown.derivative((lat, 0.3, h, 1.5, -0.7, 0.1, 0.0, 0.0, 0.0, 1.0),
                                      (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        assert moving[0] == 1.5 / (R_N + h)
        assert moving[1] == -0.7 / ((R_E + h) * math.cos(lat))


def test_stationary_imu_stays_put():
    lat, h = math.radians(59.5), -30.0
    sample, q = at_rest_imu(lat, h)
    s0 = strapdown.NavState.from_arrays(lat, 0.2, h, np.zeros(3), q)
    s = run(s0, sample, 3600.0, 0.1)[-1]
    drift = earth.geodetic_to_ned(s.lat, s.lon, s.h, earth.Datum(lat, 0.2, h))
    assert np.all(np.abs(drift) < 1e-4)
    assert np.all(np.abs(s.v_eb_n) < 1e-7)
    np.testing.assert_allclose(s.q_n_b, q, atol=1e-10)


def test_schuler_period():
    lat, h = math.radians(45.0), 0.0
    sample, q = at_rest_imu(lat, h)
    # A 0.1 m/s north velocity error; the vertical channel is held (its own instability is not
    # under test) by resetting height and vertical velocity each step.
    s = strapdown.NavState.from_arrays(lat, 0.0, h, [0.1, 0.0, 0.0], q)
    vn = []
    dt = 0.5
    for _ in range(int(3 * 3600 / dt)):
        s = strapdown.step(s, sample, sample, sample, dt)._replace(h=h, vd=0.0)
        vn.append(s.vn)
    vn = np.array(vn)
    crossings = np.flatnonzero(np.diff(np.sign(vn)) > 0) * dt
    period = np.diff(crossings).mean()
    R_N, R_E = earth.radii_of_curvature(lat)
    expected = 2 * math.pi * math.sqrt(math.sqrt(R_N * R_E) / earth.normal_gravity(lat))
    assert period / 60.0 == pytest.approx(84.4, rel=0.01)
    assert period == pytest.approx(expected, rel=0.005)


def test_earth_rate_is_removed_at_any_heading():
    lat = math.radians(-33.0)
    for yaw in (0.0, 1.0, 2.5):
        sample, q = at_rest_imu(lat, 0.0, yaw)
        s = run(strapdown.NavState.from_arrays(lat, 0.0, 0.0, np.zeros(3), q), sample, 600.0,
                0.1)[-1]
        angle = frames.quat_to_rotvec(frames.quat_multiply(s.q_n_b, frames.quat_conjugate(q)))
        assert np.linalg.norm(angle) < 1e-9


@functools.cache
def vehicle_turn(seconds):
    """Fly a REMUS 100 into a steady 15° rudder turn; return 100-Hz IMU samples and truth.

    Flown once for every test: a lower rate takes every n-th sample of it.
    """
    vehicle = Remus6Dof(load_vehicle(find('config/vehicles', 'remus100'),
                                     {'rigid_body': {'buoyancy_n': 299.0}}))

    def still(x, v_n):
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    x = np.zeros(STATE.SIZE)
    x[0], x[STATE.LAT], x[STATE.H] = 1.5, math.radians(59.5), -30.0
    x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, 0.0)
    x[STATE.PROP] = 157.08
    pilot = Autopilot(AutopilotConfig())
    dt = 0.01
    samples, truth = [], []
    command = (0.0, 0.0, 157.08)
    for k in range(int(seconds / dt) + 1):
        if k % 10 == 0:
            _, pitch, yaw = frames.quat_to_euler(x[STATE.Q])
            stern = pilot.command(0.1, yaw, 30.0, 1.5, yaw, pitch, -x[STATE.H], x[5], x[4])[1]
            command = (math.radians(-15.0), stern, 157.08)

        def f(s, command=command):
            return vehicle.derivative(s, command, still)
        k1 = f(x)
        omega, acc = imu_truth(x, k1[STATE.NU])
        samples.append(tuple(omega) + tuple(acc))
        truth.append(x.copy())
        x, _ = rk4_step(f, x, dt, k1)
        x[STATE.Q] /= np.linalg.norm(x[STATE.Q])
    return samples, truth


@pytest.mark.parametrize('rate_hz, bound_m', [(100, 0.005), (50, 0.005)])
def test_continuous_turning_loses_no_accuracy(rate_hz, bound_m):
    """Ten minutes of steady circling (about 25 turns) with a noise-free IMU.

    Integration starts a minute into the turn: the test's rudder steps 15° in 0.1 s, which no
    scheme working on samples (rather than increments) resolves.
    """
    samples, truth = vehicle_turn(660.0)
    # The same flight sampled at the rate: every sample of it at 100 Hz, every other at 50.
    samples, truth = samples[::100 // rate_hz], truth[::100 // rate_hz]
    start = 60 * rate_hz
    samples, truth = samples[start:], truth[start:]
    x0 = truth[0]
    R_n_b = frames.quat_to_rotmat(x0[STATE.Q])
    s = strapdown.NavState.from_arrays(x0[STATE.LAT], x0[STATE.LON], x0[STATE.H],
                                       R_n_b @ x0[STATE.V], x0[STATE.Q])
    dt = 1.0 / rate_hz
    previous = None
    errors = []
    datum = earth.Datum(x0[STATE.LAT], x0[STATE.LON], 0.0)
    for k in range(len(samples) - 1):
        a, b = samples[k], samples[k + 1]
        s = strapdown.step(s, a, strapdown.midpoint(previous, a, b), b, dt)
        previous = a
        t = truth[k + 1]
        errors.append(earth.geodetic_to_ned(s.lat, s.lon, s.h, datum)
                      - earth.geodetic_to_ned(t[STATE.LAT], t[STATE.LON], t[STATE.H], datum))
    horizontal = np.hypot(*np.array(errors)[:, :2].T)
    print(f'{rate_hz} Hz IMU, 10 min turning: max horizontal error {horizontal.max():.4f} m')
    assert horizontal.max() < bound_m

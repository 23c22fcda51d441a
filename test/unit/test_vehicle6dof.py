"""Physics checks of the simulator's 6-DOF truth model."""

import math

import numpy as np
import pytest

from model_aided_nav.core import frames
from model_aided_nav.io.resources import find
from model_aided_nav.sim.mission import Autopilot, AutopilotConfig
from model_aided_nav.sim.vehicle6dof import HYDRO_COEFFICIENTS, STATE, Remus6Dof, \
    load_vehicle, rk4_step



def still_water(x, v_n):
    return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)


REMUS = find('config/vehicles', 'remus100')


def neutral(**hydro):
    """REMUS 100 with weight = buoyancy (no climb), optionally other coefficients."""
    overrides = {'rigid_body': {'buoyancy_n': 299.0}}
    if hydro:
        overrides['hydrodynamics'] = hydro
    return Remus6Dof(load_vehicle(REMUS, overrides))


def state(nu=(0.0,) * 6, prop=0.0, yaw=0.0):
    x = np.zeros(STATE.SIZE)
    x[STATE.NU] = nu
    x[STATE.LAT], x[STATE.H] = math.radians(59.5), -30.0
    x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, yaw)
    x[STATE.PROP] = prop
    return x


def fly(vehicle, x, command, seconds, dt=0.01, current=still_water, record=None):
    for _ in range(int(round(seconds / dt))):
        x, _ = rk4_step(lambda s: vehicle.derivative(s, command, current), x, dt)
        x[STATE.Q] /= np.linalg.norm(x[STATE.Q])
        if record is not None:
            record.append(x.copy())
    return x


def ideal_fluid(flip=None):
    """Keep added mass and its Kirchhoff Coriolis terms only: no damping, lift, fins, thrust."""
    h = dict.fromkeys(HYDRO_COEFFICIENTS, 0.0)
    base = load_vehicle(REMUS).hydrodynamics
    for name in ('X_udot', 'Y_vdot', 'Y_rdot', 'Z_wdot', 'Z_qdot', 'K_pdot', 'M_wdot', 'M_qdot',
                 'N_vdot', 'N_rdot'):
        h[name] = base[name]
    Xu, Yv, Yr, Zw, Zq = h['X_udot'], h['Y_vdot'], h['Y_rdot'], h['Z_wdot'], h['Z_qdot']
    Kp, Mw, Mq, Nv, Nr = h['K_pdot'], h['M_wdot'], h['M_qdot'], h['N_vdot'], h['N_rdot']
    # C_A(ν)ν of Fossen (2011) eq. 6.43 written in Prestero's cross-term coefficients.
    h.update(X_vr=-Yv, X_rr=-Yr, X_wq=Zw, X_qq=Zq, Y_wp=-Zw, Y_pq=-Zq, Y_ur=Xu, Z_uq=-Xu,
             Z_vp=Yv, Z_rp=Yr, M_uw=Xu - Zw, M_uq=-Zq, M_vp=-Nv, M_rp=Kp - Nr, N_uv=Yv - Xu,
             N_ur=Yr, N_wp=Mw, N_pq=Mq - Kp)
    if flip:
        h[flip] = -h[flip]
    vehicle = Remus6Dof(load_vehicle(REMUS, {
        'hydrodynamics': h, 'rigid_body': {'buoyancy_n': 299.0, 'weight_n': 299.0},
        'propeller': {'thrust_coefficient': 0.0, 'roll_torque_coefficient': 0.0}}))
    return vehicle


def kinetic_energy(vehicle, x):
    nu = x[STATE.NU]
    return 0.5 * nu @ np.linalg.inv(vehicle.M_inv) @ nu


def energy_drift(vehicle):
    x = state(nu=(1.0, 0.3, -0.2, 0.4, -0.3, 0.5))
    # No restoring moment either: gravity and buoyancy act at one point.
    vehicle.cg = (0.0, 0.0, 0.0)
    e0 = kinetic_energy(vehicle, x)
    x = fly(vehicle, x, (0.0, 0.0, 0.0), 20.0, dt=0.005)
    return abs(kinetic_energy(vehicle, x) - e0) / e0


def test_rigid_body_and_added_mass_coriolis_conserve_energy():
    assert energy_drift(ideal_fluid()) < 1e-8


@pytest.mark.parametrize('coefficient', ['X_vr', 'Z_uq', 'M_uw', 'N_pq'])
def test_energy_check_catches_a_wrong_sign(coefficient):
    assert energy_drift(ideal_fluid(flip=coefficient)) > 1e-3


def test_steady_surge_is_the_thrust_drag_balance():
    # Open loop the model is (like REMUS) not directionally stable: the propeller torque rolls
    # it and a turn develops. Straight flight needs the heading and depth loops, as at sea.
    vehicle = neutral()
    omega = 120.0
    pilot = Autopilot(AutopilotConfig())
    x = state(nu=(1.0, 0, 0, 0, 0, 0), prop=omega)
    for _ in range(3000):
        roll, pitch, yaw = frames.quat_to_euler(x[STATE.Q])
        rudder, stern, _ = pilot.command(0.1, 0.0, 30.0, 1.0, yaw, pitch, -x[STATE.H], x[5],
                                         x[4])
        x = fly(vehicle, x, (rudder, stern, omega), 0.1)
    c = vehicle.params.hydrodynamics
    k = vehicle.params.propeller.thrust_coefficient
    # k ω² - k J_gain ω u + X_uu u² + X_u u = 0
    gain = vehicle.params.propeller.advance_gain
    a, b, cc = -c['X_uu'], -c['X_u'] + k * gain * omega, -k * omega ** 2
    u_balance = (-b + math.sqrt(b * b - 4 * a * cc)) / (2 * a)
    assert x[0] == pytest.approx(u_balance, abs=2e-3)
    assert abs(x[1]) < 0.02 and abs(x[2]) < 0.02


def test_turning_circle_sign_and_diameter():
    vehicle = neutral()
    record = []
    rudder = math.radians(-15.0)  # negative rudder: nose to starboard
    fly(vehicle, state(nu=(1.5, 0, 0, 0, 0, 0), prop=157.08), (rudder, 0.0, 157.08), 120.0,
        record=record)
    xs = np.array(record)
    assert np.all(xs[-3000:, 5] > 0.0)  # steady positive yaw rate: a starboard turn
    # Track the turn in a flat local frame from the geodetic state.
    north = (xs[:, STATE.LAT] - xs[0, STATE.LAT]) * 6.36e6
    east = (xs[:, STATE.LON] - xs[0, STATE.LON]) * 6.39e6 * math.cos(xs[0, STATE.LAT])
    tail = np.column_stack([north[-6000:], east[-6000:]])
    centre = tail.mean(axis=0)
    diameter = 2.0 * np.linalg.norm(tail - centre, axis=1).mean()
    print(f'REMUS 100 turning circle at 15 deg rudder, 1500 rpm: {diameter:.1f} m')
    assert 6.0 < diameter < 30.0


def test_unactuated_vehicle_drifts_with_the_water():
    vehicle = neutral()
    v_c = (0.3, -0.2, 0.0)

    def current(x, v_n):
        return v_c, (0.0, 0.0, 0.0)
    x = fly(vehicle, state(yaw=0.4), (0.0, 0.0, 0.0), 400.0, current=current)
    R_n_b = frames.quat_to_rotmat(x[STATE.Q])
    np.testing.assert_allclose(R_n_b @ x[STATE.V], v_c, atol=2e-3)
    assert np.all(np.abs(x[STATE.W]) < 1e-3)


LAUV = find('config/vehicles', 'lauv_6dof')


def piloted(vehicle, pilot, heading_d, seconds, prop):
    """Fly ``seconds`` under ``pilot`` (10 Hz) to ``heading_d`` at 30 m; return the state."""
    x = state(nu=(1.5, 0, 0, 0, 0, 0), prop=prop)
    for _ in range(int(seconds * 10)):
        roll, pitch, yaw = frames.quat_to_euler(x[STATE.Q])
        rudder, stern, _ = pilot.command(0.1, heading_d, 30.0, 1.5, yaw, pitch, -x[STATE.H],
                                         x[5], x[4])
        x = fly(vehicle, x, (rudder, stern, prop), 0.1)
    return x


def test_the_lauv_turns_by_its_own_fin_signs_and_the_autopilot_follows_them():
    # The second vehicle's published model: linear damping besides Prestero's terms, and the
    # real vehicle's fin signs (positive rudder: nose to starboard; positive elevator: nose up).
    vehicle = Remus6Dof(load_vehicle(LAUV, {'rigid_body': {'buoyancy_n': 176.58}}))
    h = vehicle.params.hydrodynamics
    assert h['N_uudr'] > 0 and h['M_uuds'] > 0 and h['Y_v'] < 0 and h['N_r'] < 0
    x = fly(vehicle, state(nu=(1.5, 0, 0, 0, 0, 0), prop=126.0), (0.1, 0.0, 126.0), 5.0)
    assert x[5] > 0.02  # turning to starboard
    x = fly(vehicle, state(nu=(1.5, 0, 0, 0, 0, 0), prop=126.0), (0.0, 0.1, 126.0), 5.0)
    assert frames.quat_to_euler(x[STATE.Q])[1] > 0.02  # pitching up
    pilot = Autopilot(AutopilotConfig(), yaw_sign=1.0, pitch_sign=1.0)
    x = piloted(vehicle, pilot, math.radians(90.0), 120.0, 126.0)
    yaw = frames.quat_to_euler(x[STATE.Q])[2]
    assert abs(math.degrees(yaw) - 90.0) < 1.0
    assert abs(-x[STATE.H] - 30.0) < 0.3
    assert x[0] == pytest.approx(1.49, abs=0.05)  # thrust = drag at 126 rad/s
    # REMUS's signs on this vehicle steer away from the demand: the check can fail.
    x = piloted(vehicle, Autopilot(AutopilotConfig()), math.radians(90.0), 60.0, 126.0)
    assert abs(math.degrees(frames.quat_to_euler(x[STATE.Q])[2]) - 90.0) > 20.0

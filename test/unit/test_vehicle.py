"""The 3-DOF kinetic model (paper eq. 6) and the propeller model (DL paper eq. 15)."""

import math

import numpy as np
import pytest

from model_aided_nav.core import frames
from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.identification import with_values
from model_aided_nav.core.vehicle import SURGE, SWAY, TRANSLATION, Inputs, KineticModel, \
    ModelInputError, actuator_inputs, load_vehicle, propeller_surge
from model_aided_nav.io.resources import find
from model_aided_nav.sim.mission import Autopilot, AutopilotConfig
from model_aided_nav.sim.vehicle6dof import STATE, Remus6Dof, rk4_step

REMUS = find('config/vehicles', 'remus100')
NEUTRAL = {'rigid_body': {'buoyancy_n': 299.0}}  # weight = buoyancy


def model(**overrides):
    return KineticModel(load_vehicle(REMUS, {**NEUTRAL, **overrides}))


def settle(kinetic, inputs, seconds, nu_r=(0.5, 0.0, 0.0), dt=0.1):
    x = np.asarray(nu_r, dtype=float)
    for _ in range(int(seconds / dt)):
        x = kinetic.step(x, inputs, dt)
    return x


def test_steady_surge_is_the_thrust_drag_balance():
    kinetic = model()
    h, p = kinetic.params.hydrodynamics, kinetic.params.propeller
    omega = 157.0
    # k ω² - k g ω u + X_uu u² + X_u u = 0 (u > 0, ω > 0)
    a, b = -h['X_uu'], -h['X_u'] + p.thrust_coefficient * p.advance_gain * omega
    c = -p.thrust_coefficient * omega ** 2
    balance = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert kinetic.steady_surge(omega) == pytest.approx(balance, abs=1e-9)
    x = settle(kinetic, Inputs(rudder_rad=0.0, propeller_rad_s=omega), 120.0)
    assert x[0] == pytest.approx(balance, abs=1e-4)
    assert abs(x[1]) < 1e-9 and abs(x[2]) < 1e-9
    assert 1.4 < balance < 1.7  # REMUS 100 cruises at about 1.5 m/s at 1500 rpm


@pytest.mark.parametrize('rudder_deg', [-15.0, 10.0])
def test_yaw_responds_with_the_sign_of_the_configured_rudder_moment(rudder_deg):
    kinetic = model()
    delta = math.radians(rudder_deg)
    x = settle(kinetic, Inputs(rudder_rad=delta, propeller_rad_s=157.0), 30.0,
               nu_r=(1.5, 0.0, 0.0))
    n_uudr = kinetic.params.hydrodynamics['N_uudr']
    assert np.sign(x[2]) == np.sign(n_uudr * delta) and abs(x[2]) > math.radians(2.0)
    flipped = model(hydrodynamics={**kinetic.params.hydrodynamics, 'N_uudr': -n_uudr,
                                   'Y_uudr': -kinetic.params.hydrodynamics['Y_uudr']})
    y = settle(flipped, Inputs(rudder_rad=delta, propeller_rad_s=157.0), 30.0,
               nu_r=(1.5, 0.0, 0.0))
    assert np.sign(y[2]) == -np.sign(x[2])


def test_finite_for_any_input_in_range():
    kinetic = model()
    rng = np.random.default_rng(4)
    a = kinetic.params.actuators
    x = np.array([1.0, 0.0, 0.0])
    for _ in range(600):  # a minute of random actuation, held for 0.1 s each
        inputs = Inputs(rudder_rad=rng.uniform(-a.fin_limit_rad, a.fin_limit_rad),
                        propeller_rad_s=rng.uniform(0.0, a.propeller_max_rad_s),
                        roll_rad=rng.uniform(-0.2, 0.2), pitch_rad=rng.uniform(-0.4, 0.4))
        x = kinetic.step(x, inputs, 0.1)
        assert np.all(np.isfinite(x)) and abs(x[0]) < 3.0 and abs(x[1]) < 1.0


@pytest.mark.parametrize('field', ['rudder_rad', 'propeller_rad_s', 'pitch_rad'])
def test_nan_inputs_are_rejected_by_name(field):
    inputs = Inputs(rudder_rad=0.0, propeller_rad_s=150.0)._replace(**{field: float('nan')})
    with pytest.raises(ModelInputError, match=field):
        model().step((1.5, 0.0, 0.0), inputs, 0.1)


def fly_heading_steps(current_n=(0.0, 0.0, 0.0), seconds=180.0):
    """Return the 3-DOF model's water-relative (surge, sway) error against the 6-DOF truth.

    At 10 Hz, heading steps of 90° every 45 s at 1.5 m/s, in a current constant in NED.
    REMUS 100 is directionally unstable, so the yaw rate comes from the (truth) gyro.
    """
    params = load_vehicle(REMUS, NEUTRAL)
    truth, kinetic = Remus6Dof(params), KineticModel(params)
    pilot = Autopilot(AutopilotConfig())
    x = np.zeros(STATE.SIZE)
    x[STATE.NU] = (1.5, 0, 0, 0, 0, 0)
    x[STATE.LAT], x[STATE.H] = math.radians(59.5), -30.0
    x[STATE.Q] = frames.euler_to_quat(0.0, 0.0, 0.0)
    x[STATE.NU][:3] += frames.quat_to_rotmat(x[STATE.Q]).T @ np.asarray(current_n)
    x[STATE.PROP] = 157.0
    nu_r = np.array([1.5, 0.0, 0.0])
    errors = []
    for k in range(int(seconds * 10)):
        yaw_cmd = math.radians(90.0) * ((k // 450) % 2)
        roll, pitch, yaw = frames.quat_to_euler(x[STATE.Q])
        command = pilot.command(0.1, yaw_cmd, 30.0, 1.5, yaw, pitch, -x[STATE.H], x[5], x[4])
        inputs = Inputs(rudder_rad=x[STATE.RUDDER], propeller_rad_s=x[STATE.PROP],
                        roll_rad=roll, pitch_rad=pitch)
        nu_r = kinetic.step(nu_r, inputs, 0.1, r_measured=x[5])
        for _ in range(10):
            x, _ = rk4_step(lambda s, command=command: truth.derivative(
                s, command, lambda *_: (tuple(current_n), (0, 0, 0))), x, 0.01)
            x[STATE.Q] /= np.linalg.norm(x[STATE.Q])
        water = x[[0, 1, 2]] - frames.quat_to_rotmat(x[STATE.Q]).T @ np.asarray(current_n)
        errors.append(nu_r[:2] - water[:2])
    return np.array(errors)


def test_the_3dof_model_follows_the_6dof_truth_in_level_manoeuvres():
    """Same coefficients, heave/roll/pitch neglected: the paper's assumption holds to cm/s."""
    mae = np.abs(fly_heading_steps()).mean(axis=0)
    print(f'3-DOF vs 6-DOF MAE: surge {mae[0]:.4f} m/s, sway {mae[1]:.4f} m/s')
    assert mae[0] < 0.02 and mae[1] < 0.02, mae


def test_a_steady_current_does_not_change_the_models_error_in_turns():
    """Through the water a constant current changes nothing (Fossen 2011, Property 10.1).

    The same heading steps in a 0.28 m/s current: the model's error is the one without it, to
    0.5 mm/s at every sample (measured: equal to 0.01 mm/s). With the rigid-body Coriolis terms
    over ground (the paper's eq. 7 with ν̇ ≈ ν̇_r) it changed by up to 222 mm/s in surge and
    16 mm/s in sway: the forces m r v_c and m r u_c left unbalanced in the turn.
    """
    still, moving = fly_heading_steps(seconds=60.0), fly_heading_steps((0.2, -0.2, 0.0), 60.0)
    worst = np.abs(moving - still).max(axis=0)
    print(f'largest change of the error in a current: surge {1000 * worst[0]:.2f}, sway '
          f'{1000 * worst[1]:.2f} mm/s')
    assert np.all(worst < 5e-4), worst


def test_open_loop_yaw_of_an_unstable_hull_wanders_off():
    """Why ``r_measured`` exists: open loop, REMUS turns by itself from a tiny error.

    With zero rudder and a 1e-4 rad/s initial yaw-rate error it turns within a minute.
    """
    kinetic = model()
    x = settle(kinetic, Inputs(rudder_rad=0.0, propeller_rad_s=157.0), 60.0,
               nu_r=(1.5, 0.0, 1e-4))
    assert abs(x[2]) > math.radians(2.0)
    held = np.array([1.5, 0.0, 1e-4])
    for _ in range(600):
        held = kinetic.step(held, Inputs(rudder_rad=0.0, propeller_rad_s=157.0), 0.1,
                            r_measured=0.0)
    assert abs(held[1]) < 1e-6 and held[2] == 0.0


def test_propeller_model_single_and_multiple():
    assert propeller_surge(0.01, [150.0]) == pytest.approx(1.5)
    assert propeller_surge(0.01, [150.0, 150.0]) == pytest.approx(1.5 * math.sqrt(2.0))
    assert propeller_surge(0.01, [-150.0]) == pytest.approx(-1.5)
    assert propeller_surge(0.01, [0.0]) == 0.0


def test_an_x_tail_and_two_propellers_come_from_the_vehicle_file(tmp_path):
    """Fin mixing and propeller list are data: an X tail's four fins make one rudder angle."""
    fins = {f'fin_{i}': {'joint': f'tail_fin_{i}', 'field': 'position', 'scale': 1.0}
            for i in range(1, 5)}
    shafts = {side: {'joint': f'{side}_thruster', 'field': 'velocity', 'scale': 0.5}
              for side in ('port', 'starboard')}
    mix = {'fin_1': 0.25, 'fin_2': -0.25, 'fin_3': -0.25, 'fin_4': 0.25}
    params = load_vehicle(REMUS, {'joints': {**fins, **shafts},
                                  'model': {'propellers': ['port', 'starboard'], 'rudder': mix}})
    values = {'fin_1': 0.1, 'fin_2': -0.1, 'fin_3': -0.1, 'fin_4': 0.1, 'port': 100.0,
              'starboard': 120.0}
    rudder, propellers = actuator_inputs(params.model, values)
    assert rudder == pytest.approx(0.1) and propellers == (100.0, 120.0)
    with pytest.raises(ModelInputError, match='fin_3'):
        actuator_inputs(params.model, {k: v for k, v in values.items() if k != 'fin_3'})
    # Two shafts each give the propeller section's thrust.
    one = KineticModel(params).forces((1.0, 0.0, 0.0), Inputs(0.0, (100.0,)))
    two = KineticModel(params).forces((1.0, 0.0, 0.0), Inputs(0.0, (100.0, 100.0)))
    assert two[0] - one[0] == pytest.approx(params.propeller.thrust(100.0, 1.0))
    with pytest.raises(ConfigError, match='not in joints'):
        load_vehicle(REMUS, {'model': {'propellers': ['port']}})


def test_one_case_with_the_yaw_rate_measured_matches_the_array_path():
    # step() takes a float path for one case (the vehicle-model node); identification the
    # array path. Both are the same RK4.
    kinetic = model()
    rng = np.random.default_rng(3)
    for _ in range(20):
        nu = (rng.uniform(0.3, 2.0), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1))
        inputs = Inputs(rng.uniform(-0.2, 0.2), (rng.uniform(30.0, 160.0),),
                        rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2))
        r1 = nu[2] + rng.uniform(-0.02, 0.02)
        dt = rng.uniform(0.05, 0.3)
        fast = kinetic.step(nu, inputs, dt, r_measured=(nu[2], r1))
        array = kinetic.integrate(nu, inputs, dt, TRANSLATION, (0.0, 0.0, nu[2]),
                                  (0.0, 0.0, r1))
        np.testing.assert_allclose(fast, array, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize('vehicle', ['remus100', 'lauv_6dof'])
def test_the_float_forces_are_the_array_forces_to_the_bit(vehicle):
    """The node's float path looks the coefficients up once; the terms are the same floats.

    The LAUV has linear damping; two shafts add their thrusts in order.
    """
    kinetic = KineticModel(load_vehicle(find('config/vehicles', vehicle)))
    forces = kinetic._surge_sway_floats()
    rng = np.random.default_rng(8)
    cases = [(150.0,), (90.0, -40.0)] + [tuple(rng.uniform(-200, 200, 2)) for _ in range(50)]
    for shafts in cases:
        ur, vr, r = rng.uniform(-2.0, 2.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)
        delta, sx, sy = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)
        expected = kinetic._forces((ur, vr, r), Inputs(delta, shafts), sx, sy,
                                   (SURGE, SWAY))
        assert forces(ur, vr, r, shafts, delta, sx, sy) == tuple(expected)
    # Coefficients of several parameter sets (identification's) leave it to the arrays.
    sets = with_values(load_vehicle(REMUS), {'X_uu': np.array([[-1.6], [-1.7]])})
    assert KineticModel(sets)._surge_sway_floats() is None


def test_a_navigation_vehicle_file_needs_only_the_3_dof_terms(tmp_path):
    """Surge, sway and yaw of eq. 6, the propeller, the joints: the 6-DOF rest is optional."""
    import yaml
    from model_aided_nav.core.config import to_mapping
    from model_aided_nav.core.vehicle import MODEL_COEFFICIENTS
    full = to_mapping(load_vehicle(REMUS))
    full['hydrodynamics'] = {k: full['hydrodynamics'][k] for k in MODEL_COEFFICIENTS}
    del full['actuators'], full['rigid_body']['diameter_m']
    path = tmp_path / 'auv.yaml'
    path.write_text(yaml.safe_dump(full))
    vehicle = load_vehicle(path)
    assert KineticModel(vehicle).steady_surge(157.0) == \
        pytest.approx(KineticModel(load_vehicle(REMUS)).steady_surge(157.0))
    with pytest.raises(ValueError, match=r'6-DOF simulation needs .*hydrodynamics\.Z_wdot.*'
                                         r'actuators.*diameter_m'):
        Remus6Dof(vehicle)
    del full['hydrodynamics']['N_uudr']
    path.write_text(yaml.safe_dump(full))
    with pytest.raises(ConfigError, match=r"missing \['N_uudr'\]"):
        load_vehicle(path)

"""core.model_velocity: the vehicle model as a sensor, whatever the arrival order of its inputs."""

from dataclasses import replace
import math

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.model_velocity import ModelVelocity, ModelVelocityConfig
from model_aided_nav.core.types import ActuatorSample, NavSolution, VelocitySample
from model_aided_nav.core.vehicle import Inputs, KineticModel, load_vehicle
from model_aided_nav.io.resources import find

REMUS = load_vehicle(find('config/vehicles', 'remus100'))
KNOWN = np.diag([0.01, 0.01, 0.01])  # fused velocity known to 0.1 m/s


def state(t, v_b=(1.5, 0.0, 0.0), yaw=0.3, r=0.02, P_v=KNOWN):
    q = frames.euler_to_quat(0.0, 0.05, yaw)
    v_n = frames.quat_to_rotmat(q) @ np.asarray(v_b)
    return NavSolution(t=t, p_n=np.zeros(3), v_eb_n=v_n, q_n_b=q,
                       omega_eb_b=np.array([0.0, 0.0, r]), P_v_n=P_v)


def actuator(t, propeller=150.0, rudder=0.05):
    return ActuatorSample(t=t, values={'propeller': propeller, 'rudder': rudder,
                                       'stern_plane': 0.0})


def streams(seconds=20.0):
    """Actuators at 10 Hz, states at 10 Hz, currents at 1 Hz (a fused graph's rates)."""
    n = int(seconds * 10)
    acts = [actuator(0.1 * k, 150.0 + 5.0 * math.sin(0.1 * k), 0.05 * math.cos(0.05 * k))
            for k in range(n)]
    states = [state(0.1 * k, r=0.02 * math.sin(0.02 * k)) for k in range(n)]
    currents = [VelocitySample(t=float(k), v=np.array([0.1, -0.05, 0.0]))
                for k in range(int(seconds))]
    return acts, states, currents


def run(events, config=None):
    mv = ModelVelocity(REMUS, config or ModelVelocityConfig())
    outputs = []
    for kind, item in events:
        if kind == 'current':
            mv.current(item)
        else:
            outputs += (mv.actuators if kind == 'actuator' else mv.state)(item)
    return mv, outputs


def graph_order(acts, states, currents):
    """As fusion_node publishes: each state then (on the second) its current; actuators first."""
    events = []
    for a, s in zip(acts, states, strict=True):
        events.append(('actuator', a))
        events.append(('state', s))
        events += [('current', c) for c in currents if c.t == s.t]
    return events


def test_outputs_do_not_depend_on_arrival_order():
    acts, states, currents = streams()
    events = graph_order(acts, states, currents)
    _, expected = run(events)
    assert len(expected) == 20 and expected[0].t == 0.0
    rank = {'current': 0, 'actuator': 1, 'state': 2}
    late = sorted(events, key=lambda e: e[1].t + (0.25 if e[0] == 'actuator' else 0.0))
    early = sorted(events, key=lambda e: (e[1].t, rank[e[0]]))  # a current before its state
    for order in (late, early):
        _, outputs = run(order)
        assert [o.t for o in outputs] == [o.t for o in expected]
        for a, b in zip(outputs, expected, strict=True):
            np.testing.assert_array_equal(a.v, b.v)


def test_matches_the_kinetic_model_stepped_by_hand():
    acts, states, currents = streams(3.0)
    mv, outputs = run(graph_order(acts, states, currents), ModelVelocityConfig(rate_hz=10.0))
    model = KineticModel(REMUS)
    R = frames.quat_to_rotmat(states[0].q_n_b)
    roll, pitch, _ = frames.rotmat_to_euler(R)
    nu = np.array([1.5, 0.0, states[0].omega_eb_b[2]])  # started from the fused velocity
    for k in range(1, len(acts)):
        inputs = Inputs(acts[k - 1].values['rudder'], (acts[k - 1].values['propeller'],),
                        roll, pitch)
        nu = model.step(nu, inputs, 0.1, r_measured=(states[k - 1].omega_eb_b[2],
                                                   states[k].omega_eb_b[2]))
        np.testing.assert_allclose(outputs[k].v[:2], nu[:2], rtol=0, atol=1e-12)
    assert mv.restarts == 1


def test_bad_inputs_are_counted_not_raised():
    acts, states, currents = streams(2.0)
    events = graph_order(acts, states, currents)
    events.insert(5, ('actuator', actuator(0.25, propeller=float('nan'))))
    events.insert(6, ('actuator', ActuatorSample(t=0.26, values={'rudder': 0.0})))
    events.insert(7, ('state', replace(state(0.27), q_n_b=np.full(4, np.nan))))
    events.append(('actuator', acts[3]))  # a duplicate, long after
    mv, outputs = run(events)
    a = mv.stats['actuators']
    assert a.invalid == 2 and a.stale == 1 and mv.stats['state'].invalid == 1
    assert 'propeller' in mv.last_error
    assert all(np.all(np.isfinite(o.v)) for o in outputs) and len(outputs) == 2


def test_start_without_a_known_velocity_is_the_models_own_equilibrium():
    """Started where it would settle, the model does not drift while it is fused.

    ``steady_surge`` (thrust against surge drag alone) is 46 mm/s off REMUS's identified
    model in straight flight; a model started there was fused for 20 s as if known to 3 mm/s.
    """
    mv = ModelVelocity(REMUS, ModelVelocityConfig(rate_hz=10.0))
    outputs = []
    for k in range(600):  # a minute with the actuators and the turn rate held
        mv.state(state(0.1 * k, v_b=(0.0, 0.0, 0.0), P_v=np.eye(3) * 4.0))
        outputs += mv.actuators(actuator(0.1 * k, propeller=150.0))
    first, last = outputs[0].v, outputs[-1].v
    assert mv.restarts == 1 and len(outputs) == 600
    np.testing.assert_allclose(first[:2], last[:2], rtol=0, atol=2e-4)
    assert abs(first[0] - KineticModel(REMUS).steady_surge(150.0)) > 5e-3


def test_a_gap_restarts_and_range_excursions_are_counted():
    spec = replace(REMUS.model, propeller_range_rad_s=(80.0, 160.0), rudder_range_rad=(-0.2, 0.2))
    mv = ModelVelocity(replace(REMUS, model=spec))
    for t in (0.0, 0.1, 5.0, 5.1):  # 5.1 s says the jump to 5.0 s was a gap, not a wild stamp
        mv.state(state(t))
        mv.actuators(actuator(t, propeller=170.0 if t == 5.0 else 150.0))
    assert mv.restarts == 2 and mv.out_of_range == {'propeller': 1, 'rudder': 0}


def test_an_actuator_without_a_state_is_dropped_after_the_wait():
    mv = ModelVelocity(REMUS, ModelVelocityConfig(wait_s=1.0, max_gap_s=5.0))
    mv.actuators(actuator(0.0))
    assert mv.actuators(actuator(2.0)) == [] and mv.stats['actuators'].dropped_waiting == 1
    assert len(mv.pending) == 1


def test_a_lone_actuator_stamp_far_ahead_is_dropped_and_the_model_goes_on():
    acts, states, currents = streams(5.0)
    _, clean = run(graph_order(acts, states, currents))
    events = graph_order(acts, states, currents)
    events.insert(20, ('actuator', actuator(3600.0)))  # a corrupted stamp, an hour ahead
    mv, outputs = run(events)
    assert mv.stats['actuators'].invalid == 1 and 'ahead' in mv.last_error
    assert mv.stats['actuators'].dropped_waiting == 0 and mv.stats['actuators'].stale == 0
    assert [(o.t, o.v.tolist()) for o in outputs] == [(o.t, o.v.tolist()) for o in clean]


def test_the_equilibrium_of_a_bad_input_is_the_guess_not_an_exception():
    guess = np.array([1.4, 0.0, 0.0])
    settled = KineticModel(REMUS).settled(guess, Inputs(float('nan'), (150.0,)), 0.0)
    np.testing.assert_array_equal(settled, guess)

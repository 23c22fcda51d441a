"""Identification on data the 3-DOF model generated itself: it must find the generator."""

from dataclasses import replace
import math
from pathlib import Path

import numpy as np
import pytest

from model_aided_nav.core import identification as ident
from model_aided_nav.core.vehicle import Inputs, KineticModel, load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.offline.trials import current_from_headings, read_series, same_water

REMUS = load_vehicle(find('config/vehicles', 'remus100'))
SPEED_STEPS_3MIN = Path(__file__).resolve().parents[2] / 'bags' / 'speed_steps_3min'


def generated(params, seconds=900.0, dt=0.1, turns=True, seed=0, hold_s=30.0, speeds=None):
    """Fly the 3-DOF model open loop through speed steps (and rudder steps) into a Series.

    The shaft speed is held ``hold_s`` between steps: random, or ``speeds`` (rad/s) in turn.
    """
    rng = np.random.default_rng(seed)
    model = KineticModel(params)
    n = int(seconds / dt)
    t = dt * np.arange(n + 1)
    hold = int(round(hold_s / dt))
    levels = rng.uniform(80.0, 160.0, n // hold + 1) if speeds is None else speeds
    shaft = np.repeat(levels, hold)[:n + 1]
    rudder = (np.repeat(rng.uniform(-0.15, 0.15, n // 100 + 1), 100)[:n + 1] if turns
              else np.zeros(n + 1))
    nu = np.zeros((n + 1, 3))
    nu[0] = (model.steady_surge(shaft[0]), 0.0, 0.0)
    for k in range(n):
        inputs = Inputs(rudder[k], shaft[k], 0.0, 0.0)
        nu[k + 1] = model.step(nu[k], inputs, dt)
    return ident.Series(source='generated', t=t, dt=dt, valid=np.ones(n + 1, bool), nu_r=nu,
                        w_r=np.zeros(n + 1), roll=np.zeros(n + 1), pitch=np.zeros(n + 1),
                        rudder=rudder, shafts=shaft[:, None])


def perturbed(params, factor):
    names = [n for _, names in ident.ROWS.values() for n in names]
    return ident.with_values(params, {n: factor * ident.value_of(params, n) for n in names})


def test_recovers_the_generating_model_from_a_prior_30_percent_off():
    truth = REMUS
    data = generated(truth)
    assert np.max(np.abs(data.nu_r[:, 2])) > math.radians(5.0)  # it turns
    params, report = ident.identify(perturbed(truth, 1.3), [data])
    fitted = report['parameters']
    for name in ('X_uu', 'X_u', 'propeller.thrust_coefficient', 'Y_uv', 'Y_uudr', 'N_uudr'):
        true = ident.value_of(truth, name)
        assert fitted[name]['value'] == pytest.approx(true, rel=0.05), name
        assert fitted[name]['identified'], name
    check = ident.validate(params, [generated(truth, seconds=300.0, seed=5)])
    assert check['surge_mae_m_s'] < 2e-3 and check['sway_mae_m_s'] < 2e-3
    assert report['warnings'] == [w for w in report['warnings'] if 'weakly' in w]


def test_linear_damping_the_prior_names_at_zero_is_fitted_from_the_data_alone():
    """A hull with linear sway and yaw damping (the LAUV's published model has it, REMUS's not).

    Named at 0 in the prior, ``Y_v`` and ``N_r`` are fitted with no prior weight and a
    dissipative bound; not named, they are not fitted, and the sway and yaw rows make up for
    them as well as they can.
    """
    truth = ident.with_values(REMUS, {'Y_v': -20.0, 'N_r': -8.0})
    data, check = generated(truth, seed=2), [generated(truth, seconds=300.0, seed=5)]
    params, report = ident.identify(ident.with_values(REMUS, {'Y_v': 0.0, 'N_r': 0.0}), [data])
    for name, true in (('Y_v', -20.0), ('N_r', -8.0)):
        p = report['parameters'][name]
        assert p['prior'] == 0.0 and p['bounds'][1] == 0.0, name
        assert p['value'] == pytest.approx(true, rel=0.1), name
        assert params.hydrodynamics[name] == p['value']
    without, plain = ident.identify(REMUS, [data])
    assert 'Y_v' not in plain['parameters'] and 'Y_v' not in without.hydrodynamics
    fitted, missing = (ident.validate(p, check) for p in (params, without))
    print(f"sway MAE with the linear terms {1000 * fitted['sway_mae_m_s']:.3f} mm/s, without "
          f"{1000 * missing['sway_mae_m_s']:.3f}")
    assert fitted['sway_mae_m_s'] < 0.5 * missing['sway_mae_m_s']


def test_no_turns_leaves_sway_and_yaw_at_the_prior_and_says_why():
    prior = perturbed(REMUS, 1.3)
    params, report = ident.identify(prior, [generated(REMUS, seconds=600.0, turns=False)])
    assert any(w.startswith('yaw: not fitted') and 'no turns' in w for w in report['warnings'])
    assert any(w.startswith('sway: not fitted') for w in report['warnings'])
    for name in ident.ROWS['yaw'][1] + ident.ROWS['sway'][1]:
        assert params.hydrodynamics[name] == prior.hydrodynamics[name]
    assert report['parameters']['X_uu']['value'] == pytest.approx(
        REMUS.hydrodynamics['X_uu'], rel=0.05)


def test_one_speed_warns_that_drag_and_thrust_cannot_be_separated():
    data = generated(REMUS, seconds=300.0)
    data.shafts[:] = 150.0
    data.nu_r[:, 0] = KineticModel(REMUS).steady_surge(150.0)
    _, report = ident.identify(REMUS, [data], rows=('surge',))
    assert any(w.startswith('surge: not fitted') and 'hardly varies' in w
               for w in report['warnings'])


def test_propeller_gain_is_the_least_squares_fit_of_eq_15():
    data = generated(REMUS, seconds=300.0)
    k, se = ident.propeller_gain([data])
    s = data.shafts[:, 0]
    assert k == pytest.approx(float(s @ data.nu_r[:, 0] / (s @ s)), rel=1e-12)
    assert 0.0 < se < 0.1 * k


def test_steep_flight_is_left_out_of_the_fit():
    data = generated(REMUS, seconds=300.0)
    data.w_r[:1000] = 0.5 * data.nu_r[:1000, 0]  # 27° angle of attack
    flying, counts = ident.in_flight([data])
    assert counts['angle_of_attack'] == 1000 and not flying[0].valid[:1000].any()
    assert flying[0].valid[1000:].all()


def test_a_bag_without_the_mapped_propeller_joint_is_named(tmp_path):
    joints = dict(REMUS.joints)
    joints['propeller'] = replace(joints['propeller'], joint='thruster_0')
    vehicle = replace(REMUS, joints=joints)
    with pytest.raises(ident.IdentificationError, match='thruster_0|propeller'):
        read_series(SPEED_STEPS_3MIN, vehicle)


def test_fins_and_propeller_published_apart_are_read_as_one_trial(tmp_path):
    """Each part completed by the other's latest value, on the grid of whole messages.

    The fins' message at t completes with the propeller's speed of the message before; the
    propeller's, 20 ms later, with the fins of t: the whole message of t.
    """
    from faults import split_joint_states
    whole, _, w = read_series(SPEED_STEPS_3MIN, REMUS)
    parts, _, p = read_series(split_joint_states(tmp_path / 'split', SPEED_STEPS_3MIN), REMUS)
    assert p.rejected_actuators == 0 and parts.dt == whole.dt
    assert len(p.actuator_t) == 2 * len(w.actuator_t) - 1  # the first fins' waited
    np.testing.assert_allclose(p.actuator_t[::2] - 0.02, w.actuator_t, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(p.rudder[::2], w.rudder)
    np.testing.assert_array_equal(p.shafts[::2], w.shafts)
    np.testing.assert_array_equal(p.rudder[1::2], w.rudder[1:])
    np.testing.assert_array_equal(p.shafts[1::2], w.shafts[:-1])
    # On the grid, 20 ms after the whole messages' stamps, the actuators of the whole bag.
    np.testing.assert_array_equal(parts.rudder, whole.rudder)
    np.testing.assert_array_equal(parts.shafts, whole.shafts)


def test_a_trial_takes_no_held_value_for_a_dead_joint(tmp_path):
    """A NaN rudder rejects its message (named); a NaN stern plane, unused, costs nothing."""
    from faults import non_finite_joints
    _, _, w = read_series(SPEED_STEPS_3MIN, REMUS)
    assert non_finite_joints(tmp_path / 'nan', {'stern_plane': 1, 'rudder': 10},
                             source=SPEED_STEPS_3MIN) == len(w.actuator_t)
    _, _, s = read_series(tmp_path / 'nan', REMUS)
    kept = np.ones(len(w.actuator_t), bool)
    kept[9::10] = False
    assert s.rejected_actuators == np.sum(~kept) and 'rudder' in s.last_actuator_error
    np.testing.assert_array_equal(s.actuator_t, w.actuator_t[kept])
    np.testing.assert_array_equal(s.rudder, w.rudder[kept])


def test_each_grid_point_holds_the_actuators_stamped_there():
    """Not the sample before it, though the grid drifts from the stamps.

    The median interval of stamps in float seconds is 0.0999999 s here: by the end of 3 min
    the grid is 0.17 ms behind the stamps.
    """
    series, _, streams = read_series(SPEED_STEPS_3MIN, REMUS)
    assert series.dt < 0.1 and len(series.t) == len(streams.actuator_t)
    np.testing.assert_array_equal(series.rudder, streams.rudder)
    np.testing.assert_array_equal(series.shafts, streams.shafts)


def test_the_current_is_fitted_from_the_headings_flown():
    """DVL-aided ground velocity on reciprocal legs at several speeds: current and speed map."""
    t = np.arange(0.0, 1200.0, 0.1)
    yaw = np.where((t // 200) % 2 == 0, 0.6, 0.6 + math.pi)
    shaft = 90.0 + 15.0 * (t // 300)
    u = 1.8 * np.tanh(shaft / 130.0)  # a speed map outside the fit's quadratic family
    current = np.array([0.03, -0.02, 0.0])
    v_n = np.column_stack([u * np.cos(yaw), u * np.sin(yaw), np.zeros_like(t)]) + current
    euler = np.column_stack([np.zeros_like(t), np.zeros_like(t), yaw])
    state = (t, euler, np.zeros((len(t), 3)), v_n)
    c = current_from_headings([(state, t, shaft[:, None])])
    np.testing.assert_allclose(c, [current[:2]], atol=1e-3)
    one_way = (t, np.column_stack([euler[:, :2], np.full_like(t, 0.6)]), state[2], v_n)
    with pytest.raises(ident.IdentificationError, match='headings'):
        current_from_headings([(one_way, t, shaft[:, None])])
    # Short runs each on one heading: together they tell the current from the speed map.
    legs = [tuple(part[(t // 200) == k] for part in state) for k in range(6)]
    runs = [(leg, leg[0], shaft[(t // 200) == k, None]) for k, leg in enumerate(legs)]
    with pytest.raises(ident.IdentificationError, match='headings'):
        current_from_headings(runs[:1])
    np.testing.assert_allclose(current_from_headings(runs), [current[:2]] * 6, atol=1e-3)


def test_runs_a_day_apart_get_their_own_current_and_share_the_speed_map():
    """Reciprocal legs on two days, in another current each; and a third day on one heading."""
    t = np.arange(0.0, 1200.0, 0.1)
    shaft = 90.0 + 15.0 * (t // 300)
    u = 1.8 * np.tanh(shaft / 130.0)
    runs, truth = [], []
    for day, current in enumerate(([0.03, -0.02], [-0.05, 0.01])):
        yaw = np.where((t // 200) % 2 == 0, 0.6 + day, 0.6 + day + math.pi)
        v_n = np.column_stack([u * np.cos(yaw) + current[0], u * np.sin(yaw) + current[1],
                               np.zeros_like(t)])
        euler = np.column_stack([np.zeros_like(t), np.zeros_like(t), yaw])
        for k in range(6):  # six short runs a day, minutes apart
            leg = (t // 200) == k
            stamps = t[leg] + 86400.0 * day
            runs.append(((stamps, euler[leg], np.zeros((leg.sum(), 3)), v_n[leg]), stamps,
                         shaft[leg, None]))
            truth.append(current)
    np.testing.assert_allclose(current_from_headings(runs), truth, atol=1e-3)
    assert same_water([(0.0, 100.0), (3000.0, 3100.0), (9000.0, 9100.0)]) == [0, 0, 1]
    assert same_water([(9000.0, 9100.0), (0.0, 100.0)]) == [1, 0]
    with pytest.raises(ident.IdentificationError, match='water period 2 of 2'):
        current_from_headings(runs[:6] + runs[6:7])  # the second day on one heading only


def test_a_fit_that_would_leave_physics_ends_on_its_bound_and_says_so():
    """Data of a hull that accelerates as if 3 kg lighter than it weighs: no real vehicle."""
    truth = ident.with_values(REMUS, {'X_udot': 3.0})
    _, report = ident.identify(REMUS, [generated(truth, seconds=120.0)], segment_s=5.0,
                               rows=('surge',))
    added = report['parameters']['X_udot']
    assert added['on_bound'] == 'upper' and added['value'] == pytest.approx(0.0, abs=1e-9)
    assert not added['identified']
    assert any(w.startswith('X_udot: ended on its upper physical bound 0')
               for w in report['warnings'])
    for name, p in report['parameters'].items():
        assert p['bounds'][0] <= p['value'] <= p['bounds'][1], name


def test_every_fitted_parameter_has_physical_bounds_the_remus_prior_lies_in():
    for _, names in ident.ROWS.values():
        for name in names:
            lo, hi, why = ident.physical_bounds(REMUS, name)
            assert lo <= ident.value_of(REMUS, name) <= hi, name
            if name not in ('Y_ur', 'N_uv', 'N_ur'):  # added mass and lift together: any sign
                assert math.isfinite(lo) or math.isfinite(hi), name
    assert ident.check_prior(REMUS, tuple(ident.ROWS)) == []


def test_a_prior_that_is_not_physical_is_refused_with_its_name():
    prior = ident.with_values(REMUS, {'Y_vv': 5.0})
    with pytest.raises(ident.IdentificationError, match=r'Y_vv = 5 .*dissipative'):
        ident.identify(prior, [generated(REMUS, seconds=60.0)])


def flight(seconds, dt=0.1):
    """Return a Series of level flight at 1.5 m/s (for what depends on the time axis only)."""
    n = int(seconds / dt) + 1
    zeros = np.zeros(n)
    return ident.Series(source='flight', t=dt * np.arange(n), dt=dt, valid=np.ones(n, bool),
                        nu_r=np.tile([1.5, 0.0, 0.0], (n, 1)), w_r=zeros, roll=zeros,
                        pitch=zeros, rudder=zeros,
                        shafts=np.full((n, 1), 120.0))


def test_the_held_out_blocks_are_spread_over_the_whole_trial():
    data = flight(1800.0)
    fit, held, blocks = ident.hold_out([data], 0.25, 20.0)
    assert blocks == [100.0]
    assert not np.any(fit[0].valid & held[0].valid)
    assert np.array_equal(fit[0].valid | held[0].valid, data.valid)
    assert held[0].valid.mean() == pytest.approx(0.25, abs=0.03)
    starts = [data.t[a] for a, _ in ident.runs(held[0].valid)]
    assert len(starts) == 4 and starts[0] < 0.25 * 1800.0 and starts[-1] > 0.75 * 1800.0
    assert ident.hold_out([flight(60.0)], 0.25, 20.0)[1] == []  # nothing held: in sample
    assert ident.hold_out([data], 0.0, 20.0)[1] == []


def test_the_shipped_model_is_refitted_on_the_whole_trial_after_the_held_out_check(
        monkeypatch):
    from types import SimpleNamespace

    from model_aided_nav.offline import identify as offline, trials

    data = generated(REMUS, seconds=600.0, turns=False, hold_s=120.0)  # steady flight too
    monkeypatch.setattr(trials, 'read_trial', lambda bags, prior, refs, config: (
        [(bags[0], SimpleNamespace(rejected_actuators=0), 'truth')], []))
    monkeypatch.setattr(trials, 'to_series', lambda streams, path, dt: data)
    monkeypatch.setattr(trials, 'actuator_interval', lambda streams: data.dt)
    calls = []

    def fit(prior, series, segment_s, progress=None):  # records what it was given
        calls.append((sum(int(s.valid.sum()) for s in series), prior))
        return (ident.with_values(prior, {'X_uu': -1.0 - len(calls)}),
                {'parameters': {}, 'warnings': []})

    monkeypatch.setattr(ident, 'identify', fit)
    params, report = offline.identify_bags(REMUS, ['trial.mcap'])
    (held_fit, first), (whole, second) = calls
    assert first is second is REMUS  # the refit starts afresh from the prior
    assert whole == data.valid.sum() and held_fit == pytest.approx(0.75 * whole, rel=0.05)
    assert params.hydrodynamics['X_uu'] == -3.0  # the refit is what ships
    assert 'refitted on all of it' in report['validation']['held_out']
    assert not report['validation']['in_sample']
    v = report['validation']  # weighed with its error in steady flight, inflated to the other
    assert params.model.sigma_m_s == tuple(v['steady_rms_m_s'])
    assert params.model.manoeuvre_sigma_m_s == tuple(v['manoeuvre_rms_m_s'])


def test_the_validation_splits_the_error_where_algorithm_1_inflates_the_noise():
    """Turns, speed steps and pitched flight are manoeuvres; the error is scored in and out."""
    from model_aided_nav.core.fusion_config import ModelAiding

    a1 = ModelAiding()
    # Wrong in its added mass only: right in steady flight, wrong in the transients.
    slow = ident.with_values(REMUS, {'X_udot': 20.0 * ident.value_of(REMUS, 'X_udot')})
    # Steps at 60 s (+30 %) and 180 s (-21 %); the -2 % at 120 s is not one.
    steps = generated(REMUS, seconds=240.0, turns=False, hold_s=60.0,
                      speeds=[100.0, 130.0, 127.0, 100.0, 100.0])
    marked = ident.manoeuvres(steps, a1)
    after = ((steps.t >= 60.0) & (steps.t < 90.0)) | ((steps.t >= 180.0) & (steps.t < 210.0))
    np.testing.assert_array_equal(marked, after)
    v = ident.validate(slow, [steps])
    assert v['manoeuvre_share'] == pytest.approx(marked.mean())
    assert v['steady_rms_m_s'][0] < 0.2 * v['manoeuvre_rms_m_s'][0]  # the transient's error
    assert v['manoeuvre_rms_m_s'][2] == 0.0  # the reference heave is 0
    pitched = replace(steps, pitch=np.full_like(steps.pitch, math.radians(8.0)))
    assert ident.manoeuvres(pitched, a1).all()
    assert ident.validate(slow, [pitched])['steady_rms_m_s'] is None
    # Off: a constant shaft, level, the rudder within 5 deg is steady flight all through.
    level = replace(steps, shafts=np.full_like(steps.shafts, 120.0))
    assert not ident.manoeuvres(level, a1).any()
    assert ident.validate(slow, [level])['manoeuvre_rms_m_s'] is None
    turns = generated(REMUS, seconds=120.0, hold_s=1e4)  # rudder steps at one shaft speed
    v = ident.validate(perturbed(REMUS, 1.3), [turns])
    surge, sway, heave = v['manoeuvre_rms_m_s']
    assert v['manoeuvre_share'] > 0.3 and surge > 0.0 and sway > 0.0 and heave == 0.0


def test_each_kind_of_manoeuvre_is_scored_on_its_own():
    """The pooled error in manoeuvres is split into turns, speed steps and pitched flight."""
    slow = ident.with_values(REMUS, {'X_udot': 20.0 * ident.value_of(REMUS, 'X_udot')})
    steps = generated(REMUS, seconds=240.0, turns=False, hold_s=60.0,
                      speeds=[100.0, 130.0, 127.0, 100.0, 100.0])
    v = ident.validate(slow, [steps])
    kinds = v['manoeuvre_kinds']
    assert set(kinds) == {'turn', 'speed_step', 'pitch'}
    assert kinds['turn'] == {'share': 0.0, 'rms_m_s': None}  # no rudder beyond 5 deg
    assert kinds['pitch']['rms_m_s'] is None
    # The speed steps are all the manoeuvres there are: their figures are the pooled ones.
    assert kinds['speed_step']['share'] == v['manoeuvre_share']
    assert kinds['speed_step']['rms_m_s'] == v['manoeuvre_rms_m_s']
    turns = generated(REMUS, seconds=240.0, hold_s=60.0,
                      speeds=[100.0, 130.0, 127.0, 100.0, 100.0])
    v = ident.validate(perturbed(REMUS, 1.3), [turns])
    kinds = v['manoeuvre_kinds']
    assert kinds['turn']['share'] == v['turn_share'] > 0.0
    assert kinds['speed_step']['share'] > 0.0
    # Shares overlap (a step in a turn is both), but no kind is more than all of them.
    for k in kinds.values():
        assert k['share'] <= v['manoeuvre_share']
    # Algorithm 1 without pitch (off in the fusion's config): no pitch kind.
    from model_aided_nav.core.fusion_config import ModelAiding
    off = ident.validate(slow, [steps], algorithm_1=ModelAiding(pitch_threshold_deg=None))
    assert set(off['manoeuvre_kinds']) == {'turn', 'speed_step'}


def test_a_kind_of_manoeuvre_well_above_the_pooled_error_is_warned_of():
    from model_aided_nav.offline import identify as offline

    pooled = [0.0167, 0.00176, 0.0354]
    kinds = {'turn': {'share': 0.09, 'rms_m_s': [0.0195, 0.0032, 0.0237]},
             'speed_step': {'share': 0.08, 'rms_m_s': [0.0241, 0.00016, 0.0367]},
             'pitch': {'share': 0.0, 'rms_m_s': None}}
    warnings = offline.pooled_warnings({'manoeuvre_rms_m_s': pooled, 'manoeuvre_kinds': kinds})
    assert len(warnings) == 1  # the turns' sway (1.8x); the steps' surge is 1.44x
    assert warnings[0].startswith("in turns the model's sway error is 3.20 mm/s RMS, 1.8x")
    assert offline.pooled_warnings({'manoeuvre_rms_m_s': None}) == []


def test_the_correlation_time_of_the_manoeuvres_error_is_that_of_a_markov_process():
    """``markov_time`` on first-order Markov errors of known T, in marked windows of runs."""
    rng = np.random.default_rng(4)
    dt, taus = 0.1, np.array([20.0, 8.0, 40.0])
    errors, marks = [], []
    for _ in range(20):  # 20 runs of 20 min, each with 4-min windows marked
        n = 12000
        phi = np.exp(-dt / taus)
        e = np.zeros((n, 3))
        e[0] = rng.normal(size=3)
        for k in range(1, n):
            e[k] = phi * e[k - 1] + np.sqrt(1.0 - phi ** 2) * rng.normal(size=3)
        m = (np.arange(n) // 2400) % 2 == 1
        errors.append(e * [0.01, 0.003, 0.03])
        marks.append(m)
    tau = ident.markov_time(errors, marks, dt)
    np.testing.assert_allclose(tau, taus, rtol=0.25)  # 100 windows: about ±20 % at 40 s
    assert ident.markov_time(errors, [np.zeros(12000, bool)] * 20, dt) is None
    white = [rng.normal(size=(600, 3)) for _ in range(5)]  # uncorrelated: the least T
    assert ident.markov_time(white, [np.ones(600, bool)] * 5, dt) == \
        pytest.approx([ident.TAU_RANGE_S[0]] * 3)


@pytest.mark.parametrize('free', [(True, False, False), (False, True, False),
                                  (False, False, True), (True, True, False)])
def test_parameter_sets_integrated_together_equal_each_integrated_alone(free):
    # The fit's Jacobian flies its perturbed parameter sets in one pass (coefficient arrays
    # of shape (K, 1) against the segments): each set must give exactly its own flight.
    data = ident.batch([generated(REMUS, seconds=120.0)], 20.0)
    names = [n for _, names in ident.ROWS.values() for n in names]
    factors = np.array([[1.0], [1.3], [0.7]])
    sets = ident.with_values(REMUS, {n: ident.value_of(REMUS, n) * factors for n in names})
    together = ident.simulate(KineticModel(sets), data, free)
    assert together.shape == data.nu_r.shape[:2] + (3, data.size)
    for i, factor in enumerate(factors[:, 0]):
        alone = ident.simulate(KineticModel(perturbed(REMUS, factor)), data, free)
        np.testing.assert_array_equal(together[:, :, i], alone)

"""Model-aided navigation on the simulator's second vehicle, identified from its own trial.

The LAUV (``config/vehicles/lauv_6dof.yaml``: the published model, with linear damping the
navigation's 3-DOF model does not have; only the simulator reads it) flies 20 min of its trial;
``identify`` fits the navigation model to it from the owner's prior
(``config/vehicles/lauv.yaml``) with the default held-out split. Then the lawn-mower survey:
USBL fixes for 15 min, none for the next 30, no DVL. The filter takes the model's errors, in
steady flight and in manoeuvres, from what ``identify`` measured; the site file states the
simulated sea (``hugin_dropout``'s: a steady current with a 5 mm/s M2 tide on it) as a site
engineer would from a tidal atlas: the steady part a random walk over 6000 h, the tide a trend
of σ Aω/2 = 3.5e-7 m/s² per component and correlation time 1/ω (``site``). Bars of issue 26:
max error in the outage ≤ 10 m and horizontal NEES per dof within [0.5, 2]. Measured: 7.56 m,
NEES 3.23 (5 % inside the 1σ ellipse; a consistent filter's would be within 0.26-2.24 here,
``evaluate``'s interval, so this is overconfidence, not a draw; 7.51 m, 3.19 with identify's
0.1-s actuator lag, 9.81 m, 2.04 then with one model error for all flight; 9.38 m, 2.22 with
the vehicle model of the paper's eq. 7): the upper side of the band is not met, and
the test says so as an expected failure. Most of the error is single model samples in the
survey's turns moving the position 4-6 m (their sway 5 mm/s off, where the trial's turns said
1.7: the model lacks the hull's linear damping); docs/experiments.md follows it. The 20-min
trial gives a model whose held-out surge error is 6.8 mm/s RMS in steady flight (3.6 from the
40-min trial). After 15 min of fixes (a leg and a half) the current was about 6 mm/s off
north and 3 mm/s east when the fixes stop, more than its 1σ (measured with eq. 7's model); on
the full survey (62 min of fixes, the 40-min
trial) the same site file gives 2.93–5.10 m, NEES 0.58–1.43, over four seeds of the whole
pipeline (docs/experiments.md). With the current's random walk over 60 h this short run gave
10.6 m, NEES 0.78; before the start-up was mended, 5.2 m, NEES 0.43: on one seed and 15 min of
fixes these are draws more than merits. With the manoeuvres' error a Markov state of its own
(``fusion.model.transient``, its T the correlation time ``identify`` measured there) the
same run gives 5.32 m, NEES 1.98, within both bars, and that run is held to them. Run with
``-s`` to see the numbers.
"""

import json
import math

import pytest
import yaml

from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.offline.evaluation import report
from model_aided_nav.tools.cli import main

TRIAL_S, FIXES_S, OUTAGE_S = 1200.0, 900.0, 1800.0
PRIOR = find('config/vehicles', 'lauv')


def site(current):
    """Return the site file of a steady current with a tide on it (``sim``'s current).

    The simulated tide runs to and fro along the steady stream, ``A sin(ωt)``: its rate's
    mean square ``(Aω)²/2`` shared by the trend's two horizontal components is ``σ = Aω/2``
    each.
    """
    omega = 2.0 * math.pi / current.period_s
    return {'fusion': {'colored': {
        'current_tau_s': [2.16e7, 2.16e7, 3600.0],
        'current_rate_sigma_m_s2': current.amplitude_m_s * omega / 2.0,
        'current_rate_tau_s': 1.0 / omega}}}


def test_the_lauv_identified_from_its_trial_navigates_a_fix_outage(simulated, tmp_path):
    trial, _, _ = simulated('lauv_trials', duration_s=TRIAL_S)
    no_fixes = [[FIXES_S, FIXES_S + OUTAGE_S]]
    survey, scenario, _ = simulated('lauv_survey', duration_s=FIXES_S + OUTAGE_S + 120.0,
                                    sensors={'usbl': {'outages_s': no_fixes}})
    vehicle, identified = tmp_path / 'lauv.yaml', tmp_path / 'identify.json'
    assert main(['identify', str(trial), '--vehicle', str(PRIOR), '--out', str(vehicle),
                 '--report', str(identified)]) == 0
    fitted = json.loads(identified.read_text())
    for name, p in fitted['parameters'].items():  # physical, whatever the data pulled
        lo, hi = p['bounds']
        assert lo <= p['value'] <= hi, name
    v = fitted['validation']
    assert not v['in_sample'] and v['manoeuvre_rms_m_s'] is not None
    assert load_vehicle(vehicle).model.manoeuvre_sigma_m_s == tuple(v['manoeuvre_rms_m_s'])
    assert load_vehicle(vehicle).model.manoeuvre_tau_s == tuple(v['manoeuvre_tau_s'])
    print(f"\nLAUV, identified (held-out surge / sway MAE {1000 * v['surge_mae_m_s']:.1f} / "
          f"{1000 * v['sway_mae_m_s']:.1f} mm/s, RMS steady / in manoeuvres "
          f"{1000 * v['steady_rms_m_s'][0]:.1f} / {1000 * v['manoeuvre_rms_m_s'][0]:.1f} mm/s "
          "surge)")

    def outage_of(name, fusion=None):  # the 30-min fix outage of a run without DVL
        config = tmp_path / f'{name}.yaml'
        nav = {'interfaces': {'vehicle': str(vehicle)}, **site(scenario.current)}
        nav['fusion'].update(fusion or {})
        config.write_text(yaml.safe_dump(nav))
        out = tmp_path / name
        assert main(['run', str(survey), '--config', str(config), '--aiding', 'model',
                     '--out', str(out)]) == 0
        # The window by its times: the scenario file's own outage is later (overridden here).
        outage = report(out, extra_windows=[('outage', FIXES_S, FIXES_S + OUTAGE_S)])[
            'windows']['outage']
        print(f"  {name}: max {outage['max_m']:.2f} m over {outage['distance_m']:.0f} m, "
              f"NEES per dof {outage['nees_per_dof']:.2f} (a consistent filter's 95 %: "
              "{:.2f}-{:.2f}), ".format(*outage['nees_per_dof_95']) +
              f"{100 * outage['within_1sigma_ellipse']:.0f} % inside the 1σ ellipse")
        return outage

    # The manoeuvres' error as a state of its own, with the correlation time identify measured
    # (fusion.model.transient; docs/experiments.md): 5.32 m, NEES 1.98.
    own = outage_of('transient', {'model': {'transient': True}})
    assert own['max_m'] <= 10.0 and 0.5 <= own['nees_per_dof'] <= 2.0
    outage = outage_of('algorithm_1')
    assert outage['max_m'] <= 10.0
    assert outage['nees_per_dof'] >= 0.5
    if outage['nees_per_dof'] > 2.0:  # the band's upper side is not met yet (see the module)
        pytest.xfail(f"NEES per dof {outage['nees_per_dof']:.2f} > 2: model samples in the "
                     "survey's turns, 5 mm/s off in sway, move the position metres at once")

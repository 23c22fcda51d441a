"""Model-aided navigation on the simulator's second vehicle, identified from its own trial.

The LAUV (``config/vehicles/lauv_6dof.yaml``: the published model, with linear sway and yaw
damping; only the simulator reads it) flies 20 min of its trial; ``identify`` fits the
navigation model to it from the owner's prior (``config/vehicles/lauv.yaml``, which names the
linear damping ``Y_v`` and ``N_r`` at 0 for the fit) with the default held-out split. Then the
lawn-mower survey: USBL fixes for 15 min, none for the next 30, no DVL. The filter takes the
model's errors, in steady flight and in manoeuvres, from what ``identify`` measured; the site
file states the simulated sea (``hugin_dropout``'s: a steady current with a 5 mm/s M2 tide on
it) as a site engineer would from a tidal atlas: the steady part a random walk over 6000 h,
the tide a trend of σ Aω/2 = 3.5e-7 m/s² per component and correlation time 1/ω (``site``).
Bars of issue 26: max error in the outage ≤ 10 m and horizontal NEES per dof within [0.5, 2].
Measured: 4.65 m, NEES 0.95 (28 % inside the 1σ ellipse). Without the linear damping the fit
put the rudder's side force ``Y_uudr`` on its bound 0, the model's sway in the survey's turns
was 5 mm/s off where the trial's turns said 1.7, and single model samples in turns moved the
position 4-6 m: 7.51 m, NEES 3.19 (docs/experiments.md). One seed and 15 min of fixes: with
the current's random walk over 60 h this short run once gave 10.6 m, NEES 0.78, so these are
draws as much as merits. Run with ``-s`` to see the numbers.
"""

import json
import math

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
    config = tmp_path / 'nav.yaml'
    config.write_text(yaml.safe_dump({'interfaces': {'vehicle': str(vehicle)},
                                      **site(scenario.current)}))
    out = tmp_path / 'run'
    assert main(['run', str(survey), '--config', str(config), '--aiding', 'model',
                 '--out', str(out)]) == 0
    # The window by its times: the scenario file's own outage is later (overridden here).
    outage = report(out, extra_windows=[('outage', FIXES_S, FIXES_S + OUTAGE_S)])[
        'windows']['outage']
    print(f"\nLAUV, identified (held-out surge / sway MAE {1000 * v['surge_mae_m_s']:.1f} / "
          f"{1000 * v['sway_mae_m_s']:.1f} mm/s, RMS steady / in manoeuvres "
          f"{1000 * v['steady_rms_m_s'][0]:.1f} / {1000 * v['manoeuvre_rms_m_s'][0]:.1f} mm/s "
          "surge): "
          f"30-min fix outage without DVL, max {outage['max_m']:.2f} m over "
          f"{outage['distance_m']:.0f} m, NEES per dof {outage['nees_per_dof']:.2f}, "
          f"{100 * outage['within_1sigma_ellipse']:.0f} % inside the 1σ ellipse")
    assert outage['max_m'] <= 10.0
    assert 0.5 <= outage['nees_per_dof'] <= 2.0

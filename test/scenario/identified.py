"""What the identification scenario tests share: the missions, the "different vehicle", the checks.

The issue's bar: fitted on speed_steps, the model's water-relative surge and sway errors
against truth on another scenario (square_current, not used for fitting) have MAE <= 0.02 m/s.
The tests are in two files so that two workers can run them (each file runs on one).
"""

import json

import pytest

from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.tools.cli import main

FIT_S, CHECK_S = 1800.0, 900.0  # speed steps 1.0, 1.5, 0.7, 1.8, 1.2, 2.0 m/s; two squares
REMUS = find('config/vehicles', 'remus100')
BIGGER = {  # the "different vehicle": 30 % heavier (ballasted the same), sleeker, stronger
    'rigid_body': {'mass_kg': 1.3 * 30.48, 'weight_n': 1.3 * 299.0,
                   'buoyancy_n': 1.3 * 299.0 + 7.0,
                   'inertia_kg_m2': [1.3 * 0.177, 1.3 * 3.45, 1.3 * 3.45]},
    'hydrodynamics': {'X_uu': 0.7 * -1.62, 'X_u': 1.3 * -0.3, 'Y_vv': 1.3 * -131.0,
                      'Y_uv': 0.7 * -38.2, 'N_rr': 0.7 * -94.0, 'N_uv': 1.3 * -24.0},
    'propeller': {'thrust_coefficient': 1.3 * 2.695e-4},
}


def identify(tmp_path, fit_bag, check_bag, prior):
    out, report = tmp_path / 'vehicle.yaml', tmp_path / 'report.json'
    assert main(['identify', str(fit_bag), '--validate', str(check_bag), '--vehicle',
                 str(prior), '--out', str(out), '--report', str(report)]) == 0
    return load_vehicle(out), json.loads(report.read_text())


def show(label, report):
    v = report['validation']
    print(f"\n{label}: surge MAE {v['surge_mae_m_s']:.4f} m/s, sway MAE "
          f"{v['sway_mae_m_s']:.4f} m/s, yaw rate MAE {v['yaw_rate_mae_rad_s']:.5f} rad/s "
          f"({v['yaw_rate_window_s']:.0f}-s open-loop windows); propeller model alone: surge "
          f"MAE {v['propeller_model_surge_mae_m_s']:.4f} m/s; warnings {report['warnings']}")


def check(report, vehicle):
    v = report['validation']
    assert not v['in_sample'] and v['samples'] > 0.9 * CHECK_S * 10
    assert v['surge_mae_m_s'] <= 0.02
    assert v['sway_mae_m_s'] <= 0.02
    assert vehicle.model.propeller_gain > 0.0
    # The filter's model errors: held out, in steady flight and in Algorithm 1's manoeuvres.
    assert vehicle.model.sigma_m_s == pytest.approx(v['steady_rms_m_s'])
    assert vehicle.model.manoeuvre_sigma_m_s == pytest.approx(v['manoeuvre_rms_m_s'])
    assert v['steady_rms_m_s'][0] < v['manoeuvre_rms_m_s'][0]
    for name, p in report['parameters'].items():
        assert p['std_error'] > 0.0, name

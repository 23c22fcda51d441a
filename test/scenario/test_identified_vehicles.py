"""``identify`` on the simulator's speed_steps recovers a vehicle that flies a different mission.

The issue's bar (``identified.check``): fitted on speed_steps, the REMUS 100's water-relative
surge and sway errors against truth on square_current (not used for fitting) have MAE <= 0.02
m/s, fitted against truth and against the DVL-aided navigation. Run with ``-s`` to see the
numbers. The vehicle 30 % off the prior is in test_identified_other_vehicle.py.
"""

import json

import numpy as np

from identified import CHECK_S, FIT_S, REMUS, check, identify, show
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.tools.cli import main


def test_identified_remus_flies_square_current(simulated, tmp_path):
    fit, _, _ = simulated('speed_steps', duration_s=FIT_S)
    held_out, _, _ = simulated('square_current', duration_s=CHECK_S)
    vehicle, report = identify(tmp_path, fit, held_out, REMUS)
    show('REMUS 100', report)
    check(report, vehicle)
    assert vehicle.identification['bags'] == [str(fit)]


def test_identified_from_the_dvl_aided_navigation_as_on_a_real_vehicle(simulated, tmp_path):
    """Fit without truth, as on a real vehicle; judge against the held-out mission's truth.

    The reference is the DVL-aided fused velocity minus a current fitted from the headings.
    """
    fit, _, _ = simulated('speed_steps', duration_s=FIT_S)
    held_out, _, _ = simulated('square_current', duration_s=CHECK_S)
    out, report_path = tmp_path / 'vehicle.yaml', tmp_path / 'report.json'
    assert main(['identify', str(fit), '--reference', 'nav', '--validate', str(held_out),
                 '--out', str(out), '--report', str(report_path)]) == 0
    vehicle, report = load_vehicle(out), json.loads(report_path.read_text())
    show('REMUS 100 from nav', report)
    (fitted,) = [d for d in report['data'] if d['use'] == 'fit']
    assert fitted['reference'] == 'nav'
    error = np.hypot(*np.subtract(fitted['current_ne_m_s'], (0.02, 0.01)))
    print(f"fitted current N/E {fitted['current_ne_m_s']} m/s (truth 0.02, 0.01): off by "
          f"{error:.4f} m/s")
    assert error < np.hypot(0.02, 0.01)  # better than taking the current as zero
    check(report, vehicle)

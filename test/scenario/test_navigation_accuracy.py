"""Accuracy of the aided INS on the hugin_dropout survey (navigation-grade IMU).

20 minutes of the survey with a 10-minute fix outage (300-900 s): with DVL and fixes, with the
DVL through the outage, with neither (the paper's "traditional INS"), and with the vehicle model
instead of the DVL (the model-aided INS; here the shipped REMUS 100 file, i.e. the simulator's
own coefficients). The full 95-minute experiment with the paper's 30-minute outage, with a
model identified from speed_steps, is reported in the issue notes.
"""

import numpy as np
import pytest

from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.evaluation import track
from model_aided_nav.offline.pipeline import Outage, run_offline

OUTAGE = (300.0, 900.0)


@pytest.fixture(scope='module')
def runs(simulated, tmp_path_factory):
    path, scenario, _ = simulated('hugin_dropout', 1200.0)
    root = tmp_path_factory.mktemp('accuracy')
    cases = {'dvl': ('dvl', ()), 'dvl_outage': ('dvl', (Outage('fix', *OUTAGE),)),
             'none_outage': ('none', (Outage('fix', *OUTAGE),)),
             'model_outage': ('model', (Outage('fix', *OUTAGE),))}
    out = {}
    for name, (aiding, outages) in cases.items():
        run_offline(path, root / name, NavConfig(), aiding=aiding, outages=outages)
        out[name] = track(root / name)
    return out


def in_outage(errors):
    t0 = errors.t[0]
    return errors.window(t0 + OUTAGE[0], t0 + OUTAGE[1])


def distance(errors, truth_speed=1.5):
    return truth_speed * (errors.t[-1] - errors.t[0])


@pytest.mark.slow
def test_dvl_and_fixes(runs):
    errors = runs['dvl']
    h = errors.horizontal
    rms = float(np.sqrt(np.mean(h ** 2)))
    sigma = np.hypot(errors.sigma_ned[:, 0], errors.sigma_ned[:, 1])
    inside = float(np.mean(h <= sigma))
    print(f'DVL + fixes, 20 min: RMS {rms:.2f} m, max {h.max():.2f} m, '
          f'inside 1 sigma {inside:.0%}')
    assert rms <= 1.5


@pytest.mark.slow
def test_dvl_through_a_fix_outage(runs):
    outage = in_outage(runs['dvl_outage'])
    worst = float(outage.horizontal.max())
    travelled = distance(outage)
    print(f'DVL-aided, 10-min fix outage: max {worst:.2f} m over {travelled:.0f} m '
          f'({100 * worst / travelled:.2f} %)')
    assert worst <= 0.003 * travelled


@pytest.mark.slow
def test_traditional_ins_drifts_without_velocity_aiding(runs):
    free = float(in_outage(runs['none_outage']).horizontal.max())
    aided = float(in_outage(runs['dvl_outage']).horizontal.max())
    print(f'no DVL, no fixes for 10 min: max {free:.0f} m (DVL-aided {aided:.1f} m)')
    assert free > 20.0 * aided


@pytest.mark.slow
def test_model_aided_ins_through_a_fix_outage_without_dvl(runs):
    outage = in_outage(runs['model_outage'])
    model = float(outage.horizontal.max())
    free = float(in_outage(runs['none_outage']).horizontal.max())
    sigma = np.hypot(outage.sigma_ned[:, 0], outage.sigma_ned[:, 1])
    inside = float(np.mean(outage.horizontal <= sigma))
    print(f'model-aided, no DVL, no fixes for 10 min: max {model:.2f} m, inside 1 sigma '
          f'{inside:.0%} (traditional INS {free:.0f} m, {free / model:.0f}x)')
    assert model <= 10.0 and free >= 20.0 * model
    assert inside >= 0.6

"""``identify`` recovers a vehicle whose mass, drag and propeller differ by 30 % from the prior.

Only its weighed rigid body is given to identify; the bar is ``identified.check`` on the
held-out square_current mission. Run with ``-s`` to see the numbers.
"""

import yaml

from identified import BIGGER, CHECK_S, FIT_S, REMUS, check, identify, show
from model_aided_nav.core.config import to_mapping
from model_aided_nav.core.vehicle import load_vehicle


def test_a_vehicle_30_percent_off_the_prior_is_recovered(simulated, tmp_path):
    fit, _, _ = simulated('speed_steps', duration_s=FIT_S, vehicle_overrides=BIGGER)
    held_out, _, _ = simulated('square_current', duration_s=CHECK_S, vehicle_overrides=BIGGER)
    prior = to_mapping(load_vehicle(REMUS))  # REMUS hydrodynamics, the new vehicle's weights
    prior['rigid_body'].update(BIGGER['rigid_body'])
    prior_path = tmp_path / 'prior.yaml'
    prior_path.write_text(yaml.safe_dump(prior))
    vehicle, report = identify(tmp_path, fit, held_out, prior_path)
    show('REMUS +-30 %', report)
    check(report, vehicle)
    fitted = report['parameters']['propeller.thrust_coefficient']['value']
    assert abs(fitted - 1.3 * 2.695e-4) < abs(fitted - 2.695e-4)  # moved towards the truth
